//! Recently opened files (volumes, DICOM folders and scene files), kept across sessions
//! in `lumivol/recent.json` under the user's config folder (`$XDG_CONFIG_HOME`, else
//! `~/.config`).

use std::path::{Path, PathBuf};

/// The most files remembered.
pub const MAX_RECENT: usize = 10;

/// The recent list, newest first, and where it is kept (none: not kept).
#[derive(Debug, Default)]
pub struct Recent {
    pub files: Vec<PathBuf>,
    store: Option<PathBuf>,
}

/// Where the list lives for this user, if a home or config folder is known.
pub fn default_store() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(base.join("lumivol").join("recent.json"))
}

impl Recent {
    /// The list kept at `store` (empty when it is missing or unreadable: a lost list of
    /// recent files is no reason to refuse to start).
    pub fn load(store: Option<PathBuf>) -> Self {
        let files = store
            .as_deref()
            .and_then(|p| std::fs::read_to_string(p).ok())
            .and_then(|t| serde_json::from_str::<Vec<PathBuf>>(&t).ok())
            .unwrap_or_default();
        Recent { files, store }
    }

    /// Puts `file` first (once) and saves the list; returns the error of a failed save.
    pub fn add(&mut self, file: &Path) -> Result<(), String> {
        let file = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
        self.files.retain(|f| f != &file);
        self.files.insert(0, file);
        self.files.truncate(MAX_RECENT);
        self.save()
    }

    /// Forgets `file` (it could not be opened) and saves the list.
    pub fn forget(&mut self, file: &Path) -> Result<(), String> {
        self.files.retain(|f| f != file);
        self.save()
    }

    fn save(&self) -> Result<(), String> {
        let Some(store) = &self.store else {
            return Ok(());
        };
        let text = serde_json::to_string_pretty(&self.files).map_err(|e| e.to_string())?;
        std::fs::create_dir_all(store.parent().unwrap_or(Path::new(".")))
            .map_err(|e| format!("{}: {e}", store.display()))?;
        lumivol_core::whole_file::write_whole(store, text.as_bytes()).map_err(|e| e.to_string())
    }
}

/// The *Recent* menu: the file picked, if one was.
pub fn recent_menu(ui: &mut eframe::egui::Ui, recent: &Recent) -> Option<PathBuf> {
    let mut picked = None;
    ui.add_enabled_ui(!recent.files.is_empty(), |ui| {
        eframe::egui::ComboBox::from_id_salt("recent files")
            .selected_text("Recent files")
            .width(ui.available_width().min(300.0))
            .show_ui(ui, |ui| {
                for f in &recent.files {
                    let name = f.file_name().unwrap_or_default().to_string_lossy();
                    if ui
                        .selectable_label(false, name)
                        .on_hover_text(f.display().to_string())
                        .clicked()
                    {
                        picked = Some(f.clone());
                    }
                }
            });
    });
    picked
}

#[cfg(test)]
mod tests {
    use super::*;
    use lumivol_core::scene_file::is_scene_file;

    #[test]
    fn the_list_is_newest_first_bounded_and_kept() {
        let dir = std::env::temp_dir().join(format!("lumivol-recent-{}", std::process::id()));
        let store = dir.join("cfg/lumivol/recent.json");
        let mut r = Recent::load(Some(store.clone()));
        assert!(r.files.is_empty());
        for i in 0..MAX_RECENT + 3 {
            r.add(&dir.join(format!("v{i}.nii.gz"))).unwrap();
        }
        r.add(&dir.join("v5.nii.gz")).unwrap();
        assert_eq!(r.files.len(), MAX_RECENT);
        assert_eq!(r.files[0], dir.join("v5.nii.gz"));
        assert_eq!(
            r.files.iter().filter(|f| f.ends_with("v5.nii.gz")).count(),
            1
        );
        r.forget(&dir.join("v12.nii.gz")).unwrap();
        let back = Recent::load(Some(store.clone()));
        assert_eq!(back.files, r.files);
        assert!(!back.files.iter().any(|f| f.ends_with("v12.nii.gz")));
        std::fs::write(&store, "{ not json").unwrap();
        assert!(
            Recent::load(Some(store)).files.is_empty(),
            "a broken list starts empty"
        );
        assert!(is_scene_file(Path::new("a/scene.JSON")));
        assert!(!is_scene_file(Path::new("a/ct.raw.json")));
        std::fs::remove_dir_all(&dir).ok();
    }
}
