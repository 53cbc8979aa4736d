//! Run folders and atomic writes (fls-core's, with this crate's error).

use std::path::{Path, PathBuf};

use crate::error::{Result, StepContext};

/// A new run folder `<root>/<prefix><UTC timestamp>` (`-2`, `-3` … when taken):
/// [`fls_core::files::new_run_folder`].
pub fn new_run_folder(root: &Path, prefix: &str) -> Result<PathBuf> {
    Ok(fls_core::files::new_run_folder(root, prefix)?)
}

/// Writes through a temporary file: [`fls_core::files::write_atomic`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(fls_core::files::write_atomic(path, bytes)?)
}

/// Creates `dir` and its parents.
pub(crate) fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).step(|| format!("creating {}", dir.display()))
}
