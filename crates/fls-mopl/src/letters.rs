//! Shapes to plan: the 26 built-in letters and user strokes files.
//!
//! Built-in letters are the original planner's stroke table (`data/letters.json`, copied from the
//! reference data), authored as (x, y, 0) in a 0.8 × 2 design box and scaled to
//! `(x / 0.8 · width, z, y / 2 · height)`: the design y becomes the up axis, the second axis is depth.
//! A strokes file may use that design frame (the default) or give metres in the letter frame directly.

use std::sync::OnceLock;

use nalgebra::Point3;
use serde::Deserialize;

use crate::PlanError;

/// Width of the design box the built-in strokes are authored in.
pub const DESIGN_WIDTH: f64 = 0.8;
/// Height of the design box.
pub const DESIGN_HEIGHT: f64 = 2.0;

/// The frame a shape's control points are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StrokeFrame {
    /// The built-in letters' 0.8 × 2 design box, scaled to width × height and centred in x.
    #[default]
    Design,
    /// Metres in the letter frame (x right, y depth, z up), used as given.
    Metres,
}

/// A shape: named strokes of control points in a known frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// The letter or shape name.
    pub name: String,
    /// Control points per stroke, as authored.
    pub strokes: Vec<Vec<Point3<f64>>>,
    /// The frame of those control points.
    pub frame: StrokeFrame,
}

impl Shape {
    /// Control points in the letter frame (before centring): design strokes scaled with the
    /// original's rule, evaluated left to right in float64 as it does.
    pub fn scaled_strokes(&self, width_m: f64, height_m: f64) -> Vec<Vec<Point3<f64>>> {
        match self.frame {
            StrokeFrame::Design => self
                .strokes
                .iter()
                .map(|s| {
                    s.iter()
                        .map(|p| {
                            Point3::new(p.x / DESIGN_WIDTH * width_m, p.z, p.y / DESIGN_HEIGHT * height_m)
                        })
                        .collect()
                })
                .collect(),
            StrokeFrame::Metres => self.strokes.clone(),
        }
    }

    /// The x offset added to trajectory positions: −width/2 for design shapes (the reference
    /// centres letters), 0 for shapes already given in the letter frame.
    pub fn x_offset_m(&self, width_m: f64) -> f64 {
        match self.frame {
            StrokeFrame::Design => -width_m / 2.0,
            StrokeFrame::Metres => 0.0,
        }
    }
}

#[derive(Deserialize)]
struct LetterTable {
    letters: Vec<String>,
    strokes: std::collections::BTreeMap<String, Vec<Vec<[f64; 3]>>>,
}

/// A letter and its strokes of control points.
type LetterStrokes = (char, Vec<Vec<Point3<f64>>>);

fn table() -> &'static Vec<LetterStrokes> {
    static TABLE: OnceLock<Vec<LetterStrokes>> = OnceLock::new();
    TABLE.get_or_init(|| {
        // The embedded table is part of the build and checked by `builtin_table_has_26_letters`.
        let parsed: LetterTable = match serde_json::from_str(include_str!("../data/letters.json")) {
            Ok(t) => t,
            Err(_) => return Vec::new(),
        };
        parsed
            .letters
            .iter()
            .filter_map(|l| {
                let c = l.chars().next()?;
                let strokes = parsed.strokes.get(l)?;
                Some((c, strokes.iter().map(|s| s.iter().map(|p| Point3::from(*p)).collect()).collect()))
            })
            .collect()
    })
}

/// The built-in letters, in order (A–Z).
pub fn builtin_letters() -> Vec<char> {
    table().iter().map(|(c, _)| *c).collect()
}

/// The built-in shape of a letter (case-insensitive, as the original's `letter.upper()`).
pub fn builtin(letter: char) -> Result<Shape, PlanError> {
    let upper = letter.to_ascii_uppercase();
    table()
        .iter()
        .find(|(c, _)| *c == upper)
        .map(|(c, strokes)| Shape {
            name: c.to_string(),
            strokes: strokes.clone(),
            frame: StrokeFrame::Design,
        })
        .ok_or(PlanError::UnknownLetter { letter })
}

/// The shapes of every character of `text`.
pub fn shapes_for_text(text: &str) -> Result<Vec<Shape>, PlanError> {
    if text.is_empty() {
        return Err(PlanError::EmptyText);
    }
    text.chars().map(builtin).collect()
}

