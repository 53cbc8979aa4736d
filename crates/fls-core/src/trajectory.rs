//! Trajectories: fragments of setpoints sampled every τ = 1/fps, and their file formats (DESIGN §3).
//!
//! A [`Trajectory`] holds exactly what the reference trajectory JSON holds: `fps`, the reference's
//! `duration` field, `start_position` and one [`Fragment`] per writing-path segment, whose positions
//! are its sampled path *without* its first sample (that equals the previous fragment's last one, or
//! `start_position` for the first fragment). Setpoint `k` (1-based over all fragments) is due at
//! `t = k·τ` after the trajectory starts; `start_position` is due at `t = 0`.

use std::io::{Read, Write};

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::CoreError;

mod json;

/// The `format` value of trajectory files we write.
pub const TRAJECTORY_FORMAT: &str = "fls-trajectory";
/// The `version` of trajectory files we write and the highest we read.
pub const TRAJECTORY_VERSION: u32 = 1;

/// The state a writing-path segment and its trajectory fragment carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum SegmentState {
    /// Part of a stroke: the light is on.
    Lit,
    /// A move between two strokes: the light is off.
    Dark,
    /// The move from the last stroke's end back to the first stroke's start, so the letter can loop.
    Return,
}

impl SegmentState {
    /// The spelling used in files: `LIT`, `DARK`, `RETURN`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Lit => "LIT",
            Self::Dark => "DARK",
            Self::Return => "RETURN",
        }
    }

    /// True for [`SegmentState::Lit`].
    pub fn is_lit(self) -> bool {
        self == Self::Lit
    }
}

impl std::fmt::Display for SegmentState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for SegmentState {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "LIT" => Ok(Self::Lit),
            "DARK" => Ok(Self::Dark),
            "RETURN" => Ok(Self::Return),
            other => Err(format!("unknown state {other:?} (expected LIT, DARK or RETURN)")),
        }
    }
}

/// One fragment of a trajectory: the setpoints of one writing-path segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Fragment {
    /// The segment's state, inherited by the fragment.
    pub state: SegmentState,
    /// Setpoint positions, letter frame, metres (the segment's samples without the first).
    pub positions: Vec<Point3<f64>>,
    /// Setpoint velocities, letter frame, m/s; as many as `positions`.
    pub velocities: Vec<Vector3<f64>>,
    /// Setpoint accelerations (the feed-forward), letter frame, m/s²; as many as `positions` when
    /// present. `None` for trajectories that carry none (the reference format, CSV files).
    pub accelerations: Option<Vec<Vector3<f64>>>,
}

impl Fragment {
    /// A fragment without accelerations.
    pub fn new(state: SegmentState, positions: Vec<Point3<f64>>, velocities: Vec<Vector3<f64>>) -> Self {
        Self { state, positions, velocities, accelerations: None }
    }
}

/// The settings a trajectory was planned with; written under our own keys so that the reference
/// reader, which ignores extra keys, still reads the file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrajectoryMeta {
    /// The letter or shape name.
    pub letter: Option<String>,
    /// The sampling profile (`exact` or `reference`).
    pub profile: Option<String>,
    /// Maximum speed, m/s.
    pub speed_mps: Option<f64>,
    /// Acceleration, m/s² (0: constant speed).
    pub accel_mps2: Option<f64>,
    /// Letter width, m.
    pub width_m: Option<f64>,
    /// Letter height, m.
    pub height_m: Option<f64>,
}

/// A planned trajectory: setpoints every τ = 1/fps.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Setpoints per second.
    pub fps: f64,
    /// The reference's `duration` field, kept as the reference computes it (polyline length / speed),
    /// so the reference reader sees what it expects. The true duration is [`Trajectory::duration_s`].
    pub reference_duration_s: f64,
    /// Where the trajectory starts (letter frame, m); due at t = 0.
    pub start_position: Point3<f64>,
    /// The fragments, in flight order.
    pub fragments: Vec<Fragment>,
    /// The planner settings, when known.
    pub meta: TrajectoryMeta,
}

