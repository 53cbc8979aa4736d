//! `fls illuminate`: plan → fly in the simulator → log → measure → pictures, per letter (the
//! paper's whole experiment on a laptop). The experiment is `fls_lab`'s; this file is its flags,
//! its progress bar and what it prints.

use std::path::PathBuf;

use anyhow::Result;
use fls_lab::Experiment;
use fls_offboard::summary::{Localization, Pipeline};
use fls_offboard::tracking::Levers;

use crate::cmd::plan::PlannerOptions;
use crate::cmd::sim_options::{parse_blackout, LedOptions, VolumeArgs};

/// Where the FLS's position estimates come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LocalizationArg {
    /// The simulator's true position plus a marker localizer's modelled error (docs/simulator.md).
    Truth,
    /// Every 120 Hz frame of the downward camera rendered from the simulated pose and localized by
    /// fls-vision with the flight controller's attitude as prior (docs/simulator.md, camera loop).
    Camera,
}

/// Which pipeline plans and flies the setpoints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PipelineArg {
    /// Ours: the paper's planner timing with acceleration feed-forward, a smooth return, even
    /// spacing and the tracking levers (`--levers`, docs/notes/accuracy.md).
    Fls,
    /// The paper's: the reference profile, position + velocity setpoints only, no compensation (what
    /// `--profile reference` flew before the pipelines existed).
    Paper,
}

// Arguments of `fls illuminate`.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  fls illuminate                  # NOSE with the paper's settings per letter\n  fls illuminate N --seed 7 -o runs/n7\n  fls illuminate N --initial-battery-v 7.55      # battery failsafe\n  fls illuminate N --localization-blackout 25:2  # localization failsafe\n  fls illuminate N --led-plan colours.json       # a colour and brightness per stroke"
)]
pub struct IlluminateArgs {
    /// Letters (A–Z), one flight each [default: NOSE; none with --text/--drawing]; or --strokes's name.
    #[arg(value_name = "LETTERS", conflicts_with = "drawing")]
    letters: Option<String>,
    /// Passes over each trajectory; the last pass skips its return segment.
    #[arg(long, default_value_t = 3, value_name = "N")]
    repeat: u32,
    /// Seed of every random process (gusts, turbulence, sensor and localization noise).
    #[arg(long, default_value_t = 1, value_name = "N")]
    seed: u64,
    /// Position source of the simulated FLS [default: `camera`, the camera loop (docs/simulator.md);
    /// `truth`, ≈ 15× faster, with --fls K ≥ 2 and no --map: they fly out of the one marker's view].
    #[arg(long, value_enum)]
    localization: Option<LocalizationArg>,
    /// Side of the square 4-LED floor marker for --localization camera, m [default: 0.04, the
    /// reference marker].
    #[arg(long, default_value_t = 0.04, value_name = "M")]
    marker_side: f64,
    /// Camera loop over a marker field (fls-marker-map, docs/examples/), each FLS on its own camera.
    #[arg(long, value_name = "MAP.json")]
    map: Option<PathBuf>,
    /// For --localization camera: σ of the flight controller's roll and pitch error (the localizer's
    /// attitude prior), degrees, Gauss–Markov with τ 5 s; height × angle is most of the camera loop's
    /// error (docs/notes/accuracy.md); 0 gives the localizer the true attitude.
    #[arg(long, default_value_t = 0.3, value_name = "DEG", allow_negative_numbers = true)]
    attitude_error: f64,
    /// Output folder [default: a new runs/<UTC timestamp> (…-2, -3 when that exists)]. (`--out`
    /// is an old spelling of it.)
    #[arg(short = 'o', long = "output", alias = "out", value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print the run's summary as JSON on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Planning and tracking pipeline: `fls` (ours) or `paper` (the paper's, for comparison).
    #[arg(long, value_enum, default_value_t = PipelineArg::Fls)]
    pipeline: PipelineArg,
    /// The fls pipeline's levers, to measure them alone or together (docs/notes/accuracy.md).
    #[arg(long, value_name = "LIST", default_value = Levers::DEFAULT, long_help = format!(
        "The fls pipeline's levers, to measure them alone or together (docs/notes/accuracy.md): {}.",
        Levers::help(false)
    ))]
    levers: String,
    #[command(flatten)]
    planner: PlannerOptions,
    /// Open-circuit battery voltage at the start, V [default: 8.4, a full 2S pack].
    #[arg(long, value_name = "V", allow_negative_numbers = true)]
    initial_battery_v: Option<f64>,
    /// No position estimates reach the flight controller from START_S for DURATION_S seconds
    /// (simulation time), e.g. 25:2.
    #[arg(long, value_name = "START_S:DURATION_S")]
    localization_blackout: Option<String>,
    /// Turn off gusts and turbulence.
    #[arg(long)]
    no_disturbances: bool,
    /// ArduPilot parameter file (QGroundControl format) [default: the FLS v5.3 file, built in].
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    #[command(flatten)]
    volume: VolumeArgs,
    /// Also fly each letter under ablations (perfect localization; no disturbances; an ideal
    /// tracker) with the same seed and report how many mm each source adds:
    /// `<letter>/attribution.json`, a table and `attribution.png` (docs/notes/accuracy.md).
    #[arg(long)]
    attribute: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    led: LedOptions,
    #[command(flatten)]
    fleet: super::fleet::FleetArgs,
}

/// Runs `fls illuminate`.
pub fn run(args: IlluminateArgs) -> Result<()> {
    let localization_blackout = args.localization_blackout.as_deref().map(parse_blackout).transpose()?;
    let experiment = Experiment {
        letters: args.letters.clone().unwrap_or_default(),
        repeat: args.repeat,
        seed: args.seed,
        localization: args.localization.map(|l| match l {
            LocalizationArg::Truth => Localization::Truth,
            LocalizationArg::Camera => Localization::Camera,
        }),
        marker_side_m: args.marker_side,
        map: args.map.clone(),
        attitude_error_deg: args.attitude_error,
        pipeline: match args.pipeline {
            PipelineArg::Fls => Pipeline::Fls,
            PipelineArg::Paper => Pipeline::Paper,
        },
        levers: args.levers.clone(),
        planner: args.planner.request(),
        initial_battery_v: args.initial_battery_v,
        localization_blackout,
        disturbances: !args.no_disturbances,
        params: fls_lab::files::read_params(args.params.as_deref())?,
        volume: args.volume.volume(),
        attribute: args.attribute,
        led: args.led.plan()?,
        led_source: args.led.plan_name(),
        fleet: args.fleet.request(),
    };
    let prepared = experiment.prepare()?;
    for w in prepared.warnings() {
        eprintln!("warning: {w}");
    }
    let progress = progress_bar(prepared.progress_ticks(), args.quiet || args.json);
    let out = fls_lab::illuminate::output_folder(args.out.as_deref())?;
    let outcome = prepared.run(&out, &progress)?;
    for w in &outcome.warnings {
        eprintln!("warning: {w}");
    }
    if args.json {
        println!("{}", outcome.json);
    } else {
        print!("{}", outcome.markdown);
        println!("\nwritten to {}", out.display());
    }
    // Every file is written; a run a failsafe ended is not a result (exit 3).
    crate::exit::of_ending(outcome.ending()).map(|_| ())
}

/// A bar of `ticks` (0.1 s of simulated flight each), or none.
fn progress_bar(ticks: u64, hidden: bool) -> indicatif::ProgressBar {
    if hidden {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(ticks);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} × 0.1 s simulated")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}
