//! The shared vocabulary of fls.
//!
//! Every stage of the pipeline (planner, simulator, offboard controller, renderers, metric) speaks in
//! the types defined here, so that none of them depends on another's internals (DESIGN §1):
//!
//! - [`frames`]: the letter, vehicle (NED) and marker frames and the one function per conversion.
//! - [`trajectory`]: [`Trajectory`] (fragments of setpoints) and its file formats (reference JSON,
//!   animation JSON, CSV; DESIGN §3).
//! - [`flight_log`]: the flight log (`flight.csv`) and the motion-capture log (`vicon.json`).
//! - [`shm`]: the localizer's 40-byte shared-memory record (DESIGN §3), written by the simulator
//!   and the localizer, read by the offboard controller.
//! - [`vehicle`]: the small vehicle-command trait the mission runner flies against; the simulator
//!   implements it in process and the MAVLink link over a real connection.
//!
//! ```
//! use fls_core::frames::ned_from_letter;
//! use nalgebra::Point3;
//! let ned = ned_from_letter(&Point3::new(0.1, 0.0, 0.25), 1.0);
//! assert_eq!(ned, Point3::new(0.0, 0.1, -1.25));
//! ```
//!
//! This crate depends on no other fls crate and does no I/O beyond reading and writing its own file
//! formats through `std::io` readers and writers.
#![deny(missing_docs)]

pub mod ardupilot;
pub mod clock;
pub mod error;
pub mod files;
pub mod flight_log;
pub mod frames;
pub mod params;
pub mod shm;
pub mod trajectory;
pub mod vehicle;

pub use error::CoreError;

/// The largest magnitude any coordinate, velocity or acceleration an input may carry (m, m/s,
/// m/s²): no indoor drawing or flight is 10 km from its origin, and past that squared distances
/// lose their precision (1e308 overflows to infinity). Inputs beyond it are refused, naming the field.
pub const MAX_COORDINATE: f64 = 1.0e4;
pub use trajectory::{Fragment, SegmentState, Trajectory, TrajectoryMeta};