/// One setpoint of a trajectory, as flown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Time after the trajectory's start, s.
    pub t_s: f64,
    /// Position, letter frame, m.
    pub position: Point3<f64>,
    /// Velocity, letter frame, m/s.
    pub velocity: Vector3<f64>,
    /// Acceleration feed-forward, letter frame, m/s², when the trajectory carries it.
    pub acceleration: Option<Vector3<f64>>,
    /// The state of the fragment this setpoint belongs to.
    pub state: SegmentState,
    /// Index of that fragment.
    pub fragment: usize,
}

impl Trajectory {
    /// τ, the time between setpoints, s.
    pub fn tau_s(&self) -> f64 {
        1.0 / self.fps
    }

    /// Number of setpoints over all fragments (without `start_position`).
    pub fn setpoint_count(&self) -> usize {
        self.fragments.iter().map(|f| f.positions.len()).sum()
    }

    /// The true duration: setpoint count × τ, s.
    pub fn duration_s(&self) -> f64 {
        self.setpoint_count() as f64 * self.tau_s()
    }

    /// Duration of the lit fragments only (one pass), s.
    pub fn lit_duration_s(&self) -> f64 {
        self.fragments.iter().filter(|f| f.state.is_lit()).map(|f| f.positions.len()).sum::<usize>() as f64
            * self.tau_s()
    }

    /// Duration of the RETURN fragments (one pass), s: what a last pass without its return skips.
    pub fn return_duration_s(&self) -> f64 {
        self.fragments
            .iter()
            .filter(|f| f.state == SegmentState::Return)
            .map(|f| f.positions.len())
            .sum::<usize>() as f64
            * self.tau_s()
    }

