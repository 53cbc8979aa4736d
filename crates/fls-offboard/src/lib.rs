//! The offboard side of fls: what the companion computer does to fly a letter.
//!
//! - [`mission`]: the mission runner — the reference flight procedure of DESIGN §5 (GUIDED, arm,
//!   take off, approach, hold, `repeat` passes with the LED on in lit fragments, return, land) and
//!   its failsafes (battery, localization, operator interrupt, timeouts), written against the
//!   [`fls_core::vehicle::Vehicle`] trait so the simulator and a real MAVLink link fly the same code.
//!   It logs the flight (`flight.csv` rows) at ≥ 100 Hz.
//! - [`summary`]: the per-letter `summary.json` (DESIGN §3) from a mission report.
//! - [`budget`]: the link budget: every stream in bytes on the wire, chosen to fit a serial link.
//! - [`doctor`]: the preflight check of `fls doctor`: flight controller, ExternalNav parameters,
//!   link budget, localizer record, battery, one pass/fail row each.
//! - [`fc_fence`]: the flight controller's geofence (ArduCopter's circle and ceiling) from the
//!   flight's box, set for a flight and put back after it.
//! - [`link`]: MAVLink transports (`serial:`, `udpin:`, `udpout:`, `tcp:`), MAVLink 2 framing, `.tlog`.
//! - [`mavlink_vehicle`]: [`MavlinkVehicle`](mavlink_vehicle::MavlinkVehicle), the
//!   [`Vehicle`](fls_core::vehicle::Vehicle) implementation over a real link, and the ODOMETRY
//!   forwarding from a position source.
//! - [`led`]: the LED trait, a logging LED, the WS2812-over-SPI encoding, and
//!   [`LedPlan`](led::LedPlan), the colour and brightness of each lit fragment.
//! - [`camera_source`]: [`CameraSource`](camera_source::CameraSource), the live camera localizer
//!   (`fls-vision` on any frame source, with the flight controller's attitude as the prior) as a
//!   position source for the ODOMETRY forwarding.
//!
//! ```no_run
//! use fls_offboard::mission::{MissionConfig, MissionRunner};
//! # fn fly<V: fls_core::vehicle::Vehicle>(vehicle: &mut V, trajectory: &fls_core::Trajectory) {
//! let report = MissionRunner::new(MissionConfig::default()).fly(vehicle, trajectory).unwrap();
//! println!("landed: {}, failsafe: {:?}", report.landed, report.failsafe.map(|f| f.as_str()));
//! # }
//! ```
//!
//! Depends on `fls-core`, `fls-metric` and `fls-vision` only among the fls crates (DESIGN §1);
//! never prints or exits. The mission runner reads no clock (time is the vehicle's); the MAVLink
//! vehicle's clock is a monotonic `Instant`.
#![deny(missing_docs)]

pub mod budget;
pub mod camera_source;
pub mod doctor;
pub mod error;
pub mod fc_fence;
pub mod fleet;
pub mod flight_record;
mod gate;
pub mod led;
pub mod led_plan_file;
pub mod link;
pub mod mavlink_vehicle;
pub mod mission;
pub mod odometry;
pub mod preflight;
pub mod sortie;
pub mod sources;
pub mod summary;
pub mod tracking;

pub use error::OffboardError;
pub use fleet::{fly_fleet, fly_together, FleetReport};
pub use mission::{fly_mission, Failsafe, MissionConfig, MissionReport, MissionRunner};
pub use summary::{
    summarize, LegibilityScore, Localization, Pipeline, RunContext, RunSummary, ScoredChar, ScoredGlyph,
};
