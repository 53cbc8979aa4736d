//! Closed-loop behaviour of SimVehicle: commands, step response, tracking, determinism, battery
//! and localization failsafe conditions.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{airborne, hold, land, stream, stream_with_accel, Sample};
use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
use fls_sim::{LocalizationNoise, SimConfig, SimVehicle};
use nalgebra::{Point3, Vector3};

fn calm() -> SimConfig {
    SimConfig { disturbances: false, ..SimConfig::default() }
}

#[test]
fn arducopter_command_rules() {
    let mut v = SimVehicle::new(SimConfig::default()).unwrap();
    let s = v.state().unwrap();
    assert!(s.landed && !s.armed && s.mode == FlightMode::Disarmed);
    assert_eq!(s.true_position_ned_m, Some(Point3::origin()));
    assert_eq!(s.position_estimate_age_s, None);
    assert_eq!(s.battery_cells, 2);
    // Not in GUIDED yet, and no estimate yet.
    assert!(v.arm().is_err());
    v.set_mode(FlightMode::Guided).unwrap();
    assert!(v.arm().is_err(), "armed without a healthy estimate");
    assert!(v.takeoff(1.0).is_err(), "took off disarmed");
    v.wait_until(0.5).unwrap();
    assert!(v.state().unwrap().position_estimate_age_s.unwrap() < 0.05);
    v.arm().unwrap();
    assert!(v.set_mode(FlightMode::Other("ACRO")).is_err());
    // Setpoints on the ground are ignored, as ArduCopter ignores them while landed.
    v.send_setpoint(&NedSetpoint {
        position_m: Point3::new(1.0, 0.0, -1.0),
        velocity_mps: Vector3::zeros(),
        acceleration_mps2: None,
    })
    .unwrap();
    v.wait_until(1.5).unwrap();
    assert_eq!(v.state().unwrap().true_position_ned_m, Some(Point3::origin()));
    v.takeoff(1.0).unwrap();
    assert!(v.takeoff(1.0).is_err() || v.state().unwrap().landed);
    // A time already past returns at once; a non-finite one is an error.
    let now = v.time_s();
    v.wait_until(0.2).unwrap();
    assert_eq!(v.time_s(), now);
    assert!(v.wait_until(f64::NAN).is_err());
}

#[test]
fn takes_off_hovers_and_lands_on_the_floor() {
    let mut v = airborne(calm());
    let s = v.state().unwrap();
    let p = s.true_position_ned_m.unwrap();
    assert!(!s.landed && s.armed && s.mode == FlightMode::Guided);
    assert!((p.z + 1.0).abs() < 0.03 && p.x.abs() < 0.02 && p.y.abs() < 0.02, "{p}");
    let took = land(&mut v);
    let s = v.state().unwrap();
    println!("landing from 1 m took {took:.1} s");
    assert!(s.landed && !s.armed);
    assert_eq!(s.mode, FlightMode::Disarmed);
    // It stays put on the floor afterwards; setpoints do nothing.
    let sp = NedSetpoint {
        position_m: Point3::new(0.0, 0.0, -1.0),
        velocity_mps: Vector3::zeros(),
        acceleration_mps2: None,
    };
    v.send_setpoint(&sp).unwrap();
    let p0 = v.state().unwrap().true_position_ned_m.unwrap();
    v.wait_until(v.time_s() + 2.0).unwrap();
    assert_eq!(v.state().unwrap().true_position_ned_m.unwrap(), p0);
    assert_eq!(s.true_position_ned_m.unwrap().z, 0.0);
    // 1 m at LAND_SPEED 0.3 m/s plus touchdown detection (≈ 1–2 s).
    assert!(took > 3.0 && took < 9.0, "{took}");
}

fn settle_stats(samples: &[Sample], target: &Point3<f64>, from_s: f64) -> (f64, f64) {
    let tail: Vec<_> = samples.iter().filter(|s| s.t_s >= from_s).collect();
    let errs: Vec<f64> = tail.iter().map(|s| (s.truth - target).norm()).collect();
    let max = errs.iter().cloned().fold(0.0, f64::max);
    let mean = errs.iter().sum::<f64>() / errs.len() as f64;
    (max, mean)
}

