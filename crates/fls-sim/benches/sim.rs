//! Simulation speed: seconds of flight per second of wall time with truth + noise localization.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
use fls_sim::{SimConfig, SimVehicle};
use nalgebra::{Point3, Vector3};

/// Takes off and flies a 0.6 m back-and-forth stroke at 0.3 m/s with 30 Hz setpoints: 20 s of
/// simulated flight.
fn fly_20_s() -> f64 {
    let mut v = SimVehicle::new(SimConfig::default()).expect("config");
    v.set_mode(FlightMode::Guided).expect("mode");
    v.wait_until(0.5).expect("wait");
    v.arm().expect("arm");
    v.takeoff(1.0).expect("takeoff");
    v.wait_until(5.0).expect("wait");
    let mut t = 5.0;
    while t < 20.0 {
        let phase = ((t - 5.0) * 0.3 / 0.6) % 2.0;
        let (y, vy) = if phase < 1.0 { (phase * 0.6, 0.3) } else { ((2.0 - phase) * 0.6, -0.3) };
        v.send_setpoint(&NedSetpoint {
            position_m: Point3::new(0.0, y, -1.0),
            velocity_mps: Vector3::new(0.0, vy, 0.0),
            acceleration_mps2: None,
        })
        .expect("setpoint");
        t += 1.0 / 30.0;
        v.wait_until(t).expect("wait");
    }
    v.state().expect("state").true_position_ned_m.map_or(0.0, |p| p.y)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim");
    g.sample_size(10);
    g.bench_function("fly_20_s_truth_noise", |b| b.iter(fly_20_s));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
