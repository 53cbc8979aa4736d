//! Localization over a marker map on rendered frames (issue 30): identification under stray spots,
//! a hidden LED and motion blur, the joint solve against the truth, and no jump at a handover.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use fls_vision::render::{render, RenderParams};
use fls_vision::{AttitudePrior, CameraConfig, Localizer, LocalizerParams, MarkerMap, Pose};
use nalgebra::{Point2, Point3};

const MAP_3X1: &str = include_str!("../../../docs/examples/marker-map-3x1.json");
const MAP_3X3: &str = include_str!("../../../docs/examples/marker-map-3x3.json");
const CAMERA: &str = include_str!("../../fls-sim/data/innomaker_gs_camera_config.json");

fn camera() -> CameraConfig {
    CameraConfig::from_json_str(CAMERA, "innomaker").unwrap()
}

/// The camera config whose "marker" is every LED of the map but `hidden` (what the renderer draws).
fn scene(map: &MarkerMap, hidden: &[Point3<f64>]) -> CameraConfig {
    let mut c = camera();
    c.marker_points_m = map.points().filter(|p| !hidden.contains(p)).copied().collect();
    c
}

/// The map's markers whose every LED is at least `margin` px inside the image for a pose.
fn in_view(cfg: &CameraConfig, map: &MarkerMap, pose: &Pose, margin: f64) -> Vec<String> {
    map.markers()
        .iter()
        .filter(|m| {
            m.points_m.iter().all(|p| {
                cfg.camera.project(&pose.to_camera(p)).is_some_and(|px| {
                    px.x >= margin && px.x <= 639.0 - margin && px.y >= margin && px.y <= 479.0 - margin
                })
            })
        })
        .map(|m| m.id.clone())
        .collect()
}

/// Wholly in view with room for the spots: what the localizer must find.
fn whole_in_view(cfg: &CameraConfig, map: &MarkerMap, pose: &Pose) -> Vec<String> {
    in_view(cfg, map, pose, 8.0)
}

/// Any marker the localizer may report: its LEDs' centres in the image.
fn seen(cfg: &CameraConfig, map: &MarkerMap, pose: &Pose) -> Vec<String> {
    in_view(cfg, map, pose, 0.0)
}

fn ids(loc: &Localizer, out: &fls_vision::LocalizerOutput) -> Vec<String> {
    let map = loc.map().unwrap();
    out.markers().map(|i| map.markers()[i].id.clone()).collect()
}

/// A deterministic spread of poses over the 3 × 1 m floor at 1.0–1.8 m, tilted up to 6°.
fn poses(n: usize) -> Vec<Pose> {
    (0..n)
        .map(|i| {
            let f = |k: u64| ((i as u64 * 2_654_435_761 + k * 40_503) % 10_007) as f64 / 10_007.0;
            let (x, y, h) = (-1.3 + 2.6 * f(1), -0.3 + 1.0 * f(2), 1.0 + 0.8 * f(3));
            let (roll, pitch, yaw) = ((f(4) - 0.5) * 0.2, (f(5) - 0.5) * 0.2, (f(6) - 0.5) * 6.2);
            Pose::from_camera(Point3::new(x, y, -h), roll, pitch, yaw)
        })
        .collect()
}

fn prior(p: &Pose) -> AttitudePrior {
    let (roll, pitch, _) = p.camera_rpy_rad();
    AttitudePrior { roll_rad: roll + 0.002, pitch_rad: pitch - 0.003 }
}

#[test]
fn every_frame_with_a_whole_marker_is_localized_from_the_markers_in_view() {
    let map = MarkerMap::from_json_str(MAP_3X1, "3x1").unwrap();
    let cfg = scene(&map, &[]);
    let mut loc = Localizer::with_map(&camera(), &map, LocalizerParams::default()).unwrap();
    let (mut expected, mut errors) = (0, Vec::new());
    for (i, truth) in poses(120).iter().enumerate() {
        let (whole, visible) = (whole_in_view(&cfg, &map, truth), seen(&cfg, &map, truth));
        let frame = render(&cfg, truth, &RenderParams::default(), 640, 480, i as u64);
        loc.reset();
        let out = loc.process(&frame.view(), Some(prior(truth)));
        if out.is_valid() {
            let used = ids(&loc, &out);
            assert!(
                used.iter().all(|u| visible.contains(u)),
                "frame {i}: used {used:?}, in view {visible:?}"
            );
            errors.push((out.pose.unwrap().camera_position_m() - truth.camera_position_m()).norm() * 1000.0);
        }
        if !whole.is_empty() {
            expected += 1;
            assert!(out.is_valid(), "frame {i}: {:?} with {whole:?} in view", out.status);
        }
    }
    errors.sort_by(f64::total_cmp);
    let median = errors[errors.len() / 2];
    assert!(expected > 60, "{expected}");
    assert!(median < 5.0 && errors[errors.len() - 1] < 40.0, "median {median} mm, max {:?}", errors.last());
}

