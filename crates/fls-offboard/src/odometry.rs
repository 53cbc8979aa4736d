//! Position estimates and their forwarding as ODOMETRY: the [`PositionSource`] trait, the
//! reference localizer's shared-memory record ([`ShmSource`]), and the 120 Hz forwarder thread of
//! [`crate::mavlink_vehicle::MavlinkVehicle`].
//!
//! ArduPilot takes ExternalNav ODOMETRY only with `frame_id = MAV_FRAME_LOCAL_FRD` and
//! `child_frame_id = MAV_FRAME_BODY_FRD`, the velocity in the body frame
//! (<https://ardupilot.org/dev/docs/mavlink-odometry.html>; shared/reference/ardupilot/NOTES.md).

use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use fls_core::frames::ned_from_localizer_record;
use mavlink::dialects::ardupilotmega::*;
use nalgebra::{Point3, Rotation3, Vector3};

use crate::mavlink_vehicle::{lock, sleep_until, Outbox, Telemetry};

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

/// Reads the source at `rate_hz` (tick k due k/rate after `start`, so the stream does not drift)
/// and sends every new valid estimate as ODOMETRY.
pub(crate) fn odometry_loop(
    mut source: Box<dyn PositionSource>,
    rate_hz: f64,
    start: Instant,
    outbox: &Outbox,
    telemetry: &Mutex<Telemetry>,
    stop: &AtomicBool,
) {
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let mut k: u32 = 0;
    let mut last: Option<(Point3<f64>, f64)> = None;
    let mut velocity = Vector3::zeros();
    let mut reset_counter = 0u8;
    let mut last_sent_s: Option<f64> = None;
    loop {
        k += 1;
        if !sleep_until(start + period * k, stop) {
            return;
        }
        let attitude = {
            let t = lock(telemetry);
            t.last_attitude.map(|received| FcAttitude {
                roll_rad: t.rpy_rad.x,
                pitch_rad: t.rpy_rad.y,
                yaw_rad: t.rpy_rad.z,
                received,
            })
        };
        source.observe_attitude(attitude);
        let Some(sample) = source.poll() else { continue };
        let now_s = start.elapsed().as_secs_f64();
        // After a gap the localizer may have re-acquired somewhere else: count a reset, so the
        // EKF takes the next position as a jump instead of fusing it as a fast motion
        // (ODOMETRY.reset_counter; AP_VisualOdom handles a change as a position reset).
        if last_sent_s.is_some_and(|t: f64| now_s - t > ODOMETRY_RESET_GAP_S) {
            reset_counter = reset_counter.wrapping_add(1);
            last = None;
            velocity = Vector3::zeros();
        }
        last_sent_s = Some(now_s);
        let t_s = sample.timestamp_s.unwrap_or(now_s);
        // The reference's velocity: a low-pass finite difference of the positions (DESIGN §2),
        // kept up to date even when the source has its own estimate (used instead, below).
        if let Some((p0, t0)) = last {
            let dt = t_s - t0;
            if dt > 1e-4 && dt < 0.5 {
                velocity = velocity * 0.6 + (sample.position_ned_m - p0) / dt * 0.4;
            }
        }
        last = Some((sample.position_ned_m, t_s));
        let velocity =
            sample.velocity_ned_mps.filter(|v| v.iter().all(|c| c.is_finite())).unwrap_or(velocity);
        let rpy = lock(telemetry).rpy_rad;
        let attitude = Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z);
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&attitude);
        // ODOMETRY's velocity is in the body frame (child_frame_id MAV_FRAME_BODY_FRD).
        let v_body = attitude.inverse() * velocity;
        let p = sample.position_ned_m;
        let mut pose_covariance = [0.0f32; 21];
        let mut velocity_covariance = [0.0f32; 21];
        // "If unknown, assign NaN value to first element in the array" (MAVLink ODOMETRY).
        pose_covariance[0] = f32::NAN;
        velocity_covariance[0] = f32::NAN;
        let msg = MavMessage::ODOMETRY(ODOMETRY_DATA {
            time_usec: (now_s * 1e6) as u64,
            x: p.x as f32,
            y: p.y as f32,
            z: p.z as f32,
            q: [q.w as f32, q.i as f32, q.j as f32, q.k as f32],
            vx: v_body.x as f32,
            vy: v_body.y as f32,
            vz: v_body.z as f32,
            rollspeed: f32::NAN,
            pitchspeed: f32::NAN,
            yawspeed: f32::NAN,
            pose_covariance,
            velocity_covariance,
            frame_id: MavFrame::MAV_FRAME_LOCAL_FRD,
            child_frame_id: MavFrame::MAV_FRAME_BODY_FRD,
            reset_counter,
            estimator_type: MavEstimatorType::MAV_ESTIMATOR_TYPE_VISION,
            // Only valid estimates are forwarded, so each is of full quality; ArduPilot ignores
            // ODOMETRY below VISO_QUAL_MIN (libraries/AP_VisualOdom/AP_VisualOdom_MAV.cpp), and
            // 0 would mean "unknown".
            quality: ODOMETRY_QUALITY_VALID,
        });
        if outbox.send("ODOMETRY", &msg).is_ok() {
            lock(telemetry).last_position_sent = Some(Instant::now());
        }
    }
}
