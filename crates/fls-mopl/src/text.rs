//! Text as one drawing: glyphs laid out left to right on one baseline, their strokes a new source
//! of strokes for the same planner.
//!
//! The paper's 26 capitals keep their own strokes ([`crate::letters`]); every other printable ASCII
//! character comes from a single-stroke Hershey font, by default Simplex Roman ("futural",
//! `data/futural.jhf`, public domain; see `data/README.md`).
//!
//! Layout (letter frame, metres: x right, z up; DESIGN §2): `height_m` is the capital height, so
//! one font unit is `height_m / (base_line − cap_line)` (21 units for the Hershey roman fonts); the
//! baseline is z = 0 and descenders go below it. A font glyph advances by its own width (its left
//! and right side bearings); a paper capital by its strokes' extent at `capital_width_m` plus
//! [`CAPITAL_BEARING_UNITS`] on each side; every glyph adds `spacing_m`. The whole line is centred
//! on x = 0.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use nalgebra::Point3;

use crate::letters::{self, Shape, StrokeFrame};
use crate::PlanError;

/// Side bearing of a paper capital inside a text, font units each side (futural's capitals have
/// 1–4; 3 keeps the paper's letters about as far apart as the font's own).
pub const CAPITAL_BEARING_UNITS: f64 = 3.0;

/// A polyline of a font glyph turns by at least this much at a vertex to be drawn as a corner (a
/// new stroke starts there); smaller turns are points of one smooth curve. The Hershey glyphs'
/// curves turn ≤ 53° per vertex, their corners ≥ 84°.
pub const CORNER_DEG: f64 = 60.0;

/// A polyline vertex between two edges whose lengths differ by at least this factor also starts a
/// new stroke: an interpolating spline through a short curved edge and a long straight one bulges
/// off the straight one (futural's 'f', 't', 'j': by 3.6 font units), so the long edge is drawn as
/// the line it is.
pub const EDGE_RATIO: f64 = 2.5;

/// One glyph of a Hershey font, in font units (x right, y down).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Glyph {
    /// Left side bearing (the pen position before the glyph), font units.
    pub left: i32,
    /// Right side bearing (the pen position after it).
    pub right: i32,
    /// The pen-down polylines, in drawing order.
    pub strokes: Vec<Vec<(i32, i32)>>,
}

impl Glyph {
    /// The advance width, font units.
    pub fn advance(&self) -> i32 {
        self.right - self.left
    }
}

/// A Hershey font: glyphs for consecutive characters from the space.
#[derive(Debug, Clone, PartialEq)]
pub struct Font {
    /// Its name (the file stem, or `futural`).
    pub name: String,
    /// The capital line (top of a capital), font units (y down).
    pub cap_line: i32,
    /// The baseline, font units.
    pub base_line: i32,
    glyphs: BTreeMap<char, Glyph>,
}

/// The futural font's file, embedded.
const FUTURAL: &str = include_str!("../data/futural.jhf");

