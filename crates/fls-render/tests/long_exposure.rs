//! Long exposures and animations, checked by content against an independent rasterisation of the
//! trajectory's fragments: the lit pixels lie on the lit path (≥ 95 %), cover it (≥ 95 %), and none
//! fall on dark or return segments away from the lit strokes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use fls_core::{SegmentState, Trajectory};
use fls_render::animation::{write_gif, Animation};
use fls_render::exposure::{
    flight_light, flight_light_timed, long_exposure, trajectory_light, trajectory_light_timed,
};
use fls_render::svg::PlaneMap;
use fls_render::{AnimationOptions, LongExposureOptions, RenderError};
use nalgebra::Point3;
use tiny_skia::{LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform};

const NAMES: [&str; 8] = [
    "E_0.4x0.6m_fps30_speed0.25",
    "E_0.4x0.6m_fps30_speed0.75_accel0.1",
    "N_0.4x0.6m_fps30_speed0.25",
    "N_0.4x0.6m_fps30_speed0.75_accel0.1",
    "O_0.4x0.6m_fps30_speed0.25",
    "O_0.4x0.6m_fps30_speed0.75_accel0.1",
    "S_0.4x0.6m_fps30_speed0.25",
    "S_0.4x0.6m_fps30_speed0.75_accel0.1",
];

/// The fragments of one kind as polylines, each starting at the previous fragment's last sample
/// (the trajectory's `start_position` for the first), straight from the file's structure.
fn fragment_paths(t: &Trajectory, lit: bool) -> Vec<Vec<Point3<f64>>> {
    let mut prev = t.start_position;
    let mut out = Vec::new();
    for f in &t.fragments {
        let mut path = vec![prev];
        path.extend(f.positions.iter().copied());
        if f.state.is_lit() == lit {
            out.push(path);
        }
        prev = *f.positions.last().unwrap();
    }
    out
}

/// A 0/1 mask of polylines stroked `width_px` wide.
fn mask(w: u32, h: u32, map: &PlaneMap, paths: &[Vec<Point3<f64>>], width_px: f32) -> Vec<bool> {
    let mut pixmap = Pixmap::new(w, h).unwrap();
    let mut paint = Paint::default();
    paint.set_color_rgba8(255, 255, 255, 255);
    let stroke =
        Stroke { width: width_px, line_cap: LineCap::Round, line_join: LineJoin::Round, ..Stroke::default() };
    for path in paths {
        let mut pb = PathBuilder::new();
        let (x, y) = map.px(&path[0]);
        pb.move_to(x as f32, y as f32);
        for p in &path[1..] {
            let (x, y) = map.px(p);
            pb.line_to(x as f32, y as f32);
        }
        if let Some(p) = pb.finish() {
            pixmap.stroke_path(&p, &paint, &stroke, Transform::identity(), None);
        }
    }
    pixmap.data().chunks_exact(4).map(|px| px[3] > 0).collect()
}

/// Lit = brighter than 60 in some channel (on black).
fn lit_pixels(pixmap: &Pixmap) -> Vec<bool> {
    pixmap.data().chunks_exact(4).map(|px| px[0].max(px[1]).max(px[2]) > 60).collect()
}

struct Overlap {
    precision: f64,
    recall: f64,
    on_dark: usize,
}

fn overlap(t: &Trajectory, exposure: &Pixmap, map: &PlaneMap, opts: &LongExposureOptions) -> Overlap {
    let (w, h) = (exposure.width(), exposure.height());
    let lit = lit_pixels(exposure);
    let lit_paths = fragment_paths(t, true);
    let dark_paths = fragment_paths(t, false);
    let lit_wide = mask(w, h, map, &lit_paths, opts.glow_width_px as f32 + 2.0);
    let lit_core = mask(w, h, map, &lit_paths, opts.core_width_px as f32);
    let near_lit = mask(w, h, map, &lit_paths, opts.glow_width_px as f32 + 6.0);
    let dark_core = mask(w, h, map, &dark_paths, opts.core_width_px as f32 * 2.0);
    let n_lit = lit.iter().filter(|v| **v).count();
    let inside = lit.iter().zip(&lit_wide).filter(|(l, m)| **l && **m).count();
    let n_core = lit_core.iter().filter(|v| **v).count();
    let covered = lit.iter().zip(&lit_core).filter(|(l, m)| **l && **m).count();
    let on_dark = (0..lit.len()).filter(|&i| lit[i] && dark_core[i] && !near_lit[i]).count();
    Overlap { precision: inside as f64 / n_lit as f64, recall: covered as f64 / n_core as f64, on_dark }
}