    /// All setpoints in flight order, each with its due time (the first at τ).
    pub fn setpoints(&self) -> impl Iterator<Item = Setpoint> + '_ {
        let tau = self.tau_s();
        self.fragments
            .iter()
            .enumerate()
            .flat_map(|(fi, f)| {
                f.positions
                    .iter()
                    .zip(&f.velocities)
                    .enumerate()
                    .map(move |(j, (p, v))| (fi, f.state, *p, *v, f.accelerations.as_ref().map(|a| a[j])))
            })
            .enumerate()
            .map(move |(k, (fragment, state, position, velocity, acceleration))| Setpoint {
                t_s: (k + 1) as f64 * tau,
                position,
                velocity,
                acceleration,
                state,
                fragment,
            })
    }

    /// True when every fragment carries accelerations.
    pub fn has_accelerations(&self) -> bool {
        self.fragments.iter().all(|f| f.accelerations.is_some())
    }

    /// Gives the trajectory its acceleration feed-forward ([`Trajectory::derive_accelerations`])
    /// when `on`, or removes it.
    pub fn set_feed_forward(&mut self, on: bool) {
        if on {
            self.derive_accelerations();
        } else {
            for f in &mut self.fragments {
                f.accelerations = None;
            }
        }
    }

    /// Fills every fragment's accelerations with the second central difference of the positions,
    /// a_k = (p_{k+1} − 2·p_k + p_{k−1}) / τ², over `start_position` followed by every setpoint; past
    /// the last setpoint the path continues with its velocity. This is the path's acceleration at
    /// t = k·τ to O(τ²) where the path is smooth, and with the planner's forward-difference velocities
    /// it is their backward difference, so position, velocity and acceleration agree as the flight
    /// controller extrapolates them.
    pub fn derive_accelerations(&mut self) {
        let tau = self.tau_s();
        let points = self.all_points();
        let last_velocity = self.fragments.iter().rev().find_map(|f| f.velocities.last().copied());
        let n = points.len();
        let mut k = 1;
        for f in &mut self.fragments {
            let mut acc = Vec::with_capacity(f.positions.len());
            for _ in 0..f.positions.len() {
                let next = if k + 1 < n {
                    points[k + 1]
                } else {
                    points[k] + last_velocity.unwrap_or_else(Vector3::zeros) * tau
                };
                acc.push((next.coords - 2.0 * points[k].coords + points[k - 1].coords) / (tau * tau));
                k += 1;
            }
            f.accelerations = Some(acc);
        }
    }

    /// Every point of the trajectory: `start_position` followed by all setpoint positions.
    pub fn all_points(&self) -> Vec<Point3<f64>> {
        std::iter::once(self.start_position)
            .chain(self.fragments.iter().flat_map(|f| f.positions.iter().copied()))
            .collect()
    }

    /// The setpoint positions of the lit fragments only.
    pub fn lit_points(&self) -> Vec<Point3<f64>> {
        self.fragments.iter().filter(|f| f.state.is_lit()).flat_map(|f| f.positions.iter().copied()).collect()
    }

    /// Checks the invariants every trajectory must hold; `what` names the source in the error.
    pub fn validate(&self, what: &str) -> Result<(), CoreError> {
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(CoreError::invalid(
                what,
                "fps",
                format!("must be a positive number, got {}", self.fps),
            ));
        }
        if !self.reference_duration_s.is_finite() || self.reference_duration_s < 0.0 {
            return Err(CoreError::invalid(
                what,
                "duration",
                format!("must be a non-negative number, got {}", self.reference_duration_s),
            ));
        }
        check_finite(what, "start_position", self.start_position.coords.as_slice())?;
        if self.fragments.is_empty() {
            return Err(CoreError::invalid(
                what,
                "segments",
                "is empty: a trajectory needs at least one fragment",
            ));
        }
        for (i, f) in self.fragments.iter().enumerate() {
            if f.positions.len() != f.velocities.len() {
                return Err(CoreError::invalid(
                    what,
                    format!("segments[{i}].velocity"),
                    format!("has {} entries but position has {}", f.velocities.len(), f.positions.len()),
                ));
            }
            for (j, p) in f.positions.iter().enumerate() {
                check_finite(what, &format!("segments[{i}].position[{j}]"), p.coords.as_slice())?;
            }
            for (j, v) in f.velocities.iter().enumerate() {
                check_finite(what, &format!("segments[{i}].velocity[{j}]"), v.as_slice())?;
            }
            if let Some(acc) = &f.accelerations {
                if acc.len() != f.positions.len() {
                    return Err(CoreError::invalid(
                        what,
                        format!("segments[{i}].acceleration"),
                        format!("has {} entries but position has {}", acc.len(), f.positions.len()),
                    ));
                }
                for (j, a) in acc.iter().enumerate() {
                    check_finite(what, &format!("segments[{i}].acceleration[{j}]"), a.as_slice())?;
                }
            }
        }
        if self.setpoint_count() == 0 {
            return Err(CoreError::invalid(what, "segments", "hold no setpoints"));
        }
        Ok(())
    }

    /// Reads a trajectory in the reference JSON format (our extra keys are optional).
    pub fn read_reference_json(reader: impl Read, what: &str) -> Result<Self, CoreError> {
        let file: ReferenceFile = serde_json::from_reader(reader)
            .map_err(|e| CoreError::Parse { what: what.to_string(), message: e.to_string() })?;
        if let Some(format) = &file.format {
            if format != TRAJECTORY_FORMAT {
                return Err(CoreError::Unsupported {
                    what: what.into(),
                    key: "format".into(),
                    value: format.clone(),
                    supported: TRAJECTORY_FORMAT.into(),
                });
            }
        }
        if let Some(version) = file.version {
            if version > TRAJECTORY_VERSION {
                return Err(CoreError::Unsupported {
                    what: what.into(),
                    key: "version".into(),
                    value: version.to_string(),
                    supported: format!("versions up to {TRAJECTORY_VERSION}"),
                });
            }
        }
        let trajectory = Trajectory {
            fps: file.fps,
            reference_duration_s: file.duration,
            start_position: Point3::from(file.start_position),
            fragments: file
                .segments
                .into_iter()
                .map(|s| Fragment {
                    state: s.state,
                    positions: s.position.into_iter().map(Point3::from).collect(),
                    velocities: s.velocity.into_iter().map(Vector3::from).collect(),
                    accelerations: s.acceleration.map(|a| a.into_iter().map(Vector3::from).collect()),
                })
                .collect(),
            meta: TrajectoryMeta {
                letter: file.letter,
                profile: file.profile,
                speed_mps: file.speed_mps,
                accel_mps2: file.accel_mps2,
                width_m: file.width_m,
                height_m: file.height_m,
            },
        };
        trajectory.validate(what)?;
        Ok(trajectory)
    }

    /// Reads a trajectory file in either format we write: the trajectory CSV when the name ends in
    /// `.csv` (any case), else the reference JSON.
    pub fn read_file(path: &std::path::Path) -> Result<Self, CoreError> {
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
            let bytes = crate::files::read_input(path)?;
            Self::read_csv(bytes.as_slice(), &path.display().to_string())
        } else {
            Self::read_reference_file(path)
        }
    }

    /// Reads a reference-format trajectory file.
    pub fn read_reference_file(path: &std::path::Path) -> Result<Self, CoreError> {
        let bytes = crate::files::read_input(path)?;
        Self::read_reference_json(bytes.as_slice(), &path.display().to_string())
    }

    /// Writes the reference JSON format, with our versioned extra keys.
    pub fn write_reference_json(&self, mut writer: impl Write) -> Result<(), CoreError> {
        let mut out = Vec::new();
        self.append_reference_json(&mut out)?;
        writer
            .write_all(&out)
            .map_err(|e| CoreError::Parse { what: "trajectory".into(), message: e.to_string() })
    }

    /// [`Trajectory::write_reference_json`] appended to a buffer (which a caller writing many
    /// files can reuse): the same bytes serde_json writes for the file, written directly.
    pub fn append_reference_json(&self, out: &mut Vec<u8>) -> Result<(), CoreError> {
        json::write(self, out)
            .map_err(|e| CoreError::Parse { what: "trajectory".into(), message: e.to_string() })
    }

    /// Writes the trajectory CSV: `t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,state`, one row per setpoint.
    /// The first row is `start_position` at t = 0 with the first fragment's state and zero velocity.
    pub fn write_csv(&self, mut writer: impl Write) -> std::io::Result<()> {
        writeln!(writer, "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,state")?;
        let first_state = self.fragments.first().map_or(SegmentState::Lit, |f| f.state);
        let p = self.start_position;
        writeln!(writer, "0,{},{},{},0,0,0,{}", p.x, p.y, p.z, first_state)?;
        for sp in self.setpoints() {
            let (p, v) = (sp.position, sp.velocity);
            writeln!(writer, "{},{},{},{},{},{},{},{}", sp.t_s, p.x, p.y, p.z, v.x, v.y, v.z, sp.state)?;
        }
        Ok(())
    }

    /// Reads the trajectory CSV written by [`Trajectory::write_csv`]. Consecutive rows of the same
    /// state form one fragment (the CSV has no fragment column, so two adjacent lit fragments read
    /// back as one; every setpoint and its state are kept exactly); `fps` comes from the time step
    /// of the first two rows.
    pub fn read_csv(reader: impl Read, what: &str) -> Result<Self, CoreError> {
        let mut rdr = csv::ReaderBuilder::new().has_headers(true).from_reader(reader);
        let expected = ["t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "state"];
        let headers =
            rdr.headers().map_err(|e| CoreError::Parse { what: what.into(), message: e.to_string() })?;
        let got: Vec<&str> = headers.iter().collect();
        if got != expected {
            let problem = format!("must be {}, got {}", expected.join(","), got.join(","));
            return Err(CoreError::invalid(what, "header", problem));
        }
        let mut rows = Vec::new();
        for (i, rec) in rdr.records().enumerate() {
            let line = i + 2;
            let rec = rec
                .map_err(|e| CoreError::Parse { what: what.into(), message: format!("line {line}: {e}") })?;
            let num = |k: usize| -> Result<f64, CoreError> {
                rec[k].parse::<f64>().map_err(|_| {
                    CoreError::invalid(
                        what,
                        format!("line {line} column {}", expected[k]),
                        format!("is not a number: {:?}", &rec[k]),
                    )
                })
            };
            let state: SegmentState = rec[7]
                .parse()
                .map_err(|e: String| CoreError::invalid(what, format!("line {line} column state"), e))?;
            rows.push((
                num(0)?,
                Point3::new(num(1)?, num(2)?, num(3)?),
                Vector3::new(num(4)?, num(5)?, num(6)?),
                state,
            ));
        }
        if rows.len() < 2 {
            return Err(CoreError::invalid(
                what,
                "rows",
                "a trajectory CSV needs the start row and at least one setpoint",
            ));
        }
        let dt = rows[1].0 - rows[0].0;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::invalid(what, "t_s", format!("must increase, got step {dt}")));
        }
        let mut fragments: Vec<Fragment> = Vec::new();
        for (_, p, v, state) in &rows[1..] {
            match fragments.last_mut() {
                Some(f) if f.state == *state => {
                    f.positions.push(*p);
                    f.velocities.push(*v);
                }
                _ => fragments.push(Fragment::new(*state, vec![*p], vec![*v])),
            }
        }
        let trajectory = Trajectory {
            fps: 1.0 / dt,
            reference_duration_s: 0.0,
            start_position: rows[0].1,
            fragments,
            meta: TrajectoryMeta::default(),
        };
        trajectory.validate(what)?;
        Ok(trajectory)
    }
}