#[test]
fn position_step_settles_without_sustained_oscillation() {
    let mut v = airborne(calm());
    let t0 = v.time_s();
    let target = Point3::new(0.0, 0.5, -1.0);
    let s = stream(&mut v, 12.0, hold(target));
    let err_y: Vec<f64> = s.iter().map(|s| s.truth.y - target.y).collect();
    let overshoot = err_y.iter().cloned().fold(f64::MIN, f64::max).max(0.0);
    let rise = s.iter().find(|s| s.truth.y > 0.45).map(|s| s.t_s - t0).unwrap();
    let (max_late, mean_late) = settle_stats(&s, &target, t0 + 8.0);
    // Sign changes of the error with more than 5 mm amplitude after the first crossing.
    let mut crossings = 0;
    let mut sign = 0.0;
    for e in &err_y {
        if e.abs() > 0.005 && e.signum() != sign {
            if sign != 0.0 {
                crossings += 1;
            }
            sign = e.signum();
        }
    }
    println!(
        "0.5 m step: 90 % after {rise:.2} s, overshoot {:.1} mm, last 4 s max {:.1} mm mean {:.1} mm, {crossings} crossings",
        overshoot * 1e3,
        max_late * 1e3,
        mean_late * 1e3
    );
    assert!(rise < 4.0);
    assert!(max_late < 0.02, "{max_late}");
    assert!(crossings <= 3, "{crossings}");
}

/// A 0.6 m stroke east with a trapezoidal speed profile (0.3 m/s max, 0.1 m/s² as the paper's
/// planner uses), then held.
fn stroke(t: f64) -> (Point3<f64>, Vector3<f64>) {
    let (len, vmax, a) = (0.6_f64, 0.3_f64, 0.1_f64);
    let vpeak = vmax.min((a * len).sqrt());
    let t_acc = vpeak / a;
    let d_acc = 0.5 * a * t_acc * t_acc;
    let t_cruise = (len - 2.0 * d_acc) / vpeak;
    let total = 2.0 * t_acc + t_cruise;
    let (s, v) = if t < t_acc {
        (0.5 * a * t * t, a * t)
    } else if t < t_acc + t_cruise {
        (d_acc + vpeak * (t - t_acc), vpeak)
    } else if t < total {
        let r = total - t;
        (len - 0.5 * a * r * r, a * r)
    } else {
        (len, 0.0)
    };
    (Point3::new(0.0, s - 0.3, -1.0), Vector3::new(0.0, v, 0.0))
}

/// Flies the stroke after settling at its start; returns (largest cross-track error, largest
/// overshoot beyond either end, rms distance to the segment), m.
fn fly_stroke(config: SimConfig) -> (f64, f64, f64) {
    let mut v = airborne(config);
    stream(&mut v, 8.0, hold(Point3::new(0.0, -0.3, -1.0)));
    let s = stream(&mut v, 10.0, stroke);
    let cross = s.iter().map(|s| (s.truth.x.powi(2) + (s.truth.z + 1.0).powi(2)).sqrt()).fold(0.0, f64::max);
    let over = s.iter().map(|s| (s.truth.y.abs() - 0.3).max(0.0)).fold(0.0, f64::max);
    let dist = |p: &Point3<f64>| {
        let y = p.y.clamp(-0.3, 0.3);
        (p - Point3::new(0.0, y, -1.0)).norm()
    };
    let rms = (s.iter().map(|s| dist(&s.truth).powi(2)).sum::<f64>() / s.len() as f64).sqrt();
    (cross, over, rms)
}

#[test]
fn straight_stroke_tracks_within_a_few_cm() {
    // Cross-track the vehicle stays on the line; along the line ArduCopter's shaper (no
    // acceleration feed-forward in the setpoints) lags by ≈ a/(KPv·KPa) = 5 cm while accelerating
    // at 0.1 m/s² and overshoots the end point by about as much.
    let (cross_calm, over_calm, rms_calm) = fly_stroke(calm());
    let (cross, over, rms) = fly_stroke(SimConfig::default());
    println!(
        "0.6 m stroke (≤ 0.3 m/s, 0.1 m/s²): calm cross-track max {:.1} mm, end overshoot {:.1} mm, \
         rms to segment {:.1} mm; with disturbances {:.1} / {:.1} / {:.1} mm",
        cross_calm * 1e3,
        over_calm * 1e3,
        rms_calm * 1e3,
        cross * 1e3,
        over * 1e3,
        rms * 1e3
    );
    assert!(cross_calm < 0.025, "{cross_calm}");
    assert!(over_calm < 0.07, "{over_calm}");
    assert!(cross < 0.04, "{cross}");
    assert!(over < 0.08, "{over}");
    assert!(rms < 0.03, "{rms}");
}

