//! The flight controller's position/velocity estimate: IMU dead reckoning corrected by the external
//! position source, with the source's latency compensated.
//!
//! **Which filter and why.** ArduCopter runs EKF3; what matters for closed-loop tracking is how fast
//! the estimate follows the external position and how much of its noise it lets through, i.e. the
//! filter's steady-state gains. This is a fixed-gain third-order complementary filter per axis,
//! the structure of ArduCopter's former `AP_InertialNav`: the accelerometer (rotated to NED,
//! gravity removed, less the estimated accelerometer bias) is integrated at the loop rate, and
//! each fused position fix corrects position, velocity and bias with gains `3ω`, `3ω²`, `ω³`
//! (a triple pole at ω). The bias state matters: without it a constant accelerometer bias b
//! leaves a velocity error of √2·b/ω that the position controller turns into a standing position
//! error of several centimetres (EKF3 estimates the bias for the same reason). The bandwidth
//! `ω = (q² / (r²·T))^¼` is that of the Kalman filter for a double integrator with acceleration
//! noise `q = EK3_ACC_P_NSE`, measurement noise `r` (`VISO_POS_M_NSE` horizontally; vertically
//! `EK3_RNG_M_NSE` when `EK3_SRC1_POSZ` is 2, the FLS's rangefinder height) and fusion interval `T`
//! (EKF3 takes an external-navigation sample only when it is at least 20 ms after the last one it
//! took, `extNavIntervalMin_ms` in `AP_NavEKF3.h`; from the FLS's 120 Hz camera that is every third
//! frame, 25 ms apart). A fix is compared with the estimate
//! `VISO_DELAY_MS` ago (a ring buffer of past estimates), and the correction is applied to the
//! present estimate and to the buffer, so one error is never corrected twice. Full EKF3 behaviour
//! (covariance growth, innovation gates, bias states) is not modelled.

use nalgebra::{Point3, Vector3};

use crate::params::Params;
use crate::SimError;

/// EKF3's shortest interval between the external-navigation samples it takes, s
/// (`extNavIntervalMin_ms` = 20 in `AP_NavEKF3.h`; samples arriving sooner are dropped).
pub const EXTNAV_MIN_INTERVAL_S: f64 = 0.020;

/// The interval at which the FLS's 120 Hz fixes are fused under [`EXTNAV_MIN_INTERVAL_S`]: every
/// third frame, s. The filter's bandwidth is computed for it.
pub const EXTNAV_FUSION_INTERVAL_S: f64 = 3.0 / 120.0;

/// Settings of the estimator, resolved from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// Assumed age of a fix on arrival, s (`VISO_DELAY_MS`).
    pub delay_s: f64,
    /// Shortest interval between fused fixes, s (EKF3's 50 ms for external navigation).
    pub min_fusion_interval_s: f64,
    /// Horizontal bandwidth ω, rad/s.
    pub bandwidth_xy_radps: f64,
    /// Vertical bandwidth ω, rad/s.
    pub bandwidth_z_radps: f64,
}

impl EstimatorConfig {
    /// Reads `VISO_DELAY_MS`, `EK3_ACC_P_NSE`, `VISO_POS_M_NSE`, `EK3_SRC1_POSZ`, `EK3_RNG_M_NSE`.
    ///
    /// # Errors
    /// [`SimError::OutOfRange`] for a negative delay or non-positive noise.
    pub fn from_params(params: &Params) -> Result<Self, SimError> {
        let delay_ms = params.get("VISO_DELAY_MS").unwrap_or(10.0);
        if !(0.0..=250.0).contains(&delay_ms) {
            return Err(SimError::OutOfRange {
                field: "VISO_DELAY_MS".into(),
                value: delay_ms,
                bound: "must be in [0, 250] (ArduPilot's range)".into(),
            });
        }
        let q = params.get("EK3_ACC_P_NSE").unwrap_or(0.35);
        let r_xy = params.get("VISO_POS_M_NSE").unwrap_or(0.2);
        let r_z = if params.get("EK3_SRC1_POSZ") == Some(2.0) {
            params.get("EK3_RNG_M_NSE").unwrap_or(0.5)
        } else {
            r_xy
        };
        for (field, v) in [("EK3_ACC_P_NSE", q), ("VISO_POS_M_NSE", r_xy), ("EK3_RNG_M_NSE", r_z)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::OutOfRange {
                    field: field.into(),
                    value: v,
                    bound: "must be > 0".into(),
                });
            }
        }
        let t = EXTNAV_FUSION_INTERVAL_S;
        let bw = |r: f64| (q * q / (r * r * t)).powf(0.25);
        Ok(Self {
            delay_s: delay_ms / 1000.0,
            min_fusion_interval_s: EXTNAV_MIN_INTERVAL_S,
            bandwidth_xy_radps: bw(r_xy),
            bandwidth_z_radps: bw(r_z),
        })
    }
}

