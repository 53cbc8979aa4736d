//! Interpolating parametric B-splines, as the original planner builds them with scipy's
//! `splprep(points, s=0, k=min(3, m−1))`.
//!
//! Written by hand because no maintained Rust crate offers FITPACK's interpolating parametric
//! spline (its knot placement in particular), and the reference profile must reproduce it.
//!
//! - Parameters: cumulative chord length normalised to [0, 1] (splprep's default `u`).
//! - Knots (FITPACK `fpcurf` with s = 0): `k+1` copies of 0 and of 1; for odd `k` the interior
//!   knots are the data parameters `u[(k+1)/2 ..= m−1−(k+1)/2]` (for k = 3: `u[2] ..= u[m−3]`, the
//!   not-a-knot condition). With k = min(3, m−1), an even degree (k = 2) only occurs for m = 3, which
//!   has no interior knots, so FITPACK's even-degree rule is never needed.
//! - Coefficients: the collocation system `Σ_j N_j(u_i) c_j = x_i`, solved by LU.
//!
//! Derivations and the arc-length machinery are in `docs/notes/mopl.md`.

use nalgebra::{DMatrix, DVector, Point3, Vector3};

/// A clamped B-spline curve in 3-D.
#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    degree: usize,
    knots: Vec<f64>,
    coeffs: Vec<Vector3<f64>>,
}

impl BSpline {
    /// The interpolating spline through `points` (at least 2, consecutive ones distinct), with
    /// degree min(3, m−1) and chord-length parameters. Returns `None` if the system is singular.
    pub fn interpolate(points: &[Point3<f64>]) -> Option<Self> {
        let m = points.len();
        if m < 2 {
            return None;
        }
        let k = 3.min(m - 1);
        let u = chord_parameters(points);
        let mut knots = vec![0.0; k + 1];
        // FITPACK: interior knots t(k+2 ..) = u(j), j from k/2 + 2 (1-based), m − k − 1 of them.
        let first = k / 2 + 1; // 0-based index of the first data parameter used as a knot
        for i in 0..(m - k - 1) {
            knots.push(u[first + i]);
        }
        knots.extend(std::iter::repeat_n(1.0, k + 1));
        // Row i of the collocation matrix: the k+1 basis functions non-zero at u[i], from column
        // span − k.
        let mut rows = Vec::with_capacity(m);
        for &ui in &u {
            let span = find_span(&knots, k, m, ui);
            let mut basis = [0.0; 4];
            basis_functions(&knots, k, span, ui, &mut basis[..=k]);
            rows.push((span - k, basis));
        }
        let coeffs = if m <= DENSE_UP_TO {
            solve_dense(&rows, k, points)?
        } else {
            solve_banded(&rows, k, points).or_else(|| solve_dense(&rows, k, points))?
        };
        if coeffs.iter().any(|c| !c.iter().all(|v| v.is_finite())) {
            return None;
        }
        Some(Self { degree: k, knots, coeffs })
    }

    /// The spline's degree.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// The knot vector.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// C(u), u ∈ [0, 1] (clamped outside).
    pub fn point(&self, u: f64) -> Point3<f64> {
        Point3::from(de_boor(&self.knots, self.degree, &self.coeffs, u.clamp(0.0, 1.0)))
    }

    /// The derivative spline C′ (degree k−1), as a spline of vectors.
    pub fn derivative(&self) -> Self {
        let k = self.degree;
        let n = self.coeffs.len();
        let mut coeffs = Vec::with_capacity(n - 1);
        for j in 0..n - 1 {
            let dt = self.knots[j + k + 1] - self.knots[j + 1];
            let d = if dt > 0.0 {
                (self.coeffs[j + 1] - self.coeffs[j]) * (k as f64 / dt)
            } else {
                Vector3::zeros()
            };
            coeffs.push(d);
        }
        Self { degree: k - 1, knots: self.knots[1..self.knots.len() - 1].to_vec(), coeffs }
    }

    /// Evaluates a spline of vectors (such as [`BSpline::derivative`]) at u.
    pub fn vector(&self, u: f64) -> Vector3<f64> {
        de_boor(&self.knots, self.degree, &self.coeffs, u.clamp(0.0, 1.0))
    }

    /// The distinct knot values (span boundaries), from 0 to 1.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = Vec::new();
        for &t in &self.knots {
            if b.last().is_none_or(|&l| t > l) {
                b.push(t);
            }
        }
        b
    }
}

/// Up to this many points the collocation system is solved by dense LU, as it always was (the
/// letters' strokes have at most 11, so their splines stay bit-for-bit what they were); beyond it,
/// a drawing's curve of hundreds of points, by banded elimination: O(m) instead of O(m³), 2,000
/// points in well under a millisecond instead of seconds.
const DENSE_UP_TO: usize = 64;

