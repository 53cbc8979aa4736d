//! A constant-velocity Kalman filter on position, giving the smoothed position and the velocity
//! that ODOMETRY needs (the original differentiated and low-passed; DESIGN §2).
//!
//! Each axis is an independent 2-state filter (position, velocity) with white-noise acceleration
//! (Bar-Shalom, Li, Kirubarajan, *Estimation with Applications to Tracking and Navigation*, §6.3.2,
//! the discrete white-noise acceleration model): `Q = σa² [[dt⁴/4, dt³/2], [dt³/2, dt²]]`.
//! Stepping is explicit (`step(dt_s, measurement)`), with no clock inside.

use crate::error::{Result, VisionError};
use nalgebra::{Matrix2, Point3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Filter settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KalmanParams {
    /// σ of the white acceleration, m/s². Default 1.0: the letters are flown at ≤ 0.1 m/s²
    /// commanded acceleration (paper settings, DESIGN §5), and disturbances and the position
    /// controller's corrections stay within about 1 m/s² on the 153 g vehicle.
    pub accel_noise_mps2: f64,
    /// σ of a position measurement, metres. Default 0.01: the attitude-aided localizer's p95
    /// error on the reference frames is below 35 mm and its median about 10 mm.
    pub measurement_noise_m: f64,
    /// With no measurement for longer than this the filter resets, seconds. Default 1.0, the
    /// reference controller's position-loss failsafe (DESIGN §5).
    pub max_gap_s: f64,
}

impl Default for KalmanParams {
    fn default() -> Self {
        KalmanParams { accel_noise_mps2: 1.0, measurement_noise_m: 0.01, max_gap_s: 1.0 }
    }
}

impl KalmanParams {
    /// Checks every field's bounds.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("accel_noise_mps2", self.accel_noise_mps2),
            ("measurement_noise_m", self.measurement_noise_m),
            ("max_gap_s", self.max_gap_s),
        ] {
            if !(v > 0.0) || !v.is_finite() {
                return Err(VisionError::InvalidSetting {
                    field,
                    value: v.to_string(),
                    reason: "must be finite and > 0".into(),
                });
            }
        }
        Ok(())
    }
}

/// The filter's state estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanEstimate {
    /// Position, metres (the measurement's frame).
    pub position_m: Point3<f64>,
    /// Velocity, m/s.
    pub velocity_mps: Vector3<f64>,
    /// 1σ position uncertainty per axis, metres.
    pub position_sigma_m: Vector3<f64>,
}

/// Constant-velocity Kalman filter on 3-D position.
#[derive(Debug, Clone)]
pub struct ConstantVelocityKf {
    params: KalmanParams,
    x: [Vector2<f64>; 3],
    p: [Matrix2<f64>; 3],
    initialized: bool,
    since_measurement_s: f64,
}

impl ConstantVelocityKf {
    /// A filter with validated settings, uninitialized until the first measurement.
    pub fn new(params: KalmanParams) -> Result<Self> {
        params.validate()?;
        Ok(ConstantVelocityKf {
            params,
            x: [Vector2::zeros(); 3],
            p: [Matrix2::zeros(); 3],
            initialized: false,
            since_measurement_s: 0.0,
        })
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.initialized = false;
        self.since_measurement_s = 0.0;
    }

    /// Advances by `dt_s` and fuses `measurement_m` if present. Returns the estimate, or `None`
    /// before the first measurement and after a gap longer than `max_gap_s`.
    pub fn step(&mut self, dt_s: f64, measurement_m: Option<Point3<f64>>) -> Option<KalmanEstimate> {
        let dt = if dt_s.is_finite() && dt_s > 0.0 { dt_s } else { 0.0 };
        let z = measurement_m.filter(|m| m.coords.iter().all(|v| v.is_finite()));
        if self.initialized {
            self.since_measurement_s += dt;
            if self.since_measurement_s > self.params.max_gap_s {
                self.reset();
            }
        }
        if !self.initialized {
            let z = z?;
            let r = self.params.measurement_noise_m.powi(2);
            // Velocity unknown: a prior of 1 m/s σ, well above the ≤ 0.75 m/s the letters use.
            for i in 0..3 {
                self.x[i] = Vector2::new(z[i], 0.0);
                self.p[i] = Matrix2::new(r, 0.0, 0.0, 1.0);
            }
            self.initialized = true;
            self.since_measurement_s = 0.0;
            return Some(self.estimate());
        }
        let f = Matrix2::new(1.0, dt, 0.0, 1.0);
        let q = self.params.accel_noise_mps2.powi(2)
            * Matrix2::new(dt.powi(4) / 4.0, dt.powi(3) / 2.0, dt.powi(3) / 2.0, dt * dt);
        let r = self.params.measurement_noise_m.powi(2);
        for i in 0..3 {
            self.x[i] = f * self.x[i];
            self.p[i] = f * self.p[i] * f.transpose() + q;
            if let Some(z) = z {
                let s = self.p[i][(0, 0)] + r;
                let k = Vector2::new(self.p[i][(0, 0)], self.p[i][(1, 0)]) / s;
                let innov = z[i] - self.x[i][0];
                self.x[i] += k * innov;
                // Joseph form keeps P symmetric positive definite.
                let ikh = Matrix2::new(1.0 - k[0], 0.0, -k[1], 1.0);
                self.p[i] = ikh * self.p[i] * ikh.transpose() + k * k.transpose() * r;
            }
        }
        if z.is_some() {
            self.since_measurement_s = 0.0;
        }
        Some(self.estimate())
    }

    fn estimate(&self) -> KalmanEstimate {
        KalmanEstimate {
            position_m: Point3::new(self.x[0][0], self.x[1][0], self.x[2][0]),
            velocity_mps: Vector3::new(self.x[0][1], self.x[1][1], self.x[2][1]),
            position_sigma_m: Vector3::new(
                self.p[0][(0, 0)].sqrt(),
                self.p[1][(0, 0)].sqrt(),
                self.p[2][(0, 0)].sqrt(),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn tracks_constant_velocity_and_estimates_it() {
        let mut kf = ConstantVelocityKf::new(KalmanParams::default()).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let noise = Normal::new(0.0, 0.01).unwrap();
        let v = Vector3::new(0.5, -0.25, 0.1);
        let dt = 1.0 / 120.0;
        let mut est = None;
        for i in 0..600 {
            let t = i as f64 * dt;
            let truth = Point3::new(0.1, 0.2, -1.0) + v * t;
            let z =
                truth + Vector3::new(noise.sample(&mut rng), noise.sample(&mut rng), noise.sample(&mut rng));
            est = kf.step(dt, Some(z)).map(|e| (e, truth));
        }
        let (e, truth) = est.unwrap();
        assert!((e.velocity_mps - v).norm() < 0.05, "{}", e.velocity_mps);
        assert!((e.position_m - truth).norm() < 0.01);
    }

    #[test]
    fn predicts_through_a_short_gap_and_resets_after_a_long_one() {
        let mut kf = ConstantVelocityKf::new(KalmanParams::default()).unwrap();
        let dt = 0.01;
        for i in 0..200 {
            kf.step(dt, Some(Point3::new(i as f64 * dt * 0.3, 0.0, 0.0)));
        }
        let e = kf.step(0.1, None).unwrap();
        assert!((e.position_m.x - (1.99 * 0.3 + 0.1 * 0.3)).abs() < 0.01, "{}", e.position_m);
        assert!(kf.step(1.0, None).is_none());
        assert!(kf.step(0.01, Some(Point3::origin())).is_some());
    }
}
