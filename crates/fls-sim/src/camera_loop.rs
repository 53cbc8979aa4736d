//! Camera in the loop: the simulated FLS localizes itself from *rendered* frames of the floor
//! marker, as the real one does from its camera (paper §2; DESIGN §1, §2, §5).
//!
//! [`CameraLocalization`] is a [`LocalizationSource`]. At every frame (120 Hz) it
//!
//! 1. puts the downward camera where the true body pose puts it (the extrinsics below),
//! 2. renders what the camera sees of the marker with `fls_vision::render` — Gaussian spots through
//!    the full lens model, the spots smeared by the image motion over the exposure, read noise,
//!    optional distractors (fixed bright points on the floor),
//! 3. runs the real drone's camera pipeline, `fls_vision::pipeline::CameraPipeline` (localizer →
//!    the reference controller's conversion of the levelled record to NED → constant-velocity
//!    Kalman filter on the NED positions), with the flight controller's roll and pitch as the
//!    attitude prior — the truth plus a modelled AHRS error, because the simulator's flight
//!    controller uses the true attitude internally (see `flight_controller.rs`) and a prior
//!    without error would flatter the loop — and its yaw as the hint among the marker's four
//!    symmetric poses,
//! 4. removes the camera's lever arm,
//! 5. delivers it with the pipeline's latency (capture + processing + link).
//!
//! A frame the localizer rejects gives no fix: the flight controller dead-reckons, and the mission
//! runner's localization failsafe (1 s without a fix, DESIGN §5) handles long gaps.
//!
//! **Why this lives in `fls-sim`.** The simulator stands in for the drone, and on the drone the
//! companion computer runs the localizer on its own camera: the renderer is the simulator's camera.
//! DESIGN §1 lists the camera renderer under `fls-sim`, and `fls-vision` depends only on
//! `fls-core`, so `fls-sim → fls-vision` keeps the dependency rule (`fls-sim` still does not depend
//! on `fls-offboard`). No feature gate: it is a few hundred lines on a crate that is already built.
//!
//! **Frames.** The marker frame (DESIGN §2) has its origin at the marker's centre on the floor and
//! z into the floor. We lay it with x east and y south: then a camera with the image's top toward
//! the nose, flying nose north, has yaw 0 in the marker frame, and the DESIGN §2 rule that the
//! reference controller applies to the levelled record, NED = `(y, −x, −z)`, gives the same
//! position as [`ned_from_marker`] (test `ned_from_marker_matches_the_reference_record_rule`).
//!
//! **Extrinsics.** Optical axis along the body's z (down), image x along the body's y (right), image
//! y along −x (toward the tail): the image's top is the nose. The camera's position on the body is
//! `VISO_POS_X/Y/Z` of the parameter file — all 0 in the FLS v5.3 file, i.e. the reference treats
//! the camera as at the vehicle's reference point — and [`CameraLoopConfig::camera_offset_body_m`]
//! overrides it.
//!
//! **On the floor.** Resting on the floor the camera is a few millimetres above the LEDs and sees
//! none of them, but the flight controller needs a healthy estimate to arm (DESIGN §5), and after
//! touchdown it needs a sane one to detect the landing. While the vehicle rests on the floor (true
//! height below [`CameraLoopConfig::on_floor_height_m`] and slower than 5 cm/s — what the FLS's
//! downward rangefinder, its height source `EK3_SRC1_POSZ = 2`, and the landing detector know) and
//! the camera has no fix, the source reports the last known horizontal position — the surveyed
//! launch spot ([`CameraLoopConfig::launch_position_ned_m`], a constant, not the truth) before the
//! first camera fix, the last camera fix after — at floor height. That is the role of ArduPilot
//! EKF3's constant-position fusion while it has no aiding on the ground. In the air only camera
//! fixes are delivered; the few tenths of a second between lift-off and the marker entering the
//! view, and the last centimetres of the landing, are dead-reckoned.
use std::sync::{Arc, Mutex};

