//! The viewer opens on a display, renders a few frames, saves a screenshot and exits 0.
//! CI runs it under Xvfb on lavapipe (`.ci/run`); without a display it says so and
//! returns. The scene is cut by a clip plane that keeps the right half of the view, so
//! the screenshot also checks that the viewer clips: matter right of the centre, none
//! left of it.

use std::process::Command;

#[path = "../../../tests/support/scratch.rs"]
mod scratch;
use std::time::{Duration, Instant};

#[test]
fn viewer_renders_frames_and_saves_a_screenshot() {
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        eprintln!("skipped: no DISPLAY (run under Xvfb, as .ci/run does)");
        return;
    }
    let dir = scratch::Scratch::new("view");
    let shot = dir.join("shot.png");
    // A plane through the point the camera looks at, containing the view direction and
    // the camera's up: it projects to the view's centre line and keeps its right half.
    let scene = lumivol_core::demo::demo_scene("pair").unwrap();
    let f = scene.camera.frame();
    let (c, r) = (scene.camera.target, f.right);
    let clip = format!("{},{},{},{},{},{}", c[0], c[1], c[2], r.x, r.y, r.z);
    let mut child = Command::new(env!("CARGO_BIN_EXE_lumivol"))
        .args([
            "view",
            "--demo",
            "pair",
            "--clip",
            &clip,
            "--frames",
            "3",
            "--screenshot",
            shot.to_str().unwrap(),
        ])
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(240) {
            let _ = child.kill();
            panic!("the viewer did not exit within 240 s");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(status.success(), "viewer exit status {status}");
    let img = image::open(&shot).unwrap().to_rgb8();
    assert!(
        img.width() >= 640 && img.height() >= 400,
        "{}x{}",
        img.width(),
        img.height()
    );
    // The rendered volumes are in the right-hand part of the window (the panel is on the
    // left): some pixels there are neither black nor panel grey.
    let coloured = img
        .enumerate_pixels()
        .filter(|(x, _, p)| *x > img.width() / 3 && (p[0] as i32 - p[2] as i32).abs() > 20)
        .count();
    assert!(
        coloured > 500,
        "only {coloured} coloured pixels in the view"
    );
    // The view starts where the panel's grey gives way to the view's black (bottom row).
    let (w, h) = (img.width(), img.height());
    let view_left = (w / 8..w)
        .find(|&x| img.get_pixel(x, h - 3).0 == [0, 0, 0])
        .expect("a black view right of the panel");
    let centre = (view_left + w) / 2;
    let lit = |x0: u32, x1: u32| {
        let rows = 0..h;
        rows.flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0.iter().any(|&v| v > 24))
            .count()
    };
    let (left, right) = (lit(view_left + 4, centre - 16), lit(centre + 16, w - 4));
    println!("view from x = {view_left}, centre {centre}: {left} lit pixels left, {right} right");
    assert!(right > 500, "the kept half shows matter: {right}");
    assert!(
        left * 100 < right,
        "the clipped half is empty: {left} against {right}"
    );
}

/// `view --orbit N --edit` drives the camera and a transfer function for N frames,
/// prints its JSON report and exits 0: a camera move builds no tables, and each edit
/// builds the one volume's it changed.
#[test]
fn viewer_orbit_reports_its_cpu_time_per_frame() {
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        eprintln!("skipped: no DISPLAY (run under Xvfb, as .ci/run does)");
        return;
    }
    let run = |edit: bool| {
        let mut args = vec![
            "view", "--demo", "pair", "--method", "phong", "--orbit", "3",
        ];
        args.extend(edit.then_some("--edit"));
        let out = Command::new(env!("CARGO_BIN_EXE_lumivol"))
            .args(&args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8(out.stdout).unwrap();
        let line = stdout.lines().rev().find(|l| l.starts_with('{')).unwrap();
        serde_json::from_str::<serde_json::Value>(line).unwrap()
    };
    let orbit = run(false);
    assert_eq!(orbit["orbit_frames"], 3);
    assert_eq!(orbit["tables_built"], 0);
    let cpu = orbit["frame_cpu_ms"]["median"].as_f64().unwrap();
    assert!(cpu > 0.0 && cpu.is_finite(), "{cpu}");
    let edit = run(true);
    assert_eq!(edit["tables_built"], 3, "one volume's tables a frame");
    assert!(edit["set_scene_ms"]["median"].as_f64().unwrap() > 0.0);
}
