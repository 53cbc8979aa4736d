//! Shapes from SVG drawings: every visible path, line, polyline, polygon, circle, ellipse and rect
//! of a drawing, parsed by `usvg` with its transforms applied, becomes lit strokes in the letter
//! frame (DESIGN §4, `--drawing`).
//!
//! **The mapping.** The drawing's bounding box (its geometry's, not its viewBox's) is scaled
//! uniformly to fit `width_m × height_m`: x centred on 0, the bottom at z = 0, SVG's y (down)
//! flipped to z (up), depth y = 0. The shape is in [`StrokeFrame::Metres`].
//!
//! **Strokes.** Each subpath is cut into strokes at its corners (the tangent turning by more than
//! [`CORNER_DEG`], or reversing at a cusp inside a Bézier), so consecutive strokes share their ends
//! and get no dark move between them. A smooth run of lines, Béziers and arcs becomes one stroke
//! whose control points are samples of the curve, dense enough that the planner's interpolating
//! spline through them stays within [`SPLINE_TOLERANCE_M`] of it (checked against the curve, and
//! refined where it does not): curves stay curves, and the planner samples them by arc length at its
//! τ. A closed subpath ends where it starts; when it has corners, it starts at one (a smooth start
//! would be one more stop).
//!
//! usvg turns arcs, circles and ellipses into cubic Béziers (kurbo, at least 4 per whole ellipse,
//! within 0.1 user unit), so a circle is drawn within 2.7 × 10⁻⁴ of its radius (0.08 mm for a
//! radius of 0.3 m) before the tolerance above.

use nalgebra::{Point2, Point3, Vector2};

use crate::letters::{validate_strokes, Shape, StrokeFrame};
use crate::path::SAME_POINT_M;
use crate::spline::{chord_parameters, BSpline};
use crate::PlanError;

/// A tangent turning by more than this between two pieces of a subpath is a corner, deg: a new
/// stroke starts there. Smaller turns (a curve flattened into short lines) are smoothed over.
pub const CORNER_DEG: f64 = 3.0;

/// How far the interpolating spline through a stroke's control points may stray from the SVG's
/// curve, m (≪ the 1 mm the issue asks of the drawn shape).
pub const SPLINE_TOLERANCE_M: f64 = 2e-5;

/// The first sampling of a curve: at most this far apart, m, …
const MAX_STEP_M: f64 = 0.02;
/// … and the tangent turning at most this much between samples, rad (10°).
const MAX_TURN_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// Steps of the fine table of each piece (its arc length, its turning, its cusps).
const TABLE_STEPS: usize = 128;
/// Rounds of halving the intervals the spline strays from.
const MAX_REFINEMENTS: usize = 12;
/// No refinement beyond this many control points in one stroke (each round solves its spline again).
const MAX_STROKE_POINTS: usize = 1500;

/// The shape of an SVG drawing (`svg`: the file's bytes, SVG or gzip-compressed SVGZ), named
/// `name`, scaled into `width_m × height_m` as the module says; `what` names the file in errors.
///
/// Refuses, naming the problem: what is not SVG (not XML, not UTF-8, no valid size), a drawing
/// with nothing visible to draw, and a drawing of zero size.
pub fn shape_from_svg(
    svg: &[u8],
    name: &str,
    what: &str,
    width_m: f64,
    height_m: f64,
) -> Result<Shape, PlanError> {
    for (field, value) in [("width", width_m), ("height", height_m)] {
        if !value.is_finite() || value <= 0.0 {
            return Err(PlanError::InvalidSetting {
                field,
                value,
                bound: "must be a finite number greater than 0",
            });
        }
    }
    let fail = |problem: String| PlanError::Drawing { what: what.to_string(), problem };
    let tree = parse(svg).map_err(fail)?;
    let mut found = Found::default();
    found.collect(tree.root());
    if found.subpaths.is_empty() {
        return Err(fail(found.nothing_drawable()));
    }
    let (min, max) = bounds(&found.subpaths);
    let extent = max - min;
    let magnitude = min.coords.abs().max().max(max.coords.abs().max());
    // The coordinates were f32 in usvg: an extent within a few of their ulps is none.
    if extent.max() <= 8.0 * f64::from(f32::EPSILON) * magnitude || extent.max() == 0.0 {
        return Err(fail(format!(
            "a zero-size drawing: its visible geometry has no extent (a bounding box of {} × {} user units at ({}, {}))",
            extent.x, extent.y, min.x, min.y
        )));
    }
    let scale = (width_m / extent.x).min(height_m / extent.y);
    let x_centre = 0.5 * (min.x + max.x);
    let to_letter = |p: Point2<f64>| Point2::new((p.x - x_centre) * scale, (max.y - p.y) * scale);
    let strokes: Vec<Vec<Point3<f64>>> = found
        .subpaths
        .iter()
        .flat_map(|segments| strokes_of_subpath(segments.iter().map(|b| b.map(to_letter)).collect()))
        .map(|s| s.into_iter().map(|p| Point3::new(p.x, 0.0, p.y)).collect())
        .collect();
    if strokes.is_empty() {
        return Err(fail(
            "a zero-size drawing: every visible element is shorter than 1 µm once scaled".into(),
        ));
    }
    validate_strokes(&strokes, what)?;
    Ok(Shape { name: name.to_string(), strokes, frame: StrokeFrame::Metres })
}