#[test]
fn long_exposure_of_each_golden_trajectory_lies_on_its_lit_path() {
    let opts = LongExposureOptions::default();
    for name in NAMES {
        let t = common::trajectory(name);
        let exposure = long_exposure(&trajectory_light(&t), &opts).unwrap();
        let o = overlap(&t, &exposure.pixmap, &exposure.map, &opts);
        println!("{name}: precision {:.4}, recall {:.4}, on dark {}", o.precision, o.recall, o.on_dark);
        assert!(o.precision >= 0.95, "{name}: only {:.3} of the lit pixels lie on the lit path", o.precision);
        assert!(o.recall >= 0.95, "{name}: the exposure covers only {:.3} of the lit path", o.recall);
        assert_eq!(o.on_dark, 0, "{name}: {} lit pixels on dark/return segments", o.on_dark);
    }
}

#[test]
fn dark_and_return_segments_leave_no_light() {
    // E has a long dark diagonal and a return far from its strokes: sample their middles.
    let t = common::trajectory("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let opts = LongExposureOptions::default();
    let exposure = long_exposure(&trajectory_light(&t), &opts).unwrap();
    for f in t.fragments.iter().filter(|f| !f.state.is_lit()) {
        let n = f.positions.len();
        for p in &f.positions[n / 3..2 * n / 3] {
            let (x, y) = exposure.map.px(p);
            let px = exposure.pixmap.pixel(x as u32, y as u32).unwrap();
            assert!(px.red() < 10 && px.green() < 10, "{} at {p}: {px:?}", f.state);
        }
    }
    assert!(t.fragments.iter().any(|f| f.state == SegmentState::Dark));
}

#[test]
fn long_exposure_of_a_flight_follows_its_led() {
    let t = common::trajectory("N_0.4x0.6m_fps30_speed0.75_accel0.1");
    let rows = common::synthetic_flight(&t, 3, 0.004);
    let opts = LongExposureOptions::default();
    let light = flight_light(&rows, Some(1));
    assert_eq!(light.len(), rows.iter().filter(|r| r.pass == 1).count());
    let exposure = long_exposure(&light, &opts).unwrap();
    // The flown lit path: each step that ends at a row with the LED on.
    let mut lit_paths = Vec::new();
    let mut dark_paths = Vec::new();
    for w in light.windows(2) {
        if w[1].1 {
            lit_paths.push(vec![w[0].0, w[1].0]);
        } else {
            dark_paths.push(vec![w[0].0, w[1].0]);
        }
    }
    let (w, h) = (opts.width_px, opts.height_px);
    let lit = lit_pixels(&exposure.pixmap);
    let wide = mask(w, h, &exposure.map, &lit_paths, opts.glow_width_px as f32 + 2.0);
    let near = mask(w, h, &exposure.map, &lit_paths, opts.glow_width_px as f32 + 6.0);
    let dark = mask(w, h, &exposure.map, &dark_paths, opts.core_width_px as f32);
    let n_lit = lit.iter().filter(|v| **v).count();
    let inside = lit.iter().zip(&wide).filter(|(l, m)| **l && **m).count();
    assert!(inside as f64 / n_lit as f64 >= 0.95);
    assert_eq!((0..lit.len()).filter(|&i| lit[i] && dark[i] && !near[i]).count(), 0);
    // All passes together are also one picture.
    assert!(long_exposure(&flight_light(&rows, None), &opts).is_ok());
}

#[test]
fn bad_options_and_empty_inputs_are_named() {
    let t = common::trajectory("N_0.4x0.6m_fps30_speed0.25");
    let light = trajectory_light(&t);
    let bad = LongExposureOptions { width_px: 3, ..LongExposureOptions::default() };
    let err = long_exposure(&light, &bad).unwrap_err();
    assert!(matches!(&err, RenderError::InvalidOption { field, .. } if field == "width_px"), "{err}");
    assert!(err.is_bad_input());
    let bad = LongExposureOptions { glow_width_px: 1.0, ..LongExposureOptions::default() };
    assert!(long_exposure(&light, &bad).unwrap_err().to_string().contains("glow_width_px"));
    let bad = LongExposureOptions { glow_strength: f64::NAN, ..LongExposureOptions::default() };
    assert!(long_exposure(&light, &bad).unwrap_err().to_string().contains("glow_strength"));
    let all_dark: Vec<_> = light.iter().map(|(p, _)| (*p, false)).collect();
    assert!(matches!(
        long_exposure(&all_dark, &LongExposureOptions::default()),
        Err(RenderError::Empty { .. })
    ));
    assert!(matches!(long_exposure(&[], &LongExposureOptions::default()), Err(RenderError::Empty { .. })));
    let nan = vec![(Point3::new(f64::NAN, 0.0, 0.0), true)];
    assert!(long_exposure(&nan, &LongExposureOptions::default())
        .unwrap_err()
        .to_string()
        .contains("points[0]"));
}

#[test]
fn gif_has_true_timing_and_the_trail_grows() {
    let t = common::trajectory("N_0.4x0.6m_fps30_speed0.75_accel0.1");
    let samples = trajectory_light_timed(&t);
    let opts = AnimationOptions {
        exposure: LongExposureOptions {
            width_px: 120,
            height_px: 160,
            margin_px: 10.0,
            core_width_px: 2.0,
            glow_width_px: 8.0,
            ..LongExposureOptions::default()
        },
        fps: 5.0,
        trail_s: 60.0,
        show_dark_head: true,
    };
    let mut bytes = Vec::new();
    write_gif(&samples, &opts, &mut bytes).unwrap();
    let mut decoder = gif::DecodeOptions::new();
    decoder.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = decoder.read_info(bytes.as_slice()).unwrap();
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 20, "5 fps = 20 centiseconds per frame");
        frames.push(frame.buffer.to_vec());
    }
    let expected = (t.duration_s() * 5.0).ceil() as usize + 1;
    assert_eq!(frames.len(), expected);
    let lit_count = |rgba: &[u8]| rgba.chunks_exact(4).filter(|px| px[0] > 60).count();
    let first = lit_count(&frames[0]);
    let middle = lit_count(&frames[frames.len() / 2]);
    let last = lit_count(&frames[frames.len() - 1]);
    assert!(first < middle && middle < last, "trail grows: {first} < {middle} < {last}");
    // The last frame (a long trail) lies on the lit path like the long exposure does.
    let anim = Animation::new(&samples, &opts).unwrap();
    let lit_paths = fragment_paths(&t, true);
    let wide = mask(120, 160, &anim.map(), &lit_paths, opts.exposure.glow_width_px as f32 * 1.6 + 2.0);
    let lit: Vec<bool> = frames[frames.len() - 1].chunks_exact(4).map(|px| px[0] > 60).collect();
    let inside = lit.iter().zip(&wide).filter(|(l, m)| **l && **m).count();
    assert!(inside as f64 / last as f64 >= 0.95, "{inside}/{last}");
}

