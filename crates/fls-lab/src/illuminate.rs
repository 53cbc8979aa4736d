//! `fls illuminate` as a library: an [`Experiment`] (what to fly, how) is checked and planned as a
//! whole by [`Experiment::prepare`] before anything flies or is written; the [`Prepared`] run then
//! flies every letter in a fresh simulator, writes its folder and the run's summary and table.

use std::path::{Path, PathBuf};

use fls_core::flight_log::FlightRow;
use fls_core::params::{MotionLimits, Params};
use fls_mopl::fleet::{FleetPlan, SeparationRules};
use fls_mopl::{Plan, Profile};
use fls_offboard::flight_record::Ending;
use fls_offboard::led::LedPlan;
use fls_offboard::preflight::{check_feasible, FlightVolume};
use fls_offboard::summary::{Localization, Pipeline, RunContext};
use fls_offboard::tracking::Levers;
use fls_offboard::{summarize, MissionConfig, MissionReport, MissionRunner};
use fls_sim::{CameraLoopConfig, SimConfig};

use crate::error::{LabError, Result, StepContext};
use crate::files::{create_dir, write_atomic};
use crate::fleet::{self, FleetFlight};
use crate::planning::PlanRequest;
use crate::report::{self, RunFile, RunRow};
use crate::vehicle::{start_vehicle, CameraStats};

/// `--fls K|auto`: a number of FLSs, or `None` for the fewest that fit one battery pack each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlsCount(pub Option<usize>);

impl std::str::FromStr for FlsCount {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "auto" => Ok(FlsCount(None)),
            k => k
                .parse()
                .map(|k| FlsCount(Some(k)))
                .map_err(|_| format!("{k:?} is neither a number of FLSs (1–4) nor `auto`")),
        }
    }
}

/// How many FLSs draw each letter and the rules that keep them apart.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetRequest {
    /// FLSs per letter, 1–4 (1: one FLS, as without a fleet); with `auto`, the fewest tried.
    pub fls: usize,
    /// Pick the fewest FLSs (from `fls` up to 4) whose flights each fit one battery pack.
    pub auto: bool,
    /// Separation and downwash rules, checked over the whole timed plan.
    pub rules: SeparationRules,
    /// Each FLS's light in its own colour in the long exposure.
    pub colour_per_fls: bool,
}

impl Default for FleetRequest {
    fn default() -> Self {
        FleetRequest {
            fls: 1,
            auto: false,
            rules: SeparationRules { min_separation_m: 0.25, downwash_radius_m: 0.15, downwash_depth_m: 0.5 },
            colour_per_fls: false,
        }
    }
}

/// Largest `--attitude-error`, degrees: the camera loop takes up to 0.5 rad; past a few degrees
/// the prior no longer describes a flight controller's attitude at all.
const MAX_ATTITUDE_ERROR_DEG: f64 = 10.0;

/// One `fls illuminate` run: what to fly and how (its flags, parsed; the defaults are the CLI's).
#[derive(Clone, Debug)]
pub struct Experiment {
    /// Letters (A–Z), one flight each (empty: NOSE, or none with a text or a drawing); with a strokes
    /// file, the shape's name.
    pub letters: String,
    /// Passes over each trajectory.
    pub repeat: u32,
    /// Seed of every random process.
    pub seed: u64,
    /// Position source [default: the camera loop with one FLS, truth with several].
    pub localization: Option<Localization>,
    /// Side of the floor marker the camera loop sees, m.
    pub marker_side_m: f64,
    /// A marker map (fls-marker-map file) the camera loop sees instead of the one marker: every
    /// FLS of a fleet then flies on its own camera (`--map`).
    pub map: Option<std::path::PathBuf>,
    /// Camera loop: σ of the flight controller's roll and pitch error, degrees — the error of the
    /// attitude prior the localizer takes (a first-order Gauss–Markov process, τ 5 s;
    /// `CameraLoopConfig::attitude_error_sigma_rad`). The CLI's default is 0.3.
    pub attitude_error_deg: f64,
    /// Which pipeline plans and flies.
    pub pipeline: Pipeline,
    /// The fls pipeline's levers as a list (`Levers::parse`).
    pub levers: String,
    /// The planner's settings.
    pub planner: PlanRequest,
    /// Open-circuit battery voltage at the start, V [default: the simulator's].
    pub initial_battery_v: Option<f64>,
    /// No position estimates reach the FC from `.0` s for `.1` s (simulation time).
    pub localization_blackout: Option<(f64, f64)>,
    /// Gusts and turbulence on.
    pub disturbances: bool,
    /// The autopilot's parameters.
    pub params: Params,
    /// Takeoff altitude (the letter's bottom) and the flight volume every setpoint must keep.
    pub volume: FlightVolume,
    /// Also fly each letter under the attribution's ablations.
    pub attribute: bool,
    /// The LED's colour and brightness per fragment.
    pub led: LedPlan,
    /// How the LED plan was given, for messages (e.g. `--led-plan colours.json`).
    pub led_source: String,
    /// Several FLSs per letter.
    pub fleet: FleetRequest,
}

