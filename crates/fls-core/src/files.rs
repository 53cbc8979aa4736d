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

/// The largest input file any command reads, bytes (64 MiB): a 30-minute flight log at 120 Hz is
/// about 32 MB, a letter's trajectory 50 kB. Larger files are refused before they are read, so a
/// mistaken or hostile input (a 2 GiB file, a device) cannot take the memory or the time.
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// Reads an input file whole, refusing before reading what cannot be one of ours: a path that is
/// not a regular file (a FIFO would block forever, /dev/zero never ends, a folder is no file) or a
/// file larger than [`MAX_INPUT_BYTES`]. The read itself stops at the limit too (a file that grows).
///
/// # Errors
/// [`CoreError::Io`] when the file cannot be opened or read, [`CoreError::Input`] for the refusals.
pub fn read_input(path: &Path) -> Result<Vec<u8>, CoreError> {
    use std::io::Read as _;
    let io = |source| CoreError::Io { path: path.to_path_buf(), source };
    let meta = std::fs::metadata(path).map_err(io)?;
    let refuse = |problem: String| CoreError::Input { path: path.to_path_buf(), problem };
    if !meta.is_file() {
        let kind = if meta.is_dir() { "a folder" } else { "not a regular file (a FIFO, socket or device)" };
        return Err(refuse(format!("is {kind}; give a file")));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(refuse(format!(
            "is {:.1} MiB, over the {} MiB an input may have",
            meta.len() as f64 / 1048576.0,
            MAX_INPUT_BYTES / 1048576
        )));
    }
    // Opened without blocking in case it became a FIFO since the check; read at most the limit.
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(refuse(format!(
            "grew past the {} MiB an input may have while read",
            MAX_INPUT_BYTES / 1048576
        )));
    }
    Ok(bytes)
}

/// [`read_input`] as UTF-8 text.
///
/// # Errors
/// [`read_input`]'s, and [`CoreError::Input`] for bytes that are not UTF-8 (naming where).
pub fn read_input_string(path: &Path) -> Result<String, CoreError> {
    String::from_utf8(read_input(path)?).map_err(|e| CoreError::Input {
        path: path.to_path_buf(),
        problem: format!("is not UTF-8 text (byte {} is not)", e.utf8_error().valid_up_to()),
    })
}

/// A file written through a temporary one beside it and renamed into place by [`AtomicFile::commit`]:
/// a command that fails half-way (a bad frame in the middle of `fls localize -o`) leaves nothing at
/// the path, and dropping it uncommitted removes the temporary file.
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<std::fs::File>,
}

impl AtomicFile {
    /// Starts writing `path` (its temporary file created now).
    ///
    /// # Errors
    /// [`CoreError::Write`] when the temporary file cannot be created.
    pub fn create(path: &Path) -> Result<Self, CoreError> {
        let tmp = path
            .with_extension(format!("{}.tmp", path.extension().and_then(|e| e.to_str()).unwrap_or("out")));
        let file = std::fs::File::create(&tmp).map_err(write_error(format!("creating {}", tmp.display())))?;
        Ok(Self { path: path.to_path_buf(), tmp, file: Some(file) })
    }

    /// Flushes and renames the file into place.
    ///
    /// # Errors
    /// [`CoreError::Write`] when the data cannot be synced or the rename fails.
    pub fn commit(mut self) -> Result<(), CoreError> {
        if let Some(f) = self.file.take() {
            f.sync_all().map_err(write_error(format!("writing {}", self.tmp.display())))?;
        }
        std::fs::rename(&self.tmp, &self.path).map_err(write_error(format!(
            "renaming {} to {}",
            self.tmp.display(),
            self.path.display()
        )))
    }
}

impl std::io::Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("written after commit")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().map_or(Ok(()), std::io::Write::flush)
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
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
    fn an_atomic_file_appears_only_when_committed() {
        use std::io::Write as _;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.jsonl");
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"half").unwrap();
        drop(f);
        assert!(!path.exists() && std::fs::read_dir(dir.path()).unwrap().next().is_none(), "left a file");
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"whole").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"whole");
    }

    #[test]
    fn inputs_that_cannot_be_ours_are_refused_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_input(Path::new("/dev/zero")).unwrap_err();
        assert!(matches!(e, CoreError::Input { .. }) && e.to_string().contains("not a regular file"), "{e}");
        assert!(e.is_bad_input());
        assert!(read_input(dir.path()).unwrap_err().to_string().contains("a folder"));
        let big = dir.path().join("big.csv");
        let f = std::fs::File::create(&big).unwrap();
        f.set_len(MAX_INPUT_BYTES + 1).unwrap(); // sparse: nothing written
        let e = read_input(&big).unwrap_err().to_string();
        assert!(e.contains("64.0 MiB") && e.contains("over the 64 MiB"), "{e}");
        let bad = dir.path().join("latin1.json");
        std::fs::write(&bad, b"{\"a\": \"\xe9\"}").unwrap();
        assert!(read_input_string(&bad).unwrap_err().to_string().contains("not UTF-8 text (byte 7"));
        std::fs::write(&bad, b"ok").unwrap();
        assert_eq!(read_input_string(&bad).unwrap(), "ok");
    }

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
