//! Per-frame animation data in the reference's Blender-baked shape (issue 7 item 4):
//! `{"1": {"pos": [x, y, z], "led": {...}}, "2": …}` — frame number → position (letter frame,
//! metres) and LED intensities. Read and write, and convert to and from a [`Trajectory`] so an
//! animation baked in Blender can be flown.
//!
//! We write `"led": {"r": R, "g": G, "b": B}` with intensities in 0…1 (the LED's colour times its
//! brightness; 0 0 0 is off). Reading is lenient about the LED, because bakes differ: an object of
//! numbers (any keys), a list of numbers, a single number or a boolean; the LED counts as on when any
//! intensity is above 0. Frame keys must be positive integers; extra top-level keys that are not
//! numbers (e.g. `"fps"`, `"format"`) are ignored.

use std::collections::BTreeMap;

use fls_core::{Fragment, SegmentState, Trajectory, TrajectoryMeta};
use nalgebra::{Point3, Vector3};
use serde_json::{json, Map, Value};

use crate::RenderError;

/// One baked frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BakedFrame {
    /// Position, letter frame, m.
    pub pos: [f64; 3],
    /// LED intensities r, g, b in 0…1 (all 0: off).
    pub led: [f64; 3],
}

impl BakedFrame {
    /// True when the LED is on (any intensity above 0).
    pub fn led_on(&self) -> bool {
        self.led.iter().any(|v| *v > 0.0)
    }
}

/// A baked animation: frames by number (1-based, as Blender numbers them).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BakedAnimation {
    /// The frames, by frame number.
    pub frames: BTreeMap<u32, BakedFrame>,
}

impl BakedAnimation {
    /// Frame k + 1 is the trajectory's point k (`start_position` first); the LED shows `color`
    /// (RGB 0–255) at the setpoints of lit fragments, else off.
    pub fn from_trajectory(trajectory: &Trajectory, color: [u8; 3]) -> Self {
        let on = color.map(|c| c as f64 / 255.0);
        let frames = crate::exposure::trajectory_light(trajectory)
            .into_iter()
            .enumerate()
            .map(|(k, (p, lit))| {
                ((k + 1) as u32, BakedFrame { pos: p.into(), led: if lit { on } else { [0.0; 3] } })
            })
            .collect();
        BakedAnimation { frames }
    }

    /// Writes the baked JSON, frames in numeric order.
    pub fn to_json(&self) -> String {
        let mut out = String::from("{");
        for (i, (k, f)) in self.frames.iter().enumerate() {
            if i > 0 {
                out.push_str(",\n ");
            }
            let value = json!({"pos": f.pos, "led": {"r": f.led[0], "g": f.led[1], "b": f.led[2]}});
            out.push_str(&format!("\"{k}\": {value}"));
        }
        out.push_str("}\n");
        out
    }

    /// Reads the baked JSON; errors name the frame and field (`frame "12": pos[1] …`).
    pub fn from_json(text: &str, what: &str) -> Result<Self, RenderError> {
        let err = |problem: String| RenderError::Format { what: what.into(), problem };
        let root: Value = serde_json::from_str(text).map_err(|e| err(e.to_string()))?;
        let map: &Map<String, Value> =
            root.as_object().ok_or_else(|| err("must be a JSON object of frames".into()))?;
        let mut frames = BTreeMap::new();
        for (key, value) in map {
            let Ok(k) = key.parse::<u32>() else {
                continue; // metadata such as "fps"
            };
            if k == 0 {
                return Err(err("frame \"0\": frame numbers start at 1".into()));
            }
            let pos = value.get("pos").ok_or_else(|| err(format!("frame \"{key}\": has no \"pos\"")))?;
            let arr = pos
                .as_array()
                .filter(|a| a.len() == 3)
                .ok_or_else(|| err(format!("frame \"{key}\": pos must be [x, y, z]")))?;
            let mut p = [0.0; 3];
            for (i, v) in arr.iter().enumerate() {
                p[i] = v.as_f64().filter(|v| v.is_finite()).ok_or_else(|| {
                    err(format!("frame \"{key}\": pos[{i}] must be a finite number, got {v}"))
                })?;
            }
            let led = match value.get("led") {
                None | Some(Value::Null) => [0.0; 3],
                Some(v) => led_intensities(v).ok_or_else(|| {
                    err(format!("frame \"{key}\": led must hold numbers or a boolean, got {v}"))
                })?,
            };
            frames.insert(k, BakedFrame { pos: p, led });
        }
        if frames.is_empty() {
            return Err(err("holds no frames (keys \"1\", \"2\", …)".into()));
        }
        Ok(BakedAnimation { frames })
    }