/// Parses the drawing, without reading any other file (an `<image>` is not drawn, so its file is
/// not opened: the planner touches no files).
fn parse(svg: &[u8]) -> Result<usvg::Tree, String> {
    let options = usvg::Options {
        image_href_resolver: usvg::ImageHrefResolver {
            resolve_data: Box::new(|_, _, _| None),
            resolve_string: Box::new(|_, _| None),
        },
        ..usvg::Options::default()
    };
    usvg::Tree::from_data(svg, &options).map_err(|e| match e {
        // usvg's word for a root element other than <svg> in the SVG namespace.
        usvg::Error::ParsingFailed(usvg::roxmltree::Error::NoRootNode) => {
            "not an SVG file: its root element is not <svg xmlns=\"http://www.w3.org/2000/svg\">".into()
        }
        usvg::Error::ParsingFailed(e) => format!("not an SVG file: not well-formed XML ({e})"),
        usvg::Error::NotAnUtf8Str => "not an SVG file: not UTF-8 text".into(),
        usvg::Error::MalformedGZip => "not an SVG file: a malformed gzip (SVGZ) stream".into(),
        usvg::Error::InvalidSize => {
            "the SVG has no valid size (a width or height ≤ 0, or neither they nor a viewBox)".into()
        }
        usvg::Error::ElementsLimitReached => "the SVG has more than 1,000,000 elements".into(),
    })
}

/// The drawable geometry of a drawing, and what was left out.
#[derive(Default)]
struct Found {
    /// Each subpath's pieces in document order, in the root's user units (y down).
    subpaths: Vec<Vec<Bezier>>,
    /// Paths with neither fill nor stroke, or hidden.
    invisible: usize,
}

impl Found {
    fn collect(&mut self, group: &usvg::Group) {
        for node in group.children() {
            match node {
                usvg::Node::Group(g) => self.collect(g),
                usvg::Node::Path(p) if p.is_visible() => {
                    self.subpaths.extend(subpaths(p.data(), p.abs_transform()));
                }
                usvg::Node::Path(_) => self.invisible += 1,
                // Text (no fonts are loaded, so usvg lays out none) and images are not drawn.
                usvg::Node::Text(_) | usvg::Node::Image(_) => {}
            }
        }
    }

    fn nothing_drawable(&self) -> String {
        let mut why = String::from(
            "nothing drawable: no visible path, line, polyline, polygon, circle, ellipse or rect \
             (what is inside <defs> or not displayed, text and images are not drawn)",
        );
        if self.invisible > 0 {
            why += &format!("; {} element(s) with neither fill nor stroke, or hidden", self.invisible);
        }
        why
    }
}

/// A path's subpaths as Bézier pieces through `transform` (in f64); a closed subpath ends with the
/// line back to its start.
fn subpaths(path: &usvg::tiny_skia_path::Path, transform: usvg::Transform) -> Vec<Vec<Bezier>> {
    use usvg::tiny_skia_path::PathSegment;
    let t = transform;
    let map = |p: usvg::tiny_skia_path::Point| {
        let (x, y) = (f64::from(p.x), f64::from(p.y));
        Point2::new(
            f64::from(t.sx) * x + f64::from(t.kx) * y + f64::from(t.tx),
            f64::from(t.ky) * x + f64::from(t.sy) * y + f64::from(t.ty),
        )
    };
    let mut out = Vec::new();
    let mut current: Vec<Bezier> = Vec::new();
    let (mut start, mut last) = (Point2::origin(), Point2::origin());
    for segment in path.segments() {
        let next = match segment {
            PathSegment::MoveTo(p) => {
                out.extend((!current.is_empty()).then(|| std::mem::take(&mut current)));
                start = map(p);
                last = start;
                continue;
            }
            PathSegment::LineTo(p) => Bezier::new(&[last, map(p)]),
            PathSegment::QuadTo(a, p) => Bezier::new(&[last, map(a), map(p)]),
            PathSegment::CubicTo(a, b, p) => Bezier::new(&[last, map(a), map(b), map(p)]),
            PathSegment::Close => {
                if last != start {
                    current.push(Bezier::new(&[last, start]));
                }
                last = start;
                out.extend((!current.is_empty()).then(|| std::mem::take(&mut current)));
                continue;
            }
        };
        last = next.end();
        current.push(next);
    }
    out.extend((!current.is_empty()).then_some(current));
    out
}

/// The bounding box of every piece (their curves' extremes, not their control points).
fn bounds(subpaths: &[Vec<Bezier>]) -> (Point2<f64>, Point2<f64>) {
    let mut min = Point2::new(f64::INFINITY, f64::INFINITY);
    let mut max = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    for b in subpaths.iter().flatten() {
        let extremes = (0..2).flat_map(|axis| b.turning_points(axis)).map(|t| b.at(t));
        for p in [b.start(), b.end()].into_iter().chain(extremes) {
            min = min.inf(&p);
            max = max.sup(&p);
        }
    }
    (min, max)
}

/// A line, quadratic or cubic Bézier in 2-D.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bezier {
    /// 1, 2 or 3.
    degree: usize,
    /// The control points `points[..=degree]`.
    points: [Point2<f64>; 4],
}