/// A checked and planned experiment, ready to fly.
pub struct Prepared {
    seed: u64,
    repeat: u32,
    attribute: bool,
    colour_per_fls: bool,
    rules: SeparationRules,
    localization: Localization,
    pipeline: Pipeline,
    levers: Levers,
    sim: SimConfig,
    camera: CameraLoopConfig,
    mission: MissionConfig,
    plans: Vec<Plan>,
    fleets: Vec<FleetPlan>,
    warnings: Vec<String>,
    /// The one plan is a text (`--text`): its summary says so.
    text: bool,
}

/// What a run wrote and how it ended.
pub struct RunOutcome {
    /// The run's `summary.json`, as written.
    pub json: String,
    /// The run's `table.md`, as written.
    pub markdown: String,
    /// One row per letter.
    pub table: Vec<RunRow>,
    /// What went wrong without spoiling the data (e.g. figures without fonts).
    pub warnings: Vec<String>,
}

impl RunOutcome {
    /// How the run ended, as a flight's ending: the first letter that did not land (failed), else
    /// every failsafe (they landed), else flown.
    pub fn ending(&self) -> Ending {
        if let Some(row) = self.table.iter().find(|r| !r.landed) {
            return Ending::Failed(format!(
                "{} did not end landed and disarmed (failsafe: {:?}); see {}",
                row.letter, row.failsafe, row.folder
            ));
        }
        let aborted: Vec<String> = self
            .table
            .iter()
            .filter_map(|r| {
                r.failsafe.as_ref().map(|f| format!("{} ({f} failsafe, landed; {})", r.letter, r.folder))
            })
            .collect();
        if aborted.is_empty() {
            Ending::Flown(format!("{} letter(s) flown and landed", self.table.len()))
        } else {
            Ending::Failsafe(format!("a failsafe ended the flight of {}", aborted.join(", ")))
        }
    }
}

