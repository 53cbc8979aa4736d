//! Property tests on hostile input: random frames (black, white, noise, many blobs, one blob,
//! odd sizes) and random camera configs and settings. The localizer must never panic, never mark
//! a pose valid that holds a NaN or infinity, and bound its work on flooded frames.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use fls_vision::render::{render, RenderParams};
use fls_vision::{
    AttitudePrior, BlobParams, CameraConfig, CameraModel, GrayView, Localizer, LocalizerParams, Method, Pose,
};
use nalgebra::{Point2, Point3};
use proptest::prelude::*;

fn config(cam: CameraModel, marker: [[f64; 2]; 4]) -> CameraConfig {
    CameraConfig {
        camera: cam,
        marker_points_m: marker.iter().map(|p| Point3::new(p[0], p[1], 0.0)).collect(),
        map: None,
    }
}

fn any_camera() -> impl Strategy<Value = CameraModel> {
    (1.0..3000.0f64, 0.5..2.0f64, -50.0..700.0f64, -50.0..500.0f64, prop::array::uniform5(-2.0..2.0f64))
        .prop_map(|(f, a, cx, cy, dist)| CameraModel { fx: f, fy: f * a, skew: 0.0, cx, cy, dist })
}

fn any_marker() -> impl Strategy<Value = [[f64; 2]; 4]> {
    prop::array::uniform4(prop::array::uniform2(-0.5..0.5f64))
}

#[derive(Debug, Clone)]
enum Kind {
    Black,
    White,
    Noise(u64),
    Spots(Vec<(f64, f64, f64)>),
}

fn frame_kind() -> impl Strategy<Value = Kind> {
    prop_oneof![
        Just(Kind::Black),
        Just(Kind::White),
        any::<u64>().prop_map(Kind::Noise),
        prop::collection::vec((0.0..80.0f64, 0.0..60.0f64, 0.2..4.0f64), 1..40).prop_map(Kind::Spots),
    ]
}

fn make_frame(kind: &Kind, w: usize, h: usize) -> Vec<u8> {
    match kind {
        Kind::Black => vec![0; w * h],
        Kind::White => vec![255; w * h],
        Kind::Noise(seed) => {
            let mut s = *seed;
            (0..w * h)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    (s >> 56) as u8
                })
                .collect()
        }
        Kind::Spots(spots) => {
            let mut img = vec![8u8; w * h];
            for y in 0..h {
                for x in 0..w {
                    let mut v = 8.0;
                    for &(cx, cy, s) in spots {
                        let d2 = (x as f64 - cx * w as f64 / 80.0).powi(2)
                            + (y as f64 - cy * h as f64 / 60.0).powi(2);
                        v += 900.0 * (-d2 / (2.0 * s * s)).exp();
                    }
                    img[y * w + x] = v.min(255.0) as u8;
                }
            }
            img
        }
    }
}

