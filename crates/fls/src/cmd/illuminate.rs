//! `fls illuminate`: plan → fly in the simulator → log → measure → pictures, per letter (the
//! paper's whole experiment on a laptop).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use fls_core::flight_log::{write_flight_csv, FlightRow, Phase, ViconFrame, ViconLog};
use fls_core::vehicle::LedCommand;
use fls_core::Trajectory;
use fls_metric::{flown_positions, DeltaOptions, Samples, TrajectoryTarget};
use fls_mopl::Plan;
use fls_offboard::summary::{
    trajectory_window_s, write_summary, Localization, Pipeline, RunContext, RunSummary,
};
use fls_offboard::tracking::Levers;
use fls_offboard::{summarize, MissionConfig, MissionRunner};
use fls_sim::{CameraLocalization, CameraLoopConfig, SimConfig, SimVehicle};
use serde::Serialize;

use crate::cmd::plan::{PlannerOptions, ProfileArg};
use crate::cmd::sim_options::{check_feasible, load_params, parse_blackout, FlightVolume, LedOptions};
use crate::cmd::write_atomic;
use crate::exit::{bad_input, failsafe_abort};

/// Where the FLS's position estimates come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LocalizationArg {
    /// The simulator's true position plus the modelled error of an attitude-aided marker localizer
    /// (docs/simulator.md).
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

