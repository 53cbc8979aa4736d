//! Flight logs: `flight.csv` (one row per log tick, ≥ 100 rows per second) and the motion-capture
//! log `vicon.json` in the reference's shape (DESIGN §3). Positions are in the letter frame, metres.

use std::io::{Read, Write};

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::CoreError;

/// The phase of a flight, as logged in the `phase` column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// On the floor, before takeoff or after landing.
    Ground,
    /// Climbing to the takeoff altitude.
    Takeoff,
    /// Moving to the trajectory's start.
    Approach,
    /// Holding at the start before the trajectory.
    Hold,
    /// Flying the trajectory once with the LED off before the measured passes (the fls pipeline's
    /// rehearsal, docs/notes/accuracy.md); not measured.
    Rehearsal,
    /// Flying the trajectory (any pass).
    Trajectory,
    /// Going back to the hover point after the last pass.
    Return,
    /// Landing.
    Land,
}

impl Phase {
    /// The spelling in logs.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Ground => "ground",
            Self::Takeoff => "takeoff",
            Self::Approach => "approach",
            Self::Hold => "hold",
            Self::Rehearsal => "rehearsal",
            Self::Trajectory => "trajectory",
            Self::Return => "return",
            Self::Land => "land",
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One row of `flight.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlightRow {
    /// Time since the log started, s.
    pub t_s: f64,
    /// True (or motion-capture) position, letter frame, m.
    pub x_m: f64,
    /// See `x_m`.
    pub y_m: f64,
    /// See `x_m`.
    pub z_m: f64,
    /// The flight controller's estimated position, letter frame, m.
    pub est_x_m: f64,
    /// See `est_x_m`.
    pub est_y_m: f64,
    /// See `est_x_m`.
    pub est_z_m: f64,
    /// The current position setpoint, letter frame, m.
    pub sp_x_m: f64,
    /// See `sp_x_m`.
    pub sp_y_m: f64,
    /// See `sp_x_m`.
    pub sp_z_m: f64,
    /// LED on (1) or off (0).
    pub led: u8,
    /// Battery voltage under load, V.
    pub battery_v: f64,
    /// The flight controller's mode (`DISARMED`, `GUIDED`, `LAND`, …).
    pub mode: String,
    /// The mission phase.
    pub phase: Phase,
    /// 1-based repeat number while `phase` is `trajectory`, else 0.
    pub pass: u32,
}

impl FlightRow {
    /// A row at time `t_s` of a vehicle at `position_m` whose estimate and setpoint are that same
    /// point, LED off, pass 0, battery 0 V and mode empty (not known). The other fields are set with
    /// struct update syntax: `FlightRow { led: 1, pass: 2, ..FlightRow::at(t, p, Phase::Trajectory) }`.
    pub fn at(t_s: f64, position_m: Point3<f64>, phase: Phase) -> Self {
        let p = position_m;
        FlightRow {
            t_s,
            x_m: p.x,
            y_m: p.y,
            z_m: p.z,
            est_x_m: p.x,
            est_y_m: p.y,
            est_z_m: p.z,
            sp_x_m: p.x,
            sp_y_m: p.y,
            sp_z_m: p.z,
            led: 0,
            battery_v: 0.0,
            mode: String::new(),
            phase,
            pass: 0,
        }
    }

    /// The same row with its setpoint at `setpoint_m`.
    pub fn with_setpoint(self, setpoint_m: Point3<f64>) -> Self {
        FlightRow { sp_x_m: setpoint_m.x, sp_y_m: setpoint_m.y, sp_z_m: setpoint_m.z, ..self }
    }

    /// The same row with its estimate at `estimate_m`.
    pub fn with_estimate(self, estimate_m: Point3<f64>) -> Self {
        FlightRow { est_x_m: estimate_m.x, est_y_m: estimate_m.y, est_z_m: estimate_m.z, ..self }
    }

    /// The true position as a point.
    pub fn position(&self) -> Point3<f64> {
        Point3::new(self.x_m, self.y_m, self.z_m)
    }
}

/// The trajectory fragment each row was flying, for rows in phase `trajectory`: the fragment of
/// the setpoint the row logs (`sp_*`, letter frame), matched in flight order within each pass, so
/// a point the letter passes twice (a RETURN over a stroke, strokes meeting at a corner) goes to
/// the visit in progress; a setpoint found only behind the cursor (a log that skips around) is
/// taken from the whole trajectory. `None` for rows in other phases and for rows whose setpoint
/// is more than `tolerance_m` from every setpoint of `trajectory` (not the trajectory flown).
/// The trajectory's start position counts as the first fragment's.
pub fn row_fragments(
    rows: &[FlightRow],
    trajectory: &crate::Trajectory,
    tolerance_m: f64,
) -> Vec<Option<usize>> {
    let points: Vec<(Point3<f64>, usize)> = std::iter::once((trajectory.start_position, 0))
        .chain(trajectory.setpoints().map(|sp| (sp.position, sp.fragment)))
        .collect();
    let near = |j: usize, sp: &Point3<f64>| (points[j].0 - sp).norm() <= tolerance_m;
    let mut cursor = 0usize;
    let mut pass = None;
    rows.iter()
        .map(|r| {
            if r.phase != Phase::Trajectory || points.is_empty() {
                return None;
            }
            if pass != Some(r.pass) {
                pass = Some(r.pass);
                cursor = 0;
            }
            let sp = Point3::new(r.sp_x_m, r.sp_y_m, r.sp_z_m);
            let found = (cursor..points.len()).find(|&j| near(j, &sp)).or_else(|| {
                (0..points.len())
                    .filter(|&j| near(j, &sp))
                    .min_by(|&a, &b| (points[a].0 - sp).norm().total_cmp(&(points[b].0 - sp).norm()))
            })?;
            cursor = found;
            Some(points[found].1)
        })
        .collect()
}

/// Writes `flight.csv` with its header. Numbers use Rust's shortest round-trip formatting, so the
/// same rows always give the same bytes.
pub fn write_flight_csv(rows: &[FlightRow], writer: impl Write) -> Result<(), CoreError> {
    let mut w = csv::Writer::from_writer(writer);
    for r in rows {
        w.serialize(r).map_err(|e| CoreError::Parse { what: "flight.csv".into(), message: e.to_string() })?;
    }
    w.flush().map_err(|source| CoreError::Io { path: "flight.csv".into(), source })
}

/// Reads `flight.csv`; the message of a bad row names its line.
pub fn read_flight_csv(reader: impl Read, what: &str) -> Result<Vec<FlightRow>, CoreError> {
    let mut rdr = csv::Reader::from_reader(reader);
    let mut rows = Vec::new();
    for (i, rec) in rdr.deserialize::<FlightRow>().enumerate() {
        let row = rec.map_err(|e| CoreError::Parse {
            what: what.into(),
            message: format!("row {} (line {}): {e}", i + 1, i + 2),
        })?;
        rows.push(row);
    }
    Ok(rows)
}

/// One motion-capture frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViconFrame {
    /// Time, s.
    pub t_s: f64,
    /// Position, letter frame, m.
    pub tvec: [f64; 3],
}

/// The reference's motion-capture log shape: `{"frames": [{"t_s", "tvec"}, …]}`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ViconLog {
    /// The frames, in time order.
    pub frames: Vec<ViconFrame>,
}

impl ViconLog {
    /// Reads a `vicon.json`.
    pub fn read_json(reader: impl Read, what: &str) -> Result<Self, CoreError> {
        let log: ViconLog = serde_json::from_reader(reader)
            .map_err(|e| CoreError::Parse { what: what.into(), message: e.to_string() })?;
        for (i, f) in log.frames.iter().enumerate() {
            if !f.t_s.is_finite() || f.tvec.iter().any(|v| !v.is_finite()) {
                return Err(CoreError::invalid(what, format!("frames[{i}]"), "holds a non-finite number"));
            }
        }
        Ok(log)
    }

    /// Writes a `vicon.json`.
    pub fn write_json(&self, writer: impl Write) -> Result<(), CoreError> {
        serde_json::to_writer(writer, self)
            .map_err(|e| CoreError::Parse { what: "vicon.json".into(), message: e.to_string() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64) -> FlightRow {
        FlightRow {
            led: 1,
            battery_v: 7.9,
            mode: "GUIDED".into(),
            pass: 2,
            ..FlightRow::at(t, Point3::new(0.1, 0.0, 0.25), Phase::Trajectory)
                .with_estimate(Point3::new(0.1, 0.001, 0.26))
                .with_setpoint(Point3::new(0.1, 0.0, 0.3))
        }
    }

    #[test]
    fn rows_are_matched_to_the_fragment_in_progress_even_where_the_letter_passes_twice() {
        use crate::{Fragment, SegmentState, Trajectory, TrajectoryMeta};
        use nalgebra::Vector3;
        let p = |x: f64| Point3::new(x, 0.0, 0.5);
        let frag = |state, xs: &[f64]| Fragment {
            state,
            positions: xs.iter().map(|&x| p(x)).collect(),
            velocities: vec![Vector3::zeros(); xs.len()],
            accelerations: None,
        };
        // Out along x (lit), back over the same points (return), out again (lit).
        let t = Trajectory {
            fps: 10.0,
            reference_duration_s: 0.9,
            start_position: p(0.0),
            fragments: vec![
                frag(SegmentState::Lit, &[0.1, 0.2, 0.3]),
                frag(SegmentState::Return, &[0.2, 0.1, 0.0]),
                frag(SegmentState::Lit, &[0.1, 0.2, 0.3]),
            ],
            meta: TrajectoryMeta::default(),
        };
        let at = |x: f64, phase, pass| FlightRow { pass, ..FlightRow::at(0.0, p(x), phase) };
        let xs = [0.0, 0.1, 0.1, 0.2, 0.3, 0.2, 0.1, 0.0, 0.1, 0.2, 0.3];
        let mut rows: Vec<FlightRow> = xs.iter().map(|&x| at(x, Phase::Trajectory, 1)).collect();
        rows.push(at(0.1, Phase::Trajectory, 2)); // a new pass starts over
        rows.push(at(0.25, Phase::Trajectory, 2)); // not a setpoint
        rows.push(at(0.3, Phase::Return, 2)); // not in phase trajectory
        let got = row_fragments(&rows, &t, 1e-6);
        let want = [0, 0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 0];
        let want: Vec<Option<usize>> = want.iter().map(|&f| Some(f)).chain([None, None]).collect();
        assert_eq!(got, want);
    }

    #[test]
    fn flight_csv_round_trip_and_header() {
        let rows = vec![row(0.0), row(0.01)];
        let mut buf = Vec::new();
        write_flight_csv(&rows, &mut buf).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert!(text.starts_with(
            "t_s,x_m,y_m,z_m,est_x_m,est_y_m,est_z_m,sp_x_m,sp_y_m,sp_z_m,led,battery_v,mode,phase,pass\n"
        ));
        assert!(text.contains(",trajectory,2"));
        assert_eq!(read_flight_csv(buf.as_slice(), "t").unwrap(), rows);
    }

    #[test]
    fn bad_flight_row_names_line() {
        let text = "t_s,x_m,y_m,z_m,est_x_m,est_y_m,est_z_m,sp_x_m,sp_y_m,sp_z_m,led,battery_v,mode,phase,pass\n0,a,0,0,0,0,0,0,0,0,0,0,G,ground,0\n";
        let err = read_flight_csv(text.as_bytes(), "f.csv").unwrap_err().to_string();
        assert!(err.contains("line 2"), "{err}");
    }

    #[test]
    fn vicon_round_trip() {
        let log = ViconLog { frames: vec![ViconFrame { t_s: 0.5, tvec: [0.0, 0.1, 0.2] }] };
        let mut buf = Vec::new();
        log.write_json(&mut buf).unwrap();
        assert_eq!(ViconLog::read_json(buf.as_slice(), "v").unwrap(), log);
    }
}
