//! Writing paths (paper §3): lit segments for the strokes, dark segments between them, a return
//! segment that closes the loop; each segment smoothed into a curve.

use nalgebra::{Point3, Vector3};

use crate::spline::{adaptive_simpson, BSpline};
use crate::PlanError;
use fls_core::SegmentState;

/// Two points closer than this are one (the original planner's tolerance).
pub const SAME_POINT_M: f64 = 1e-6;

/// The smoothed shape of one segment.
#[derive(Debug, Clone, PartialEq)]
pub enum Curve {
    /// A straight line between two control points.
    Line {
        /// Start.
        from: Point3<f64>,
        /// End.
        to: Point3<f64>,
    },
    /// The interpolating B-spline through three or more control points.
    Spline(SplineCurve),
}

/// A spline with its derivative and an accurate arc-length table, for sampling by distance.
#[derive(Debug, Clone, PartialEq)]
pub struct SplineCurve {
    /// The curve.
    pub spline: BSpline,
    /// Its derivative.
    pub derivative: BSpline,
    /// Its second derivative (degree k−2; `None` for k < 2).
    second: Option<BSpline>,
    /// Parameter values of the arc-length table (span boundaries subdivided).
    table_u: Vec<f64>,
    /// Arc length from u = 0 to each `table_u`, m.
    table_s: Vec<f64>,
    /// Per table piece: one Gauss–Legendre rule integrates it to 1e-13 m (no cusp inside), so
    /// lengths within it need no subdivision.
    piece_smooth: Vec<bool>,
}

/// Gauss–Legendre nodes and weights on [−1, 1], 8 points (exact for polynomials of degree 15).
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// Sub-intervals per knot span of the exact arc-length table.
const PIECES_PER_SPAN: usize = 32;

impl SplineCurve {
    fn new(spline: BSpline) -> Self {
        let derivative = spline.derivative();
        let second = (derivative.degree() >= 1).then(|| derivative.derivative());
        let mut curve = Self {
            spline,
            derivative,
            second,
            table_u: Vec::new(),
            table_s: Vec::new(),
            piece_smooth: Vec::new(),
        };
        let breaks = curve.spline.breakpoints();
        let mut s = 0.0;
        curve.table_u.push(0.0);
        curve.table_s.push(0.0);
        for w in breaks.windows(2) {
            for i in 0..PIECES_PER_SPAN {
                let a = w[0] + (w[1] - w[0]) * i as f64 / PIECES_PER_SPAN as f64;
                let b = if i + 1 == PIECES_PER_SPAN {
                    w[1]
                } else {
                    w[0] + (w[1] - w[0]) * (i + 1) as f64 / PIECES_PER_SPAN as f64
                };
                let whole = curve.gauss_once(a, b);
                let m = 0.5 * (a + b);
                let halves = curve.gauss_once(a, m) + curve.gauss_once(m, b);
                let smooth = (halves - whole).abs() <= 1e-13;
                s += if smooth { halves } else { curve.gauss_length(a, b) };
                curve.piece_smooth.push(smooth);
                curve.table_u.push(b);
                curve.table_s.push(s);
            }
        }
        curve
    }

    /// |C′(u)|.
    pub fn speed(&self, u: f64) -> f64 {
        self.derivative.vector(u).norm()
    }

    /// Curvature κ(u) = |C′ × C″| / |C′|³, 1/m (infinite at a cusp, 0 for a spline of degree 1).
    pub fn curvature(&self, u: f64) -> f64 {
        let d1 = self.derivative.vector(u);
        let Some(second) = &self.second else { return 0.0 };
        let d2 = second.vector(u);
        let n = d1.norm();
        if n < 1e-12 {
            // A cusp: the direction turns in no distance.
            return f64::INFINITY;
        }
        d1.cross(&d2).norm() / (n * n * n)
    }

    fn gauss_once(&self, a: f64, b: f64) -> f64 {
        let (h, c) = (0.5 * (b - a), 0.5 * (a + b));
        GL8.iter().map(|(x, w)| w * self.speed(c + h * x)).sum::<f64>() * h
    }

