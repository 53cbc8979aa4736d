//! The flight pictures of `fls illuminate`, checked by content.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use fls_core::flight_log::Phase;
use fls_render::flight::{
    error_over_time_chart, error_over_time_svg, flight_over_plan_layout, flight_over_plan_svg, PASS_COLORS,
};
use fls_render::raster::{decode_png, parse_hex_color};
use fls_render::{error_over_time_png, flight_over_plan_png, RenderError};

fn has_colour_near(pixmap: &tiny_skia::Pixmap, x: f64, y: f64, rgb: [u8; 3], radius: i32) -> bool {
    (-radius..=radius).flat_map(|dx| (-radius..=radius).map(move |dy| (dx, dy))).any(|(dx, dy)| {
        let (px, py) = ((x.round() as i32 + dx) as u32, (y.round() as i32 + dy) as u32);
        pixmap.pixel(px, py).is_some_and(|p| {
            (p.red() as i32 - rgb[0] as i32).abs() < 50
                && (p.green() as i32 - rgb[1] as i32).abs() < 50
                && (p.blue() as i32 - rgb[2] as i32).abs() < 50
        })
    })
}

#[test]
fn flown_path_is_drawn_over_the_intended_one() {
    let t = common::trajectory("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let rows = common::synthetic_flight(&t, 3, 0.01);
    let svg = flight_over_plan_svg(&t, &rows, "E").unwrap();
    resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).unwrap();
    assert_eq!(svg.matches(r#"class="flown""#).count(), 3, "one polyline per pass");
    assert_eq!(svg.matches("class=\"intended ").count(), t.fragments.len());
    let pixmap = decode_png(&flight_over_plan_png(&t, &rows, "E").unwrap()).unwrap();
    let map = flight_over_plan_layout(&t, &rows);
    // The last pass is drawn last: its colour shows along its path.
    let last = parse_hex_color(PASS_COLORS[2]).unwrap();
    let flown: Vec<_> = rows.iter().filter(|r| r.phase == Phase::Trajectory && r.pass == 3).collect();
    let hits = flown.iter().step_by(10).filter(|r| {
        let (x, y) = map.px(&r.position());
        has_colour_near(&pixmap, x, y, last, 1)
    });
    let share = hits.count() as f64 / flown.iter().step_by(10).count() as f64;
    assert!(share > 0.9, "pass 3 colour along its path: {share:.2}");
    // The intended lit strokes show in the lit colour next to it.
    let lit = parse_hex_color("#FFA500").unwrap();
    let lit_points = t.lit_points();
    let hits = lit_points.iter().filter(|p| {
        let (x, y) = map.px(p);
        has_colour_near(&pixmap, x, y, lit, 3)
    });
    assert!(hits.count() as f64 / lit_points.len() as f64 > 0.9);
}

#[test]
fn a_log_without_trajectory_rows_is_refused() {
    let t = common::trajectory("N_0.4x0.6m_fps30_speed0.25");
    let rows: Vec<_> =
        common::synthetic_flight(&t, 1, 0.0).into_iter().filter(|r| r.phase != Phase::Trajectory).collect();
    let err = flight_over_plan_png(&t, &rows, "N").unwrap_err();
    assert!(matches!(err, RenderError::Empty { .. }), "{err}");
    assert!(err.is_bad_input());
}

#[test]
fn error_over_time_draws_the_samples_and_their_mean() {
    let samples: Vec<(f64, f64)> =
        (0..500).map(|i| (i as f64 * 0.02, 20.0 + 10.0 * (i as f64 * 0.05).sin())).collect();
    let svg = error_over_time_svg(&samples, "error").unwrap();
    resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).unwrap();
    assert!(svg.contains("mean 20."), "mean label");
    let pixmap = decode_png(&error_over_time_png(&samples, "error").unwrap()).unwrap();
    let chart = error_over_time_chart(&samples);
    let red = parse_hex_color("#D03030").unwrap();
    let hits = samples.iter().step_by(5).filter(|(t, e)| {
        let (x, y) = chart.px(*t, *e);
        has_colour_near(&pixmap, x, y, red, 2)
    });
    assert!(hits.count() >= 95, "the error curve runs through its samples");
    assert!(matches!(error_over_time_png(&[], "e"), Err(RenderError::Empty { .. })));
    assert!(matches!(error_over_time_png(&[(f64::NAN, 1.0)], "e"), Err(RenderError::Empty { .. })));
}