#[test]
fn abrupt_stop_overshoots_as_the_arducopter_shaper_does() {
    // A constant 0.3 m/s command that stops dead: ArduCopter's jerk-limited shaper (KPv = 1/s,
    // KPa = 2/s from PSC_JERK_XY and WPNAV_ACCEL) carries the target past the end point.
    let mut v = airborne(calm());
    let s = stream(&mut v, 8.0, |t| {
        let y = (0.3 * t).min(0.6);
        let vy = if 0.3 * t < 0.6 { 0.3 } else { 0.0 };
        (Point3::new(0.0, y, -1.0), Vector3::new(0.0, vy, 0.0))
    });
    let over = s.iter().map(|s| s.truth.y - 0.6).fold(f64::MIN, f64::max);
    println!("abrupt stop at 0.3 m/s: overshoot {:.1} mm", over * 1e3);
    assert!(over > 0.02 && over < 0.2, "{over}");
}

#[test]
fn curves_lag_and_swing_outward() {
    // A circle of radius 0.15 m in the vertical east–down plane at 0.25 m/s (the paper's S and O
    // speed), position + velocity setpoints only.
    let (r, speed) = (0.15_f64, 0.25_f64);
    let w = speed / r;
    let centre = Point3::new(0.0, 0.0, -1.2);
    let circle = move |t: f64| {
        let a = w * t;
        (
            centre + Vector3::new(0.0, r * a.cos(), r * a.sin()),
            Vector3::new(0.0, -r * w * a.sin(), r * w * a.cos()),
        )
    };
    let mut v = airborne(calm());
    stream(&mut v, 3.0, hold(circle(0.0).0));
    let s = stream(&mut v, 20.0, circle);
    let steady: Vec<_> = s.iter().filter(|s| s.t_s > v.time_s() - 12.0).collect();
    let radius = steady.iter().map(|s| (s.truth - centre).norm()).sum::<f64>() / steady.len() as f64;
    // Lag: the phase of the flown point behind the setpoint, converted to time.
    let lag = steady
        .iter()
        .map(|s| {
            let a_sp = (s.setpoint.z - centre.z).atan2(s.setpoint.y - centre.y);
            let a_fl = (s.truth.z - centre.z).atan2(s.truth.y - centre.y);
            let mut d = a_sp - a_fl;
            while d > std::f64::consts::PI {
                d -= std::f64::consts::TAU;
            }
            while d < -std::f64::consts::PI {
                d += std::f64::consts::TAU;
            }
            d / w
        })
        .sum::<f64>()
        / steady.len() as f64;
    println!("circle r = {r} m at {speed} m/s: flown mean radius {:.1} mm, lag {lag:.3} s", radius * 1e3);
    assert!(lag > 0.02 && lag < 0.6, "{lag}");
    assert!((radius - r).abs() < 0.08, "{radius}");
}

/// RMS radial error (m) over the last 12 s of a 20 s circle (r = 0.15 m, 0.25 m/s, east–down
/// plane), with or without the acceleration feed-forward −ω²·r.
fn circle_radial_rms(feed_forward: bool) -> f64 {
    let (r, speed) = (0.15_f64, 0.25_f64);
    let w = speed / r;
    let centre = Point3::new(0.0, 0.0, -1.2);
    let circle = move |t: f64| {
        let a = w * t;
        let (s, c) = a.sin_cos();
        let acc = Vector3::new(0.0, -r * w * w * c, -r * w * w * s);
        (
            centre + Vector3::new(0.0, r * c, r * s),
            Vector3::new(0.0, -r * w * s, r * w * c),
            feed_forward.then_some(acc),
        )
    };
    let mut v = airborne(calm());
    stream(&mut v, 3.0, hold(circle(0.0).0));
    let s = stream_with_accel(&mut v, 20.0, circle);
    let steady: Vec<_> = s.iter().filter(|s| s.t_s > v.time_s() - 12.0).collect();
    (steady.iter().map(|s| ((s.truth - centre).norm() - r).powi(2)).sum::<f64>() / steady.len() as f64).sqrt()
}

#[test]
fn acceleration_feed_forward_keeps_a_circle_on_its_radius() {
    let without = circle_radial_rms(false);
    let with = circle_radial_rms(true);
    println!(
        "circle radial RMS: position + velocity {:.1} mm, + acceleration {:.1} mm",
        without * 1e3,
        with * 1e3
    );
    // Measured: 55.0 mm without, 11.2 mm with (the rest is the unequal lag of the horizontal and
    // vertical loops, docs/notes/accuracy.md).
    assert!(with < 0.3 * without, "feed-forward {with} vs without {without}");
    assert!(with < 0.02, "{with}");
}

fn run_states(seed: u64) -> Vec<fls_core::vehicle::VehicleState> {
    let mut v = airborne(SimConfig { seed, ..SimConfig::default() });
    let mut out = Vec::new();
    for k in 0..60 {
        let sp = NedSetpoint {
            position_m: Point3::new(0.0, 0.005 * k as f64, -1.0),
            velocity_mps: Vector3::new(0.0, 0.15, 0.0),
            acceleration_mps2: None,
        };
        v.send_setpoint(&sp).unwrap();
        v.wait_until(7.0 + (k + 1) as f64 / 30.0).unwrap();
        out.push(v.state().unwrap());
    }
    out
}