use nalgebra::{Point2, Point3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use fls_vision::pipeline::{camera_prior_from_fc_attitude, CameraPipeline, PipelineConfig};
use fls_vision::render::{RenderParams, Renderer};
use fls_vision::{CameraConfig, MarkerMap, Pose};

use crate::localization::{LocalizationSource, PositionFix, TruthSample};
use crate::params::Params;
use crate::SimError;

/// The reference camera (innomaker global-shutter, 640×480) with the reference 4 cm marker
/// (`reference/camera/innomaker_gs_camera_config.json`, copied verbatim).
pub const INNOMAKER_CONFIG_JSON: &str = include_str!("../data/innomaker_gs_camera_config.json");

/// Settings of [`CameraLocalization`]. Defaults are the reference drone's (sources on each field).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraLoopConfig {
    /// Intrinsics, distortion and marker points. Default: the innomaker config
    /// ([`INNOMAKER_CONFIG_JSON`]) with its marker scaled to `marker_side_m`.
    pub camera: CameraConfig,
    /// A marker field instead of the config's one marker (issue 30): the renderer draws every LED
    /// of the map and the pipeline localizes over it; the map's frame is the marker frame, at
    /// `pipeline.marker_origin_ned_m`. `marker_side_m` then does not apply. Default none.
    pub map: Option<MarkerMap>,
    /// LEDs of the map not drawn (a cable or a foot over them): `(marker index, LED index)` in the
    /// map's order. Such a marker cannot be identified while they are hidden. Default none.
    pub hidden_leds: Vec<(usize, usize)>,
    /// The marker's side length, m: the config's `marker_points` are scaled to it. Default 0.04,
    /// the reference marker. At the letters' 1.0–1.6 m it spans 27–17 px, enough for the
    /// attitude-aided localizer (fls-vision README: 4–6 mm median at 1.3–1.8 m with a 0.3° prior);
    /// a larger marker would sharpen tilt but leave the view sooner and needs more height before
    /// it is seen after lift-off (`docs/simulator.md`, camera loop).
    pub marker_side_m: f64,
    /// Image size, pixels. Default 640×480 (the reference frames, DESIGN §5).
    pub image_size_px: (usize, usize),
    /// Frame rate, Hz. Default 120 (paper §2, DESIGN §5).
    pub rate_hz: f64,
    /// Exposure time, s; the spots are smeared by the image motion over it. Default 0.002 (an
    /// assumption: bright IR LEDs behind an 850 nm band-pass filter allow short global-shutter
    /// exposures; the paper does not give it).
    pub exposure_s: f64,
    /// Spot shape and sensor noise. Default `RenderParams::default()` (σ 1.5 px, peak 1200 DN,
    /// read noise 1.5 DN; within the reference data set's ranges, `ground_truth.json` → `ranges`).
    pub render: RenderParams,
    /// Fixed bright points on the floor (reflections, other lights), marker frame, m. Default none.
    /// With distractors, set `pipeline.localizer.max_extra_blobs` so the localizer may pick the
    /// marker.
    pub distractors_marker_m: Vec<Point3<f64>>,
    /// The drone's camera pipeline: its localizer, its filter and where the marker's centre is
    /// (NED, m). Default `PipelineConfig::default()`, the real drone's (attitude-aided localizer
    /// with a 0.5 px gate, the constant-velocity filter, the marker at the NED origin: the takeoff
    /// spot, under the letter's centre line; the letter is flown at NED y = letter x ∈ [−w/2, w/2],
    /// DESIGN §2).
    pub pipeline: PipelineConfig,
    /// The camera's position on the body (FRD), m. Default `VISO_POS_X/Y/Z` of the parameters.
    pub camera_offset_body_m: Vector3<f64>,
    /// σ of the flight controller's roll and pitch error per axis, rad, a first-order Gauss–Markov
    /// process. Default 0.3° — the prior error of the accuracy check, and the order of an
    /// EKF attitude on a vibrating small quad.
    pub attitude_error_sigma_rad: f64,
    /// σ of the flight controller's heading error, rad (only picks the square marker's 90° turn).
    /// Default 2°.
    pub yaw_error_sigma_rad: f64,
    /// Correlation time of the attitude errors, s. Default 5 (accelerometer-corrected AHRS drift).
    pub attitude_error_tau_s: f64,
    /// Capture latency (exposure middle to frame in memory), s. Default 0.0042 (half the 8.3 ms
    /// frame period; global-shutter readout) — as `LocalizationNoise`.
    pub capture_latency_s: f64,
    /// Processing latency, s. Default 0.001 (the localizer's ≈ 30 µs per frame plus scheduling and
    /// the hand-over, `docs/benchmarks.md`) — as `LocalizationNoise`.
    pub processing_latency_s: f64,
    /// Serial-link latency, s. Default 0.0025 (an ODOMETRY frame at 921 600 baud, DESIGN §5).
    pub link_latency_s: f64,
    /// The surveyed launch spot, reported (at floor height) while resting on the floor before the
    /// first camera fix (module docs), NED, m. Default the NED origin, where the simulator places
    /// the vehicle. `None`: no fixes on the floor at all (the vehicle then cannot arm).
    pub launch_position_ned_m: Option<Point3<f64>>,
    /// Below this true height the vehicle counts as resting on the floor, m. Default 0.01.
    pub on_floor_height_m: f64,
}