/// Arguments of `fls illuminate`.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  fls illuminate                  # NOSE with the paper's settings per letter\n  fls illuminate N --seed 7 -o runs/n7\n  fls illuminate N --initial-battery-v 7.55      # battery failsafe\n  fls illuminate N --localization-blackout 25:2  # localization failsafe\n  fls illuminate N --led-plan colours.json       # a colour and brightness per stroke"
)]
pub struct IlluminateArgs {
    /// Letters to illuminate (A–Z), one flight each; with --strokes, the shape's name.
    #[arg(value_name = "LETTERS", default_value = "NOSE")]
    letters: String,
    /// Passes over each trajectory; the last pass skips its return segment.
    #[arg(long, default_value_t = 3, value_name = "N")]
    repeat: u32,
    /// Seed of every random process (gusts, turbulence, sensor and localization noise).
    #[arg(long, default_value_t = 1, value_name = "N")]
    seed: u64,
    /// Position source of the simulated FLS [default: `camera`, the camera loop, since it flies all
    /// 26 letters without failsafe (docs/simulator.md); `truth` with --fls K ≥ 2, whose FLSs fly
    /// out of the one floor marker's view]. `truth` is ≈ 15× faster.
    #[arg(long, value_enum)]
    localization: Option<LocalizationArg>,
    /// Side of the square 4-LED floor marker for --localization camera, m [default: 0.04, the
    /// reference marker].
    #[arg(long, default_value_t = 0.04, value_name = "M")]
    marker_side: f64,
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
    /// The fls pipeline's levers, to measure them alone or together (docs/notes/accuracy.md):
    /// comma-separated from `ff` (acceleration feed-forward), `smooth` (a return tangent to the
    /// strokes, constant-speed letters), `even` (constant-speed strokes sampled evenly along their
    /// length, same number of setpoints), `fullpass` (the last pass flies its return too),
    /// `rehearsal` (one dark pass first), `lead` (per-axis lead identified on the rehearsal; needs
    /// `rehearsal`), `learn` (learning across passes; needs `rehearsal`), `outer` (an offboard
    /// outer position loop, kp 1), `gains` (the FLS's stiffer horizontal position-controller
    /// gains on the flight controller: PSC_POSXY_P 2, PSC_VELXY_P 6, PSC_VELXY_D 1, over --params),
    /// or `none`.
    #[arg(long, value_name = "LIST", default_value = Levers::DEFAULT)]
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
    /// Takeoff altitude, m; also the letter's bottom.
    #[arg(long, default_value_t = 1.0, value_name = "M")]
    takeoff_altitude: f64,
    /// Flight volume: highest allowed altitude of any setpoint, m (an indoor lab's ceiling margin).
    #[arg(long, default_value_t = 2.5, value_name = "M")]
    max_altitude: f64,
    /// Flight volume: largest allowed sideways distance of any setpoint from the takeoff point, m.
    #[arg(long, default_value_t = 1.5, value_name = "M")]
    max_lateral: f64,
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

/// One letter's result, for the run's table.
#[derive(Serialize)]
struct RunRow {
    letter: String,
    illumination_s: f64,
    delta_traj_mm: Option<f64>,
    delta_traj_lit_mm: Option<f64>,
    flight_s: f64,
    landed: bool,
    failsafe: Option<String>,
    /// The character read in the long exposure and the intended letter's score.
    legibility: Option<(String, f64)>,
    folder: String,
}

/// The whole run's `summary.json`.
#[derive(Serialize)]
struct RunFile<'a> {
    format: &'static str,
    version: u32,
    seed: u64,
    localization: Localization,
    pipeline: Pipeline,
    repeats: u32,
    letters: &'a [RunSummary],
    /// Letters flown by several FLSs (`--fls K`), each as its `<letter>/summary.json`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    fleets: Vec<serde_json::Value>,
    table: &'a [RunRow],
    paper_table_1: [(&'static str, f64, f64); 4],
    simulated_s: f64,
    wall_s: f64,
}

/// Runs `fls illuminate`.
pub fn run(args: IlluminateArgs) -> Result<()> {
    if args.repeat == 0 {
        return Err(bad_input("--repeat 0: fly the trajectory at least once"));
    }
    let blackout = args.localization_blackout.as_deref().map(parse_blackout).transpose()?;
    let localization_arg = match (args.localization, args.fleet.fls) {
        (Some(LocalizationArg::Camera), k) if k > 1 => {
            return Err(bad_input(format!(
                "--localization camera with --fls {k}: the camera loop sees one 4-LED floor marker under the \
                 letter, and several FLSs fly up to a metre from it, out of its view; use --localization truth"
            )))
        }
        (Some(l), _) => l,
        (None, 1) => LocalizationArg::Camera,
        (None, _) => LocalizationArg::Truth,
    };
    let params = load_params(args.params.as_deref())?;
    let mut sim_config = SimConfig {
        seed: args.seed,
        params,
        disturbances: !args.no_disturbances,
        blackout,
        ..SimConfig::default()
    };
    if let Some(v) = args.initial_battery_v {
        sim_config.initial_battery_v = v;
    }
    sim_config.validate().map_err(|e| bad_input(format!("simulator settings: {e}")))?;
    let localization = match localization_arg {
        LocalizationArg::Truth => Localization::Truth,
        LocalizationArg::Camera => Localization::Camera,
    };
    let mut camera_config =
        CameraLoopConfig::from_params(&sim_config.params).context("the camera loop's settings")?;
    camera_config.marker_side_m = args.marker_side;
    if localization_arg == LocalizationArg::Camera {
        camera_config.validate().map_err(|e| bad_input(format!("--marker-side: {e}")))?;
    }
    let limits = fls_sim::vehicle_limits(&sim_config).map_err(|e| bad_input(format!("parameters: {e}")))?;
    let mission_base = MissionConfig {
        repeat: args.repeat,
        takeoff_altitude_m: args.takeoff_altitude,
        led: args.led.plan()?,
        ..MissionConfig::default()
    };
    mission_base.validate().map_err(|e| bad_input(e.to_string()))?;

    // Plan and check everything before the first flight.
    let paper_defaults = args.planner.speed.is_none() && args.planner.accel.is_none();
    let mut planner = args.planner.clone();
    let pipeline = match args.pipeline {
        PipelineArg::Fls => {
            // The paper's timing: the same sampling, so the same illumination duration; the levers
            // act on the setpoints' content and on the tracking.
            planner.profile.get_or_insert(ProfileArg::Reference);
            Pipeline::Fls
        }
        PipelineArg::Paper => {
            if planner.profile == Some(ProfileArg::Exact) {
                return Err(bad_input(
                    "--pipeline paper --profile exact: the paper's pipeline flies the reference profile; drop --profile",
                ));
            }
            planner.profile = Some(ProfileArg::Reference);
            Pipeline::Paper
        }
    };
    let levers = match pipeline {
        Pipeline::Fls => Levers::parse(&args.levers).map_err(|e| bad_input(format!("--levers: {e}")))?,
        Pipeline::Paper => Levers::default(),
    };
    planner.smooth_return |= levers.smooth_return;
    planner.even_spacing |= levers.even_spacing;
    for (name, value) in levers.fc_params() {
        sim_config.params.set(name, *value);
    }
    if pipeline == Pipeline::Paper && args.levers != Levers::DEFAULT {
        return Err(bad_input(format!(
            "--levers {}: the paper's pipeline has none; use --pipeline fls",
            args.levers
        )));
    }
    let shapes = planner.shapes(&args.letters)?;
    let mut plans = planner.plan_all(&args.letters, paper_defaults)?;
    for plan in &mut plans {
        plan.trajectory.set_feed_forward(levers.feed_forward);
    }
    let volume = FlightVolume {
        takeoff_altitude_m: args.takeoff_altitude,
        max_altitude_m: args.max_altitude,
        max_lateral_m: args.max_lateral,
    };
    let mission = MissionConfig { tracking: levers.tracking(), ..mission_base };
    for plan in &plans {
        check_feasible(&plan.name, &plan.trajectory, &limits, &volume)?;
        args.led.resolve(&mission.led, &plan.name, &plan.trajectory)?;
    }
    let fleet_mode = args.fleet.fls != 1;
    if fleet_mode && args.attribute {
        return Err(bad_input(format!(
            "--attribute with --fls {}: the attribution flies one FLS per letter",
            args.fleet.fls
        )));
    }
    let progress = progress_bar(&plans, &mission, args.quiet || args.json, args.attribute);
    let fleet_flight = super::fleet::FleetFlight {
        sim: &sim_config,
        camera: &camera_config,
        mission: &mission,
        camera_loop: localization_arg == LocalizationArg::Camera,
        feed_forward: levers.feed_forward,
        even_spacing: planner.even_spacing,
        context: RunContext {
            letter: String::new(),
            seed: args.seed,
            localization,
            pipeline: Some(pipeline),
            levers: levers.names(),
        },
        progress: &progress,
    };
    let mut fleets = Vec::new();
    if fleet_mode {
        for (plan, shape) in plans.iter().zip(&shapes) {
            let fleet = super::fleet::plan_letter(shape, plan, &args.fleet, &fleet_flight)?;
            for d in &fleet.drones {
                check_feasible(&format!("{} FLS {}", plan.name, d.index), &d.trajectory, &limits, &volume)?;
                args.led.resolve(&mission.led, &plan.name, &d.trajectory)?;
            }
            fleets.push(fleet);
        }
    }

    let out = match &args.out {
        Some(out) => {
            std::fs::create_dir_all(out)
                .with_context(|| format!("creating the output folder {}", out.display()))?;
            out.clone()
        }
        None => crate::cmd::new_run_folder(Path::new("runs"), "")?,
    };
    let started = std::time::Instant::now();
    let mut summaries = Vec::new();
    let mut table = Vec::new();
    let recognizer = super::legibility::recognizer(5)?;
    let mut simulated_s = 0.0;
    let mut attributions = Vec::new();
    let mut fleet_summaries = Vec::new();
    for (n, plan) in plans.iter().enumerate() {
        let dir = out.join(&plan.name);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        progress.set_message(format!("flying {}", plan.name));
        if let Some(fleet) = fleets.get(n) {
            let row = super::fleet::fly_letter(&dir, plan, fleet, &args.fleet, &fleet_flight, &recognizer)?;
            simulated_s += row.simulated_s;
            table.push(RunRow {
                letter: plan.name.clone(),
                illumination_s: row.illumination_s,
                delta_traj_mm: row.delta_traj_mm,
                delta_traj_lit_mm: row.delta_traj_mm,
                flight_s: row.flight_s,
                landed: row.landed,
                failsafe: row.failsafe,
                legibility: row.legibility,
                folder: dir.display().to_string(),
            });
            fleet_summaries.push(row.summary);
            continue;
        }
        let flight =
            Flight { sim: &sim_config, camera: &camera_config, mission: &mission, progress: &progress };
        let source = match localization_arg {
            LocalizationArg::Truth => Source::Truth,
            LocalizationArg::Camera => Source::Camera,
        };
        let (report, camera_stats) = flight.fly(plan, source)?;
        simulated_s += report.rows.last().map_or(0.0, |r| r.t_s);
        let context = RunContext {
            letter: plan.name.clone(),
            seed: args.seed,
            localization,
            pipeline: Some(pipeline),
            levers: levers.names(),
        };
        let mut summary = summarize(&report, &plan.trajectory, &context);
        write_letter(&dir, plan, &report.rows, &report.led_per_row(), &mut summary, &recognizer)?;
        if let Some(stats) = camera_stats {
            // Frames rendered and localized (every 120 Hz frame is rendered and localized).
            let stats = *stats.lock().map_err(|_| anyhow::anyhow!("camera-loop counters poisoned"))?;
            let value = serde_json::json!({
                "format": "fls-camera-loop", "version": 1, "rate_hz": camera_config.rate_hz,
                "marker_side_m": camera_config.marker_side_m, "counters": stats,
            });
            write_atomic(&dir.join("camera_loop.json"), serde_json::to_string_pretty(&value)?.as_bytes())?;
        }
        if args.attribute {
            progress.set_message(format!("ablating {}", plan.name));
            let a = attribute(&flight, plan, summary.delta_traj_mm)?;
            write_atomic(&dir.join("attribution.json"), serde_json::to_string_pretty(&a)?.as_bytes())?;
            attributions.push(a);
        }
        table.push(RunRow {
            letter: plan.name.clone(),
            illumination_s: summary.illumination_s,
            delta_traj_mm: summary.delta_traj_mm,
            delta_traj_lit_mm: summary.delta_traj_lit_mm,
            flight_s: summary.flight_s,
            landed: summary.landed,
            failsafe: summary.failsafe.clone(),
            legibility: summary.legibility.as_ref().map(|l| (l.read.clone(), l.intended_score)),
            folder: dir.display().to_string(),
        });
        summaries.push(summary);
    }
    progress.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    let run = RunFile {
        format: "fls-illuminate-run",
        version: 1,
        seed: args.seed,
        localization,
        pipeline,
        repeats: args.repeat,
        letters: &summaries,
        fleets: fleet_summaries,
        table: &table,
        paper_table_1: [("S", 7.0, 51.0), ("E", 25.0, 42.0), ("O", 8.0, 56.0), ("N", 18.0, 46.0)],
        simulated_s,
        wall_s,
    };
    let json = serde_json::to_string_pretty(&run)?;
    write_atomic(&out.join("summary.json"), json.as_bytes())?;
    let mut md = table_markdown(&table, simulated_s, wall_s);
    if !attributions.is_empty() {
        md.push_str(&attribution_markdown(&attributions));
        let bars: Vec<(String, Vec<(&str, f64)>)> =
            attributions.iter().map(|a| (a.letter.clone(), a.components_mm.named().to_vec())).collect();
        match fls_render::stacked_bars_png(&bars, "Where Δ_Traj comes from (mm each source adds)") {
            Ok(png) => write_atomic(&out.join("attribution.png"), &png)?,
            Err(e) => eprintln!("warning: attribution.png skipped ({e})"),
        }
    }
    write_atomic(&out.join("table.md"), md.as_bytes())?;
    if args.json {
        println!("{json}");
    } else {
        print!("{md}");
        println!("\nwritten to {}", out.display());
    }
    if let Some(row) = table.iter().find(|r| !r.landed) {
        anyhow::bail!(
            "{} did not end landed and disarmed (failsafe: {:?}); see {}",
            row.letter,
            row.failsafe,
            row.folder
        );
    }
    let aborted: Vec<String> = table
        .iter()
        .filter_map(|r| {
            r.failsafe.as_ref().map(|f| format!("{} ({f} failsafe, landed; {})", r.letter, r.folder))
        })
        .collect();
    if !aborted.is_empty() {
        // Every file is written; the run is not a result (exit 3).
        return Err(failsafe_abort(format!("a failsafe ended the flight of {}", aborted.join(", "))));
    }
    Ok(())
}

/// Which position source a flight uses.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Source {
    /// Truth plus the modelled localizer error.
    Truth,
    /// The camera loop.
    Camera,
    /// The true position with no error and no latency (attribution).
    Perfect,
}

/// What every flight of a run shares.
struct Flight<'a> {
    sim: &'a SimConfig,
    camera: &'a CameraLoopConfig,
    mission: &'a MissionConfig,
    progress: &'a indicatif::ProgressBar,
}

