//! The embedding example runs and writes its image: `examples/headless.rs` is built by
//! `cargo test` (as every example is), and this runs that binary on the test's device.

use std::path::PathBuf;
use std::process::Command;

/// The example binary cargo built beside this test (`target/<profile>/examples/`).
fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap();
    let path = dir.join("examples").join(name);
    assert!(
        path.exists(),
        "{} is missing: run the whole `cargo test --workspace`, or `cargo build --example {name}` first",
        path.display()
    );
    path
}

#[test]
fn headless_example_renders_the_demo() {
    let out = std::env::temp_dir().join(format!("lumivol-headless-{}.png", std::process::id()));
    let run = Command::new(example("headless"))
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "headless failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let img = image::open(&out).unwrap().to_rgba8();
    std::fs::remove_file(&out).unwrap();
    assert_eq!(img.dimensions(), (320, 240));
    // The demo pair fills part of the frame: some pixels lit, the corners black.
    let lit = img
        .pixels()
        .filter(|p| p[0] > 16 || p[1] > 16 || p[2] > 16)
        .count();
    assert!(lit > 320 * 240 / 50, "only {lit} lit pixels");
    assert_eq!(img.get_pixel(0, 0).0[..3], [0, 0, 0]);
}
