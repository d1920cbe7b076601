//! The viewer opens on a display, renders a few frames, saves a screenshot and exits 0.
//! CI runs it under Xvfb on lavapipe (`.ci/run`); without a display it says so and
//! returns.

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
    let mut child = Command::new(env!("CARGO_BIN_EXE_lumivol"))
        .args([
            "view",
            "--demo",
            "pair",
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
}
