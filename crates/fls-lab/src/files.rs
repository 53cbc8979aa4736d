//! Run folders and atomic writes: every run gets its own folder, and a reader never sees a
//! half-written file.

use std::path::{Path, PathBuf};

use crate::error::{LabError, Result, StepContext};

/// A new folder `<root>/<prefix><UTC timestamp>`, or `…-2`, `…-3`, … when that exists: each run
/// gets its own folder, even two started in the same second (the folder is created here,
/// atomically, so two processes never both take one name).
pub fn new_run_folder(root: &Path, prefix: &str) -> Result<PathBuf> {
    std::fs::create_dir_all(root).step(|| format!("creating {}", root.display()))?;
    let stamp = format!("{prefix}{}", chrono::Utc::now().format("%Y%m%dT%H%M%SZ"));
    for n in 1..10_000 {
        let dir = if n == 1 { root.join(&stamp) } else { root.join(format!("{stamp}-{n}")) };
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e).step(|| format!("creating the output folder {}", dir.display())),
        }
    }
    Err(LabError::Failed(format!("{}: 10 000 runs in one second; name the output folder", root.display())))
}

/// Writes `bytes` to `path` through a temporary file in the same folder, so a reader never sees a
/// half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp =
        path.with_extension(format!("{}.tmp", path.extension().and_then(|e| e.to_str()).unwrap_or("out")));
    std::fs::write(&tmp, bytes).step(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).step(|| format!("renaming {} to {}", tmp.display(), path.display()))
}

/// Creates `dir` and its parents.
pub(crate) fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).step(|| format!("creating {}", dir.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_folders_never_collide() {
        let root = tempfile::tempdir().unwrap();
        let dirs: Vec<PathBuf> = (0..3).map(|_| new_run_folder(root.path(), "").unwrap()).collect();
        assert!(dirs.iter().all(|d| d.is_dir()));
        assert_ne!(dirs[0], dirs[1]);
        assert_ne!(dirs[1], dirs[2]);
        assert_ne!(dirs[0], dirs[2]);
    }

    #[test]
    fn atomic_write_leaves_no_temporary_file() {
        let root = tempfile::tempdir().unwrap();
        let path = root.path().join("summary.json");
        write_atomic(&path, b"{}").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"{}");
        assert!(!root.path().join("summary.json.tmp").exists());
    }
}