type CameraStats = std::sync::Arc<std::sync::Mutex<fls_sim::CameraLoopStats>>;

impl Flight<'_> {
    /// Flies `plan` in a fresh simulator from `source`; `disturbances` false turns them off.
    fn fly_with(
        &self,
        plan: &Plan,
        source: Source,
        disturbances: bool,
    ) -> Result<(fls_offboard::MissionReport, Option<CameraStats>)> {
        let mut sim = self.sim.clone();
        sim.disturbances = sim.disturbances && disturbances;
        let (mut vehicle, stats) = match source {
            Source::Truth => (SimVehicle::new(sim).context("starting the simulator")?, None),
            Source::Perfect => {
                sim.localization = sim.localization.exact();
                (SimVehicle::new(sim).context("starting the simulator")?, None)
            }
            Source::Camera => {
                let mut camera = CameraLocalization::new(self.camera.clone(), sim.seed)
                    .context("starting the camera loop")?;
                let stats = camera.stats_handle();
                let v = SimVehicle::with_source(sim, Box::new(camera)).context("starting the simulator")?;
                (v, Some(stats))
            }
        };
        let progress = self.progress;
        let report = MissionRunner::new(self.mission.clone())
            .with_observer(|row: &FlightRow| {
                if ((row.t_s * 120.0).round() as u64).is_multiple_of(12) {
                    progress.inc(1);
                }
            })
            .fly(&mut vehicle, &plan.trajectory)
            .with_context(|| format!("flying {}", plan.name))?;
        Ok((report, stats))
    }

    fn fly(&self, plan: &Plan, source: Source) -> Result<(fls_offboard::MissionReport, Option<CameraStats>)> {
        self.fly_with(plan, source, true)
    }
}

