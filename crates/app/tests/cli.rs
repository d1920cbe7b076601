//! The command-line contracts: forms, output fields and exit codes.

use std::process::{Command, Output};

fn lumivol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lumivol"))
        .args(args)
        .output()
        .unwrap()
}

#[path = "../../../tests/support/scratch.rs"]
mod scratch;

fn temp(name: &str) -> scratch::Scratch {
    scratch::Scratch::new(&format!("cli-{name}"))
}

fn stdout_json(o: &Output) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l:?}: {e}")))
        .collect()
}

fn assert_user_error(o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "exit code; stderr: {err}");
    assert!(err.contains(needle), "stderr {err:?} lacks {needle:?}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn render_every_method_to_png_and_exr_then_compare() {
    let d = temp("render");
    for m in ["phong", "l1", "l2"] {
        let out = d.join(format!("{m}.exr"));
        let o = lumivol(&[
            "render",
            "--demo",
            "pair",
            "--method",
            m,
            "--backend",
            "cpu",
            "--size",
            "48x32",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let j = &stdout_json(&o)[0];
        assert_eq!(j["method"], m);
        assert!(out.exists());
    }
    let png = d.join("p.png");
    let o = lumivol(&[
        "render",
        "--demo",
        "pair",
        "--method",
        "path",
        "--spp",
        "2",
        "--max-depth",
        "1",
        "--seed",
        "3",
        "--size",
        "24x16",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");

    let (a, b) = (d.join("l1.exr"), d.join("l2.exr"));
    let o = lumivol(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--mask-alpha",
    ]);
    assert!(o.status.success());
    let j = &stdout_json(&o)[0];
    for k in ["rel_rmse", "psnr_db", "max_abs", "pixels"] {
        assert!(!j[k].is_null(), "{k} in {j}");
    }
    assert!(j["rel_rmse"].as_f64().unwrap() > 0.0, "L1 and L2 differ");
    let o = lumivol(&["compare", a.to_str().unwrap(), a.to_str().unwrap()]);
    assert_eq!(stdout_json(&o)[0]["rel_rmse"], 0.0);
}

/// `render --save-scene` writes the demo as a scene file with its volumes beside it,
/// and that file renders the same image; a name that is no scene file is refused.
#[test]
fn render_saves_the_scene_it_rendered() {
    let d = temp("save-scene");
    let scene = d.join("pair.json");
    let (a, b) = (d.join("a.exr"), d.join("b.exr"));
    let common = ["--method", "l1", "--size", "24x16", "--step-mm", "1"];
    let mut args = vec!["render", "--demo", "pair", "--out", a.to_str().unwrap()];
    args.extend_from_slice(&common);
    args.extend_from_slice(&["--save-scene", scene.to_str().unwrap()]);
    let o = lumivol(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(stdout_json(&o)[0]["scene"], scene.to_str().unwrap());
    let text = std::fs::read_to_string(&scene).unwrap();
    assert!(text.contains("\"step_mm\": 1.0"), "{text}");
    assert!(d.join("pair-0-marschner-lobb.raw.json").exists(), "{text}");
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ];
    args.extend_from_slice(&common);
    let o = lumivol(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = lumivol(&["compare", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(stdout_json(&o)[0]["rel_rmse"], 0.0);

    // A bare file name: the scene names its volumes relative to its own folder.
    let o = Command::new(env!("CARGO_BIN_EXE_lumivol"))
        .current_dir(&*d)
        .args([
            "render", "--demo", "pair", "--size", "8x6", "--out", "c.png",
        ])
        .args(["--save-scene", "bare.json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(d.join("bare.json")).unwrap();
    assert!(
        text.contains("\"path\": \"bare-0-marschner-lobb.raw\""),
        "{text}"
    );

    let o = lumivol(&[
        "render",
        "--demo",
        "pair",
        "--out",
        a.to_str().unwrap(),
        "--save-scene",
        d.join("v.raw.json").to_str().unwrap(),
    ]);
    assert_user_error(&o, "--save-scene");
}

#[test]
fn info_prints_the_documented_fields() {
    let d = temp("info");
    let raw = d.join("v.raw");
    std::fs::write(&raw, vec![7u8; 2 * 3 * 4]).unwrap();
    std::fs::write(
        d.join("v.raw.json"),
        r#"{"dims":[2,3,4],"type":"u8","spacing_mm":[-0.5,1,2]}"#,
    )
    .unwrap();
    let o = lumivol(&["info", raw.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j = &stdout_json(&o)[0];
    assert_eq!(j["dims"], serde_json::json!([2, 3, 4]));
    assert_eq!(j["datatype"], "u8");
    assert_eq!(j["spacing_mm"], serde_json::json!([0.5, 1.0, 2.0]));
    assert_eq!(j["value_range"], serde_json::json!([7.0, 7.0]));
    assert_eq!(j["affine"][0], serde_json::json!([-0.5, 0.0, 0.0, 0.0]));
    assert_eq!(
        j["world_bounds_mm"]["min"],
        serde_json::json!([-0.75, -0.5, -1.0])
    );
    assert_eq!(
        j["world_bounds_mm"]["max"],
        serde_json::json!([0.25, 2.5, 7.0])
    );
}

/// `render --method path --backend gpu` writes the CPU form's outputs and fields
/// (`spp`, `max_depth`, `rel_std_err`, the standard-error EXR) and names the adapter.
#[test]
fn render_path_on_the_gpu_writes_the_cpu_fields() {
    let d = temp("gpu-path");
    let (png, err) = (d.join("p.png"), d.join("err.exr"));
    let o = lumivol(&[
        "render",
        "--demo",
        "pair",
        "--method",
        "path",
        "--backend",
        "gpu",
        "--spp",
        "4",
        "--size",
        "24x16",
        "--std-err-out",
        err.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j = &stdout_json(&o)[0];
    assert_eq!(j["method"], "path");
    assert_eq!(j["backend"], "gpu");
    assert_eq!(j["spp"], 4);
    assert_eq!(j["max_depth"], 0);
    assert!(j["adapter"].is_string());
    let noise = j["rel_std_err"].as_f64().unwrap();
    assert!(noise > 0.0 && noise < 1.0, "{noise}");
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    let e = lumivol_core::Image::load_exr(&err).unwrap();
    assert_eq!((e.width, e.height), (24, 16));
}

#[test]
fn bad_input_exits_1_with_a_message() {
    let d = temp("bad");
    let out = d.join("x.png");
    let out = out.to_str().unwrap();
    // Refused before any scene loads or window opens.
    assert_user_error(
        &lumivol(&["view", "--method", "path", "--refine"]),
        "--refine: the path tracer refines itself",
    );
    assert_user_error(
        &lumivol(&[
            "render",
            "--demo",
            "pair",
            "--backend",
            "gpu",
            "--method",
            "path",
            "--spp",
            "0",
            "--out",
            out,
        ]),
        "--spp must be at least 1",
    );
    assert_user_error(
        &lumivol(&["render", "--demo", "nope", "--out", out]),
        "unknown demo",
    );
    assert_user_error(
        &lumivol(&["render", "--demo", "pair", "--out", "x.tiff"]),
        ".png or .exr",
    );
    assert_user_error(
        &lumivol(&["render", "--demo", "pair", "--size", "0x4", "--out", out]),
        "--size",
    );
    assert_user_error(&lumivol(&["render", "--method", "l3", "--out", out]), "l3");
    let pair = |extra: &[&str]| {
        let mut a = vec!["render", "--demo", "pair", "--size", "8x6", "--out", out];
        a.extend_from_slice(extra);
        lumivol(&a)
    };
    assert_user_error(&pair(&["--clip", "0,0,0,0,0,0"]), "clip_planes[0].normal");
    assert_user_error(&pair(&["--clip", "0,0,NaN,0,0,1"]), "clip_planes[0].point");
    assert_user_error(&pair(&["--clip", "1,2,3"]), "six numbers");
    let five: Vec<&str> = ["--clip", "0,0,0,0,0,1"].repeat(5);
    assert_user_error(&pair(&five), "at most 4 clip planes");
    assert_user_error(&pair(&["--crop", "0,0,0,1,1,1"]), "N:I0,J0,K0,I1,J1,K1");
    assert_user_error(
        &pair(&["--crop", "7:0,0,0,1,1,1"]),
        "the scene has 2 volumes",
    );
    assert_user_error(&pair(&["--crop", "0:0,0,NaN,1,1,1"]), "crop.min");
    assert_user_error(
        &pair(&["--crop", "0:0,0,9e3,1,1,9e3"]),
        "volumes[0].crop.min",
    );
    assert_user_error(&pair(&["--exposure", "NaN"]), "display.exposure");
    assert_user_error(&pair(&["--exposure", "1e9"]), "display.exposure");
    assert_user_error(&pair(&["--tone-map", "aces"]), "unknown tone map");
    let clipped = d.join("clipped.png");
    let mut a = vec!["render", "--demo", "pair", "--size", "8x6"];
    a.extend(["--clip", "-1e4,0,0,-1,0,0", "--clip", "0,0,0,0,0,1"]);
    a.extend([
        "--exposure",
        "-1.5",
        "--tone-map",
        "clamp",
        "--crop",
        "1:0,0,0,20,20,9",
    ]);
    let o = lumivol(&[&a[..], &["--out", clipped.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let broken = d.join("broken.nii.gz");
    std::fs::write(&broken, b"\x1f\x8b\x08\x00garbage").unwrap();
    assert_user_error(
        &lumivol(&["render", broken.to_str().unwrap(), "--out", out]),
        "broken.nii.gz",
    );
    assert_user_error(
        &lumivol(&["info", broken.to_str().unwrap()]),
        "broken.nii.gz",
    );
    assert_user_error(
        &lumivol(&["compare", "missing-a.exr", "missing-b.exr"]),
        "missing-a.exr",
    );
    assert!(!d.join("x.png").exists(), "nothing written on failure");
    assert!(lumivol(&["--help"]).status.success());
}

/// The GPU backend through the CLI (needs an adapter: lavapipe in CI).
#[test]
fn render_and_bench_on_the_gpu() {
    let d = temp("gpu");
    let out = d.join("g.exr");
    let o = lumivol(&[
        "render",
        "--demo",
        "pair",
        "--method",
        "l1",
        "--backend",
        "gpu",
        "--size",
        "48x32",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(stdout_json(&o)[0]["backend"], "gpu");
    let o = lumivol(&[
        "bench",
        "--demo",
        "pair",
        "--methods",
        "phong,l2,path",
        "--size",
        "32x24",
        "--frames",
        "2",
        "--warmup",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines = stdout_json(&o);
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[2]["spp_per_frame"], 1);
    assert!(lines[0]["spp_per_frame"].is_null());
    for (j, m) in lines.iter().zip(["phong", "l2", "path"]) {
        assert_eq!(j["method"], m);
        for k in [
            "backend",
            "adapter",
            "size",
            "volumes",
            "frames",
            "ms_median",
            "ms_min",
            "ms_max",
            "timing",
        ] {
            assert!(!j[k].is_null(), "{k} in {j}");
        }
        assert!(j["ms_min"].as_f64().unwrap() <= j["ms_median"].as_f64().unwrap());
    }
}

/// The study's pipeline end to end, tiny (its figures are not checked: that is the
/// full run's job): CSV with every method, a chart and a strip, ground truths by the
/// GPU's tracer when asked, and a cache hit on rerun that keeps what rendered them.
#[test]
fn study_quick_runs_end_to_end() {
    let d = temp("study");
    let out = d.join("study");
    let run = |backend: &str| {
        let args = [
            "study",
            "--quick",
            "--scenes",
            "synthetic",
            "--truth-backend",
            backend,
            "--out",
            out.to_str().unwrap(),
        ];
        let o = lumivol(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out.join("study.csv")).unwrap()
    };
    let csv = run("gpu");
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("scene,method,step_mm"));
    assert!(header.ends_with(",truth_backend_multiple,truth_backend_single"));
    for m in [
        ",phong,",
        ",l1,",
        ",l2,",
        ",path-1spp (cpu)",
        ",path-16spp (gpu)",
    ] {
        assert!(csv.contains(m), "{m} missing in\n{csv}");
    }
    assert!(
        csv.lines().skip(1).all(|l| l.ends_with(",gpu,gpu")),
        "{csv}"
    );
    for f in ["chart-synthetic.png", "strip-synthetic.png"] {
        assert_eq!(&std::fs::read(out.join(f)).unwrap()[1..4], b"PNG", "{f}");
    }
    let cached = || std::fs::read_dir(out.join("cache")).unwrap().count();
    assert_eq!(
        cached(),
        6,
        "two ground truths: mean, standard error, tracer"
    );
    // Asked for the CPU's, the rerun takes the cached GPU truths and says so.
    let again = run("cpu");
    assert_eq!(cached(), 6, "rerun uses the cache");
    assert!(
        again.lines().skip(1).all(|l| l.ends_with(",gpu,gpu")),
        "{again}"
    );
}

/// `scale` (needs an adapter: lavapipe in CI): one JSON line per count and method with
/// its fields, the chart written; counts outside the tiles demo's and absurd frame
/// counts are refused, and so is a tiles demo of such a count.
#[test]
fn scale_prints_a_line_per_count_and_method_and_draws_the_chart() {
    let d = temp("scale");
    let chart = d.join("volumes.png");
    let o = lumivol(&[
        "scale",
        "--methods",
        "phong",
        "--counts",
        "1,4",
        "--size",
        "16x12",
        "--frames",
        "1",
        "--warmup",
        "0",
        "--chart",
        chart.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines = stdout_json(&o);
    assert_eq!(lines.len(), 2);
    for (j, n) in lines.iter().zip([1, 4]) {
        assert_eq!(j["volumes"], n);
        assert_eq!(j["demo"], format!("tiles-{n}"));
        assert_eq!(j["method"], "phong");
        for f in [
            "adapter",
            "ms_median",
            "ms_min",
            "ms_max",
            "timing",
            "pipeline_ms",
            "gpu_bytes",
        ] {
            assert!(!j[f].is_null(), "{f} in {j}");
        }
    }
    assert!(std::fs::metadata(&chart).unwrap().len() > 1000);
    assert_user_error(&lumivol(&["scale", "--counts", "3"]), "--counts: 3");
    assert_user_error(&lumivol(&["scale", "--frames", "0"]), "--frames");
    assert_user_error(
        &lumivol(&["render", "--demo", "tiles-3", "--out", "x.png"]),
        "tiles-3",
    );
}