impl Experiment {
    /// Checks the whole request and plans every letter, before anything flies or is written.
    pub fn prepare(&self) -> Result<Prepared> {
        let bad = |m: String| LabError::BadInput(m);
        if self.repeat == 0 {
            return Err(bad("--repeat 0: fly the trajectory at least once".into()));
        }
        let k = self.fleet.fls;
        let localization = self.localization_for(k)?;
        let (mut sim, camera, limits) = self.simulator(localization)?;
        let mission = MissionConfig {
            repeat: self.repeat,
            takeoff_altitude_m: self.volume.takeoff_altitude_m,
            led: self.led.clone(),
            ..MissionConfig::default()
        };
        mission.validate().map_err(|e| bad(e.to_string()))?;
        let (planner, levers) = self.planner_and_levers()?;
        for (name, value) in levers.fc_params() {
            sim.params.set(name, *value);
        }
        let letters = match self.letters.as_str() {
            "" if planner.text.is_none() && planner.drawing.is_none() => "NOSE",
            l => l,
        };
        let shapes = planner.shapes(letters)?;
        let warnings = planner.warnings(&shapes);
        let mut plans = planner.plan(&shapes, self.planner.paper_defaults())?;
        for plan in &mut plans {
            plan.trajectory.set_feed_forward(levers.feed_forward);
        }
        let mission = MissionConfig { tracking: levers.tracking(), ..mission };
        // Every trajectory (a letter's, or each FLS's of it) within the vehicle's limits and the
        // flight volume, and the LED plan fitting its fragments (named by the letter).
        let feasible = |name: &str, letter: &str, t: &fls_core::Trajectory| -> Result<()> {
            check_feasible(name, t, &limits, &self.volume).map_err(|e| bad(e.to_string()))?;
            crate::files::resolve_led_plan(&mission.led, &self.led_source, letter, t)?;
            Ok(())
        };
        for plan in &plans {
            feasible(&plan.name, &plan.name, &plan.trajectory)?;
        }
        // How many FLSs: as asked, or with --fls auto the fewest (from --fls's K up) whose flights
        // each fit one battery pack.
        let pack = crate::fits::Pack::full(&sim, &mission)?;
        let tries: Vec<usize> = if self.fleet.auto { (k.max(1)..=4).collect() } else { vec![k] };
        let mut chosen = None;
        let mut too_long = None;
        for &k in &tries {
            if k != 1 && self.attribute {
                return Err(bad(format!(
                    "--attribute with --fls {k}: the attribution flies one FLS per letter"
                )));
            }
            let mut fleets = Vec::new();
            if k != 1 {
                for (plan, shape) in plans.iter().zip(&shapes) {
                    let fleet =
                        fleet::plan_letter(shape, plan, k, &self.fleet.rules, &levers, planner.even_spacing);
                    // With auto, a K the drawing cannot be split for is skipped; asked for, it is an error.
                    let fleet = match fleet {
                        Err(e) if self.fleet.auto && e.is_bad_input() => break,
                        other => other?,
                    };
                    for d in &fleet.drones {
                        feasible(&format!("{} FLS {}", plan.name, d.index), &plan.name, &d.trajectory)?;
                    }
                    fleets.push(fleet);
                }
                if fleets.len() != plans.len() {
                    continue;
                }
            }
            let flown = if k == 1 { mission.clone() } else { fleet::fleet_mission(&mission) };
            let long = plans.iter().enumerate().find_map(|(n, plan)| {
                let trajs: Vec<&fls_core::Trajectory> = match fleets.get(n) {
                    Some(f) => f.drones.iter().map(|d| &d.trajectory).collect(),
                    None => vec![&plan.trajectory],
                };
                let (fits, need_s) = pack.fits(&flown, &trajs);
                (!fits).then_some((n, need_s))
            });
            match long {
                None => {
                    chosen = Some((k, fleets));
                    break;
                }
                Some((n, need_s)) => too_long = Some((k, n, need_s)),
            }
        }
        let Some((k, fleets)) = chosen else {
            let (k, n, need_s) = too_long.unwrap_or((k, 0, 0.0));
            return Err(self.too_long(&pack, &mission, &plans, &shapes, &levers, &planner, (k, n, need_s)));
        };
        let localization = if self.fleet.auto { self.localization_for(k)? } else { localization };
        if localization == Localization::Camera {
            // Each flight on its camera: the letter's, or each FLS's of it (over a map).
            let mut flights: Vec<(String, &fls_core::Trajectory)> = Vec::new();
            for (n, plan) in plans.iter().enumerate() {
                match fleets.get(n) {
                    Some(f) => flights.extend(
                        f.drones.iter().map(|d| (format!("{} FLS {}", plan.name, d.index), &d.trajectory)),
                    ),
                    None => flights.push((plan.name.clone(), &plan.trajectory)),
                }
            }
            for (name, t) in flights {
                if let Some(why) = crate::fits::out_of_view(&camera, self.volume.takeoff_altitude_m, t) {
                    let what =
                        if camera.map.is_some() { "the markers of its map" } else { "that one marker" };
                    return Err(bad(format!(
                        "{name}: {why}; the camera loop localizes from {what}. Use a smaller --height, a map that \
                         covers the drawing (--map), or --localization truth to fly it in the simulator with \
                         modelled localization"
                    )));
                }
            }
        }
        let mut warnings = warnings;
        if localization == Localization::Truth {
            // Each FLS of a fleet parks away from the marker anyway; the drawing is what counts.
            let trajectories = plans.iter().map(|p| (p.name.clone(), &p.trajectory));
            for (name, t) in trajectories {
                if let Some(why) = crate::fits::out_of_view(&camera, self.volume.takeoff_altitude_m, t) {
                    warnings.push(format!("{name}: {why}; flown with modelled (truth) localization, a real FLS on its camera could not"));
                }
            }
        }
        Ok(Prepared {
            seed: self.seed,
            repeat: self.repeat,
            attribute: self.attribute,
            colour_per_fls: self.fleet.colour_per_fls,
            rules: self.fleet.rules,
            localization,
            pipeline: self.pipeline,
            levers,
            sim,
            camera,
            mission,
            plans,
            fleets,
            warnings,
            text: planner.text.is_some(),
        })
    }