/// Parses a strokes file: either a list of strokes, or `{"strokes": [...], "frame": "design"|"metres"}`;
/// each stroke a list of `[x, y, z]` numbers. `what` names the file in messages.
pub fn parse_strokes(text: &str, name: &str, what: &str) -> Result<Shape, PlanError> {
    let err = |message: String| PlanError::StrokesFile { what: what.to_string(), message };
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| err(format!("not valid JSON: {e}")))?;
    let (strokes_value, frame) = match &value {
        serde_json::Value::Array(_) => (&value, StrokeFrame::Design),
        serde_json::Value::Object(map) => {
            // A misspelt key (`"Frame"`) would otherwise be ignored and the shape planned in the
            // wrong frame without a word.
            if let Some(key) = map.keys().find(|k| !matches!(k.as_str(), "strokes" | "frame")) {
                return Err(err(format!(
                    "unknown field `{key}` (expected `strokes` and optionally `frame`; keys are lower case)"
                )));
            }
            let strokes = map.get("strokes").ok_or_else(|| {
                err("field `strokes` is missing (expected a list of strokes or {\"strokes\": [...]})".into())
            })?;
            let frame = match map.get("frame") {
                None => StrokeFrame::Design,
                Some(serde_json::Value::String(s)) if s == "design" => StrokeFrame::Design,
                Some(serde_json::Value::String(s)) if s == "metres" || s == "meters" => StrokeFrame::Metres,
                Some(other) => {
                    return Err(err(format!("field `frame` is {other}, expected \"design\" or \"metres\"")))
                }
            };
            (strokes, frame)
        }
        other => {
            return Err(err(format!(
                "expected a list of strokes or an object with `strokes`, got {}",
                kind(other)
            )))
        }
    };
    let list = strokes_value
        .as_array()
        .ok_or_else(|| err(format!("field `strokes` is {}, expected a list", kind(strokes_value))))?;
    let mut strokes = Vec::with_capacity(list.len());
    for (i, stroke) in list.iter().enumerate() {
        let points = stroke
            .as_array()
            .ok_or_else(|| err(format!("strokes[{i}] is {}, expected a list of points", kind(stroke))))?;
        let mut pts = Vec::with_capacity(points.len());
        for (j, p) in points.iter().enumerate() {
            let coords = p
                .as_array()
                .ok_or_else(|| err(format!("strokes[{i}][{j}] is {}, expected [x, y, z]", kind(p))))?;
            if coords.len() != 3 {
                return Err(err(format!(
                    "strokes[{i}][{j}] has {} numbers, expected 3 ([x, y, z])",
                    coords.len()
                )));
            }
            let mut xyz = [0.0; 3];
            for (c, v) in coords.iter().enumerate() {
                xyz[c] = v
                    .as_f64()
                    .ok_or_else(|| err(format!("strokes[{i}][{j}][{c}] is {v}, expected a number")))?;
            }
            pts.push(Point3::from(xyz));
        }
        strokes.push(pts);
    }
    let shape = Shape { name: name.to_string(), strokes, frame };
    validate_strokes(&shape.strokes, what)?;
    Ok(shape)
}

/// A warning when a shape would be drawn as a flat line because its height axis never changes
/// while its depth axis does — the mark of a shape written with the other axis up (design frame: y
/// up, z depth; metres: z up, y depth). `None` when the shape has height.
pub fn flatness_warning(shape: &Shape) -> Option<String> {
    let (up, depth, up_name, depth_name, frame) = match shape.frame {
        StrokeFrame::Design => (1, 2, "y", "z", "design frame (x right, y up, z depth)"),
        StrokeFrame::Metres => (2, 1, "z", "y", "metres frame (x right, y depth, z up)"),
    };
    let span = |axis: usize| {
        let vals = shape.strokes.iter().flatten().map(|p| p[axis]);
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        hi - lo
    };
    (span(up) < 1e-9 && span(depth) > 1e-9).then(|| {
        format!(
            "{}: every control point has the same {up_name} but {depth_name} varies; in the {frame} {up_name} is up, \
             so the shape is drawn as a flat line — swap {up_name} and {depth_name} if {depth_name} was meant to be up",
            shape.name
        )
    })
}

/// The most control points a shape may have over all its strokes: a letter has up to 13, a text of
/// a hundred glyphs a few thousand, an SVG drawing's curves a few thousand samples; planning grows
/// with them (a 2,000-point stroke takes 0.15 s), so a shape far beyond is refused, not planned
/// for minutes.
pub const MAX_CONTROL_POINTS: usize = 20_000;

