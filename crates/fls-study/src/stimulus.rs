//! Turns a [`Stimulus`] into what the participant page animates.
//!
//! A trajectory or a flight log becomes a [`LightPath`]: the light's positions in the letter's
//! vertical plane (x right, z up, metres) at their true times, and whether the light is on. The page
//! draws them on a dark canvas in real time and loops, so the animation lasts as long as the flight.
//! Several FLSs drawing one letter become several paths on one clock.

use serde::{Deserialize, Serialize};

/// What a participant is shown for one letter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Stimulus {
    /// A trajectory in the reference JSON format (DESIGN §3), animated at its own fps.
    Trajectory {
        /// The trajectory file's JSON text.
        json: String,
    },
    /// A flight log (`flight.csv`, DESIGN §3): the true positions while `phase` is `trajectory`,
    /// lit where `led` is 1, animated at the log's own timing.
    FlightLog {
        /// The CSV text.
        csv: String,
    },
    /// An uploaded video file, looped.
    Video {
        /// The asset id returned by the upload.
        asset_id: i64,
    },
    /// Several FLSs drawing one letter on one clock (`fls illuminate --fls K`'s
    /// `fls-<i>/trajectory.json`): one light each, animated together.
    Fleet {
        /// Each FLS's trajectory JSON text.
        trajectories: Vec<String>,
    },
    /// Several FLSs' flight logs on one clock (`<letter>/fls-<i>/flight.csv`): the true positions
    /// of each while its `phase` is `trajectory`, all from the earliest such row.
    FleetFlightLogs {
        /// Each FLS's CSV text.
        csvs: Vec<String>,
    },
}

/// The light's path as the page draws it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LightPath {
    /// Time of each sample after the start of one pass, s (non-decreasing, first 0).
    pub t_s: Vec<f64>,
    /// Letter-frame x of each sample, m.
    pub x_m: Vec<f64>,
    /// Letter-frame z (up) of each sample, m.
    pub z_m: Vec<f64>,
    /// Whether the light is on at each sample.
    pub lit: Vec<bool>,
    /// Length of one loop, s.
    pub duration_s: f64,
}

/// What the page receives for one letter.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PageStimulus {
    /// Animate this path on a canvas.
    Path(LightPath),
    /// Animate these paths together, one light each (several FLSs on one clock); one loop lasts as
    /// long as the longest.
    Paths {
        /// One per FLS.
        paths: Vec<LightPath>,
    },
    /// Loop the video at this URL.
    Video {
        /// Where the page fetches it.
        url: String,
    },
}

/// The longest flight log accepted as a stimulus, in samples after decimation.
const MAX_SAMPLES: usize = 200_000;

/// Builds the page's form of `stim`; the error says what is wrong with it.
pub fn compile(stim: &Stimulus) -> Result<PageStimulus, String> {
    match stim {
        Stimulus::Trajectory { json } => trajectory_path(json).map(PageStimulus::Path),
        Stimulus::FlightLog { csv } => {
            let rows = read_rows(csv)?;
            let (t0, t1) =
                trajectory_span(&rows).ok_or("the flight log has no rows with phase \"trajectory\"")?;
            flight_path(&rows, t0, t1).map(PageStimulus::Path)
        }
        Stimulus::Video { asset_id } => Ok(PageStimulus::Video { url: format!("/api/assets/{asset_id}") }),
        Stimulus::Fleet { trajectories } => {
            if trajectories.is_empty() {
                return Err("a fleet needs at least one trajectory".into());
            }
            let paths = trajectories
                .iter()
                .enumerate()
                .map(|(i, j)| trajectory_path(j).map_err(|e| format!("FLS {}: {e}", i + 1)))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(PageStimulus::Paths { paths })
        }
        Stimulus::FleetFlightLogs { csvs } => {
            if csvs.is_empty() {
                return Err("a fleet needs at least one flight log".into());
            }
            let logs = csvs
                .iter()
                .enumerate()
                .map(|(i, c)| read_rows(c).map_err(|e| format!("FLS {}: {e}", i + 1)))
                .collect::<Result<Vec<_>, _>>()?;
            let spans: Vec<(f64, f64)> = logs.iter().filter_map(|r| trajectory_span(r)).collect();
            let (Some(t0), Some(t1)) =
                (spans.iter().map(|s| s.0).reduce(f64::min), spans.iter().map(|s| s.1).reduce(f64::max))
            else {
                return Err("no flight log has rows with phase \"trajectory\"".into());
            };
            let paths = logs
                .iter()
                .enumerate()
                .map(|(i, rows)| flight_path(rows, t0, t1).map_err(|e| format!("FLS {}: {e}", i + 1)))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(PageStimulus::Paths { paths })
        }
    }
}

/// A trajectory's setpoints at their times, from its start.
fn trajectory_path(json: &str) -> Result<LightPath, String> {
    let traj = fls_core::Trajectory::read_reference_json(json.as_bytes(), "trajectory")
        .map_err(|e| e.to_string())?;
    let mut path = LightPath { t_s: vec![0.0], x_m: vec![], z_m: vec![], lit: vec![], duration_s: 0.0 };
    path.x_m.push(traj.start_position.x);
    path.z_m.push(traj.start_position.z);
    let mut first_lit = true;
    for sp in traj.setpoints() {
        if first_lit {
            // The light is on from t = 0 when the first fragment is lit.
            path.lit.push(sp.state.is_lit());
            first_lit = false;
        }
        path.t_s.push(sp.t_s);
        path.x_m.push(sp.position.x);
        path.z_m.push(sp.position.z);
        path.lit.push(sp.state.is_lit());
    }
    if path.t_s.len() < 2 {
        return Err("the trajectory has no setpoints".into());
    }
    path.duration_s = traj.duration_s();
    Ok(path)
}

