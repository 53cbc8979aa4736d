//! [`CameraSource`]: the drone's own localizer as a [`PositionSource`] — camera frames in,
//! ODOMETRY positions out (`fls fly --position-source camera`; issue 5, DESIGN §2, §5).
//!
//! A thread pulls frames from any [`FrameSource`] (the V4L2 camera on the drone, a fake in tests),
//! runs [`CameraPipeline`] on each — `fls_vision::Localizer` with the flight controller's roll and
//! pitch as the attitude prior, the DESIGN §2 conversion to NED, a constant-velocity Kalman filter
//! — and leaves the newest frame's result for [`PositionSource::poll`], which the MAVLink
//! forwarder calls at 120 Hz. A rejected frame leaves nothing: `poll` then returns `None` and the
//! mission's localization failsafe counts the gap, as with the reference's invalid record.
//!
//! **Frames.** What is forwarded is exactly what the reference controller makes of our
//! localizer's shared-memory record: the marker in the *levelled* camera frame (`fls localize
//! --shm`, [`fls_vision::shm::record_xyz_from_pose`]) turned into NED by
//! [`ned_from_localizer_record`] — so `--position-source camera` and `fls localize --shm` +
//! `--position-source shm` fly the same numbers. [`ned_from_camera_in_marker`] is that composition
//! for a camera position and heading. It is invariant under the square marker's 90° ambiguity
//! (the localizer may report any of the four symmetric poses; the levelled record is the same
//! for all), which is why the filter runs on the NED positions rather than inside
//! `fls_vision::Tracker` on marker-frame positions, which jump between the copies.
//!
//! **Attitude prior.** The camera is mounted looking down with the image's top toward the nose
//! and its x toward the right wing — the mount the reference's `(y, −x, −z)` rule presumes
//! (DESIGN §2) and the simulator's camera loop uses. [`camera_prior_from_fc_attitude`] turns the
//! flight controller's body roll and pitch (ATTITUDE, handed over by
//! [`PositionSource::observe_attitude`]) into the camera's roll and pitch in the marker frame;
//! the heading does not enter (a turn about the vertical changes only the camera's yaw). An
//! attitude older than [`CameraSourceConfig::max_attitude_age_s`] is not used (the localizer then
//! solves without a prior).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use fls_core::frames::ned_from_localizer_record;
use fls_vision::shm::record_xyz_from_pose;
use fls_vision::{
    AttitudePrior, CameraConfig, ConstantVelocityKf, FrameSource, GrayView, KalmanParams, Localizer,
    LocalizerParams, Pose, VisionError,
};
use nalgebra::{Point3, Rotation3, Vector3};

use crate::mavlink_vehicle::{FcAttitude, PositionSample, PositionSource};

/// Settings of [`CameraSource`] and [`CameraPipeline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraSourceConfig {
    /// The localizer. Default `LocalizerParams::default()` (our method, attitude-aided when a prior
    /// is given, 0.5 px reprojection gate).
    pub localizer: LocalizerParams,
    /// The filter on the NED positions; `None` forwards each frame's position unfiltered. Default
    /// `Some(KalmanParams::default())` (σa 1 m/s², σz 1 cm, reset after a 1 s gap).
    pub filter: Option<KalmanParams>,
    /// The oldest flight-controller attitude used as the prior, s. Default 0.1: five ATTITUDE
    /// periods at the 50 Hz the link requests (`LinkConfig::telemetry_rate_hz`); at the letters'
    /// tilt rates (a few °/s) 0.1 s is a few tenths of a degree, the prior's own error.
    pub max_attitude_age_s: f64,
}

impl Default for CameraSourceConfig {
    fn default() -> Self {
        CameraSourceConfig {
            localizer: LocalizerParams::default(),
            filter: Some(KalmanParams::default()),
            max_attitude_age_s: 0.1,
        }
    }
}

