//! Position estimates for the ODOMETRY forwarder: the [`PositionSource`] trait and the reference
//! localizer's shared-memory record ([`ShmSource`]). The 120 Hz forwarder thread itself is part of
//! the MAVLink vehicle (`mavlink_vehicle::forwarder`).
//!
//! ArduPilot takes ExternalNav ODOMETRY only with `frame_id = MAV_FRAME_LOCAL_FRD` and
//! `child_frame_id = MAV_FRAME_BODY_FRD`, the velocity in the body frame
//! (<https://ardupilot.org/dev/docs/mavlink-odometry.html>; shared/reference/ardupilot/NOTES.md).

use std::time::Instant;

use fls_core::frames::ned_from_localizer_record;
use nalgebra::{Point3, Vector3};

/// One position estimate of a [`PositionSource`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionSample {
    /// Position, NED, m (after the DESIGN §2 conversion).
    pub position_ned_m: Point3<f64>,
    /// The source's time stamp, s, when it has one.
    pub timestamp_s: Option<f64>,
    /// The source's own velocity estimate, NED, m/s (e.g. its Kalman filter's), when it has one;
    /// without it ODOMETRY carries the reference's low-passed finite difference of positions.
    pub velocity_ned_mps: Option<Vector3<f64>>,
}

/// The flight controller's attitude, from its ATTITUDE message: the body's roll, pitch and yaw in
/// its local NED frame, radians, and when it arrived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FcAttitude {
    /// Roll, rad (right wing down positive).
    pub roll_rad: f64,
    /// Pitch, rad (nose up positive).
    pub pitch_rad: f64,
    /// Yaw, rad (from north, clockwise seen from above).
    pub yaw_rad: f64,
    /// When the message was received.
    pub received: Instant,
}

/// Where the position estimates that are forwarded as ODOMETRY come from.
pub trait PositionSource: Send {
    /// The newest valid estimate if it is new since the last call, else `None`.
    fn poll(&mut self) -> Option<PositionSample>;

    /// The flight controller's newest attitude (`None` before its first ATTITUDE), handed over by
    /// the forwarder just before every [`PositionSource::poll`]. A camera source uses it as the
    /// localizer's roll/pitch prior; the default ignores it.
    fn observe_attitude(&mut self, _attitude: Option<FcAttitude>) {}
}

/// The reference localizer's shared-memory record (DESIGN §3) read from a file, converted with
/// `ned_from_localizer_record` (DESIGN §2). A record counts as new when its bytes changed.
#[derive(Debug)]
pub struct ShmSource {
    path: std::path::PathBuf,
    last: Vec<u8>,
}

impl ShmSource {
    /// A source reading `path` (e.g. `/dev/shm/pos_shared_mem`).
    pub fn new(path: impl Into<std::path::PathBuf>) -> Self {
        Self { path: path.into(), last: Vec::new() }
    }
}

impl PositionSource for ShmSource {
    fn poll(&mut self) -> Option<PositionSample> {
        let bytes = std::fs::read(&self.path).ok()?;
        if bytes == self.last {
            return None;
        }
        self.last = bytes;
        let rec = fls_core::shm::decode_record(&self.last)?;
        if !rec.valid || !rec.xyz_m.iter().all(|v| v.is_finite()) {
            return None;
        }
        let xyz = Vector3::new(f64::from(rec.xyz_m[0]), f64::from(rec.xyz_m[1]), f64::from(rec.xyz_m[2]));
        Some(PositionSample {
            position_ned_m: Point3::from(ned_from_localizer_record(&xyz)),
            timestamp_s: rec.timestamp_s,
            velocity_ned_mps: None,
        })
    }
}

/// ODOMETRY.quality of a valid estimate, percent.
pub const ODOMETRY_QUALITY_VALID: i8 = 100;
/// A gap between two forwarded estimates longer than this, s, counts as a reset of the localizer
/// (ODOMETRY.reset_counter goes up by one).
pub const ODOMETRY_RESET_GAP_S: f64 = 0.5;
