//! The planner's figures (issue 2 item 6), drawn the way the paper's Figures 2–3 draw them: the
//! writing path with its numbered control points (red squares), segments coloured by state (lit
//! #FFA500, dark #555555, return #00BFFF), a numbered start dot and a direction arrow per segment;
//! beside it the trajectory's setpoints (one dot every τ, so the dots bunch where the FLS slows
//! down); below both, the setpoint speed over time, coloured by state.

use nalgebra::Point3;

use fls_core::{SegmentState, Trajectory};

use crate::svg::{colors, state_color, Anchor, Bounds, Chart, PlaneMap, Svg};
use crate::RenderError;

/// What a planner figure shows. All points are in the letter frame (x right, z up, metres), centred
/// like the trajectory (DESIGN §2).
#[derive(Debug, Clone, Copy)]
pub struct PlanFigure<'a> {
    /// The figure's title (e.g. `S — 0.4 × 0.6 m, 0.25 m/s`).
    pub title: &'a str,
    /// Control points of each stroke, letter frame (x right, z up; centred like the trajectory), metres.
    pub control_points: &'a [Vec<Point3<f64>>],
    /// Each writing-path segment's state and smoothed path (same frame).
    pub segments: &'a [(SegmentState, Vec<Point3<f64>>)],
    /// The trajectory planned from the segments.
    pub trajectory: &'a Trajectory,
}

/// Canvas and panel geometry, pixels.
const WIDTH: f64 = 1100.0;
const HEIGHT: f64 = 960.0;
const PANEL_TOP: f64 = 96.0;
const PANEL_W: f64 = 520.0;
const PANEL_H: f64 = 610.0;
const LEFT_PANEL_X: f64 = 20.0;
const RIGHT_PANEL_X: f64 = 560.0;
const STRIP_TOP: f64 = 760.0;
const STRIP_H: f64 = 140.0;

/// Two setpoints or control points closer than this are drawn as one (metres).
const SAME_POINT_M: f64 = 1e-9;

/// The planner figure as an SVG document. Every control point is drawn as one
/// `<rect class="control-point">`, every setpoint as one `<circle class="setpoint">`, every segment
/// as one `<polyline class="segment segment-{lit|dark|return}">` (classes let tests and style sheets
/// find them).
pub fn plan_svg(fig: &PlanFigure) -> String {
    let mut svg = Svg::new(WIDTH, HEIGHT, "#FFFFFF");
    let t = fig.trajectory;
    svg.text(WIDTH / 2.0, 36.0, 24.0, "#111111", Anchor::Middle, true, fig.title);
    let subtitle = format!(
        "{} segments ({} lit, {} dark, {} return) · {} setpoints at {} fps (τ = {:.1} ms) · {:.2} s, lit {:.2} s",
        fig.segments.len(),
        count(fig.segments, SegmentState::Lit),
        count(fig.segments, SegmentState::Dark),
        count(fig.segments, SegmentState::Return),
        t.setpoint_count(),
        crate::svg::tick_label(t.fps),
        t.tau_s() * 1e3,
        t.duration_s(),
        t.lit_duration_s(),
    );
    svg.text(WIDTH / 2.0, 62.0, 14.0, "#444444", Anchor::Middle, false, &subtitle);
    legend(&mut svg, 84.0);

    let PlanLayout { writing_path: left_map, trajectory: right_map, bounds } = plan_layout(fig);

    panel_frame(&mut svg, LEFT_PANEL_X, "Writing path: control points and segments", &left_map, bounds);
    panel_frame(
        &mut svg,
        RIGHT_PANEL_X,
        &format!("Trajectory: one setpoint every τ = {:.1} ms", t.tau_s() * 1e3),
        &right_map,
        bounds,
    );
    draw_writing_path(&mut svg, fig, &left_map);
    draw_setpoints(&mut svg, t, &right_map);
    draw_speed_strip(&mut svg, t);
    svg.finish()
}

/// Where a planner figure puts the letter: the pixel mapping of each of its two views.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanLayout {
    /// The left view (writing path).
    pub writing_path: PlaneMap,
    /// The right view (trajectory setpoints).
    pub trajectory: PlaneMap,
    /// The letter-frame box both views show, metres.
    pub bounds: Bounds,
}