impl CameraLoopConfig {
    /// The defaults for a parameter set (the camera offset comes from `VISO_POS_X/Y/Z`).
    ///
    /// # Errors
    /// The embedded camera config failing to parse (it does not; tested).
    pub fn from_params(params: &Params) -> Result<Self, SimError> {
        let camera = CameraConfig::from_json_str(INNOMAKER_CONFIG_JSON, "innomaker_gs_camera_config.json")?;
        let offset = Vector3::new(
            params.get("VISO_POS_X").unwrap_or(0.0),
            params.get("VISO_POS_Y").unwrap_or(0.0),
            params.get("VISO_POS_Z").unwrap_or(0.0),
        );
        Ok(Self {
            camera,
            map: None,
            hidden_leds: Vec::new(),
            marker_side_m: 0.04,
            image_size_px: (640, 480),
            rate_hz: 120.0,
            exposure_s: 0.002,
            render: RenderParams::default(),
            distractors_marker_m: Vec::new(),
            pipeline: PipelineConfig::default(),
            camera_offset_body_m: offset,
            attitude_error_sigma_rad: 0.3f64.to_radians(),
            yaw_error_sigma_rad: 2f64.to_radians(),
            attitude_error_tau_s: 5.0,
            capture_latency_s: 0.0042,
            processing_latency_s: 0.001,
            link_latency_s: 0.0025,
            launch_position_ned_m: Some(Point3::origin()),
            on_floor_height_m: 0.01,
        })
    }

    /// Total latency from exposure to the flight controller, s.
    pub fn latency_s(&self) -> f64 {
        self.capture_latency_s + self.processing_latency_s + self.link_latency_s
    }

    /// The camera config with the marker scaled to `marker_side_m` (side = distance of the first
    /// two marker points), or with every LED of the map as its "marker" (what the renderer draws).
    fn scaled_camera(&self) -> CameraConfig {
        let mut c = self.camera.clone();
        if let Some(map) = &self.map {
            c.marker_points_m = map
                .markers()
                .iter()
                .enumerate()
                .flat_map(|(m, mk)| mk.points_m.iter().enumerate().map(move |(k, p)| ((m, k), *p)))
                .filter(|(at, _)| !self.hidden_leds.contains(at))
                .map(|(_, p)| p)
                .collect();
            return c;
        }
        let pts = &c.marker_points_m;
        let side = if pts.len() >= 2 { (pts[1] - pts[0]).norm() } else { 0.0 };
        if side > 0.0 {
            let k = self.marker_side_m / side;
            for p in &mut c.marker_points_m {
                *p = Point3::from(p.coords * k);
            }
        }
        c
    }