    /// ∫ₐᵇ |C′| by adaptive Gauss–Legendre: a piece is split in two until both halves agree with it
    /// to 1e-14 m. The speed is smooth except where C′ vanishes (a cusp, where |C′| has a kink), and
    /// there the subdivision concentrates.
    fn gauss_length(&self, a: f64, b: f64) -> f64 {
        fn refine(c: &SplineCurve, a: f64, b: f64, whole: f64, depth: u32) -> f64 {
            let m = 0.5 * (a + b);
            let (l, r) = (c.gauss_once(a, m), c.gauss_once(m, b));
            if depth == 0 || (l + r - whole).abs() <= 1e-14 {
                l + r
            } else {
                refine(c, a, m, l, depth - 1) + refine(c, m, b, r, depth - 1)
            }
        }
        refine(self, a, b, self.gauss_once(a, b), 30)
    }

    /// Arc length, m (adaptive Gauss–Legendre per sub-span; error far below 1e-12 m).
    pub fn length(&self) -> f64 {
        self.table_s.last().copied().unwrap_or(0.0)
    }

    /// The parameter u at arc length `s` from the start (Newton's method on the exact arc length,
    /// safeguarded by bisection inside the bracketing table interval).
    pub fn u_at_length(&self, s: f64) -> f64 {
        let total = self.length();
        if s <= 0.0 {
            return 0.0;
        }
        if s >= total {
            return 1.0;
        }
        let i = self.table_s.partition_point(|&x| x <= s).saturating_sub(1).min(self.table_u.len() - 2);
        let (mut lo, mut hi) = (self.table_u[i], self.table_u[i + 1]);
        let base = self.table_s[i];
        let target = s - base;
        let seg_len = self.table_s[i + 1] - base;
        let mut u = lo + (hi - lo) * if seg_len > 0.0 { target / seg_len } else { 0.5 };
        // f(u) = length(table_u[i], u) − target, kept up to date incrementally: each Newton step is
        // short, so one Gauss–Legendre rule over it is exact to rounding unless it straddles a cusp,
        // which the bracket check below catches (then the full adaptive integral is recomputed).
        let smooth = self.piece_smooth.get(i).copied().unwrap_or(false);
        let length_in_piece = |c: &Self, to: f64| {
            if smooth {
                c.gauss_once(c.table_u[i], to)
            } else {
                c.gauss_length(c.table_u[i], to)
            }
        };
        let mut f = length_in_piece(self, u) - target;
        for _ in 0..60 {
            if f.abs() < 1e-15 {
                break;
            }
            if f > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            if hi - lo < 1e-16 {
                break;
            }
            let d = self.speed(u);
            let newton = u - f / d;
            if d > 0.0 && newton > lo && newton < hi {
                let step = self.gauss_once(u.min(newton), u.max(newton));
                f += if newton > u { step } else { -step };
                u = newton;
            } else {
                u = 0.5 * (lo + hi);
                f = length_in_piece(self, u) - target;
            }
        }
        u
    }

    /// The parameter u at arc length `s`, by linear interpolation in the arc-length table (32 pieces
    /// per knot span): cheap and accurate to a small fraction of a piece, which is all a speed limit
    /// from curvature needs. Positions use the exact [`SplineCurve::u_at_length`].
    pub fn u_at_length_approx(&self, s: f64) -> f64 {
        let n = self.table_s.len();
        if s <= 0.0 {
            return 0.0;
        }
        if s >= self.table_s[n - 1] {
            return 1.0;
        }
        let i = self.table_s.partition_point(|&x| x <= s).saturating_sub(1).min(n - 2);
        let (s0, s1) = (self.table_s[i], self.table_s[i + 1]);
        let f = if s1 > s0 { (s - s0) / (s1 - s0) } else { 0.0 };
        self.table_u[i] + f * (self.table_u[i + 1] - self.table_u[i])
    }

    /// Arc length by adaptive quadrature per knot span, as the original's constant-speed rule uses
    /// (`scipy.integrate.quad`, accurate to ~1e-10).
    pub fn length_adaptive(&self) -> f64 {
        let f = |u: f64| self.speed(u);
        self.spline.breakpoints().windows(2).map(|w| adaptive_simpson(&f, w[0], w[1], 1e-13)).sum()
    }
}

impl Curve {
    /// The smoothed curve through a segment's control points: a line for two, a spline for more.
    pub fn through(points: &[Point3<f64>], stroke: usize) -> Result<Self, PlanError> {
        match points {
            [from, to] => Ok(Self::Line { from: *from, to: *to }),
            _ => BSpline::interpolate(points)
                .map(|s| Self::Spline(SplineCurve::new(s)))
                .ok_or(PlanError::SingularSpline { stroke }),
        }
    }

