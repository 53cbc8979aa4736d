//! Which flown samples count (DESIGN §6): the paper form, the lit form, time windows, and reading
//! either kind of flight log (`flight.csv` or `vicon.json`).

use fls_core::flight_log::{read_flight_csv, FlightRow, Phase, ViconLog};
use fls_core::Trajectory;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::delta::{compare, DeltaOptions, DeltaReport, TrajectoryTarget};
use crate::MetricError;

/// A closed time window `[t0_s, t1_s]` on the log's clock, s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// Start, s (inclusive).
    pub t0_s: f64,
    /// End, s (inclusive).
    pub t1_s: f64,
}

impl Window {
    /// A window; its bounds must be finite with `t0_s <= t1_s`.
    pub fn new(t0_s: f64, t1_s: f64) -> Result<Self, MetricError> {
        let w = Self { t0_s, t1_s };
        w.validate()?;
        Ok(w)
    }

    /// Checks the bounds.
    pub fn validate(&self) -> Result<(), MetricError> {
        let bad = |problem: &str| MetricError::InvalidWindow {
            t0_s: self.t0_s,
            t1_s: self.t1_s,
            problem: problem.into(),
        };
        if !self.t0_s.is_finite() || !self.t1_s.is_finite() {
            return Err(bad("bounds must be finite numbers of seconds"));
        }
        if self.t0_s > self.t1_s {
            return Err(bad("start must not be after end"));
        }
        Ok(())
    }

    /// True when `t_s` lies in the window.
    pub fn contains(&self, t_s: f64) -> bool {
        self.t0_s <= t_s && t_s <= self.t1_s
    }
}

impl std::str::FromStr for Window {
    type Err = MetricError;
    /// Parses `T0:T1` (seconds).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = |problem: String| MetricError::WindowText { problem };
        let (a, b) =
            s.split_once(':').ok_or_else(|| bad(format!("{s:?} is not of the form T0:T1 (seconds)")))?;
        let num = |v: &str| {
            v.trim().parse::<f64>().map_err(|_| bad(format!("{v:?} in {s:?} is not a number of seconds")))
        };
        Window::new(num(a)?, num(b)?)
    }
}

/// Which rows of a `flight.csv` count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Samples {
    /// Rows whose `phase` is `trajectory` (all passes): the paper form.
    TrajectoryPhase,
    /// Rows whose `led` is 1: the lit form.
    LedOn,
    /// Every row.
    All,
}

impl Samples {
    /// True when `row` counts.
    pub fn admits(self, row: &FlightRow) -> bool {
        match self {
            Self::TrajectoryPhase => row.phase == Phase::Trajectory,
            Self::LedOn => row.led == 1,
            Self::All => true,
        }
    }

    /// A description for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Self::TrajectoryPhase => "phase == trajectory",
            Self::LedOn => "led == 1",
            Self::All => "all rows",
        }
    }
}

fn describe(samples: &str, window: Option<&Window>) -> String {
    match window {
        Some(w) => format!("{samples}, t_s in [{}, {}]", w.t0_s, w.t1_s),
        None => samples.to_string(),
    }
}

/// True when there is no window or `t_s` lies in it.
fn in_window(window: Option<&Window>, t_s: f64) -> bool {
    match window {
        Some(w) => w.contains(t_s),
        None => true,
    }
}

/// The true positions of the rows that count (and lie in `window`, when given), letter frame, m.
pub fn flown_positions(rows: &[FlightRow], samples: Samples, window: Option<&Window>) -> Vec<Point3<f64>> {
    rows.iter().filter(|r| samples.admits(r) && in_window(window, r.t_s)).map(FlightRow::position).collect()
}

/// The positions of a motion-capture log (those in `window`, when given), letter frame, m.
pub fn vicon_positions(log: &ViconLog, window: Option<&Window>) -> Vec<Point3<f64>> {
    log.frames.iter().filter(|f| in_window(window, f.t_s)).map(|f| Point3::from(f.tvec)).collect()
}

