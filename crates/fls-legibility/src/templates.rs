//! The shapes the recogniser learns: each character as strokes in the letter frame (x right,
//! z up, metres; the 0.4 × 0.6 m box of the planner's default letters, baseline at z = 0).
//!
//! - capitals A–Z: the planner's built-in strokes, both as the planner smooths them (its lit
//!   segments) and as straight lines between their control points (a second hand);
//! - digits 0–9: written here, in the same box, in the forms most people write them (0 narrower than
//!   O, 1 with a flag, an open 4, …) — with one or two variants each — and futural's digits (as
//!   `fls plan --text` draws them), in two hands like the capitals;
//! - lower case a–z: futural's glyphs (Hershey Simplex Roman, `fls_mopl::text`), laid out at the
//!   capitals' height (x-height 14 of 21 font units, descenders below the baseline), two hands.
//!
//! **Classes are shapes, not characters.** A lower-case letter whose shape is its capital's
//! ([`SAME_SHAPE`]: c o s v w x z) is no class of its own: a picture of one glyph carries no size
//! to tell `c` from `C`, so both are taught as the class `C` ([`class_of`]). Reading a row of
//! glyphs, their sizes against the row's baseline and capital height tell the case apart
//! ([`crate::word`]). Every other lower-case letter is a class of its own (`l`, a plain bar, is
//! not the paper's `I`, which has serifs). Likewise futural's 0 has the paper's O's shape and is
//! taught as `O` ([`Template::class`]); in a row, a loop among digits reads as 0.

use fls_mopl::text::{self, Font, TextLayout};
use fls_mopl::{letters, plan_shape, PlannerSettings};

/// Strokes of one character: polylines of (x, z) points.
pub type Strokes = Vec<Vec<[f64; 2]>>;

/// Lower-case letters drawn as their capital's shape (read as the capital's class).
pub const SAME_SHAPE: &str = "cosvwxz";

/// Where a template's strokes come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The paper's capitals (the planner's built-in letters).
    Paper,
    /// Digits written for this crate.
    Hand,
    /// The futural font (`fls_mopl::text`).
    Font,
}

/// One training shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    /// The character (`'A'`…`'Z'`, `'a'`…`'z'`, `'0'`…`'9'`).
    pub label: char,
    /// Its strokes.
    pub strokes: Strokes,
    /// Where they come from.
    pub source: Source,
}

/// The classes the recogniser tells apart, in class order: A–Z, 0–9, then the lower-case letters
/// with shapes of their own (a b d e f g h i j k l m n p q r t u y); the class after them is `none`.
pub fn alphabet() -> Vec<char> {
    ('A'..='Z').chain('0'..='9').chain(('a'..='z').filter(|c| !SAME_SHAPE.contains(*c))).collect()
}

/// The class names of a model trained on [`alphabet`]: its characters, then `"none"`.
pub fn class_names() -> Vec<String> {
    alphabet().iter().map(|c| c.to_string()).chain(std::iter::once("none".to_string())).collect()
}

/// The class a character is read as: itself, or for c o s v w x z its capital; `None` for a
/// character the recogniser does not know.
pub fn class_of(c: char) -> Option<char> {
    if SAME_SHAPE.contains(c) {
        Some(c.to_ascii_uppercase())
    } else if c.is_ascii_alphanumeric() {
        Some(c)
    } else {
        None
    }
}

/// The weight of the digit 0 among the characters of the class `O` when nothing else tells them
/// apart: a loop alone reads as the letter, a loop among digits as 0 ([`chars_of`]).
pub const ZERO_AS_O_WEIGHT: f64 = 0.5;

/// The characters a class stands for, each with its weight before the row's evidence: the class
/// itself (1); for C O S V W X Z their lower case too (1); and for `O` also the digit 0
/// ([`ZERO_AS_O_WEIGHT`]), because futural's 0 is the paper's O — a closed loop two thirds as wide
/// as high, rounder at its ends — and is taught as the class `O` ([`Template::class`]).
pub fn chars_of(class: char) -> Vec<(char, f64)> {
    let lower = class.to_ascii_lowercase();
    let mut out = vec![(class, 1.0)];
    if class.is_ascii_uppercase() && SAME_SHAPE.contains(lower) {
        out.push((lower, 1.0));
    }
    if class == 'O' {
        out.push(('0', ZERO_AS_O_WEIGHT));
    }
    out
}

impl Template {
    /// The class this template is taught as: its character's ([`class_of`]), except futural's 0,
    /// which has the shape of the paper's O and is taught as `O` (the digits written here, narrower
    /// than O, are the class `0`).
    pub fn class(&self) -> Option<char> {
        if self.source == Source::Font && self.label == '0' {
            Some('O')
        } else {
            class_of(self.label)
        }
    }
}

/// Every template: the built-in letters (two hands each), the digits (written here and futural's)
/// and futural's lower case.
pub fn all() -> Vec<Template> {
    let mut out = letter_templates();
    out.extend(digit_templates());
    out.extend(font_templates(('0'..='9').chain('a'..='z')));
    out
}

