//! `fls metric` as a library: a flight log file (`flight.csv` or `vicon.json`) measured against a
//! trajectory file, in the window the summary beside the log gives unless one is asked for; a log
//! that does not match its summary (truncated, or another flight's) is refused. Errors name the
//! flags (`--flight`, `--trajectory`), as the rest of `fls-lab` does.

use std::path::Path;

use fls_metric::report::{measure, Measurement, MetricReport};
use fls_metric::{DeltaOptions, FlownLog, MetricError, Window};
use fls_offboard::summary;

use crate::error::{LabError, Result};

/// What to measure.
#[derive(Debug, Clone)]
pub struct MetricRequest<'a> {
    /// The flight log (`--flight`).
    pub flight: &'a Path,
    /// The trajectory file (`--trajectory`).
    pub trajectory: &'a Path,
    /// The window asked for (`--window`); `None` takes the summary's, if there is one beside.
    pub window: Option<Window>,
    /// Target shape and centroid alignment.
    pub options: DeltaOptions,
    /// For `flight.csv`: the paper form uses every row instead of the trajectory phase.
    pub all_phases: bool,
}

/// A measurement and where its window came from.
#[derive(Debug)]
pub struct Measured {
    /// The report (`fls metric` prints it as a table or JSON).
    pub report: MetricReport,
    /// The window taken from the `summary.json` beside the log, when none was asked for.
    pub summary_window: Option<Window>,
}

/// Measures Δ_Traj of `request.flight` against `request.trajectory`.
///
/// # Errors
/// Bad input naming the flag and the file: an unreadable or malformed log, a log whose row count
/// is not its summary's (`log_rows`), a missing or malformed trajectory, no samples selected.
pub fn measure_files(request: &MetricRequest<'_>) -> Result<Measured> {
    let flight_name = request.flight.display().to_string();
    let bytes = fls_core::files::read_input(request.flight)
        .map_err(|e| crate::files::cannot_read("--flight", request.flight, e))?;
    let log =
        FlownLog::parse(&bytes, &flight_name).map_err(|e| LabError::BadInput(format!("--flight {e}")))?;
    let beside = summary::summary_beside(request.flight);
    let summary_window = summary::log_context(&log, beside.as_ref()).map_err(|(rows, want)| {
        LabError::BadInput(format!(
            "--flight {flight_name}: {rows} rows, but the summary.json beside it says {want} (`log_rows`): \
             the log is truncated or not the one the summary describes"
        ))
    })?;
    let summary_window = summary_window.filter(|_| request.window.is_none());
    let trajectory = crate::files::read_trajectory(request.trajectory)?;
    let trajectory_name = request.trajectory.display().to_string();
    let measurement = Measurement {
        log: &log,
        flight_name: &flight_name,
        trajectory: &trajectory,
        trajectory_name: &trajectory_name,
        window: request.window.or(summary_window),
        options: request.options,
        all_phases: request.all_phases,
    };
    let report = measure(&measurement).map_err(|e| match e {
        MetricError::NoFlownSamples { selection } => {
            LabError::BadInput(format!("--flight {flight_name}: no samples selected ({selection})"))
        }
        other => LabError::BadInput(format!("{flight_name}: {other}")),
    })?;
    Ok(Measured { report, summary_window })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use fls_core::flight_log::{write_flight_csv, FlightRow, Phase};

    /// N planned, and a log that flew it exactly (one trajectory-phase row per setpoint).
    fn n_and_its_flight(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf, usize) {
        let request = crate::PlanRequest::default();
        let plans = request.plan(&request.shapes("N").unwrap(), false).unwrap();
        let trajectory = &plans[0].trajectory;
        let t_path = dir.join("N.json");
        let mut bytes = Vec::new();
        trajectory.write_reference_json(&mut bytes).unwrap();
        std::fs::write(&t_path, bytes).unwrap();
        let rows: Vec<FlightRow> = trajectory
            .setpoints()
            .map(|sp| FlightRow {
                pass: 1,
                led: u8::from(sp.state.is_lit()),
                ..FlightRow::at(sp.t_s, sp.position, Phase::Trajectory)
            })
            .collect();
        let f_path = dir.join("flight.csv");
        let mut csv = Vec::new();
        write_flight_csv(&rows, &mut csv).unwrap();
        std::fs::write(&f_path, csv).unwrap();
        (t_path, f_path, rows.len())
    }

    fn request<'a>(flight: &'a Path, trajectory: &'a Path) -> MetricRequest<'a> {
        MetricRequest {
            flight,
            trajectory,
            window: None,
            options: DeltaOptions::default(),
            all_phases: false,
        }
    }

    #[test]
    fn a_flight_that_flew_its_trajectory_measures_zero() {
        let dir = tempfile::tempdir().unwrap();
        let (t, f, _) = n_and_its_flight(dir.path());
        let measured = measure_files(&request(&f, &t)).unwrap();
        assert!(measured.summary_window.is_none());
        // Rows print positions to the log's precision: a flight on its setpoints is within 1 mm.
        assert!(measured.report.delta_traj_mm < 1.0, "{}", measured.report.delta_traj_mm);
    }

    #[test]
    fn a_log_shorter_than_its_summary_says_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (t, f, rows) = n_and_its_flight(dir.path());
        let summary = serde_json::json!({"format": summary::SUMMARY_FORMAT, "log_rows": rows + 5});
        std::fs::write(dir.path().join("summary.json"), summary.to_string()).unwrap();
        let err = measure_files(&request(&f, &t)).unwrap_err();
        assert!(err.is_bad_input());
        assert!(
            err.to_string()
                .contains(&format!("{rows} rows, but the summary.json beside it says {}", rows + 5)),
            "{err}"
        );
    }

    #[test]
    fn missing_files_name_their_flag() {
        let dir = tempfile::tempdir().unwrap();
        let (t, f, _) = n_and_its_flight(dir.path());
        let none = dir.path().join("none.csv");
        assert!(measure_files(&request(&none, &t)).unwrap_err().to_string().starts_with("--flight "));
        let err = measure_files(&request(&f, &none)).unwrap_err();
        assert!(err.is_bad_input() && err.to_string().starts_with("--trajectory "), "{err}");
    }
}