/// The estimator's state.
#[derive(Debug, Clone)]
pub struct Estimator {
    config: EstimatorConfig,
    position_ned_m: Point3<f64>,
    velocity_ned_mps: Vector3<f64>,
    accel_bias_mps2: Vector3<f64>,
    history: Vec<Point3<f64>>,
    head: usize,
    loop_dt_s: f64,
    fixes_fused: u64,
    last_fusion_s: Option<f64>,
    /// When a height fix alone was last fused, s.
    last_height_fusion_s: Option<f64>,
}

impl Estimator {
    /// An estimator at rest at the origin for a loop of `loop_dt_s`.
    pub fn new(config: EstimatorConfig, loop_dt_s: f64) -> Self {
        let len = ((config.delay_s / loop_dt_s).round() as usize + 1).max(1);
        Self {
            config,
            position_ned_m: Point3::origin(),
            velocity_ned_mps: Vector3::zeros(),
            accel_bias_mps2: Vector3::zeros(),
            history: vec![Point3::origin(); len],
            head: 0,
            loop_dt_s,
            fixes_fused: 0,
            last_fusion_s: None,
            last_height_fusion_s: None,
        }
    }

    /// Position estimate, NED, m.
    pub fn position_ned_m(&self) -> Point3<f64> {
        self.position_ned_m
    }

    /// Velocity estimate, NED, m/s.
    pub fn velocity_ned_mps(&self) -> Vector3<f64> {
        self.velocity_ned_mps
    }

    /// Estimated accelerometer bias, NED, m/s².
    pub fn accel_bias_mps2(&self) -> Vector3<f64> {
        self.accel_bias_mps2
    }

    /// Number of fixes fused so far.
    pub fn fixes_fused(&self) -> u64 {
        self.fixes_fused
    }

    /// Propagates by one loop with the measured NED acceleration (gravity removed), m/s².
    /// `on_ground`: the FC believes it is landed, so velocity is held at zero (ArduPilot's EKF
    /// uses a zero-velocity constraint on the ground).
    pub fn predict(&mut self, accel_ned_mps2: &Vector3<f64>, on_ground: bool) {
        let dt = self.loop_dt_s;
        if on_ground {
            self.velocity_ned_mps = Vector3::zeros();
        } else {
            let a = accel_ned_mps2 - self.accel_bias_mps2;
            self.position_ned_m += self.velocity_ned_mps * dt + a * (0.5 * dt * dt);
            self.velocity_ned_mps += a * dt;
        }
        self.head = (self.head + 1) % self.history.len();
        self.history[self.head] = self.position_ned_m;
    }

    /// Fuses a fix that arrived now (`now_s`), taken `delay_s` ago by the FC's assumption.
    /// Returns whether it was fused (fixes closer together than the fusion interval are skipped,
    /// except the very first).
    pub fn fuse(&mut self, fix_ned_m: &Point3<f64>, now_s: f64) -> bool {
        let interval = match self.last_fusion_s {
            None => {
                // The first fix initialises the estimate (EKF3 aligns its position on the first
                // external-navigation sample).
                self.position_ned_m = *fix_ned_m;
                self.velocity_ned_mps = Vector3::zeros();
                for h in &mut self.history {
                    *h = *fix_ned_m;
                }
                self.last_fusion_s = Some(now_s);
                self.fixes_fused = 1;
                return true;
            }
            Some(last) => now_s - last,
        };
        if interval + 1e-9 < self.config.min_fusion_interval_s {
            return false;
        }
        self.correct(fix_ned_m, interval, [true; 3]);
        self.last_fusion_s = Some(now_s);
        self.fixes_fused += 1;
        true
    }

