//! MOPL, the FLS motion planner (paper §3).
//!
//! Strokes of control points become a [`WritingPath`] of lit, dark and return segments, each
//! smoothed into a line or an interpolating B-spline; each segment is sampled into a trajectory
//! fragment of setpoints every τ = 1/fps under a speed/acceleration profile ([`Profile`]).
//!
//! - [`letters`]: the 26 built-in letters and user strokes files.
//! - [`text`]: a text as one drawing (the paper's capitals and a Hershey single-stroke font).
//! - [`drawing`]: shapes from SVG drawings (paths, lines, polygons, circles, …), curves kept.
//! - [`spline`]: FITPACK-style interpolating parametric splines.
//! - [`path`]: writing paths, curves, arc length.
//! - [`profile`]: the exact and the reference sampling of a segment.
//! - [`plan`]: [`plan_shape`], from a shape to a [`fls_core::Trajectory`].
//!
//! ```
//! use fls_mopl::{letters, plan_shape, PlannerSettings, Profile};
//! let settings = PlannerSettings { profile: Profile::Reference, ..Default::default() };
//! let plan = plan_shape(&letters::builtin('N').unwrap(), &settings).unwrap();
//! assert_eq!(plan.trajectory.setpoint_count(), 600); // the golden file's count
//! ```
//!
//! Depends only on `fls-core` (and `usvg` to read SVG); it prints nothing and touches no files.
#![deny(missing_docs)]

pub mod drawing;
pub mod error;
pub mod fleet;
pub mod letters;
pub mod path;
pub mod plan;
pub mod profile;
pub mod settings;
pub mod spline;
pub mod text;

pub use error::PlanError;
pub use path::{SegmentCounts, WritingPath};
pub use plan::{plan_path, plan_shape, plan_shape_with, reference_name, PathOptions, Plan};
pub use settings::{PlannerSettings, Profile};