/// Checks that a shape can be planned: at least one stroke, each with ≥ 2 finite control points,
/// no two consecutive ones coincident.
pub fn validate_strokes(strokes: &[Vec<Point3<f64>>], what: &str) -> Result<(), PlanError> {
    if strokes.is_empty() {
        return Err(PlanError::NoStrokes { what: what.to_string() });
    }
    let total: usize = strokes.iter().map(Vec::len).sum();
    if total > MAX_CONTROL_POINTS {
        return Err(PlanError::TooManyPoints { what: what.to_string(), count: total });
    }
    for (i, s) in strokes.iter().enumerate() {
        if s.len() < 2 {
            return Err(PlanError::TooFewPoints { what: what.to_string(), stroke: i, count: s.len() });
        }
        for (j, p) in s.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite() && v.abs() <= fls_core::MAX_COORDINATE) {
                return Err(PlanError::NonFinite { what: what.to_string(), stroke: i, point: j });
            }
        }
        for (j, w) in s.windows(2).enumerate() {
            // The same 1e-6 the original uses to decide that two points are one.
            if (w[1] - w[0]).norm() < 1e-6 {
                return Err(PlanError::CoincidentPoints {
                    what: what.to_string(),
                    stroke: i,
                    first: j,
                    second: j + 1,
                    point: [w[0].x, w[0].y, w[0].z],
                });
            }
        }
    }
    Ok(())
}

fn kind(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "a list",
        serde_json::Value::Object(_) => "an object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shape_written_with_the_other_axis_up_is_flagged() {
        let flat = parse_strokes(r#"{"strokes": [[[0, 0, 0], [0.8, 0, 2]]]}"#, "Z", "t").unwrap();
        let w = flatness_warning(&flat).unwrap();
        assert!(w.contains("same y") && w.contains("flat line"), "{w}");
        let metres =
            parse_strokes(r#"{"strokes": [[[0, 0, 0], [0.4, 0.3, 0]]], "frame": "metres"}"#, "Z", "t")
                .unwrap();
        assert!(flatness_warning(&metres).unwrap().contains("same z"));
        // A horizontal bar alone is flat on purpose: no depth, no warning; real letters have height.
        let bar = parse_strokes(r#"[[[0, 1, 0], [0.8, 1, 0]]]"#, "-", "t").unwrap();
        assert_eq!(flatness_warning(&bar), None);
        assert_eq!(flatness_warning(&builtin('E').unwrap()), None);
    }

    #[test]
    fn builtin_table_has_26_letters() {
        assert_eq!(builtin_letters().iter().collect::<String>(), "ABCDEFGHIJKLMNOPQRSTUVWXYZ");
        for c in builtin_letters() {
            let s = builtin(c).unwrap();
            validate_strokes(&s.strokes, "builtin").unwrap();
        }
    }

    #[test]
    fn lowercase_is_accepted_and_digits_are_not() {
        assert_eq!(builtin('n').unwrap().name, "N");
        assert_eq!(builtin('7').unwrap_err(), PlanError::UnknownLetter { letter: '7' });
        assert_eq!(shapes_for_text("").unwrap_err(), PlanError::EmptyText);
    }

    #[test]
    fn design_scaling_matches_the_rule() {
        let s = builtin('A').unwrap();
        let scaled = s.scaled_strokes(0.4, 0.6);
        // A's apex (0.5, 2, 0) → (0.5/0.8·0.4, 0, 2/2·0.6).
        assert_eq!(scaled[0][1], Point3::new(0.5 / 0.8 * 0.4, 0.0, 2.0 / 2.0 * 0.6));
    }

    #[test]
    fn strokes_file_forms() {
        let list = parse_strokes("[[[0,0,0],[0.8,2,0]]]", "X", "f").unwrap();
        assert_eq!(list.frame, StrokeFrame::Design);
        let obj =
            parse_strokes(r#"{"strokes": [[[0,0,0],[0.1,0,0.2]]], "frame": "metres"}"#, "X", "f").unwrap();
        assert_eq!(obj.frame, StrokeFrame::Metres);
        assert_eq!(obj.scaled_strokes(0.4, 0.6)[0][1], Point3::new(0.1, 0.0, 0.2));
    }

    #[test]
    fn strokes_file_errors_name_the_field() {
        let cases = [
            ("[[[0,0,0]]]", "stroke 0 has 1 control point"),
            ("[[[0,0,0],[0,1", "line 1"),
            (r#"{"strokes": []}"#, "no strokes"),
            (r#"{"strokes": [[[0,0,0],[0.8,0,2]]], "Frame": "metres"}"#, "unknown field `Frame`"),
            ("[[[0,0,0],[0,0,0]]]", "coincident"),
            (r#"[[[0,0,0],["a",1,0]]]"#, "strokes[0][1][0]"),
            (r#"{"strokes": [], "frame": "feet"}"#, "`frame`"),
            ("[]", "no strokes"),
            ("[[[0,0],[1,1]]]", "expected 3"),
        ];
        for (text, want) in cases {
            let err = parse_strokes(text, "X", "f.json").unwrap_err().to_string();
            assert!(err.contains(want), "{text}: {err}");
            assert!(err.starts_with("f.json"), "{err}");
        }
    }
}