    /// Fuses a height fix alone (NED z, m; the rangefinder while no full fix comes), on its own
    /// fusion interval; does nothing before the first full fix has initialised the estimate.
    pub fn fuse_height(&mut self, z_ned_m: f64, now_s: f64) -> bool {
        if self.last_fusion_s.is_none() {
            return false;
        }
        let interval = self.last_height_fusion_s.map_or(self.config.min_fusion_interval_s, |t| now_s - t);
        if interval + 1e-9 < self.config.min_fusion_interval_s {
            return false;
        }
        let fix = Point3::new(0.0, 0.0, z_ned_m);
        self.correct(&fix, interval, [false, false, true]);
        self.last_height_fusion_s = Some(now_s);
        true
    }

    /// The correction of the axes in `axes` towards `fix_ned_m`, `interval_s` after the last one.
    fn correct(&mut self, fix_ned_m: &Point3<f64>, interval_s: f64, axes: [bool; 3]) {
        let t = interval_s.min(0.2);
        let n = self.history.len();
        let delayed = self.history[(self.head + 1) % n];
        let innovation = Vector3::from_fn(|i, _| if axes[i] { fix_ned_m[i] - delayed[i] } else { 0.0 });
        let gains = |w: f64| Vector3::new(3.0 * w * t, 3.0 * w * w * t, w * w * w * t);
        let g_xy = gains(self.config.bandwidth_xy_radps);
        let g_z = gains(self.config.bandwidth_z_radps);
        let axis_gain = |axis: usize, k: usize| if axis < 2 { g_xy[k] } else { g_z[k] };
        let dp = Vector3::from_fn(|i, _| innovation[i] * axis_gain(i, 0));
        let dv = Vector3::from_fn(|i, _| innovation[i] * axis_gain(i, 1));
        let db = Vector3::from_fn(|i, _| innovation[i] * axis_gain(i, 2));
        self.position_ned_m += dp;
        self.velocity_ned_mps += dv;
        self.accel_bias_mps2 -= db;
        for h in &mut self.history {
            *h += dp;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bandwidths_from_the_fls_parameters() {
        let c = EstimatorConfig::from_params(&Params::fls_default()).unwrap();
        assert!((c.delay_s - 0.010).abs() < 1e-12);
        // q = 0.35, r = 0.2, T = 25 ms → ω = (0.1225 / (0.04 · 0.025))^¼ ≈ 3.33 rad/s.
        assert!((c.bandwidth_xy_radps - 3.327).abs() < 0.01, "{}", c.bandwidth_xy_radps);
        assert!((c.min_fusion_interval_s - 0.020).abs() < 1e-12);
        assert!(c.bandwidth_z_radps < c.bandwidth_xy_radps);
    }

    #[test]
    fn fuses_every_third_frame_of_a_120_hz_camera() {
        let c = EstimatorConfig::from_params(&Params::fls_default()).unwrap();
        let mut e = Estimator::new(c, 0.0025);
        let fused: Vec<usize> = (0..120).filter(|&k| e.fuse(&Point3::origin(), k as f64 / 120.0)).collect();
        assert_eq!(fused.len(), 40);
        assert!(fused.iter().enumerate().all(|(i, &k)| k == 3 * i), "{fused:?}");
    }

    #[test]
    fn converges_on_a_constant_offset() {
        let c = EstimatorConfig::from_params(&Params::fls_default()).unwrap();
        let dt = 0.0025;
        let mut e = Estimator::new(c, dt);
        e.fuse(&Point3::origin(), 0.0);
        let target = Point3::new(0.1, -0.2, -1.0);
        // A biased accelerometer: the bias state must absorb it.
        let bias = Vector3::new(0.05, -0.03, 0.02);
        for k in 1..8000 {
            e.predict(&bias, false);
            if k % 3 == 0 {
                e.fuse(&target, k as f64 * dt);
            }
        }
        assert!((e.position_ned_m() - target).norm() < 1e-3, "{}", e.position_ned_m());
        assert!(e.velocity_ned_mps().norm() < 1e-3);
        assert!((e.accel_bias_mps2() - bias).norm() < 1e-3);
    }
}
