//! `fls metric`: Δ_Traj of a flight log (`flight.csv` or `vicon.json`) against a trajectory file
//! (DESIGN §6). The numbers come from `fls-metric`; this file only reads files and prints.

use std::path::PathBuf;

use anyhow::{Context, Result};
use fls_metric::report::{measure, Measurement};
use fls_metric::{DeltaOptions, FlownLog, MetricError, TargetShape, Window};
use fls_offboard::summary;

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
    let beside = summary::summary_beside(&args.flight);
    let summary_window = summary::log_context(&log, beside.as_ref()).map_err(|(rows, want)| {
        bad_input(format!(
            "--flight {flight_name}: {rows} rows, but the summary.json beside it says {want} (`log_rows`): \
             the log is truncated or not the one the summary describes"
        ))
    })?;
    let summary_window = summary_window.filter(|_| explicit_window.is_none());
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
    let trajectory_name = args.trajectory.display().to_string();
    let measurement = Measurement {
        log: &log,
        flight_name: &flight_name,
        trajectory: &trajectory,
        trajectory_name: &trajectory_name,
        window,
        options,
        all_phases: args.all_phases,
    };
    let report = measure(&measurement).map_err(|e| match e {
        MetricError::NoFlownSamples { selection } => {
            bad_input(format!("--flight {flight_name}: no samples selected ({selection})"))
        }
        other => bad_input(format!("{flight_name}: {other}")),
    })?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report).context("writing JSON")?);
    } else {
        print!("{}", report.table());
    }
    Ok(())
}