impl Bezier {
    /// The Bézier of 2 to 4 control points.
    fn new(controls: &[Point2<f64>]) -> Self {
        let mut points = [controls[controls.len() - 1]; 4];
        points[..controls.len()].copy_from_slice(controls);
        Self { degree: controls.len() - 1, points }
    }

    fn controls(&self) -> &[Point2<f64>] {
        &self.points[..=self.degree]
    }

    fn start(&self) -> Point2<f64> {
        self.points[0]
    }

    fn end(&self) -> Point2<f64> {
        self.points[self.degree]
    }

    fn map(&self, f: impl Fn(Point2<f64>) -> Point2<f64>) -> Self {
        Self { degree: self.degree, points: self.points.map(f) }
    }

    /// B(t).
    fn at(&self, t: f64) -> Point2<f64> {
        let mut w = [Vector2::zeros(); 4];
        for (w, p) in w.iter_mut().zip(self.controls()) {
            *w = p.coords;
        }
        Point2::from(casteljau(&mut w[..=self.degree], t))
    }

    /// B′(t).
    fn derivative(&self, t: f64) -> Vector2<f64> {
        let n = self.degree;
        let mut w = [Vector2::zeros(); 3];
        for (i, w) in w.iter_mut().enumerate().take(n) {
            *w = (self.points[i + 1] - self.points[i]) * n as f64;
        }
        casteljau(&mut w[..n], t)
    }

    /// B″(t).
    fn second(&self, t: f64) -> Vector2<f64> {
        let n = self.degree;
        if n < 2 {
            return Vector2::zeros();
        }
        let mut w = [Vector2::zeros(); 2];
        for (i, w) in w.iter_mut().enumerate().take(n - 1) {
            let p = &self.points;
            *w = (p[i + 2].coords - p[i + 1].coords * 2.0 + p[i].coords) * (n * (n - 1)) as f64;
        }
        casteljau(&mut w[..n - 1], t)
    }

    /// The parameters in (0, 1) where the curve turns back along `axis` (B′ is 0 on it).
    fn turning_points(&self, axis: usize) -> Vec<f64> {
        let c: Vec<f64> = self.controls().iter().map(|p| p[axis]).collect();
        let roots = match self.degree {
            2 => {
                let (d0, d1) = (c[1] - c[0], c[2] - c[1]);
                vec![d0 / (d0 - d1)]
            }
            3 => {
                // B′ ∝ d0 (1−t)² + 2 d1 (1−t) t + d2 t² = a t² + b t + d0.
                let (d0, d1, d2) = (c[1] - c[0], c[2] - c[1], c[3] - c[2]);
                quadratic_roots(d0 - 2.0 * d1 + d2, 2.0 * (d1 - d0), d0)
            }
            _ => Vec::new(),
        };
        roots.into_iter().filter(|t| *t > 0.0 && *t < 1.0).collect()
    }
}

/// De Casteljau's evaluation of the Bernstein polynomial with coefficients `w` (overwritten).
fn casteljau(w: &mut [Vector2<f64>], t: f64) -> Vector2<f64> {
    for level in (1..w.len()).rev() {
        for i in 0..level {
            w[i] = w[i] * (1.0 - t) + w[i + 1] * t;
        }
    }
    w.first().copied().unwrap_or_else(Vector2::zeros)
}

/// The real roots of a t² + b t + c (numerically stable form; NaN-free: none when there are none).
fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a == 0.0 {
        return if b == 0.0 { Vec::new() } else { vec![-c / b] };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let mut roots = vec![q / a];
    if q != 0.0 {
        roots.push(c / q);
    }
    roots
}

/// The part of a Bézier for t in [t0, t1], with a fine table of its arc length.
#[derive(Clone, Debug)]
struct Piece {
    curve: Bezier,
    t0: f64,
    t1: f64,
    /// Parameters of the table, `TABLE_STEPS` equal steps from t0 to t1.
    table_t: Vec<f64>,
    /// Length of the polyline through the table's points up to each, m.
    table_s: Vec<f64>,
    /// The tangent's turning summed over the table's steps, rad.
    turn_rad: f64,
}

impl Piece {
    fn new(curve: Bezier, t0: f64, t1: f64) -> Self {
        let table_t: Vec<f64> =
            (0..=TABLE_STEPS).map(|i| t0 + (t1 - t0) * i as f64 / TABLE_STEPS as f64).collect();
        let points: Vec<Point2<f64>> = table_t.iter().map(|&t| curve.at(t)).collect();
        let mut table_s = vec![0.0];
        let mut turn_rad = 0.0;
        let mut previous: Option<Vector2<f64>> = None;
        for w in points.windows(2) {
            let chord = w[1] - w[0];
            table_s.push(table_s[table_s.len() - 1] + chord.norm());
            if chord.norm() > 0.0 {
                turn_rad += previous.map_or(0.0, |p| angle(&p, &chord));
                previous = Some(chord);
            }
        }
        Self { curve, t0, t1, table_t, table_s, turn_rad }
    }

    fn length(&self) -> f64 {
        self.table_s[TABLE_STEPS]
    }

    fn start(&self) -> Point2<f64> {
        self.curve.at(self.t0)
    }

    fn end(&self) -> Point2<f64> {
        self.curve.at(self.t1)
    }

