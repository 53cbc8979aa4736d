//! Flies one pass of a reference-format trajectory file (DESIGN §3) the way the reference
//! controller does (take off to 1 m, 3 s to the start, hold 1 s, stream position + velocity at the
//! file's fps) and prints Δ_Traj in the paper form (flown true positions during the pass against
//! every trajectory point, centroids aligned, nearest point).
//!
//! `cargo run --release -p fls-sim --example 02_fly_reference_trajectory -- FILE.json [perfect] [calm] [seed=N] [rate=HZ]`
//!
//! This is the check against `reference/README.md`'s ArduCopter-SITL figures (perfect
//! localization: N ≈ 10, E ≈ 13, S ≈ 51, O ≈ 26 mm).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fls_core::frames::{letter_from_ned, ned_from_letter, ned_velocity_from_letter};
use fls_core::trajectory::Trajectory;
use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
use fls_sim::{LocalizationNoise, SimConfig, SimVehicle};
use nalgebra::{Point3, Vector3};

fn centroid(p: &[Point3<f64>]) -> Vector3<f64> {
    p.iter().map(|q| q.coords).sum::<Vector3<f64>>() / p.len() as f64
}

fn delta_traj_mm(flown: &[Point3<f64>], traj: &[Point3<f64>]) -> f64 {
    let (cf, ct) = (centroid(flown), centroid(traj));
    let sum: f64 = flown
        .iter()
        .map(|p| {
            traj.iter().map(|q| ((p.coords - cf) - (q.coords - ct)).norm_squared()).fold(f64::MAX, f64::min)
        })
        .sum();
    (sum / flown.len() as f64).sqrt() * 1e3
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().expect("usage: FILE.json [perfect] [calm] [seed=N]");
    let traj = Trajectory::read_reference_file(std::path::Path::new(path)).expect("trajectory");
    let mut cfg = SimConfig::default();
    for a in &args[1..] {
        match a.as_str() {
            "perfect" => cfg.localization = LocalizationNoise { perfect: true, ..Default::default() },
            "calm" => cfg.disturbances = false,
            s if s.starts_with("seed=") => cfg.seed = s[5..].parse().expect("seed"),
            s if s.starts_with("rate=") => cfg.physics_rate_hz = s[5..].parse().expect("rate"),
            _ => {}
        }
    }
    let alt = 1.0;
    let mut v = SimVehicle::new(cfg).unwrap();
    v.set_mode(FlightMode::Guided).unwrap();
    v.wait_until(0.5).unwrap();
    v.arm().unwrap();
    v.takeoff(alt).unwrap();
    v.wait_until(7.0).unwrap();
    let tau = traj.tau_s();
    let hover = Point3::new(0.0, 0.0, -alt);
    let start = ned_from_letter(&traj.start_position, alt);
    let mut t = v.time_s();
    // 3 s to the start, then hold 1 s.
    let n_move = (3.0 / tau).round() as usize;
    for k in 1..=n_move + (1.0 / tau).round() as usize {
        let f = (k as f64 / n_move as f64).min(1.0);
        let p = hover + (start - hover) * f;
        let vel = if k <= n_move { (start - hover) / 3.0 } else { Vector3::zeros() };
        v.send_setpoint(&NedSetpoint { position_m: p, velocity_mps: vel, acceleration_mps2: None }).unwrap();
        t += tau;
        v.wait_until(t).unwrap();
    }
    let mut flown = Vec::new();
    for sp in traj.setpoints() {
        let p = ned_from_letter(&sp.position, alt);
        let vel = ned_velocity_from_letter(&sp.velocity);
        v.send_setpoint(&NedSetpoint { position_m: p, velocity_mps: vel, acceleration_mps2: None }).unwrap();
        // Log the truth at 120 Hz between setpoints.
        let t_next = t + tau;
        while t < t_next - 1e-9 {
            t = (t + 1.0 / 120.0).min(t_next);
            v.wait_until(t).unwrap();
            flown.push(letter_from_ned(&v.state().unwrap().true_position_ned_m.unwrap(), alt));
        }
    }
    let d = delta_traj_mm(&flown, &traj.all_points());
    println!(
        "{path}: one pass {:.1} s, {} samples, Δ_Traj (paper form) {d:.1} mm",
        traj.duration_s(),
        flown.len()
    );
}
