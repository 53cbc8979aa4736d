//! Step responses of the simulated FLS for docs/simulator.md (issue 12, simulator fidelity): hover
//! at 1 m, a 0.5 m step east at t = 10 s, a 0.5 m step up at t = 20 s, position setpoints only
//! (velocity 0) streamed at 30 Hz, no disturbances, perfect localization. Prints CSV
//! `t_s,north_m,east_m,up_m` (true position, 120 Hz, from t = 8 s) for
//! `scripts/step_response.py analyze`, which also flies the same steps on ArduCopter SITL.
//!
//! `cargo run --release -p fls-sim --example 04_step_response > sim_steps.csv`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
use fls_sim::{SimConfig, SimVehicle};
use nalgebra::{Point3, Vector3};

fn main() -> Result<(), fls_sim::SimError> {
    let mut cfg = SimConfig { disturbances: false, ..SimConfig::default() };
    cfg.localization.perfect = true;
    let mut v = SimVehicle::new(cfg)?;
    v.set_mode(FlightMode::Guided)?;
    let mut t = 0.0;
    while v.arm().is_err() {
        t += 0.05;
        v.wait_until(t)?;
    }
    v.takeoff(1.0)?;
    v.wait_until(6.0)?;
    println!("t_s,north_m,east_m,up_m");
    let mut k = (6.0 * 120.0) as u64;
    while (k as f64) / 120.0 < 30.0 {
        let t = k as f64 / 120.0;
        if k.is_multiple_of(4) {
            let east = if t >= 10.0 { 0.5 } else { 0.0 };
            let down = if t >= 20.0 { -1.5 } else { -1.0 };
            v.send_setpoint(&NedSetpoint::pos_vel(Point3::new(0.0, east, down), Vector3::zeros()))?;
        }
        v.wait_until(t)?;
        if t >= 8.0 {
            let p = v.state()?.true_position_ned_m.unwrap_or_default();
            println!("{t:.4},{:.5},{:.5},{:.5}", p.x, p.y, -p.z);
        }
        k += 1;
    }
    Ok(())
}