/// The layout [`plan_svg`] draws with: one scale for both views, so the two pictures of the letter
/// can be compared point by point.
pub fn plan_layout(fig: &PlanFigure) -> PlanLayout {
    let pts: Vec<Point3<f64>> = fig
        .control_points
        .iter()
        .flatten()
        .chain(fig.segments.iter().flat_map(|(_, p)| p.iter()))
        .copied()
        .chain(fig.trajectory.all_points())
        .collect();
    let bounds = Bounds::of(pts.iter()).unwrap_or(Bounds { x0: -0.2, x1: 0.2, z0: 0.0, z1: 0.6 });
    let margin = 0.08 * (bounds.x1 - bounds.x0).max(bounds.z1 - bounds.z0).max(0.05);
    let bounds = bounds.grown(margin);
    let inset = |left: f64| (left + 46.0, PANEL_TOP + 40.0, PANEL_W - 60.0, PANEL_H - 80.0);
    let (lx, ly, lw, lh) = inset(LEFT_PANEL_X);
    let (rx, ry, rw, rh) = inset(RIGHT_PANEL_X);
    PlanLayout {
        writing_path: PlaneMap::fit(bounds, lx, ly, lw, lh),
        trajectory: PlaneMap::fit(bounds, rx, ry, rw, rh),
        bounds,
    }
}

/// The planner figure as PNG bytes: [`plan_svg`] rendered by resvg, so both show the same picture.
pub fn plan_png(fig: &PlanFigure) -> Result<Vec<u8>, RenderError> {
    crate::raster::svg_to_png(&plan_svg(fig))
}

fn count(segments: &[(SegmentState, Vec<Point3<f64>>)], state: SegmentState) -> usize {
    segments.iter().filter(|(s, _)| *s == state).count()
}

fn legend(svg: &mut Svg, y: f64) {
    let items: [(&str, &str, bool); 5] = [
        (colors::LIT, "lit", false),
        (colors::DARK, "dark", false),
        (colors::RETURN, "return", false),
        (colors::CONTROL, "control point", true),
        ("#222222", "start of segment / direction", false),
    ];
    let mut x = 215.0;
    for (color, label, square) in items {
        if square {
            svg.rect(x - 5.0, y - 9.0, 10.0, 10.0, color, None, "legend");
        } else if label.starts_with("start") {
            svg.circle(x, y - 4.0, 7.0, "#FFFFFF", Some((color, 1.5)), "legend");
        } else {
            svg.line(x - 14.0, y - 4.0, x + 14.0, y - 4.0, color, 5.0, None);
        }
        svg.text(x + 20.0, y + 1.0, 14.0, "#222222", Anchor::Start, false, label);
        // DejaVu Sans at 14 px averages about 8 px per character.
        x += 48.0 + 8.2 * label.len() as f64;
    }
}

fn panel_frame(svg: &mut Svg, left: f64, title: &str, map: &PlaneMap, bounds: Bounds) {
    svg.rect(left, PANEL_TOP, PANEL_W, PANEL_H, "#FAFAFA", Some(("#BBBBBB", 1.0)), "panel");
    svg.text(left + PANEL_W / 2.0, PANEL_TOP + 24.0, 16.0, "#222222", Anchor::Middle, true, title);
    let grid = "#E6E6E6";
    let (top, bottom) = (PANEL_TOP + 34.0, PANEL_TOP + PANEL_H - 30.0);
    for x in crate::svg::ticks(bounds.x0, bounds.x1, 5) {
        let (px, _) = map.px(&Point3::new(x, 0.0, 0.0));
        svg.line(px, top, px, bottom, grid, 1.0, None);
        svg.text(px, bottom + 16.0, 12.0, "#555555", Anchor::Middle, false, &crate::svg::tick_label(x));
    }
    for z in crate::svg::ticks(bounds.z0, bounds.z1, 6) {
        let (_, py) = map.px(&Point3::new(0.0, 0.0, z));
        svg.line(left + 40.0, py, left + PANEL_W - 10.0, py, grid, 1.0, None);
        svg.text(left + 36.0, py + 4.0, 12.0, "#555555", Anchor::End, false, &crate::svg::tick_label(z));
    }
    svg.text(left + PANEL_W - 12.0, bottom + 16.0, 12.0, "#555555", Anchor::End, false, "x (m)");
    svg.text(left + 8.0, top + 4.0, 12.0, "#555555", Anchor::Start, false, "z (m)");
}

/// Pixel points of a path.
fn px_path(map: &PlaneMap, path: &[Point3<f64>]) -> Vec<(f64, f64)> {
    path.iter().map(|p| map.px(p)).collect()
}

