//! [`CameraSource`]: the drone's own localizer as a [`PositionSource`] — camera frames in,
//! ODOMETRY positions out (`fls fly --position-source camera`; issue 5, DESIGN §2, §5).
//!
//! A thread pulls frames from any [`FrameSource`] (the V4L2 camera on the drone, a fake in tests),
//! runs fls-vision's [`CameraPipeline`] on each — the one the simulated drone runs too: the
//! localizer with the flight controller's roll and pitch as the attitude prior, the DESIGN §2
//! conversion to NED, a constant-velocity Kalman filter — and leaves the newest frame's result for
//! [`PositionSource::poll`], which the MAVLink forwarder calls at 120 Hz. A rejected frame leaves
//! nothing: `poll` then returns `None` and the mission's localization failsafe counts the gap, as
//! with the reference's invalid record. What is forwarded is exactly what the reference
//! controller makes of our localizer's shared-memory record, so `--position-source camera` and
//! `fls localize --shm` + `--position-source shm` fly the same numbers (`fls_vision::pipeline`).
//!
//! The flight controller's attitude comes from ATTITUDE, handed over by
//! [`PositionSource::observe_attitude`]; one older than [`CameraSourceConfig::max_attitude_age_s`]
//! is not used (the localizer then solves without a prior).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

/// The settings of the pipeline inside [`CameraSourceConfig`].
pub use fls_vision::pipeline::PipelineConfig;
use fls_vision::pipeline::{camera_prior_from_fc_attitude, CameraPipeline};
use fls_vision::{CameraConfig, FrameSource, VisionError};

use crate::mavlink_vehicle::{FcAttitude, PositionSample, PositionSource};

/// Settings of [`CameraSource`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraSourceConfig {
    /// The camera pipeline (localizer, filter; the marker at the NED origin). Default
    /// `PipelineConfig::default()`.
    pub pipeline: PipelineConfig,
    /// The oldest flight-controller attitude used as the prior, s. Default 0.1: five ATTITUDE
    /// periods at the 50 Hz the link requests (`LinkConfig::telemetry_rate_hz`); at the letters'
    /// tilt rates (a few °/s) 0.1 s is a few tenths of a degree, the prior's own error.
    pub max_attitude_age_s: f64,
}

impl Default for CameraSourceConfig {
    fn default() -> Self {
        CameraSourceConfig { pipeline: PipelineConfig::default(), max_attitude_age_s: 0.1 }
    }
}

impl CameraSourceConfig {
    /// Checks the fields (the localizer's and filter's own checks included); the error names the
    /// field and the value.
    ///
    /// # Errors
    /// [`VisionError::InvalidSetting`].
    pub fn validate(&self) -> Result<(), VisionError> {
        self.pipeline.validate()?;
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
        let pipeline = CameraPipeline::new(camera, &config.pipeline)?;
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

    #[test]
    fn validate_names_the_field() {
        let c = CameraSourceConfig { max_attitude_age_s: f64::NAN, ..CameraSourceConfig::default() };
        assert!(c.validate().unwrap_err().to_string().contains("max_attitude_age_s"));
        let c = CameraSourceConfig {
            pipeline: PipelineConfig {
                filter: Some(fls_vision::KalmanParams { max_gap_s: 0.0, ..Default::default() }),
                ..PipelineConfig::default()
            },
            ..CameraSourceConfig::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("max_gap_s"));
    }
}
