//! Pictures and exports of fls (DESIGN §1, the `render/export` stage).
//!
//! This crate turns the shared types of `fls-core` ([`fls_core::Trajectory`], flight-log rows) into
//! things people look at or other tools read:
//!
//! - [`plan`]: the planner's figures, drawn like the paper's Figures 2–3 ([`plan_svg`], [`plan_png`]).
//! - [`flight`]: a flight's pictures: the flown path over the intended one
//!   ([`flight_over_plan_png`]) and the error over time ([`error_over_time_png`]).
//! - [`blender`]: a self-contained Blender script that animates a trajectory or a flight
//!   ([`blender::blender_script`]).
//! - [`frames`]: per-frame animation data in the reference's Blender-baked shape, read and
//!   written, and converted to a trajectory that can be flown.
//! - [`skyc`]: the Skybrush show file (`.skyc`): export with validation, and a reader.
//! - [`exposure`]: what a viewer sees: the long exposure of the LED's trail ([`long_exposure_png`])
//!   and an animation of the light with its fading trail ([`animation::write_gif`]).
//!
//! Figures are written as SVG text by a small writer ([`svg`]) and rasterised with resvg
//! ([`raster`]), so an SVG and a PNG of the same figure show the same picture.
//!
//! ```
//! use fls_core::Trajectory;
//! let text = r#"{"fps": 10, "duration": 0.2, "start_position": [0, 0, 0],
//!   "segments": [{"state": "LIT", "position": [[0, 0, 0.1], [0, 0, 0.2]],
//!                 "velocity": [[0, 0, 1], [0, 0, 1]]}]}"#;
//! let trajectory = Trajectory::read_reference_json(text.as_bytes(), "example").unwrap();
//! let fig = fls_render::PlanFigure {
//!     title: "I",
//!     control_points: &[],
//!     segments: &[],
//!     trajectory: &trajectory,
//! };
//! assert!(fls_render::plan_svg(&fig).contains("class=\"setpoint\""));
//! ```
//!
//! It depends only on `fls-core` among the fls crates: never on the planner, simulator or
//! offboard code, whose outputs it receives as data.
#![deny(missing_docs)]

pub mod animation;
pub mod blender;
pub mod error;
pub mod exposure;
pub mod flight;
pub mod frames;
pub mod led_light;
pub mod plan;
pub mod raster;
pub mod skyc;
pub mod svg;

pub use animation::AnimationOptions;
pub use error::RenderError;
pub use exposure::{long_exposure_png, LongExposureOptions};
pub use flight::{error_over_time_png, flight_over_plan_png, grouped_bars_png, stacked_bars_png};
pub use plan::{plan_layout, plan_png, plan_svg, PlanFigure, PlanLayout};

/// The one fps of several FLSs' trajectories flown on one clock (`what`: the scene, the show); an
/// error names the first trajectory that differs.
pub(crate) fn fleet_fps(trajectories: &[fls_core::Trajectory], what: &str) -> Result<f64, RenderError> {
    let Some(first) = trajectories.first() else {
        return Err(RenderError::empty("fleet", "has no trajectory"));
    };
    if let Some((i, t)) = trajectories.iter().enumerate().find(|(_, t)| (t.fps - first.fps).abs() > 1e-9) {
        return Err(RenderError::invalid(
            &format!("trajectories[{i}].fps"),
            t.fps,
            &format!("must equal the first trajectory's {} (one clock for the {what})", first.fps),
        ));
    }
    Ok(first.fps)
}

/// A light colour per FLS when several draw one letter and each should be told apart (`fls
/// illuminate --colour-per-fls`, `fls export blender --colour-per-fls`): orange (the paper's
/// LED colour), cyan, magenta, lime; repeated beyond four.
pub const FLS_PALETTE: [[u8; 3]; 4] =
    [[0xFF, 0xA5, 0x00], [0x00, 0xD0, 0xFF], [0xFF, 0x40, 0xC0], [0x90, 0xFF, 0x30]];
