//! Options shared by several subcommands: the simulator's (`fls illuminate`, `fls sim serve`), the
//! pre-flight feasibility check's flags and the LED's colour and brightness per fragment (`fls
//! illuminate`, `fls fly`). The check itself is `fls_offboard::preflight`, the LED plan file format
//! `fls_offboard::led_plan_file`.

use std::path::PathBuf;

use anyhow::Result;
use fls_core::params::MotionLimits;
use fls_core::Trajectory;
use fls_offboard::led::{LedPlan, ResolvedLedPlan};
pub use fls_offboard::preflight::FlightVolume;

use crate::exit::bad_input;

/// Parses `--localization-blackout START_S:DURATION_S` (simulation seconds).
pub fn parse_blackout(text: &str) -> Result<(f64, f64)> {
    fls_sim::parse_blackout(text).map_err(|e| bad_input(format!("--localization-blackout {e}")))
}

/// [`fls_offboard::preflight::check_feasible`] with its refusal as bad input (exit 2).
pub fn check_feasible(
    name: &str,
    t: &Trajectory,
    limits: &MotionLimits,
    volume: &FlightVolume,
) -> Result<()> {
    fls_offboard::preflight::check_feasible(name, t, limits, volume).map_err(|e| bad_input(e.to_string()))
}

// The takeoff altitude and the flight volume every setpoint must stay in (`fls illuminate`, `fls
// fly`), checked before anything flies.
#[derive(clap::Args, Debug, Clone)]
pub struct VolumeArgs {
    /// Takeoff altitude, m; also the letter's bottom.
    #[arg(long, default_value_t = 1.0, value_name = "M")]
    pub takeoff_altitude: f64,
    /// Flight volume: highest allowed altitude of any setpoint, m (an indoor lab's ceiling margin).
    #[arg(long, default_value_t = 2.5, value_name = "M")]
    pub max_altitude: f64,
    /// Flight volume: largest allowed sideways distance of any setpoint from the takeoff point, m.
    #[arg(long, default_value_t = 1.5, value_name = "M")]
    pub max_lateral: f64,
}

impl VolumeArgs {
    /// The volume as the pre-flight check takes it.
    pub fn volume(&self) -> FlightVolume {
        FlightVolume {
            takeoff_altitude_m: self.takeoff_altitude,
            max_altitude_m: self.max_altitude,
            max_lateral_m: self.max_lateral,
        }
    }
}

// The light's colour and brightness, per fragment: `--led-color` and `--led-brightness` give the
// default style of every lit fragment, `--led-plan FILE` a default and per-fragment overrides.
#[derive(clap::Args, Debug, Clone)]
pub struct LedOptions {
    /// LED colour during lit fragments, R,G,B (0–255 each) or #RRGGBB: the default style of every
    /// lit fragment [default: 255,255,255, white as in the paper].
    #[arg(long, alias = "color", value_name = "R,G,B|#RRGGBB")]
    led_color: Option<String>,
    /// LED brightness during lit fragments, 0–1 (the strip shows the colour scaled by it)
    /// [default: 1].
    #[arg(long, value_name = "B", allow_negative_numbers = true)]
    led_brightness: Option<f32>,
    /// Colour and brightness per lit fragment, a JSON file, e.g.
    /// {"default": {"rgb": [255,255,255], "brightness": 1.0}, "fragments": [{"lit": 0, "rgb":
    /// [255,0,0]}, {"lit": 2, "brightness": 0.4}]}. Each entry of `fragments` names one fragment,
    /// either `lit`: k (the k-th lit fragment, from 0, counting lit fragments only) or `fragment`:
    /// i (the index in the trajectory's segments, from 0; it must be LIT), and sets `rgb`,
    /// `brightness` or both; the rest comes from `default`, whose fields default to --led-color
    /// and --led-brightness (give each in one place only). DARK and RETURN fragments stay dark.
    /// Details: docs/notes/mission.md.
    #[arg(long, value_name = "FILE")]
    led_plan: Option<PathBuf>,
}

impl LedOptions {
    /// Only a plan file (`fls export long-exposure --led-plan`), no default flags.
    pub fn from_plan_file(path: PathBuf) -> Self {
        LedOptions { led_color: None, led_brightness: None, led_plan: Some(path) }
    }

    /// The plan these options describe, checked as far as it can be without a trajectory
    /// (`fls_offboard::led_plan_file::combine`).
    pub fn plan(&self) -> Result<LedPlan> {
        Ok(fls_lab::files::read_led_plan(
            self.led_plan.as_deref(),
            self.led_color.as_deref(),
            self.led_brightness,
        )?)
    }

    /// `plan` applied to the trajectory called `name` (a letter or a file), before any flight: an
    /// override naming a fragment the trajectory does not have, or one that is not lit, is bad input.
    pub fn resolve(&self, plan: &LedPlan, name: &str, trajectory: &Trajectory) -> Result<ResolvedLedPlan> {
        Ok(fls_lab::files::resolve_led_plan(plan, &self.plan_name(), name, trajectory)?)
    }

    /// How the plan was given, for messages: `--led-plan FILE` or `--led-color/--led-brightness`.
    pub fn plan_name(&self) -> String {
        fls_lab::files::led_plan_source(self.led_plan.as_deref())
    }
}
