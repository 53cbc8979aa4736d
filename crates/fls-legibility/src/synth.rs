//! Synthetic long exposures for training and testing: a template drawn the way a flight and a
//! camera would spoil it, by a renderer of its own (not `fls-render`'s).
//!
//! Per picture, at random: 1–3 passes, each stroke bent by smooth wobbles (sums of sines along the
//! stroke, up to 4 % of the letter's height) and corners rounded (a moving average), as a flown
//! path lags and swings; a rotation within ±12°, a stretch of 0.85–1.18 in x, a size and place in a
//! picture of 160–480 pixels of any aspect; a line of 1.5–16 pixels, sometimes a glow; a blur, a
//! background level and sensor noise. `none` pictures are noise, dots, a blob or a scribble.

use rand::Rng;
use rand_distr::{Distribution, Normal};
use tiny_skia::{BlendMode, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::glyph::{self, Gray};
use crate::templates::{self, Strokes};

/// How strongly pictures are spoilt (1 = the training range; 0 = clean, upright, thin, unblurred).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spoil {
    /// Scales wobble, corner rounding, rotation, stretch, blur and noise.
    pub amount: f64,
}

/// Draws `strokes` as a spoilt long exposure.
pub fn render<R: Rng>(strokes: &Strokes, spoil: Spoil, rng: &mut R) -> Gray {
    let a = spoil.amount;
    let (w, h) = (rng.gen_range(160..=480) as f64, rng.gen_range(160..=480) as f64);
    let passes = if a > 0.0 { rng.gen_range(1..=3) } else { 1 };
    let angle = (rng.gen_range(-12.0..12.0) * a).to_radians();
    let stretch = 1.0 + rng.gen_range(-0.15..0.18) * a;
    let drawn: Vec<Vec<Vec<[f64; 2]>>> =
        (0..passes).map(|_| strokes.iter().map(|s| wobble(s, a, rng)).collect()).collect();
    // Place: the letter's box, rotated and stretched, fits a random share of the picture.
    let (cs, sn) = (angle.cos(), angle.sin());
    let tf = |p: &[f64; 2]| -> [f64; 2] {
        let (x, z) = (p[0] * stretch, p[1] - 0.3);
        [cs * x - sn * z, sn * x + cs * z]
    };
    let pts: Vec<[f64; 2]> = drawn.iter().flatten().flatten().map(tf).collect();
    let (mut x0, mut x1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in &pts {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        z0 = z0.min(p[1]);
        z1 = z1.max(p[1]);
    }
    let fill = rng.gen_range(0.45..0.85);
    let scale = fill * (w / (x1 - x0).max(0.05)).min(h / (z1 - z0).max(0.05));
    let (free_x, free_y) = (w - scale * (x1 - x0), h - scale * (z1 - z0));
    let (ox, oy) = (rng.gen_range(0.2..0.8) * free_x, rng.gen_range(0.2..0.8) * free_y);
    let to_px = |p: [f64; 2]| ((ox + (p[0] - x0) * scale) as f32, (oy + (z1 - p[1]) * scale) as f32);
    let Some(mut pixmap) = Pixmap::new(w as u32, h as u32) else { return Gray::new(w as usize, h as usize) };
    let width = if a > 0.0 { rng.gen_range(1.5..16.0) } else { 3.0 };
    let glow = a > 0.0 && rng.gen_bool(0.4);
    for pass in &drawn {
        let brightness = if a > 0.0 { rng.gen_range(0.55..1.0) } else { 1.0 };
        let mut pb = PathBuilder::new();
        for s in pass {
            let mut it = s.iter().map(|p| to_px(tf(p)));
            if let Some((x, y)) = it.next() {
                pb.move_to(x, y);
                let mut any = false;
                for (x, y) in it {
                    pb.line_to(x, y);
                    any = true;
                }
                if !any {
                    pb.line_to(x + 0.5, y);
                }
            }
        }
        let Some(path) = pb.finish() else { continue };
        let mut layers = vec![(width, brightness)];
        if glow {
            layers.push((width * rng.gen_range(2.0..4.0), brightness * rng.gen_range(0.1..0.3)));
        }
        for (lw, b) in layers {
            let mut paint = Paint::default();
            paint.set_color_rgba8(255, 255, 255, (b * 255.0) as u8);
            paint.blend_mode = BlendMode::Plus;
            paint.anti_alias = true;
            let stroke = Stroke {
                width: lw as f32,
                line_cap: LineCap::Round,
                line_join: LineJoin::Round,
                ..Stroke::default()
            };
            pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
        }
    }
    let mut gray = Gray {
        width: w as usize,
        height: h as usize,
        data: pixmap.pixels().iter().map(|p| f32::from(p.red()) / 255.0).collect(),
    };
    finish(&mut gray, a, rng);
    gray
}

/// Blur, background and noise.
fn finish<R: Rng>(gray: &mut Gray, a: f64, rng: &mut R) {
    if a <= 0.0 {
        return;
    }
    let radius = rng.gen_range(0..=(3.0 * a).round() as usize);
    gray.box_blur(radius, 2);
    let background = rng.gen_range(0.0..0.12) * a as f32;
    let sigma = rng.gen_range(0.0..0.04) * a as f32;
    let noise = Normal::new(0.0f32, sigma.max(1e-6)).unwrap_or_else(|_| unreachable!());
    for v in &mut gray.data {
        *v = (*v + background + noise.sample(rng)).clamp(0.0, 1.0);
    }
}

/// A stroke resampled every ~1 cm, bent by smooth wobbles and with its corners rounded.
fn wobble<R: Rng>(stroke: &[[f64; 2]], a: f64, rng: &mut R) -> Vec<[f64; 2]> {
    let dense = resample(stroke, 0.01);
    if a <= 0.0 || dense.len() < 2 {
        return dense;
    }
    let mut out = dense.clone();
    // Corner rounding: a moving average over up to ±3 cm.
    let half = rng.gen_range(0..=(3.0 * a).round() as usize);
    if half > 0 {
        for (i, o) in out.iter_mut().enumerate() {
            let (lo, hi) = (i.saturating_sub(half), (i + half).min(dense.len() - 1));
            let n = (hi - lo + 1) as f64;
            let s = dense[lo..=hi].iter().fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
            *o = [s[0] / n, s[1] / n];
        }
    }
    let amp = rng.gen_range(0.0..0.024) * a;
    let waves: Vec<(f64, f64, f64, f64)> = (0..3)
        .map(|_| {
            (
                rng.gen_range(0.1..0.6),
                rng.gen_range(0.0..std::f64::consts::TAU),
                rng.gen_range(0.0..std::f64::consts::TAU),
                rng.gen_range(0.3..1.0),
            )
        })
        .collect();
    let shift = [rng.gen_range(-0.006..0.006) * a, rng.gen_range(-0.006..0.006) * a];
    for (i, p) in out.iter_mut().enumerate() {
        let s = i as f64 * 0.01;
        let (mut dx, mut dz) = (0.0, 0.0);
        for &(lambda, px, pz, k) in &waves {
            let phase = std::f64::consts::TAU * s / lambda;
            dx += k * amp * (phase + px).sin();
            dz += k * amp * (phase + pz).sin();
        }
        p[0] += dx + shift[0];
        p[1] += dz + shift[1];
    }
    out
}

/// Points every `step` along a polyline (its corners kept).
fn resample(stroke: &[[f64; 2]], step: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for pair in stroke.windows(2) {
        let (p, q) = (pair[0], pair[1]);
        let len = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
        let n = (len / step).ceil().max(1.0) as usize;
        for i in 0..n {
            let t = i as f64 / n as f64;
            out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
    }
    if let Some(last) = stroke.last() {
        out.push(*last);
    }
    out
}

/// A picture with no character: noise alone, a few dots, a blob, or a scribble.
pub fn render_none<R: Rng>(rng: &mut R) -> Gray {
    let kind = rng.gen_range(0..4);
    let strokes: Strokes = match kind {
        0 => Vec::new(),
        1 => (0..rng.gen_range(1..6))
            .map(|_| {
                let p = [rng.gen_range(-0.2..0.2), rng.gen_range(0.0..0.6)];
                vec![p, [p[0] + 0.004, p[1]]]
            })
            .collect(),
        2 => {
            let (cx, cz, r) = (rng.gen_range(-0.1..0.1), rng.gen_range(0.2..0.4), rng.gen_range(0.02..0.08));
            (0..8).map(|k| vec![[cx, cz], [cx + r * (k as f64).cos(), cz + r * (k as f64).sin()]]).collect()
        }
        _ => vec![(0..rng.gen_range(8..20))
            .map(|_| [rng.gen_range(-0.2..0.2), rng.gen_range(0.0..0.6)])
            .collect()],
    };
    if strokes.is_empty() {
        let mut g = Gray::new(rng.gen_range(160..=480), rng.gen_range(160..=480));
        finish(&mut g, 1.0, rng);
        return g;
    }
    render(&strokes, Spoil { amount: 1.0 }, rng)
}

/// Labelled feature vectors for training: for each class of [`templates::alphabet`],
/// `per_class` pictures of its templates (chosen at random among the forms read as it) spoilt by an amount drawn from `range`
/// (every `clean_every`-th one clean, when given), then as many `none` pictures (class index =
/// the alphabet's length). Pictures in which no light is found are left out. Deterministic for a
/// given `seed`.
pub fn training_set(
    per_class: usize,
    seed: u64,
    range: std::ops::Range<f64>,
    clean_every: Option<usize>,
) -> Vec<(Vec<f32>, usize)> {
    use rand::SeedableRng;
    let alphabet = templates::alphabet();
    let all = templates::all();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut push = |g: &Gray, class: usize| {
        if let Ok(gl) = glyph::extract(g) {
            out.push((crate::features::features(&gl), class));
        }
    };
    for (class, c) in alphabet.iter().enumerate() {
        // A class's forms: every template read as it (C: the paper's C and futural's c).
        let forms: Vec<_> = all.iter().filter(|t| t.class() == Some(*c)).collect();
        for made in 0..per_class {
            let t = forms[rng.gen_range(0..forms.len())];
            let clean = clean_every.is_some_and(|k| made % k.max(1) == 0);
            let amount = if clean { 0.0 } else { rng.gen_range(range.clone()) };
            push(&render(&t.strokes, Spoil { amount }, &mut rng), class);
        }
    }
    for _ in 0..per_class {
        push(&render_none(&mut rng), alphabet.len());
    }
    out
}