/// Solves the collocation system (`rows`: each row's first column and its k+1 entries) for the
/// coefficients through `points`, by LU with partial pivoting of the dense matrix.
fn solve_dense(rows: &[(usize, [f64; 4])], k: usize, points: &[Point3<f64>]) -> Option<Vec<Vector3<f64>>> {
    let m = rows.len();
    let mut a = DMatrix::<f64>::zeros(m, m);
    for (i, (first, basis)) in rows.iter().enumerate() {
        for (r, b) in basis.iter().take(k + 1).enumerate() {
            a[(i, first + r)] = *b;
        }
    }
    let lu = a.lu();
    let mut coeffs = vec![Vector3::zeros(); m];
    for axis in 0..3 {
        let rhs = DVector::from_iterator(m, points.iter().map(|p| p[axis]));
        let sol = lu.solve(&rhs)?;
        for (c, v) in coeffs.iter_mut().zip(sol.iter()) {
            c[axis] = *v;
        }
    }
    Some(coeffs)
}

/// The same system solved in its band (row i's entries lie in columns first[i] ..= first[i] + k,
/// with first[i] non-decreasing) by Gaussian elimination without pivoting, which is stable for a
/// B-spline collocation matrix: it is totally positive (de Boor, *A Practical Guide to Splines*,
/// XIII; his BANFAC does the same). `None` if a pivot is not positive (then the dense LU decides).
fn solve_banded(rows: &[(usize, [f64; 4])], k: usize, points: &[Point3<f64>]) -> Option<Vec<Vector3<f64>>> {
    let m = rows.len();
    // Bandwidths below and above the diagonal; band[i][c + below − i] holds column c of row i.
    let below = rows.iter().enumerate().map(|(i, (first, _))| i.saturating_sub(*first)).max().unwrap_or(0);
    let above =
        rows.iter().enumerate().map(|(i, (first, _))| (first + k).saturating_sub(i)).max().unwrap_or(0);
    let width = below + above + 1;
    let mut band = vec![0.0; m * width];
    for (i, (first, basis)) in rows.iter().enumerate() {
        for (r, b) in basis.iter().take(k + 1).enumerate() {
            band[i * width + first + r + below - i] = *b;
        }
    }
    let mut x: Vec<Vector3<f64>> = points.iter().map(|p| p.coords).collect();
    for p in 0..m {
        let pivot = band[p * width + below];
        if !(pivot > 0.0 && pivot.is_finite()) {
            return None;
        }
        for r in p + 1..m.min(p + below + 1) {
            let factor = band[r * width + p + below - r] / pivot;
            if factor == 0.0 {
                continue;
            }
            for c in p..m.min(p + above + 1) {
                band[r * width + c + below - r] -= factor * band[p * width + c + below - p];
            }
            let xp = x[p];
            x[r] -= xp * factor;
        }
    }
    for i in (0..m).rev() {
        let mut v = x[i];
        for c in i + 1..m.min(i + above + 1) {
            v -= x[c] * band[i * width + c + below - i];
        }
        x[i] = v / band[i * width + below];
    }
    Some(x)
}

/// Cumulative chord length normalised to [0, 1].
pub fn chord_parameters(points: &[Point3<f64>]) -> Vec<f64> {
    let mut u = Vec::with_capacity(points.len());
    let mut acc = 0.0;
    u.push(0.0);
    for w in points.windows(2) {
        acc += (w[1] - w[0]).norm();
        u.push(acc);
    }
    let total = acc;
    for v in &mut u {
        *v /= total;
    }
    u
}

