//! The localizer's shared-memory record (DESIGN §3), the one the original `eye` program writes to
//! `/dev/shm/pos_shared_mem` and the original controller reads:
//!
//! ```text
//! struct { bool valid; float x, y, z, roll, pitch, yaw; double timestamp; }
//! byte 0 valid, bytes 1–3 padding, bytes 4–27 six little-endian f32, bytes 28–31 padding,
//! bytes 32–39 little-endian f64 timestamp (s): 40 bytes
//! ```
//!
//! The reference controller reads only the first 28 bytes, so [`ShmRecord::decode`] accepts 28
//! (timestamp absent) or 40. `x, y, z` is the marker's position in the camera frame (solvePnP's
//! `tvec`) — or, when the attitude is known, in the *levelled* camera frame, so the reference
//! controller's `(y, −x, −z)` conversion gives the true position (DESIGN §2;
//! [`record_xyz_from_pose`]). Roll, pitch, yaw are the camera's (dataset convention), radians.

use crate::error::{Result, VisionError};
use crate::localizer::{AttitudePrior, LocalizerOutput};
use crate::pose::attitude::tilt_rotation;
use crate::pose::Pose;
use nalgebra::Vector3;
use std::path::Path;

// The byte layout itself is fls-core's (the simulator writes it and the offboard controller reads
// it too); this module adds what only the localizer knows: records from poses, and files.
use fls_core::shm::LocalizerRecord;
pub use fls_core::shm::{DEFAULT_SHM_PATH, RECORD_LEN, RECORD_LEN_WITHOUT_TIMESTAMP};

/// One shared-memory record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShmRecord {
    /// Whether the position is valid.
    pub valid: bool,
    /// Marker position in the (levelled) camera frame, metres.
    pub xyz_m: [f32; 3],
    /// Camera roll, pitch, yaw, radians.
    pub rpy_rad: [f32; 3],
    /// Time of the frame, seconds (any epoch the writer and reader agree on); `None` in a 28-byte record.
    pub timestamp_s: Option<f64>,
}

impl ShmRecord {
    /// An invalid record (all zero) with a timestamp.
    pub fn invalid(timestamp_s: f64) -> Self {
        ShmRecord { valid: false, xyz_m: [0.0; 3], rpy_rad: [0.0; 3], timestamp_s: Some(timestamp_s) }
    }

    /// The 40-byte encoding (a missing timestamp is written as 0).
    pub fn encode(&self) -> [u8; RECORD_LEN] {
        fls_core::shm::encode_record(&self.to_core())
    }

    /// As fls-core's record (its one encoding and writer).
    pub fn to_core(&self) -> LocalizerRecord {
        LocalizerRecord {
            valid: self.valid,
            xyz_m: self.xyz_m,
            rpy_rad: self.rpy_rad,
            timestamp_s: self.timestamp_s,
        }
    }

    /// Decodes the first 28 bytes, and the timestamp when 40 are given.
    pub fn decode(bytes: &[u8]) -> Result<Self> {
        let r = fls_core::shm::decode_record(bytes).ok_or_else(|| VisionError::InvalidSetting {
            field: "shm record",
            value: format!("{} bytes", bytes.len()),
            reason: format!("needs at least {RECORD_LEN_WITHOUT_TIMESTAMP}"),
        })?;
        Ok(ShmRecord { valid: r.valid, xyz_m: r.xyz_m, rpy_rad: r.rpy_rad, timestamp_s: r.timestamp_s })
    }

    /// The record for a localizer output. Non-finite numbers never make a valid record.
    pub fn from_output(out: &LocalizerOutput, prior: Option<AttitudePrior>, timestamp_s: f64) -> Self {
        let Some(pose) = out.pose.filter(|_| out.is_valid()) else { return Self::invalid(timestamp_s) };
        let xyz = record_xyz_from_pose(&pose, prior);
        let (r, p, y) = pose.camera_rpy_rad();
        let rec = ShmRecord {
            valid: true,
            xyz_m: [xyz.x as f32, xyz.y as f32, xyz.z as f32],
            rpy_rad: [r as f32, p as f32, y as f32],
            timestamp_s: Some(timestamp_s),
        };
        if rec.xyz_m.iter().chain(&rec.rpy_rad).all(|v| v.is_finite()) {
            rec
        } else {
            Self::invalid(timestamp_s)
        }
    }
}

