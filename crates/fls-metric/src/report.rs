//! `fls metric`'s measurement as one call: a flight log (`flight.csv` or `vicon.json`) against a
//! trajectory, in the paper form and the lit form, with every variant (reverse, Chamfer, Hausdorff),
//! as the versioned report `fls metric --json` prints (format `fls-metric`, version 1) and the
//! table it prints without `--json`.

use std::fmt::Write as _;

use fls_core::Trajectory;
use serde::Serialize;

use crate::delta::{compare, DeltaOptions, DeltaReport, TargetShape, TrajectoryTarget};
use crate::error::MetricError;
use crate::log::{flown_positions, vicon_positions, FlownLog, Samples, Window};

/// What to measure.
pub struct Measurement<'a> {
    /// The flight log.
    pub log: &'a FlownLog,
    /// Its name, for the report and messages.
    pub flight_name: &'a str,
    /// The trajectory.
    pub trajectory: &'a Trajectory,
    /// Its name, for the report.
    pub trajectory_name: &'a str,
    /// Only samples in this window (log clock).
    pub window: Option<Window>,
    /// Target shape and centroid alignment.
    pub options: DeltaOptions,
    /// For `flight.csv`: the paper form uses every row instead of the trajectory phase.
    pub all_phases: bool,
}

/// One form's numbers, in millimetres.
#[derive(Debug, Serialize)]
pub struct FormReport {
    /// Which flown samples: `phase == trajectory`, `led == 1`, `all rows`, `all frames`.
    pub samples: String,
    /// Which trajectory points: `all setpoints` or `lit fragments`.
    pub trajectory_points_selected: String,
    /// Flown samples compared.
    pub flown_samples: usize,
    /// Trajectory points compared.
    pub trajectory_points: usize,
    /// Δ_Traj: RMS of flown → nearest trajectory point (or polyline point).
    pub delta_traj_mm: f64,
    /// Reverse direction (the reference script's): RMS of trajectory point → nearest flown sample.
    pub reverse_rms_mm: f64,
    /// (delta_traj + reverse_rms) / 2.
    pub chamfer_mm: f64,
    /// max of the two directed maxima.
    pub hausdorff_mm: f64,
    /// Largest flown → trajectory distance.
    pub max_flown_to_trajectory_mm: f64,
    /// Largest trajectory → flown distance.
    pub max_trajectory_to_flown_mm: f64,
}

