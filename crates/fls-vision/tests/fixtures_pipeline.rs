//! The localizer on frames of the reference data set (`tests/fixtures/`, see its README): which
//! frames are accepted, how accurate the poses are, and that `Method::Reference` reproduces
//! OpenCV's original pipeline (blobs, acceptance and positions).

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use fls_vision::source::load_gray;
use fls_vision::{AttitudePrior, CameraConfig, Localizer, LocalizerParams, Method, Status};
use nalgebra::{Point3, Vector3};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn json(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir().join(name)).unwrap()).unwrap()
}

fn config() -> CameraConfig {
    CameraConfig::load(&dir().join("innomaker_gs_camera_config.json")).unwrap()
}

fn v3(v: &Value) -> Vector3<f64> {
    Vector3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap())
}

/// Camera position error against the nearest of the 4 symmetric copies of the truth (the
/// data set's rule for a square marker of identical LEDs).
fn sym_err(p: Point3<f64>, truth: Vector3<f64>) -> f64 {
    (0..4)
        .map(|k| {
            let r = nalgebra::Rotation3::from_axis_angle(
                &Vector3::z_axis(),
                k as f64 * std::f64::consts::FRAC_PI_2,
            );
            (p.coords - r * truth).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn fls_method_accepts_exactly_the_localizable_frames_and_is_accurate() {
    let gt = json("ground_truth.json");
    let cfg = config();
    let mut loc = Localizer::new(&cfg, LocalizerParams::default()).unwrap();
    // The prior below is the truth, so take it as exact (no MAP fusion with the image's tilt).
    let mut exact =
        Localizer::new(&cfg, LocalizerParams { attitude_sigma_rad: None, ..LocalizerParams::default() })
            .unwrap();
    let mut errs = Vec::new();
    let mut errs_prior = Vec::new();
    for f in gt["frames"].as_array().unwrap() {
        let name = f["file"].as_str().unwrap();
        let frame = load_gray(&dir().join("frames").join(name)).unwrap();
        let expect = f["expect_valid"].as_bool().unwrap();
        loc.reset();
        let out = loc.process(&frame.view(), None);
        assert_eq!(out.is_valid(), expect, "{name} ({}) {:?}", f["scenario"], out.status);
        let rpy = &f["roll_pitch_yaw_deg"];
        let prior = AttitudePrior {
            roll_rad: rpy[0].as_f64().unwrap().to_radians(),
            pitch_rad: rpy[1].as_f64().unwrap().to_radians(),
        };
        exact.reset();
        let out_p = exact.process(&frame.view(), Some(prior));
        assert_eq!(out_p.is_valid(), expect, "{name} with prior {:?}", out_p.status);
        if f["scenario"] == "decoy" {
            assert!(matches!(out.status, Status::Inconsistent { .. }), "{name}: {:?}", out.status);
        }
        if expect {
            let truth = v3(&f["camera_position_m"]);
            errs.push(sym_err(out.pose.unwrap().camera_position_m(), truth));
            errs_prior.push(sym_err(out_p.pose.unwrap().camera_position_m(), truth));
            assert!(out.reprojection_px.unwrap() < 0.1, "{name}: {:?}", out.reprojection_px);
            assert!(out.yaw_ambiguous || out.pose.is_some());
        }
    }
    errs.sort_by(f64::total_cmp);
    errs_prior.sort_by(f64::total_cmp);
    // Six localizable frames: the median of the public set is ~8 mm without a prior; with the
    // exact roll/pitch every frame is within a few mm (tvec-level accuracy).
    assert!(errs[errs.len() / 2] < 0.03, "median error without prior {:?}", errs);
    assert!(errs_prior.last().unwrap() < &0.01, "errors with exact prior {:?}", errs_prior);
}

#[test]
fn reference_method_reproduces_opencv_blobs_acceptance_and_positions() {
    let re = json("reference_estimates.json");
    let cfg = config();
    let params = LocalizerParams { method: Method::Reference, ..LocalizerParams::default() };
    let mut loc = Localizer::new(&cfg, params).unwrap();
    for f in re["frames"].as_array().unwrap() {
        let name = f["file"].as_str().unwrap();
        let frame = load_gray(&dir().join("frames").join(name)).unwrap();
        let want = &f["orig: int + AP3P"];
        let out = loc.process(&frame.view(), None);
        assert_eq!(out.is_valid(), want["ok"].as_bool().unwrap(), "{name}: {:?}", out.status);
        assert_eq!(out.blob_count, f["n_blobs"].as_u64().unwrap() as usize, "{name}");
        if out.is_valid() {
            let p = out.pose.unwrap().camera_position_m();
            let d = (p.coords - v3(&want["position_m"])).norm();
            assert!(d < 1e-3, "{name}: {d} m from OpenCV");
        }
    }
}

#[test]
fn contour_polygon_moments_match_opencv() {
    // The kept blobs (m00 > 3) with their polygon areas and float centroids, as cv2.moments gave.
    use fls_vision::contours::BorderTracer;
    let re = json("reference_estimates.json");
    let mut tracer = BorderTracer::new();
    for f in re["frames"].as_array().unwrap() {
        let name = f["file"].as_str().unwrap();
        let frame = load_gray(&dir().join("frames").join(name)).unwrap();
        let v = frame.view();
        let (moments, _) = tracer.trace(v.width(), v.height(), |x, y| v.row(y)[x] > 204, 4096);
        let mut got: Vec<(f64, f64, f64)> = moments
            .iter()
            .filter(|m| m.area() > 3.0)
            .map(|m| {
                let c = m.centroid().unwrap();
                (m.area(), c.0, c.1)
            })
            .collect();
        let mut want: Vec<(f64, f64, f64)> = f["blobs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| (b["m00"].as_f64().unwrap(), b["cx"].as_f64().unwrap(), b["cy"].as_f64().unwrap()))
            .collect();
        got.sort_by(|a, b| a.1.total_cmp(&b.1));
        want.sort_by(|a, b| a.1.total_cmp(&b.1));
        assert_eq!(got.len(), want.len(), "{name}");
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.0, w.0, "{name} area");
            assert!((g.1 - w.1).abs() < 1e-5 && (g.2 - w.2).abs() < 1e-5, "{name}: {g:?} vs {w:?}");
        }
    }
}

#[test]
fn pgm_and_png_decode_to_the_same_pixels() {
    let a = load_gray(&dir().join("frame_0000.pgm")).unwrap();
    let b = load_gray(&dir().join("frames/frame_0000.png")).unwrap();
    assert_eq!((a.width, a.height), (640, 480));
    assert_eq!(a, b);
}

#[test]
fn all_reference_camera_configs_load() {
    for name in [
        "innomaker_gs_camera_config.json",
        "dfrobot_gs_camera_config.json",
        "dfrobot_gs_800p_camera_config.json",
        "rpi3_wide_camera_config.json",
    ] {
        let c = CameraConfig::load(&dir().join(name)).unwrap();
        assert_eq!(c.marker_points_m.len(), 4, "{name}");
    }
}

#[test]
fn reference_root_choice_follows_opencv_all_point_rms() {
    // Regression: the reference method kept the AP3P root with the smallest error of the 4th
    // point (as the data set's README describes); OpenCV ranks roots by the RMS of all four points
    // through the lens model, which differs when two roots fit the 4th point within ~1 %. These
    // frames came out 0.3–1.1 m away from OpenCV's position.
    let want = json("root_choice/opencv_estimates.json");
    let mut loc = Localizer::new(
        &config(),
        LocalizerParams { method: Method::Reference, ..LocalizerParams::default() },
    )
    .unwrap();
    for (name, w) in want["frames"].as_object().unwrap() {
        let frame = load_gray(&dir().join("root_choice").join(name)).unwrap();
        let out = loc.process(&frame.view(), None);
        let p = out.pose.expect("accepted").camera_position_m();
        let d = (p.coords - v3(&w["pos"])).norm();
        assert!(d < 1e-3, "{name}: {d} m from OpenCV");
    }
}
