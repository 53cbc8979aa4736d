//! `fls metric`: Δ_Traj of a flight log (`flight.csv` or `vicon.json`) against a trajectory file
//! (DESIGN §6). The numbers come from `fls-metric`; this file only reads files and prints.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use fls_metric::{
    compare, flown_positions, vicon_positions, DeltaOptions, DeltaReport, FlownLog, Samples, TargetShape,
    TrajectoryTarget, Window,
};
use serde::Serialize;

use crate::exit::bad_input;

/// Arguments of `fls metric`.
#[derive(clap::Args, Debug)]
pub struct MetricArgs {
    /// The flight log: our `flight.csv`, or a motion-capture `vicon.json` ({"frames": [{"t_s", "tvec"}]},
    /// letter frame, m). Recognised by extension, else by content.
    #[arg(long, value_name = "FILE")]
    pub flight: PathBuf,
    /// The trajectory: reference JSON (as `fls plan` writes), or the trajectory CSV (`.csv`).
    #[arg(long, value_name = "FILE")]
    pub trajectory: PathBuf,
    /// Only samples with T0 <= t_s <= T1 (seconds, the log's clock). For `flight.csv` this is in
    /// addition to the phase / LED selection; for `vicon.json` it is the only selection.
    #[arg(long, value_name = "T0:T1")]
    pub window: Option<String>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Measure to the polyline through the setpoints (nearest point on any segment) instead of to
    /// the nearest setpoint.
    #[arg(long)]
    pub polyline: bool,
    /// Do not translate the two point sets to a common centroid first.
    #[arg(long)]
    pub no_align: bool,
    /// For `flight.csv`: the paper form uses every row (or every row in --window) instead of the
    /// rows with `phase == trajectory`.
    #[arg(long)]
    pub all_phases: bool,
}

/// One form's numbers, in millimetres.
#[derive(Serialize)]
struct FormJson {
    /// Which flown samples: `phase == trajectory`, `led == 1`, `all rows`, `all frames`.
    samples: String,
    /// Which trajectory points: `all setpoints` or `lit fragments`.
    trajectory_points_selected: String,
    flown_samples: usize,
    trajectory_points: usize,
    /// Δ_Traj: RMS of flown → nearest trajectory point (or polyline point).
    delta_traj_mm: f64,
    /// Reverse direction (the reference script's): RMS of trajectory point → nearest flown sample.
    reverse_rms_mm: f64,
    /// (delta_traj + reverse_rms) / 2.
    chamfer_mm: f64,
    /// max of the two directed maxima.
    hausdorff_mm: f64,
    max_flown_to_trajectory_mm: f64,
    max_trajectory_to_flown_mm: f64,
}

impl FormJson {
    fn new(r: &DeltaReport, samples: &str, target: &TrajectoryTarget) -> Self {
        Self {
            samples: samples.into(),
            trajectory_points_selected: target.selection.clone(),
            flown_samples: r.flown_samples,
            trajectory_points: r.trajectory_points,
            delta_traj_mm: r.delta_traj_m * 1e3,
            reverse_rms_mm: r.reverse_rms_m * 1e3,
            chamfer_mm: r.chamfer_m * 1e3,
            hausdorff_mm: r.hausdorff_m * 1e3,
            max_flown_to_trajectory_mm: r.max_flown_to_trajectory_m * 1e3,
            max_trajectory_to_flown_mm: r.max_trajectory_to_flown_m * 1e3,
        }
    }
}

#[derive(Serialize)]
struct MetricJson {
    format: &'static str,
    version: u32,
    flight: String,
    /// `flight.csv` or `vicon.json`.
    log_kind: &'static str,
    trajectory: String,
    /// `points` (nearest setpoint) or `polyline`.
    target: &'static str,
    centroid_alignment: bool,
    window_s: Option<[f64; 2]>,
    /// The paper form's Δ_Traj (DESIGN §6), mm.
    delta_traj_mm: f64,
    /// The lit form's Δ_Traj, mm; null for a `vicon.json` (no LED column) or when the LED never shone.
    delta_traj_lit_mm: Option<f64>,
    paper: FormJson,
    lit: Option<FormJson>,
    /// Why `lit` is null, when it is.
    lit_note: Option<String>,
}

/// The run summary (`summary.json`) in the log's folder, when there is one (`fls illuminate` and
/// `fls fly --output` write it beside `flight.csv` and `vicon.json`).
fn summary_beside(log: &Path) -> Option<serde_json::Value> {
    let path = log.parent().unwrap_or(Path::new(".")).join("summary.json");
    let value: serde_json::Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    (value.get("format").and_then(|f| f.as_str()) == Some(fls_offboard::summary::SUMMARY_FORMAT))
        .then_some(value)
}

/// A `flight.csv` whose summary states another row count was cut short (or is not the summary's).
fn check_row_count(rows: usize, summary: Option<&serde_json::Value>, flight_name: &str) -> Result<()> {
    let Some(want) = summary.and_then(|s| s.get("log_rows")).and_then(|n| n.as_u64()) else { return Ok(()) };
    if want as usize != rows {
        return Err(bad_input(format!(
            "--flight {flight_name}: {rows} rows, but the summary.json beside it says {want} (`log_rows`): \
             the log is truncated or not the one the summary describes"
        )));
    }
    Ok(())
}

