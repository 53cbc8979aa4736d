//! Several FLSs per letter (`fls illuminate --fls K`, K ≥ 2): each letter's lit strokes shared
//! among K FLSs (`fls_mopl::fleet`), flown in the simulator on one clock (`fls_offboard::fleet`),
//! logged per FLS and measured as one letter.

use std::path::Path;

use fls_core::flight_log::{write_flight_csv, FlightRow};
use fls_core::Trajectory;
use fls_mopl::fleet::{plan_fleet, FleetOptions, FleetPlan, SeparationRules};
use fls_mopl::{PathOptions, Plan};
use fls_offboard::summary::{LegibilityScore, RunContext, RunSummary};
use fls_offboard::tracking::Levers;
use fls_offboard::{fly_fleet, summarize, MissionConfig};
use fls_sim::{CameraLoopConfig, SimConfig, SimVehicle};
use serde::Serialize;

use crate::error::{LabError, Result, StepContext};
use crate::files::{create_dir, write_atomic};

/// One FLS's figures in the letter's summary.
#[derive(Serialize)]
struct DroneJson<'a> {
    fls: usize,
    folder: String,
    /// Its parking spot (letter frame, m): the hover point above its takeoff spot.
    spot_m: [f64; 3],
    /// The pieces it drew: `[stroke, part, parts]` each.
    pieces: Vec<[usize; 3]>,
    /// It drew nothing: fewer FLSs drew the letter faster, and it stayed at its spot, dark.
    parked: bool,
    start_delay_s: f64,
    wait_s: f64,
    #[serde(flatten)]
    summary: &'a RunSummary,
}

/// A letter flown by several FLSs: `<letter>/summary.json`.
#[derive(Serialize)]
struct FleetJson<'a> {
    format: &'static str,
    version: u32,
    letter: &'a str,
    fls: usize,
    /// How many of the `fls` FLSs drew (the others stayed parked: fewer were faster).
    drawing: usize,
    /// First LED on (any FLS) to last LED off (any FLS) in one pass, s (the timed plan).
    illumination_s: f64,
    /// The plan's lower bound on that, s (its optimality gap: docs/notes/multi-fls.md).
    illumination_lower_bound_s: f64,
    /// Δ_Traj of the union: every FLS's lit samples against the whole letter's lit setpoints, mm
    /// (lit form, without centroid alignment: docs/notes/multi-fls.md).
    delta_traj_mm: Option<f64>,
    /// The same (the union is measured in the lit form).
    delta_traj_lit_mm: Option<f64>,
    /// The same measure for the letter flown by one FLS is `delta_traj_lit_mm` of a `--fls 1` run
    /// with centroids aligned; this field names the union's choice.
    delta_traj_aligned: bool,
    /// Closest two FLSs came (true positions, common clock), m.
    min_separation_m: f64,
    /// When and who.
    min_separation_at_s: f64,
    min_separation_fls: [usize; 2],
    /// Closest in the planned setpoints, m.
    planned_min_separation_m: f64,
    /// Every FLS on the ground and disarmed at the end.
    landed: bool,
    /// `null`, or which FLS's failsafe landed them all and why (`fls-2: battery`).
    failsafe: Option<String>,
    flight_s: f64,
    repeats: u32,
    seed: u64,
    localization: fls_offboard::summary::Localization,
    pipeline: fls_offboard::summary::Pipeline,
    levers: &'a [String],
    min_separation_rule_m: f64,
    downwash_radius_m: f64,
    downwash_depth_m: f64,
    planner: fls_mopl::PlannerSettings,
    #[serde(skip_serializing_if = "Option::is_none")]
    legibility: Option<LegibilityScore>,
    drones: Vec<DroneJson<'a>>,
}

/// What every fleet flight of a run shares.
pub(crate) struct FleetFlight<'a> {
    pub sim: &'a SimConfig,
    pub camera: &'a CameraLoopConfig,
    pub mission: &'a MissionConfig,
    /// The camera loop (else truth localization).
    pub camera_loop: bool,
    /// Each FLS's light in its own colour in the long exposure.
    pub colour_per_fls: bool,
    pub rules: SeparationRules,
    pub context: RunContext,
    pub progress: &'a indicatif::ProgressBar,
}

/// The numbers the run's table needs.
pub(crate) struct FleetRow {
    pub illumination_s: f64,
    pub delta_traj_mm: Option<f64>,
    pub flight_s: f64,
    pub landed: bool,
    pub failsafe: Option<String>,
    pub legibility: Option<(String, f64)>,
    /// Simulated seconds flown (all FLSs).
    pub simulated_s: f64,
    /// The letter's `summary.json`, as written.
    pub summary: serde_json::Value,
}