/// The reference animation data: per segment its state and its whole smoothed path (first sample
/// included, no offset), plus the reference `duration`.
#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    /// The reference's `duration` field, s.
    pub duration_s: f64,
    /// Per segment: its state and its path (design scaling, not centred).
    pub segments: Vec<(SegmentState, Vec<Point3<f64>>)>,
}

impl Animation {
    /// Writes the reference animation JSON.
    pub fn write_json(&self, writer: impl Write) -> Result<(), CoreError> {
        let file = AnimationFile {
            duration: self.duration_s,
            segments: self
                .segments
                .iter()
                .map(|(state, path)| AnimationSegment {
                    state: *state,
                    path: path.iter().map(|p| (*p).into()).collect(),
                })
                .collect(),
        };
        serde_json::to_writer(writer, &file)
            .map_err(|e| CoreError::Parse { what: "animation".into(), message: e.to_string() })
    }

    /// Reads the reference animation JSON.
    pub fn read_json(reader: impl Read, what: &str) -> Result<Self, CoreError> {
        let file: AnimationFile = serde_json::from_reader(reader)
            .map_err(|e| CoreError::Parse { what: what.to_string(), message: e.to_string() })?;
        let anim = Animation {
            duration_s: file.duration,
            segments: file
                .segments
                .into_iter()
                .map(|s| (s.state, s.path.into_iter().map(Point3::from).collect()))
                .collect(),
        };
        for (i, (_, path)) in anim.segments.iter().enumerate() {
            for (j, p) in path.iter().enumerate() {
                check_finite(what, &format!("segments[{i}].path[{j}]"), p.coords.as_slice())?;
            }
        }
        Ok(anim)
    }
}

