//! Files written whole or not at all: the bytes go to `NAME.partial` beside the target,
//! which is renamed into place only once it is complete, so a failed write never leaves
//! a half-written scene file, volume or sidecar.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Writes `bytes` to `path` + `.partial` and returns that name, for the caller to rename
/// (several files can then be renamed together once all are written); a failed write
/// removes what it left. Errors name `path`.
pub fn write_partial(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = PathBuf::from(tmp);
    if let Err(e) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(tmp)
}

/// Writes `bytes` as the whole of `path` through [`write_partial`].
pub fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = write_partial(path, bytes)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}
