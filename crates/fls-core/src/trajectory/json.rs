//! The reference JSON written directly into a byte buffer: the bytes serde_json writes for the
//! file struct (`ReferenceFile`: compact, keys in its order, absent options skipped, every number
//! formatted by zmij's shortest round trip as serde_json formats it, a non-finite one as `null`),
//! without first copying every setpoint into that struct and without serde's writer calls per
//! token. A letter's trajectory is ~10⁴ numbers and `fls plan A…Z` writes 26 of them, so this is
//! most of a whole `fls plan` process after planning (docs/benchmarks.md, "Motion planner").
//! The test below holds it to serde_json's bytes.

use nalgebra::{Point3, Vector3};

use super::{Trajectory, TRAJECTORY_FORMAT, TRAJECTORY_VERSION};

/// Appends a number as serde_json writes an `f64`.
fn number(out: &mut Vec<u8>, buf: &mut zmij::Buffer, v: f64) {
    if v.is_finite() {
        out.extend_from_slice(buf.format_finite(v).as_bytes());
    } else {
        out.extend_from_slice(b"null");
    }
}

/// Appends `[x,y,z]`.
fn triple(out: &mut Vec<u8>, buf: &mut zmij::Buffer, v: [f64; 3]) {
    out.push(b'[');
    number(out, buf, v[0]);
    out.push(b',');
    number(out, buf, v[1]);
    out.push(b',');
    number(out, buf, v[2]);
    out.push(b']');
}

/// Appends `,"key":[[x,y,z],…]`.
fn triples(out: &mut Vec<u8>, buf: &mut zmij::Buffer, key: &str, vs: impl Iterator<Item = [f64; 3]>) {
    out.extend_from_slice(b",\"");
    out.extend_from_slice(key.as_bytes());
    out.extend_from_slice(b"\":[");
    for (i, v) in vs.enumerate() {
        if i > 0 {
            out.push(b',');
        }
        triple(out, buf, v);
    }
    out.push(b']');
}

/// Appends `"key":` (keys are ours: plain ASCII, nothing to escape).
fn key(out: &mut Vec<u8>, first: bool, key: &str) {
    if !first {
        out.push(b',');
    }
    out.push(b'"');
    out.extend_from_slice(key.as_bytes());
    out.extend_from_slice(b"\":");
}