    /// The refusal of a drawing whose flight does not fit one pack: plan `n` of `k` FLSs needs
    /// `need_s`; says how many passes would fit and the fewest FLSs that would.
    #[allow(clippy::too_many_arguments)]
    fn too_long(
        &self,
        pack: &crate::fits::Pack,
        mission: &MissionConfig,
        plans: &[Plan],
        shapes: &[fls_mopl::letters::Shape],
        levers: &Levers,
        planner: &PlanRequest,
        (k, n, need_s): (usize, usize, f64),
    ) -> LabError {
        let plan = &plans[n];
        let mut hints = Vec::new();
        if k == 1 {
            let r = pack.passes_that_fit(mission, &plan.trajectory);
            if r >= 1 {
                hints.push(format!("fewer passes (--repeat {r})"));
            }
            if !self.fleet.auto {
                let fits = (2..=4).find(|&k| {
                    fleet::plan_letter(&shapes[n], plan, k, &self.fleet.rules, levers, planner.even_spacing)
                        .is_ok_and(|f| {
                            let trajs: Vec<_> = f.drones.iter().map(|d| &d.trajectory).collect();
                            pack.fits(&fleet::fleet_mission(mission), &trajs).0
                        })
                });
                if let Some(k) = fits {
                    hints.push(format!("--fls {k} (or --fls auto): {k} FLSs share the drawing"));
                }
            }
        }
        hints.push("a smaller --height (a shorter path)".into());
        pack.refusal(&plan.name, need_s, k, &hints)
    }

    /// The position source: as asked (the camera loop with several FLSs only over a marker map:
    /// one floor marker under the letter is out of view from their parking spots), else the camera
    /// loop for one FLS or over a map, truth for several without one.
    fn localization_for(&self, k: usize) -> Result<Localization> {
        Ok(match (self.localization, k) {
            (Some(l), _) if self.map.is_some() => l,
            (None, _) if self.map.is_some() => Localization::Camera,
            (Some(Localization::Camera), k) if k > 1 => {
                return Err(LabError::BadInput(format!(
                    "--localization camera with --fls {k}: the camera loop sees one 4-LED floor marker under the \
                     letter, and several FLSs fly up to a metre from it, out of its view; give a marker field with \
                     --map MAP.json, or use --localization truth"
                )))
            }
            (Some(l), _) => l,
            (None, 1) => Localization::Camera,
            (None, _) => Localization::Truth,
        })
    }

    /// The simulated vehicle's settings, its camera loop's and the motion limits its parameters give.
    fn simulator(&self, localization: Localization) -> Result<(SimConfig, CameraLoopConfig, MotionLimits)> {
        let bad = |m: String| LabError::BadInput(m);
        let mut sim = SimConfig {
            seed: self.seed,
            params: self.params.clone(),
            disturbances: self.disturbances,
            blackout: self.localization_blackout,
            ..SimConfig::default()
        };
        if let Some(v) = self.initial_battery_v {
            sim.initial_battery_v = v;
        }
        sim.validate().map_err(|e| bad(format!("simulator settings: {e}")))?;
        let mut camera =
            CameraLoopConfig::from_params(&sim.params).step(|| "the camera loop's settings".into())?;
        camera.marker_side_m = self.marker_side_m;
        if let Some(path) = &self.map {
            let map = fls_sim::MarkerMap::load(path).map_err(|e| bad(format!("--map: {e}")))?;
            camera.map = Some(map);
        }
        camera.attitude_error_sigma_rad = self.attitude_error_deg.to_radians();
        if localization == Localization::Camera {
            // Checked here in the flag's unit; the config's own check (below) speaks radians.
            let a = self.attitude_error_deg;
            if !(a.is_finite() && (0.0..=MAX_ATTITUDE_ERROR_DEG).contains(&a)) {
                return Err(bad(format!(
                    "--attitude-error {a}: must be in [0, {MAX_ATTITUDE_ERROR_DEG}] degrees"
                )));
            }
            camera.validate().map_err(|e| bad(format!("--marker-side: {e}")))?;
        }
        let limits = fls_sim::vehicle_limits(&sim).map_err(|e| bad(format!("parameters: {e}")))?;
        Ok((sim, camera, limits))
    }

