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
mod tests;
