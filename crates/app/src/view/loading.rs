//! Volume files loaded off the UI thread, one after another, so a large volume shows a
//! progress bar instead of freezing the window.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::thread::JoinHandle;

use eframe::egui;
use lumivol_core::VolumeData;
use lumivol_core::load::{LoadOptions, load_volume_with};
use lumivol_core::progress::Progress;

/// The file being read and those waiting.
#[derive(Default)]
pub struct Loader {
    current: Option<Job>,
    queue: VecDeque<PathBuf>,
}

struct Job {
    path: PathBuf,
    progress: Progress,
    handle: JoinHandle<lumivol_core::Result<VolumeData>>,
}

impl Loader {
    /// Queues `files` behind any being loaded.
    pub fn push(&mut self, files: impl IntoIterator<Item = PathBuf>) {
        self.queue.extend(files);
        self.start_next();
    }

    /// Whether a file is being read.
    pub fn busy(&self) -> bool {
        self.current.is_some()
    }

    fn start_next(&mut self) {
        if self.current.is_some() {
            return;
        }
        let Some(path) = self.queue.pop_front() else {
            return;
        };
        let progress = Progress::new();
        let opts = LoadOptions {
            progress: Some(progress.clone()),
            ..Default::default()
        };
        let p = path.clone();
        let handle = std::thread::spawn(move || load_volume_with(&p, &opts));
        self.current = Some(Job {
            path,
            progress,
            handle,
        });
    }

    /// The file that has finished loading, if one has (and starts the next).
    pub fn poll(&mut self) -> Option<(PathBuf, lumivol_core::Result<VolumeData>)> {
        if !self.current.as_ref()?.handle.is_finished() {
            return None;
        }
        let job = self.current.take()?;
        let result = job.handle.join().unwrap_or_else(|_| {
            Err(lumivol_core::Error::invalid(
                job.path.display().to_string(),
                "the loader stopped unexpectedly (a bug: please report it)",
            ))
        });
        self.start_next();
        Some((job.path, result))
    }

    /// A progress bar naming the file, and how many wait behind it.
    pub fn show(&self, ui: &mut egui::Ui) {
        let Some(job) = &self.current else {
            return;
        };
        let name = job.path.file_name().unwrap_or_default().to_string_lossy();
        let waiting = match self.queue.len() {
            0 => String::new(),
            n => format!(" ({n} more waiting)"),
        };
        ui.add(
            egui::ProgressBar::new(job.progress.get())
                .show_percentage()
                .text(format!("loading {name}{waiting}")),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_load_in_turn_and_errors_come_back_named() {
        let dir = std::env::temp_dir().join(format!("lumivol-loader-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.nii");
        std::fs::write(&bad, b"not a volume").unwrap();
        let missing = dir.join("missing.nrrd");
        let mut l = Loader::default();
        l.push([bad.clone(), missing.clone()]);
        let mut done = Vec::new();
        let start = std::time::Instant::now();
        while done.len() < 2 && start.elapsed().as_secs() < 30 {
            if let Some(r) = l.poll() {
                done.push(r);
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert!(!l.busy());
        let names: Vec<_> = done.iter().map(|(p, _)| p.clone()).collect();
        assert_eq!(names, vec![bad, missing]);
        for (p, r) in done {
            let e = r.unwrap_err().to_string();
            let file = p.file_name().unwrap().to_string_lossy().into_owned();
            assert!(e.contains(&file), "{e}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