impl Font {
    /// Hershey Simplex Roman, the default font (embedded).
    pub fn futural() -> &'static Font {
        static FONT: OnceLock<Font> = OnceLock::new();
        FONT.get_or_init(|| {
            // The embedded file is part of the build; `futural_has_printable_ascii` checks it.
            Font::parse_jhf(FUTURAL, "futural").unwrap_or_else(|_| Font {
                name: "futural".into(),
                cap_line: -12,
                base_line: 9,
                glyphs: BTreeMap::new(),
            })
        })
    }

    /// Parses a Hershey font in the JHF layout: one glyph a record, the first for the space and each
    /// next one for the next character; a record is a 5-column number, a 3-column count of
    /// coordinate pairs (the bearings included), then the pairs as letters offset from `R`, " R"
    /// lifting the pen (records longer than a line continue on the next). An optional first line
    /// `#{"define_cap_line": -12, "define_base_line": 9}` gives the font's lines (else -12 and 9,
    /// those of the Hershey roman fonts).
    ///
    /// Written here rather than taken from the `hershey` crate (0.1.2): that crate wants the records
    /// already split out, drops the bearings a layout needs, and panics on a character below its
    /// first.
    ///
    /// # Errors
    /// [`PlanError::FontFile`] naming the record (1-based line) and what is wrong.
    pub fn parse_jhf(text: &str, name: &str) -> Result<Font, PlanError> {
        let err = |line: usize, message: String| PlanError::FontFile {
            what: name.to_string(),
            message: format!("line {line}: {message}"),
        };
        let (mut cap_line, mut base_line) = (-12, 9);
        let mut glyphs = BTreeMap::new();
        let mut lines = text.lines().enumerate().peekable();
        let mut code = ' ' as u32;
        while let Some((i, line)) = lines.next() {
            if let Some(header) = line.strip_prefix('#') {
                let v: serde_json::Value = serde_json::from_str(header)
                    .map_err(|e| err(i + 1, format!("header is not JSON: {e}")))?;
                let get = |k: &str| v.get(k).and_then(serde_json::Value::as_i64).map(|x| x as i32);
                cap_line = get("define_cap_line").unwrap_or(cap_line);
                base_line = get("define_base_line").unwrap_or(base_line);
                continue;
            }
            if line.trim().is_empty() {
                continue;
            }
            let bytes = line.as_bytes();
            if bytes.len() < 10 || !line.is_ascii() {
                return Err(err(
                    i + 1,
                    "a glyph record needs a number, a count and two bearings (ASCII)".into(),
                ));
            }
            let count: usize = line[5..8]
                .trim()
                .parse()
                .map_err(|_| err(i + 1, format!("count {:?} is not a number", &line[5..8])))?;
            let mut body = line[8..].to_string();
            while body.len() < 2 * count {
                match lines.peek() {
                    Some((_, next)) if next.is_ascii() && !next.starts_with('#') => {
                        body.push_str(next);
                        lines.next();
                    }
                    _ => break,
                }
            }
            if body.len() != 2 * count || count == 0 {
                return Err(err(
                    i + 1,
                    format!("{count} coordinate pairs declared, {} characters given", body.len()),
                ));
            }
            let at = |k: usize| {
                let b = body.as_bytes();
                (i32::from(b[2 * k]) - i32::from(b'R'), i32::from(b[2 * k + 1]) - i32::from(b'R'))
            };
            let (left, right) = at(0);
            let mut strokes: Vec<Vec<(i32, i32)>> = vec![Vec::new()];
            for k in 1..count {
                if &body[2 * k..2 * k + 2] == " R" {
                    strokes.push(Vec::new());
                } else if let Some(s) = strokes.last_mut() {
                    s.push(at(k));
                }
            }
            strokes.retain(|s| !s.is_empty());
            let c = char::from_u32(code)
                .ok_or_else(|| err(i + 1, format!("glyph number {code} is no character")))?;
            glyphs.insert(c, Glyph { left, right, strokes });
            code += 1;
        }
        if glyphs.is_empty() || base_line <= cap_line {
            return Err(PlanError::FontFile {
                what: name.to_string(),
                message: if glyphs.is_empty() {
                    "no glyph records".into()
                } else {
                    format!("base line {base_line} is not below the cap line {cap_line}")
                },
            });
        }
        Ok(Font { name: name.to_string(), cap_line, base_line, glyphs })
    }

    /// The glyph of `c`, if the font has one.
    pub fn glyph(&self, c: char) -> Option<&Glyph> {
        self.glyphs.get(&c)
    }

    /// Every character the font has, in order.
    pub fn chars(&self) -> impl Iterator<Item = char> + '_ {
        self.glyphs.keys().copied()
    }
}

/// Where a character's strokes come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GlyphSource {
    /// The paper's strokes (A–Z).
    Paper,
    /// The font's glyph.
    Font,
}

/// Where `c`'s strokes come from in a text (`None`: neither has it). Capitals are the paper's;
/// the rest the font's.
pub fn glyph_source(c: char, font: &Font) -> Option<GlyphSource> {
    if c.is_ascii_uppercase() {
        Some(GlyphSource::Paper)
    } else {
        font.glyph(c).map(|_| GlyphSource::Font)
    }
}

