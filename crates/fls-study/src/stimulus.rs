//! Turns a [`Stimulus`] into what the participant page animates.
//!
//! A trajectory or a flight log becomes a [`LightPath`]: the light's positions in the letter's
//! vertical plane (x right, z up, metres) at their true times, and whether the light is on. The page
//! draws them on a dark canvas in real time and loops, so the animation lasts as long as the flight.

use serde::Serialize;

use crate::config::Stimulus;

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
        Stimulus::Trajectory { json } => {
            let traj = fls_core::Trajectory::read_reference_json(json.as_bytes(), "trajectory")
                .map_err(|e| e.to_string())?;
            let mut path =
                LightPath { t_s: vec![0.0], x_m: vec![], z_m: vec![], lit: vec![], duration_s: 0.0 };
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
            Ok(PageStimulus::Path(path))
        }
        Stimulus::FlightLog { csv } => {
            let rows = fls_core::flight_log::read_flight_csv(csv.as_bytes(), "flight log")
                .map_err(|e| e.to_string())?;
            let flown: Vec<_> = rows.iter().filter(|r| r.phase.as_str() == "trajectory").collect();
            let (Some(first), Some(last)) = (flown.first(), flown.last()) else {
                return Err("the flight log has no rows with phase \"trajectory\"".into());
            };
            let t0 = first.t_s;
            let mut path =
                LightPath { t_s: vec![], x_m: vec![], z_m: vec![], lit: vec![], duration_s: last.t_s - t0 };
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
            Ok(PageStimulus::Path(path))
        }
        Stimulus::Video { asset_id } => Ok(PageStimulus::Video { url: format!("/api/assets/{asset_id}") }),
    }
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
