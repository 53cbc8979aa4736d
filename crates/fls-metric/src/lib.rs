//! Δ_Traj, the trajectory error of a flown letter (DESIGN §6), and its variants.
//!
//! Given flown positions and the intended trajectory, both point sets are translated so their
//! centroids are at the origin; for each flown sample the distance to the nearest trajectory point
//! is taken (a KD-tree, [`kiddo`]); Δ_Traj is the root mean square of those distances.
//!
//! - [`delta_traj_mm`] / [`delta_traj_lit_mm`]: the two forms a run summary reports — the paper
//!   form (rows with `phase == trajectory` vs every setpoint) and the lit form (rows with `led == 1`
//!   vs the lit fragments' setpoints).
//! - [`compare`] → [`DeltaReport`]: every variant at once — Δ_Traj (flown → trajectory, to points or
//!   to the polyline, [`TargetShape`]), the reverse direction the reference script computes
//!   (trajectory → flown), the symmetric Chamfer distance and the Hausdorff distance.
//! - [`paper_form`], [`lit_form`], [`vicon_form`]: the sample selections of DESIGN §6 with a
//!   [`Window`]; [`FlownLog`] reads a `flight.csv` or a `vicon.json`.
//! - [`nearest`]: the exact nearest-point and nearest-polyline-point queries.
//!
//! ```
//! use fls_metric::{compare, DeltaOptions, TrajectoryTarget};
//! use nalgebra::{Point3, Vector3};
//! let plan: Vec<Point3<f64>> = (0..100).map(|i| Point3::new(i as f64 * 0.01, 0.0, 0.0)).collect();
//! // Flown 2 cm off everywhere: centroid alignment removes a pure shift.
//! let flown: Vec<Point3<f64>> = plan.iter().map(|p| p + Vector3::new(0.0, 0.02, 0.0)).collect();
//! let r = compare(&flown, &TrajectoryTarget::from_points(plan), &DeltaOptions::default()).unwrap();
//! assert!(r.delta_traj_m < 1e-12);
//! ```
//!
//! The derivations and the choice of each variant are in `docs/notes/delta_traj.md`. This crate
//! depends only on `fls-core`; it never prints, exits or opens files (callers pass bytes or rows).
#![deny(missing_docs)]

pub mod attribution;
pub mod delta;
pub mod error;
pub mod log;
pub mod nearest;
pub mod report;

pub use attribution::{ideal_tracker_rows, Attribution, Components};
pub use delta::{
    centroid, compare, delta_traj_points_m, flown_errors_m, rms, DeltaOptions, DeltaReport, TargetShape,
    TrajectoryTarget,
};
pub use error::MetricError;
pub use log::{
    delta_traj_lit_mm, delta_traj_mm, flown_positions, lit_form, paper_form, vicon_form, vicon_from_rows,
    vicon_positions, FlownLog, Samples, Window,
};