/// How a text is laid out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextLayout {
    /// Capital height, m.
    pub height_m: f64,
    /// Width of a paper capital's 0.8-wide design box, m (the letters' --width).
    pub capital_width_m: f64,
    /// Extra space after every glyph, m (may be negative, not below the glyphs touching).
    pub spacing_m: f64,
}

/// One glyph placed in a text: its character and its strokes' x extent, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placed {
    /// The character.
    pub c: char,
    /// Leftmost x of its pen box (its advance's start), m.
    pub x0_m: f64,
    /// Rightmost x of its pen box, m.
    pub x1_m: f64,
    /// How many strokes of the text's shape it contributed.
    pub strokes: usize,
}

/// A text as one shape in the metres frame, and where each glyph is.
#[derive(Debug, Clone, PartialEq)]
pub struct Text {
    /// The shape: every glyph's strokes in order, named by the text.
    pub shape: Shape,
    /// Each character (spaces included, with no strokes), left to right.
    pub glyphs: Vec<Placed>,
}

/// Lays `text` out as one drawing.
///
/// # Errors
/// [`PlanError::EmptyText`], [`PlanError::UnknownGlyph`] for a character neither the paper's
/// capitals nor the font have (naming it and its code point), [`PlanError::InvalidSetting`] for a
/// non-positive height or width or a spacing that overlaps glyphs, [`PlanError::NoStrokes`] for a
/// text of spaces only.
pub fn layout(text: &str, font: &Font, layout: &TextLayout) -> Result<Text, PlanError> {
    if text.is_empty() {
        return Err(PlanError::EmptyText);
    }
    for (field, value) in [("height", layout.height_m), ("width", layout.capital_width_m)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(PlanError::InvalidSetting {
                field,
                value,
                bound: "must be a positive number of metres",
            });
        }
    }
    let unit = layout.height_m / f64::from(font.base_line - font.cap_line);
    if !layout.spacing_m.is_finite() || layout.spacing_m < -unit * 2.0 * CAPITAL_BEARING_UNITS {
        return Err(PlanError::InvalidSetting {
            field: "spacing",
            value: layout.spacing_m,
            bound: "must be finite and not pull glyphs into each other (≥ −2 side bearings of a capital)",
        });
    }
    let mut pieces: Vec<(char, f64, Strokes)> = Vec::new();
    for c in text.chars() {
        let (advance, strokes) = match glyph_source(c, font) {
            Some(GlyphSource::Paper) => capital(c, layout, unit)?,
            Some(GlyphSource::Font) => match font.glyph(c) {
                Some(g) => font_glyph(g, font, unit),
                None => return Err(PlanError::UnknownGlyph { ch: c, font: font.name.clone() }),
            },
            None => return Err(PlanError::UnknownGlyph { ch: c, font: font.name.clone() }),
        };
        pieces.push((c, advance + layout.spacing_m, strokes));
    }
    // The last glyph's spacing is not part of the line.
    let total: f64 = pieces.iter().map(|p| p.1).sum::<f64>() - layout.spacing_m;
    let mut pen = -total / 2.0;
    let mut strokes = Vec::new();
    let mut glyphs = Vec::new();
    for (c, advance, glyph) in pieces {
        glyphs.push(Placed { c, x0_m: pen, x1_m: pen + advance - layout.spacing_m, strokes: glyph.len() });
        strokes.extend(
            glyph
                .into_iter()
                .map(|s| s.into_iter().map(|p| p + nalgebra::Vector3::new(pen, 0.0, 0.0)).collect()),
        );
        pen += advance;
    }
    if strokes.is_empty() {
        return Err(PlanError::NoStrokes { what: format!("--text {text:?} (spaces only)") });
    }
    let shape = Shape { name: text.to_string(), strokes, frame: StrokeFrame::Metres };
    letters::validate_strokes(&shape.strokes, &format!("--text {text:?}"))?;
    Ok(Text { shape, glyphs })
}

/// Strokes of control points, letter frame.
type Strokes = Vec<Vec<Point3<f64>>>;

