//! Control building blocks with ArduPilot's semantics (`AP_Math/control.cpp`, `AC_PID`):
//! the square-root controller, the jerk-limited kinematic shapers of the position controller,
//! first-order low-pass filters and PID controllers with target/error/derivative filters.
//!
//! Everything steps explicitly with a `dt_s`; nothing reads a clock.

use nalgebra::Vector2;

/// ArduPilot's first-order low-pass coefficient for a step `dt_s` and cut-off `cutoff_hz`
/// (`calc_lowpass_alpha_dt`); a cut-off ≤ 0 disables the filter (coefficient 1).
pub fn lowpass_alpha(dt_s: f64, cutoff_hz: f64) -> f64 {
    if cutoff_hz <= 0.0 || dt_s <= 0.0 {
        return 1.0;
    }
    let rc = 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz);
    dt_s / (dt_s + rc)
}

/// The square-root controller: proportional near zero error, then a constant-deceleration
/// (√(2·a·e)) approach so the correction never asks more than `second_order_limit`; the output is
/// limited so it cannot overshoot the error within one step.
pub fn sqrt_controller(error: f64, p: f64, second_order_limit: f64, dt_s: f64) -> f64 {
    let rate = if second_order_limit <= 0.0 {
        error * p
    } else if p == 0.0 {
        error.signum() * (2.0 * second_order_limit * error.abs()).sqrt()
    } else {
        let linear_dist = second_order_limit / (p * p);
        if error > linear_dist {
            (2.0 * second_order_limit * (error - 0.5 * linear_dist)).sqrt()
        } else if error < -linear_dist {
            -(2.0 * second_order_limit * (-error - 0.5 * linear_dist)).sqrt()
        } else {
            error * p
        }
    };
    if dt_s > 0.0 {
        let lim = error.abs() / dt_s;
        rate.clamp(-lim, lim)
    } else {
        rate
    }
}

/// The square-root controller applied to the length of a 2-D error.
pub fn sqrt_controller_2d(error: Vector2<f64>, p: f64, second_order_limit: f64, dt_s: f64) -> Vector2<f64> {
    let len = error.norm();
    if len <= 0.0 {
        return Vector2::zeros();
    }
    error * (sqrt_controller(len, p, second_order_limit, dt_s) / len)
}

/// Limits a vector's length.
pub fn limit_length(v: Vector2<f64>, max: f64) -> Vector2<f64> {
    let n = v.norm();
    if n > max && n > 0.0 {
        v * (max / n)
    } else {
        v
    }
}

/// Jerk limits of the shapers: moves `accel` towards `accel_input` by at most `jerk_max·dt`.
fn shape_accel(accel_input: f64, accel: &mut f64, jerk_max: f64, dt_s: f64) {
    let d = (accel_input - *accel).clamp(-jerk_max * dt_s, jerk_max * dt_s);
    *accel += d;
}

fn shape_accel_2d(accel_input: Vector2<f64>, accel: &mut Vector2<f64>, jerk_max: f64, dt_s: f64) {
    *accel += limit_length(accel_input - *accel, jerk_max * dt_s);
}

/// The limits of a kinematic shaper (one axis or the horizontal plane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaperLimits {
    /// Most negative correction velocity, m/s (≤ 0; the horizontal shaper uses only `vel_max`).
    pub vel_min: f64,
    /// Largest correction velocity, m/s.
    pub vel_max: f64,
    /// Most negative acceleration, m/s² (< 0).
    pub accel_min: f64,
    /// Largest acceleration, m/s² (> 0).
    pub accel_max: f64,
    /// Largest jerk, m/s³ (> 0).
    pub jerk_max: f64,
}

/// One-axis kinematic shaper (`shape_pos_vel_accel`): updates `accel` so that the shaped
/// (`pos`, `vel`) converges on the input (`pos_input`, `vel_input`, `accel_input`) along a
/// jerk-limited path. Time constants: position `KPv = ½·jerk/accel`, velocity `KPa = jerk/accel`.
#[allow(clippy::too_many_arguments)]
pub fn shape_pos_vel_accel(
    pos_input: f64,
    vel_input: f64,
    accel_input: f64,
    pos: f64,
    vel: f64,
    accel: &mut f64,
    lim: &ShaperLimits,
    dt_s: f64,
) {
    let pos_error = pos_input - pos;
    let (accel_tc_max, kpv) = if pos_error > 0.0 {
        (-0.5 * lim.accel_min, 0.5 * lim.jerk_max / -lim.accel_min)
    } else {
        (0.5 * lim.accel_max, 0.5 * lim.jerk_max / lim.accel_max)
    };
    let mut vel_target = sqrt_controller(pos_error, kpv, accel_tc_max, dt_s);
    vel_target = vel_target.clamp(lim.vel_min, lim.vel_max);
    vel_target += vel_input;
    shape_vel_accel(vel_target, accel_input, vel, accel, lim, dt_s);
}