/// Plans the fleet of `k` FLSs for `plan`'s letter (an impossible request is bad input).
pub(crate) fn plan_letter(
    shape: &fls_mopl::letters::Shape,
    plan: &Plan,
    k: usize,
    rules: &SeparationRules,
    levers: &Levers,
    even_spacing: bool,
) -> Result<FleetPlan> {
    let options = PathOptions { smooth_return: false, even_spacing };
    let mut fleet = plan_fleet(shape, &plan.settings, &options, &FleetOptions::with_rules(k, rules))
        .map_err(|e| LabError::bad_input(e.to_string()))?;
    for d in &mut fleet.drones {
        d.trajectory.set_feed_forward(levers.feed_forward);
    }
    Ok(fleet)
}

/// Flies one letter's fleet and writes its files; `plan` is the whole letter (one FLS).
pub(crate) fn fly_letter(
    dir: &Path,
    plan: &Plan,
    fleet: &FleetPlan,
    f: &FleetFlight,
    recognizer: &fls_legibility::Recognizer,
) -> Result<FleetRow> {
    let report = fly_sim_fleet(plan, fleet, f)?;
    let summaries = write_drones(dir, plan, fleet, &report, f)?;
    let union: Vec<FlightRow> = report.reports.iter().flat_map(|r| r.rows.iter().cloned()).collect();
    // The union is measured without centroid alignment: the FLSs' lit samples are not spread over
    // the letter like its setpoints (a slow piece gives more samples), so aligning the centroids
    // would shift the letter; every FLS flies in the one letter frame already.
    let unaligned = fls_metric::DeltaOptions { align_centroids: false, ..Default::default() };
    let delta = fls_metric::log::lit_form(&union, &plan.trajectory, &unaligned, None)
        .ok()
        .map(|r| r.delta_traj_m * 1e3);
    let (min_sep, at_s, pair) = report.closest_approach();
    let failsafe = report.first_failsafe.map(|(i, _, why)| format!("fls-{}: {why}", i + 1));

    let legibility = read_union(dir, &plan.name, &report, f.colour_per_fls, recognizer)?;
    let mut buf = Vec::new();
    plan.trajectory.write_reference_json(&mut buf)?;
    write_atomic(&dir.join("trajectory.json"), &buf)?;

    let k = fleet.drones.len();
    let flight_s = summaries.iter().map(|s| s.flight_s).fold(0.0, f64::max);
    let landed = summaries.iter().all(|s| s.landed);
    let opts = f.rules;
    let json = FleetJson {
        format: "fls-illuminate-fleet",
        version: 1,
        letter: &plan.name,
        fls: k,
        drawing: fleet.drones.iter().filter(|d| !d.pieces.is_empty()).count(),
        illumination_s: fleet.illumination_s,
        illumination_lower_bound_s: fleet.lower_bound_s,
        delta_traj_mm: delta,
        delta_traj_lit_mm: delta,
        delta_traj_aligned: false,
        min_separation_m: min_sep,
        min_separation_at_s: at_s,
        min_separation_fls: [pair.0 + 1, pair.1 + 1],
        planned_min_separation_m: fleet.closest.distance_m,
        landed,
        failsafe: failsafe.clone(),
        flight_s,
        repeats: f.mission.repeat,
        seed: f.context.seed,
        localization: f.context.localization,
        pipeline: f.context.pipeline.unwrap_or(fls_offboard::summary::Pipeline::Fls),
        levers: &f.context.levers,
        min_separation_rule_m: opts.min_separation_m,
        downwash_radius_m: opts.downwash_radius_m,
        downwash_depth_m: opts.downwash_depth_m,
        planner: plan.settings,
        legibility: legibility.clone(),
        drones: fleet
            .drones
            .iter()
            .zip(&summaries)
            .map(|(d, s)| DroneJson {
                fls: d.index,
                folder: format!("fls-{}", d.index),
                spot_m: [d.spot.x, d.spot.y, d.spot.z],
                pieces: d
                    .pieces
                    .iter()
                    .map(|&p| {
                        let q = &fleet.pieces[p];
                        [q.stroke, q.part, q.parts]
                    })
                    .collect(),
                parked: d.pieces.is_empty(),
                start_delay_s: d.start_delay_s,
                wait_s: d.wait_s,
                summary: s,
            })
            .collect(),
    };
    write_atomic(&dir.join("summary.json"), serde_json::to_string_pretty(&json)?.as_bytes())?;
    let summary = serde_json::to_value(&json)?;
    Ok(FleetRow {
        illumination_s: fleet.illumination_s,
        delta_traj_mm: delta,
        flight_s,
        landed,
        failsafe,
        legibility: legibility.map(|l| (l.read, l.intended_score)),
        simulated_s: report.reports.iter().map(|r| r.rows.last().map_or(0.0, |x| x.t_s)).sum(),
        summary,
    })
}