fn read_rows(csv: &str) -> Result<Vec<fls_core::flight_log::FlightRow>, String> {
    fls_core::flight_log::read_flight_csv(csv.as_bytes(), "flight log").map_err(|e| e.to_string())
}

/// The first and last time of the rows whose phase is `trajectory`.
fn trajectory_span(rows: &[fls_core::flight_log::FlightRow]) -> Option<(f64, f64)> {
    let mut flown = rows.iter().filter(|r| r.phase.as_str() == "trajectory");
    let first = flown.next()?;
    Some((first.t_s, flown.next_back().unwrap_or(first).t_s))
}

/// The true positions while the phase is `trajectory`, times from `t0`, one loop lasting until
/// `t1`.
fn flight_path(rows: &[fls_core::flight_log::FlightRow], t0: f64, t1: f64) -> Result<LightPath, String> {
    let flown: Vec<_> = rows.iter().filter(|r| r.phase.as_str() == "trajectory").collect();
    if flown.is_empty() {
        return Err("the flight log has no rows with phase \"trajectory\"".into());
    }
    let mut path = LightPath { t_s: vec![], x_m: vec![], z_m: vec![], lit: vec![], duration_s: t1 - t0 };
    // Keep at most one sample per 1/120 s: more is invisible on a 60 Hz screen.
    let mut next_t = f64::NEG_INFINITY;
    for r in &flown {
        if r.t_s - t0 >= next_t {
            path.t_s.push(r.t_s - t0);
            path.x_m.push(r.x_m);
            path.z_m.push(r.z_m);
            path.lit.push(r.led == 1);
            next_t = r.t_s - t0 + 1.0 / 120.0;
        }
    }
    if path.t_s.len() > MAX_SAMPLES {
        return Err(format!("the flight log is too long ({} samples)", path.t_s.len()));
    }
    if path.duration_s.is_nan() || path.duration_s <= 0.0 {
        return Err("the flight log's trajectory phase has no duration".into());
    }
    Ok(path)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::config::PAPER_TRAJECTORIES;

    #[test]
    fn paper_trajectories_compile_with_true_timing() {
        for (letter, json) in PAPER_TRAJECTORIES {
            let PageStimulus::Path(p) = compile(&Stimulus::Trajectory { json: json.into() }).unwrap() else {
                panic!("{letter}: not a path")
            };
            assert_eq!(p.t_s.len(), p.x_m.len());
            assert_eq!(p.t_s.len(), p.lit.len());
            // Setpoints are 1/30 s apart (fps 30) and the loop lasts as long as the trajectory.
            assert!((p.t_s[1] - 1.0 / 30.0).abs() < 1e-12);
            assert!((p.duration_s - p.t_s[p.t_s.len() - 1]).abs() < 1e-9, "{letter}");
            assert!(p.lit.iter().any(|&l| l), "{letter}");
            // O is one closed lit stroke; the others have dark moves or a return.
            assert_eq!(p.lit.iter().all(|&l| l), letter == "O", "{letter}");
        }
    }

    #[test]
    fn flight_log_keeps_the_trajectory_phase_at_its_own_timing() {
        use fls_core::flight_log::{write_flight_csv, FlightRow, Phase};
        // 400 Hz for 3 s: 1 s of hold, then 2 s of trajectory (lit for the first second).
        let rows: Vec<FlightRow> = (0..1200)
            .map(|i| {
                let t = f64::from(i) / 400.0;
                let phase = if t < 1.0 { Phase::Hold } else { Phase::Trajectory };
                FlightRow {
                    led: u8::from(phase == Phase::Trajectory && t < 2.0),
                    battery_v: 8.0,
                    mode: "GUIDED".into(),
                    pass: u32::from(phase == Phase::Trajectory),
                    ..FlightRow::at(t, nalgebra::Point3::new(t.sin() * 0.2, 0.0, 0.3 + t.cos() * 0.3), phase)
                        .with_estimate(nalgebra::Point3::origin())
                        .with_setpoint(nalgebra::Point3::origin())
                }
            })
            .collect();
        let mut csv = Vec::new();
        write_flight_csv(&rows, &mut csv).unwrap();
        let stim = Stimulus::FlightLog { csv: String::from_utf8(csv).unwrap() };
        let PageStimulus::Path(p) = compile(&stim).unwrap() else { panic!("not a path") };
        assert!((p.duration_s - (1199.0 / 400.0 - 1.0)).abs() < 1e-9);
        assert_eq!(p.t_s[0], 0.0);
        // Decimated to at most 120 Hz, times kept.
        assert!(p.t_s.len() <= 2 * 120 + 2 && p.t_s.len() >= 2 * 100, "{}", p.t_s.len());
        assert!(p.t_s.windows(2).all(|w| w[1] > w[0]));
        let lit_until = p.t_s.iter().zip(&p.lit).filter(|(_, &l)| l).map(|(t, _)| *t).fold(0.0, f64::max);
        assert!((lit_until - 1.0).abs() < 0.02, "{lit_until}");
    }

    #[test]
    fn garbage_trajectory_is_refused() {
        assert!(compile(&Stimulus::Trajectory { json: "{\"fps\": 30}".into() }).is_err());
    }
}
