//! The simulated FLS: quadrotor physics, an ArduCopter-style flight controller driven by the real
//! parameter file, an external position source, and [`SimVehicle`], which puts them behind
//! `fls_core::vehicle::Vehicle` so the mission runner flies the simulator exactly as it flies the
//! drone.
//!
//! - [`params`]: QGroundControl parameter files ([`Params`], fls-core's); the FLS v5.3 file is embedded.
//! - [`physics`]: 6-DoF rigid body, motors with lag and the thrust curve, drag, ground contact.
//! - [`battery`]: 2S LiPo with sag under load and drain.
//! - [`disturbance`]: seeded gusts, turbulence and IMU noise.
//! - [`control`]: ArduPilot's square-root controller, kinematic shapers and PIDs.
//! - [`estimator`]: the flight controller's position estimate (complementary filter, delayed fixes).
//! - [`flight_controller`]: the cascade, the modes, the mixer.
//! - [`localization`]: the [`LocalizationSource`] trait and [`TruthWithNoise`].
//! - [`camera_loop`]: [`CameraLocalization`], the camera in the loop (rendered frames → `fls-vision`).
//! - [`vehicle`]: [`SimVehicle`], [`SimConfig`], [`VehicleLimits`].
//!
//! ```
//! use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
//! use fls_sim::{SimConfig, SimVehicle};
//! use nalgebra::{Point3, Vector3};
//!
//! let mut v = SimVehicle::new(SimConfig { seed: 7, ..SimConfig::default() })?;
//! v.set_mode(FlightMode::Guided)?;
//! v.wait_until(0.5)?; // let the position estimate become healthy
//! v.arm()?;
//! v.takeoff(1.0)?;
//! v.wait_until(6.0)?;
//! let s = v.state()?;
//! assert!((s.true_position_ned_m.unwrap().z + 1.0).abs() < 0.05);
//! v.send_setpoint(&NedSetpoint { position_m: Point3::new(0.0, 0.2, -1.0), velocity_mps: Vector3::zeros(), acceleration_mps2: None })?;
//! v.wait_until(9.0)?;
//! v.land()?;
//! v.wait_until(20.0)?;
//! assert!(!v.state()?.armed);
//! # Ok::<(), fls_sim::SimError>(())
//! ```
//!
//! Everything is deterministic for a given [`SimConfig::seed`]: time advances only when the
//! caller steps, and every random process draws from its own seeded `ChaCha8` stream. This crate
//! depends only on `fls-core` and `fls-vision` (the drone's own localizer, for the camera loop)
//! among the fls crates, never on `fls-offboard`; it does no I/O (the parameter file is parsed
//! from a string).
#![deny(missing_docs)]
// Tests may unwrap: a failed unwrap is a failed test.
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod battery;
pub mod camera_loop;
pub mod control;
pub mod disturbance;
pub mod error;
pub mod estimator;
pub mod flight_controller;
pub mod localization;
pub mod mavlink_server;
pub use fls_core::params;
/// The marker map a camera loop may localize over (`CameraLoopConfig::map`).
pub use fls_vision::MarkerMap;
pub mod physics;
pub mod vehicle;

pub use camera_loop::{CameraLocalization, CameraLoopConfig, CameraLoopStats};
pub use error::SimError;
pub use localization::{LocalizationNoise, LocalizationSource, PositionFix, TruthSample, TruthWithNoise};
pub use params::Params;
pub use vehicle::{
    hover_endurance_s, parse_blackout, parse_takeoff_spot, vehicle_limits, SimConfig, SimVehicle,
    VehicleLimits,
};