    /// Checks the fields; the error names the field, the value and the bound.
    ///
    /// # Errors
    /// [`SimError::OutOfRange`], or the localizer's or filter's setting errors.
    pub fn validate(&self) -> Result<(), SimError> {
        let check = |field, value: f64, ok: bool, bound| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(SimError::OutOfRange {
                    field: format!("camera_loop.{field}"),
                    value,
                    bound: String::from(bound),
                })
            }
        };
        check(
            "marker_side_m",
            self.marker_side_m,
            self.marker_side_m > 0.0 && self.marker_side_m <= 2.0,
            "must be in (0, 2]",
        )?;
        check("rate_hz", self.rate_hz, self.rate_hz > 0.0 && self.rate_hz <= 1000.0, "must be in (0, 1000]")?;
        check(
            "exposure_s",
            self.exposure_s,
            (0.0..=1.0 / self.rate_hz).contains(&self.exposure_s),
            "must be in [0, 1/rate_hz]",
        )?;
        let (w, h) = self.image_size_px;
        check(
            "image_size_px",
            (w * h) as f64,
            (16..=4096).contains(&w) && (16..=4096).contains(&h),
            "width and height must be in [16, 4096]",
        )?;
        for (field, v) in [
            ("attitude_error_sigma_rad", self.attitude_error_sigma_rad),
            ("yaw_error_sigma_rad", self.yaw_error_sigma_rad),
        ] {
            check(field, v, (0.0..0.5).contains(&v), "must be in [0, 0.5)")?;
        }
        check(
            "attitude_error_tau_s",
            self.attitude_error_tau_s,
            self.attitude_error_tau_s > 0.0,
            "must be > 0",
        )?;
        for (field, v) in [
            ("capture_latency_s", self.capture_latency_s),
            ("processing_latency_s", self.processing_latency_s),
            ("link_latency_s", self.link_latency_s),
        ] {
            check(field, v, (0.0..=0.5).contains(&v), "must be in [0, 0.5]")?;
        }
        check(
            "on_floor_height_m",
            self.on_floor_height_m,
            (0.0..=0.5).contains(&self.on_floor_height_m),
            "must be in [0, 0.5]",
        )?;
        self.pipeline.validate()?;
        if self.map.is_none() && self.scaled_camera().marker_points_m.len() != 4 {
            return Err(SimError::OutOfRange {
                field: "camera_loop.camera.marker_points".into(),
                value: self.camera.marker_points_m.len() as f64,
                bound: "must be 4 points".into(),
            });
        }
        Ok(())
    }
}

// The marker frame's conversions and the camera's mounting are fls-core's (one home for every
// frame): the simulated drone's camera is the real one's.
use fls_core::frames::{
    body_from_camera as body_from_camera_rotation, ned_from_marker_direction as ned_from_marker_rotation,
};
pub use fls_core::frames::{marker_from_ned, ned_from_marker};

/// The camera's pose (marker in camera, solvePnP convention) for a body pose in NED.
fn camera_pose(
    body_ned_m: &Point3<f64>,
    attitude: &UnitQuaternion<f64>,
    offset_body_m: &Vector3<f64>,
    marker_origin_ned_m: &Point3<f64>,
) -> Pose {
    let ned_from_body = attitude.to_rotation_matrix();
    let camera_ned = body_ned_m + ned_from_body * offset_body_m;
    let c_marker = marker_from_ned(&camera_ned, marker_origin_ned_m);
    let marker_from_camera =
        ned_from_marker_rotation().inverse() * ned_from_body * body_from_camera_rotation();
    let camera_from_marker = marker_from_camera.inverse();
    Pose { camera_from_marker, t_m: -(camera_from_marker * c_marker.coords) }
}

/// Camera roll, pitch, yaw in the marker frame (dataset convention) for a body attitude (the yaw
/// is the localizer's hint).
fn camera_rpy(attitude: &UnitQuaternion<f64>) -> (f64, f64, f64) {
    let marker_from_camera =
        ned_from_marker_rotation().inverse() * attitude.to_rotation_matrix() * body_from_camera_rotation();
    marker_from_camera.euler_angles()
}

/// Counters of a [`CameraLocalization`], for tests, benchmarks and reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct CameraLoopStats {
    /// Frames rendered and given to the localizer.
    pub frames: u64,
    /// Frames the localizer accepted (each gave a fix).
    pub localized: u64,
    /// Frames rejected while airborne (true height above `on_floor_height_m`).
    pub rejected_airborne: u64,
    /// Last-known-position fixes delivered while resting on the floor (module docs).
    pub floor_fixes: u64,
}