/// One-axis velocity shaper (`shape_vel_accel`): updates `accel` so the shaped velocity `vel`
/// converges on `vel_input` (plus `accel_input`) along a jerk-limited path, `KPa = jerk/accel`.
pub fn shape_vel_accel(
    vel_input: f64,
    accel_input: f64,
    vel: f64,
    accel: &mut f64,
    lim: &ShaperLimits,
    dt_s: f64,
) {
    let vel_error = vel_input - vel;
    let kpa = if vel_error > 0.0 { lim.jerk_max / lim.accel_max } else { lim.jerk_max / -lim.accel_min };
    let mut accel_target = sqrt_controller(vel_error, kpa, lim.jerk_max, dt_s);
    accel_target = accel_target.clamp(lim.accel_min, lim.accel_max);
    accel_target += accel_input;
    shape_accel(accel_target, accel, lim.jerk_max, dt_s);
}

/// Horizontal kinematic shaper (`shape_pos_vel_accel_xy`), including ArduPilot's rule that keeps
/// 1/√2 of the acceleration for the component across the input velocity (cornering).
#[allow(clippy::too_many_arguments)]
pub fn shape_pos_vel_accel_2d(
    pos_input: Vector2<f64>,
    vel_input: Vector2<f64>,
    accel_input: Vector2<f64>,
    pos: Vector2<f64>,
    vel: Vector2<f64>,
    accel: &mut Vector2<f64>,
    lim: &ShaperLimits,
    dt_s: f64,
) {
    let kpv = 0.5 * lim.jerk_max / lim.accel_max;
    let accel_tc_max = 0.5 * lim.accel_max;
    let mut vel_target = sqrt_controller_2d(pos_input - pos, kpv, accel_tc_max, dt_s);
    if lim.vel_max > 0.0 {
        vel_target = limit_length(vel_target, lim.vel_max);
    }
    vel_target += vel_input;
    // shape_vel_accel_xy
    let kpa = lim.jerk_max / lim.accel_max;
    let mut accel_target = sqrt_controller_2d(vel_target - vel, kpa, lim.jerk_max, dt_s);
    let n = vel_target.norm();
    if n <= 0.0 {
        accel_target = limit_length(accel_target, lim.accel_max);
    } else {
        let unit = vel_target / n;
        let mut along = unit.dot(&accel_target);
        let mut cross = accel_target - unit * along;
        if along * along <= cross.norm_squared() {
            accel_target = limit_length(accel_target, lim.accel_max);
        } else {
            cross = limit_length(cross, std::f64::consts::FRAC_1_SQRT_2 * lim.accel_max);
            let along_max = (lim.accel_max * lim.accel_max - cross.norm_squared()).max(0.0).sqrt();
            along = along.clamp(-along_max, along_max);
            accel_target = cross + unit * along;
        }
    }
    accel_target += accel_input;
    shape_accel_2d(accel_target, accel, lim.jerk_max, dt_s);
}

/// PID gains and filters (ArduPilot `AC_PID`): output = P·e + I + D·ė_filtered + FF·target.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain, per second.
    pub ki: f64,
    /// Derivative gain, seconds.
    pub kd: f64,
    /// Feed-forward gain on the target.
    pub ff: f64,
    /// Largest integrator magnitude (output units).
    pub imax: f64,
    /// Target filter cut-off, Hz (0 = none).
    pub filt_t_hz: f64,
    /// Error filter cut-off, Hz (0 = none).
    pub filt_e_hz: f64,
    /// Derivative filter cut-off, Hz (0 = none).
    pub filt_d_hz: f64,
}

/// A single-axis PID controller with ArduPilot's filters and anti-windup.
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    /// The gains.
    pub gains: PidGains,
    target: f64,
    error: f64,
    derivative: f64,
    integrator: f64,
    reset: bool,
}

impl Pid {
    /// A controller that starts from rest.
    pub fn new(gains: PidGains) -> Self {
        Self { gains, target: 0.0, error: 0.0, derivative: 0.0, integrator: 0.0, reset: true }
    }

    /// Clears filters and integrator.
    pub fn reset(&mut self) {
        self.reset = true;
        self.integrator = 0.0;
    }

    /// Sets the integrator (used to start the throttle integrator at hover).
    pub fn set_integrator(&mut self, value: f64) {
        self.integrator = value.clamp(-self.gains.imax, self.gains.imax);
    }

    /// The integrator.
    pub fn integrator(&self) -> f64 {
        self.integrator
    }

    /// One update. `limit_low` / `limit_high`: the actuator is saturated in that direction, so the
    /// integrator may only move away from it.
    pub fn update(
        &mut self,
        target: f64,
        measurement: f64,
        dt_s: f64,
        limit_low: bool,
        limit_high: bool,
    ) -> f64 {
        let g = self.gains;
        if self.reset {
            self.reset = false;
            self.target = target;
            self.error = target - measurement;
            self.derivative = 0.0;
        } else {
            let error_last = self.error;
            self.target += lowpass_alpha(dt_s, g.filt_t_hz) * (target - self.target);
            self.error += lowpass_alpha(dt_s, g.filt_e_hz) * ((self.target - measurement) - self.error);
            if dt_s > 0.0 {
                let d = (self.error - error_last) / dt_s;
                self.derivative += lowpass_alpha(dt_s, g.filt_d_hz) * (d - self.derivative);
            }
        }
        if g.ki != 0.0 && dt_s > 0.0 {
            let grow = self.error * g.ki * dt_s;
            if !((limit_low && grow < 0.0) || (limit_high && grow > 0.0)) {
                self.integrator = (self.integrator + grow).clamp(-g.imax, g.imax);
            }
        } else {
            self.integrator = 0.0;
        }
        g.kp * self.error + self.integrator + g.kd * self.derivative + g.ff * self.target
    }
}