    /// The unit direction of travel at the start or the end, by a difference over 10⁻⁴ of the
    /// piece (so a Bézier whose first control point repeats its start still has its direction).
    fn tangent(&self, at_end: bool) -> Vector2<f64> {
        let dt = 1e-4 * (self.t1 - self.t0);
        let d = if at_end {
            self.curve.at(self.t1) - self.curve.at(self.t1 - dt)
        } else {
            self.curve.at(self.t0 + dt) - self.curve.at(self.t0)
        };
        d.try_normalize(0.0).unwrap_or_else(Vector2::zeros)
    }

    /// The parameter at arc length `s` from the start (by the table).
    fn t_at_length(&self, s: f64) -> f64 {
        let i = self.table_s.partition_point(|&x| x <= s).clamp(1, TABLE_STEPS);
        let (s0, s1) = (self.table_s[i - 1], self.table_s[i]);
        let f = if s1 > s0 { ((s - s0) / (s1 - s0)).clamp(0.0, 1.0) } else { 0.0 };
        self.table_t[i - 1] + f * (self.table_t[i] - self.table_t[i - 1])
    }

    /// The distance from `q` to the piece, by Newton's method on the squared distance from
    /// `t_guess` (a parameter near the nearest point).
    fn distance_to(&self, q: Point2<f64>, t_guess: f64) -> f64 {
        let mut t = t_guess;
        for _ in 0..10 {
            let r = self.curve.at(t) - q;
            let (d1, d2) = (self.curve.derivative(t), self.curve.second(t));
            let h = d1.dot(&d1) + r.dot(&d2);
            if h <= 0.0 {
                break;
            }
            let next = (t - r.dot(&d1) / h).clamp(self.t0, self.t1);
            let done = (next - t).abs() < 1e-14;
            t = next;
            if done {
                break;
            }
        }
        (self.curve.at(t) - q).norm()
    }

    /// Splits the piece where its tangent jumps (a cusp: the table turns by more than a corner in
    /// one step) at the nearest point of least speed, and appends the parts to `out`.
    fn split_at_cusps(self, out: &mut Vec<Piece>, depth: u32) {
        let points: Vec<Point2<f64>> = self.table_t.iter().map(|&t| self.curve.at(t)).collect();
        let mut previous: Option<(usize, Vector2<f64>)> = None;
        for j in 0..TABLE_STEPS {
            let chord = points[j + 1] - points[j];
            if chord.norm() == 0.0 {
                continue;
            }
            if let Some((i, p)) = previous {
                if depth > 0 && angle(&p, &chord) > CORNER_DEG.to_radians() {
                    let cusp = least_speed(&self.curve, self.table_t[i], self.table_t[j + 1]);
                    let margin = 1e-6 * (self.t1 - self.t0);
                    if cusp > self.t0 + margin && cusp < self.t1 - margin {
                        let (curve, t0, t1) = (self.curve, self.t0, self.t1);
                        Piece::new(curve, t0, cusp).split_at_cusps(out, depth - 1);
                        Piece::new(curve, cusp, t1).split_at_cusps(out, depth - 1);
                        return;
                    }
                }
            }
            previous = Some((j, chord));
        }
        out.push(self);
    }
}