#[test]
fn animation_refuses_bad_samples() {
    let p = Point3::new(0.0, 0.0, 0.0);
    let opts = AnimationOptions::default();
    assert!(matches!(Animation::new(&[(0.0, p, true)], &opts), Err(RenderError::Empty { .. })));
    let err = Animation::new(&[(1.0, p, true), (0.5, p, true)], &opts).unwrap_err().to_string();
    assert!(err.contains("samples[1].t_s"), "{err}");
    let bad = AnimationOptions { fps: 0.0, ..AnimationOptions::default() };
    assert!(Animation::new(&[(0.0, p, true), (1.0, p, true)], &bad).unwrap_err().to_string().contains("fps"));
    let bad = AnimationOptions { trail_s: -1.0, ..AnimationOptions::default() };
    assert!(Animation::new(&[(0.0, p, true), (1.0, p, true)], &bad)
        .unwrap_err()
        .to_string()
        .contains("trail_s"));
}

#[test]
fn flight_light_keeps_only_the_chosen_pass() {
    let t = common::trajectory("S_0.4x0.6m_fps30_speed0.25");
    let rows = common::synthetic_flight(&t, 2, 0.0);
    let one = flight_light_timed(&rows, Some(2));
    assert!(!one.is_empty());
    assert!(one.iter().all(|(time, _, _)| *time > t.duration_s()));
    assert_eq!(flight_light_timed(&rows, None).len(), rows.iter().filter(|r| r.pass > 0).count());
}

#[test]
fn apng_has_one_frame_per_step_with_exact_delays() {
    let t = common::trajectory("S_0.4x0.6m_fps30_speed0.25");
    let samples = trajectory_light_timed(&t);
    let opts = AnimationOptions {
        exposure: LongExposureOptions {
            width_px: 60,
            height_px: 80,
            margin_px: 5.0,
            core_width_px: 2.0,
            glow_width_px: 6.0,
            ..LongExposureOptions::default()
        },
        fps: 4.0,
        ..AnimationOptions::default()
    };
    let mut bytes = Vec::new();
    fls_render::animation::write_apng(&samples, &opts, &mut bytes).unwrap();
    let decoder = png::Decoder::new(bytes.as_slice());
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    let control = info.animation_control().unwrap();
    assert_eq!(control.num_frames as usize, (t.duration_s() * 4.0).ceil() as usize + 1);
    let fc = info.frame_control().unwrap();
    assert_eq!((fc.delay_num, fc.delay_den), (1, 4));
}

#[test]
fn a_picture_keeps_its_margin_inside_and_a_glow_no_wider_than_the_core_is_off() {
    let default = LongExposureOptions::picture(480, 640, 4.0, 22.0, 0.5);
    assert_eq!(default, LongExposureOptions::default());
    let small = LongExposureOptions::picture(120, 160, 2.0, 8.0, 0.5);
    assert_eq!(small.margin_px, 15.0);
    assert!(small.validate().is_ok());
    let no_glow = LongExposureOptions::picture(480, 640, 4.0, 3.0, 0.5);
    assert_eq!((no_glow.glow_width_px, no_glow.glow_strength), (4.0, 0.0));
    assert!(no_glow.validate().is_ok());
}