/// A paper capital's advance and strokes, its pen box starting at x = 0.
fn capital(c: char, layout: &TextLayout, unit: f64) -> Result<(f64, Strokes), PlanError> {
    let strokes = letters::builtin(c)?.scaled_strokes(layout.capital_width_m, layout.height_m);
    let (lo, hi) = strokes
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.x), hi.max(p.x)));
    let bearing = CAPITAL_BEARING_UNITS * unit;
    let shift = bearing - lo;
    let placed = strokes
        .into_iter()
        .map(|s| s.into_iter().map(|p| Point3::new(p.x + shift, p.y, p.z)).collect())
        .collect();
    Ok((hi - lo + 2.0 * bearing, placed))
}

/// A font glyph's advance and strokes (split at corners), its pen box starting at x = 0.
fn font_glyph(g: &Glyph, font: &Font, unit: f64) -> (f64, Strokes) {
    let to_m = |(x, y): (i32, i32)| {
        Point3::new(f64::from(x - g.left) * unit, 0.0, f64::from(font.base_line - y) * unit)
    };
    let mut strokes = Vec::new();
    for poly in &g.strokes {
        let mut pts: Vec<Point3<f64>> = Vec::with_capacity(poly.len());
        for p in poly.iter().map(|&p| to_m(p)) {
            if pts.last().is_none_or(|q| (p - q).norm() > 1e-9) {
                pts.push(p);
            }
        }
        strokes.extend(split_at_corners(&pts));
    }
    (f64::from(g.advance()) * unit, strokes)
}

