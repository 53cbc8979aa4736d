//! The localizer's shared-memory record (DESIGN §3) as bytes: the simulator's virtual localizer
//! writes it, the offboard controller reads it and the vision crate's `fls_vision::shm` builds its
//! records from poses on top of this encoding, so the layout lives here, once.
//!
//! ```text
//! struct { bool valid; float x, y, z, roll, pitch, yaw; double timestamp; }
//! byte 0 valid, bytes 4–27 six little-endian f32, bytes 32–39 little-endian f64 timestamp: 40 bytes
//! ```

/// Size of the full record, bytes.
pub const RECORD_LEN: usize = 40;
/// Bytes the reference controller reads (no timestamp).
pub const RECORD_LEN_WITHOUT_TIMESTAMP: usize = 28;
/// Where the reference programs share the record.
pub const DEFAULT_SHM_PATH: &str = "/dev/shm/pos_shared_mem";

/// One record: validity, the marker in the (levelled) camera frame, the camera's roll/pitch/yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalizerRecord {
    /// Whether the position is valid.
    pub valid: bool,
    /// Marker position in the levelled camera frame, m.
    pub xyz_m: [f32; 3],
    /// Camera roll, pitch, yaw, rad.
    pub rpy_rad: [f32; 3],
    /// Time of the frame, s; `None` in a 28-byte record.
    pub timestamp_s: Option<f64>,
}

/// The 40-byte encoding (a missing timestamp is written as 0).
pub fn encode_record(rec: &LocalizerRecord) -> [u8; RECORD_LEN] {
    let mut b = [0u8; RECORD_LEN];
    b[0] = u8::from(rec.valid);
    for (i, v) in rec.xyz_m.iter().chain(&rec.rpy_rad).enumerate() {
        b[4 + 4 * i..8 + 4 * i].copy_from_slice(&v.to_le_bytes());
    }
    b[32..40].copy_from_slice(&rec.timestamp_s.unwrap_or(0.0).to_le_bytes());
    b
}

/// Decodes the first 28 bytes, and the timestamp when 40 are given; `None` when shorter than 28.
pub fn decode_record(bytes: &[u8]) -> Option<LocalizerRecord> {
    if bytes.len() < RECORD_LEN_WITHOUT_TIMESTAMP {
        return None;
    }
    let f = |i: usize| {
        let o = 4 + 4 * i;
        f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]])
    };
    let timestamp_s = (bytes.len() >= RECORD_LEN).then(|| {
        let mut t = [0u8; 8];
        t.copy_from_slice(&bytes[32..40]);
        f64::from_le_bytes(t)
    });
    Some(LocalizerRecord {
        valid: bytes[0] != 0,
        xyz_m: [f(0), f(1), f(2)],
        rpy_rad: [f(3), f(4), f(5)],
        timestamp_s,
    })
}

/// Writes records in place at the start of a file (created when missing), keeping the file open
/// between records, so a reader that has it mapped sees each update: the one writer of the record,
/// for the localizer (`fls localize --shm`) and the simulator's virtual localizer alike.
#[derive(Debug)]
pub struct RecordWriter {
    path: std::path::PathBuf,
    file: Option<std::fs::File>,
}

impl RecordWriter {
    /// A writer of the record at `path` (opened at the first write).
    pub fn new(path: impl Into<std::path::PathBuf>) -> Self {
        Self { path: path.into(), file: None }
    }

    /// Where the record is.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    /// Writes `rec` (all 40 bytes) over the previous record.
    ///
    /// # Errors
    /// Opening or writing the file.
    pub fn write(&mut self, rec: &LocalizerRecord) -> std::io::Result<()> {
        use std::io::{Seek, SeekFrom, Write};
        let file = match &mut self.file {
            Some(f) => f,
            None => self.file.insert(
                std::fs::OpenOptions::new().create(true).truncate(false).write(true).open(&self.path)?,
            ),
        };
        file.seek(SeekFrom::Start(0))?;
        file.write_all(&encode_record(rec))
    }
}

/// The one-writer lock of a record: a file `<record>.lock` beside it (the record keeps the
/// reference's 40-byte layout, which the reference controller reads), held with an exclusive
/// advisory lock (`flock`) for as long as the writer runs. The operating system drops the lock
/// when the writer's process ends, however it ends, so a stale lock file never blocks the next
/// writer. The file holds the holder's process id and what it is, for the refusal's message.
#[derive(Debug)]
pub struct WriterLock {
    _file: std::fs::File,
    path: std::path::PathBuf,
}

/// Why a record's writer lock could not be taken.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LockError {
    /// Another writer holds it.
    #[error("the localizer record {record} already has a writer ({holder}; its lock {lock}): two writers would mix two vehicles' positions; stop it or give this one another record")]
    Held {
        /// The record.
        record: std::path::PathBuf,
        /// The lock file.
        lock: std::path::PathBuf,
        /// What the lock file says of its holder.
        holder: String,
    },
    /// The lock file could not be opened or written.
    #[error("the localizer record's lock {path}: {source}")]
    Io {
        /// The lock file.
        path: std::path::PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
}

