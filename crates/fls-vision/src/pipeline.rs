//! The drone's camera pipeline, one for the real drone and the simulated one: a frame in, its
//! position in the vehicle's NED frame out — [`Localizer`] with the flight controller's roll and
//! pitch as the attitude prior, the DESIGN §2 conversion to NED, a constant-velocity Kalman filter
//! on the NED positions ([`CameraPipeline`]). `fls fly --position-source camera` runs it on the
//! live camera (`fls_offboard::camera_source`), `fls illuminate --localization camera` on the
//! simulator's rendered frames (`fls_sim::camera_loop`).
//!
//! **Frames.** The position is exactly what the reference controller makes of our localizer's
//! shared-memory record: the marker in the *levelled* camera frame (`fls localize --shm`,
//! [`record_xyz_from_pose`]) turned into NED by [`ned_from_localizer_record`], plus where the
//! marker's centre is in the vehicle's frame ([`PipelineConfig::marker_origin_ned_m`]: the origin
//! on the drone, where the EKF's frame is the marker's; the simulator lays its marker elsewhere).
//! [`ned_from_camera_in_marker`] is that composition for a camera position and heading. It is
//! invariant under the square marker's 90° ambiguity (the localizer may report any of the four
//! symmetric poses; the levelled record is the same for all), which is why the filter runs on the
//! NED positions rather than on marker-frame positions, which jump between the copies.
//!
//! **Attitude prior.** The camera is mounted looking down with the image's top toward the nose and
//! its x toward the right wing — the mount the reference's `(y, −x, −z)` rule presumes (DESIGN §2).
//! [`camera_prior_from_fc_attitude`] turns the flight controller's body roll and pitch into the
//! camera's roll and pitch in the marker frame; the heading does not enter (a turn about the
//! vertical changes only the camera's yaw).

use fls_core::frames::ned_from_localizer_record;
use nalgebra::{Point3, Rotation3, Vector3};

use crate::error::VisionError;
use crate::frame::GrayView;
use crate::kalman::{ConstantVelocityKf, KalmanParams};
use crate::localizer::{AttitudePrior, Localizer, LocalizerParams};
use crate::shm::record_xyz_from_pose;
use crate::{CameraConfig, Pose};

/// Settings of [`CameraPipeline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipelineConfig {
    /// The localizer. Default `LocalizerParams::default()` (our method, attitude-aided when a prior
    /// is given, 0.5 px reprojection gate).
    pub localizer: LocalizerParams,
    /// The filter on the NED positions; `None` passes each frame's position unfiltered. Default
    /// `Some(KalmanParams::default())` (σa 1 m/s², σz 1 cm, reset after a 1 s gap).
    pub filter: Option<KalmanParams>,
    /// Where the marker's centre is in the vehicle's NED frame, m. Default the origin (the drone:
    /// the EKF's frame is the marker's).
    pub marker_origin_ned_m: Point3<f64>,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineConfig {
            localizer: LocalizerParams::default(),
            filter: Some(KalmanParams::default()),
            marker_origin_ned_m: Point3::origin(),
        }
    }
}

impl PipelineConfig {
    /// Checks the fields (the localizer's and filter's own checks included); the error names the
    /// field and the value.
    ///
    /// # Errors
    /// [`VisionError::InvalidSetting`].
    pub fn validate(&self) -> Result<(), VisionError> {
        self.localizer.validate()?;
        if let Some(f) = &self.filter {
            f.validate()?;
        }
        if !(self.marker_origin_ned_m.iter().all(|v| v.is_finite())) {
            return Err(VisionError::InvalidSetting {
                field: "marker_origin_ned_m",
                value: format!("{:?}", self.marker_origin_ned_m.coords.as_slice()),
                reason: "must be finite".into(),
            });
        }
        Ok(())
    }
}