/// A polyline as strokes that are each one smooth run: a new stroke at every vertex turning by at
/// least [`CORNER_DEG`] or joining edges whose lengths differ by [`EDGE_RATIO`] or more. A single
/// point (a Hershey dot) becomes nothing.
pub fn split_at_corners(pts: &[Point3<f64>]) -> Vec<Vec<Point3<f64>>> {
    if pts.len() < 2 {
        return Vec::new();
    }
    let cos_corner = CORNER_DEG.to_radians().cos();
    let mut out = Vec::new();
    let mut run = vec![pts[0]];
    for i in 1..pts.len() {
        run.push(pts[i]);
        if let Some(next) = pts.get(i + 1) {
            let (a, b) = (pts[i] - pts[i - 1], next - pts[i]);
            let ratio = a.norm().max(b.norm()) / a.norm().min(b.norm());
            if a.normalize().dot(&b.normalize()) <= cos_corner || ratio >= EDGE_RATIO {
                out.push(std::mem::replace(&mut run, vec![pts[i]]));
            }
        }
    }
    out.push(run);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout_of(text: &str) -> Text {
        let l = TextLayout { height_m: 0.6, capital_width_m: 0.4, spacing_m: 0.0 };
        layout(text, Font::futural(), &l).unwrap()
    }

    #[test]
    fn futural_has_printable_ascii() {
        let f = Font::futural();
        assert_eq!((f.cap_line, f.base_line), (-12, 9));
        let printable: String = (' '..='~').collect();
        for c in printable.chars() {
            assert!(f.glyph(c).is_some(), "{c:?}");
        }
        // Spot values of the font file: 'o' is one closed polyline of 17 points, 19 units wide;
        // the space has no strokes and advances 16.
        let o = f.glyph('o').unwrap();
        assert_eq!((o.advance(), o.strokes.len(), o.strokes[0].len()), (19, 1, 17));
        assert_eq!(o.strokes[0].first(), o.strokes[0].last());
        assert_eq!((f.glyph(' ').unwrap().advance(), f.glyph(' ').unwrap().strokes.len()), (16, 0));
    }

    #[test]
    fn glyphs_advance_by_their_width_on_one_baseline() {
        let t = layout_of("ab");
        let unit = 0.6 / 21.0;
        let (a, b) = (t.glyphs[0], t.glyphs[1]);
        let f = Font::futural();
        approx::assert_relative_eq!(
            a.x1_m - a.x0_m,
            f64::from(f.glyph('a').unwrap().advance()) * unit,
            epsilon = 1e-12
        );
        approx::assert_relative_eq!(b.x0_m, a.x1_m, epsilon = 1e-12);
        // Centred: the line spans −w/2 … w/2.
        approx::assert_relative_eq!(a.x0_m, -b.x1_m, epsilon = 1e-12);
        // 'b''s stem rises from the baseline (z = 0) to the capital line (0.6 m).
        let zs: Vec<f64> = t.shape.strokes.iter().flatten().map(|p| p.z).collect();
        let (lo, hi) = zs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), z| (l.min(*z), h.max(*z)));
        approx::assert_relative_eq!(lo, 0.0, epsilon = 1e-12);
        approx::assert_relative_eq!(hi, 0.6, epsilon = 1e-12);
        // A descender goes below the baseline: 'g' to 7 units under it.
        let g = layout_of("g");
        let low = g.shape.strokes.iter().flatten().map(|p| p.z).fold(f64::INFINITY, f64::min);
        approx::assert_relative_eq!(low, -7.0 * unit, epsilon = 1e-12);
    }

    #[test]
    fn spacing_adds_between_glyphs_only() {
        let l = TextLayout { height_m: 0.6, capital_width_m: 0.4, spacing_m: 0.1 };
        let t = layout("ab", Font::futural(), &l).unwrap();
        approx::assert_relative_eq!(t.glyphs[1].x0_m - t.glyphs[0].x1_m, 0.1, epsilon = 1e-12);
        let plain = layout_of("ab");
        let width = |t: &Text| t.glyphs[1].x1_m - t.glyphs[0].x0_m;
        approx::assert_relative_eq!(width(&t), width(&plain) + 0.1, epsilon = 1e-12);
    }

    #[test]
    fn capitals_keep_the_papers_strokes() {
        let t = layout_of("N");
        let paper = letters::builtin('N').unwrap().scaled_strokes(0.4, 0.6);
        assert_eq!(t.shape.strokes.len(), paper.len());
        let dx = t.shape.strokes[0][0].x - paper[0][0].x;
        for (s, p) in t.shape.strokes.iter().zip(&paper) {
            assert_eq!(s.len(), p.len());
            for (a, b) in s.iter().zip(p) {
                approx::assert_relative_eq!(a.x - dx, b.x, epsilon = 1e-12);
                assert_eq!((a.y, a.z), (b.y, b.z));
            }
        }
    }

    #[test]
    fn corners_start_new_strokes_and_curves_do_not() {
        // 'v' is two straight strokes meeting at the bottom; 'o' one smooth closed curve.
        assert_eq!(layout_of("v").shape.strokes.len(), 2);
        let o = layout_of("o").shape;
        assert_eq!(o.strokes.len(), 1);
        assert_eq!(o.strokes[0].first(), o.strokes[0].last());
        let square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].map(|(x, z)| Point3::new(x, 0.0, z));
        assert_eq!(split_at_corners(&square).len(), 3);
    }

    #[test]
    fn unknown_characters_are_named() {
        let l = TextLayout { height_m: 0.6, capital_width_m: 0.4, spacing_m: 0.0 };
        let e = layout("Aéb", Font::futural(), &l).unwrap_err();
        assert_eq!(e, PlanError::UnknownGlyph { ch: 'é', font: "futural".into() });
        let msg = e.to_string();
        assert!(msg.contains("'é'") && msg.contains("U+00E9"), "{msg}");
        assert!(matches!(layout("   ", Font::futural(), &l), Err(PlanError::NoStrokes { .. })));
        assert_eq!(layout("", Font::futural(), &l), Err(PlanError::EmptyText));
        let bad = TextLayout { height_m: 0.0, ..l };
        assert!(matches!(
            layout("a", Font::futural(), &bad),
            Err(PlanError::InvalidSetting { field: "height", .. })
        ));
    }

    #[test]
    fn font_files_are_checked() {
        let e = Font::parse_jhf("12345  9MWRFRT RRYQZR", "bad").unwrap_err().to_string();
        assert!(e.contains("bad") && e.contains("line 1") && e.contains("9 coordinate pairs"), "{e}");
        assert!(Font::parse_jhf("", "empty").unwrap_err().to_string().contains("no glyph records"));
        // A record continued on the next line (the original JHF files wrap long glyphs).
        let wrapped = Font::parse_jhf("12345  3JZ\nRFRT\n", "w").unwrap();
        assert_eq!(wrapped.glyph(' ').unwrap().strokes, vec![vec![(0, -12), (0, 2)]]);
    }
}
