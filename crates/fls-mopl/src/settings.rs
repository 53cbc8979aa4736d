//! Planner settings.

use serde::{Deserialize, Serialize};

use crate::PlanError;

/// How a segment's motion is sampled into setpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// The analytic profile sampled exactly at multiples of τ: never faster than `speed`, never
    /// changing speed by more than `accel·τ` between setpoints, ending exactly at the segment's end.
    #[default]
    Exact,
    /// The original planner's discretisation, reproduced step by step (reference/mopl/ALGORITHM.md),
    /// so the trajectories the paper flew can be regenerated.
    Reference,
}

impl Profile {
    /// The spelling on the command line and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Reference => "reference",
        }
    }
}

/// The settings of one planning run (DESIGN §4 `fls plan`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlannerSettings {
    /// Setpoints per second; τ = 1/fps. Default 30 (the paper).
    pub fps: f64,
    /// Maximum speed along the path, m/s. Default 0.75 (the paper's E and N).
    pub speed_mps: f64,
    /// Acceleration and deceleration, m/s²; 0 means constant speed. Default 0.1 (the paper's E and N).
    pub accel_mps2: f64,
    /// Letter width, m. Default 0.4 (the paper).
    pub width_m: f64,
    /// Letter height, m. Default 0.6 (the paper).
    pub height_m: f64,
    /// Sampling profile. Default [`Profile::Exact`].
    pub profile: Profile,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            fps: 30.0,
            speed_mps: 0.75,
            accel_mps2: 0.1,
            width_m: 0.4,
            height_m: 0.6,
            profile: Profile::Exact,
        }
    }
}

impl PlannerSettings {
    /// τ, s.
    pub fn tau_s(&self) -> f64 {
        1.0 / self.fps
    }

    /// Checks every field; the error names the field, its value and the bound.
    pub fn validate(&self) -> Result<(), PlanError> {
        let positive = [
            ("fps", self.fps),
            ("speed", self.speed_mps),
            ("width", self.width_m),
            ("height", self.height_m),
        ];
        for (field, value) in positive {
            if !value.is_finite() || value <= 0.0 {
                return Err(PlanError::InvalidSetting {
                    field,
                    value,
                    bound: "must be a finite number greater than 0",
                });
            }
        }
        if !self.accel_mps2.is_finite() || self.accel_mps2 < 0.0 {
            return Err(PlanError::InvalidSetting {
                field: "accel",
                value: self.accel_mps2,
                bound: "must be a finite number ≥ 0 (0 means constant speed)",
            });
        }
        if self.fps > 10_000.0 {
            return Err(PlanError::InvalidSetting {
                field: "fps",
                value: self.fps,
                bound: "must be at most 10000",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let s = PlannerSettings::default();
        assert_eq!((s.fps, s.speed_mps, s.accel_mps2, s.width_m, s.height_m), (30.0, 0.75, 0.1, 0.4, 0.6));
        s.validate().unwrap();
    }

    #[test]
    fn each_bad_field_is_named() {
        type Breaker = fn(&mut PlannerSettings);
        let cases: [(Breaker, &str); 6] = [
            (|s| s.fps = 0.0, "fps"),
            (|s| s.speed_mps = f64::NAN, "speed"),
            (|s| s.width_m = -1.0, "width"),
            (|s| s.height_m = f64::INFINITY, "height"),
            (|s| s.accel_mps2 = -0.1, "accel"),
            (|s| s.fps = -30.0, "fps"),
        ];
        for (break_it, field) in cases {
            let mut s = PlannerSettings::default();
            break_it(&mut s);
            let err = s.validate().unwrap_err().to_string();
            assert!(err.contains(&format!("`{field}`")), "{err}");
        }
    }
}