    /// The planner request and the levers of the pipeline: the fls pipeline keeps the paper's
    /// timing (the same sampling, so the same illumination duration) and its levers act on the
    /// setpoints' content and on the tracking; the paper's pipeline has none.
    fn planner_and_levers(&self) -> Result<(PlanRequest, Levers)> {
        let bad = |m: String| LabError::BadInput(m);
        let mut planner = self.planner.clone();
        let levers = match self.pipeline {
            Pipeline::Fls => {
                // A drawing or a text (other than one paper capital) has no paper timing to keep,
                // and its curves need the exact profile's speed limit from curvature (the reference
                // one turns them at up to 2 m/s²; futural's s flew 17 mm on the camera with it,
                // 6 mm with the exact profile).
                let one_capital = planner
                    .text
                    .as_deref()
                    .is_some_and(|t| t.len() == 1 && t.chars().all(|c| c.is_ascii_uppercase()));
                let new_shape = planner.drawing.is_some() || (planner.text.is_some() && !one_capital);
                let fits = if new_shape { Profile::Exact } else { Profile::Reference };
                planner.profile.get_or_insert(fits);
                Levers::parse(&self.levers).map_err(|e| bad(format!("--levers: {e}")))?
            }
            Pipeline::Paper => {
                if planner.profile == Some(Profile::Exact) {
                    return Err(bad(
                        "--pipeline paper --profile exact: the paper's pipeline flies the reference profile; drop --profile"
                            .into(),
                    ));
                }
                planner.profile = Some(Profile::Reference);
                if self.levers != Levers::DEFAULT {
                    return Err(bad(format!(
                        "--levers {}: the paper's pipeline has none; use --pipeline fls",
                        self.levers
                    )));
                }
                Levers::default()
            }
        };
        planner.smooth_return |= levers.smooth_return;
        planner.even_spacing |= levers.even_spacing;
        Ok((planner, levers))
    }
}

impl Prepared {
    /// The planned letters.
    pub fn plans(&self) -> &[Plan] {
        &self.plans
    }

    /// The estimated flight time of plan `n` (arming to disarming, one FLS; the longest FLS's with a
    /// fleet), s, as the battery check took it.
    pub fn estimated_flight_s(&self, n: usize) -> Option<f64> {
        let plan = self.plans.get(n)?;
        Some(match self.fleets.get(n) {
            Some(f) => {
                let flown = fleet::fleet_mission(&self.mission);
                f.drones.iter().map(|d| flown.estimated_flight_s(&d.trajectory)).fold(0.0, f64::max)
            }
            None => self.mission.estimated_flight_s(&plan.trajectory),
        })
    }

    /// Warnings found while planning (to show before flying).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// How many progress ticks the run gives: one per 0.1 s of simulated flight, estimated as the
    /// passes plus takeoff, approach and landing (20 s), three flights per letter when attributing.
    pub fn progress_ticks(&self) -> u64 {
        let flights = if self.attribute { 3.0 } else { 1.0 };
        let estimate_s: f64 = self
            .plans
            .iter()
            .map(|p| (p.trajectory.duration_s() * f64::from(self.mission.repeat) + 20.0) * flights)
            .sum();
        (estimate_s * 10.0) as u64
    }

