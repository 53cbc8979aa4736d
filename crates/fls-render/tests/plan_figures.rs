//! The planner figures (issue 2 item 6), checked by content: the SVG parses and has one marker per
//! control point and setpoint; the PNG decodes and shows each state's colour along its segments.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use fls_core::SegmentState;
use fls_render::svg::PlaneMap;
use fls_render::{plan_layout, plan_png, plan_svg, PlanFigure};
use nalgebra::Point3;

struct Case {
    trajectory: fls_core::Trajectory,
    segments: Vec<(SegmentState, Vec<Point3<f64>>)>,
    control_points: Vec<Vec<Point3<f64>>>,
}

fn case(name: &str) -> Case {
    Case {
        trajectory: common::trajectory(name),
        segments: common::segments(name),
        control_points: common::control_points(&name[..1]),
    }
}

fn figure<'a>(c: &'a Case, title: &'a str) -> PlanFigure<'a> {
    PlanFigure { title, control_points: &c.control_points, segments: &c.segments, trajectory: &c.trajectory }
}

fn near_color(px: [u8; 4], rgb: [u8; 3], tolerance: i32) -> bool {
    (0..3).all(|i| (px[i] as i32 - rgb[i] as i32).abs() <= tolerance)
}

fn pixel(pixmap: &tiny_skia::Pixmap, x: f64, y: f64) -> [u8; 4] {
    let p = pixmap.pixel(x.round() as u32, y.round() as u32).unwrap();
    [p.red(), p.green(), p.blue(), p.alpha()]
}

/// Share of points along `path` (sampled every 2 px) that have a pixel of colour `rgb` within
/// `radius` px.
fn colour_share(
    pixmap: &tiny_skia::Pixmap,
    map: &PlaneMap,
    path: &[Point3<f64>],
    rgb: [u8; 3],
    radius: i32,
) -> f64 {
    let mut hits = 0usize;
    let mut n = 0usize;
    for w in path.windows(2) {
        let (a, b) = (map.px(&w[0]), map.px(&w[1]));
        let steps = ((b.0 - a.0).hypot(b.1 - a.1) / 2.0).ceil().max(1.0) as usize;
        for s in 0..steps {
            let f = s as f64 / steps as f64;
            let (x, y) = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
            n += 1;
            let found = (-radius..=radius)
                .flat_map(|dx| (-radius..=radius).map(move |dy| (dx, dy)))
                .any(|(dx, dy)| near_color(pixel(pixmap, x + dx as f64, y + dy as f64), rgb, 40));
            hits += found as usize;
        }
    }
    hits as f64 / n.max(1) as f64
}