/// Camera-in-the-loop localization: render → the drone's camera pipeline (localize with the FC's
/// attitude → NED → filter).
pub struct CameraLocalization {
    config: CameraLoopConfig,
    pipeline: CameraPipeline,
    renderer: Renderer,
    marker_points: Vec<Point3<f64>>,
    scaled_camera: CameraConfig,
    rng: ChaCha8Rng,
    seed: u64,
    /// Roll, pitch, yaw error of the flight controller's attitude, rad.
    attitude_error_rad: Vector3<f64>,
    next_capture_s: f64,
    frame: u64,
    last_capture_s: Option<f64>,
    previous: Option<TruthSample>,
    /// The last camera fix's horizontal position, NED, m.
    last_fix_ned_m: Option<Point3<f64>>,
    stats: CameraLoopStats,
    shared_stats: Option<Arc<Mutex<CameraLoopStats>>>,
}

impl std::fmt::Debug for CameraLocalization {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraLocalization").field("stats", &self.stats).finish_non_exhaustive()
    }
}

impl CameraLocalization {
    /// A camera loop with validated settings and its own random streams from `seed`.
    ///
    /// # Errors
    /// [`CameraLoopConfig::validate`]'s errors.
    pub fn new(config: CameraLoopConfig, seed: u64) -> Result<Self, SimError> {
        config.validate()?;
        let scaled_camera = config.scaled_camera();
        let pipeline = CameraPipeline::over(&scaled_camera, config.map.as_ref(), &config.pipeline)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Stream 3: the truth source uses 2 and the disturbances 1 (`localization.rs`,
        // `disturbance.rs`), so the processes stay independent for the same seed.
        rng.set_stream(3);
        let mut attitude_error_rad = Vector3::zeros();
        for i in 0..3 {
            let n: f64 = StandardNormal.sample(&mut rng);
            let sigma = if i < 2 { config.attitude_error_sigma_rad } else { config.yaw_error_sigma_rad };
            attitude_error_rad[i] = n * sigma;
        }
        Ok(Self {
            marker_points: scaled_camera.marker_points_m.clone(),
            scaled_camera,
            pipeline,
            renderer: Renderer::new(),
            config,
            rng,
            seed,
            attitude_error_rad,
            next_capture_s: 0.0,
            frame: 0,
            last_capture_s: None,
            previous: None,
            last_fix_ned_m: None,
            stats: CameraLoopStats::default(),
            shared_stats: None,
        })
    }

    /// The settings.
    pub fn config(&self) -> &CameraLoopConfig {
        &self.config
    }

    /// The marker points actually used (scaled to `marker_side_m`), marker frame, m.
    pub fn marker_points_m(&self) -> &[Point3<f64>] {
        &self.marker_points
    }

    /// The counters so far.
    pub fn stats(&self) -> CameraLoopStats {
        self.stats
    }

    /// A handle on the counters that stays readable after the source is boxed into a
    /// [`crate::SimVehicle`] (updated after every frame).
    pub fn stats_handle(&mut self) -> Arc<Mutex<CameraLoopStats>> {
        let handle = Arc::new(Mutex::new(self.stats));
        self.shared_stats = Some(handle.clone());
        handle
    }

    /// Advances the attitude-error process by `dt_s` (exact first-order Gauss–Markov step).
    fn step_attitude_error(&mut self, dt_s: f64) {
        let phi = (-dt_s / self.config.attitude_error_tau_s).exp();
        let drive = (1.0 - phi * phi).sqrt();
        for i in 0..3 {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            let sigma =
                if i < 2 { self.config.attitude_error_sigma_rad } else { self.config.yaw_error_sigma_rad };
            self.attitude_error_rad[i] = phi * self.attitude_error_rad[i] + drive * sigma * n;
        }
    }

    /// The flight controller's attitude estimate: the truth turned by the modelled error (roll,
    /// pitch, yaw about the body axes).
    fn fc_attitude(&self, truth: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
        let e = self.attitude_error_rad;
        truth * UnitQuaternion::from_euler_angles(e.x, e.y, e.z)
    }

    /// The image-plane smear of the marker over the exposure, pixels: the mean displacement of the
    /// LEDs between the poses at the exposure's start and end (linear velocity from the truth,
    /// angular velocity from the last two physics steps). One smear for all spots — the renderer's
    /// model; a spin about the optical axis would smear each LED differently, but the FLS holds
    /// its heading.
    fn smear_px(&self, truth: &TruthSample) -> (f64, f64) {
        let half = 0.5 * self.config.exposure_s;
        if half <= 0.0 {
            return (0.0, 0.0);
        }
        let omega_body = match self.previous {
            Some(prev) if truth.time_s > prev.time_s => {
                (prev.attitude.inverse() * truth.attitude).scaled_axis() / (truth.time_s - prev.time_s)
            }
            _ => Vector3::zeros(),
        };
        let at = |s: f64| {
            let p = truth.position_ned_m + truth.velocity_ned_mps * s;
            let q = truth.attitude * UnitQuaternion::from_scaled_axis(omega_body * s);
            camera_pose(&p, &q, &self.config.camera_offset_body_m, &self.config.pipeline.marker_origin_ned_m)
        };
        let (a, b) = (at(-half), at(half));
        let cam = &self.scaled_camera.camera;
        let mut sum = (0.0, 0.0);
        let mut n = 0.0;
        for m in &self.marker_points {
            if let (Some(pa), Some(pb)) = (cam.project(&a.to_camera(m)), cam.project(&b.to_camera(m))) {
                sum.0 += pb.x - pa.x;
                sum.1 += pb.y - pa.y;
                n += 1.0;
            }
        }
        if n > 0.0 && sum.0.is_finite() && sum.1.is_finite() {
            (sum.0 / n, sum.1 / n)
        } else {
            (0.0, 0.0)
        }
    }

    /// Renders and localizes the frame captured now; the fix in NED (body position), if any.
    fn capture(&mut self, truth: &TruthSample) -> Option<Point3<f64>> {
        let dt = self.last_capture_s.map_or(1.0 / self.config.rate_hz, |t| truth.time_s - t);
        self.last_capture_s = Some(truth.time_s);
        self.step_attitude_error(dt);
        let pose = camera_pose(
            &truth.position_ned_m,
            &truth.attitude,
            &self.config.camera_offset_body_m,
            &self.config.pipeline.marker_origin_ned_m,
        );
        let mut params = self.config.render.clone();
        params.smear_px = self.smear_px(truth);
        let cam = &self.scaled_camera.camera;
        params
            .distractors_px
            .extend(self.config.distractors_marker_m.iter().filter_map(|d| cam.project(&pose.to_camera(d))));
        let (w, h) = self.config.image_size_px;
        // A distinct, reproducible noise seed per frame.
        let frame_seed = self.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ self.frame;
        let fc_attitude = self.fc_attitude(&truth.attitude);
        let (_, _, yaw) = camera_rpy(&fc_attitude);
        let (fc_roll, fc_pitch, _) = fc_attitude.euler_angles();
        // `Renderer` draws exactly `fls_vision::render::render`'s frame, reusing its buffer.
        let image = self.renderer.render(&self.scaled_camera, &pose, &params, w, h, frame_seed);
        self.pipeline.set_yaw_hint(Some(yaw));
        let prior = camera_prior_from_fc_attitude(fc_roll, fc_pitch);
        let estimate = self.pipeline.process(&image.view(), truth.time_s, Some(prior));
        self.stats.frames += 1;
        let height_m = self.config.pipeline.marker_origin_ned_m.z - truth.position_ned_m.z;
        let Some(est) = estimate else {
            if height_m > self.config.on_floor_height_m {
                self.stats.rejected_airborne += 1;
            }
            let resting = height_m <= self.config.on_floor_height_m && truth.velocity_ned_mps.norm() < 0.05;
            let last_known =
                self.config.launch_position_ned_m.map(|launch| self.last_fix_ned_m.unwrap_or(launch));
            return match last_known {
                Some(p) if resting => {
                    self.stats.floor_fixes += 1;
                    Some(Point3::new(p.x, p.y, self.config.pipeline.marker_origin_ned_m.z))
                }
                _ => None,
            };
        };
        self.stats.localized += 1;
        let camera_ned = est.position_ned_m;
        // The lever arm, with the attitude the flight controller knows (what `VISO_POS_*` does).
        let body_ned = camera_ned - fc_attitude * self.config.camera_offset_body_m;
        self.last_fix_ned_m = Some(body_ned);
        Some(body_ned)
    }
}

impl LocalizationSource for CameraLocalization {
    fn poll(&mut self, truth: &TruthSample) -> Option<PositionFix> {
        let fix = if truth.time_s + 1e-9 < self.next_capture_s {
            None
        } else {
            self.frame += 1;
            self.next_capture_s = self.frame as f64 / self.config.rate_hz;
            let fix = self.capture(truth).map(|p| PositionFix {
                capture_time_s: truth.time_s,
                arrival_time_s: truth.time_s + self.config.latency_s(),
                position_ned_m: p,
            });
            if let Some(shared) = &self.shared_stats {
                // A poisoned lock only means a reader panicked; the counters are plain numbers.
                match shared.lock() {
                    Ok(mut s) => *s = self.stats,
                    Err(poisoned) => *poisoned.into_inner() = self.stats,
                }
            }
            fix
        };
        self.previous = Some(*truth);
        fix
    }