fn non_empty(points: Vec<Point3<f64>>, selection: String) -> Result<Vec<Point3<f64>>, MetricError> {
    if points.is_empty() {
        return Err(MetricError::NoFlownSamples { selection });
    }
    Ok(points)
}

/// The paper form with all its variants: rows with `phase == trajectory` (in `window`) against every
/// setpoint of the trajectory (`start_position` and all fragments).
pub fn paper_form(
    rows: &[FlightRow],
    trajectory: &Trajectory,
    options: &DeltaOptions,
    window: Option<&Window>,
) -> Result<DeltaReport, MetricError> {
    let s = Samples::TrajectoryPhase;
    let flown = non_empty(flown_positions(rows, s, window), describe(s.describe(), window))?;
    compare(&flown, &TrajectoryTarget::all(trajectory), options)
}

/// The lit form with all its variants: rows with `led == 1` (in `window`) against the setpoints of
/// the lit fragments only.
pub fn lit_form(
    rows: &[FlightRow],
    trajectory: &Trajectory,
    options: &DeltaOptions,
    window: Option<&Window>,
) -> Result<DeltaReport, MetricError> {
    let s = Samples::LedOn;
    let flown = non_empty(flown_positions(rows, s, window), describe(s.describe(), window))?;
    compare(&flown, &TrajectoryTarget::lit(trajectory), options)
}

/// A motion-capture log (which has no phase or LED column) against every setpoint: all frames, or
/// those in `window`.
pub fn vicon_form(
    log: &ViconLog,
    trajectory: &Trajectory,
    options: &DeltaOptions,
    window: Option<&Window>,
) -> Result<DeltaReport, MetricError> {
    let flown = non_empty(vicon_positions(log, window), describe("all frames", window))?;
    compare(&flown, &TrajectoryTarget::all(trajectory), options)
}

/// **`delta_traj_mm`** (DESIGN §6, paper form), in millimetres: true positions while `phase` is
/// `trajectory` vs every setpoint, centroid-aligned, nearest setpoint, RMS.
pub fn delta_traj_mm(rows: &[FlightRow], trajectory: &Trajectory) -> Result<f64, MetricError> {
    Ok(paper_form(rows, trajectory, &DeltaOptions::default(), None)?.delta_traj_m * 1e3)
}

/// **`delta_traj_lit_mm`** (DESIGN §6, lit form), in millimetres: true positions while `led` is 1 vs
/// the setpoints of the lit fragments, centroid-aligned, nearest setpoint, RMS.
pub fn delta_traj_lit_mm(rows: &[FlightRow], trajectory: &Trajectory) -> Result<f64, MetricError> {
    Ok(lit_form(rows, trajectory, &DeltaOptions::default(), None)?.delta_traj_m * 1e3)
}

/// A motion-capture log made from a flight log: the true positions of the rows that `samples`
/// admits, with their times. With [`Samples::TrajectoryPhase`] (the window the paper cut from its
/// Vicon log), [`vicon_form`] on the result equals [`paper_form`] on the rows exactly.
pub fn vicon_from_rows(rows: &[FlightRow], samples: Samples) -> ViconLog {
    ViconLog {
        frames: rows
            .iter()
            .filter(|r| samples.admits(r))
            .map(|r| fls_core::flight_log::ViconFrame { t_s: r.t_s, tvec: [r.x_m, r.y_m, r.z_m] })
            .collect(),
    }
}

/// A flight log of either kind.
#[derive(Debug, Clone, PartialEq)]
pub enum FlownLog {
    /// Our `flight.csv`.
    Flight(Vec<FlightRow>),
    /// The reference's motion-capture shape, `vicon.json`.
    Vicon(ViconLog),
}

