//! `fls metric`: Δ_Traj of a flight log (`flight.csv` or `vicon.json`) against a trajectory file
//! (DESIGN §6). The measurement is `fls_lab::measuring`'s (numbers from `fls-metric`); this file reads flags
//! and prints.

use std::path::PathBuf;

use anyhow::{Context, Result};
use fls_lab::measuring::{measure_files, MetricRequest};
use fls_metric::{DeltaOptions, TargetShape, Window};

use crate::exit::bad_input;

// Arguments of `fls metric`.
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
    let window = args.window.as_deref().map(str::parse::<Window>).transpose();
    let request = MetricRequest {
        flight: &args.flight,
        trajectory: &args.trajectory,
        window: window.map_err(|e| bad_input(format!("--window: {e}")))?,
        options: DeltaOptions {
            shape: if args.polyline { TargetShape::Polyline } else { TargetShape::Points },
            align_centroids: !args.no_align,
        },
        all_phases: args.all_phases,
    };
    let measured = measure_files(&request)?;
    if let Some(w) = &measured.summary_window {
        eprintln!(
            "fls metric: {}: the trajectory window {:.3}:{:.3} s from the summary.json beside it (--window overrides)",
            args.flight.display(),
            w.t0_s,
            w.t1_s
        );
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&measured.report).context("writing JSON")?);
    } else {
        print!("{}", measured.report.table());
    }
    Ok(())
}
