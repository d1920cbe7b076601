//! How far a long load has got, shared between the thread that loads and the one that
//! shows it (the viewer's progress bar).

use std::io::Read;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

use crate::error::{Error, Result};

/// A fraction done in `[0, 1]`, cheap to clone and to update from any thread.
#[derive(Clone, Default)]
pub struct Progress(Arc<AtomicU32>);

/// Resolution of the stored fraction.
const SCALE: f32 = 1_000_000.0;

impl Progress {
    /// A new counter at 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the fraction done (clamped to `[0, 1]`; NaN counts as 0).
    pub fn set(&self, fraction: f32) {
        let f = if fraction.is_nan() {
            0.0
        } else {
            fraction.clamp(0.0, 1.0)
        };
        self.0.store((f * SCALE) as u32, Ordering::Relaxed);
    }

    /// The fraction done, `[0, 1]`.
    pub fn get(&self) -> f32 {
        self.0.load(Ordering::Relaxed) as f32 / SCALE
    }
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Progress({:.3})", self.get())
    }
}

/// A reader that reports the bytes it has passed on as a fraction of `total`.
pub struct ProgressReader<R> {
    inner: R,
    read: u64,
    total: u64,
    progress: Option<Progress>,
}

impl<R: Read> ProgressReader<R> {
    /// Wraps `inner`, whose whole length is `total` bytes.
    pub fn new(inner: R, total: u64, progress: Option<Progress>) -> Self {
        ProgressReader {
            inner,
            read: 0,
            total: total.max(1),
            progress,
        }
    }
}

impl<R: Read> Read for ProgressReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read += n as u64;
        if let Some(p) = &self.progress {
            p.set(self.read as f32 / self.total as f32);
        }
        Ok(n)
    }
}

/// Reads the whole file at `path`, reporting the bytes read to `progress`.
pub fn read_file(path: &Path, progress: Option<&Progress>) -> Result<Vec<u8>> {
    let Some(p) = progress else {
        return std::fs::read(path).map_err(|e| Error::io(path, e));
    };
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let mut out = Vec::with_capacity(len as usize);
    ProgressReader::new(file, len, Some(p.clone()))
        .read_to_end(&mut out)
        .map_err(|e| Error::io(path, e))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reader_reports_the_fraction_it_has_read() {
        let p = Progress::new();
        let data = vec![7u8; 1000];
        let mut r = ProgressReader::new(&data[..], 1000, Some(p.clone()));
        let mut buf = [0u8; 250];
        r.read_exact(&mut buf).unwrap();
        assert!((p.get() - 0.25).abs() < 1e-6);
        std::io::copy(&mut r, &mut std::io::sink()).unwrap();
        assert_eq!(p.get(), 1.0);
        p.set(f32::NAN);
        assert_eq!(p.get(), 0.0);
        p.set(7.0);
        assert_eq!(p.get(), 1.0);
    }
}