    /// The trajectory these frames describe at `fps` frames per second: the first frame is
    /// `start_position`, each later frame a setpoint; consecutive frames with the LED on form lit
    /// fragments, with it off dark ones (the last one a return when it ends where the first lit
    /// fragment starts). Velocities follow DESIGN §3: (next − this) / τ, the last pointing at the
    /// first setpoint. Frames must be consecutive.
    pub fn to_trajectory(&self, fps: f64, what: &str) -> Result<Trajectory, RenderError> {
        if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
            return Err(RenderError::invalid("fps", fps, "must be in (0, 1000]"));
        }
        let err = |problem: String| RenderError::Format { what: what.into(), problem };
        let mut expected: Option<u32> = None;
        for k in self.frames.keys() {
            if let Some(e) = expected {
                if *k != e {
                    return Err(err(format!(
                        "frame \"{e}\" is missing (frames must be consecutive; next is \"{k}\")"
                    )));
                }
            }
            expected = Some(k + 1);
        }
        let frames: Vec<&BakedFrame> = self.frames.values().collect();
        if frames.len() < 2 {
            return Err(err("needs at least two frames (a start and a setpoint)".into()));
        }
        let tau = 1.0 / fps;
        let mut fragments: Vec<Fragment> = Vec::new();
        for f in &frames[1..] {
            let state = if f.led_on() { SegmentState::Lit } else { SegmentState::Dark };
            match fragments.last_mut() {
                Some(last) if last.state == state => last.positions.push(Point3::from(f.pos)),
                _ => fragments.push(Fragment {
                    state,
                    positions: vec![Point3::from(f.pos)],
                    velocities: Vec::new(),
                    accelerations: None,
                }),
            }
        }
        let start = Point3::from(frames[0].pos);
        let n_fragments = fragments.len();
        if let Some(last) = fragments.last_mut() {
            let ends_at_start = last.positions.last().is_some_and(|p| (p - start).norm() < 1e-6);
            if last.state == SegmentState::Dark && ends_at_start && n_fragments > 1 {
                last.state = SegmentState::Return;
            }
        }
        // Velocities: (next − this) / τ over the flattened setpoints, the last towards the first.
        let all: Vec<Point3<f64>> = fragments.iter().flat_map(|f| f.positions.iter().copied()).collect();
        let mut k = 0usize;
        for f in &mut fragments {
            f.velocities = f
                .positions
                .iter()
                .map(|p| {
                    let next = all.get(k + 1).copied().unwrap_or(all[0]);
                    k += 1;
                    (next - p) / tau
                })
                .collect::<Vec<Vector3<f64>>>();
        }
        let trajectory = Trajectory {
            fps,
            reference_duration_s: all.len() as f64 * tau,
            start_position: start,
            fragments,
            meta: TrajectoryMeta { profile: Some("baked".into()), ..TrajectoryMeta::default() },
        };
        trajectory.validate(what).map_err(|e| err(e.to_string()))?;
        Ok(trajectory)
    }
}

fn led_intensities(v: &Value) -> Option<[f64; 3]> {
    let finite = |x: &Value| x.as_f64().filter(|x| x.is_finite());
    match v {
        Value::Bool(b) => Some(if *b { [1.0; 3] } else { [0.0; 3] }),
        Value::Number(_) => finite(v).map(|x| [x; 3]),
        Value::Array(items) => rgb_of(items.iter().map(finite).collect::<Option<Vec<f64>>>()?),
        Value::Object(map) => {
            if let (Some(r), Some(g), Some(b)) = (map.get("r"), map.get("g"), map.get("b")) {
                return Some([finite(r)?, finite(g)?, finite(b)?]);
            }
            rgb_of(map.values().map(finite).collect::<Option<Vec<f64>>>()?)
        }
        _ => None,
    }
}

/// Three values as r, g, b; any other count as one grey level (their maximum).
fn rgb_of(values: Vec<f64>) -> Option<[f64; 3]> {
    if values.len() == 3 {
        return Some([values[0], values[1], values[2]]);
    }
    let max = values.iter().copied().fold(0.0, f64::max);
    Some([max; 3])
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn lenient_led_shapes() {
        let text = r#"{"fps": 24, "1": {"pos": [0, 0, 0], "led": {"intensity": 0}},
            "2": {"pos": [0, 0, 0.1], "led": [0.2]}, "3": {"pos": [0, 0, 0.2], "led": true},
            "4": {"pos": [0, 0, 0.1], "led": 0}, "5": {"pos": [0, 0, 0]}}"#;
        let anim = BakedAnimation::from_json(text, "b.json").unwrap();
        let on: Vec<bool> = anim.frames.values().map(BakedFrame::led_on).collect();
        assert_eq!(on, vec![false, true, true, false, false]);
        let t = anim.to_trajectory(24.0, "b.json").unwrap();
        let states: Vec<SegmentState> = t.fragments.iter().map(|f| f.state).collect();
        assert_eq!(states, vec![SegmentState::Lit, SegmentState::Return]);
        assert_eq!(t.setpoint_count(), 4);
    }

    #[test]
    fn errors_name_the_frame_and_field() {
        let e = |text: &str| BakedAnimation::from_json(text, "b.json").unwrap_err().to_string();
        assert!(e(r#"{"1": {"pos": [0, "x", 0]}}"#).contains("frame \"1\": pos[1]"));
        assert!(e(r#"{"1": {"led": 1}}"#).contains("has no \"pos\""));
        assert!(e(r#"{"1": {"pos": [0, 0, 0], "led": "on"}}"#).contains("led"));
        assert!(e(r#"{"fps": 30}"#).contains("no frames"));
        assert!(e("[1, 2]").contains("object"));
        let gap =
            BakedAnimation::from_json(r#"{"1": {"pos": [0,0,0]}, "3": {"pos": [0,0,1]}}"#, "b").unwrap();
        assert!(gap.to_trajectory(30.0, "b").unwrap_err().to_string().contains("frame \"2\" is missing"));
    }
}