impl WriterLock {
    /// The lock file of the record at `record`.
    pub fn path_for(record: &std::path::Path) -> std::path::PathBuf {
        let mut name = record.as_os_str().to_owned();
        name.push(".lock");
        name.into()
    }

    /// Takes the lock of the record at `record` for `who` (e.g. `fls sim serve`), or says who
    /// holds it.
    ///
    /// # Errors
    /// [`LockError::Held`] naming the record and the other writer; [`LockError::Io`].
    pub fn acquire(record: &std::path::Path, who: &str) -> Result<Self, LockError> {
        use std::io::{Read, Seek, SeekFrom, Write};
        let path = Self::path_for(record);
        let io = |source| LockError::Io { path: path.clone(), source };
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim();
                return Err(LockError::Held {
                    record: record.to_path_buf(),
                    lock: path.clone(),
                    holder: if holder.is_empty() {
                        "a process that has not said who it is".into()
                    } else {
                        holder.into()
                    },
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        file.set_len(0).and_then(|()| file.seek(SeekFrom::Start(0))).map_err(io)?;
        writeln!(file, "pid {}: {who}", std::process::id()).and_then(|()| file.flush()).map_err(io)?;
        Ok(Self { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }
}

/// Who writes the record at `record` now, if anyone: what its lock file says, while the lock is
/// held (`fls doctor`: "the localizer record's writer alive").
///
/// # Errors
/// The lock file exists but cannot be read or tested.
pub fn current_writer(record: &std::path::Path) -> std::io::Result<Option<String>> {
    let path = WriterLock::path_for(record);
    let file = match std::fs::File::open(&path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    match file.try_lock_shared() {
        // Nobody holds it: a lock file left by a writer that has ended.
        Ok(()) => Ok(None),
        Err(std::fs::TryLockError::WouldBlock) => {
            Ok(Some(std::fs::read_to_string(&path).unwrap_or_default().trim().to_string()))
        }
        Err(std::fs::TryLockError::Error(e)) => Err(e),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_writer_overwrites_the_record_in_place() {
        let dir = std::env::temp_dir().join(format!("fls-core-shm-{}", std::process::id()));
        let mut w = RecordWriter::new(&dir);
        let rec = |x: f32| LocalizerRecord {
            valid: true,
            xyz_m: [x, 0.0, 0.0],
            rpy_rad: [0.0; 3],
            timestamp_s: Some(1.0),
        };
        w.write(&rec(1.0)).unwrap();
        w.write(&rec(2.0)).unwrap();
        let bytes = std::fs::read(w.path()).unwrap();
        assert_eq!(bytes.len(), RECORD_LEN);
        assert_eq!(decode_record(&bytes).unwrap(), rec(2.0));
        let _ = std::fs::remove_file(&dir);
    }

    #[test]
    fn a_second_writer_is_refused_naming_the_record_and_the_first() {
        let record = std::env::temp_dir().join(format!("fls-core-lock-{}", std::process::id()));
        assert_eq!(current_writer(&record).unwrap(), None);
        let first = WriterLock::acquire(&record, "fls sim serve").unwrap();
        let e = WriterLock::acquire(&record, "fls localize").unwrap_err().to_string();
        assert!(e.contains(&record.display().to_string()), "{e}");
        assert!(e.contains(&format!("pid {}: fls sim serve", std::process::id())), "{e}");
        let writer = current_writer(&record).unwrap().unwrap();
        assert!(writer.ends_with("fls sim serve"), "{writer}");
        drop(first);
        // Released with its holder: the next writer takes it, and says who it is.
        let second = WriterLock::acquire(&record, "fls localize").unwrap();
        assert!(current_writer(&record).unwrap().unwrap().ends_with("fls localize"));
        drop(second);
        assert_eq!(current_writer(&record).unwrap(), None);
        let _ = std::fs::remove_file(WriterLock::path_for(&record));
    }

    #[test]
    fn round_trip_and_layout() {
        let rec = LocalizerRecord {
            valid: true,
            xyz_m: [1.0, -2.0, 3.5],
            rpy_rad: [0.1, 0.2, 0.3],
            timestamp_s: Some(2.5),
        };
        let b = encode_record(&rec);
        assert_eq!(b[0], 1);
        assert_eq!(&b[8..12], &(-2.0f32).to_le_bytes());
        assert_eq!(&b[32..40], &2.5f64.to_le_bytes());
        assert_eq!(decode_record(&b), Some(rec));
        assert_eq!(decode_record(&b[..28]).map(|r| r.timestamp_s), Some(None));
        assert_eq!(decode_record(&b[..27]), None);
    }
}