/// The parameter in [a, b] where |B′| is least (golden-section search).
fn least_speed(curve: &Bezier, mut a: f64, mut b: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let speed = |t: f64| curve.derivative(t).norm_squared();
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if speed(c) < speed(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

/// The unsigned angle between two non-zero vectors, rad.
fn angle(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.perp(b).atan2(a.dot(b)).abs()
}

/// Whether the tangent turns by more than a corner from piece `a` into piece `b`.
fn is_corner(a: &Piece, b: &Piece) -> bool {
    angle(&a.tangent(true), &b.tangent(false)) > CORNER_DEG.to_radians()
}

/// The strokes of one subpath (letter frame, (x, z)): cut at its corners, each smooth run sampled.
fn strokes_of_subpath(segments: Vec<Bezier>) -> Vec<Vec<Point2<f64>>> {
    let mut pieces = Vec::new();
    for b in segments {
        let hull: f64 = b.controls().windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        // Shorter than the planner's "same point": nothing to draw (it leaves a gap below 1 µm).
        if hull >= SAME_POINT_M {
            Piece::new(b, 0.0, 1.0).split_at_cusps(&mut pieces, 8);
        }
    }
    let mut runs: Vec<Vec<Piece>> = Vec::new();
    for piece in pieces {
        match runs.last_mut() {
            Some(run) if !run.last().is_some_and(|last| is_corner(last, &piece)) => run.push(piece),
            _ => runs.push(vec![piece]),
        }
    }
    let closes_smoothly = match (runs.first().and_then(|r| r.first()), runs.last().and_then(|r| r.last())) {
        (Some(first), Some(last)) => {
            (last.end() - first.start()).norm() < SAME_POINT_M && !is_corner(last, first)
        }
        _ => false,
    };
    if closes_smoothly && runs.len() > 1 {
        let first = runs.remove(0);
        if let Some(last) = runs.last_mut() {
            last.extend(first);
        }
    }
    runs.iter().map(|run| stroke_of_run(run)).filter(|s| s.len() >= 2).collect()
}

/// The control points of one smooth run: a straight line's two ends, or samples of the curve
/// that the planner's interpolating spline follows within [`SPLINE_TOLERANCE_M`]. Each piece is
/// first sampled at equal steps of its arc length; then every interval the spline strays from by
/// more is halved, a few rounds at most (so the samples grow dense only where they must: near a
/// cusp's tip, where a straight line meets a tight curve).
fn stroke_of_run(run: &[Piece]) -> Vec<Point2<f64>> {
    if let [piece] = run {
        if piece.curve.degree == 1 {
            return vec![piece.start(), piece.end()];
        }
    }
    // Per piece, the samples' fractions of its arc length.
    let mut fractions: Vec<Vec<f64>> = run
        .iter()
        .map(|p| {
            let by_length = (p.length() / MAX_STEP_M).ceil();
            let by_turn = (p.turn_rad / MAX_TURN_RAD).ceil();
            let n = by_length.max(by_turn).max(1.0) as usize;
            (0..=n).map(|j| j as f64 / n as f64).collect()
        })
        .collect();
    let mut round = 0;
    loop {
        let (points, intervals) = sample_run(run, &fractions);
        let deviations = spline_deviations(run, &points, &intervals);
        let too_far: Vec<&Interval> = intervals
            .iter()
            .zip(&deviations)
            .filter(|(_, d)| **d > SPLINE_TOLERANCE_M)
            .map(|(i, _)| i)
            .collect();
        if too_far.is_empty() || round == MAX_REFINEMENTS || points.len() + too_far.len() > MAX_STROKE_POINTS
        {
            return points;
        }
        for interval in too_far {
            fractions[interval.piece].push(0.5 * (interval.f_from + interval.f_to));
        }
        for f in &mut fractions {
            f.sort_by(f64::total_cmp);
        }
        round += 1;
    }
}

/// One interval between consecutive samples of a run: its piece, and its ends' fractions of the
/// piece's arc length and parameters.
struct Interval {
    piece: usize,
    f_from: f64,
    f_to: f64,
    t_from: f64,
    t_to: f64,
}

/// Samples each piece of a run at its fractions of its arc length (the pieces' shared ends once),
/// dropping samples within 1 µm of the previous one.
fn sample_run(run: &[Piece], fractions: &[Vec<f64>]) -> (Vec<Point2<f64>>, Vec<Interval>) {
    let mut points = vec![run[0].start()];
    let mut intervals = Vec::new();
    for (i, (piece, fs)) in run.iter().zip(fractions).enumerate() {
        let (mut f_last, mut t_last) = (0.0, piece.t0);
        for &f in fs.iter().skip(1) {
            let t = if f >= 1.0 { piece.t1 } else { piece.t_at_length(piece.length() * f) };
            let p = piece.curve.at(t);
            let last = points.len() - 1;
            if (p - points[last]).norm() < SAME_POINT_M {
                // Keep a piece's end in place of the sample it repeats.
                if f >= 1.0 && last > 0 {
                    points[last] = p;
                }
                continue;
            }
            points.push(p);
            intervals.push(Interval { piece: i, f_from: f_last, f_to: f, t_from: t_last, t_to: t });
            (f_last, t_last) = (f, t);
        }
    }
    (points, intervals)
}

/// Per interval of a run, the largest distance from the planner's curve through `points` (a line
/// for two, else the interpolating spline) to the interval's piece, at a quarter, half and three
/// quarters of the interval.
fn spline_deviations(run: &[Piece], points: &[Point2<f64>], intervals: &[Interval]) -> Vec<f64> {
    let points3: Vec<Point3<f64>> = points.iter().map(|p| Point3::new(p.x, 0.0, p.y)).collect();
    let u = chord_parameters(&points3);
    let spline = if points.len() >= 3 { BSpline::interpolate(&points3) } else { None };
    intervals
        .iter()
        .enumerate()
        .map(|(k, interval)| {
            [0.25, 0.5, 0.75]
                .into_iter()
                .map(|f| {
                    let q = match &spline {
                        Some(s) => {
                            let p = s.point(u[k] + f * (u[k + 1] - u[k]));
                            Point2::new(p.x, p.z)
                        }
                        None => points[k] + (points[k + 1] - points[k]) * f,
                    };
                    let t_guess = interval.t_from + f * (interval.t_to - interval.t_from);
                    run[interval.piece].distance_to(q, t_guess)
                })
                .fold(0.0, f64::max)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::Curve;

    /// An SVG document around `body`, viewBox 0 0 100 100.
    fn svg(body: &str) -> Vec<u8> {
        format!(r#"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100" viewBox="0 0 100 100">{body}</svg>"#)
            .into_bytes()
    }

    fn shape(body: &str) -> Shape {
        shape_from_svg(&svg(body), "t", "t.svg", 0.4, 0.6).unwrap()
    }

    fn refusal(bytes: &[u8]) -> String {
        shape_from_svg(bytes, "t", "t.svg", 0.4, 0.6).unwrap_err().to_string()
    }

    /// The planner's curve of every stroke, sampled `n` times along its length (letter frame).
    fn planned(shape: &Shape, n: usize) -> Vec<Vec<Point3<f64>>> {
        shape
            .strokes
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let c = Curve::through(s, i).unwrap();
                (0..=n).map(|k| c.point_at_length(c.length() * k as f64 / n as f64)).collect()
            })
            .collect()
    }

    /// The largest distance from any planned point to the polyline through `truth`.
    fn worst_distance(shape: &Shape, truth: &[Point3<f64>]) -> f64 {
        let to_segment = |p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>| {
            let ab = b - a;
            let f = if ab.norm_squared() > 0.0 {
                ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p - (a + ab * f)).norm()
        };
        planned(shape, 2000)
            .iter()
            .flatten()
            .map(|p| truth.windows(2).map(|w| to_segment(p, &w[0], &w[1])).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max)
    }

    fn close(a: Point3<f64>, b: Point3<f64>) -> bool {
        (a - b).norm() < 1e-7
    }

    #[test]
    fn a_circle_is_one_closed_smooth_stroke_within_the_tolerance() {
        // r = 40 of a 80-unit box scaled to fit 0.4 × 0.6: r = 0.2 m, centre (0, 0.2).
        let s = shape(r#"<circle cx="50" cy="50" r="40" stroke="black" fill="none"/>"#);
        assert_eq!(s.frame, StrokeFrame::Metres);
        assert_eq!(s.strokes.len(), 1, "a circle has no corner");
        let stroke = &s.strokes[0];
        assert!(stroke.len() > 8 && stroke.len() < 400, "{} control points", stroke.len());
        assert!(close(stroke[0], stroke[stroke.len() - 1]), "a closed subpath ends where it starts");
        // usvg starts a circle at (cx + r, cy): x = 0.2, z = 0.2.
        assert!(close(stroke[0], Point3::new(0.2, 0.0, 0.2)), "{:?}", stroke[0]);
        let worst = planned(&s, 4000)
            .iter()
            .flatten()
            .map(|p| ((p - Point3::new(0.0, 0.0, 0.2)).norm() - 0.2).abs())
            .fold(0.0, f64::max);
        // The cubic approximation of the circle (2.7e-4 r = 0.054 mm) plus the spline's tolerance.
        assert!(worst < 2.8e-4 * 0.2 + SPLINE_TOLERANCE_M, "{worst} m off the circle");
    }

    #[test]
    fn an_ellipse_keeps_its_aspect_and_fits_the_box() {
        // 80 × 40 units: width-limited, 0.4 m wide and 0.2 m tall, bottom at z = 0.
        let s = shape(r#"<ellipse cx="50" cy="50" rx="40" ry="20" stroke="black" fill="none"/>"#);
        let all: Vec<Point3<f64>> = planned(&s, 2000).concat();
        let (x0, x1) =
            all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.x), b.max(p.x)));
        let (z0, z1) =
            all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.z), b.max(p.z)));
        assert!((x0 + 0.2).abs() < 1e-4 && (x1 - 0.2).abs() < 1e-4, "x {x0} … {x1}");
        assert!(z0.abs() < 1e-4 && (z1 - 0.2).abs() < 1e-4, "z {z0} … {z1}");
        assert!(all.iter().all(|p| p.y == 0.0));
        for p in &all {
            let r = (p.x / 0.2).powi(2) + ((p.z - 0.1) / 0.1).powi(2);
            assert!((r - 1.0).abs() < 2e-3, "{p:?} is off the ellipse ({r})");
        }
    }

    #[test]
    fn a_polygon_is_cut_at_every_corner_into_lines_that_share_their_ends() {
        // A triangle (10,90) → (90,90) → (50,10): an 80 × 80 box, width-limited (0.4 m wide, so
        // 0.4 m tall); the top vertex at x = 0, z = 0.4.
        let s = shape(r#"<polygon points="10,90 90,90 50,10" stroke="black" fill="none"/>"#);
        let a = Point3::new(-0.2, 0.0, 0.0);
        let b = Point3::new(0.2, 0.0, 0.0);
        let c = Point3::new(0.0, 0.0, 0.4);
        assert_eq!(s.strokes.len(), 3);
        for (stroke, (from, to)) in s.strokes.iter().zip([(a, b), (b, c), (c, a)]) {
            assert_eq!(stroke.len(), 2, "a straight side is a line: {stroke:?}");
            assert!(close(stroke[0], from) && close(stroke[1], to), "{stroke:?}");
        }
    }

    #[test]
    fn polylines_lines_and_rects_are_drawn_open_or_closed() {
        let s = shape(r#"<polyline points="0,0 100,0 100,50" stroke="black" fill="none"/>"#);
        assert_eq!(s.strokes.len(), 2);
        assert!(!close(s.strokes[0][0], s.strokes[1][1]), "a polyline stays open");
        let s = shape(r#"<line x1="0" y1="100" x2="100" y2="0" stroke="black"/>"#);
        assert_eq!(s.strokes, vec![vec![Point3::new(-0.2, 0.0, 0.0), Point3::new(0.2, 0.0, 0.4)]]);
        let s = shape(r#"<rect x="0" y="0" width="40" height="60" stroke="black" fill="none"/>"#);
        assert_eq!(s.strokes.len(), 4);
        assert!(close(s.strokes[0][0], Point3::new(-0.2, 0.0, 0.6)), "{:?}", s.strokes[0]);
        assert!(close(s.strokes[3][1], s.strokes[0][0]), "a rect closes");
    }

    #[test]
    fn a_rounded_rect_is_one_smooth_stroke_following_its_corners() {
        // Straight sides into quarter circles (r = 10) without a corner: one stroke. The box is
        // 80 × 60 units, width-limited (k = 0.4 / 80): centre (0, 0.15) m, half sides 0.2 and
        // 0.15 m, corner radius 0.05 m.
        let s = shape(r#"<rect x="10" y="20" width="80" height="60" rx="10" stroke="black" fill="none"/>"#);
        assert_eq!(s.strokes.len(), 1, "{} strokes", s.strokes.len());
        let (half, r) = (nalgebra::Vector2::new(0.2 - 0.05, 0.15 - 0.05), 0.05);
        let worst = planned(&s, 4000)
            .concat()
            .iter()
            .map(|p| {
                let q = nalgebra::Vector2::new(p.x.abs(), (p.z - 0.15).abs()) - half;
                let outside = nalgebra::Vector2::new(q.x.max(0.0), q.y.max(0.0)).norm();
                (outside + q.x.max(q.y).min(0.0) - r).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst < 0.05e-3, "{worst} m off the rounded rect");
    }

    #[test]
    fn beziers_stay_curves_and_a_smooth_join_is_no_corner() {
        // A cubic then its smooth continuation (S), a quadratic then its continuation (T).
        let s =
            shape(r#"<path d="M 10 90 C 10 10, 90 10, 90 50 S 50 90, 50 50" stroke="black" fill="none"/>"#);
        assert_eq!(s.strokes.len(), 1, "C then S joins smoothly");
        assert!(s.strokes[0].len() > 5, "a curve is sampled, not one chord");
        let q = shape(r#"<path d="M 0 50 Q 25 0, 50 50 T 100 50" stroke="black" fill="none"/>"#);
        assert_eq!(q.strokes.len(), 1, "Q then T joins smoothly");
        // The planned curve through the quadratic pieces stays on them: each quadratic's top.
        let k = 0.4 / 100.0;
        let truth: Vec<Point3<f64>> = (0..=4000)
            .map(|i| {
                let t = i as f64 / 2000.0;
                let (u, off, sign) = if t <= 1.0 { (t, 0.0, 1.0) } else { (t - 1.0, 50.0, -1.0) };
                let y = 50.0 - sign * 2.0 * u * (1.0 - u) * 50.0;
                Point3::new((off + 50.0 * u - 50.0) * k, 0.0, (75.0 - y) * k)
            })
            .collect();
        let worst = worst_distance(&q, &truth);
        assert!(worst < 0.05e-3, "{worst} m off the quadratics");
        // A corner between two curves cuts the stroke.
        let corner = shape(r#"<path d="M 0 50 Q 25 0, 50 50 Q 75 0, 100 50" stroke="black" fill="none"/>"#);
        assert_eq!(corner.strokes.len(), 2);
        assert!(close(corner.strokes[0][corner.strokes[0].len() - 1], corner.strokes[1][0]));
    }

    #[test]
    fn an_arc_is_drawn_on_its_circle() {
        // A half circle of r = 40 from (10, 50) to (90, 50) through (50, 10): 80 × 40 units, so
        // width-limited, k = 0.4 / 80; centre at x = 0, z = 0 (the arc's bottom is its ends).
        let s = shape(r#"<path d="M 10 50 A 40 40 0 0 1 90 50" stroke="black" fill="none"/>"#);
        assert_eq!(s.strokes.len(), 1);
        let r = 40.0 * 0.4 / 80.0;
        for p in planned(&s, 2000).concat() {
            assert!(((p - Point3::origin()).norm() - r).abs() < 0.1e-3, "{p:?}");
            assert!(p.z > -SPLINE_TOLERANCE_M, "{p:?}");
        }
        // Large arc, the other sweep: three quarters of the circle about (50, 50) from (10, 50)
        // down through (50, 90) and round to (50, 10). Its box is 80 × 80 units (k = 0.4 / 80):
        // the centre at x = 0, z = 0.2.
        let long = shape(r#"<path d="M 10 50 A 40 40 0 1 0 50 10" stroke="black" fill="none"/>"#);
        let points = planned(&long, 2000).concat();
        let centre = Point3::new(0.0, 0.0, 0.2);
        assert!(points.iter().all(|p| ((p - centre).norm() - r).abs() < 0.1e-3));
        assert!(
            points.iter().any(|p| p.z < 1e-3) && points.iter().any(|p| p.x > 0.2 - 1e-3),
            "the long way round"
        );
    }

    #[test]
    fn transforms_of_nested_groups_are_applied() {
        // The same segment, drawn directly and through translate ∘ rotate ∘ scale in two groups;
        // a second, untransformed segment fixes the box so the mapping is the same for both.
        let anchor = r#"<line x1="0" y1="0" x2="100" y2="100" stroke="black"/>"#;
        let direct = shape(&format!(r#"{anchor}<line x1="60" y1="40" x2="60" y2="80" stroke="black"/>"#));
        let nested = shape(&format!(
            r#"{anchor}<g transform="translate(60 40)"><g transform="rotate(90)">
               <line x1="0" y1="0" x2="20" y2="0" transform="scale(2 1)" stroke="black"/></g></g>"#
        ));
        assert_eq!(direct.strokes.len(), 2);
        for (a, b) in direct.strokes[1].iter().zip(&nested.strokes[1]) {
            assert!((a - b).norm() < 1e-6, "{a:?} vs {b:?}");
        }
        // A transform on the root's only element moves it but not the mapping (the box is its own).
        let moved = shape(
            r#"<g transform="translate(30 -20) rotate(45 50 50)"><rect x="20" y="20" width="60" height="60" stroke="black" fill="none"/></g>"#,
        );
        let corners: Vec<Point3<f64>> = moved.strokes.iter().map(|s| s[0]).collect();
        // A square turned by 45° is a diamond: its top vertex at x = 0, z = 0.4 (width-limited).
        let top = Point3::new(0.0, 0.0, 0.4);
        assert!(corners.iter().any(|p| (p - top).norm() < 1e-6), "{corners:?}");
    }

    #[test]
    fn y_is_flipped_to_z_up() {
        // A line from the top-left to the bottom-right in SVG goes down in z.
        let s = shape(r#"<line x1="0" y1="0" x2="40" y2="60" stroke="black"/>"#);
        let [a, b] = [s.strokes[0][0], s.strokes[0][1]];
        assert!(close(a, Point3::new(-0.2, 0.0, 0.6)) && close(b, Point3::new(0.2, 0.0, 0.0)), "{a:?} {b:?}");
    }

    #[test]
    fn each_subpath_is_its_own_stroke_in_document_order() {
        let s = shape(
            r#"<path d="M 0 0 L 10 0 M 0 10 L 10 10" stroke="black"/><circle cx="5" cy="30" r="5" stroke="black"/>"#,
        );
        assert_eq!(s.strokes.len(), 3);
        assert!(s.strokes[0][0].z > s.strokes[1][0].z && s.strokes[1][0].z > s.strokes[2][0].z);
    }

    #[test]
    fn a_closed_subpath_with_a_corner_starts_at_it() {
        // A "D": a straight back (corner at both ends) and a half circle; drawn from the middle of
        // the curve, it is still two strokes, not three.
        let s = shape(
            r#"<path d="M 90 50 A 40 40 0 0 1 50 90 L 50 10 A 40 40 0 0 1 90 50 Z" stroke="black" fill="none"/>"#,
        );
        assert_eq!(s.strokes.len(), 2, "{:?}", s.strokes.iter().map(Vec::len).collect::<Vec<_>>());
        assert!(close(s.strokes[1][s.strokes[1].len() - 1], s.strokes[0][0]));
    }

    #[test]
    fn a_cusp_inside_a_cubic_is_a_corner() {
        // Control points crossed symmetrically: the curve stops and turns back at t = 0.5.
        let s = shape(r#"<path d="M 0 0 C 100 100, 0 100, 100 0" stroke="black" fill="none"/>"#);
        assert_eq!(s.strokes.len(), 2, "{:?}", s.strokes.iter().map(Vec::len).collect::<Vec<_>>());
    }

    #[test]
    fn hidden_defs_and_unpainted_elements_are_not_drawn() {
        let s = shape(
            r#"<defs><circle id="c" cx="50" cy="50" r="50" stroke="black"/></defs>
               <line x1="0" y1="0" x2="10" y2="0" stroke="black" visibility="hidden"/>
               <line x1="0" y1="50" x2="10" y2="50" stroke="black" display="none"/>
               <line x1="0" y1="0" x2="10" y2="10" stroke="black"/>"#,
        );
        assert_eq!(s.strokes.len(), 1);
        // A <use> of what is in <defs> is drawn.
        let used =
            shape(r##"<defs><circle id="c" cx="50" cy="50" r="50" stroke="black"/></defs><use href="#c"/>"##);
        assert_eq!(used.strokes.len(), 1);
    }

    #[test]
    fn bad_drawings_are_refused_naming_the_problem() {
        let cases: [(&[u8], &str); 7] = [
            (b"this is <not an svg & not xml\n", "not well-formed XML"),
            (&[0xff, 0xfe, 0x00, 0x3c], "not UTF-8"),
            (&svg(r#"<defs><circle id="c" cx="50" cy="50" r="40"/></defs>"#), "nothing drawable"),
            (&svg(r#"<path d="M 50 50 L 50 50" stroke="black"/>"#), "zero-size drawing"),
            (
                &svg(r#"<line x1="0" y1="0" x2="10" y2="0" fill="none" stroke="none"/>"#),
                "neither fill nor stroke",
            ),
            (br#"<svg xmlns="http://www.w3.org/2000/svg" width="0" height="10"/>"#, "no valid size"),
            (b"<html><body/></html>", "root element is not <svg"),
        ];
        for (bytes, want) in cases {
            let err = refusal(bytes);
            assert!(err.starts_with("t.svg: ") && err.contains(want), "{want}: {err}");
        }
        let err = shape_from_svg(&svg("<circle r='1'/>"), "t", "t.svg", 0.0, 0.6).unwrap_err();
        assert!(err.to_string().contains("`width`"), "{err}");
    }

    #[test]
    fn many_small_turns_are_smoothed_not_cut() {
        // A circle flattened into 180 lines (2° each): one smooth stroke.
        let points: Vec<String> = (0..180)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / 180.0;
                format!("{},{}", 50.0 + 40.0 * a.cos(), 50.0 + 40.0 * a.sin())
            })
            .collect();
        let s = shape(&format!(r#"<polygon points="{}" stroke="black" fill="none"/>"#, points.join(" ")));
        assert_eq!(s.strokes.len(), 1);
    }
}
