//! Shared flight helpers of the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle, VehicleState};
use fls_sim::{SimConfig, SimVehicle};
use nalgebra::{Point3, Vector3};

/// Setpoint rate of the reference controller, Hz.
pub const SETPOINT_HZ: f64 = 30.0;

/// Arms in GUIDED once the estimate is healthy and takes off to 1 m; returns at `t = 7 s` with
/// the vehicle hovering at (0, 0, −1).
pub fn airborne(config: SimConfig) -> SimVehicle {
    let mut v = SimVehicle::new(config).unwrap();
    v.set_mode(FlightMode::Guided).unwrap();
    let mut t = 0.0;
    while v.arm().is_err() {
        t += 0.05;
        v.wait_until(t).unwrap();
        assert!(t < 2.0, "estimate never became healthy");
    }
    v.takeoff(1.0).unwrap();
    v.wait_until(7.0).unwrap();
    v
}

/// One recorded sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    pub truth: Point3<f64>,
    pub setpoint: Point3<f64>,
    pub battery_v: f64,
    pub throttle: f64,
}

/// Streams `path(t − t0)` (position, velocity) at 30 Hz for `duration_s` and records every
/// setpoint period.
pub fn stream<F>(v: &mut SimVehicle, duration_s: f64, mut path: F) -> Vec<Sample>
where
    F: FnMut(f64) -> (Point3<f64>, Vector3<f64>),
{
    stream_with_accel(v, duration_s, |t| {
        let (p, vel) = path(t);
        (p, vel, None)
    })
}

/// As [`stream`], with an optional acceleration feed-forward per setpoint.
pub fn stream_with_accel<F>(v: &mut SimVehicle, duration_s: f64, mut path: F) -> Vec<Sample>
where
    F: FnMut(f64) -> (Point3<f64>, Vector3<f64>, Option<Vector3<f64>>),
{
    let t0 = v.time_s();
    let n = (duration_s * SETPOINT_HZ).round() as usize;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let tau = k as f64 / SETPOINT_HZ;
        let (p, vel, acceleration_mps2) = path(tau);
        v.send_setpoint(&NedSetpoint { position_m: p, velocity_mps: vel, acceleration_mps2 }).unwrap();
        v.wait_until(t0 + tau + 1.0 / SETPOINT_HZ).unwrap();
        let s: VehicleState = v.state().unwrap();
        out.push(Sample {
            t_s: s.time_s,
            truth: s.true_position_ned_m.unwrap(),
            setpoint: p,
            battery_v: s.battery_v,
            throttle: v.fc_telemetry().throttle,
        });
    }
    out
}

/// Lands and waits for the disarm; returns the time it took.
pub fn land(v: &mut SimVehicle) -> f64 {
    let t0 = v.time_s();
    v.land().unwrap();
    let mut t = t0;
    while v.state().unwrap().armed {
        t += 0.1;
        v.wait_until(t).unwrap();
        assert!(t - t0 < 30.0, "did not land");
    }
    t - t0
}

/// A hover point streamed as a constant setpoint.
pub fn hold(p: Point3<f64>) -> impl FnMut(f64) -> (Point3<f64>, Vector3<f64>) {
    move |_| (p, Vector3::zeros())
}
