//! The camera in the loop: rendered frames → fls-vision's localizer → the flight controller.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::{Arc, Mutex};

use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
use fls_sim::camera_loop::CameraLoopStats;
use fls_sim::{
    CameraLocalization, CameraLoopConfig, LocalizationSource, Params, PositionFix, SimConfig, SimVehicle,
    TruthSample,
};
use nalgebra::{Point3, Vector3};

/// What a recording source saw: every fix with the truth at its capture, and the counters.
#[derive(Default)]
struct Record {
    fixes: Vec<(PositionFix, TruthSample)>,
    stats: CameraLoopStats,
}

/// Wraps the camera source so the test can look at its fixes after the vehicle owns it.
struct Recording {
    inner: CameraLocalization,
    record: Arc<Mutex<Record>>,
}

impl LocalizationSource for Recording {
    fn poll(&mut self, truth: &TruthSample) -> Option<PositionFix> {
        let fix = self.inner.poll(truth);
        let mut r = self.record.lock().unwrap();
        if let Some(f) = fix {
            r.fixes.push((f, *truth));
        }
        r.stats = self.inner.stats();
        fix
    }
    fn rate_hz(&self) -> f64 {
        self.inner.rate_hz()
    }
    fn name(&self) -> &'static str {
        self.inner.name()
    }
}

fn camera_vehicle(seed: u64, marker_side_m: f64) -> (SimVehicle, Arc<Mutex<Record>>) {
    let config = SimConfig { seed, ..SimConfig::default() };
    let mut cam_cfg = CameraLoopConfig::from_params(&config.params).unwrap();
    cam_cfg.marker_side_m = marker_side_m;
    let cam = CameraLocalization::new(cam_cfg, seed).unwrap();
    let record = Arc::new(Mutex::new(Record::default()));
    let src = Recording { inner: cam, record: record.clone() };
    (SimVehicle::with_source(config, Box::new(src)).unwrap(), record)
}

