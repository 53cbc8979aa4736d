//! The shapes the recogniser learns: each character as strokes in the letter frame (x right,
//! z up, metres; the 0.4 × 0.6 m box of the planner's default letters).
//!
//! - letters A–Z: the planner's built-in strokes, both as the planner smooths them (its lit
//!   segments) and as straight lines between their control points (a second hand);
//! - digits 0–9: written here, in the same box, in the forms most people write them (0 narrower than
//!   O, 1 with a flag, an open 4, …) — with one or two variants each.

use fls_mopl::{letters, plan_shape, PlannerSettings};

/// Strokes of one character: polylines of (x, z) points.
pub type Strokes = Vec<Vec<[f64; 2]>>;

/// One training shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    /// The character (`'A'`…`'Z'`, `'0'`…`'9'`).
    pub label: char,
    /// Its strokes.
    pub strokes: Strokes,
}

/// The characters the recogniser tells apart, in class order; the class after them is `none`.
pub fn alphabet() -> Vec<char> {
    ('A'..='Z').chain('0'..='9').collect()
}

/// The class names of a model trained on [`alphabet`]: its characters, then `"none"`.
pub fn class_names() -> Vec<String> {
    alphabet().iter().map(|c| c.to_string()).chain(std::iter::once("none".to_string())).collect()
}

/// Every template: the built-in letters (two hands each) and the digits.
pub fn all() -> Vec<Template> {
    let mut out = letter_templates();
    out.extend(digit_templates());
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
        out.push(Template { label: c, strokes: smooth });
        out.push(Template { label: c, strokes: straight });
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
    let t = |label: char, strokes: Strokes| Template { label, strokes };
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
        for c in alphabet() {
            assert!(all.iter().any(|t| t.label == c), "no template for {c}");
        }
        for t in &all {
            for p in t.strokes.iter().flatten() {
                assert!(p[0].abs() <= 0.3 && (-0.1..=0.7).contains(&p[1]), "{} at {p:?}", t.label);
            }
        }
    }
}