/// The knot span index `l` with `t[l] ≤ u < t[l+1]` (the last non-empty span for u = 1).
fn find_span(knots: &[f64], k: usize, n_coeffs: usize, u: f64) -> usize {
    if u >= knots[n_coeffs] {
        return n_coeffs - 1;
    }
    // Binary search over [k, n_coeffs − 1].
    let (mut lo, mut hi) = (k, n_coeffs);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if u < knots[mid] {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// The k+1 non-zero basis functions N_{span−k..=span, k}(u) (The NURBS Book, A2.2).
fn basis_functions(knots: &[f64], k: usize, span: usize, u: f64, out: &mut [f64]) {
    let mut left = [0.0; 4];
    let mut right = [0.0; 4];
    out[0] = 1.0;
    for j in 1..=k {
        left[j] = u - knots[span + 1 - j];
        right[j] = knots[span + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            let temp = out[r] / (right[r + 1] + left[j - r]);
            out[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        out[j] = saved;
    }
}

/// De Boor's algorithm. The degrees the planner evaluates (a cubic stroke and its first and
/// second derivatives, a quadratic one, a line) go through [`de_boor_of_degree`], the same
/// arithmetic in the same order with the loops unrolled: the planner's hottest function (the exact
/// profile's arc-length inversion evaluates C′ about forty times a setpoint).
fn de_boor(knots: &[f64], k: usize, coeffs: &[Vector3<f64>], u: f64) -> Vector3<f64> {
    let n = coeffs.len();
    let span = find_span(knots, k, n, u);
    match k {
        0 => coeffs[span],
        1 => de_boor_of_degree::<1>(knots, coeffs, span, u),
        2 => de_boor_of_degree::<2>(knots, coeffs, span, u),
        3 => de_boor_of_degree::<3>(knots, coeffs, span, u),
        _ => de_boor_loop(knots, k, coeffs, span, u),
    }
}

/// De Boor's algorithm for any degree, as loops over it.
fn de_boor_loop(knots: &[f64], k: usize, coeffs: &[Vector3<f64>], span: usize, u: f64) -> Vector3<f64> {
    let mut d = [Vector3::zeros(); 4];
    for (j, dj) in d.iter_mut().enumerate().take(k + 1) {
        *dj = coeffs[span - k + j];
    }
    for r in 1..=k {
        for j in (r..=k).rev() {
            let i = span - k + j;
            let denom = knots[i + k + 1 - r] - knots[i];
            let alpha = if denom > 0.0 { (u - knots[i]) / denom } else { 0.0 };
            d[j] = d[j - 1] * (1.0 - alpha) + d[j] * alpha;
        }
    }
    d[k]
}

/// [`de_boor`] for degree `K` ≤ 3 at `u` in knot span `span`: bit for bit [`de_boor_loop`]'s
/// result (each blend is `d[j−1]·(1−α) + d[j]·α`, the same operations in the same order).
#[inline]
fn de_boor_of_degree<const K: usize>(
    knots: &[f64],
    coeffs: &[Vector3<f64>],
    span: usize,
    u: f64,
) -> Vector3<f64> {
    // The knots t[span−K+1 ..= span+K] are all the blends read: one bounds check for all of them.
    let t = &knots[span + 1 - K..=span + K];
    let mut d = [Vector3::zeros(); 4];
    d[..=K].copy_from_slice(&coeffs[span - K..=span]);
    for r in 1..=K {
        for j in (r..=K).rev() {
            // Knot i = span − K + j is t[j − 1]; knot i + K + 1 − r is t[j + K − r].
            let denom = t[j + K - r] - t[j - 1];
            let alpha = if denom > 0.0 { (u - t[j - 1]) / denom } else { 0.0 };
            d[j] = d[j - 1] * (1.0 - alpha) + d[j] * alpha;
        }
    }
    d[K]
}

/// ∫ₐᵇ f by adaptive Simpson quadrature with absolute tolerance `tol`.
pub fn adaptive_simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    /// One interval with its end and middle values and its Simpson estimate.
    struct Piece {
        a: f64,
        b: f64,
        fa: f64,
        fm: f64,
        fb: f64,
        whole: f64,
    }
    fn step(f: &dyn Fn(f64) -> f64, p: Piece, tol: f64, depth: u32) -> f64 {
        let m = 0.5 * (p.a + p.b);
        let (lm, rm) = (0.5 * (p.a + m), 0.5 * (m + p.b));
        let (flm, frm) = (f(lm), f(rm));
        let left = (m - p.a) / 6.0 * (p.fa + 4.0 * flm + p.fm);
        let right = (p.b - m) / 6.0 * (p.fm + 4.0 * frm + p.fb);
        let delta = left + right - p.whole;
        if depth == 0 || delta.abs() <= 15.0 * tol {
            left + right + delta / 15.0
        } else {
            step(f, Piece { a: p.a, b: m, fa: p.fa, fm: flm, fb: p.fm, whole: left }, tol / 2.0, depth - 1)
                + step(
                    f,
                    Piece { a: m, b: p.b, fa: p.fm, fm: frm, fb: p.fb, whole: right },
                    tol / 2.0,
                    depth - 1,
                )
        }
    }
    let (fa, fb, fm) = (f(a), f(b), f(0.5 * (a + b)));
    let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    step(f, Piece { a, b, fa, fm, fb, whole }, tol, 40)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn pts(v: &[[f64; 3]]) -> Vec<Point3<f64>> {
        v.iter().map(|p| Point3::from(*p)).collect()
    }

    #[test]
    fn interpolates_its_points() {
        for n in 3..9 {
            let p: Vec<Point3<f64>> = (0..n)
                .map(|i| Point3::new((i as f64 * 0.7).sin(), i as f64 * 0.3, (i as f64).cos() * 0.2))
                .collect();
            let s = BSpline::interpolate(&p).unwrap();
            let u = chord_parameters(&p);
            for (pi, ui) in p.iter().zip(&u) {
                assert_relative_eq!(s.point(*ui), *pi, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn knots_follow_fitpack_for_cubic() {
        let p = pts(&[[0., 0., 0.], [1., 0., 0.], [2., 1., 0.], [3., 1., 0.], [4., 0., 0.], [5., 0., 0.]]);
        let s = BSpline::interpolate(&p).unwrap();
        let u = chord_parameters(&p);
        assert_eq!(s.knots(), &[0., 0., 0., 0., u[2], u[3], 1., 1., 1., 1.]);
        let q = BSpline::interpolate(&p[..3]).unwrap();
        assert_eq!(q.degree(), 2);
        assert_eq!(q.knots(), &[0., 0., 0., 1., 1., 1.]);
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let p = pts(&[[0., 0., 0.], [0.3, 0.1, 0.], [0.5, 0.6, 0.], [0.2, 1.0, 0.], [0.0, 0.8, 0.]]);
        let s = BSpline::interpolate(&p).unwrap();
        let d = s.derivative();
        for &u in &[0.1, 0.37, 0.5, 0.81] {
            let h = 1e-6;
            let fd = (s.point(u + h) - s.point(u - h)) / (2.0 * h);
            assert_relative_eq!(d.vector(u), fd, epsilon = 1e-6);
        }
    }

    #[test]
    fn the_banded_solve_agrees_with_the_dense_one() {
        // A wiggly curve of 300 points, irregularly spaced: both solvers give the same spline.
        let p: Vec<Point3<f64>> = (0..300)
            .map(|i| {
                let t = i as f64 * 0.05 + 0.02 * (i as f64 * 1.7).sin();
                Point3::new(t.cos() * (1.0 + 0.3 * t), 0.1 * t, (2.0 * t).sin())
            })
            .collect();
        let s = BSpline::interpolate(&p).unwrap();
        let u = chord_parameters(&p);
        let k = s.degree();
        let rows: Vec<(usize, [f64; 4])> = u
            .iter()
            .map(|&ui| {
                let span = find_span(s.knots(), k, p.len(), ui);
                let mut basis = [0.0; 4];
                basis_functions(s.knots(), k, span, ui, &mut basis[..=k]);
                (span - k, basis)
            })
            .collect();
        let banded = solve_banded(&rows, k, &p).unwrap();
        let dense = solve_dense(&rows, k, &p).unwrap();
        for (b, d) in banded.iter().zip(&dense) {
            assert_relative_eq!(b, d, epsilon = 1e-10);
        }
        for (pi, ui) in p.iter().zip(&u) {
            assert_relative_eq!(s.point(*ui), *pi, epsilon = 1e-10);
        }
    }

    #[test]
    fn the_unrolled_de_boor_is_the_loop_bit_for_bit() {
        // Curves of degree 1–3 and their derivatives (degrees 0–2), at many parameters including
        // every knot and both ends.
        for n in 2..12 {
            let p: Vec<Point3<f64>> = (0..n)
                .map(|i| {
                    Point3::new((i as f64 * 0.9).sin() * 0.3, 0.01 * i as f64, (i as f64 * 0.4).cos() * 0.2)
                })
                .collect();
            let s = BSpline::interpolate(&p).unwrap();
            let d1 = s.derivative();
            let splines = if d1.degree() >= 1 { vec![d1.derivative(), d1, s] } else { vec![d1, s] };
            for sp in &splines {
                let us = (0..=200).map(|i| i as f64 / 200.0).chain(sp.knots().iter().copied());
                for u in us {
                    let span = find_span(&sp.knots, sp.degree, sp.coeffs.len(), u);
                    let looped = de_boor_loop(&sp.knots, sp.degree, &sp.coeffs, span, u);
                    let unrolled = de_boor(&sp.knots, sp.degree, &sp.coeffs, u);
                    for a in 0..3 {
                        assert_eq!(looped[a].to_bits(), unrolled[a].to_bits(), "degree {} u {u}", sp.degree);
                    }
                }
            }
        }
    }

    #[test]
    fn simpson_integrates_smooth_functions() {
        let v = adaptive_simpson(&|x: f64| x.sin(), 0.0, std::f64::consts::PI, 1e-12);
        assert_relative_eq!(v, 2.0, epsilon = 1e-11);
    }
}