    /// Flies every letter into `out` (an existing folder), ticking `progress`.
    pub fn run(&self, out: &Path, progress: &indicatif::ProgressBar) -> Result<RunOutcome> {
        let context = RunContext {
            letter: String::new(),
            seed: self.seed,
            localization: self.localization,
            pipeline: Some(self.pipeline),
            levers: self.levers.names(),
        };
        let fleet_flight = FleetFlight {
            sim: &self.sim,
            camera: &self.camera,
            mission: &self.mission,
            camera_loop: self.localization == Localization::Camera,
            colour_per_fls: self.colour_per_fls,
            rules: self.rules,
            context: context.clone(),
            progress,
        };
        let started = std::time::Instant::now();
        let mut summaries = Vec::new();
        let mut table = Vec::new();
        let recognizer = crate::reading::recognizer(5)?;
        let mut simulated_s = 0.0;
        let mut attributions = Vec::new();
        let mut fleet_summaries = Vec::new();
        let mut warnings = Vec::new();
        for (n, plan) in self.plans.iter().enumerate() {
            let dir = out.join(crate::files::folder_name(&plan.name));
            create_dir(&dir)?;
            progress.set_message(format!("flying {}", plan.name));
            let folder = dir.display().to_string();
            if let Some(fleet) = self.fleets.get(n) {
                let row = fleet::fly_letter(&dir, plan, fleet, &fleet_flight, &recognizer)?;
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
                    folder,
                });
                fleet_summaries.push(row.summary);
                continue;
            }
            let alone = self.fly_alone(&dir, plan, &context, progress, &recognizer)?;
            simulated_s += alone.simulated_s;
            warnings.extend(alone.warning);
            attributions.extend(alone.attribution);
            let summary = alone.summary;
            table.push(RunRow::of_summary(&summary, folder));
            summaries.push(summary);
        }
        progress.finish_and_clear();
        let wall_s = started.elapsed().as_secs_f64();
        let run = RunFile {
            format: "fls-illuminate-run",
            version: 1,
            seed: self.seed,
            localization: self.localization,
            pipeline: self.pipeline,
            repeats: self.repeat,
            letters: &summaries,
            fleets: fleet_summaries,
            table: &table,
            paper_table_1: crate::planning::PAPER_TABLE_1,
            simulated_s,
            wall_s,
        };
        let json = serde_json::to_string_pretty(&run)?;
        write_atomic(&out.join("summary.json"), json.as_bytes())?;
        let mut markdown = report::table_markdown(&table, simulated_s, wall_s);
        if !attributions.is_empty() {
            markdown.push_str(&report::attribution_markdown(&attributions));
            warnings.extend(write_attribution_png(out, &attributions)?);
        }
        write_atomic(&out.join("table.md"), markdown.as_bytes())?;
        Ok(RunOutcome { json, markdown, table, warnings })
    }

    /// Flies one letter with one FLS, writes its folder (and its attribution when asked).
    fn fly_alone(
        &self,
        dir: &Path,
        plan: &Plan,
        context: &RunContext,
        progress: &indicatif::ProgressBar,
        recognizer: &fls_legibility::Recognizer,
    ) -> Result<Alone> {
        let flight = Flight { sim: &self.sim, camera: &self.camera, mission: &self.mission, progress };
        let source = match self.localization {
            Localization::Truth => Source::Truth,
            Localization::Camera => Source::Camera,
        };
        let (report, camera_stats) = flight.fly(plan, source, true)?;
        let context = RunContext { letter: plan.name.clone(), ..context.clone() };
        let mut summary = summarize(&report, &plan.trajectory, &context);
        let letter = report::LetterFlight { plan, rows: &report.rows, leds: &report.led_per_row() };
        summary.text = self.text.then(|| plan.name.clone());
        let warning = report::write_letter(dir, &letter, &mut summary, recognizer)?;
        if let Some(stats) = camera_stats {
            // Frames rendered and localized (every 120 Hz frame is rendered and localized).
            let stats =
                *stats.lock().map_err(|_| LabError::Failed("camera-loop counters poisoned".into()))?;
            let value = serde_json::json!({
                "format": "fls-camera-loop", "version": 1, "rate_hz": self.camera.rate_hz,
                "marker_side_m": self.camera.marker_side_m,
                "attitude_error_sigma_deg": self.camera.attitude_error_sigma_rad.to_degrees(),
                "counters": stats,
            });
            write_atomic(&dir.join("camera_loop.json"), serde_json::to_string_pretty(&value)?.as_bytes())?;
        }
        let mut attribution = None;
        if self.attribute {
            progress.set_message(format!("ablating {}", plan.name));
            let a = attribute(&flight, plan, summary.delta_traj_mm)?;
            write_atomic(&dir.join("attribution.json"), serde_json::to_string_pretty(&a)?.as_bytes())?;
            attribution = Some(a);
        }
        let simulated_s = report.rows.last().map_or(0.0, |r| r.t_s);
        Ok(Alone { summary, attribution, warning, simulated_s })
    }
}