/// Arms once the estimate is healthy and takes off to `altitude_m`.
fn take_off(v: &mut SimVehicle, altitude_m: f64) {
    v.set_mode(FlightMode::Guided).unwrap();
    let mut t = 0.0;
    while v.arm().is_err() {
        t += 0.05;
        v.wait_until(t).unwrap();
        assert!(t < 2.0, "estimate never became healthy");
    }
    v.takeoff(altitude_m).unwrap();
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Hovers at 1.3 m (the letters' middle altitude) for 3 s (360 frames); returns the localized
/// fraction and the median and largest fix error (m) against the truth at capture.
fn hover(seed: u64, marker_side_m: f64) -> (f64, f64, f64) {
    let (mut v, record) = camera_vehicle(seed, marker_side_m);
    take_off(&mut v, 1.3);
    v.wait_until(6.0).unwrap();
    let before = record.lock().unwrap().stats;
    let n_before = record.lock().unwrap().fixes.len();
    v.wait_until(9.0).unwrap();
    let r = record.lock().unwrap();
    let frames = r.stats.frames - before.frames;
    assert!(frames >= 359, "{frames}");
    let fraction = (r.stats.localized - before.localized) as f64 / frames as f64;
    let errors: Vec<f64> =
        r.fixes[n_before..].iter().map(|(f, t)| (f.position_ned_m - t.position_ned_m).norm()).collect();
    // The latency is the pipeline's (capture + processing + link).
    let (f, _) = r.fixes[n_before];
    assert!((f.arrival_time_s - f.capture_time_s - 0.0077).abs() < 1e-9);
    let s = v.state().unwrap();
    assert!((s.true_position_ned_m.unwrap().z + 1.3).abs() < 0.05, "{:?}", s.true_position_ned_m);
    let worst = errors.iter().copied().fold(0.0, f64::max);
    (fraction, median(errors), worst)
}

#[test]
fn hover_localizes_nearly_every_frame_to_a_few_millimetres() {
    // The reference 4 cm marker: the error is set by the flight controller's attitude error
    // (0.3° × 1.3 m ≈ 7 mm per axis), which the 22 px marker cannot correct much.
    let (fraction, med, worst) = hover(3, 0.04);
    assert!(fraction >= 0.98, "localized {:.1} %", fraction * 100.0);
    assert!(med < 0.012 && worst < 0.03, "median {:.1} mm, worst {:.1} mm", med * 1e3, worst * 1e3);
    // A 15 cm marker (82 px) sees the tilt itself, and the MAP fusion uses it.
    let (fraction, med, worst) = hover(3, 0.15);
    assert!(fraction >= 0.98, "localized {:.1} %", fraction * 100.0);
    assert!(med < 0.004 && worst < 0.015, "median {:.1} mm, worst {:.1} mm", med * 1e3, worst * 1e3);
}

#[test]
fn short_camera_flight_moves_sideways_and_lands() {
    let (mut v, record) = camera_vehicle(5, 0.04);
    take_off(&mut v, 1.0);
    v.wait_until(5.0).unwrap();
    // 0.2 m east (the letter's half width) and back, then land.
    let mut t = 5.0;
    for (y, until) in [(0.2, 8.0), (0.0, 11.0)] {
        while t < until {
            v.send_setpoint(&NedSetpoint {
                position_m: Point3::new(0.0, y, -1.0),
                velocity_mps: Vector3::zeros(),
                acceleration_mps2: None,
            })
            .unwrap();
            t += 1.0 / 30.0;
            v.wait_until(t).unwrap();
        }
    }
    let mid = v.state().unwrap().true_position_ned_m.unwrap();
    assert!(mid.y.abs() < 0.05 && (mid.z + 1.0).abs() < 0.05, "{mid}");
    v.land().unwrap();
    v.wait_until(t + 8.0).unwrap();
    let s = v.state().unwrap();
    assert!(s.landed && !s.armed, "{s:?}");
    let r = record.lock().unwrap();
    assert!(r.stats.floor_fixes > 0 && r.stats.localized > 900, "{:?}", r.stats);
    // Airborne, almost every frame was localized (the exceptions: just after lift-off and just
    // before touchdown, below the height where the whole marker is in view).
    assert!(r.stats.rejected_airborne < 60, "{:?}", r.stats);
}

#[test]
fn same_seed_same_fixes_other_seed_other_fixes() {
    let run = |seed| {
        let config = SimConfig { seed, ..SimConfig::default() };
        let mut cam =
            CameraLocalization::new(CameraLoopConfig::from_params(&Params::fls_default()).unwrap(), seed)
                .unwrap();
        let _ = config;
        (0..240)
            .filter_map(|k| {
                let t = k as f64 / 120.0;
                cam.poll(&TruthSample {
                    time_s: t,
                    position_ned_m: Point3::new(0.02 * t, 0.1 * t, -1.2),
                    velocity_ned_mps: Vector3::new(0.02, 0.1, 0.0),
                    attitude: nalgebra::UnitQuaternion::from_euler_angles(0.02, -0.03, 0.0),
                })
            })
            .map(|f| f.position_ned_m)
            .collect::<Vec<_>>()
    };
    let a = run(1);
    assert!(a.len() >= 235, "{}", a.len());
    assert_eq!(a, run(1));
    assert_ne!(a, run(2));
}

#[test]
fn a_floor_distractor_is_rejected_by_default_and_told_apart_when_allowed() {
    // A bright reflection on the floor 0.15 m from the marker: in view at 1.2 m.
    let truth = |k: u64| TruthSample {
        time_s: k as f64 / 120.0,
        position_ned_m: Point3::new(0.0, 0.05, -1.2),
        velocity_ned_mps: Vector3::zeros(),
        attitude: nalgebra::UnitQuaternion::from_euler_angles(0.01, -0.02, 0.0),
    };
    let run = |extra: usize| {
        let mut cfg = CameraLoopConfig::from_params(&Params::fls_default()).unwrap();
        cfg.distractors_marker_m = vec![Point3::new(0.15, 0.0, 0.0)];
        cfg.pipeline.localizer.max_extra_blobs = extra;
        let mut cam = CameraLocalization::new(cfg, 4).unwrap();
        let fixes: Vec<PositionFix> = (0..120).filter_map(|k| cam.poll(&truth(k))).collect();
        (cam.stats(), fixes)
    };
    // The localizer's default contract: more than four bright blobs → no pose.
    let (stats, fixes) = run(0);
    assert_eq!((stats.frames, stats.localized, fixes.len()), (120, 0, 0), "{stats:?}");
    // Allowed one extra blob, it picks the marker among the five.
    let (stats, fixes) = run(1);
    assert!(stats.localized >= 118, "{stats:?}");
    let worst = fixes.iter().map(|f| (f.position_ned_m - truth(0).position_ned_m).norm()).fold(0.0, f64::max);
    assert!(worst < 0.03, "worst {:.1} mm", worst * 1e3);
}

/// Flies a 1.2 m pass east at 1 m over the shipped 3 × 1 m marker map (handovers every 0.4 m) and
/// lands; the median and worst error of the fixes at height and the largest step of that error
/// from one fix to the next (a jump at a handover would show there), m.
fn pass_over_the_map(hide_takeoff_led: bool, strays: bool) -> (f64, f64, f64) {
    let map_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/examples/marker-map-3x1.json");
    let map = fls_sim::MarkerMap::load(std::path::Path::new(map_path)).unwrap();
    let config = SimConfig { seed: 6, ..SimConfig::default() };
    let mut cam_cfg = CameraLoopConfig::from_params(&config.params).unwrap();
    let takeoff_marker = map.markers().iter().position(|m| m.centre_m().coords.norm() < 0.05).unwrap();
    if hide_takeoff_led {
        cam_cfg.hidden_leds = vec![(takeoff_marker, 0)];
    }
    if strays {
        cam_cfg.distractors_marker_m = vec![Point3::new(0.33, 0.05, 0.0), Point3::new(0.62, -0.07, 0.0)];
    }
    cam_cfg.map = Some(map);
    let cam = CameraLocalization::new(cam_cfg, 6).unwrap();
    let record = Arc::new(Mutex::new(Record::default()));
    let mut v =
        SimVehicle::with_source(config, Box::new(Recording { inner: cam, record: record.clone() })).unwrap();
    take_off(&mut v, 1.0);
    v.wait_until(5.0).unwrap();
    let mut t: f64 = 5.0;
    while t < 17.0 {
        let y = (0.1 * (t - 5.0)).min(1.2);
        v.send_setpoint(&NedSetpoint {
            position_m: Point3::new(0.0, y, -1.0),
            velocity_mps: Vector3::new(0.0, if y < 1.2 { 0.1 } else { 0.0 }, 0.0),
            acceleration_mps2: None,
        })
        .unwrap();
        t += 1.0 / 30.0;
        v.wait_until(t).unwrap();
    }
    let end = v.state().unwrap().true_position_ned_m.unwrap();
    assert!((end.y - 1.2).abs() < 0.03 && (end.z + 1.0).abs() < 0.03, "{end}");
    v.land().unwrap();
    v.wait_until(t + 8.0).unwrap();
    let s = v.state().unwrap();
    assert!(s.landed && !s.armed, "{s:?}");
    let r = record.lock().unwrap();
    let airborne: Vec<f64> = r
        .fixes
        .iter()
        .filter(|(_, truth)| truth.position_ned_m.z < -0.8)
        .map(|(f, truth)| (f.position_ned_m - truth.position_ned_m).norm())
        .collect();
    assert!(airborne.len() > 1200, "{} fixes at height", airborne.len());
    let worst = airborne.iter().copied().fold(0.0, f64::max);
    let errors: Vec<Vector3<f64>> = r
        .fixes
        .iter()
        .filter(|(_, truth)| truth.position_ned_m.z < -0.95)
        .map(|(f, truth)| f.position_ned_m - truth.position_ned_m)
        .collect();
    let step = errors.windows(2).map(|w| (w[1] - w[0]).norm()).fold(0.0, f64::max);
    (median(airborne), worst, step)
}

/// With the takeoff marker's LED 0 hidden (a cable over it) and two bright spots on the floor
/// beside the row, the pass stays on the camera to millimetres: the other markers in view carry
/// it, and neither the three-LED marker nor a spot is taken for a marker.
#[test]
fn a_pass_over_the_marker_map_with_a_hidden_led_and_stray_spots_stays_on_the_camera() {
    let (clean_median, clean_worst, clean_step) = pass_over_the_map(false, false);
    assert!(clean_median < 0.002 && clean_worst < 0.015, "{clean_median} {clean_worst}");
    // No jump from one fix to the next at the handovers (every 0.4 m): ≤ 2 mm (issue 30).
    assert!(clean_step <= 0.002, "step {:.2} mm", clean_step * 1e3);
    let (median, worst, step) = pass_over_the_map(true, true);
    assert!(median < 0.003 && worst < 0.015, "median {:.1} mm, worst {:.1} mm", median * 1e3, worst * 1e3);
    assert!(step <= 0.002, "step {:.2} mm", step * 1e3);
}
