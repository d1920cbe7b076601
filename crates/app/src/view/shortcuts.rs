//! Keyboard shortcuts: 1–4 pick the method in the panel's order, R resets the camera,
//! S saves a screenshot (beside it, the scene as JSON) without a dialog. They act only
//! while no text field has the keyboard.

use std::path::{Path, PathBuf};

use eframe::egui;
use lumivol_core::Method;

/// What a key asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shortcut {
    Method(Method),
    ResetCamera,
    Screenshot,
}

/// The shortcuts pressed in this frame's input.
pub fn pressed(input: &egui::InputState) -> Vec<Shortcut> {
    let keys = [
        egui::Key::Num1,
        egui::Key::Num2,
        egui::Key::Num3,
        egui::Key::Num4,
    ];
    let mut out: Vec<Shortcut> = keys
        .iter()
        .zip(Method::ALL)
        .filter(|(k, _)| input.key_pressed(**k))
        .map(|(_, m)| Shortcut::Method(*m))
        .collect();
    if input.key_pressed(egui::Key::R) {
        out.push(Shortcut::ResetCamera);
    }
    if input.key_pressed(egui::Key::S) {
        out.push(Shortcut::Screenshot);
    }
    out
}

/// The first `lumivol-N.png` in `dir` that does not exist yet.
pub fn next_screenshot_path(dir: &Path) -> PathBuf {
    (1..)
        .map(|n| dir.join(format!("lumivol-{n}.png")))
        .find(|p| !p.exists())
        .expect("some number is free")
}

#[cfg(test)]
mod tests {
    use super::*;

    use egui_kittest::Harness;

    /// The shortcuts seen while `keys` are pressed, one run each.
    fn seen(keys: &[egui::Key]) -> Vec<Shortcut> {
        let mut h = Harness::new_ui_state(
            |ui, s: &mut Vec<Shortcut>| s.extend(ui.input(pressed)),
            Vec::new(),
        );
        for &k in keys {
            h.key_press(k);
            h.run();
        }
        h.state().clone()
    }

    #[test]
    fn keys_map_to_methods_camera_and_screenshot() {
        let s = seen(&[egui::Key::Num2, egui::Key::R, egui::Key::S]);
        assert_eq!(
            s,
            vec![
                Shortcut::Method(Method::ALL[1]),
                Shortcut::ResetCamera,
                Shortcut::Screenshot
            ]
        );
        assert!(seen(&[egui::Key::Q]).is_empty());
    }

    #[test]
    fn screenshots_take_the_next_free_name() {
        let dir = std::env::temp_dir().join(format!("lumivol-shots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = next_screenshot_path(&dir);
        std::fs::write(&first, b"x").unwrap();
        let second = next_screenshot_path(&dir);
        assert_ne!(first, second);
        assert!(second.ends_with("lumivol-2.png"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