fn check_finite(what: &str, field: &str, values: &[f64]) -> Result<(), CoreError> {
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(CoreError::invalid(what, field, format!("must be finite, got {v}")));
    }
    if let Some(v) = values.iter().find(|v| v.abs() > crate::MAX_COORDINATE) {
        return Err(CoreError::invalid(
            what,
            field,
            format!("{v} is beyond ±{} (m, m/s: fls_core::MAX_COORDINATE)", crate::MAX_COORDINATE),
        ));
    }
    Ok(())
}

#[derive(Serialize, Deserialize)]
struct ReferenceFile {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    format: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    version: Option<u32>,
    fps: f64,
    duration: f64,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    duration_s: Option<f64>,
    start_position: [f64; 3],
    segments: Vec<ReferenceSegment>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    letter: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    profile: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    speed_mps: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    accel_mps2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    width_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    height_m: Option<f64>,
}

#[derive(Serialize, Deserialize)]
struct ReferenceSegment {
    state: SegmentState,
    position: Vec<[f64; 3]>,
    velocity: Vec<[f64; 3]>,
    /// Our extra key: the acceleration feed-forward per setpoint, m/s².
    #[serde(skip_serializing_if = "Option::is_none", default)]
    acceleration: Option<Vec<[f64; 3]>>,
}

#[derive(Serialize, Deserialize)]
struct AnimationFile {
    duration: f64,
    segments: Vec<AnimationSegment>,
}

#[derive(Serialize, Deserialize)]
struct AnimationSegment {
    state: SegmentState,
    path: Vec<[f64; 3]>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Trajectory {
        Trajectory {
            fps: 30.0,
            reference_duration_s: 1.5,
            start_position: Point3::new(-0.2, 0.0, 0.0),
            fragments: vec![
                Fragment::new(
                    SegmentState::Lit,
                    vec![Point3::new(-0.2, 0.0, 0.1), Point3::new(-0.2, 0.0, 0.2)],
                    vec![Vector3::new(0.0, 0.0, 3.0), Vector3::new(0.3, 0.0, -6.0)],
                ),
                Fragment::new(
                    SegmentState::Return,
                    vec![Point3::new(-0.19, 0.0, 0.0)],
                    vec![Vector3::new(0.0, 0.0, 3.0)],
                ),
            ],
            meta: TrajectoryMeta { letter: Some("N".into()), ..Default::default() },
        }
    }

