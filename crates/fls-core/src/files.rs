//! Run folders and atomic writes, for everything that records a run (`fls illuminate`, `fls fly`,
//! `fls sim serve`): every run gets its own folder, and a reader never sees a half-written file.

use std::path::{Path, PathBuf};

use crate::error::CoreError;

fn write_error(what: String) -> impl FnOnce(std::io::Error) -> CoreError {
    move |source| CoreError::Write { what, source }
}

/// A new folder `<root>/<prefix><UTC timestamp>`, or `…-2`, `…-3`, … when that exists: each run
/// gets its own folder, even two started in the same second (the folder is created here,
/// atomically, so two processes never both take one name).
pub fn new_run_folder(root: &Path, prefix: &str) -> Result<PathBuf, CoreError> {
    std::fs::create_dir_all(root).map_err(write_error(format!("creating {}", root.display())))?;
    let stamp = format!("{prefix}{}", chrono::Utc::now().format("%Y%m%dT%H%M%SZ"));
    for n in 1..10_000 {
        let dir = if n == 1 { root.join(&stamp) } else { root.join(format!("{stamp}-{n}")) };
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(write_error(format!("creating the output folder {}", dir.display()))(e)),
        }
    }
    Err(CoreError::Write {
        what: format!("{}: 10 000 runs in one second", root.display()),
        source: std::io::Error::new(std::io::ErrorKind::AlreadyExists, "name the output folder"),
    })
}

/// Writes `bytes` to `path` through a temporary file in the same folder, so a reader never sees a
/// half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CoreError> {
    let tmp =
        path.with_extension(format!("{}.tmp", path.extension().and_then(|e| e.to_str()).unwrap_or("out")));
    std::fs::write(&tmp, bytes).map_err(write_error(format!("writing {}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(write_error(format!(
        "renaming {} to {}",
        tmp.display(),
        path.display()
    )))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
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
    fn atomic_write_leaves_no_temporary_file_and_a_failed_write_is_not_bad_input() {
        let root = tempfile::tempdir().unwrap();
        let path = root.path().join("summary.json");
        write_atomic(&path, b"{}").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"{}");
        assert!(!root.path().join("summary.json.tmp").exists());
        let e = write_atomic(&root.path().join("missing/summary.json"), b"{}").unwrap_err();
        assert!(!e.is_bad_input() && e.to_string().starts_with("writing "), "{e}");
    }
}