/// The capital height templates are laid out at, m (the planner's default letter height).
pub const TEMPLATE_HEIGHT_M: f64 = 0.6;

/// A character as `fls plan --text` lays it out alone, at the default size (capital height
/// [`TEMPLATE_HEIGHT_M`], the paper's 0.4 m capital width, no extra spacing); `None` for a
/// character neither the paper nor futural has.
pub fn laid_out(c: char) -> Option<text::Text> {
    let layout = TextLayout { height_m: TEMPLATE_HEIGHT_M, capital_width_m: 0.4, spacing_m: 0.0 };
    text::layout(&c.to_string(), Font::futural(), &layout).ok()
}

/// futural's glyphs of `chars` in two hands each: as the planner smooths them (the lit segments
/// of the glyph planned alone) and as the font's polylines.
pub fn font_templates(chars: impl IntoIterator<Item = char>) -> Vec<Template> {
    let settings = PlannerSettings::default();
    let mut out = Vec::new();
    for c in chars {
        let Some(t) = laid_out(c) else { continue };
        let straight: Strokes =
            t.shape.strokes.iter().map(|s| s.iter().map(|p| [p.x, p.z]).collect()).collect();
        if let Ok(plan) = plan_shape(&t.shape, &settings) {
            let smooth: Strokes = plan
                .centred_segments()
                .into_iter()
                .filter(|(s, _)| *s == fls_core::SegmentState::Lit)
                .map(|(_, pts)| pts.iter().map(|p| [p.x, p.z]).collect())
                .collect();
            out.push(Template { label: c, strokes: smooth, source: Source::Font });
        }
        out.push(Template { label: c, strokes: straight, source: Source::Font });
    }
    out
}

/// The 26 built-in letters, smoothed as planned and as straight control polylines.
pub fn letter_templates() -> Vec<Template> {
    let settings = PlannerSettings::default();
    let mut out = Vec::new();
    for c in letters::builtin_letters() {
        let Ok(shape) = letters::builtin(c) else { continue };
        let Ok(plan) = plan_shape(&shape, &settings) else { continue };
        let smooth: Strokes = plan
            .centred_segments()
            .into_iter()
            .filter(|(s, _)| *s == fls_core::SegmentState::Lit)
            .map(|(_, pts)| pts.iter().map(|p| [p.x, p.z]).collect())
            .collect();
        let straight: Strokes =
            plan.centred_control_points().iter().map(|s| s.iter().map(|p| [p.x, p.z]).collect()).collect();
        out.push(Template { label: c, strokes: smooth, source: Source::Paper });
        out.push(Template { label: c, strokes: straight, source: Source::Paper });
    }
    out
}

/// An elliptic arc from `a0` to `a1` (degrees, counter-clockwise positive) around (cx, cz).
fn arc(cx: f64, cz: f64, rx: f64, rz: f64, a0: f64, a1: f64) -> Vec<[f64; 2]> {
    let n = ((a1 - a0).abs() / 6.0).ceil().max(2.0) as usize;
    (0..=n)
        .map(|i| {
            let a = (a0 + (a1 - a0) * i as f64 / n as f64).to_radians();
            [cx + rx * a.cos(), cz + rz * a.sin()]
        })
        .collect()
}

fn join(mut a: Vec<[f64; 2]>, b: &[[f64; 2]]) -> Vec<[f64; 2]> {
    a.extend_from_slice(b);
    a
}

