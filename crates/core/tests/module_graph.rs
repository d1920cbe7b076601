//! lumivol-core's modules import each other without cycles: a module's `crate::NAME`
//! references (outside its unit tests) form a graph that this test walks. A cycle is
//! reported with the modules on it, so the shared piece can move out.

use std::collections::{BTreeMap, BTreeSet};

/// Each module (file stem) and the other modules it names as `crate::NAME`.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut texts = BTreeMap::new();
    for entry in std::fs::read_dir(src).unwrap() {
        let path = entry.unwrap().path();
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        if path.extension().is_some_and(|e| e == "rs") && stem != "lib" {
            let text = std::fs::read_to_string(&path).unwrap();
            let code = text.split("#[cfg(test)]").next().unwrap().to_string();
            texts.insert(stem, code);
        }
    }
    let names: BTreeSet<String> = texts.keys().cloned().collect();
    texts
        .iter()
        .map(|(module, code)| {
            let deps = code
                .split("crate::")
                .skip(1)
                .map(|rest| {
                    rest.chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect::<String>()
                })
                .filter(|d| names.contains(d) && d != module)
                .collect();
            (module.clone(), deps)
        })
        .collect()
}

/// A path from `from` back to `target` through `g`, if there is one.
fn path_back(
    g: &BTreeMap<String, BTreeSet<String>>,
    from: &str,
    target: &str,
    seen: &mut BTreeSet<String>,
) -> Option<Vec<String>> {
    for next in &g[from] {
        if next == target {
            return Some(vec![from.to_string(), next.clone()]);
        }
        if seen.insert(next.clone())
            && let Some(mut p) = path_back(g, next, target, seen)
        {
            p.insert(0, from.to_string());
            return Some(p);
        }
    }
    None
}

#[test]
fn core_modules_have_no_import_cycles() {
    let g = graph();
    assert!(
        g.contains_key("march") && g["march"].contains("phong"),
        "{g:?}"
    );
    let cycles: Vec<String> = g
        .keys()
        .filter_map(|m| path_back(&g, m, m, &mut BTreeSet::new()))
        .map(|p| p.join(" → "))
        .collect();
    assert!(
        cycles.is_empty(),
        "import cycles in lumivol-core: {cycles:#?}"
    );
}
