//! A scratch directory for one test (under the system's temp directory) that removes
//! itself when dropped, so tests leave nothing behind, failed ones included.

use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// An empty directory `lumivol-NAME-PID-N`, unique per call (tests run in parallel
/// threads); derefs to its path.
pub struct Scratch(PathBuf);

impl Scratch {
    /// Creates it, emptying whatever an earlier process of the same id left there.
    pub fn new(name: &str) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let d = std::env::temp_dir().join(format!("lumivol-{name}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }
}

impl Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