/// The record's `x, y, z`: the marker origin in the camera frame (`tvec`), rotated into the
/// levelled camera frame (`Ry(pitch) Rx(roll) · tvec`) when the attitude is known. This is the
/// one place that conversion is made (DESIGN §2).
pub fn record_xyz_from_pose(pose: &Pose, attitude: Option<AttitudePrior>) -> Vector3<f64> {
    match attitude {
        Some(a) => tilt_rotation(a.roll_rad, a.pitch_rad) * pose.t_m,
        None => pose.t_m,
    }
}

/// Writes the record at the start of the file at `path` (created if missing), in place, so a
/// reader that has the file mapped sees the update.
pub fn write_record(path: &Path, rec: &ShmRecord) -> Result<()> {
    fls_core::shm::RecordWriter::new(path)
        .write(&rec.to_core())
        .map_err(|source| VisionError::Io { path: path.to_path_buf(), source })
}

/// Reads the record at `path` (28 or more bytes).
pub fn read_record(path: &Path) -> Result<ShmRecord> {
    let bytes = std::fs::read(path).map_err(|source| VisionError::Io { path: path.to_path_buf(), source })?;
    ShmRecord::decode(&bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_matches_the_c_struct() {
        let rec = ShmRecord {
            valid: true,
            xyz_m: [1.0, -2.0, 3.5],
            rpy_rad: [0.1, 0.2, 0.3],
            timestamp_s: Some(12.25),
        };
        let b = rec.encode();
        assert_eq!(b.len(), 40);
        assert_eq!(b[0], 1);
        assert_eq!(&b[1..4], &[0, 0, 0]);
        assert_eq!(&b[4..8], &1.0f32.to_le_bytes());
        assert_eq!(&b[8..12], &(-2.0f32).to_le_bytes());
        assert_eq!(&b[24..28], &0.3f32.to_le_bytes());
        assert_eq!(&b[32..40], &12.25f64.to_le_bytes());
        assert_eq!(ShmRecord::decode(&b).unwrap(), rec);
        let short = ShmRecord::decode(&b[..28]).unwrap();
        assert_eq!(short.timestamp_s, None);
        assert_eq!(short.xyz_m, rec.xyz_m);
        assert!(ShmRecord::decode(&b[..27]).is_err());
    }

    #[test]
    fn levelled_record_gives_the_true_position_through_the_reference_conversion() {
        // A camera tilted 5° in roll, 3° in pitch, yaw 0, 1 m above the marker centre, 0.1 m
        // east: the record in the levelled frame is what a level camera would see.
        let (roll, pitch) = (5f64.to_radians(), 3f64.to_radians());
        let pose = Pose::from_camera(nalgebra::Point3::new(0.1, 0.0, -1.0), roll, pitch, 0.0);
        let xyz = record_xyz_from_pose(&pose, Some(AttitudePrior { roll_rad: roll, pitch_rad: pitch }));
        assert!((xyz - Vector3::new(-0.1, 0.0, 1.0)).norm() < 1e-12, "{xyz}");
        let raw = record_xyz_from_pose(&pose, None);
        assert!((raw - xyz).norm() > 0.05);
    }

    #[test]
    fn write_then_read() {
        let dir = std::env::temp_dir().join(format!("fls-vision-shm-{}", std::process::id()));
        let rec = ShmRecord::invalid(3.0);
        write_record(&dir, &rec).unwrap();
        assert_eq!(read_record(&dir).unwrap(), rec);
        let _ = std::fs::remove_file(&dir);
    }
}