    fn rate_hz(&self) -> f64 {
        self.config.rate_hz
    }

    fn name(&self) -> &'static str {
        "camera"
    }
}

/// The pixel positions of the marker's LEDs seen from a body pose (for tests and tools: is the
/// marker in view?). `None` for an LED behind the camera.
pub fn marker_pixels(
    config: &CameraLoopConfig,
    body_ned_m: &Point3<f64>,
    attitude: &UnitQuaternion<f64>,
) -> Vec<Option<Point2<f64>>> {
    let cam = config.scaled_camera();
    let pose =
        camera_pose(body_ned_m, attitude, &config.camera_offset_body_m, &config.pipeline.marker_origin_ned_m);
    cam.marker_points_m.iter().map(|m| cam.camera.project(&pose.to_camera(m))).collect()
}

/// How many markers are wholly in view from a body pose, every LED at least `margin_px` inside the
/// image: of the map's markers, or 0/1 for the config's one marker.
pub fn markers_in_view(
    config: &CameraLoopConfig,
    body_ned_m: &Point3<f64>,
    attitude: &UnitQuaternion<f64>,
    margin_px: f64,
) -> usize {
    let (w, h) = (config.image_size_px.0 as f64, config.image_size_px.1 as f64);
    let pixels = if config.map.is_none() { marker_pixels(config, body_ned_m, attitude) } else { Vec::new() };
    let inside = |p: &Option<Point2<f64>>| {
        p.is_some_and(|p| {
            p.x >= margin_px && p.x <= w - margin_px && p.y >= margin_px && p.y <= h - margin_px
        })
    };
    match &config.map {
        None => usize::from(pixels.iter().all(inside)),
        Some(map) => {
            let pose = camera_pose(
                body_ned_m,
                attitude,
                &config.camera_offset_body_m,
                &config.pipeline.marker_origin_ned_m,
            );
            let cam = &config.camera.camera;
            // A marker with a hidden LED is not whole: the localizer cannot identify it.
            map.markers()
                .iter()
                .enumerate()
                .filter(|(m, mk)| {
                    (0..mk.points_m.len()).all(|k| !config.hidden_leds.contains(&(*m, k)))
                        && mk.points_m.iter().all(|p| inside(&cam.project(&pose.to_camera(p))))
                })
                .count()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn config() -> CameraLoopConfig {
        CameraLoopConfig::from_params(&Params::fls_default()).unwrap()
    }

    #[test]
    fn ned_from_marker_round_trips_and_lays_the_marker_east_south_down() {
        let origin = Point3::new(0.3, -0.2, 0.0);
        let p = Point3::new(0.1, 0.2, -1.3);
        let ned = ned_from_marker(&p, &origin);
        // marker x = east, y = south, z = down.
        assert_relative_eq!(ned, Point3::new(0.3 - 0.2, -0.2 + 0.1, -1.3), epsilon = 1e-15);
        assert_relative_eq!(marker_from_ned(&ned, &origin), p, epsilon = 1e-15);
    }

    #[test]
    fn ned_from_marker_matches_the_reference_record_rule() {
        // DESIGN §2: the reference controller forwards the levelled record as NED (y, −x, −z).
        // With the vehicle nose north (camera yaw 0) that must be the true camera position.
        for (c, roll, pitch) in
            [(Point3::new(0.05, -0.12, -1.2), 0.03, -0.02), (Point3::new(-0.2, 0.1, -1.6), -0.05, 0.08)]
        {
            let pose = Pose::from_camera(c, roll, pitch, 0.0);
            let r = fls_vision::shm::record_xyz_from_pose(
                &pose,
                Some(fls_vision::AttitudePrior { roll_rad: roll, pitch_rad: pitch }),
            );
            let reference = Point3::new(r.y, -r.x, -r.z);
            assert_relative_eq!(ned_from_marker(&c, &Point3::origin()), reference, epsilon = 1e-12);
        }
    }

    #[test]
    fn extrinsics_nose_north_level_is_camera_yaw_zero_and_tilt_maps_to_roll_pitch() {
        let (r, p, y) = camera_rpy(&UnitQuaternion::identity());
        assert!(r.abs() < 1e-12 && p.abs() < 1e-12 && y.abs() < 1e-12, "{r} {p} {y}");
        // Body pitched nose-up by 5°: the belly, and the camera, turn toward the nose, so a marker
        // straight below appears toward the tail — the image's bottom (image y is the tail).
        let q = UnitQuaternion::from_euler_angles(0.0, 5f64.to_radians(), 0.0);
        let cfg = config();
        let px = marker_pixels(&cfg, &Point3::new(0.0, 0.0, -1.0), &q);
        let v = px.iter().map(|p| p.unwrap().y).sum::<f64>() / 4.0;
        let level = marker_pixels(&cfg, &Point3::new(0.0, 0.0, -1.0), &UnitQuaternion::identity());
        let v0 = level.iter().map(|p| p.unwrap().y).sum::<f64>() / 4.0;
        assert!(v > v0 + 30.0, "{v} vs {v0}");
        // Flying east of the marker: the marker appears to the image's left.
        let east = marker_pixels(&cfg, &Point3::new(0.0, 0.2, -1.0), &UnitQuaternion::identity());
        let u = east.iter().map(|p| p.unwrap().x).sum::<f64>() / 4.0;
        let u0 = level.iter().map(|p| p.unwrap().x).sum::<f64>() / 4.0;
        assert!(u < u0 - 50.0, "{u} vs {u0}");
    }

    #[test]
    fn the_reference_marker_stays_in_view_over_the_whole_letter() {
        // The letters fill NED y ∈ [−0.2, 0.2] m (0.4 m wide, centred) at 1.0–1.6 m altitude
        // (DESIGN §2, §5); take 0.25 m for the tracking error and tilts up to 10° (more than the
        // letters need at ≤ 0.1 m/s² commanded). Every LED must be at least 10 px inside the image.
        let cfg = config();
        let (w, h) = (cfg.image_size_px.0 as f64, cfg.image_size_px.1 as f64);
        let tilt = 10f64.to_radians();
        for alt in [1.0, 1.3, 1.6] {
            for y in [-0.25, 0.0, 0.25] {
                for x in [-0.05, 0.05] {
                    for (roll, pitch) in [(0.0, 0.0), (tilt, 0.0), (-tilt, 0.0), (0.0, tilt), (0.0, -tilt)] {
                        let q = UnitQuaternion::from_euler_angles(roll, pitch, 0.0);
                        for p in marker_pixels(&cfg, &Point3::new(x, y, -alt), &q) {
                            let p = p.unwrap();
                            assert!(
                                p.x > 10.0 && p.x < w - 10.0 && p.y > 10.0 && p.y < h - 10.0,
                                "alt {alt} y {y} x {x} roll {roll} pitch {pitch}: {p}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_embedded_config_is_the_reference_innomaker_config() {
        let c = config();
        assert_relative_eq!(c.camera.camera.fx, 670.11356945, epsilon = 1e-9);
        assert_eq!(c.camera.marker_points_m.len(), 4);
        assert_relative_eq!(c.marker_side_m, 0.04);
    }

    #[test]
    fn validation_names_the_field() {
        let mut c = config();
        c.exposure_s = 0.5;
        let e = CameraLocalization::new(c, 1).unwrap_err().to_string();
        assert!(e.contains("exposure_s") && e.contains("0.5"), "{e}");
        let mut c = config();
        c.marker_side_m = -1.0;
        assert!(c.validate().unwrap_err().to_string().contains("marker_side_m"));
    }
}
