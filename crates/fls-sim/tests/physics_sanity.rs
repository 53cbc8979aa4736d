//! Physics sanity: hover throttle, free fall, energy and flight time.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use fls_sim::battery::Battery;
use fls_sim::physics::{Airframe, ResolvedAirframe, GRAVITY_MPS2};
use fls_sim::{Params, SimConfig};
use nalgebra::Point3;

#[test]
fn hover_throttle_is_within_10_percent_of_mot_thst_hover_at_full_battery() {
    let cfg = SimConfig { disturbances: false, ..SimConfig::default() };
    let hover_param = cfg.params.get("MOT_THST_HOVER").unwrap();
    let mut v = common::airborne(cfg);
    let samples = common::stream(&mut v, 5.0, common::hold(Point3::new(0.0, 0.0, -1.0)));
    let thr: f64 = samples.iter().map(|s| s.throttle).sum::<f64>() / samples.len() as f64;
    let rel = (thr - hover_param) / hover_param;
    println!("hover throttle {thr:.4} vs MOT_THST_HOVER {hover_param:.4} ({:+.1} %)", 100.0 * rel);
    assert!(rel.abs() < 0.10, "{thr}");
    // The current at hover agrees with the energy model below.
    let b = v.battery();
    println!("hover current {:.2} A at {:.3} V", b.current_a, b.voltage_v);
    assert!(b.current_a > 3.0 && b.current_a < 10.0);
}

/// Hover power of the model: four motors at m·g/4 plus the avionics.
fn hover_power_w() -> f64 {
    let frame = ResolvedAirframe::new(&Airframe::default(), &Params::fls_default()).unwrap();
    let t = frame.airframe.mass_kg * GRAVITY_MPS2 / 4.0;
    4.0 * frame.motor_power_w(t) + frame.airframe.avionics_power_w
}

#[test]
fn flight_time_is_plausible_for_650_mah_at_153_g() {
    let p = hover_power_w();
    let mut b = Battery::from_open_circuit_v(Default::default(), 8.4);
    let dt = 0.1;
    let (mut t, mut t_failsafe, mut t_empty, mut mah_failsafe) = (0.0, None, None, 0.0);
    while t < 1200.0 && t_empty.is_none() {
        let v = b.draw(p, dt);
        t += dt;
        if v < 7.4 && t_failsafe.is_none() {
            t_failsafe = Some(t);
            mah_failsafe = b.drawn_ah * 1000.0;
        }
        if v < 6.6 {
            t_empty = Some(t);
        }
    }
    let (tf, te) = (t_failsafe.unwrap(), t_empty.unwrap());
    println!(
        "hover power {p:.1} W; 3.7 V/cell under load after {:.1} min ({mah_failsafe:.0} mAh), 3.3 V/cell after {:.1} min",
        tf / 60.0,
        te / 60.0
    );
    // Micro quads of this class (2S, ~150 g, 1.6–2" propellers) fly 3–7 minutes on 650 mAh.
    assert!(tf > 240.0 && tf < 420.0, "{tf}");
    assert!(te > tf && te < 480.0, "{te}");
}
