//! Camera in the loop: take off, hover at each altitude of the letters' range (1.0, 1.3, 1.6 m)
//! and sweep 0.2 m sideways (the letter's half width), with every 120 Hz frame rendered and
//! localized. Prints, per marker size, the localized fraction, the fix error against the truth and
//! the simulation speed against real time (the camera-loop benchmark of `docs/benchmarks.md`).
//!
//! `cargo run --release -p fls-sim --example 03_camera_loop [-- SIDE_M ...]` (default 0.04).

use std::sync::{Arc, Mutex};
use std::time::Instant;

use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
use fls_sim::{
    CameraLocalization, CameraLoopConfig, LocalizationSource, PositionFix, SimConfig, SimVehicle, TruthSample,
};
use nalgebra::{Point3, Vector3};

type Log = Arc<Mutex<(Vec<(f64, f64)>, u64, u64)>>;

/// Records each fix's error and the frame counters.
struct Recording(CameraLocalization, Log);

impl LocalizationSource for Recording {
    fn poll(&mut self, truth: &TruthSample) -> Option<PositionFix> {
        let fix = self.0.poll(truth);
        if let Ok(mut l) = self.1.lock() {
            if let Some(f) = fix {
                l.0.push((truth.position_ned_m.z, (f.position_ned_m - truth.position_ned_m).norm()));
            }
            let s = self.0.stats();
            l.1 = s.frames;
            l.2 = s.rejected_airborne;
        }
        fix
    }
    fn rate_hz(&self) -> f64 {
        self.0.rate_hz()
    }
    fn name(&self) -> &'static str {
        "camera"
    }
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(((v.len() as f64 - 1.0) * q) as usize).copied().unwrap_or(f64::NAN)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sides: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let sides = if sides.is_empty() { vec![0.04] } else { sides };
    println!("| marker side m | frames | airborne rejected | fix error median mm | p95 mm | simulated s | wall s | × real time |");
    println!("|---|---|---|---|---|---|---|---|");
    for side in sides {
        let config = SimConfig { seed: 1, ..SimConfig::default() };
        let mut cam_cfg = CameraLoopConfig::from_params(&config.params)?;
        cam_cfg.marker_side_m = side;
        let log: Log = Arc::default();
        let src = Recording(CameraLocalization::new(cam_cfg, 1)?, log.clone());
        let mut v = SimVehicle::with_source(config, Box::new(src))?;
        let started = Instant::now();
        v.set_mode(FlightMode::Guided)?;
        let mut t = 0.0;
        while v.arm().is_err() && t < 3.0 {
            t += 0.05;
            v.wait_until(t)?;
        }
        v.takeoff(1.0)?;
        t += 5.0;
        v.wait_until(t)?;
        for alt in [1.0, 1.3, 1.6] {
            for y in [0.0, 0.2, -0.2, 0.0] {
                let end = t + 3.0;
                while t < end {
                    v.send_setpoint(&NedSetpoint {
                        position_m: Point3::new(0.0, y, -alt),
                        velocity_mps: Vector3::zeros(),
                        acceleration_mps2: None,
                    })?;
                    t += 1.0 / 30.0;
                    v.wait_until(t)?;
                }
            }
        }
        v.land()?;
        v.wait_until(t + 12.0)?;
        let wall = started.elapsed().as_secs_f64();
        let s = v.state()?;
        let l = log.lock().map_err(|_| "poisoned")?;
        let mut errs: Vec<f64> = l.0.iter().filter(|(z, _)| *z < -0.8).map(|(_, e)| e * 1e3).collect();
        println!(
            "| {side} | {} | {} | {:.1} | {:.1} | {:.1} | {wall:.2} | {:.0} |",
            l.1,
            l.2,
            pct(&mut errs, 0.5),
            pct(&mut errs, 0.95),
            s.time_s,
            s.time_s / wall
        );
        if !s.landed || s.armed {
            println!("  (did not land: {s:?})");
        }
    }
    Ok(())
}