#[test]
fn svg_parses_and_has_one_marker_per_control_point_and_setpoint() {
    for name in
        ["S_0.4x0.6m_fps30_speed0.25", "E_0.4x0.6m_fps30_speed0.75_accel0.1", "N_0.4x0.6m_fps30_speed0.25"]
    {
        let c = case(name);
        let svg = plan_svg(&figure(&c, name));
        resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).expect("our SVG parses");
        let n_control: usize = c.control_points.iter().map(Vec::len).sum();
        assert_eq!(svg.matches(r#"class="control-point""#).count(), n_control, "{name}: control points");
        assert_eq!(
            svg.matches(r#"class="setpoint""#).count(),
            c.trajectory.setpoint_count() + 1,
            "{name}: one dot per setpoint plus the start"
        );
        assert_eq!(svg.matches(r#"class="segment-start""#).count(), c.segments.len(), "{name}: start dots");
        assert_eq!(svg.matches(r#"class="arrow""#).count(), c.segments.len(), "{name}: arrows");
        for (state, _) in &c.segments {
            let class = format!("segment segment-{}", state.as_str().to_ascii_lowercase());
            assert!(svg.contains(&class), "{name}: {class}");
        }
    }
}

#[test]
fn title_is_escaped() {
    let c = case("N_0.4x0.6m_fps30_speed0.25");
    let svg = plan_svg(&figure(&c, "N <&> \"quoted\""));
    assert!(svg.contains("N &lt;&amp;&gt; &quot;quoted&quot;"));
    resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).expect("parses");
}

#[test]
fn png_shows_each_state_colour_along_its_segments() {
    assert!(fls_render::raster::fonts_available(), "no fonts installed: apt-get install fonts-dejavu-core");
    let c = case("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let fig = figure(&c, "E");
    let png = plan_png(&fig).unwrap();
    let pixmap = fls_render::raster::decode_png(&png).unwrap();
    assert_eq!((pixmap.width(), pixmap.height()), (1100, 960));
    let layout = plan_layout(&fig);
    let lit = [0xFF, 0xA5, 0x00];
    let dark = [0x55, 0x55, 0x55];
    let ret = [0x00, 0xBF, 0xFF];
    for (state, path) in &c.segments {
        let (rgb, min_share) = match state {
            // Start dots, squares and arrows cover a little of each stroke.
            SegmentState::Lit => (lit, 0.85),
            // Dashed lines: only part of their length is painted.
            SegmentState::Dark => (dark, 0.5),
            SegmentState::Return => (ret, 0.3),
        };
        let share = colour_share(&pixmap, &layout.writing_path, path, rgb, 2);
        assert!(share >= min_share, "{state}: {share:.2} of the path shows its colour");
    }
    // The dark and return segments are not drawn in the lit colour: sample their middles, away
    // from the lit strokes they join.
    for (state, path) in c.segments.iter().filter(|(s, _)| !s.is_lit()) {
        let middle = &path[path.len() / 3..2 * path.len() / 3];
        let share = colour_share(&pixmap, &layout.writing_path, middle, lit, 1);
        assert!(share < 0.05, "{state} drawn in the lit colour: {share:.2}");
    }
    // The trajectory view has a dot at each setpoint in its state's colour.
    let mut coloured = 0usize;
    for sp in c.trajectory.setpoints() {
        let (x, y) = layout.trajectory.px(&sp.position);
        let rgb = match sp.state {
            SegmentState::Lit => lit,
            SegmentState::Dark => dark,
            SegmentState::Return => ret,
        };
        coloured += near_color(pixel(&pixmap, x, y), rgb, 50) as usize;
    }
    let share = coloured as f64 / c.trajectory.setpoint_count() as f64;
    assert!(share > 0.9, "setpoint dots in their state's colour: {share:.2}");
    // Text is drawn (the title band holds dark glyph pixels).
    let title_ink = (300..800)
        .flat_map(|x| (10..44).map(move |y| (x, y)))
        .filter(|&(x, y)| pixel(&pixmap, x as f64, y as f64)[0] < 80)
        .count();
    assert!(title_ink > 60, "title has {title_ink} ink pixels");
}

#[test]
fn control_points_are_red_squares_in_the_png() {
    let c = case("S_0.4x0.6m_fps30_speed0.25");
    let fig = figure(&c, "S");
    let pixmap = fls_render::raster::decode_png(&plan_png(&fig).unwrap()).unwrap();
    let layout = plan_layout(&fig);
    let starts: Vec<Point3<f64>> = c.segments.iter().map(|(_, p)| p[0]).collect();
    for p in c.control_points.iter().flatten() {
        // A segment's start dot is drawn over its control point.
        if starts.iter().any(|s| (s - p).norm() < 1e-6) {
            continue;
        }
        let (x, y) = layout.writing_path.px(p);
        let px = pixel(&pixmap, x, y);
        assert!(px[0] > 180 && px[1] < 60 && px[2] < 60, "control point at {p} is {px:?}");
    }
}

#[test]
fn a_figure_without_control_points_or_segments_still_draws() {
    let t = common::trajectory("O_0.4x0.6m_fps30_speed0.25");
    let fig = PlanFigure { title: "O", control_points: &[], segments: &[], trajectory: &t };
    let png = plan_png(&fig).unwrap();
    assert!(fls_render::raster::decode_png(&png).is_ok());
}