#[test]
fn stray_spots_a_hidden_led_and_blur_are_never_mis_identified() {
    let map = MarkerMap::from_json_str(MAP_3X1, "3x1").unwrap();
    let mut loc = Localizer::with_map(&camera(), &map, LocalizerParams::default()).unwrap();
    let all = scene(&map, &[]);
    let (mut valid, mut frames) = (0, 0);
    for (i, truth) in poses(90).iter().enumerate() {
        let (whole, visible) = (whole_in_view(&all, &map, truth), seen(&all, &map, truth));
        let Some(first) = whole.first() else { continue };
        let marker = map.markers().iter().find(|m| &m.id == first).unwrap();
        // Every third frame hides one LED of the first whole marker, the others add stray spots
        // near it (20–30 px from its LEDs) or smear everything by 1 m/s over 6 ms.
        let hidden = if i % 3 == 0 { vec![marker.points_m[i % 4]] } else { Vec::new() };
        let cfg = scene(&map, &hidden);
        let centre = cfg.camera.project(&truth.to_camera(&marker.centre_m())).unwrap();
        let mut params = RenderParams::default();
        if i % 3 == 1 {
            params.distractors_px = vec![
                centre + nalgebra::Vector2::new(45.0, 8.0),
                Point2::new(centre.x - 30.0, centre.y + 40.0),
            ];
        } else if i % 3 == 2 {
            let (a, len) = (i as f64, 670.0 * 1.0 * 0.006 / -truth.camera_position_m().z);
            params.smear_px = (len * a.cos(), len * a.sin());
        }
        let frame = render(&cfg, truth, &params, 640, 480, i as u64);
        loc.reset();
        let out = loc.process(&frame.view(), Some(prior(truth)));
        frames += 1;
        if !out.is_valid() {
            continue;
        }
        valid += 1;
        let used = ids(&loc, &out);
        let err_mm = (out.pose.unwrap().camera_position_m() - truth.camera_position_m()).norm() * 1000.0;
        assert!(used.iter().all(|u| visible.contains(u)), "frame {i}: used {used:?}, in view {visible:?}");
        if !hidden.is_empty() {
            assert!(!used.contains(first), "frame {i}: used {first} with an LED hidden");
        }
        assert!(err_mm < 50.0, "frame {i}: {err_mm} mm off with {used:?}");
    }
    assert!(frames > 40 && valid * 10 >= frames * 7, "{valid}/{frames}");
}

#[test]
fn crossing_from_one_marker_to_the_next_does_not_jump() {
    // A level pass at 1.2 m along x over the letters' row: the markers in view change every
    // 0.6 m; the estimate must follow the truth without a step at the changes.
    let map = MarkerMap::from_json_str(MAP_3X1, "3x1").unwrap();
    let cfg = scene(&map, &[]);
    let mut loc = Localizer::with_map(&camera(), &map, LocalizerParams::default()).unwrap();
    let mut last: Option<(Vec<String>, f64)> = None;
    let mut handovers = 0;
    for k in 0..=240 {
        let x = -1.2 + 2.4 * k as f64 / 240.0;
        let truth = Pose::from_camera(Point3::new(x, 0.05, -1.2), 0.01, -0.01, 0.2);
        let frame = render(&cfg, &truth, &RenderParams::default(), 640, 480, k);
        let out = loc.process(&frame.view(), Some(AttitudePrior { roll_rad: 0.01, pitch_rad: -0.01 }));
        assert!(out.is_valid(), "x = {x}: {:?}", out.status);
        let err = out.pose.unwrap().camera_position_m() - truth.camera_position_m();
        let used = ids(&loc, &out);
        if let Some((prev_used, prev_err_x)) = &last {
            if prev_used != &used {
                handovers += 1;
                // The error's step at a change of markers (the truth's own step removed).
                let step_mm = (err.x - prev_err_x).abs() * 1000.0;
                assert!(step_mm <= 2.0, "x = {x}: {prev_used:?} -> {used:?} steps {step_mm} mm");
            }
        }
        last = Some((used, err.x));
    }
    assert!(handovers >= 4, "{handovers}");
}

#[test]
fn the_shipped_maps_are_distinguishable_and_a_copy_of_a_marker_is_refused() {
    for text in [MAP_3X1, MAP_3X3] {
        let map = MarkerMap::from_json_str(text, "map").unwrap();
        Localizer::with_map(&camera(), &map, LocalizerParams::default()).unwrap();
    }
    // The 3×1 map with one marker's layout repeated elsewhere (a turned, shifted copy).
    let mut v: serde_json::Value = serde_json::from_str(MAP_3X1).unwrap();
    let mut copy = v["markers"][0].clone();
    for p in copy["points_m"].as_array_mut().unwrap() {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        p[0] = serde_json::json!(-y + 0.5);
        p[1] = serde_json::json!(x + 1.6);
    }
    copy["id"] = serde_json::json!("copy");
    v["markers"].as_array_mut().unwrap().push(copy);
    let map = MarkerMap::from_json_str(&v.to_string(), "copied.json").unwrap();
    let e = Localizer::with_map(&camera(), &map, LocalizerParams::default()).unwrap_err().to_string();
    assert!(e.contains("\"R0\"") && e.contains("\"copy\"") && e.contains("copied.json"), "{e}");
}