    /// Arc length, m.
    pub fn length(&self) -> f64 {
        match self {
            Self::Line { from, to } => line_length(from, to),
            Self::Spline(s) => s.length(),
        }
    }

    /// The point at arc length `s` from the start (clamped to the curve).
    pub fn point_at_length(&self, s: f64) -> Point3<f64> {
        match self {
            Self::Line { from, to } => {
                let l = line_length(from, to);
                if s >= l {
                    *to
                } else if s <= 0.0 {
                    *from
                } else {
                    from + (to - from) / l * s
                }
            }
            Self::Spline(c) => {
                if s >= c.length() {
                    c.spline.point(1.0)
                } else {
                    c.spline.point(c.u_at_length(s))
                }
            }
        }
    }

    /// The unit direction of travel at the start (`at_end` false) or the end; `None` for a curve of
    /// no length there.
    pub fn tangent(&self, at_end: bool) -> Option<Vector3<f64>> {
        let d = match self {
            Self::Line { from, to } => to - from,
            Self::Spline(c) => c.derivative.vector(if at_end { 1.0 } else { 0.0 }),
        };
        let n = d.norm();
        (n > 1e-12).then(|| d / n)
    }

    /// The first point.
    pub fn start(&self) -> Point3<f64> {
        match self {
            Self::Line { from, .. } => *from,
            Self::Spline(c) => c.spline.point(0.0),
        }
    }
}

/// Euclidean length of a line, computed as √(dx² + dy² + dz²) like numpy's `norm` (the reference's
/// constant-speed sample count depends on its last bit).
pub fn line_length(from: &Point3<f64>, to: &Point3<f64>) -> f64 {
    let d = to - from;
    (d.x * d.x + d.y * d.y + d.z * d.z).sqrt()
}

/// One segment of a writing path.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Lit, dark or return.
    pub state: SegmentState,
    /// Its control points (a stroke's, or the two ends of a dark/return move), letter frame.
    pub control_points: Vec<Point3<f64>>,
    /// Index of the stroke for lit segments.
    pub stroke: Option<usize>,
    /// The smoothed curve.
    pub curve: Curve,
}

/// A writing path: the segments of a shape in flight order.
#[derive(Debug, Clone, PartialEq)]
pub struct WritingPath {
    /// The segments.
    pub segments: Vec<Segment>,
}

/// Counts of a writing path's segments by state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct SegmentCounts {
    /// Lit segments (one per stroke).
    pub lit: usize,
    /// Dark segments.
    pub dark: usize,
    /// Return segments (0 or 1).
    #[serde(rename = "return")]
    pub return_: usize,
    /// All segments.
    pub total: usize,
}

impl WritingPath {
    /// Builds the writing path of strokes given in the letter frame (paper §3): one lit segment per
    /// stroke; a dark segment between consecutive strokes whose end and start differ; a return
    /// segment from the last end to the first start when they differ.
    pub fn from_strokes(strokes: &[Vec<Point3<f64>>]) -> Result<Self, PlanError> {
        Self::from_named_strokes(strokes, "strokes")
    }

    /// [`WritingPath::from_strokes`], naming the shape as `what` in its errors.
    pub fn from_named_strokes(strokes: &[Vec<Point3<f64>>], what: &str) -> Result<Self, PlanError> {
        crate::letters::validate_strokes(strokes, what)?;
        let mut segments = Vec::with_capacity(strokes.len() * 2);
        for (i, stroke) in strokes.iter().enumerate() {
            if i > 0 {
                let (end, start) = (strokes[i - 1][strokes[i - 1].len() - 1], stroke[0]);
                if (start - end).norm() >= SAME_POINT_M {
                    segments.push(Segment {
                        state: SegmentState::Dark,
                        control_points: vec![end, start],
                        stroke: None,
                        curve: Curve::Line { from: end, to: start },
                    });
                }
            }
            segments.push(Segment {
                state: SegmentState::Lit,
                control_points: stroke.clone(),
                stroke: Some(i),
                curve: Curve::through(stroke, i)?,
            });
        }
        let (first, last) = (strokes[0][0], strokes[strokes.len() - 1][strokes[strokes.len() - 1].len() - 1]);
        if (first - last).norm() >= SAME_POINT_M {
            segments.push(Segment {
                state: SegmentState::Return,
                control_points: vec![last, first],
                stroke: None,
                curve: Curve::Line { from: last, to: first },
            });
        }
        Ok(Self { segments })
    }

