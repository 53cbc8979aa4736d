//! Takes off, holds, steps 0.5 m east, flies a 0.6 m stroke at 0.3 m/s, lands; prints a table.
//!
//! `cargo run --release -p fls-sim --example 01_hover_step [calm] [nogust|notorque|nobias|noimu]`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
use fls_sim::{SimConfig, SimVehicle};
use nalgebra::{Point3, Vector3};

fn main() -> Result<(), fls_sim::SimError> {
    let disturbances = !matches!(std::env::args().nth(1).as_deref(), Some("calm"));
    let mut cfg = SimConfig { disturbances, ..SimConfig::default() };
    for a in std::env::args().skip(1) {
        match a.as_str() {
            "nogust" => {
                cfg.disturbance.gust_sigma_horizontal_mps = 0.0;
                cfg.disturbance.gust_sigma_vertical_mps = 0.0
            }
            "notorque" => cfg.disturbance.torque_sigma_nm = 0.0,
            "nobias" => cfg.disturbance.accel_bias_mps2 = 0.0,
            "noimu" => {
                cfg.disturbance.accel_noise_mps2 = 0.0;
                cfg.disturbance.gyro_noise_radps = 0.0
            }
            _ => {}
        }
    }
    let mut v = SimVehicle::new(cfg)?;
    v.set_mode(FlightMode::Guided)?;
    v.wait_until(0.5)?;
    v.arm()?;
    v.takeoff(1.0)?;
    println!(
        "{:>6} {:>8} {:>8} {:>8} {:>8} {:>7} {:>6} {:>6} {:>5}",
        "t_s", "x_m", "y_m", "z_m", "est_z", "batt_v", "thr", "hover", "land"
    );
    let mut t: f64 = 0.5;
    let mut sp = NedSetpoint {
        position_m: Point3::new(0.0, 0.0, -1.0),
        velocity_mps: Vector3::zeros(),
        acceleration_mps2: None,
    };
    let mut streaming = false;
    while t < 40.0 {
        if t >= 8.0 {
            streaming = true;
            sp.position_m = Point3::new(0.0, 0.5, -1.0);
        }
        if t >= 16.0 {
            // stroke 0.5 → -0.1 at 0.3 m/s
            let s = ((t - 16.0) * 0.3).min(0.6);
            let vy = if s < 0.6 { -0.3 } else { 0.0 };
            sp = NedSetpoint {
                position_m: Point3::new(0.0, 0.5 - s, -1.0),
                velocity_mps: Vector3::new(0.0, vy, 0.0),
                acceleration_mps2: None,
            };
        }
        if t >= 26.0 && v.state()?.mode == FlightMode::Guided {
            v.land()?;
        }
        if streaming && t < 26.0 {
            v.send_setpoint(&sp)?;
        }
        let k = (t * 30.0).round() as i64;
        if k % 15 == 0 {
            let s = v.state()?;
            let p = s.true_position_ned_m.unwrap_or_default();
            let e = s.position_ned_m;
            let tp = v.fc_telemetry().target_position_ned_m;
            eprintln!("  est {:.4} {:.4}  tgt {:.4} {:.4}", e.x, e.y, tp.x, tp.y);
            let tel = v.fc_telemetry();
            println!(
                "{:6.2} {:8.4} {:8.4} {:8.4} {:8.4} {:7.3} {:6.3} {:6.3} {:>5} {}",
                t,
                p.x,
                p.y,
                p.z,
                s.position_ned_m.z,
                s.battery_v,
                tel.throttle,
                tel.thst_hover,
                s.landed,
                s.mode.name()
            );
        }
        t += 1.0 / 30.0;
        v.wait_until(t)?;
    }
    Ok(())
}