/// The NED position the reference controller forwards for a camera at `camera_in_marker_m`
/// (marker frame, m) with heading `camera_yaw_rad` (DESIGN §2): the levelled record of that camera
/// ([`record_xyz_from_pose`] of the level camera, i.e. `−Rz(yaw)ᵀ c`) through
/// [`ned_from_localizer_record`]. The one place this composition is made.
pub fn ned_from_camera_in_marker(camera_in_marker_m: &Point3<f64>, camera_yaw_rad: f64) -> Point3<f64> {
    let level = Pose::from_camera(*camera_in_marker_m, 0.0, 0.0, camera_yaw_rad);
    Point3::from(ned_from_localizer_record(&record_xyz_from_pose(&level, None)))
}

/// The camera's roll and pitch in the marker frame (the localizer's prior, dataset convention
/// `marker_from_camera = Rz Ry Rx`) for the body's roll and pitch, with the camera looking down,
/// image top to the nose, image x to the right wing (module docs).
pub fn camera_prior_from_fc_attitude(roll_rad: f64, pitch_rad: f64) -> AttitudePrior {
    // Camera x = body y (right), camera y = −body x (tail), z = z: Rz(+90°), fls-core's mounting.
    let body_from_camera = fls_core::frames::body_from_camera();
    // At heading 0 take the marker frame along the camera's axes (x right wing, y tail, z down);
    // any other heading or marker placement only adds a turn about z, i.e. changes the yaw.
    let level_from_body = Rotation3::from_euler_angles(roll_rad, pitch_rad, 0.0);
    let marker_from_camera = body_from_camera.inverse() * level_from_body * body_from_camera;
    let (roll, pitch, _) = marker_from_camera.euler_angles();
    AttitudePrior { roll_rad: roll, pitch_rad: pitch }
}

/// One localized frame in NED.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFix {
    /// Position, NED, m (filtered when the filter is on).
    pub position_ned_m: Point3<f64>,
    /// The filter's velocity, NED, m/s (`None` without the filter).
    pub velocity_ned_mps: Option<Vector3<f64>>,
    /// The frame's time, s (the frame source's clock).
    pub timestamp_s: f64,
}

/// The per-frame work, with no thread and no clock: localize, convert, filter.
#[derive(Debug, Clone)]
pub struct CameraPipeline {
    localizer: Localizer,
    filter: Option<ConstantVelocityKf>,
    last_t_s: Option<f64>,
    marker_origin_ned_m: Point3<f64>,
}

impl CameraPipeline {
    /// A pipeline for a camera config with validated settings.
    ///
    /// # Errors
    /// The config's or the settings' errors ([`VisionError::CameraConfig`],
    /// [`VisionError::InvalidSetting`]).
    pub fn new(camera: &CameraConfig, config: &PipelineConfig) -> Result<Self, VisionError> {
        Self::over(camera, None, config)
    }

    /// A pipeline localizing over a marker map (its frame is then the marker frame, placed at
    /// `marker_origin_ned_m`), or over the camera config's one marker without a map.
    ///
    /// # Errors
    /// As [`CameraPipeline::new`], and [`VisionError::MarkerMap`] for markers this camera could
    /// confuse.
    pub fn over(
        camera: &CameraConfig,
        map: Option<&crate::field::MarkerMap>,
        config: &PipelineConfig,
    ) -> Result<Self, VisionError> {
        config.validate()?;
        Ok(CameraPipeline {
            localizer: Localizer::over(camera, map, config.localizer)?,
            filter: config.filter.map(ConstantVelocityKf::new).transpose()?,
            last_t_s: None,
            marker_origin_ned_m: config.marker_origin_ned_m,
        })
    }

    /// Where the camera heads, when something knows (the simulator: its flight controller's yaw),
    /// to pick among the square marker's four symmetric poses ([`Localizer::set_yaw_hint`]).
    pub fn set_yaw_hint(&mut self, yaw_rad: Option<f64>) {
        self.localizer.set_yaw_hint(yaw_rad);
    }

