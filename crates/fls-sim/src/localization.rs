//! The external position source: what the companion computer forwards to the flight controller.
//!
//! [`LocalizationSource`] is the seam where the camera pipeline plugs in (render a frame of the
//! floor marker from the true pose, run the localizer). For now [`TruthWithNoise`] stands in for
//! it: the true position plus the error of an attitude-aided marker localizer, at the camera's
//! rate, with the latency of capture, processing and the serial link.
//!
//! Error figures (see `docs/simulator.md`): the reference vision set gives a median of 4.4 mm for
//! the marker position in the camera frame with float centroids and refinement
//! (`reference/vision/README.md`); a localizer that takes roll and pitch from the IMU turns that
//! into a position of similar quality. A Gaussian with σ per axis has a 3-D median of 1.54 σ, so
//! 4.4 mm is σ ≈ 3 mm; we start from the more cautious σ = 5 mm horizontally and 8 mm vertically
//! (depth is the worst-conditioned direction of a small planar marker), a bias that wanders with
//! σ = 3 mm over ≈ 10 s (calibration and lens-model residuals change as the marker moves across
//! the image), and 2 % dropped frames (frames where the blob count is not 4).

use nalgebra::{Point3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::SimError;

/// The true state a localization source may look at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthSample {
    /// Simulation time, s.
    pub time_s: f64,
    /// True position, NED, m.
    pub position_ned_m: Point3<f64>,
    /// True velocity, NED, m/s.
    pub velocity_ned_mps: Vector3<f64>,
    /// True attitude (body → NED).
    pub attitude: UnitQuaternion<f64>,
}

/// One position estimate of the source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionFix {
    /// When the camera exposed the frame, s.
    pub capture_time_s: f64,
    /// When the flight controller has it (capture + processing + link), s.
    pub arrival_time_s: f64,
    /// The estimated position, NED, m.
    pub position_ned_m: Point3<f64>,
}

/// A source of external position estimates.
///
/// The simulator calls [`LocalizationSource::poll`] at every physics step with the truth at that
/// moment; the source decides whether it captures a frame then and returns the fix it will
/// deliver (with its arrival time), or `None`. Fixes must be returned in order of arrival.
pub trait LocalizationSource {
    /// Looks at the truth at `truth.time_s`; returns a fix when a frame is captured and localized.
    fn poll(&mut self, truth: &TruthSample) -> Option<PositionFix>;
    /// The nominal rate of fixes, Hz.
    fn rate_hz(&self) -> f64;
    /// The name logged as `localization` (`truth`, `camera`).
    fn name(&self) -> &'static str;
    /// A height fix (NED z, m) from a sensor of its own (the FLS's rangefinder) while `poll` gives
    /// no full fixes, fused into the height alone. Default: none.
    fn poll_height(&mut self, _truth: &TruthSample) -> Option<f64> {
        None
    }
}

/// Settings of [`TruthWithNoise`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LocalizationNoise {
    /// Frame rate, Hz. Default 120 (paper §2, DESIGN §5).
    pub rate_hz: f64,
    /// White noise σ per horizontal axis, m. Default 0.005.
    pub sigma_horizontal_m: f64,
    /// White noise σ vertically, m. Default 0.008.
    pub sigma_vertical_m: f64,
    /// Stationary σ of the slowly wandering bias per axis, m. Default 0.003.
    pub bias_sigma_m: f64,
    /// Correlation time of the bias (first-order Gauss–Markov), s. Default 10.
    pub bias_tau_s: f64,
    /// Probability that a frame yields no estimate. Default 0.02.
    pub dropout_probability: f64,
    /// Capture latency (exposure middle to frame in memory), s. Default 0.0042 (half of the
    /// 8.3 ms frame period at 120 Hz; global-shutter readout).
    pub capture_latency_s: f64,
    /// Processing latency, s. Default 0.001 (the reference pipeline's ≈ 90 µs median per frame on
    /// this machine kind, `reference/vision/README.md`, plus scheduling and shared memory).
    pub processing_latency_s: f64,
    /// Serial-link latency, s. Default 0.0025 (an ODOMETRY frame of ≈ 230 bytes at 921 600 baud,
    /// DESIGN §5, is 2.5 ms on the wire).
    pub link_latency_s: f64,
    /// Perfect localization: no noise, bias or dropouts (latency stays). Default false.
    pub perfect: bool,
}

