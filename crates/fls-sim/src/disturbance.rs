//! Seeded disturbances: indoor air currents (gusts) and rotor-wash turbulence, plus IMU noise.
//!
//! Indoors there is no wind, but the vehicle flies in its own recirculating downwash near the
//! floor and walls, and room ventilation moves the air. We model the air velocity as a
//! first-order Gauss–Markov process per axis (σ = 0.10 m/s horizontally, 0.05 m/s vertically,
//! correlation time 2 s) acting through the drag model, and a turbulent body torque as a faster
//! process (σ = 1.5·10⁻⁴ N·m, 0.05 s). These are assumptions, chosen small (the paper reports no
//! air measurements); they can be turned off (`SimConfig::disturbances`).

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::physics::Disturbance;

/// Disturbance settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DisturbanceConfig {
    /// Gust σ per horizontal axis, m/s. Default 0.10.
    pub gust_sigma_horizontal_mps: f64,
    /// Gust σ vertically, m/s. Default 0.05.
    pub gust_sigma_vertical_mps: f64,
    /// Gust correlation time, s. Default 2.0.
    pub gust_tau_s: f64,
    /// Turbulent torque σ per axis, N·m. Default 1.5e-4.
    pub torque_sigma_nm: f64,
    /// Turbulent torque correlation time, s. Default 0.05.
    pub torque_tau_s: f64,
    /// Accelerometer white noise σ per axis (after the IMU's filters), m/s². Default 0.1
    /// (vibration of a small quad after ArduPilot's filtering).
    pub accel_noise_mps2: f64,
    /// Accelerometer bias σ per axis (constant per flight), m/s². Default 0.03 (residual after
    /// calibration, cf. the file's `INS_ACCOFFS_*` of up to 0.1 m/s² being calibrated out).
    pub accel_bias_mps2: f64,
    /// Gyro white noise σ per axis, rad/s. Default 0.005.
    pub gyro_noise_radps: f64,
}

impl Default for DisturbanceConfig {
    fn default() -> Self {
        Self {
            gust_sigma_horizontal_mps: 0.10,
            gust_sigma_vertical_mps: 0.05,
            gust_tau_s: 2.0,
            torque_sigma_nm: 1.5e-4,
            torque_tau_s: 0.05,
            accel_noise_mps2: 0.1,
            accel_bias_mps2: 0.03,
            gyro_noise_radps: 0.005,
        }
    }
}

/// The disturbance and IMU-noise generator.
#[derive(Debug, Clone)]
pub struct DisturbanceModel {
    config: DisturbanceConfig,
    enabled: bool,
    rng: ChaCha8Rng,
    current: Disturbance,
    accel_bias: Vector3<f64>,
}

impl DisturbanceModel {
    /// A generator with its own random stream from `seed`; disabled means no gusts, no torque and
    /// noise-free IMU.
    pub fn new(config: DisturbanceConfig, enabled: bool, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(1);
        let mut accel_bias = Vector3::zeros();
        if enabled {
            for i in 0..3 {
                let n: f64 = StandardNormal.sample(&mut rng);
                accel_bias[i] = n * config.accel_bias_mps2;
            }
        }
        Self { config, enabled, rng, current: Disturbance::default(), accel_bias }
    }

    fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }

    /// Advances the processes by `dt_s` and returns the disturbance to apply.
    pub fn step(&mut self, dt_s: f64) -> Disturbance {
        if !self.enabled {
            return Disturbance::default();
        }
        let c = self.config;
        let phi_g = (-dt_s / c.gust_tau_s).exp();
        let kg = (1.0 - phi_g * phi_g).sqrt();
        let phi_t = (-dt_s / c.torque_tau_s).exp();
        let kt = (1.0 - phi_t * phi_t).sqrt();
        for i in 0..3 {
            let sigma = if i < 2 { c.gust_sigma_horizontal_mps } else { c.gust_sigma_vertical_mps };
            let n = self.normal();
            self.current.wind_ned_mps[i] = phi_g * self.current.wind_ned_mps[i] + kg * sigma * n;
            let n = self.normal();
            self.current.torque_body_nm[i] =
                phi_t * self.current.torque_body_nm[i] + kt * c.torque_sigma_nm * n;
        }
        self.current
    }

    /// Adds IMU noise and bias to ideal gyro and accelerometer readings.
    pub fn imu(&mut self, gyro: Vector3<f64>, accel: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        if !self.enabled {
            return (gyro, accel);
        }
        let c = self.config;
        let mut g = gyro;
        let mut a = accel + self.accel_bias;
        for i in 0..3 {
            g[i] += c.gyro_noise_radps * self.normal();
            a[i] += c.accel_noise_mps2 * self.normal();
        }
        (g, a)
    }
}