impl FlownLog {
    /// `flight.csv` or `vicon.json`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Flight(_) => "flight.csv",
            Self::Vicon(_) => "vicon.json",
        }
    }

    /// Parses a log, recognising its kind: a `.json` name or text starting with `{` is a
    /// `vicon.json`, a `.csv` name or anything else a `flight.csv`. `name` appears in messages.
    pub fn parse(bytes: &[u8], name: &str) -> Result<Self, MetricError> {
        let lower = name.to_ascii_lowercase();
        let first = bytes.iter().copied().find(|b| !b.is_ascii_whitespace());
        let json = if lower.ends_with(".json") {
            true
        } else if lower.ends_with(".csv") {
            false
        } else {
            first == Some(b'{')
        };
        // The core error names the file too; keep only what it says about the content.
        let bad = |e: fls_core::CoreError| {
            let message = match e {
                fls_core::CoreError::Parse { message, .. } => message,
                fls_core::CoreError::Invalid { field, problem, .. } => format!("field `{field}` {problem}"),
                other => other.to_string(),
            };
            MetricError::BadLog { what: name.into(), message }
        };
        if json {
            let log = ViconLog::read_json(bytes, name).map_err(bad)?;
            if log.frames.is_empty() {
                return Err(MetricError::BadLog {
                    what: name.into(),
                    message: "field `frames` is empty".into(),
                });
            }
            Ok(Self::Vicon(log))
        } else {
            let rows = read_flight_csv(bytes, name).map_err(bad)?;
            if rows.is_empty() {
                return Err(MetricError::BadLog {
                    what: name.into(),
                    message: "holds no rows after the header".into(),
                });
            }
            for (i, r) in rows.iter().enumerate() {
                let values = [r.t_s, r.x_m, r.y_m, r.z_m];
                if let Some(v) = values.iter().find(|v| !v.is_finite() || v.abs() > fls_core::MAX_COORDINATE)
                {
                    return Err(MetricError::BadLog {
                        what: name.into(),
                        message: format!(
                            "row {} (line {}): value {v} in t_s/x_m/y_m/z_m is not finite or beyond ±{}",
                            i + 1,
                            i + 2,
                            fls_core::MAX_COORDINATE
                        ),
                    });
                }
                if r.led > 1 {
                    return Err(MetricError::BadLog {
                        what: name.into(),
                        message: format!(
                            "row {} (line {}): field `led` must be 0 or 1, got {}",
                            i + 1,
                            i + 2,
                            r.led
                        ),
                    });
                }
            }
            Ok(Self::Flight(rows))
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn a_window_text_that_is_not_two_numbers_is_quoted_in_the_error() {
        assert_eq!("2:20".parse::<Window>().unwrap(), Window::new(2.0, 20.0).unwrap());
        assert_eq!(
            "5".parse::<Window>().unwrap_err().to_string(),
            "\"5\" is not of the form T0:T1 (seconds)"
        );
        assert_eq!(
            "a:3".parse::<Window>().unwrap_err().to_string(),
            "\"a\" in \"a:3\" is not a number of seconds"
        );
        assert!("3:2".parse::<Window>().unwrap_err().to_string().starts_with("window 3:2: "));
    }

    fn row(t: f64, phase: Phase, led: u8, x: f64) -> FlightRow {
        FlightRow {
            led,
            battery_v: 8.0,
            mode: "GUIDED".into(),
            ..FlightRow::at(t, Point3::new(x, 0.0, 0.0), phase)
        }
    }

    #[test]
    fn selections_and_windows() {
        let rows = vec![
            row(0.0, Phase::Hold, 0, 0.0),
            row(1.0, Phase::Trajectory, 1, 1.0),
            row(2.0, Phase::Trajectory, 0, 2.0),
            row(3.0, Phase::Return, 0, 3.0),
        ];
        assert_eq!(flown_positions(&rows, Samples::TrajectoryPhase, None).len(), 2);
        assert_eq!(flown_positions(&rows, Samples::LedOn, None), vec![Point3::new(1.0, 0.0, 0.0)]);
        let w = Window::new(1.5, 3.0).unwrap();
        assert_eq!(flown_positions(&rows, Samples::All, Some(&w)).len(), 2);
        assert_eq!(
            flown_positions(&rows, Samples::TrajectoryPhase, Some(&w)),
            vec![Point3::new(2.0, 0.0, 0.0)]
        );
    }

    #[test]
    fn vicon_of_the_trajectory_phase_gives_the_paper_form() {
        let p = |x: f64, z: f64| Point3::new(x, 0.0, z);
        let t = Trajectory {
            fps: 30.0,
            reference_duration_s: 0.0,
            start_position: p(0.0, 0.0),
            fragments: vec![fls_core::Fragment {
                state: fls_core::SegmentState::Lit,
                positions: vec![p(0.0, 0.1), p(0.0, 0.2), p(0.1, 0.2)],
                velocities: vec![nalgebra::Vector3::zeros(); 3],
                accelerations: None,
            }],
            meta: Default::default(),
        };
        let rows = vec![
            row(0.0, Phase::Hold, 0, 0.5),
            row(1.0, Phase::Trajectory, 1, 0.01),
            row(2.0, Phase::Trajectory, 1, 0.03),
            row(3.0, Phase::Trajectory, 0, 0.12),
            row(4.0, Phase::Land, 0, 0.4),
        ];
        let v = vicon_from_rows(&rows, Samples::TrajectoryPhase);
        assert_eq!(v.frames.len(), 3);
        let opts = DeltaOptions::default();
        assert_eq!(vicon_form(&v, &t, &opts, None).unwrap(), paper_form(&rows, &t, &opts, None).unwrap());
    }

    #[test]
    fn window_parsing() {
        assert_eq!("10:20.5".parse::<Window>().unwrap(), Window { t0_s: 10.0, t1_s: 20.5 });
        for bad in ["10", "a:2", "3:1", "1:inf"] {
            let e = bad.parse::<Window>().unwrap_err().to_string();
            // A text that is not two numbers is quoted; two numbers out of order name the window.
            assert!(e.contains(&format!("{bad:?}")) || e.starts_with("window "), "{bad}: {e}");
        }
    }

    #[test]
    fn empty_selection_names_it() {
        let rows = vec![row(0.0, Phase::Ground, 0, 0.0)];
        let t = Trajectory {
            fps: 30.0,
            reference_duration_s: 0.0,
            start_position: Point3::origin(),
            fragments: vec![],
            meta: Default::default(),
        };
        let e = paper_form(&rows, &t, &DeltaOptions::default(), None).unwrap_err().to_string();
        assert!(e.contains("phase == trajectory"), "{e}");
    }

    #[test]
    fn log_kind_is_recognised() {
        let vicon = br#"{"frames": [{"t_s": 0.0, "tvec": [0.0, 0.1, 0.2]}]}"#;
        assert_eq!(FlownLog::parse(vicon, "capture").unwrap().kind(), "vicon.json");
        let csv = "t_s,x_m,y_m,z_m,est_x_m,est_y_m,est_z_m,sp_x_m,sp_y_m,sp_z_m,led,battery_v,mode,phase,pass\n0,0,0,0,0,0,0,0,0,0,1,8,GUIDED,trajectory,1\n";
        assert_eq!(FlownLog::parse(csv.as_bytes(), "log").unwrap().kind(), "flight.csv");
        let e = FlownLog::parse(b"{\"frames\": []}", "v.json").unwrap_err().to_string();
        assert!(e.contains("v.json") && e.contains("frames"), "{e}");
        let bad_led = csv.replace(",1,8,", ",3,8,");
        let e = FlownLog::parse(bad_led.as_bytes(), "f.csv").unwrap_err().to_string();
        assert!(e.contains("led") && e.contains('3') && e.contains("line 2"), "{e}");
    }
}