impl Default for LocalizationNoise {
    fn default() -> Self {
        Self {
            rate_hz: 120.0,
            sigma_horizontal_m: 0.005,
            sigma_vertical_m: 0.008,
            bias_sigma_m: 0.003,
            bias_tau_s: 10.0,
            dropout_probability: 0.02,
            capture_latency_s: 0.0042,
            processing_latency_s: 0.001,
            link_latency_s: 0.0025,
            perfect: false,
        }
    }
}

impl LocalizationNoise {
    /// Total latency from exposure to the flight controller, s.
    pub fn latency_s(&self) -> f64 {
        self.capture_latency_s + self.processing_latency_s + self.link_latency_s
    }

    /// The same source without any error: perfect (no noise, bias or dropouts) and no latency — the
    /// true position as it is, when it is (the attribution's "perfect localization").
    pub fn exact(self) -> Self {
        Self { perfect: true, capture_latency_s: 0.0, processing_latency_s: 0.0, link_latency_s: 0.0, ..self }
    }

    /// Checks the fields; the error names the field, its value and the bound.
    ///
    /// # Errors
    /// [`SimError::OutOfRange`].
    pub fn validate(&self) -> Result<(), SimError> {
        let check = |field: &str, v: f64, ok: bool, bound: &str| {
            if ok && v.is_finite() {
                Ok(())
            } else {
                Err(SimError::OutOfRange {
                    field: format!("localization.{field}"),
                    value: v,
                    bound: bound.into(),
                })
            }
        };
        check("rate_hz", self.rate_hz, self.rate_hz > 0.0 && self.rate_hz <= 1000.0, "must be in (0, 1000]")?;
        check("sigma_horizontal_m", self.sigma_horizontal_m, self.sigma_horizontal_m >= 0.0, "must be ≥ 0")?;
        check("sigma_vertical_m", self.sigma_vertical_m, self.sigma_vertical_m >= 0.0, "must be ≥ 0")?;
        check("bias_sigma_m", self.bias_sigma_m, self.bias_sigma_m >= 0.0, "must be ≥ 0")?;
        check("bias_tau_s", self.bias_tau_s, self.bias_tau_s > 0.0, "must be > 0")?;
        check(
            "dropout_probability",
            self.dropout_probability,
            (0.0..1.0).contains(&self.dropout_probability),
            "must be in [0, 1)",
        )?;
        for (f, v) in [
            ("capture_latency_s", self.capture_latency_s),
            ("processing_latency_s", self.processing_latency_s),
            ("link_latency_s", self.link_latency_s),
        ] {
            check(f, v, (0.0..=0.5).contains(&v), "must be in [0, 0.5]")?;
        }
        Ok(())
    }
}

/// Truth plus noise, bias, dropouts and latency.
#[derive(Debug, Clone)]
pub struct TruthWithNoise {
    noise: LocalizationNoise,
    rng: ChaCha8Rng,
    bias_m: Vector3<f64>,
    next_capture_s: f64,
    frame: u64,
}

impl TruthWithNoise {
    /// A source with its own random stream from `seed`.
    pub fn new(noise: LocalizationNoise, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(2);
        let mut bias_m = Vector3::zeros();
        if !noise.perfect {
            for i in 0..3 {
                let n: f64 = StandardNormal.sample(&mut rng);
                bias_m[i] = n * noise.bias_sigma_m;
            }
        }
        Self { noise, rng, bias_m, next_capture_s: 0.0, frame: 0 }
    }

    /// The settings.
    pub fn noise(&self) -> &LocalizationNoise {
        &self.noise
    }
}