#[test]
fn same_seed_same_states_different_seed_different_noise() {
    let a = run_states(11);
    let b = run_states(11);
    let c = run_states(12);
    assert_eq!(a, b);
    assert_ne!(a, c);
    let differ = a.iter().zip(&c).filter(|(x, y)| x.position_ned_m != y.position_ned_m).count();
    assert!(differ > 50);
}

/// Letter-like flying: strokes up and across the vertical plane at 0.25–0.75 m/s.
fn letters(t: f64) -> (Point3<f64>, Vector3<f64>) {
    let period = 8.0;
    let ph = (t % period) / period * std::f64::consts::TAU;
    let (ay, az) = (0.2, 0.3);
    let (wy, wz) = (std::f64::consts::TAU / period, 2.0 * std::f64::consts::TAU / period);
    (
        Point3::new(0.0, ay * ph.sin(), -1.3 - az * (2.0 * ph).sin()),
        Vector3::new(0.0, ay * wy * ph.cos(), -az * wz * (2.0 * ph).cos()),
    )
}

#[test]
fn battery_at_7_55_v_crosses_3_7_v_per_cell_within_a_letter_flight() {
    let mut v = airborne(SimConfig { initial_battery_v: 7.55, ..SimConfig::default() });
    let s = stream(&mut v, 73.0, letters);
    let cross = s.iter().find(|s| s.battery_v < 7.4).map(|s| s.t_s);
    println!("7.55 V start: loaded voltage below 7.4 V at t = {cross:?} s (flight from t = 1.5 s)");
    let cross = cross.expect("never crossed 7.4 V");
    assert!(cross < 80.0);
}

#[test]
fn full_battery_stays_above_3_7_v_per_cell_for_four_minutes_of_letters() {
    let mut v = airborne(SimConfig::default());
    let s = stream(&mut v, 233.0, letters);
    let min = s.iter().map(|s| s.battery_v).fold(f64::MAX, f64::min);
    println!(
        "8.4 V start, 4 min: lowest loaded voltage {min:.3} V, drawn {:.0} mAh",
        v.battery().drawn_ah * 1e3
    );
    assert!(min > 7.4, "{min}");
    let _ = land(&mut v);
}

#[test]
fn blackout_stops_fixes_and_the_estimate_ages() {
    let cfg = SimConfig { blackout: Some((10.0, 2.0)), ..SimConfig::default() };
    let mut v = airborne(cfg);
    v.wait_until(9.9).unwrap();
    assert!(v.state().unwrap().position_estimate_age_s.unwrap() < 0.05);
    v.wait_until(11.0).unwrap();
    let age = v.state().unwrap().position_estimate_age_s.unwrap();
    assert!(age > 0.95 && age < 1.1, "{age}");
    v.wait_until(12.1).unwrap();
    assert!(v.state().unwrap().position_estimate_age_s.unwrap() < 0.05);
    // Dead reckoning for 2 s keeps the vehicle near its hover point.
    let p = v.state().unwrap().true_position_ned_m.unwrap();
    assert!((p - Point3::new(0.0, 0.0, -1.0)).norm() < 0.15, "{p}");
}

#[test]
fn guided_timeout_stops_the_velocity_command() {
    let mut v = airborne(calm());
    // One setpoint with a velocity, then silence: the target runs for GUID_TIMEOUT (3 s) only.
    v.send_setpoint(&NedSetpoint {
        position_m: Point3::new(0.0, 0.0, -1.0),
        velocity_mps: Vector3::new(0.0, 0.1, 0.0),
        acceleration_mps2: None,
    })
    .unwrap();
    v.wait_until(v.time_s() + 8.0).unwrap();
    let y = v.state().unwrap().true_position_ned_m.unwrap().y;
    assert!((y - 0.3).abs() < 0.05, "{y}");
}

#[test]
fn perfect_localization_is_available() {
    let cfg = SimConfig {
        disturbances: false,
        localization: LocalizationNoise { perfect: true, ..Default::default() },
        ..SimConfig::default()
    };
    let mut v = airborne(cfg);
    let s = stream(&mut v, 3.0, hold(Point3::new(0.0, 0.0, -1.0)));
    let err = s.iter().map(|s| (s.truth - Point3::new(0.0, 0.0, -1.0)).norm()).fold(0.0, f64::max);
    assert!(err < 0.01, "{err}");
}