/// The attribution chain of one letter (fls-metric `attribution`): the full run's Δ_Traj, then
/// perfect localization, then also no disturbances, then an ideal tracker on that last run's
/// setpoint stream.
fn attribute(flight: &Flight, plan: &Plan, full_mm: Option<f64>) -> Result<fls_metric::Attribution> {
    let name = &plan.name;
    let measure = |rows: &[FlightRow], what: &str| {
        fls_metric::delta_traj_mm(rows, &plan.trajectory)
            .with_context(|| format!("{name}: attribution, {what}: no trajectory-phase rows to measure"))
    };
    let full = full_mm.with_context(|| format!("{name}: attribution: the full run logged no trajectory"))?;
    let (perfect, _) = flight.fly(plan, Source::Perfect)?;
    let (calm, _) = flight.fly_with(plan, Source::Perfect, false)?;
    for (report, what) in [(&perfect, "perfect localization"), (&calm, "no disturbances")] {
        if !report.landed || report.failsafe.is_some() {
            anyhow::bail!("{name}: attribution flight with {what} did not land ({:?})", report.failsafe);
        }
    }
    let ideal = fls_metric::ideal_tracker_rows(&calm.rows);
    let chain = [
        full,
        measure(&perfect.rows, "perfect localization")?,
        measure(&calm.rows, "no disturbances")?,
        measure(&ideal, "ideal tracker")?,
    ];
    Ok(fls_metric::Attribution::from_chain(name, chain))
}