/// A 2-D PID controller (ArduPilot `AC_PID_2D`, the horizontal velocity controller).
#[derive(Debug, Clone, PartialEq)]
pub struct Pid2 {
    /// The gains (the target filter is not used, as in `AC_PID_2D`).
    pub gains: PidGains,
    error: Vector2<f64>,
    derivative: Vector2<f64>,
    integrator: Vector2<f64>,
    reset: bool,
}

impl Pid2 {
    /// A controller that starts from rest.
    pub fn new(gains: PidGains) -> Self {
        Self {
            gains,
            error: Vector2::zeros(),
            derivative: Vector2::zeros(),
            integrator: Vector2::zeros(),
            reset: true,
        }
    }

    /// Clears filters and integrator.
    pub fn reset(&mut self) {
        self.reset = true;
        self.integrator = Vector2::zeros();
    }

    /// One update; `limit` is the direction in which the output is saturated (zero when not), and
    /// the integrator does not grow along it.
    pub fn update(
        &mut self,
        target: Vector2<f64>,
        measurement: Vector2<f64>,
        dt_s: f64,
        limit: Vector2<f64>,
    ) -> Vector2<f64> {
        let g = self.gains;
        if self.reset {
            self.reset = false;
            self.error = target - measurement;
            self.derivative = Vector2::zeros();
        } else {
            let error_last = self.error;
            self.error += ((target - measurement) - self.error) * lowpass_alpha(dt_s, g.filt_e_hz);
            if dt_s > 0.0 {
                let d = (self.error - error_last) / dt_s;
                self.derivative += (d - self.derivative) * lowpass_alpha(dt_s, g.filt_d_hz);
            }
        }
        if g.ki != 0.0 && dt_s > 0.0 {
            let delta = self.error * g.ki * dt_s;
            if !(limit.norm_squared() > 0.0 && delta.dot(&limit) > 0.0) {
                self.integrator = limit_length(self.integrator + delta, g.imax);
            }
        } else {
            self.integrator = Vector2::zeros();
        }
        self.error * g.kp + self.integrator + self.derivative * g.kd + target * g.ff
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sqrt_controller_is_linear_then_root_and_never_overshoots() {
        assert_eq!(sqrt_controller(0.1, 2.0, 0.0, 0.01), 0.2);
        // linear distance = 1/4
        assert!((sqrt_controller(0.1, 2.0, 1.0, 0.01) - 0.2).abs() < 1e-12);
        let big = sqrt_controller(2.0, 2.0, 1.0, 0.01);
        assert!((big - (2.0f64 * (2.0 - 0.125)).sqrt()).abs() < 1e-12);
        assert!(sqrt_controller(0.001, 1000.0, 0.0, 0.01) <= 0.1 + 1e-12);
        assert_eq!(sqrt_controller(-0.1, 2.0, 0.0, 0.0), -0.2);
    }

    #[test]
    fn shaper_reaches_a_step_without_exceeding_its_limits() {
        let lim =
            ShaperLimits { vel_min: -1.5, vel_max: 2.5, accel_min: -1.0, accel_max: 1.0, jerk_max: 5.0 };
        let (mut p, mut v, mut a) = (0.0, 0.0, 0.0);
        let dt = 0.0025;
        let mut max_a: f64 = 0.0;
        for _ in 0..4000 {
            p += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
            shape_pos_vel_accel(1.0, 0.0, 0.0, p, v, &mut a, &lim, dt);
            max_a = max_a.max(a.abs());
        }
        assert!((p - 1.0).abs() < 1e-3, "{p}");
        assert!(max_a <= 1.0 + 1e-9);
    }

    #[test]
    fn pid_integrates_and_respects_imax_and_limits() {
        let g = PidGains { kp: 1.0, ki: 2.0, imax: 0.5, ..Default::default() };
        let mut pid = Pid::new(g);
        for _ in 0..1000 {
            pid.update(1.0, 0.0, 0.01, false, false);
        }
        assert!((pid.integrator() - 0.5).abs() < 1e-12);
        let mut pid = Pid::new(g);
        pid.update(1.0, 0.0, 0.01, false, true);
        assert_eq!(pid.integrator(), 0.0);
        let mut p2 = Pid2::new(g);
        let out = p2.update(Vector2::new(1.0, 0.0), Vector2::zeros(), 0.01, Vector2::zeros());
        assert!((out.x - 1.02).abs() < 1e-12);
    }
}