fn check(out: &fls_vision::LocalizerOutput) -> Result<(), TestCaseError> {
    if out.is_valid() {
        let p = out.pose.unwrap();
        prop_assert!(p.is_finite());
        let c = p.camera_position_m();
        prop_assert!(c.iter().all(|v| v.is_finite()));
        let (r, pi, y) = p.camera_rpy_rad();
        prop_assert!(r.is_finite() && pi.is_finite() && y.is_finite());
        prop_assert!(out.reprojection_px.is_some_and(f64::is_finite));
    } else {
        prop_assert!(out.pose.is_none());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, .. ProptestConfig::default() })]

    #[test]
    fn random_frames_and_configs_never_panic_nor_give_a_non_finite_valid_pose(
        kind in frame_kind(),
        w in 0usize..90,
        h in 0usize..70,
        cam in any_camera(),
        marker in any_marker(),
        threshold in any::<u8>(),
        max_blobs in 1usize..20,
        max_runs in 1usize..500,
        prior in prop::option::of((-1.5..1.5f64, -1.5..1.5f64)),
    ) {
        let img = make_frame(&kind, w, h);
        let view = GrayView::new(&img, w, h).unwrap();
        let cfg = config(cam, marker);
        let blobs = BlobParams { threshold, max_blobs, max_runs, ..BlobParams::default() };
        for method in [Method::Fls, Method::Reference] {
            let params = LocalizerParams { method, blobs, ..LocalizerParams::default() };
            let Ok(mut loc) = Localizer::new(&cfg, params) else { continue };
            let prior = prior.map(|(r, p)| AttitudePrior { roll_rad: r, pitch_rad: p });
            check(&loc.process(&view, prior))?;
            check(&loc.process(&view, None))?;
        }
    }

    #[test]
    fn rendered_marker_with_random_pose_and_camera_never_panics(
        x in -0.5..0.5f64, y in -0.5..0.5f64, h in 0.05..5.0f64,
        roll in -1.0..1.0f64, pitch in -1.0..1.0f64, yaw in -3.2..3.2f64,
        cam in any_camera(), marker in any_marker(),
        sigma in 0.3..3.0f64, seed in any::<u64>(),
    ) {
        let cfg = config(cam, marker);
        let pose = Pose::from_camera(Point3::new(x, y, -h), roll, pitch, yaw);
        let params = RenderParams { sigma_px: sigma, ..RenderParams::default() };
        let frame = render(&cfg, &pose, &params, 96, 72, seed);
        let Ok(mut loc) = Localizer::new(&cfg, LocalizerParams::default()) else { return Ok(()) };
        check(&loc.process(&frame.view(), Some(AttitudePrior { roll_rad: roll, pitch_rad: pitch })))?;
        check(&loc.process(&frame.view(), None))?;
    }

    #[test]
    fn camera_config_parser_never_panics(text in ".{0,200}") {
        let _ = CameraConfig::from_json_str(&text, "fuzz");
    }

    #[test]
    fn camera_config_json_with_random_numbers_never_panics(
        k in prop::array::uniform9(-1e3..1e3f64), d in prop::collection::vec(-10.0..10.0f64, 0..7),
        m in prop::collection::vec(prop::array::uniform3(-1.0..1.0f64), 0..6),
    ) {
        let text = serde_json::json!({
            "camera_matrix": [[k[0], k[1], k[2]], [k[3], k[4], k[5]], [k[6], k[7], k[8]]],
            "dist_coeffs": d, "marker_points": m,
        }).to_string();
        let _ = CameraConfig::from_json_str(&text, "fuzz");
    }
}

#[test]
fn flooded_vga_frame_is_rejected_quickly() {
    // Regression guard for the 120 Hz loop: a noise frame with half its pixels above threshold must
    // stop at the run cap instead of building tens of thousands of components.
    let img = make_frame(&Kind::Noise(7), 640, 480);
    let view = GrayView::new(&img, 640, 480).unwrap();
    let cfg = config(
        CameraModel::pinhole(600.0, 600.0, 320.0, 240.0),
        [[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]],
    );
    let mut loc = Localizer::new(&cfg, LocalizerParams::default()).unwrap();
    let t = std::time::Instant::now();
    let out = loc.process(&view, None);
    assert_eq!(out.status, fls_vision::Status::Flooded);
    // Generous bound for an unoptimized test build on a shared machine.
    assert!(t.elapsed().as_millis() < 200, "{:?}", t.elapsed());
}