fn attribution_markdown(attributions: &[fls_metric::Attribution]) -> String {
    let mut s = String::from(
        "
Attribution (mm each source adds; chain: full → perfect localization → no disturbances → ideal tracker):

| Letter | Δ_Traj (mm) | localization | disturbances | controller | planner | sum |
|---|---|---|---|---|---|---|
",
    );
    for a in attributions {
        let c = &a.components_mm;
        let _ = writeln!(
            s,
            "| {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
            a.letter,
            a.full_mm,
            c.localization,
            c.disturbances,
            c.controller,
            c.planner,
            c.sum()
        );
    }
    s
}

fn progress_bar(
    plans: &[Plan],
    mission: &MissionConfig,
    hidden: bool,
    attribute: bool,
) -> indicatif::ProgressBar {
    if hidden {
        return indicatif::ProgressBar::hidden();
    }
    // Ticks every 0.1 s of simulated flight; the estimate: passes plus takeoff, approach, landing,
    // three flights per letter with --attribute.
    let flights = if attribute { 3.0 } else { 1.0 };
    let estimate_s: f64 =
        plans.iter().map(|p| (p.trajectory.duration_s() * f64::from(mission.repeat) + 20.0) * flights).sum();
    let bar = indicatif::ProgressBar::new((estimate_s * 10.0) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} × 0.1 s simulated")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// Writes one letter's files: trajectory, flight log, motion-capture log, summary and pictures
/// (`leds`: the LED command in effect at each row).
fn write_letter(
    dir: &Path,
    plan: &Plan,
    rows: &[FlightRow],
    leds: &[LedCommand],
    summary: &mut RunSummary,
    recognizer: &fls_legibility::Recognizer,
) -> Result<()> {
    let t = &plan.trajectory;
    // The long exposure: each step in the colour and brightness the LED showed (the plan's style
    // of its fragment). Read for legibility here; written with the other pictures.
    let light = fls_render::exposure::flight_light_led(rows, leds, None)?;
    let exposure = super::legibility::expose_and_read(recognizer, &light)?;
    summary.legibility =
        exposure.as_ref().map(|(_, reading)| super::legibility::score_of(reading, &plan.name));
    let exposure = exposure.map(|(pixmap, _)| pixmap);
    let mut buf = Vec::new();
    t.write_reference_json(&mut buf)?;
    write_atomic(&dir.join("trajectory.json"), &buf)?;
    let mut csv = Vec::new();
    write_flight_csv(rows, &mut csv)?;
    write_atomic(&dir.join("flight.csv"), &csv)?;
    // The whole flight as a motion-capture system records it; `trajectory_window_s` in the summary
    // gives the window that the paper form uses (`fls metric --window`).
    let vicon = ViconLog {
        frames: rows.iter().map(|r| ViconFrame { t_s: r.t_s, tvec: [r.x_m, r.y_m, r.z_m] }).collect(),
    };
    let mut vbuf = Vec::new();
    vicon.write_json(&mut vbuf)?;
    write_atomic(&dir.join("vicon.json"), &vbuf)?;
    summary.trajectory_window_s = trajectory_window_s(rows);
    let path = dir.join("summary.json");
    write_summary(&path, summary).with_context(|| format!("writing {}", path.display()))?;
    match write_pictures(dir, plan.name.as_str(), t, rows, exposure.as_ref(), summary) {
        // The data files are complete; a machine without fonts only loses the figures with text.
        Err(e)
            if matches!(
                e.downcast_ref::<fls_render::RenderError>(),
                Some(fls_render::RenderError::NoFonts)
            ) =>
        {
            eprintln!("warning: {}: figures with text skipped ({e}); install fonts-dejavu-core", plan.name);
            Ok(())
        }
        other => other,
    }
}

fn write_pictures(
    dir: &Path,
    name: &str,
    t: &Trajectory,
    rows: &[FlightRow],
    exposure: Option<&tiny_skia::Pixmap>,
    summary: &RunSummary,
) -> Result<()> {
    // The long exposure first: it needs no fonts.
    if let Some(pixmap) = exposure {
        write_atomic(&dir.join("long_exposure.png"), &fls_render::raster::encode_png(pixmap)?)?;
    }
    let fmt = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.1} mm"));
    let title =
        format!("{name}: flown (true position) over intended — Δ_Traj {}", fmt(summary.delta_traj_mm));
    if rows.iter().any(|r| r.phase == Phase::Trajectory) {
        let png = fls_render::flight_over_plan_png(t, rows, &title)?;
        write_atomic(&dir.join("flight_over_plan.png"), &png)?;
        let flown = flown_positions(rows, Samples::TrajectoryPhase, None);
        let errors = fls_metric::flown_errors_m(&flown, &TrajectoryTarget::all(t), &DeltaOptions::default())?;
        let times = rows.iter().filter(|r| r.phase == Phase::Trajectory).map(|r| r.t_s);
        let samples: Vec<(f64, f64)> = times.zip(errors).map(|(t_s, e)| (t_s, e * 1000.0)).collect();
        let png = fls_render::error_over_time_png(
            &samples,
            &format!("{name}: distance to the nearest setpoint (centroid-aligned)"),
        )?;
        write_atomic(&dir.join("delta_traj_over_time.png"), &png)?;
    }
    Ok(())
}

