//! Simulator options shared by `fls illuminate` and `fls sim serve`.

use std::path::Path;

use anyhow::Result;
use fls_core::Trajectory;
use fls_sim::{Params, VehicleLimits};

use crate::exit::bad_input;

/// Parses `--localization-blackout START_S:DURATION_S` (simulation seconds).
pub fn parse_blackout(text: &str) -> Result<(f64, f64)> {
    let bad =
        || bad_input(format!("--localization-blackout {text:?}: expected START_S:DURATION_S, e.g. 25:2"));
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let start: f64 = a.trim().parse().map_err(|_| bad())?;
    let duration: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(start.is_finite() && start >= 0.0) {
        return Err(bad_input(format!("--localization-blackout: START_S must be ≥ 0, got {start}")));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(bad_input(format!("--localization-blackout: DURATION_S must be > 0, got {duration}")));
    }
    Ok((start, duration))
}

/// The autopilot parameters of `--params FILE`, or the built-in FLS v5.3 file.
pub fn load_params(path: Option<&Path>) -> Result<Params> {
    match path {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| bad_input(format!("--params {}: cannot read the file: {e}", path.display())))?;
            Params::parse(&text).map_err(|e| bad_input(format!("--params {}: {e}", path.display())))
        }
        None => Ok(Params::fls_default()),
    }
}

/// Where a trajectory may fly: the letter's bottom at the takeoff altitude, and the lab's limits.
#[derive(Debug, Clone, Copy)]
pub struct FlightVolume {
    /// Takeoff altitude, m; also the letter's bottom.
    pub takeoff_altitude_m: f64,
    /// Highest allowed altitude of any setpoint, m.
    pub max_altitude_m: f64,
    /// Largest allowed sideways distance of any setpoint from the takeoff point, m.
    pub max_lateral_m: f64,
}

/// The window over which the acceleration a trajectory asks for is judged, s. ArduCopter's
/// position controller shapes each target with its jerk and acceleration limits, so a corner of a
/// constant-speed letter (a velocity step between two setpoints) is flown as a short curve; what it
/// cannot follow is a velocity change larger than its acceleration limit allows over a few tenths of
/// a second.
const ACCEL_WINDOW_S: f64 = 0.5;

/// Refuses, before any flight or connection, a trajectory the vehicle cannot fly or that leaves the volume.
pub fn check_feasible(
    name: &str,
    t: &Trajectory,
    limits: &VehicleLimits,
    volume: &FlightVolume,
) -> Result<()> {
    let tau = t.tau_s();
    if tau >= limits.guided_timeout_s {
        return Err(bad_input(format!(
            "{name}: fps {} puts setpoints {tau:.2} s apart, beyond GUID_TIMEOUT {} s",
            t.fps, limits.guided_timeout_s
        )));
    }
    let pts = t.all_points();
    for p in &pts {
        let alt = volume.takeoff_altitude_m + p.z;
        if alt > volume.max_altitude_m {
            return Err(bad_input(format!("{name}: a setpoint reaches {alt:.2} m altitude, above the flight volume's --max-altitude {} m", volume.max_altitude_m)));
        }
        if alt < 0.3 {
            return Err(bad_input(format!("{name}: a setpoint comes within {alt:.2} m of the floor (at least 0.3 m); raise --takeoff-altitude")));
        }
        let lateral = p.x.abs().max(p.y.abs());
        if lateral > volume.max_lateral_m {
            return Err(bad_input(format!("{name}: a setpoint is {lateral:.2} m sideways, beyond the flight volume's --max-lateral {} m", volume.max_lateral_m)));
        }
    }
    for w in pts.windows(2) {
        let d = w[1] - w[0];
        let horizontal = (d.x * d.x + d.y * d.y).sqrt() / tau;
        let vertical = d.z / tau;
        if horizontal > limits.max_horizontal_speed_mps {
            return Err(bad_input(format!("{name}: a setpoint moves sideways at {horizontal:.2} m/s, faster than the vehicle flies ({:.2} m/s, WPNAV_SPEED and drag at ANGLE_MAX); lower --speed", limits.max_horizontal_speed_mps)));
        }
        if vertical > limits.max_climb_mps || -vertical > limits.max_descent_mps {
            return Err(bad_input(format!("{name}: a setpoint moves vertically at {:.2} m/s, beyond climb {:.2} / descent {:.2} m/s (WPNAV_SPEED_UP/DN); lower --speed", vertical.abs(), limits.max_climb_mps, limits.max_descent_mps)));
        }
    }
    let n = ((ACCEL_WINDOW_S / tau).round() as usize).max(1);
    let max_accel = limits.max_horizontal_accel_mps2.max(limits.max_vertical_accel_mps2);
    for (i, w) in pts.windows(n + 2).enumerate() {
        let v0 = (w[1] - w[0]) / tau;
        let v1 = (w[n + 1] - w[n]) / tau;
        let a = (v1 - v0).norm() / (n as f64 * tau);
        if a > max_accel {
            return Err(bad_input(format!("{name}: around setpoint {i} the velocity changes at {a:.2} m/s² over {ACCEL_WINDOW_S} s, beyond the vehicle's {max_accel:.2} m/s² (WPNAV_ACCEL, ANGLE_MAX)")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blackout_forms() {
        assert_eq!(parse_blackout("25:2").unwrap(), (25.0, 2.0));
        for bad in ["25", "a:2", "-1:2", "3:0", "3:inf"] {
            assert_eq!(crate::exit::code_for(&parse_blackout(bad).unwrap_err()), 2, "{bad}");
        }
    }
}