#[test]
fn renderer_round_trip_and_decoy_rejection() {
    let cfg =
        CameraConfig::from_json_str(include_str!("fixtures/innomaker_gs_camera_config.json"), "innomaker")
            .unwrap();
    let truth = Pose::from_camera(Point3::new(0.12, -0.08, -1.3), 0.05, -0.04, 1.0);
    let params = RenderParams::default();
    let frame = render(&cfg, &truth, &params, 640, 480, 3);
    assert_eq!(frame, render(&cfg, &truth, &params, 640, 480, 3), "seeded: same frame");
    let mut loc = Localizer::new(&cfg, LocalizerParams::default()).unwrap();
    let out = loc.process(&frame.view(), Some(AttitudePrior { roll_rad: 0.05, pitch_rad: -0.04 }));
    let p = out.pose.expect("valid").camera_position_m();
    let e = (0..4)
        .map(|k| {
            let r = nalgebra::Rotation3::from_axis_angle(
                &nalgebra::Vector3::z_axis(),
                k as f64 * std::f64::consts::FRAC_PI_2,
            );
            (p.coords - r * truth.camera_position_m().coords).norm()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(e < 0.005, "{e}");
    // Decoy: hide one LED by moving it off-image and put a foreign spot near where it was.
    let px = fls_vision::render::led_pixels(&cfg, &truth);
    let missing = px[2].unwrap();
    let mut cfg3 = cfg.clone();
    cfg3.marker_points_m[2] = Point3::new(100.0, 100.0, 0.0);
    let decoy =
        RenderParams { distractors_px: vec![Point2::new(missing.x + 4.0, missing.y - 3.0)], ..params };
    let frame = render(&cfg3, &truth, &decoy, 640, 480, 4);
    let out = loc.process(&frame.view(), None);
    assert!(!out.is_valid(), "{:?}", out.status);
    assert_eq!(out.blob_count, 4);
}

/// Full-frame 8-connected labelling by flood fill: the slow, obvious oracle for the detector's
/// half-row pass.
fn naive_blobs(img: &[u8], w: usize, h: usize, p: &BlobParams) -> Vec<(u32, f64)> {
    use fls_vision::contours::outer_border_moments;
    let mut seen = vec![false; w * h];
    let mut out = Vec::new();
    for y0 in 0..h {
        for x0 in 0..w {
            if seen[y0 * w + x0] || img[y0 * w + x0] <= p.threshold {
                continue;
            }
            let (mut n, mut xmin, mut xmax, mut ymin, mut ymax) = (0u32, x0, x0, y0, y0);
            let mut stack = vec![(x0, y0)];
            seen[y0 * w + x0] = true;
            while let Some((x, y)) = stack.pop() {
                n += 1;
                (xmin, xmax, ymin, ymax) = (xmin.min(x), xmax.max(x), ymin.min(y), ymax.max(y));
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                        if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                            continue;
                        }
                        let i = ny as usize * w + nx as usize;
                        if !seen[i] && img[i] > p.threshold {
                            seen[i] = true;
                            stack.push((nx as usize, ny as usize));
                        }
                    }
                }
            }
            let m = p.border_margin_px;
            if xmin < m
                || ymin < m
                || xmax + m >= w
                || ymax + m >= h
                || f64::from(n) <= p.min_polygon_area_px2
            {
                continue;
            }
            let fg = |x: isize, y: isize| {
                x >= 0
                    && y >= 0
                    && (x as usize) < w
                    && (y as usize) < h
                    && img[y as usize * w + x as usize] > p.threshold
            };
            let area = outer_border_moments(fg, (x0 as isize, y0 as isize), 1 << 20).area();
            if area > p.min_polygon_area_px2 {
                out.push((n, area));
            }
        }
    }
    out.sort_by(|a, b| a.partial_cmp(b).unwrap());
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, .. ProptestConfig::default() })]

    #[test]
    fn half_row_pass_finds_the_same_blobs_as_a_full_scan(
        spots in prop::collection::vec((0.0..80.0f64, 0.0..60.0f64, 0.2..3.0f64), 0..12),
        w in 8usize..90, h in 8usize..70, threshold in 150u8..250,
        speckle_seed in any::<u64>(), speckle_density in 0u8..80,
    ) {
        // Round spots plus random speckle, which makes irregular, thin and one-row components.
        let mut img = make_frame(&Kind::Spots(spots), w, h);
        let noise = make_frame(&Kind::Noise(speckle_seed), w, h);
        for (p, n) in img.iter_mut().zip(&noise) {
            if *n < speckle_density {
                *p = 255;
            }
        }
        let params = BlobParams { threshold, max_blobs: 4096, ..BlobParams::default() };
        let mut det = fls_vision::BlobDetector::new(params).unwrap();
        let view = GrayView::new(&img, w, h).unwrap();
        prop_assert_eq!(det.detect(&view), fls_vision::Detection::Ok);
        let mut got: Vec<(u32, f64)> = det.blobs().iter().map(|b| (b.pixels, b.polygon_area_px2)).collect();
        got.sort_by(|a, b| a.partial_cmp(b).unwrap());
        prop_assert_eq!(got, naive_blobs(&img, w, h, &params));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn fast_reference_tracing_equals_the_plain_one_across_frames(
        frames in prop::collection::vec((prop::collection::vec((0.0..80.0f64, 0.0..60.0f64, 0.2..3.0f64), 0..8), any::<u64>(), 0u8..60), 1..4),
        w in 1usize..90, h in 1usize..70, threshold in 150u8..250,
    ) {
        use fls_vision::contours::BorderTracer;
        let mut fast = BorderTracer::new();
        let mut plain = BorderTracer::new();
        for (spots, seed, density) in frames {
            let mut img = make_frame(&Kind::Spots(spots), w, h);
            for (p, n) in img.iter_mut().zip(&make_frame(&Kind::Noise(seed), w, h)) {
                if *n < density {
                    *p = 255;
                }
            }
            let view = GrayView::new(&img, w, h).unwrap();
            let (a, ca) = fast.trace_frame(&view, threshold, 4096);
            let a = a.to_vec();
            let (b, cb) = plain.trace(w, h, |x, y| img[y * w + x] > threshold, 4096);
            prop_assert_eq!(ca, cb);
            prop_assert_eq!(a, b.to_vec());
        }
    }
}