/// The point at `fraction` of the pixel length of a polyline and the direction there (unit, pixels).
fn point_along(path: &[(f64, f64)], fraction: f64) -> Option<((f64, f64), (f64, f64))> {
    let lengths: Vec<f64> = path.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).collect();
    let total: f64 = lengths.iter().sum();
    if total <= 1e-9 {
        return None;
    }
    let target = total * fraction;
    let mut acc = 0.0;
    for (i, len) in lengths.iter().enumerate() {
        if acc + len >= target && *len > 0.0 {
            let s = (target - acc) / len;
            let (a, b) = (path[i], path[i + 1]);
            let mid = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
            return Some((mid, ((b.0 - a.0) / len, (b.1 - a.1) / len)));
        }
        acc += len;
    }
    None
}

/// A filled arrowhead centred at `at`, pointing along the unit vector `dir`.
fn arrowhead(svg: &mut Svg, at: (f64, f64), dir: (f64, f64), size: f64, fill: &str) {
    let (dx, dy) = dir;
    let (nx, ny) = (-dy, dx);
    let tip = (at.0 + dx * size * 0.6, at.1 + dy * size * 0.6);
    let back = (at.0 - dx * size * 0.4, at.1 - dy * size * 0.4);
    let l = (back.0 + nx * size * 0.45, back.1 + ny * size * 0.45);
    let r = (back.0 - nx * size * 0.45, back.1 - ny * size * 0.45);
    svg.polygon(&[tip, l, r], fill, Some(("#222222", 1.2)), "arrow");
}

fn draw_writing_path(svg: &mut Svg, fig: &PlanFigure, map: &PlaneMap) {
    for (state, path) in fig.segments {
        let (width, dash) = match state {
            SegmentState::Lit => (6.0, None),
            SegmentState::Dark => (3.0, Some("9 6")),
            SegmentState::Return => (3.5, Some("2 6")),
        };
        let class = format!("segment segment-{}", state.as_str().to_ascii_lowercase());
        svg.polyline(&px_path(map, path), state_color(*state), width, dash, &class);
    }
    // One arrow per segment, at the place along it (half way if free) farthest from the control
    // points and the arrows already drawn, so no square hides it.
    let mut taken: Vec<(f64, f64)> = fig.control_points.iter().flatten().map(|p| map.px(p)).collect();
    taken.extend(fig.segments.iter().filter_map(|(_, p)| p.first()).map(|p| map.px(p)));
    for (state, path) in fig.segments {
        let px = px_path(map, path);
        // (place, direction, clearance in px)
        type Candidate = ((f64, f64), (f64, f64), f64);
        let mut best: Option<Candidate> = None;
        for i in 0..15 {
            // 0.5, 0.45, 0.55, 0.4, 0.6, … 0.15, 0.85
            let step = (i + 1) / 2;
            let sign = if i % 2 == 1 { -1.0 } else { 1.0 };
            let fraction = 0.5 + sign * 0.05 * step as f64;
            if let Some((at, dir)) = point_along(&px, fraction) {
                let clearance =
                    taken.iter().map(|q| (q.0 - at.0).hypot(q.1 - at.1)).fold(f64::INFINITY, f64::min);
                match best {
                    Some(b) if clearance <= b.2 + 1e-9 => {}
                    _ => best = Some((at, dir, clearance)),
                }
                if clearance > 30.0 {
                    break;
                }
            }
        }
        if let Some((at, dir, _)) = best {
            arrowhead(svg, at, dir, 18.0, state_color(*state));
            taken.push(at);
        }
    }

    // Control points, numbered 1… over all strokes; a point repeated at the same place (a stroke
    // starting where the previous ended) gets one square with both numbers, e.g. "2,3".
    let all: Vec<Point3<f64>> = fig.control_points.iter().flatten().copied().collect();
    let centroid = if all.is_empty() {
        Point3::origin()
    } else {
        Point3::from(all.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / all.len() as f64)
    };
    let mut labelled: Vec<(Point3<f64>, Vec<usize>)> = Vec::new();
    for (i, p) in all.iter().enumerate() {
        match labelled.iter_mut().find(|(q, _)| (q - p).norm() < SAME_POINT_M) {
            Some((_, numbers)) => numbers.push(i + 1),
            None => labelled.push((*p, vec![i + 1])),
        }
    }
    for p in &all {
        let (x, y) = map.px(p);
        svg.rect(x - 5.0, y - 5.0, 10.0, 10.0, colors::CONTROL, Some(("#7A0000", 1.0)), "control-point");
    }
    for (p, numbers) in &labelled {
        let (x, y) = map.px(p);
        let (cx, cy) = map.px(&centroid);
        let (mut dx, mut dy) = (x - cx, y - cy);
        let n = dx.hypot(dy);
        if n < 1e-6 {
            (dx, dy) = (0.7, -0.7);
        } else {
            (dx, dy) = (dx / n, dy / n);
        }
        let label: Vec<String> = numbers.iter().map(|n| n.to_string()).collect();
        let anchor = if dx < -0.3 {
            Anchor::End
        } else if dx > 0.3 {
            Anchor::Start
        } else {
            Anchor::Middle
        };
        svg.text_halo(
            x + dx * 20.0,
            y + dy * 20.0 + 5.0,
            14.0,
            colors::CONTROL,
            "#FFFFFF",
            anchor,
            &label.join(","),
        );
    }

    // Start dots, numbered by segment, on top so their numbers stay legible.
    for (i, (state, path)) in fig.segments.iter().enumerate() {
        if let Some(first) = path.first() {
            let (x, y) = map.px(first);
            svg.circle(x, y, 11.0, state_color(*state), Some(("#222222", 1.5)), "segment-start");
            svg.text_halo(x, y + 5.0, 13.0, "#FFFFFF", "#222222", Anchor::Middle, &(i + 1).to_string());
        }
    }
}

