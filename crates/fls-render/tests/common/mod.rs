//! Shared helpers of the integration tests: loading the fixtures (see `fixtures/README.md`).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use fls_core::trajectory::Animation;
use fls_core::{SegmentState, Trajectory};
use nalgebra::Point3;

/// The fixtures folder.
pub fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// A golden trajectory, e.g. `S_0.4x0.6m_fps30_speed0.25`.
pub fn trajectory(name: &str) -> Trajectory {
    Trajectory::read_reference_file(&fixtures().join(format!("{name}.json"))).unwrap()
}

/// The golden animation data's segments, centred like the trajectory (x − width/2, width 0.4 m).
pub fn segments(name: &str) -> Vec<(SegmentState, Vec<Point3<f64>>)> {
    let file = std::fs::File::open(fixtures().join(format!("{name}.animation.json"))).unwrap();
    let anim = Animation::read_json(file, name).unwrap();
    anim.segments
        .into_iter()
        .map(|(s, path)| (s, path.into_iter().map(|p| Point3::new(p.x - 0.2, p.y, p.z)).collect()))
        .collect()
}

/// A letter's control points from `strokes_ENOS.json`, scaled by the reference rule to 0.4 × 0.6 m
/// and centred: (x / 0.8 · w − w/2, z, y / 2 · h).
pub fn control_points(letter: &str) -> Vec<Vec<Point3<f64>>> {
    let text = std::fs::read_to_string(fixtures().join("strokes_ENOS.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let strokes = json["strokes"][letter].as_array().unwrap();
    let (w, h) = (0.4, 0.6);
    strokes
        .iter()
        .map(|stroke| {
            stroke
                .as_array()
                .unwrap()
                .iter()
                .map(|p| {
                    let c: Vec<f64> = p.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
                    Point3::new(c[0] / 0.8 * w - w / 2.0, c[2], c[1] / 2.0 * h)
                })
                .collect()
        })
        .collect()
}

/// The trajectory's intended position and state at time `t` (s since its start), linear between
/// setpoints; before 0 the start, after the end the last setpoint.
pub fn intended_at(t: &Trajectory, time_s: f64) -> (Point3<f64>, SegmentState) {
    let samples = fls_render::exposure::trajectory_light_timed(t);
    let states: Vec<SegmentState> =
        std::iter::once(t.fragments[0].state).chain(t.setpoints().map(|s| s.state)).collect();
    let i = samples.partition_point(|s| s.0 <= time_s);
    if i == 0 {
        return (samples[0].1, states[0]);
    }
    if i >= samples.len() {
        return (samples[samples.len() - 1].1, states[states.len() - 1]);
    }
    let (a, b) = (samples[i - 1], samples[i]);
    let f = (time_s - a.0) / (b.0 - a.0);
    (a.1 + (b.1 - a.1) * f, states[i])
}

/// A synthetic flight log of `passes` passes over `t` at 100 Hz: the true position lags the
/// setpoint by 0.15 s and wobbles by `wobble_m` (x) and 0.6·`wobble_m` (z); the LED follows the
/// setpoint's state. One second of `hold` rows at the start comes first (not part of any pass).
pub fn synthetic_flight(t: &Trajectory, passes: u32, wobble_m: f64) -> Vec<fls_core::flight_log::FlightRow> {
    use fls_core::flight_log::{FlightRow, Phase};
    let dt = 0.01;
    let mut rows = Vec::new();
    let row =
        |time: f64, true_p: Point3<f64>, sp: Point3<f64>, led: bool, phase: Phase, pass: u32| FlightRow {
            led: led as u8,
            battery_v: 8.0,
            mode: "GUIDED".into(),
            pass,
            ..FlightRow::at(time, true_p, phase).with_setpoint(sp)
        };
    let mut time = 0.0;
    for _ in 0..100 {
        rows.push(row(time, t.start_position, t.start_position, false, Phase::Hold, 0));
        time += dt;
    }
    let duration = t.duration_s();
    for pass in 1..=passes {
        let n = (duration / dt).round() as usize;
        for k in 0..n {
            let local = k as f64 * dt;
            let (sp, state) = intended_at(t, local);
            let (lagged, _) = intended_at(t, local - 0.15);
            let w = 2.0 * std::f64::consts::PI * 0.7 * (time);
            let true_p = lagged + nalgebra::Vector3::new(wobble_m * w.sin(), 0.0, 0.6 * wobble_m * w.cos());
            rows.push(row(time, true_p, sp, state.is_lit(), Phase::Trajectory, pass));
            time += dt;
        }
    }
    rows
}
