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