impl LocalizationSource for TruthWithNoise {
    fn poll(&mut self, truth: &TruthSample) -> Option<PositionFix> {
        if truth.time_s + 1e-9 < self.next_capture_s {
            return None;
        }
        self.frame += 1;
        let period = 1.0 / self.noise.rate_hz;
        self.next_capture_s = self.frame as f64 * period;
        let n = self.noise;
        let arrival = truth.time_s + n.latency_s();
        if n.perfect {
            return Some(PositionFix {
                capture_time_s: truth.time_s,
                arrival_time_s: arrival,
                position_ned_m: truth.position_ned_m,
            });
        }
        // First-order Gauss–Markov bias, exact discretisation.
        let phi = (-period / n.bias_tau_s).exp();
        let drive = n.bias_sigma_m * (1.0 - phi * phi).sqrt();
        let mut white = Vector3::zeros();
        for i in 0..3 {
            let b: f64 = StandardNormal.sample(&mut self.rng);
            self.bias_m[i] = phi * self.bias_m[i] + drive * b;
            let w: f64 = StandardNormal.sample(&mut self.rng);
            white[i] = w * if i < 2 { n.sigma_horizontal_m } else { n.sigma_vertical_m };
        }
        let dropped = self.rng.gen::<f64>() < n.dropout_probability;
        if dropped {
            return None;
        }
        Some(PositionFix {
            capture_time_s: truth.time_s,
            arrival_time_s: arrival,
            position_ned_m: truth.position_ned_m + self.bias_m + white,
        })
    }

    fn rate_hz(&self) -> f64 {
        self.noise.rate_hz
    }

    fn name(&self) -> &'static str {
        "truth"
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn exact_has_no_error_and_no_latency() {
        let n = LocalizationNoise::default().exact();
        assert!(n.perfect && n.latency_s() == 0.0);
        assert_eq!(n.rate_hz, LocalizationNoise::default().rate_hz);
    }

    use super::*;

    fn truth(t: f64) -> TruthSample {
        TruthSample {
            time_s: t,
            position_ned_m: Point3::new(0.0, 0.0, -1.0),
            velocity_ned_mps: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
        }
    }

    #[test]
    fn rate_latency_and_noise_statistics() {
        let mut src = TruthWithNoise::new(LocalizationNoise::default(), 7);
        let dt = 1.0 / 1200.0;
        let mut fixes = Vec::new();
        for k in 0..120_000 {
            if let Some(f) = src.poll(&truth(k as f64 * dt)) {
                fixes.push(f);
            }
        }
        // 100 s at 120 Hz with 2 % dropouts.
        assert!((11_500..=11_900).contains(&fixes.len()), "{}", fixes.len());
        let f = fixes[0];
        assert!((f.arrival_time_s - f.capture_time_s - 0.0077).abs() < 1e-9);
        let n = fixes.len() as f64;
        let var_z: f64 = fixes.iter().map(|f| (f.position_ned_m.z + 1.0).powi(2)).sum::<f64>() / n;
        let var_x: f64 = fixes.iter().map(|f| f.position_ned_m.x.powi(2)).sum::<f64>() / n;
        // σ² = white² + bias² (the bias is slow, so over 100 s its sample variance is rough).
        assert!(var_x.sqrt() > 0.004 && var_x.sqrt() < 0.009, "{}", var_x.sqrt());
        assert!(var_z.sqrt() > 0.007 && var_z.sqrt() < 0.012, "{}", var_z.sqrt());
    }

    #[test]
    fn seeds_differ_and_repeat() {
        let run = |seed| {
            let mut s = TruthWithNoise::new(LocalizationNoise::default(), seed);
            (0..100)
                .filter_map(|k| s.poll(&truth(k as f64 / 120.0)))
                .map(|f| f.position_ned_m)
                .collect::<Vec<_>>()
        };
        assert_eq!(run(1), run(1));
        assert_ne!(run(1), run(2));
    }
}