    /// Processes a frame taken at `t_s`; the fix when the frame is localized, `None` when it is
    /// rejected (the filter still advances, so a long gap resets it).
    pub fn process(
        &mut self,
        frame: &GrayView<'_>,
        t_s: f64,
        prior: Option<AttitudePrior>,
    ) -> Option<CameraFix> {
        let dt_s = self.last_t_s.map_or(0.0, |t0| t_s - t0);
        self.last_t_s = Some(t_s);
        let out = self.localizer.process(frame, prior);
        let over_map = self.localizer.map().is_some();
        let measurement = out.pose.filter(|p| out.is_valid() && p.is_finite()).map(|pose| {
            if over_map {
                // Over a marker field the camera's position in the map frame *is* where it is: the
                // map is laid east/south/down like the one marker, and no heading enters. The
                // reference's levelled-record rule below turns the position with the estimated
                // heading, harmless a few decimetres from the one marker but, a metre out over a
                // field, a 0.5° heading noise becomes 9 mm (measured: 25 mm spikes at 1 m east).
                return fls_core::frames::ned_from_marker(
                    &pose.camera_position_m(),
                    &self.marker_origin_ned_m,
                );
            }
            let (_, _, yaw) = pose.camera_rpy_rad();
            self.marker_origin_ned_m + ned_from_camera_in_marker(&pose.camera_position_m(), yaw).coords
        });
        let Some(filter) = &mut self.filter else {
            return measurement.map(|p| CameraFix {
                position_ned_m: p,
                velocity_ned_mps: None,
                timestamp_s: t_s,
            });
        };
        let estimate = filter.step(dt_s, measurement);
        let (Some(_), Some(e)) = (measurement, estimate) else { return None };
        Some(CameraFix {
            position_ned_m: e.position_m,
            velocity_ned_mps: Some(e.velocity_mps),
            timestamp_s: t_s,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ned_from_camera_in_marker_is_the_levelled_record_rule_for_any_tilt() {
        // The record `fls localize --shm` writes for the true attitude, through the reference
        // controller's conversion, must give the same NED position.
        for (c, r, p, y) in [
            (Point3::new(0.2, 0.18, -1.57), 0.034, 0.146, 1.19),
            (Point3::new(-0.1, 0.05, -1.0), -0.1, 0.05, -2.5),
            (Point3::new(0.0, 0.0, -1.2), 0.0, 0.0, 0.0),
        ] {
            let pose = Pose::from_camera(c, r, p, y);
            let record = record_xyz_from_pose(&pose, Some(AttitudePrior { roll_rad: r, pitch_rad: p }));
            let want = Point3::from(ned_from_localizer_record(&record));
            assert_relative_eq!(ned_from_camera_in_marker(&c, y), want, epsilon = 1e-12);
            // Down is the height above the marker: z = −height.
            assert_relative_eq!(ned_from_camera_in_marker(&c, y).z, c.z, epsilon = 1e-12);
        }
    }

    #[test]
    fn ned_from_camera_in_marker_does_not_see_the_square_markers_90_degree_ambiguity() {
        let pose = Pose::from_camera(Point3::new(0.2, -0.1, -1.3), 0.05, -0.03, 0.7);
        let (_, _, yaw) = pose.camera_rpy_rad();
        let want = ned_from_camera_in_marker(&pose.camera_position_m(), yaw);
        for k in 1..4 {
            let turned = pose.turned_marker(k);
            let (_, _, yaw_k) = turned.camera_rpy_rad();
            let got = ned_from_camera_in_marker(&turned.camera_position_m(), yaw_k);
            assert_relative_eq!(got, want, epsilon = 1e-12);
        }
    }

    #[test]
    fn level_camera_nose_north_maps_image_right_to_east_and_image_down_to_south() {
        // Yaw 0: camera x (image right) = marker x = the right wing = east; camera y (image
        // down) = the tail = south.
        assert_relative_eq!(
            ned_from_camera_in_marker(&Point3::new(0.3, 0.1, -1.0), 0.0),
            Point3::new(-0.1, 0.3, -1.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn fc_pitch_becomes_camera_roll_and_fc_roll_becomes_minus_camera_pitch() {
        let a = 5f64.to_radians();
        let p = camera_prior_from_fc_attitude(0.0, a);
        assert_relative_eq!(p.roll_rad, a, epsilon = 1e-12);
        assert_relative_eq!(p.pitch_rad, 0.0, epsilon = 1e-12);
        let p = camera_prior_from_fc_attitude(a, 0.0);
        assert_relative_eq!(p.roll_rad, 0.0, epsilon = 1e-12);
        assert_relative_eq!(p.pitch_rad, -a, epsilon = 1e-12);
        // Combined: what roll and pitch fix is where "down" is in the camera's axes (the yaw is
        // free). From the body: down in body axes, then the mount (camera x = body y, camera
        // y = −body x, z = z) written out by hand, independently of the function's rotations.
        for (roll, pitch) in [(0.1, 0.2), (-0.15, 0.07), (0.03, -0.12)] {
            let d_body = Rotation3::from_euler_angles(roll, pitch, 0.0).inverse() * Vector3::z();
            let want = Vector3::new(d_body.y, -d_body.x, d_body.z);
            let p = camera_prior_from_fc_attitude(roll, pitch);
            let got = Rotation3::from_euler_angles(p.roll_rad, p.pitch_rad, 0.0).inverse() * Vector3::z();
            assert_relative_eq!(got, want, epsilon = 1e-12);
        }
    }

    #[test]
    fn a_rendered_flight_gives_the_ned_position_and_velocity_beside_the_marker_origin() {
        let cfg = CameraConfig::from_json_str(
            include_str!("../tests/fixtures/innomaker_gs_camera_config.json"),
            "innomaker",
        )
        .unwrap();
        let origin = Point3::new(0.5, -0.25, 0.0);
        let config = PipelineConfig { marker_origin_ned_m: origin, ..PipelineConfig::default() };
        let mut pipeline = CameraPipeline::new(&cfg, &config).unwrap();
        // The camera moves in the marker frame; in NED (marker x east, y south) that is north
        // +0.2, east +0.3 m/s.
        let v = Vector3::new(0.3, -0.2, 0.0);
        let dt = 1.0 / 120.0;
        let (roll, pitch) = (0.02, -0.03);
        let mut last = None;
        for i in 0..120u32 {
            let c = Point3::new(-0.15, 0.1, -1.2) + v * (f64::from(i) * dt);
            let pose = Pose::from_camera(c, roll, pitch, 0.0);
            let frame = crate::render::render(
                &cfg,
                &pose,
                &crate::render::RenderParams::default(),
                640,
                480,
                i.into(),
            );
            let prior = AttitudePrior { roll_rad: roll, pitch_rad: pitch };
            let fix = pipeline.process(&frame.view(), f64::from(i) * dt, Some(prior));
            assert!(fix.is_some(), "frame {i} rejected");
            last = fix.map(|f| (f, c));
        }
        let (fix, c) = last.unwrap();
        let want = origin + ned_from_camera_in_marker(&c, 0.0).coords;
        assert!((fix.position_ned_m - want).norm() < 0.01, "{} vs {want}", fix.position_ned_m);
        let v_ned = fix.velocity_ned_mps.unwrap();
        assert!((v_ned - Vector3::new(0.2, 0.3, 0.0)).norm() < 0.1, "{v_ned}");
    }

    #[test]
    fn validate_names_the_field() {
        let c = PipelineConfig {
            marker_origin_ned_m: Point3::new(0.0, f64::NAN, 0.0),
            ..PipelineConfig::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("marker_origin_ned_m"));
        let c = PipelineConfig {
            filter: Some(KalmanParams { max_gap_s: 0.0, ..KalmanParams::default() }),
            ..PipelineConfig::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("max_gap_s"));
    }
}