    #[test]
    fn reference_json_round_trip_is_lossless() {
        let t = sample();
        let mut buf = Vec::new();
        t.write_reference_json(&mut buf).unwrap();
        let back = Trajectory::read_reference_json(buf.as_slice(), "test").unwrap();
        assert_eq!(back, t);
    }

    #[test]
    fn accelerations_are_written_as_an_extra_key_and_read_back() {
        let mut t = sample();
        t.derive_accelerations();
        assert!(t.has_accelerations());
        // Points (−0.2,0,0) → (−0.2,0,0.1) → (−0.2,0,0.2) → (−0.19,0,0), then on with the last
        // velocity (0,0,3)·τ; second differences / τ² at τ = 1/30.
        let a: Vec<Vector3<f64>> = t.setpoints().map(|s| s.acceleration.unwrap()).collect();
        assert!(a[0].norm() < 1e-9, "{:?}", a[0]);
        assert!((a[1] - Vector3::new(9.0, 0.0, -270.0)).norm() < 1e-9, "{:?}", a[1]);
        assert!((a[2] - Vector3::new(-9.0, 0.0, 270.0)).norm() < 1e-9, "{:?}", a[2]);
        let mut buf = Vec::new();
        t.write_reference_json(&mut buf).unwrap();
        let json: serde_json::Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(json["segments"][0]["acceleration"].as_array().unwrap().len(), 2);
        let back = Trajectory::read_reference_json(buf.as_slice(), "test").unwrap();
        assert_eq!(back, t);
        // A reader of the reference format sees the keys it knows, unchanged.
        assert_eq!(json["segments"][0]["velocity"][1], serde_json::json!([0.3, 0.0, -6.0]));
        // Without accelerations the key is absent and setpoints carry none.
        let mut buf = Vec::new();
        sample().write_reference_json(&mut buf).unwrap();
        assert!(!String::from_utf8(buf).unwrap().contains("acceleration"));
        assert!(sample().setpoints().all(|s| s.acceleration.is_none()));
    }

    #[test]
    fn mismatched_acceleration_count_is_rejected() {
        let mut t = sample();
        t.derive_accelerations();
        t.fragments[1].accelerations.as_mut().unwrap().push(Vector3::zeros());
        let err = t.validate("x").unwrap_err().to_string();
        assert!(err.contains("segments[1].acceleration"), "{err}");
    }

    #[test]
    fn csv_round_trip_keeps_setpoints() {
        let t = sample();
        let mut buf = Vec::new();
        t.write_csv(&mut buf).unwrap();
        let back = Trajectory::read_csv(buf.as_slice(), "test").unwrap();
        assert_eq!(back.fragments, t.fragments);
        assert_eq!(back.start_position, t.start_position);
        assert!((back.fps - 30.0).abs() < 1e-9);
    }

    #[test]
    fn setpoint_times_are_multiples_of_tau() {
        let t = sample();
        let times: Vec<f64> = t.setpoints().map(|s| s.t_s).collect();
        assert_eq!(times, vec![1.0 / 30.0, 2.0 / 30.0, 3.0 / 30.0]);
        assert!((t.duration_s() - 0.1).abs() < 1e-12);
        assert!((t.lit_duration_s() - 2.0 / 30.0).abs() < 1e-12);
    }

    #[test]
    fn truncated_file_names_position() {
        let err = Trajectory::read_reference_json(&b"{\"fps\": 30, \"duration\": 1, \"segm"[..], "t.json")
            .unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("t.json") && msg.contains("line 1"), "{msg}");
    }

    #[test]
    fn mismatched_velocity_count_is_rejected() {
        let mut t = sample();
        t.fragments[0].velocities.pop();
        let err = t.validate("x").unwrap_err().to_string();
        assert!(err.contains("segments[0].velocity"), "{err}");
    }

    #[test]
    fn unknown_version_is_refused() {
        let text = r#"{"format":"fls-trajectory","version":99,"fps":30,"duration":0,"start_position":[0,0,0],"segments":[]}"#;
        let err = Trajectory::read_reference_json(text.as_bytes(), "v").unwrap_err().to_string();
        assert!(err.contains("version"), "{err}");
    }
}