fn table_markdown(table: &[RunRow], simulated_s: f64, wall_s: f64) -> String {
    let paper = |l: &str| match l {
        "S" => "7 / 51",
        "E" => "25 / 42",
        "O" => "8 / 56",
        "N" => "18 / 46",
        _ => "–",
    };
    let fmt = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.1}"));
    let mut s = String::new();
    let _ = writeln!(s, "| Letter | Illumination duration (s) | Δ_Traj (mm) | Δ_Traj lit (mm) | Flight (s) | Landed | Failsafe | Read as (score of the letter) | Paper: duration / Δ_Traj |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for r in table {
        let _ = writeln!(
            s,
            "| {} | {:.1} | {} | {} | {:.1} | {} | {} | {} | {} |",
            r.letter,
            r.illumination_s,
            fmt(r.delta_traj_mm),
            fmt(r.delta_traj_lit_mm),
            r.flight_s,
            r.landed,
            r.failsafe.as_deref().unwrap_or("–"),
            r.legibility.as_ref().map_or("–".to_string(), |(read, p)| format!("{read} ({p:.2})")),
            paper(&r.letter)
        );
    }
    let _ = writeln!(
        s,
        "\nΔ_Traj: centroid-aligned RMS distance of the true positions to the nearest setpoint (paper form: phase `trajectory`, all setpoints; lit form: LED on, lit setpoints). {simulated_s:.0} s simulated in {wall_s:.2} s ({:.0}× real time).",
        simulated_s / wall_s.max(1e-9)
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_folders_never_collide() {
        let root = tempfile::tempdir().unwrap();
        let dirs: Vec<PathBuf> =
            (0..3).map(|_| crate::cmd::new_run_folder(root.path(), "").unwrap()).collect();
        assert!(dirs.iter().all(|d| d.is_dir()));
        assert_ne!(dirs[0], dirs[1]);
        assert_ne!(dirs[1], dirs[2]);
        assert_ne!(dirs[0], dirs[2]);
    }
}
