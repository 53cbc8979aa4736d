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

#[cfg(test)]
mod tests {
    use super::*;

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