impl FormReport {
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

/// The whole measurement.
#[derive(Debug, Serialize)]
pub struct MetricReport {
    /// `fls-metric`.
    pub format: &'static str,
    /// 1.
    pub version: u32,
    /// The flight log's name.
    pub flight: String,
    /// `flight.csv` or `vicon.json`.
    pub log_kind: &'static str,
    /// The trajectory's name.
    pub trajectory: String,
    /// `points` (nearest setpoint) or `polyline`.
    pub target: &'static str,
    /// Centroids aligned first.
    pub centroid_alignment: bool,
    /// The window used, s.
    pub window_s: Option<[f64; 2]>,
    /// The paper form's Δ_Traj (DESIGN §6), mm.
    pub delta_traj_mm: f64,
    /// The lit form's Δ_Traj, mm; null for a `vicon.json` (no LED column) or when the LED never shone.
    pub delta_traj_lit_mm: Option<f64>,
    /// The paper form.
    pub paper: FormReport,
    /// The lit form.
    pub lit: Option<FormReport>,
    /// Why `lit` is null, when it is.
    pub lit_note: Option<String>,
}

/// Measures `m`: [`MetricError::NoFlownSamples`] when the paper form selects nothing.
pub fn measure(m: &Measurement) -> Result<MetricReport, MetricError> {
    let window = m.window.as_ref();
    let in_window = |s: &str| match window {
        Some(w) => format!("{s}, t_s in [{}, {}]", w.t0_s, w.t1_s),
        None => s.to_string(),
    };
    let all = TrajectoryTarget::all(m.trajectory);
    let lit_target = TrajectoryTarget::lit(m.trajectory);
    let (paper_samples, paper_flown, lit) = match m.log {
        FlownLog::Flight(rows) => {
            let s = if m.all_phases { Samples::All } else { Samples::TrajectoryPhase };
            let lit_flown = flown_positions(rows, Samples::LedOn, window);
            let lit = if lit_flown.is_empty() {
                Err(format!("no rows with {}", in_window(Samples::LedOn.describe())))
            } else if lit_target.points.is_empty() {
                Err("the trajectory has no lit fragments".to_string())
            } else {
                Ok(lit_flown)
            };
            (in_window(s.describe()), flown_positions(rows, s, window), lit)
        }
        FlownLog::Vicon(v) => (
            in_window("all frames"),
            vicon_positions(v, window),
            Err("a vicon.json has no LED column".to_string()),
        ),
    };
    if paper_flown.is_empty() {
        return Err(MetricError::NoFlownSamples { selection: paper_samples });
    }
    let paper = compare(&paper_flown, &all, &m.options)?;
    let (lit_report, lit_note) = match lit {
        Ok(flown) => (Some(compare(&flown, &lit_target, &m.options)?), None),
        Err(note) => (None, Some(note)),
    };
    let lit_samples = in_window(Samples::LedOn.describe());
    Ok(MetricReport {
        format: "fls-metric",
        version: 1,
        flight: m.flight_name.to_string(),
        log_kind: m.log.kind(),
        trajectory: m.trajectory_name.to_string(),
        target: m.options.shape.as_str(),
        centroid_alignment: m.options.align_centroids,
        window_s: m.window.map(|w| [w.t0_s, w.t1_s]),
        delta_traj_mm: paper.delta_traj_m * 1e3,
        delta_traj_lit_mm: lit_report.map(|r| r.delta_traj_m * 1e3),
        paper: FormReport::new(&paper, &paper_samples, &all),
        lit: lit_report.as_ref().map(|r| FormReport::new(r, &lit_samples, &lit_target)),
        lit_note,
    })
}

impl MetricReport {
    /// The report as the table `fls metric` prints.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "flight      {} ({})", self.flight, self.log_kind);
        let _ = writeln!(s, "trajectory  {}", self.trajectory);
        let _ = writeln!(
            s,
            "measured to {}{}",
            if self.target == TargetShape::Polyline.as_str() {
                "the polyline through the setpoints"
            } else {
                "the nearest setpoint"
            },
            if self.centroid_alignment { ", centroids aligned" } else { ", no alignment" }
        );
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "{:<8} {:<40} {:>8} {:>7} {:>10} {:>10} {:>10} {:>12}",
            "form", "samples", "flown", "points", "Δ_Traj mm", "reverse mm", "chamfer mm", "hausdorff mm"
        );
        let mut line = |name: &str, f: &FormReport| {
            let _ = writeln!(
                s,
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
        line("paper", &self.paper);
        match &self.lit {
            Some(f) => line("lit", f),
            None => {
                let _ = writeln!(s, "{:<8} ({})", "lit", self.lit_note.as_deref().unwrap_or("not available"));
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use fls_core::flight_log::{ViconFrame, ViconLog};

    fn n() -> Trajectory {
        let path =
            concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/N_0.4x0.6m_fps30_speed0.75_accel0.1.json");
        Trajectory::read_file(std::path::Path::new(path)).unwrap()
    }

    fn measurement<'a>(log: &'a FlownLog, t: &'a Trajectory, window: Option<Window>) -> Measurement<'a> {
        Measurement {
            log,
            flight_name: "vicon.json",
            trajectory: t,
            trajectory_name: "N.json",
            window,
            options: DeltaOptions::default(),
            all_phases: false,
        }
    }

    #[test]
    fn a_vicon_log_on_the_setpoints_measures_zero_and_has_no_lit_form() {
        let t = n();
        let points = t.all_points();
        let frames = points
            .iter()
            .enumerate()
            .map(|(i, p)| ViconFrame { t_s: i as f64 / 30.0, tvec: [p.x, p.y, p.z] });
        let log = FlownLog::Vicon(ViconLog { frames: frames.collect() });
        let report = measure(&measurement(&log, &t, None)).unwrap();
        assert!(report.delta_traj_mm < 1e-6, "{}", report.delta_traj_mm);
        assert!(report.lit.is_none() && report.delta_traj_lit_mm.is_none());
        assert_eq!(report.lit_note.as_deref(), Some("a vicon.json has no LED column"));
        assert!(report.table().contains("lit      (a vicon.json has no LED column)"), "{}", report.table());
        // A window after the last frame selects nothing, and says which selection was empty.
        let late = Window::new(1e6, 2e6).unwrap();
        let e = measure(&measurement(&log, &t, Some(late))).unwrap_err();
        assert!(
            matches!(&e, MetricError::NoFlownSamples { selection } if selection.contains("all frames, t_s in [1000000")),
            "{e}"
        );
    }
}
