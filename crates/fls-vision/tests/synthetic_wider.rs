//! Guard against tuning to the public frames: frames rendered by our own renderer over ranges a
//! little wider than the public set's (`ground_truth.json` → `ranges`: height 0.8–1.8 m, tilt
//! ≤ 10°, σ 1.2–2 px, peak 700–2500 DN, read noise 0.8–2 DN), with decoys. The localizer must keep
//! its recall, accuracy and decoy rejection there too.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use fls_vision::render::{led_pixels, render, RenderParams};
use fls_vision::{AttitudePrior, CameraConfig, Localizer, LocalizerParams, Pose};
use nalgebra::{Point2, Point3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

fn sym_err(p: Point3<f64>, t: Point3<f64>) -> f64 {
    (0..4)
        .map(|k| {
            (p.coords
                - Rotation3::from_axis_angle(&Vector3::z_axis(), k as f64 * std::f64::consts::FRAC_PI_2)
                    * t.coords)
                .norm()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn wider_ranges_keep_recall_accuracy_and_decoy_rejection() {
    let cfg =
        CameraConfig::from_json_str(include_str!("fixtures/innomaker_gs_camera_config.json"), "innomaker")
            .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let prior_noise = Normal::new(0.0, 0.3f64.to_radians()).unwrap();
    let mut loc = Localizer::new(&cfg, LocalizerParams::default()).unwrap();
    let (mut n, mut ok) = (0, 0);
    let (mut errs, mut errs_prior) = (Vec::new(), Vec::new());
    let mut decoys_accepted = 0;
    let mut decoys = 0;
    while n < 60 {
        let h = rng.gen_range(0.7..2.0);
        let tilt = 12f64.to_radians();
        let (roll, pitch, yaw) = (
            rng.gen_range(-tilt..tilt),
            rng.gen_range(-tilt..tilt),
            rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI),
        );
        let c = Point3::new(rng.gen_range(-0.4..0.4), rng.gen_range(-0.4..0.4), -h);
        let pose = Pose::from_camera(c, roll, pitch, yaw);
        let px = led_pixels(&cfg, &pose);
        let inside =
            |p: &Option<Point2<f64>>| p.is_some_and(|p| p.x > 8.0 && p.y > 8.0 && p.x < 632.0 && p.y < 472.0);
        if !px.iter().all(inside) {
            continue;
        }
        let params = RenderParams {
            sigma_px: rng.gen_range(1.1..2.2),
            peak_dn: rng.gen_range(600.0..3000.0),
            read_noise_dn: rng.gen_range(0.6..2.4),
            ..RenderParams::default()
        };
        let frame = render(&cfg, &pose, &params, 640, 480, rng.gen());
        loc.reset();
        let out = loc.process(&frame.view(), None);
        let prior = AttitudePrior {
            roll_rad: roll + prior_noise.sample(&mut rng),
            pitch_rad: pitch + prior_noise.sample(&mut rng),
        };
        let out_p = loc.process(&frame.view(), Some(prior));
        n += 1;
        if out.is_valid() && out_p.is_valid() {
            ok += 1;
            errs.push(sym_err(out.pose.unwrap().camera_position_m(), c));
            errs_prior.push(sym_err(out_p.pose.unwrap().camera_position_m(), c));
        }
        // A decoy from the same view: one LED moved off the marker, a foreign spot 3–12 px from it.
        let mut cfg3 = cfg.clone();
        let k = rng.gen_range(0..4);
        cfg3.marker_points_m[k] = Point3::new(50.0, 50.0, 0.0);
        let p = px[k].unwrap();
        let (r, a) = (rng.gen_range(3.0..12.0), rng.gen_range(0.0..std::f64::consts::TAU));
        let d = Point2::new(p.x + r * a.cos(), p.y + r * a.sin());
        let decoy = RenderParams { distractors_px: vec![d], ..params };
        let frame = render(&cfg3, &pose, &decoy, 640, 480, rng.gen());
        for prior in [None, Some(prior)] {
            loc.reset();
            let o = loc.process(&frame.view(), prior);
            if o.blob_count == 4 {
                decoys += 1;
                decoys_accepted += usize::from(o.is_valid());
            }
        }
    }
    errs.sort_by(f64::total_cmp);
    errs_prior.sort_by(f64::total_cmp);
    let med = |v: &[f64]| v[v.len() / 2];
    let p95 = |v: &[f64]| v[(v.len() as f64 * 0.95) as usize];
    assert!(ok as f64 >= 0.98 * n as f64, "localized {ok}/{n}");
    assert!(med(&errs) < 0.03, "median without prior {}", med(&errs));
    assert!(
        med(&errs_prior) < 0.012 && p95(&errs_prior) < 0.035,
        "with prior {} / {}",
        med(&errs_prior),
        p95(&errs_prior)
    );
    assert!(decoys > 60, "decoy frames with 4 blobs: {decoys}");
    assert_eq!(decoys_accepted, 0, "decoys accepted out of {decoys}");
    eprintln!(
        "wider synthetic: {ok}/{n} localized, median {:.1} mm (prior {:.1}, p95 {:.1}), decoys 0/{decoys}",
        med(&errs) * 1e3,
        med(&errs_prior) * 1e3,
        p95(&errs_prior) * 1e3
    );
}

#[test]
fn extra_blobs_are_tolerated_only_when_asked_and_the_marker_is_found() {
    let cfg =
        CameraConfig::from_json_str(include_str!("fixtures/innomaker_gs_camera_config.json"), "innomaker")
            .unwrap();
    let truth = Pose::from_camera(Point3::new(0.1, 0.05, -1.2), 0.04, -0.03, 0.7);
    let params = RenderParams { distractors_px: vec![Point2::new(500.0, 80.0)], ..RenderParams::default() };
    let frame = render(&cfg, &truth, &params, 640, 480, 9);
    let mut strict = Localizer::new(&cfg, LocalizerParams::default()).unwrap();
    let out = strict.process(&frame.view(), None);
    assert_eq!(out.status, fls_vision::Status::BlobCount { found: 5 });
    let mut tolerant =
        Localizer::new(&cfg, LocalizerParams { max_extra_blobs: 2, ..LocalizerParams::default() }).unwrap();
    let out = tolerant.process(&frame.view(), Some(AttitudePrior { roll_rad: 0.04, pitch_rad: -0.03 }));
    let p = out.pose.expect("marker found among 5 blobs").camera_position_m();
    assert!(sym_err(p, truth.camera_position_m()) < 0.01);
    assert_eq!(out.blob_count, 5);
}
