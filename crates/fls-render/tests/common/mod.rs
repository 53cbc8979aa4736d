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
