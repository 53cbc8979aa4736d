//! fls-lab: the experiments. An [`Experiment`] is the paper's whole experiment for a set of
//! letters — planned with the paper's per-letter settings ([`planning`]), flown in the simulator
//! by the same mission code that flies the real drone, logged, measured (Δ_Traj), read as a
//! viewer would ([`reading`]) and pictured — into a run folder that no other run shares
//! ([`files::new_run_folder`]), with one typed summary per letter (`fls_offboard::summary`) and
//! one per run. [`export`] is `fls export`: a trajectory's or a flight's pictures, animations and
//! files for other tools; [`measuring`] is `fls metric`'s measurement of a log file against a
//! trajectory file.
//!
//! ```no_run
//! use fls_lab::{Experiment, FleetRequest, PlanRequest};
//! # fn main() -> fls_lab::Result<()> {
//! let experiment = Experiment {
//!     letters: "N".into(),
//!     repeat: 3,
//!     seed: 1,
//!     localization: Some(fls_offboard::Localization::Truth),
//!     marker_side_m: 0.04,
//!     map: None,
//!     attitude_error_deg: 0.3,
//!     pipeline: fls_offboard::Pipeline::Fls,
//!     levers: fls_offboard::tracking::Levers::DEFAULT.into(),
//!     planner: PlanRequest::default(),
//!     initial_battery_v: None,
//!     localization_blackout: None,
//!     disturbances: true,
//!     params: fls_core::params::Params::fls_default(),
//!     volume: fls_offboard::preflight::FlightVolume {
//!         takeoff_altitude_m: 1.0, max_altitude_m: 2.5, max_lateral_m: 1.5,
//!     },
//!     attribute: false,
//!     led: Default::default(),
//!     led_source: "--led-color/--led-brightness".into(),
//!     fleet: FleetRequest::default(),
//! };
//! let prepared = experiment.prepare()?; // every check and plan, before anything flies
//! let out = fls_lab::illuminate::output_folder(None)?;
//! let outcome = prepared.run(&out, &indicatif::ProgressBar::hidden())?;
//! print!("{}", outcome.markdown);
//! # Ok(()) }
//! ```
//!
//! It sits on top of the stages (core, mopl, metric, offboard, sim, render, legibility) and below
//! the `fls` binary only; it never prints or exits (warnings come back in [`RunOutcome`]).

#![deny(missing_docs)]

pub mod error;
pub mod export;
pub mod files;
pub mod fits;
mod fleet;
pub mod illuminate;
pub mod measuring;
pub mod planning;
pub mod reading;
pub mod report;
mod vehicle;

pub use error::{LabError, Result};
pub use fls_offboard::flight_record::Ending;
pub use illuminate::{Experiment, FleetRequest, FlsCount, Prepared, RunOutcome};
pub use planning::PlanRequest;
pub use report::RunRow;
