//! Tests of the SVG drawing source.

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
    let (x0, x1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.x), b.max(p.x)));
    let (z0, z1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.z), b.max(p.z)));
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
    let s = shape(r#"<path d="M 10 90 C 10 10, 90 10, 90 50 S 50 90, 50 50" stroke="black" fill="none"/>"#);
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
