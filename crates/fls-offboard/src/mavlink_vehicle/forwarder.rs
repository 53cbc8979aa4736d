//! The position forwarder thread of [`super::MavlinkVehicle`]: reads a position source at 120 Hz
//! and sends every new valid estimate to the flight controller, as ODOMETRY or (on a link too slow
//! for it, `crate::budget`) VISION_POSITION_ESTIMATE, within the stream's byte budget.
//!
//! ArduPilot takes ExternalNav ODOMETRY only with `frame_id = MAV_FRAME_LOCAL_FRD` and
//! `child_frame_id = MAV_FRAME_BODY_FRD`, the velocity in the body frame
//! (<https://ardupilot.org/dev/docs/mavlink-odometry.html>).

use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use fls_mavlink::ardupilot::*;
use nalgebra::{Point3, Rotation3, Vector3};

use super::{lock, sleep_until, Outbox, Telemetry};
use crate::budget::{PositionMessage, PositionPacer};
use crate::odometry::{FcAttitude, PositionSource, ODOMETRY_QUALITY_VALID, ODOMETRY_RESET_GAP_S};

/// What the forwarder sends.
#[derive(Debug, Clone)]
pub(crate) struct PositionStream {
    /// Source reads a second.
    pub(crate) rate_hz: f64,
    /// The message.
    pub(crate) message: PositionMessage,
    /// The stream's byte budget, B/s (`None`: no limit).
    pub(crate) budget_bps: Option<f64>,
    /// Set when the source is not to be trusted any more: nothing more is sent.
    pub(crate) cut: std::sync::Arc<AtomicBool>,
}

/// Reads the source at the stream's rate (tick k due k/rate after `start`, so the stream does not
/// drift) and sends every new valid estimate that its byte budget admits.
pub(crate) fn odometry_loop(
    mut source: Box<dyn PositionSource>,
    stream: PositionStream,
    start: Instant,
    outbox: &Outbox,
    telemetry: &Mutex<Telemetry>,
    stop: &AtomicBool,
) {
    let period = Duration::from_secs_f64(1.0 / stream.rate_hz);
    let mut pacer = PositionPacer::new(stream.budget_bps);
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
        if stream.cut.load(std::sync::atomic::Ordering::SeqCst) {
            continue;
        }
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
        let time_usec = (now_s * 1e6) as u64;
        let (name, msg) = match stream.message {
            PositionMessage::Odometry => ("ODOMETRY", odometry(time_usec, p, q, v_body, reset_counter)),
            PositionMessage::VisionPositionEstimate => {
                // The attitude as Euler angles, the covariance unknown (zeros: ArduPilot then uses
                // VISO_POS_M_NSE, GCS_Common.cpp handle_common_vision_position_estimate_data).
                let msg = MavMessage::VISION_POSITION_ESTIMATE(VISION_POSITION_ESTIMATE_DATA {
                    usec: time_usec,
                    x: p.x as f32,
                    y: p.y as f32,
                    z: p.z as f32,
                    roll: rpy.x as f32,
                    pitch: rpy.y as f32,
                    yaw: rpy.z as f32,
                    covariance: [0.0; 21],
                    reset_counter,
                });
                ("VISION_POSITION_ESTIMATE", msg)
            }
        };
        // Only a link with a byte budget needs the frame's length (the header's fields do not
        // change it).
        if stream.budget_bps.is_some() {
            let bytes = crate::link::encode(fls_mavlink::MavHeader::default(), &msg).len();
            if !pacer.admit(bytes, now_s) {
                continue;
            }
        }
        if outbox.send(name, &msg).is_ok() {
            lock(telemetry).last_position_sent = Some(Instant::now());
        }
    }
}

/// ODOMETRY as ArduPilot takes it for ExternalNav: LOCAL_FRD / BODY_FRD, body-frame velocity.
fn odometry(
    time_usec: u64,
    p: Point3<f64>,
    q: nalgebra::UnitQuaternion<f64>,
    v_body: Vector3<f64>,
    reset_counter: u8,
) -> MavMessage {
    let mut pose_covariance = [0.0f32; 21];
    let mut velocity_covariance = [0.0f32; 21];
    // "If unknown, assign NaN value to first element in the array" (MAVLink ODOMETRY).
    pose_covariance[0] = f32::NAN;
    velocity_covariance[0] = f32::NAN;
    MavMessage::ODOMETRY(ODOMETRY_DATA {
        time_usec,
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
        // ODOMETRY below VISO_QUAL_MIN (libraries/AP_VisualOdom/AP_VisualOdom_MAV.cpp), and 0
        // would mean "unknown".
        quality: ODOMETRY_QUALITY_VALID,
    })
}
