//! What a run writes: each letter's folder (trajectory, logs, summary, pictures), the run's
//! `summary.json` and its table.

use std::fmt::Write as _;
use std::path::Path;

use fls_core::flight_log::{write_flight_csv, FlightRow, Phase, ViconFrame, ViconLog};
use fls_core::vehicle::LedCommand;
use fls_core::Trajectory;
use fls_metric::{flown_positions, DeltaOptions, Samples, TrajectoryTarget};
use fls_mopl::Plan;
use fls_offboard::summary::{trajectory_window_s, write_summary, Localization, Pipeline, RunSummary};
use serde::Serialize;

use crate::error::{LabError, Result, StepContext};
use crate::files::write_atomic;

/// One letter's result, for the run's table.
#[derive(Clone, Debug, Serialize)]
pub struct RunRow {
    /// The letter (or shape) flown.
    pub letter: String,
    /// LED on to LED off in one pass, s.
    pub illumination_s: f64,
    /// Δ_Traj, paper form, mm (`None` when no trajectory was flown).
    pub delta_traj_mm: Option<f64>,
    /// Δ_Traj, lit form, mm.
    pub delta_traj_lit_mm: Option<f64>,
    /// Takeoff to landed, s.
    pub flight_s: f64,
    /// On the ground and disarmed at the end.
    pub landed: bool,
    /// The failsafe that ended the flight early, if one did.
    pub failsafe: Option<String>,
    /// The character read in the long exposure and the intended letter's score.
    pub legibility: Option<(String, f64)>,
    /// The letter's folder.
    pub folder: String,
}

impl RunRow {
    /// The row of a letter flown by one FLS, from its summary.
    pub fn of_summary(summary: &RunSummary, folder: String) -> Self {
        RunRow {
            letter: summary.letter.clone(),
            illumination_s: summary.illumination_s,
            delta_traj_mm: summary.delta_traj_mm,
            delta_traj_lit_mm: summary.delta_traj_lit_mm,
            flight_s: summary.flight_s,
            landed: summary.landed,
            failsafe: summary.failsafe.clone(),
            legibility: summary.legibility.as_ref().map(|l| (l.read.clone(), l.intended_score)),
            folder,
        }
    }
}

/// The whole run's `summary.json`.
#[derive(Serialize)]
pub(crate) struct RunFile<'a> {
    pub format: &'static str,
    pub version: u32,
    pub seed: u64,
    pub localization: Localization,
    pub pipeline: Pipeline,
    pub repeats: u32,
    pub letters: &'a [RunSummary],
    /// Letters flown by several FLSs (`--fls K`), each as its `<letter>/summary.json`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub fleets: Vec<serde_json::Value>,
    pub table: &'a [RunRow],
    pub paper_table_1: [(&'static str, f64, f64); 4],
    pub simulated_s: f64,
    pub wall_s: f64,
}

pub(crate) fn attribution_markdown(attributions: &[fls_metric::Attribution]) -> String {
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

/// One FLS's flight of one letter: its plan, its log, and the LED command in effect at each row.
#[derive(Clone, Copy)]
pub(crate) struct LetterFlight<'a> {
    pub plan: &'a Plan,
    pub rows: &'a [FlightRow],
    pub leds: &'a [LedCommand],
}

/// Writes one letter's files: trajectory, flight log, motion-capture log, summary and pictures
/// ; a warning when the figures with
/// text could not be drawn (no fonts).
pub(crate) fn write_letter(
    dir: &Path,
    flight: &LetterFlight,
    summary: &mut RunSummary,
    recognizer: &fls_legibility::Recognizer,
) -> Result<Option<String>> {
    let LetterFlight { plan, rows, leds } = *flight;
    let t = &plan.trajectory;
    // The long exposure: each step in the colour and brightness the LED showed (the plan's style
    // of its fragment). Read for legibility here; written with the other pictures.
    let light = fls_render::exposure::flight_light_led(rows, leds, None)?;
    let exposure = crate::reading::expose_and_read(recognizer, &light)?;
    let text = summary.text.clone();
    summary.legibility = exposure.as_ref().map(|(pixmap, reading)| match &text {
        Some(text) => crate::reading::score_of_text(recognizer, pixmap, reading, text),
        None => crate::reading::score_of(reading, &plan.name),
    });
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
    write_summary(&path, summary).step(|| format!("writing {}", path.display()))?;
    match write_pictures(dir, plan.name.as_str(), t, rows, exposure.as_ref(), summary) {
        // The data files are complete; a machine without fonts only loses the figures with text.
        Err(e @ LabError::Render(fls_render::RenderError::NoFonts)) => {
            Ok(Some(format!("{}: figures with text skipped ({e}); install fonts-dejavu-core", plan.name)))
        }
        other => other.map(|()| None),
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

pub(crate) fn table_markdown(table: &[RunRow], simulated_s: f64, wall_s: f64) -> String {
    let paper = |l: &str| {
        crate::planning::PAPER_TABLE_1
            .iter()
            .find(|(letter, _, _)| *letter == l)
            .map_or("–".to_string(), |(_, duration_s, delta_mm)| format!("{duration_s:.0} / {delta_mm:.0}"))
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
