//! Replays the fuzz corpus (`fuzz/corpus/<target>/`) and the crashes the fuzzers found
//! and we fixed (`fuzz/regressions/<target>/`) through the same entry points, on the
//! stable toolchain: every input must load or be refused without a panic.

use std::path::Path;

fn replay(target: &str, run: fn(&[u8])) -> usize {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let mut n = 0;
    for dir in ["corpus", "regressions"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir).join(target)) else {
            continue;
        };
        for e in entries {
            let path = e.unwrap().path();
            let data = std::fs::read(&path).unwrap();
            let result = std::panic::catch_unwind(|| run(&data));
            assert!(result.is_ok(), "{} panicked", path.display());
            n += 1;
        }
    }
    n
}

#[test]
fn nifti_corpus() {
    assert!(replay("nifti", lumivol_core::fuzz_entry::nifti) >= 4);
}

#[test]
fn raw_sidecar_corpus() {
    assert!(replay("raw_sidecar", lumivol_core::fuzz_entry::raw_sidecar) >= 2);
}

#[test]
fn scene_file_corpus() {
    assert!(replay("scene_file", lumivol_core::fuzz_entry::scene_file) >= 2);
}

#[test]
fn nrrd_corpus() {
    assert!(replay("nrrd", lumivol_core::fuzz_entry::nrrd) >= 4);
}
