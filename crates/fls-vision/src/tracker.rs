//! Localizer + constant-velocity filter: what a 120 Hz camera loop (the real drone's or the
//! simulator's) runs per frame to get the position and velocity that ODOMETRY needs.

use crate::camera::CameraConfig;
use crate::error::Result;
use crate::frame::GrayView;
use crate::kalman::{ConstantVelocityKf, KalmanEstimate, KalmanParams};
use crate::localizer::{AttitudePrior, Localizer, LocalizerOutput, LocalizerParams};

/// One frame's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerOutput {
    /// The localizer's verdict on this frame.
    pub measurement: LocalizerOutput,
    /// The filtered camera position and velocity in the marker frame; `None` before the first
    /// valid frame and after a gap longer than [`KalmanParams::max_gap_s`].
    pub estimate: Option<KalmanEstimate>,
}

/// A [`Localizer`] feeding a [`ConstantVelocityKf`] with the camera position (marker frame).
#[derive(Debug, Clone)]
pub struct Tracker {
    localizer: Localizer,
    filter: ConstantVelocityKf,
}

impl Tracker {
    /// A tracker with validated settings.
    pub fn new(config: &CameraConfig, localizer: LocalizerParams, filter: KalmanParams) -> Result<Self> {
        Ok(Tracker {
            localizer: Localizer::new(config, localizer)?,
            filter: ConstantVelocityKf::new(filter)?,
        })
    }

    /// The localizer (e.g. to set a yaw hint).
    pub fn localizer_mut(&mut self) -> &mut Localizer {
        &mut self.localizer
    }

    /// Forgets the previous pose and the filter state.
    pub fn reset(&mut self) {
        self.localizer.reset();
        self.filter.reset();
    }

    /// Processes a frame taken `dt_s` after the previous one.
    pub fn step(&mut self, dt_s: f64, frame: &GrayView<'_>, prior: Option<AttitudePrior>) -> TrackerOutput {
        let measurement = self.localizer.process(frame, prior);
        let z = measurement.pose.filter(|_| measurement.is_valid()).map(|p| p.camera_position_m());
        TrackerOutput { measurement, estimate: self.filter.step(dt_s, z) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{render, RenderParams};
    use crate::Pose;
    use nalgebra::{Point3, Vector3};

    #[test]
    fn rendered_flight_gives_position_and_velocity() {
        let cfg = CameraConfig::from_json_str(
            include_str!("../tests/fixtures/innomaker_gs_camera_config.json"),
            "innomaker",
        )
        .unwrap();
        let mut t = Tracker::new(&cfg, LocalizerParams::default(), KalmanParams::default()).unwrap();
        let v = Vector3::new(0.3, -0.2, 0.0);
        let dt = 1.0 / 120.0;
        let mut last = None;
        for i in 0..120 {
            let c = Point3::new(-0.15, 0.1, -1.2) + v * (i as f64 * dt);
            let (roll, pitch) = (0.02, -0.03);
            let frame =
                render(&cfg, &Pose::from_camera(c, roll, pitch, 0.3), &RenderParams::default(), 640, 480, i);
            let out = t.step(dt, &frame.view(), Some(AttitudePrior { roll_rad: roll, pitch_rad: pitch }));
            assert!(out.measurement.is_valid(), "frame {i}: {:?}", out.measurement.status);
            last = out.estimate.map(|e| (e, c));
        }
        let (e, c) = last.unwrap();
        assert!((e.position_m - c).norm() < 0.01, "{} vs {c}", e.position_m);
        assert!((e.velocity_mps - v).norm() < 0.1, "{}", e.velocity_mps);
    }
}