/// One letter flown by one FLS.
struct Alone {
    summary: fls_offboard::RunSummary,
    attribution: Option<fls_metric::Attribution>,
    /// A warning from writing its files (figures without fonts).
    warning: Option<String>,
    simulated_s: f64,
}

/// The stacked bars of the attribution (`attribution.png`); a warning instead when it cannot be
/// drawn (no fonts).
fn write_attribution_png(out: &Path, attributions: &[fls_metric::Attribution]) -> Result<Option<String>> {
    let bars: Vec<(String, Vec<(&str, f64)>)> =
        attributions.iter().map(|a| (a.letter.clone(), a.components_mm.named().to_vec())).collect();
    match fls_render::stacked_bars_png(&bars, "Where Δ_Traj comes from (mm each source adds)") {
        Ok(png) => {
            write_atomic(&out.join("attribution.png"), &png)?;
            Ok(None)
        }
        Err(e) => Ok(Some(format!("attribution.png skipped ({e})"))),
    }
}

/// The output folder of a run: `given` (created when missing), or a new `runs/<UTC timestamp>`.
pub fn output_folder(given: Option<&Path>) -> Result<PathBuf> {
    match given {
        Some(out) => {
            std::fs::create_dir_all(out).step(|| format!("creating the output folder {}", out.display()))?;
            Ok(out.to_path_buf())
        }
        None => Ok(crate::files::new_run_folder(Path::new("runs"), "")?),
    }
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

impl Flight<'_> {
    /// Flies `plan` in a fresh simulator from `source`; `disturbances` false turns them off.
    fn fly(
        &self,
        plan: &Plan,
        source: Source,
        disturbances: bool,
    ) -> Result<(MissionReport, Option<CameraStats>)> {
        let mut sim = self.sim.clone();
        sim.disturbances = sim.disturbances && disturbances;
        if source == Source::Perfect {
            sim.localization = sim.localization.exact();
        }
        let camera = (source == Source::Camera).then_some(self.camera);
        let (mut vehicle, stats) = start_vehicle(sim, camera)?;
        let progress = self.progress;
        let report = MissionRunner::new(self.mission.clone())
            .with_observer(|row: &FlightRow| {
                if ((row.t_s * 120.0).round() as u64).is_multiple_of(12) {
                    progress.inc(1);
                }
            })
            .fly(&mut vehicle, &plan.trajectory)
            .step(|| format!("flying {}", plan.name))?;
        Ok((report, stats))
    }
}

/// The attribution chain of one letter (fls-metric `attribution`): the full run's Δ_Traj, then
/// perfect localization, then also no disturbances, then an ideal tracker on that last run's
/// setpoint stream.
fn attribute(flight: &Flight, plan: &Plan, full_mm: Option<f64>) -> Result<fls_metric::Attribution> {
    let name = &plan.name;
    let measure = |rows: &[FlightRow], what: &str| {
        fls_metric::delta_traj_mm(rows, &plan.trajectory)
            .step(|| format!("{name}: attribution, {what}: no trajectory-phase rows to measure"))
    };
    let full = full_mm
        .ok_or_else(|| LabError::Failed(format!("{name}: attribution: the full run logged no trajectory")))?;
    let (perfect, _) = flight.fly(plan, Source::Perfect, true)?;
    let (calm, _) = flight.fly(plan, Source::Perfect, false)?;
    for (report, what) in [(&perfect, "perfect localization"), (&calm, "no disturbances")] {
        if !report.landed || report.failsafe.is_some() {
            return Err(LabError::Failed(format!(
                "{name}: attribution flight with {what} did not land ({:?})",
                report.failsafe
            )));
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