/// The mission every FLS of a fleet flies: `mission` with a common start of the first pass, late
/// enough for the slowest takeoff (every FLS holds at its spot until then), and the last pass's
/// return flown (back to its spot).
pub(crate) fn fleet_mission(mission: &MissionConfig) -> MissionConfig {
    let start_at_s = mission.ground_s + 8.0 + mission.approach_s + mission.hold_s;
    MissionConfig { start_at_s: Some(start_at_s), last_pass_return: true, ..mission.clone() }
}

/// Flies the fleet of one letter in fresh simulators on one clock (each FLS from its spot, seeded
/// apart), every FLS holding at its spot until the common start.
fn fly_sim_fleet(plan: &Plan, fleet: &FleetPlan, f: &FleetFlight) -> Result<fls_offboard::FleetReport> {
    let k = fleet.drones.len();
    let trajectories: Vec<Trajectory> = fleet.drones.iter().map(|d| d.trajectory.clone()).collect();
    let mission = fleet_mission(f.mission);
    let progress = f.progress;
    fly_fleet(
        &trajectories,
        &mission,
        |i| -> Result<SimVehicle> {
            let spot = fleet.drones[i].spot;
            let sim = SimConfig {
                seed: f.sim.seed.wrapping_add(i as u64),
                takeoff_spot_ne_m: [spot.y, spot.x],
                ..f.sim.clone()
            };
            // On its own camera, an FLS resting on its spot reports that spot until it sees a marker.
            let camera = f.camera_loop.then(|| CameraLoopConfig {
                launch_position_ned_m: Some(nalgebra::Point3::new(spot.y, spot.x, 0.0)),
                ..f.camera.clone()
            });
            Ok(crate::vehicle::start_vehicle(sim, camera.as_ref())?.0)
        },
        |_, row: &FlightRow| {
            if ((row.t_s * 120.0).round() as u64).is_multiple_of(12 * k as u64) {
                progress.inc(1);
            }
        },
    )
    .step(|| format!("flying {} with {k} FLSs", plan.name))
}

/// Writes each FLS's `fls-<i>/trajectory.json` and `flight.csv` and returns their summaries.
fn write_drones(
    dir: &Path,
    plan: &Plan,
    fleet: &FleetPlan,
    report: &fls_offboard::FleetReport,
    f: &FleetFlight,
) -> Result<Vec<RunSummary>> {
    let mut summaries = Vec::with_capacity(fleet.drones.len());
    for (i, (d, r)) in fleet.drones.iter().zip(&report.reports).enumerate() {
        let sub = dir.join(format!("fls-{}", i + 1));
        create_dir(&sub)?;
        let mut buf = Vec::new();
        d.trajectory.write_reference_json(&mut buf)?;
        write_atomic(&sub.join("trajectory.json"), &buf)?;
        let mut csv = Vec::new();
        write_flight_csv(&r.rows, &mut csv)?;
        write_atomic(&sub.join("flight.csv"), &csv)?;
        let context = RunContext { letter: format!("{} fls-{}", plan.name, i + 1), ..f.context.clone() };
        summaries.push(summarize(r, &d.trajectory, &context));
    }
    Ok(summaries)
}

/// One long exposure of every FLS's light, in the LED plan's colours or one colour per FLS,
/// written as `long_exposure.png` and read; `None` when no LED was ever on.
fn read_union(
    dir: &Path,
    letter: &str,
    report: &fls_offboard::FleetReport,
    colour_per_fls: bool,
    recognizer: &fls_legibility::Recognizer,
) -> Result<Option<LegibilityScore>> {
    let mut light = Vec::new();
    for (i, r) in report.reports.iter().enumerate() {
        let mut leds = r.led_per_row();
        if colour_per_fls {
            let rgb = fls_render::FLS_PALETTE[i % fls_render::FLS_PALETTE.len()];
            for l in &mut leds {
                l.rgb = rgb;
            }
        }
        light.extend(fls_render::exposure::flight_light_led(&r.rows, &leds, None)?);
    }
    Ok(match crate::reading::expose_and_read(recognizer, &light)? {
        Some((pixmap, reading)) => {
            write_atomic(&dir.join("long_exposure.png"), &fls_render::raster::encode_png(&pixmap)?)?;
            Some(crate::reading::score_of(&reading, letter))
        }
        None => None,
    })
}