/// For a `vicon.json` without --window: the trajectory window the summary beside it gives
/// (`trajectory_window_s`, on the log's clock; plus `start_unix_s` when the frames are stamped in
/// Unix time, as `fls sim serve` stamps them).
fn window_from_summary(log: &FlownLog, summary: Option<&serde_json::Value>) -> Option<Window> {
    let FlownLog::Vicon(v) = log else { return None };
    let s = summary?;
    let w = s.get("trajectory_window_s")?.as_array()?;
    let (a, b) = (w.first()?.as_f64()?, w.get(1)?.as_f64()?);
    let unix = v.frames.first().is_some_and(|f| f.t_s > 1e8);
    let offset = if unix { s.get("start_unix_s")?.as_f64()? } else { 0.0 };
    Window::new(a + offset, b + offset).ok()
}

/// Runs `fls metric`.
pub fn run(args: MetricArgs) -> Result<()> {
    let explicit_window = match &args.window {
        Some(text) => Some(text.parse::<Window>().map_err(|e| bad_input(format!("--window: {e}")))?),
        None => None,
    };
    let flight_name = args.flight.display().to_string();
    let bytes = std::fs::read(&args.flight)
        .map_err(|e| bad_input(format!("--flight {flight_name}: cannot read: {e}")))?;
    let log = FlownLog::parse(&bytes, &flight_name).map_err(|e| bad_input(format!("--flight {e}")))?;
    let summary = summary_beside(&args.flight);
    if let FlownLog::Flight(rows) = &log {
        check_row_count(rows.len(), summary.as_ref(), &flight_name)?;
    }
    let summary_window =
        if explicit_window.is_none() { window_from_summary(&log, summary.as_ref()) } else { None };
    if let Some(w) = &summary_window {
        eprintln!(
            "fls metric: {flight_name}: the trajectory window {:.3}:{:.3} s from the summary.json beside it (--window overrides)",
            w.t0_s, w.t1_s
        );
    }
    let window = explicit_window.or(summary_window);
    let trajectory = crate::cmd::read_trajectory(&args.trajectory)?;
    let options = DeltaOptions {
        shape: if args.polyline { TargetShape::Polyline } else { TargetShape::Points },
        align_centroids: !args.no_align,
    };
    let in_window = |s: &str| match &window {
        Some(w) => format!("{s}, t_s in [{}, {}]", w.t0_s, w.t1_s),
        None => s.to_string(),
    };
    let all = TrajectoryTarget::all(&trajectory);
    let lit_target = TrajectoryTarget::lit(&trajectory);
    let (paper_samples, paper_flown, lit) = match &log {
        FlownLog::Flight(rows) => {
            let s = if args.all_phases { Samples::All } else { Samples::TrajectoryPhase };
            let lit_flown = flown_positions(rows, Samples::LedOn, window.as_ref());
            let lit = if lit_flown.is_empty() {
                Err(format!("no rows with {}", in_window(Samples::LedOn.describe())))
            } else if lit_target.points.is_empty() {
                Err("the trajectory has no lit fragments".to_string())
            } else {
                Ok(lit_flown)
            };
            (in_window(s.describe()), flown_positions(rows, s, window.as_ref()), lit)
        }
        FlownLog::Vicon(v) => (
            in_window("all frames"),
            vicon_positions(v, window.as_ref()),
            Err("a vicon.json has no LED column".to_string()),
        ),
    };
    if paper_flown.is_empty() {
        return Err(bad_input(format!("--flight {flight_name}: no samples selected ({paper_samples})")));
    }
    let paper =
        compare(&paper_flown, &all, &options).map_err(|e| bad_input(format!("{flight_name}: {e}")))?;
    let (lit_report, lit_note) = match lit {
        Ok(flown) => (
            Some(
                compare(&flown, &lit_target, &options)
                    .map_err(|e| bad_input(format!("{flight_name}: {e}")))?,
            ),
            None,
        ),
        Err(note) => (None, Some(note)),
    };
    let lit_samples = in_window(Samples::LedOn.describe());
    let out = MetricJson {
        format: "fls-metric",
        version: 1,
        flight: flight_name.clone(),
        log_kind: log.kind(),
        trajectory: args.trajectory.display().to_string(),
        target: options.shape.as_str(),
        centroid_alignment: options.align_centroids,
        window_s: window.map(|w| [w.t0_s, w.t1_s]),
        delta_traj_mm: paper.delta_traj_m * 1e3,
        delta_traj_lit_mm: lit_report.map(|r| r.delta_traj_m * 1e3),
        paper: FormJson::new(&paper, &paper_samples, &all),
        lit: lit_report.as_ref().map(|r| FormJson::new(r, &lit_samples, &lit_target)),
        lit_note,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out).context("writing JSON")?);
        return Ok(());
    }
    println!("flight      {} ({})", out.flight, out.log_kind);
    println!("trajectory  {}", out.trajectory);
    println!(
        "measured to {}{}",
        if args.polyline { "the polyline through the setpoints" } else { "the nearest setpoint" },
        if options.align_centroids { ", centroids aligned" } else { ", no alignment" }
    );
    println!();
    println!(
        "{:<8} {:<40} {:>8} {:>7} {:>10} {:>10} {:>10} {:>12}",
        "form", "samples", "flown", "points", "Δ_Traj mm", "reverse mm", "chamfer mm", "hausdorff mm"
    );
    let line = |name: &str, f: &FormJson| {
        println!(
            "{:<8} {:<40} {:>8} {:>7} {:>10.3} {:>10.3} {:>10.3} {:>12.3}",
            name,
            f.samples,
            f.flown_samples,
            f.trajectory_points,
            f.delta_traj_mm,
            f.reverse_rms_mm,
            f.chamfer_mm,
            f.hausdorff_mm
        );
    };
    line("paper", &out.paper);
    match &out.lit {
        Some(f) => line("lit", f),
        None => println!("{:<8} ({})", "lit", out.lit_note.as_deref().unwrap_or("not available")),
    }
    Ok(())
}