    /// Replaces the straight RETURN move by a curve that leaves the last stroke along its end
    /// direction and joins the first stroke along its start direction (the interpolating spline
    /// through 9 points of the cubic Hermite curve with those tangents, each as long as the chord),
    /// so a constant-speed letter turns no corner at either end of its return. The LIT and DARK
    /// segments are unchanged; the return becomes longer, which costs flight time but no
    /// illumination (a pass's illumination excludes its return).
    pub fn smooth_return(&mut self) -> Result<(), PlanError> {
        let n = self.segments.len();
        let Some(ri) = self.segments.iter().position(|s| s.state == SegmentState::Return) else {
            return Ok(());
        };
        let before = if ri > 0 { self.segments[ri - 1].curve.tangent(true) } else { None };
        let after = self.segments.get((ri + 1) % n).and_then(|s| s.curve.tangent(false));
        let (Some(t0), Some(t1)) = (before, after) else { return Ok(()) };
        let (p0, p1) = match self.segments[ri].control_points.as_slice() {
            [a, .., b] => (*a, *b),
            _ => return Ok(()),
        };
        let chord = (p1 - p0).norm();
        let points: Vec<Point3<f64>> = (0..=8)
            .map(|i| {
                let u = i as f64 / 8.0;
                let (u2, u3) = (u * u, u * u * u);
                let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
                let h10 = u3 - 2.0 * u2 + u;
                let h01 = -2.0 * u3 + 3.0 * u2;
                let h11 = u3 - u2;
                Point3::from(p0.coords * h00 + t0 * (chord * h10) + p1.coords * h01 + t1 * (chord * h11))
            })
            .collect();
        let curve = Curve::through(&points, ri)?;
        let seg = &mut self.segments[ri];
        seg.control_points = points;
        seg.curve = curve;
        Ok(())
    }

    /// Segment counts by state.
    pub fn counts(&self) -> SegmentCounts {
        let count = |s: SegmentState| self.segments.iter().filter(|g| g.state == s).count();
        SegmentCounts {
            lit: count(SegmentState::Lit),
            dark: count(SegmentState::Dark),
            return_: count(SegmentState::Return),
            total: self.segments.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn closed_letter_has_no_return() {
        let o = vec![vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.5, 0.0, 1.0),
            Point3::new(0.0, 0.0, 0.0),
        ]];
        let p = WritingPath::from_strokes(&o).unwrap();
        assert_eq!(p.counts(), SegmentCounts { lit: 1, dark: 0, return_: 0, total: 1 });
    }

    #[test]
    fn dark_between_disjoint_strokes_and_return() {
        let s = vec![
            vec![Point3::new(0.0, 0.0, 0.0), Point3::new(0.0, 0.0, 1.0)],
            vec![Point3::new(1.0, 0.0, 0.0), Point3::new(1.0, 0.0, 1.0)],
        ];
        let p = WritingPath::from_strokes(&s).unwrap();
        let states: Vec<_> = p.segments.iter().map(|s| s.state).collect();
        assert_eq!(states, [SegmentState::Lit, SegmentState::Dark, SegmentState::Lit, SegmentState::Return]);
        assert_eq!(
            p.segments[1].control_points,
            vec![Point3::new(0.0, 0.0, 1.0), Point3::new(1.0, 0.0, 0.0)]
        );
    }

    #[test]
    fn arc_length_inversion_is_consistent() {
        let pts = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.2, 0.0, 0.3),
            Point3::new(0.0, 0.0, 0.6),
            Point3::new(0.3, 0.0, 0.8),
        ];
        let Curve::Spline(c) = Curve::through(&pts, 0).unwrap() else { panic!("expected a spline") };
        assert_relative_eq!(c.length(), c.length_adaptive(), epsilon = 1e-10);
        for k in 1..20 {
            let s = c.length() * k as f64 / 20.0;
            let u = c.u_at_length(s);
            let along = adaptive_simpson(&|x| c.speed(x), 0.0, u, 1e-14);
            assert_relative_eq!(along, s, epsilon = 1e-10);
        }
    }
}