fn point(p: &Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

fn vector(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Bytes a trajectory's file will take, about: ~20 per number.
pub(super) fn size_hint(t: &Trajectory) -> usize {
    let per_setpoint = if t.has_accelerations() { 9 } else { 6 };
    512 + t.setpoint_count() * per_setpoint * 20
}

/// Appends `t`'s reference JSON to `out`. Strings (the letter, the profile) go through serde_json,
/// so their escaping is its own.
pub(super) fn write(t: &Trajectory, out: &mut Vec<u8>) -> serde_json::Result<()> {
    let mut buf = zmij::Buffer::new();
    out.reserve(size_hint(t));
    out.push(b'{');
    key(out, true, "format");
    serde_json::to_writer(&mut *out, TRAJECTORY_FORMAT)?;
    key(out, false, "version");
    out.extend_from_slice(TRAJECTORY_VERSION.to_string().as_bytes());
    key(out, false, "fps");
    number(out, &mut buf, t.fps);
    key(out, false, "duration");
    number(out, &mut buf, t.reference_duration_s);
    key(out, false, "duration_s");
    number(out, &mut buf, t.duration_s());
    key(out, false, "start_position");
    triple(out, &mut buf, point(&t.start_position));
    key(out, false, "segments");
    out.push(b'[');
    for (i, f) in t.fragments.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        out.push(b'{');
        key(out, true, "state");
        serde_json::to_writer(&mut *out, &f.state)?;
        triples(out, &mut buf, "position", f.positions.iter().map(point));
        triples(out, &mut buf, "velocity", f.velocities.iter().map(vector));
        if let Some(a) = &f.accelerations {
            triples(out, &mut buf, "acceleration", a.iter().map(vector));
        }
        out.push(b'}');
    }
    out.push(b']');
    let m = &t.meta;
    for (name, text) in [("letter", &m.letter), ("profile", &m.profile)] {
        if let Some(text) = text {
            key(out, false, name);
            serde_json::to_writer(&mut *out, text)?;
        }
    }
    for (name, v) in [
        ("speed_mps", m.speed_mps),
        ("accel_mps2", m.accel_mps2),
        ("width_m", m.width_m),
        ("height_m", m.height_m),
    ] {
        if let Some(v) = v {
            key(out, false, name);
            number(out, &mut buf, v);
        }
    }
    out.push(b'}');
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{Fragment, ReferenceFile, ReferenceSegment, SegmentState, TrajectoryMeta};
    use super::*;
    use proptest::prelude::*;

    /// What serde_json writes for `t` (the file struct, as `write_reference_json` built it before).
    fn by_serde(t: &Trajectory) -> Vec<u8> {
        let file = ReferenceFile {
            format: Some(TRAJECTORY_FORMAT.into()),
            version: Some(TRAJECTORY_VERSION),
            fps: t.fps,
            duration: t.reference_duration_s,
            duration_s: Some(t.duration_s()),
            start_position: t.start_position.into(),
            segments: t
                .fragments
                .iter()
                .map(|f| ReferenceSegment {
                    state: f.state,
                    position: f.positions.iter().map(|p| (*p).into()).collect(),
                    velocity: f.velocities.iter().map(|v| (*v).into()).collect(),
                    acceleration: f.accelerations.as_ref().map(|a| a.iter().map(|v| (*v).into()).collect()),
                })
                .collect(),
            letter: t.meta.letter.clone(),
            profile: t.meta.profile.clone(),
            speed_mps: t.meta.speed_mps,
            accel_mps2: t.meta.accel_mps2,
            width_m: t.meta.width_m,
            height_m: t.meta.height_m,
        };
        serde_json::to_vec(&file).unwrap()
    }

    fn by_hand(t: &Trajectory) -> Vec<u8> {
        let mut out = Vec::new();
        write(t, &mut out).unwrap();
        out
    }

    /// Numbers of every kind zmij and serde_json treat differently: integers, tiny and huge
    /// magnitudes (exponent notation), negative zero, subnormals, NaN and the infinities.
    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1.0..1.0f64,
            any::<f64>(),
            Just(0.0),
            Just(-0.0),
            Just(30.0),
            Just(1e-7),
            Just(1.5e300),
            Just(f64::MIN_POSITIVE / 4.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            (-1000i32..1000).prop_map(f64::from),
        ]
    }

    fn fragment() -> impl Strategy<Value = Fragment> {
        (0..3usize, prop::collection::vec(prop::array::uniform9(value()), 0..6), any::<bool>()).prop_map(
            |(s, rows, acc)| Fragment {
                state: [SegmentState::Lit, SegmentState::Dark, SegmentState::Return][s],
                positions: rows.iter().map(|r| Point3::new(r[0], r[1], r[2])).collect(),
                velocities: rows.iter().map(|r| Vector3::new(r[3], r[4], r[5])).collect(),
                accelerations: acc.then(|| rows.iter().map(|r| Vector3::new(r[6], r[7], r[8])).collect()),
            },
        )
    }

    fn text() -> impl Strategy<Value = Option<String>> {
        prop_oneof![
            Just(None),
            Just(Some("N".to_string())),
            Just(Some("quote \" backslash \\ tab \t newline \n bell \u{7} del \u{7f} é ✓".to_string())),
            any::<String>().prop_map(Some),
        ]
    }

    fn maybe() -> impl Strategy<Value = Option<f64>> {
        prop_oneof![Just(None), value().prop_map(Some)]
    }

    proptest! {
        #[test]
        fn the_hand_written_json_is_serde_jsons_byte_for_byte(
            fps in value(),
            duration in value(),
            start in prop::array::uniform3(value()),
            fragments in prop::collection::vec(fragment(), 0..4),
            letter in text(),
            profile in text(),
            numbers in prop::array::uniform4(maybe()),
        ) {
            let t = Trajectory {
                fps,
                reference_duration_s: duration,
                start_position: Point3::from(start),
                fragments,
                meta: TrajectoryMeta {
                    letter,
                    profile,
                    speed_mps: numbers[0],
                    accel_mps2: numbers[1],
                    width_m: numbers[2],
                    height_m: numbers[3],
                },
            };
            let (ours, theirs) = (by_hand(&t), by_serde(&t));
            prop_assert_eq!(String::from_utf8(ours).unwrap(), String::from_utf8(theirs).unwrap());
        }
    }
}