fn draw_setpoints(svg: &mut Svg, t: &Trajectory, map: &PlaneMap) {
    let all = t.all_points();
    svg.polyline(&px_path(map, &all), "#CCCCCC", 1.0, None, "trajectory-line");
    let first_state = t.fragments.first().map_or(SegmentState::Lit, |f| f.state);
    let (x, y) = map.px(&t.start_position);
    svg.circle(x, y, 2.4, state_color(first_state), None, "setpoint");
    for sp in t.setpoints() {
        let (x, y) = map.px(&sp.position);
        svg.circle(x, y, 2.4, state_color(sp.state), None, "setpoint");
    }
    svg.circle(x, y, 9.0, "none", Some(("#222222", 2.0)), "trajectory-start");
    svg.text_halo(x + 12.0, y - 10.0, 13.0, "#222222", "#FFFFFF", Anchor::Start, "start");
    svg.text(
        RIGHT_PANEL_X + PANEL_W / 2.0,
        PANEL_TOP + 46.0,
        12.0,
        "#555555",
        Anchor::Middle,
        false,
        "dots bunch where the FLS slows down",
    );
}

fn draw_speed_strip(svg: &mut Svg, t: &Trajectory) {
    let points: Vec<(f64, f64, SegmentState)> =
        t.setpoints().map(|sp| (sp.t_s, sp.velocity.norm(), sp.state)).collect();
    let max_speed = points.iter().map(|p| p.1).filter(|s| s.is_finite()).fold(0.0, f64::max);
    let chart = Chart {
        left: 80.0,
        top: STRIP_TOP,
        width: WIDTH - 110.0,
        height: STRIP_H,
        x_range: (0.0, t.duration_s().max(t.tau_s())),
        y_range: (0.0, (max_speed * 1.15).max(1e-3)),
    };
    svg.text(
        WIDTH / 2.0,
        STRIP_TOP - 14.0,
        16.0,
        "#222222",
        Anchor::Middle,
        true,
        &format!("Setpoint speed over time (max {:.3} m/s)", max_speed),
    );
    // A light band behind each fragment, in its state's colour, so its time span reads at a glance.
    let mut k0 = 0usize;
    for f in &t.fragments {
        let n = f.positions.len();
        let (x0, _) = chart.px(k0 as f64 * t.tau_s(), 0.0);
        let (x1, _) = chart.px((k0 + n) as f64 * t.tau_s(), 0.0);
        svg.raw(&format!(
            r#"<rect class="fragment-band" x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}" fill-opacity="0.13"/>"#,
            x0,
            chart.top,
            (x1 - x0).max(0.0),
            chart.height,
            state_color(f.state)
        ));
        k0 += n;
    }
    chart.draw_axes(svg, "time (s)", "speed (m/s)");
    // One polyline per fragment, starting at the previous fragment's last sample so the curve is
    // continuous.
    let mut prev: Option<(f64, f64)> = None;
    let mut i = 0usize;
    for f in &t.fragments {
        let mut line: Vec<(f64, f64)> = prev.into_iter().map(|(x, y)| chart.px(x, y)).collect();
        for p in &points[i..i + f.positions.len()] {
            line.push(chart.px(p.0, p.1));
            prev = Some((p.0, p.1));
        }
        svg.polyline(&line, state_color(f.state), 2.5, None, "speed");
        i += f.positions.len();
    }
}
