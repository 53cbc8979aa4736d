//! A glyph's features: what the classifier looks at.
//!
//! Three parts, each normalised on its own so no part dominates by scale:
//! - **stroke directions**: gradient orientation histograms (8 unsigned directions, votes split
//!   between the two nearest) over 7 × 7 overlapping cells of 8 × 8 pixels (stride 4), the whole
//!   L1-normalised and square-rooted (Hellinger), so a stroke's direction and place count, not its
//!   width or brightness;
//! - **coarse ink**: the glyph averaged to 8 × 8, L2-normalised, halved;
//! - **shape of the box**: ln(width ÷ height) of the ink's box and its square (I and W differ here).

use crate::glyph::{Glyph, GLYPH_PX};

/// Directions per cell.
const BINS: usize = 8;
/// Cell side, pixels.
const CELL: usize = 8;
/// Cell stride, pixels.
const STRIDE: usize = 4;
/// Cells per axis.
const CELLS: usize = (GLYPH_PX - CELL) / STRIDE + 1;
/// Coarse ink grid per axis.
const COARSE: usize = 8;

/// Length of a feature vector.
pub const FEATURE_DIM: usize = CELLS * CELLS * BINS + COARSE * COARSE + 2;

/// The feature vector of a glyph ([`FEATURE_DIM`] values).
pub fn features(glyph: &Glyph) -> Vec<f32> {
    let g = &glyph.pixels;
    let n = GLYPH_PX;
    let at = |x: isize, y: isize| -> f32 {
        if x < 0 || y < 0 || x >= n as isize || y >= n as isize {
            0.0
        } else {
            g[y as usize * n + x as usize]
        }
    };
    // Per pixel: gradient magnitude and its two direction bins with weights.
    let mut votes = vec![(0usize, 0.0f32, 0usize, 0.0f32); n * n];
    for y in 0..n {
        for x in 0..n {
            let (xi, yi) = (x as isize, y as isize);
            let gx = at(xi + 1, yi) - at(xi - 1, yi);
            let gy = at(xi, yi + 1) - at(xi, yi - 1);
            let mag = (gx * gx + gy * gy).sqrt();
            if mag <= 0.0 {
                continue;
            }
            let mut theta = gy.atan2(gx);
            if theta < 0.0 {
                theta += std::f32::consts::PI;
            }
            let pos = theta / std::f32::consts::PI * BINS as f32 - 0.5;
            let lo = pos.floor();
            let frac = pos - lo;
            let b0 = (lo as isize).rem_euclid(BINS as isize) as usize;
            let b1 = (b0 + 1) % BINS;
            votes[y * n + x] = (b0, mag * (1.0 - frac), b1, mag * frac);
        }
    }
    let mut out = Vec::with_capacity(FEATURE_DIM);
    for cy in 0..CELLS {
        for cx in 0..CELLS {
            let mut hist = [0.0f32; BINS];
            for y in cy * STRIDE..cy * STRIDE + CELL {
                for x in cx * STRIDE..cx * STRIDE + CELL {
                    let (b0, w0, b1, w1) = votes[y * n + x];
                    hist[b0] += w0;
                    hist[b1] += w1;
                }
            }
            out.extend_from_slice(&hist);
        }
    }
    let l1: f32 = out.iter().sum::<f32>().max(1e-6);
    for v in &mut out {
        *v = (*v / l1).sqrt();
    }
    let step = n / COARSE;
    let mut coarse = Vec::with_capacity(COARSE * COARSE);
    for cy in 0..COARSE {
        for cx in 0..COARSE {
            let mut s = 0.0;
            for y in cy * step..(cy + 1) * step {
                for x in cx * step..(cx + 1) * step {
                    s += g[y * n + x];
                }
            }
            coarse.push(s);
        }
    }
    let l2 = coarse.iter().map(|v| v * v).sum::<f32>().sqrt().max(1e-6);
    out.extend(coarse.iter().map(|v| 0.5 * v / l2));
    let la = glyph.aspect.max(1e-3).ln();
    out.push(la);
    out.push(la * la);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar(vertical: bool) -> Glyph {
        let mut pixels = vec![0.0; GLYPH_PX * GLYPH_PX];
        for i in 4..28 {
            for j in 15..17 {
                let (x, y) = if vertical { (j, i) } else { (i, j) };
                pixels[y * GLYPH_PX + x] = 1.0;
            }
        }
        Glyph { pixels, aspect: if vertical { 0.1 } else { 10.0 } }
    }

    #[test]
    fn has_the_stated_length_and_is_finite() {
        let f = features(&bar(true));
        assert_eq!(f.len(), FEATURE_DIM);
        assert!(f.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn a_vertical_and_a_horizontal_stroke_differ() {
        let (a, b) = (features(&bar(true)), features(&bar(false)));
        let d: f32 = a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum();
        assert!(d > 1.0, "distance {d}");
    }

    #[test]
    fn an_empty_glyph_gives_zeros_not_nans() {
        let f = features(&Glyph { pixels: vec![0.0; GLYPH_PX * GLYPH_PX], aspect: 1.0 });
        assert!(f.iter().all(|v| *v == 0.0));
    }
}