impl CameraSourceConfig {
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
        if !(self.max_attitude_age_s >= 0.0 && self.max_attitude_age_s.is_finite()) {
            return Err(VisionError::InvalidSetting {
                field: "max_attitude_age_s",
                value: self.max_attitude_age_s.to_string(),
                reason: "must be finite and >= 0".into(),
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

/// The per-frame work of [`CameraSource`], with no thread and no clock: localize, convert, filter.
#[derive(Debug, Clone)]
pub struct CameraPipeline {
    localizer: Localizer,
    filter: Option<ConstantVelocityKf>,
    last_t_s: Option<f64>,
}

impl CameraPipeline {
    /// A pipeline for a camera config with validated settings.
    ///
    /// # Errors
    /// The config's or the settings' errors ([`VisionError::CameraConfig`],
    /// [`VisionError::InvalidSetting`]).
    pub fn new(camera: &CameraConfig, config: &CameraSourceConfig) -> Result<Self, VisionError> {
        config.validate()?;
        Ok(CameraPipeline {
            localizer: Localizer::new(camera, config.localizer)?,
            filter: config.filter.map(ConstantVelocityKf::new).transpose()?,
            last_t_s: None,
        })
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
        let measurement = out.pose.filter(|p| out.is_valid() && p.is_finite()).map(|pose| {
            let (_, _, yaw) = pose.camera_rpy_rad();
            ned_from_camera_in_marker(&pose.camera_position_m(), yaw)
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

/// Counters of a [`CameraSource`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CameraStats {
    /// Frames processed.
    pub frames: u64,
    /// Frames localized (each left a fix).
    pub localized: u64,
    /// Frames processed with the flight controller's attitude as the prior.
    pub with_prior: u64,
    /// Whether the frame source ended (a finite source) or failed; the thread has stopped.
    pub ended: bool,
    /// The frame source's error, when it failed (it names the file or device).
    pub error: Option<String>,
}

#[derive(Debug, Default)]
struct Shared {
    /// The newest frame's sequence number (1-based) and its fix.
    latest: Mutex<(u64, Option<PositionSample>)>,
    attitude: Mutex<Option<FcAttitude>>,
    stats: Mutex<CameraStats>,
}

fn locked<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // The values are plain data written whole; a panicked writer cannot leave them half-made.
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The live localizer as a [`PositionSource`]: a thread running [`CameraPipeline`] on the frames
/// of a [`FrameSource`]. Dropping it stops the thread (after the frame source's current
/// `next_frame` returns: within a frame period, or the camera's frame timeout).
pub struct CameraSource {
    shared: Arc<Shared>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    polled: u64,
}

impl std::fmt::Debug for CameraSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraSource").field("stats", &self.stats()).finish_non_exhaustive()
    }
}

impl CameraSource {
    /// Starts the thread on `frames`.
    ///
    /// # Errors
    /// [`CameraPipeline::new`]'s.
    pub fn spawn<S>(frames: S, camera: &CameraConfig, config: CameraSourceConfig) -> Result<Self, VisionError>
    where
        S: FrameSource + Send + 'static,
    {
        let pipeline = CameraPipeline::new(camera, &config)?;
        let shared = Arc::new(Shared::default());
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (shared, stop) = (shared.clone(), stop.clone());
            std::thread::Builder::new()
                .name("fls-camera".into())
                .spawn(move || run(frames, pipeline, config.max_attitude_age_s, &shared, &stop))
                .map_err(|e| VisionError::InvalidSetting {
                    field: "camera thread",
                    value: String::new(),
                    reason: format!("cannot start: {e}"),
                })?
        };
        Ok(CameraSource { shared, stop, thread: Some(thread), polled: 0 })
    }

    /// The counters so far.
    pub fn stats(&self) -> CameraStats {
        locked(&self.shared.stats).clone()
    }

    /// A handle that reads the counters after the source is boxed into a
    /// [`crate::mavlink_vehicle::MavlinkVehicle`].
    pub fn stats_handle(&self) -> CameraStatsHandle {
        CameraStatsHandle(self.shared.clone())
    }
}

/// Reads a [`CameraSource`]'s counters from elsewhere (see [`CameraSource::stats_handle`]).
#[derive(Debug, Clone)]
pub struct CameraStatsHandle(Arc<Shared>);

impl CameraStatsHandle {
    /// The counters so far.
    pub fn stats(&self) -> CameraStats {
        locked(&self.0.stats).clone()
    }
}

fn run<S: FrameSource>(
    mut frames: S,
    mut pipeline: CameraPipeline,
    max_attitude_age_s: f64,
    shared: &Shared,
    stop: &AtomicBool,
) {
    let start = Instant::now();
    let mut sequence = 0u64;
    while !stop.load(Ordering::SeqCst) {
        let frame = match frames.next_frame() {
            Ok(Some(frame)) => frame,
            Ok(None) => break,
            Err(e) => {
                locked(&shared.stats).error = Some(e.to_string());
                break;
            }
        };
        let t_s = frame.timestamp_s.unwrap_or_else(|| start.elapsed().as_secs_f64());
        let attitude = *locked(&shared.attitude);
        let prior = attitude
            .filter(|a| a.received.elapsed().as_secs_f64() <= max_attitude_age_s)
            .filter(|a| a.roll_rad.is_finite() && a.pitch_rad.is_finite())
            .map(|a| camera_prior_from_fc_attitude(a.roll_rad, a.pitch_rad));
        let fix = pipeline.process(&frame.view, t_s, prior);
        sequence += 1;
        *locked(&shared.latest) = (
            sequence,
            fix.map(|f| PositionSample {
                position_ned_m: f.position_ned_m,
                timestamp_s: Some(f.timestamp_s),
                velocity_ned_mps: f.velocity_ned_mps,
            }),
        );
        let mut stats = locked(&shared.stats);
        stats.frames += 1;
        stats.localized += u64::from(fix.is_some());
        stats.with_prior += u64::from(prior.is_some());
    }
    locked(&shared.stats).ended = true;
}

impl PositionSource for CameraSource {
    fn poll(&mut self) -> Option<PositionSample> {
        let (sequence, fix) = *locked(&self.shared.latest);
        if sequence == self.polled {
            return None;
        }
        self.polled = sequence;
        fix
    }

    fn observe_attitude(&mut self, attitude: Option<FcAttitude>) {
        *locked(&self.shared.attitude) = attitude;
    }
}

impl Drop for CameraSource {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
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
    fn validate_names_the_field() {
        let c = CameraSourceConfig { max_attitude_age_s: f64::NAN, ..CameraSourceConfig::default() };
        assert!(c.validate().unwrap_err().to_string().contains("max_attitude_age_s"));
        let c = CameraSourceConfig {
            filter: Some(KalmanParams { max_gap_s: 0.0, ..KalmanParams::default() }),
            ..CameraSourceConfig::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("max_gap_s"));
    }
}