/// The digits 0–9 in the letters' box (x −0.2…0.2, z 0…0.6).
pub fn digit_templates() -> Vec<Template> {
    let t = |label: char, strokes: Strokes| Template { label, strokes, source: Source::Hand };
    vec![
        t('0', vec![arc(0.0, 0.3, 0.13, 0.3, 90.0, 450.0)]),
        t('0', vec![arc(0.0, 0.3, 0.11, 0.29, 100.0, 460.0)]),
        t('1', vec![vec![[-0.1, 0.46], [0.02, 0.6], [0.02, 0.0]]]),
        t('1', vec![vec![[-0.1, 0.46], [0.02, 0.6], [0.02, 0.0]], vec![[-0.1, 0.0], [0.14, 0.0]]]),
        t('2', vec![join(arc(0.0, 0.44, 0.16, 0.16, 160.0, -20.0), &[[-0.17, 0.0], [0.18, 0.0]])]),
        t('2', vec![join(arc(0.0, 0.42, 0.17, 0.18, 150.0, -40.0), &[[-0.18, 0.0], [0.19, 0.0]])]),
        t(
            '3',
            vec![join(arc(0.0, 0.45, 0.15, 0.15, 150.0, -90.0), &arc(0.0, 0.16, 0.17, 0.16, 90.0, -150.0))],
        ),
        t(
            '3',
            vec![vec![[-0.16, 0.6], [0.16, 0.6], [-0.02, 0.34]], arc(0.0, 0.17, 0.17, 0.17, 90.0, -150.0)],
        ),
        t('4', vec![vec![[0.08, 0.0], [0.08, 0.6], [-0.18, 0.18], [0.2, 0.18]]]),
        t('4', vec![vec![[-0.08, 0.6], [-0.16, 0.2], [0.18, 0.2]], vec![[0.08, 0.42], [0.08, 0.0]]]),
        t(
            '5',
            vec![join(
                vec![[0.16, 0.6], [-0.12, 0.6], [-0.14, 0.34]],
                &arc(0.0, 0.19, 0.17, 0.19, 125.0, -140.0),
            )],
        ),
        t(
            '5',
            vec![
                vec![[0.16, 0.6], [-0.12, 0.6]],
                join(vec![[-0.12, 0.6], [-0.14, 0.34]], &arc(0.0, 0.19, 0.17, 0.19, 125.0, -140.0)),
            ],
        ),
        t('6', vec![join(arc(0.05, 0.3, 0.2, 0.3, 70.0, 180.0), &arc(0.0, 0.18, 0.16, 0.18, 180.0, 540.0))]),
        t('6', vec![join(vec![[0.1, 0.6], [-0.14, 0.22]], &arc(0.0, 0.17, 0.15, 0.17, 160.0, 520.0))]),
        t('7', vec![vec![[-0.18, 0.6], [0.18, 0.6], [-0.04, 0.0]]]),
        t('7', vec![vec![[-0.18, 0.6], [0.18, 0.6], [0.0, 0.0]], vec![[-0.08, 0.3], [0.12, 0.3]]]),
        t('8', vec![arc(0.0, 0.45, 0.13, 0.15, -90.0, 270.0), arc(0.0, 0.16, 0.16, 0.16, 90.0, 450.0)]),
        t(
            '8',
            vec![join(arc(0.0, 0.45, 0.12, 0.15, -60.0, 240.0), &arc(0.0, 0.16, 0.16, 0.16, 120.0, -240.0))],
        ),
        t('9', vec![join(arc(0.0, 0.42, 0.16, 0.18, 0.0, 360.0), &[[0.12, 0.0]])]),
        t('9', vec![join(arc(0.0, 0.42, 0.16, 0.18, 0.0, 360.0), &arc(-0.04, 0.42, 0.2, 0.42, 0.0, -100.0))]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_character_has_a_template_inside_the_box() {
        let all = all();
        for c in ('A'..='Z').chain('a'..='z').chain('0'..='9') {
            assert!(all.iter().any(|t| t.label == c), "no template for {c}");
            assert!(alphabet().contains(&class_of(c).unwrap()), "{c} has no class");
        }
        for t in &all {
            // Descenders reach 7 of 21 font units (0.2 m) below the baseline; m is 0.63 m wide.
            for p in t.strokes.iter().flatten() {
                assert!(p[0].abs() <= 0.45 && (-0.25..=0.7).contains(&p[1]), "{} at {p:?}", t.label);
            }
        }
    }

    #[test]
    fn same_shape_lower_case_is_its_capitals_class() {
        assert_eq!(class_of('c'), Some('C'));
        assert_eq!(class_of('a'), Some('a'));
        assert_eq!(class_of('l'), Some('l'));
        assert_eq!(class_of('7'), Some('7'));
        assert_eq!(class_of('?'), None);
        assert_eq!(chars_of('O'), [('O', 1.0), ('o', 1.0), ('0', ZERO_AS_O_WEIGHT)]);
        assert_eq!(chars_of('C'), [('C', 1.0), ('c', 1.0)]);
        assert_eq!(chars_of('A'), [('A', 1.0)]);
        assert_eq!(chars_of('0'), [('0', 1.0)]);
        let zeros: Vec<_> =
            all().into_iter().filter(|t| t.label == '0').map(|t| (t.source, t.class())).collect();
        assert!(zeros.contains(&(Source::Font, Some('O'))) && zeros.contains(&(Source::Hand, Some('0'))));
        // 26 capitals, 10 digits, 19 lower-case shapes of their own.
        assert_eq!(alphabet().len(), 26 + 10 + 19);
        assert_eq!(class_names().last().map(String::as_str), Some("none"));
    }

    #[test]
    fn lower_case_sits_on_the_baseline_at_two_thirds_of_the_capital_height() {
        let height = |c: char| {
            let t = all().into_iter().find(|t| t.label == c && t.source == Source::Font).unwrap();
            let zs: Vec<f64> = t.strokes.iter().flatten().map(|p| p[1]).collect();
            (
                zs.iter().copied().fold(f64::INFINITY, f64::min),
                zs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        };
        let (lo, hi) = height('x');
        assert!(lo.abs() < 0.01 && (hi - 0.4).abs() < 0.01, "x spans {lo}…{hi}");
        let (lo, _) = height('g');
        assert!((lo + 0.2).abs() < 0.02, "g reaches {lo}");
    }
}
