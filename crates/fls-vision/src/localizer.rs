//! The per-frame pipeline: blobs → marker identification → pose → validity. One [`Localizer`] per
//! camera; [`Localizer::process`] is what a camera loop or the simulator's renderer calls per frame.

use crate::blobs::{BlobDetector, BlobParams, Detection};
use crate::camera::{CameraConfig, CameraModel, Undistort};
use crate::contours::BorderTracer;
use crate::error::{Result, VisionError};
use crate::frame::GrayView;
use crate::identify::{angle_order, is_quarter_turn_symmetric, marker_angle_order, marker_size};
use crate::pose::lm::{refine_pose, LmParams};
use crate::pose::{ap3p, attitude, ippe, Pose};
use nalgebra::{Point2, Point3, Vector2};
use serde::{Deserialize, Serialize};

mod field_frame;

/// Which pipeline to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Ours: sub-pixel centroids, identification with a consistency gate, IPPE + LM, or the
    /// attitude-aided solver when roll and pitch are given.
    #[default]
    Fls,
    /// The original pipeline exactly: contour-polygon blobs with `m00 > 3`, integer centroids,
    /// `atan2` sort, AP3P with OpenCV's 5-iteration undistortion, no gate. Ignores the prior.
    Reference,
}

/// Localizer settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalizerParams {
    /// The pipeline. Default [`Method::Fls`].
    pub method: Method,
    /// Blob detection (the reference method uses only `threshold`).
    pub blobs: BlobParams,
    /// A marker fit whose reprojection RMS exceeds this many pixels is rejected (decoys: 3 LEDs +
    /// 1 foreign blob). Default 0.5 px: about 15× the centroid error of the blob detector on the
    /// reference camera's LEDs (p95 0.03 px), and below the ≥ 1.1 px that decoys fit at.
    pub max_reprojection_px: f64,
    /// Camera–marker distances outside `[min_distance_m, max_distance_m]` are rejected.
    /// Defaults 0.05 m and 20 m (the drone flies at about 1 m; DESIGN §5).
    pub min_distance_m: f64,
    /// See `min_distance_m`.
    pub max_distance_m: f64,
    /// Up to this many blobs beyond the marker's four are tolerated: every 4-subset is fitted and
    /// the one passing the gate (or, if several do, continuing the last pose) is the marker.
    /// Default 0: a frame with more than four bright blobs is rejected, as the reference data
    /// set's contract requires (`bright` frames must be rejected). At most 4.
    pub max_extra_blobs: usize,
    /// With extra blobs and several consistent subsets, the one whose camera position is within
    /// this distance of the last valid pose wins, metres. Default 0.1 (at 120 Hz the drone moves
    /// < 1 cm per frame at its 0.75 m/s top speed; DESIGN §5).
    pub continuity_m: f64,
    /// σ of the attitude prior's roll and pitch, radians. `Some(σ)`: the attitude-aided pose
    /// (yaw and position with roll and pitch held) is refined in all six degrees of freedom with
    /// the prior as a Gaussian (MAP), so the image's own tilt information is not thrown away.
    /// `None`: roll and pitch are taken as exact. Default 0.5° — a conservative figure for a
    /// hovering multicopter's EKF attitude; on the public frames with their 0.3° prior the result
    /// hardly depends on it (median 6.0 / 5.2 / 5.3 mm for σ = 0.15° / 0.3° / 0.6°, against 7.2
    /// mm with the prior taken as exact).
    pub attitude_sigma_rad: Option<f64>,
    /// σ of a blob centroid per coordinate, pixels, weighing the image against the attitude prior
    /// in the MAP refinement. Default 0.02 (the detector's error on the reference frames: median
    /// 0.015 px, p95 0.03 px from the true LED centres).
    pub centroid_sigma_px: f64,
    /// LM refinement limits.
    #[serde(skip)]
    pub lm: LmParams,
}

impl Default for LocalizerParams {
    fn default() -> Self {
        LocalizerParams {
            method: Method::Fls,
            blobs: BlobParams::default(),
            max_reprojection_px: 0.5,
            min_distance_m: 0.05,
            max_distance_m: 20.0,
            max_extra_blobs: 0,
            continuity_m: 0.1,
            attitude_sigma_rad: Some(0.5f64.to_radians()),
            centroid_sigma_px: 0.02,
            lm: LmParams::default(),
        }
    }
}

impl LocalizerParams {
    /// Checks every field's bounds.
    pub fn validate(&self) -> Result<()> {
        self.blobs.validate()?;
        let bad = |field, value: f64, reason: &str| {
            Err(VisionError::InvalidSetting { field, value: value.to_string(), reason: reason.into() })
        };
        if !(self.max_reprojection_px > 0.0) {
            return bad("max_reprojection_px", self.max_reprojection_px, "must be > 0");
        }
        if !(self.min_distance_m >= 0.0) || !(self.max_distance_m > self.min_distance_m) {
            return bad("max_distance_m", self.max_distance_m, "must be > min_distance_m >= 0");
        }
        if let Some(sig) = self.attitude_sigma_rad {
            if !(sig > 0.0) || !sig.is_finite() {
                return bad("attitude_sigma_rad", sig, "must be finite and > 0 (None for an exact prior)");
            }
        }
        if !(self.centroid_sigma_px > 0.0) || !self.centroid_sigma_px.is_finite() {
            return bad("centroid_sigma_px", self.centroid_sigma_px, "must be finite and > 0");
        }
        if self.max_extra_blobs > MAX_EXTRA_BLOBS {
            return bad("max_extra_blobs", self.max_extra_blobs as f64, "must be <= 4");
        }
        if !(self.continuity_m >= 0.0) {
            return bad("continuity_m", self.continuity_m, "must be >= 0");
        }
        Ok(())
    }
}

/// Over a marker map, frames with more bright blobs than this are flooded (rejected).
pub const MAX_MAP_BLOBS: usize = 64;

/// The largest [`LocalizerParams::max_extra_blobs`]: C(8, 4) = 70 subset fits at most.
pub const MAX_EXTRA_BLOBS: usize = 4;

/// Roll and pitch of the camera from the flight controller (dataset convention:
/// `marker_from_camera = Rz(yaw) Ry(pitch) Rx(roll)`), radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AttitudePrior {
    /// Camera roll, radians.
    pub roll_rad: f64,
    /// Camera pitch, radians.
    pub pitch_rad: f64,
}

/// Why a frame has (or has no) pose.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Status {
    /// A pose that passed every check.
    Valid,
    /// Too many bright runs or blobs: detection stopped early.
    Flooded,
    /// Not exactly 4 blobs.
    BlobCount {
        /// Blobs found.
        found: usize,
    },
    /// The best marker fit reprojects worse than the gate (a decoy or a corrupted blob).
    Inconsistent {
        /// Its reprojection RMS, pixels.
        reprojection_px: f64,
    },
    /// Several 4-subsets of the blobs fit the marker and none continues the last pose.
    Ambiguous {
        /// Subsets that passed the gate.
        candidates: usize,
    },
    /// No solver produced a pose (degenerate points, prior pointing away from the floor).
    NoSolution,
    /// Over a marker map: blobs, but no group of them fits one of the map's markers.
    NoMarker,
    /// A pose outside the distance bounds or with the camera under the floor.
    Implausible,
}

/// The result of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalizerOutput {
    /// Why there is or is not a pose.
    pub status: Status,
    /// The pose, only when `status` is `Valid`; never holds a non-finite number.
    pub pose: Option<Pose>,
    /// Reprojection RMS of the chosen fit through the full camera model, pixels (also for
    /// rejected fits, when there was one).
    pub reprojection_px: Option<f64>,
    /// Blobs found.
    pub blob_count: usize,
    /// True when the marker is a symmetric square and nothing (previous pose, yaw hint) told the
    /// four 90° labelings apart: the yaw is then only known modulo 90°.
    pub yaw_ambiguous: bool,
    /// Whether the attitude prior was used.
    pub used_attitude_prior: bool,
    /// With a marker map: the markers the pose was solved from, as a set of map indices (bit `i`
    /// for `map.markers()[i]`; [`LocalizerOutput::markers`] lists them). 0 without a map.
    pub markers_used: u64,
}

impl LocalizerOutput {
    /// Whether the frame has a valid pose.
    pub fn is_valid(&self) -> bool {
        matches!(self.status, Status::Valid) && self.pose.is_some()
    }

    fn reject(status: Status, blob_count: usize) -> Self {
        LocalizerOutput {
            status,
            pose: None,
            reprojection_px: None,
            blob_count,
            yaw_ambiguous: false,
            used_attitude_prior: false,
            markers_used: 0,
        }
    }

    /// The map indices of the markers used, ascending.
    pub fn markers(&self) -> impl Iterator<Item = usize> + '_ {
        (0..64).filter(|i| self.markers_used >> i & 1 == 1)
    }
}

/// Marker localization for one camera. Holds reusable buffers (no allocation per frame after
/// warm-up in the `fls` method) and the last pose (to resolve the square's 90° ambiguity).
#[derive(Debug, Clone)]
pub struct Localizer {
    params: LocalizerParams,
    camera: CameraModel,
    marker: [Point3<f64>; 4],
    marker_sorted: [usize; 4],
    symmetric: bool,
    detector: BlobDetector,
    tracer: BorderTracer,
    last_yaw_rad: Option<f64>,
    last_position_m: Option<Point3<f64>>,
    yaw_hint_rad: Option<f64>,
    field: Option<Box<field_frame::FieldState>>,
}

impl Localizer {
    /// A localizer for a camera config, with validated settings.
    pub fn new(config: &CameraConfig, params: LocalizerParams) -> Result<Self> {
        if let Some(map) = &config.map {
            return Self::with_map(config, map, params);
        }
        params.validate()?;
        let marker: [Point3<f64>; 4] =
            config.marker_points_m.as_slice().try_into().map_err(|_| VisionError::CameraConfig {
                path: "<memory>".into(),
                field: "marker_points".into(),
                reason: format!("expected 4 points, got {}", config.marker_points_m.len()),
            })?;
        Ok(Localizer {
            params,
            camera: config.camera,
            marker,
            marker_sorted: marker_angle_order(&marker),
            symmetric: is_quarter_turn_symmetric(&marker),
            detector: BlobDetector::new(params.blobs)?,
            tracer: BorderTracer::new(),
            last_yaw_rad: None,
            last_position_m: None,
            yaw_hint_rad: None,
            field: None,
        })
    }

    /// A localizer over a marker map (several markers, told apart by their layouts): the camera
    /// config gives the camera, the map the LEDs; the map's markers must be distinguishable by this
    /// camera up to [`field_frame::DISTINCT_AT_HEIGHT_M`] (else [`VisionError::MarkerMap`] names the
    /// pair). Only the `fls` method localizes over a map.
    pub fn with_map(
        config: &CameraConfig,
        map: &crate::field::MarkerMap,
        params: LocalizerParams,
    ) -> Result<Self> {
        if params.method != Method::Fls {
            return Err(VisionError::InvalidSetting {
                field: "method",
                value: "reference".into(),
                reason: "the original pipeline knows one marker; a marker map needs the fls method".into(),
            });
        }
        let gate = crate::field::locate::IdentifyParams::default().gate_px;
        map.check_distinct(config.camera.fx, field_frame::DISTINCT_AT_HEIGHT_M, 2.0 * gate)?;
        let mut params = params;
        // The markers in view and stray spots beside them, up to 64 blobs: a 640×480 view from
        // 1–2 m holds a few markers (≤ 40 LEDs); more bright blobs than that is a flooded frame,
        // and bounds the identification's work (groups grow with the blobs).
        let leds = map.points().count();
        params.blobs.max_blobs = params.blobs.max_blobs.max((leds + 16).min(MAX_MAP_BLOBS));
        // The one-marker fields are not used over a map; any four points fill them.
        let mut one = config.clone();
        one.marker_points_m = map.points().take(4).copied().collect();
        one.map = None;
        let mut loc = Localizer::new(&one, params)?;
        loc.field = Some(Box::new(field_frame::FieldState::new(map, &params)));
        Ok(loc)
    }

    /// [`Localizer::with_map`] with a map (over the config's own), else [`Localizer::new`].
    pub fn over(
        config: &CameraConfig,
        map: Option<&crate::field::MarkerMap>,
        params: LocalizerParams,
    ) -> Result<Self> {
        match map {
            Some(map) => Self::with_map(config, map, params),
            None => Self::new(config, params),
        }
    }

    /// The marker map, when localizing over one.
    pub fn map(&self) -> Option<&crate::field::MarkerMap> {
        self.field.as_ref().map(|f| &f.map)
    }

    /// The settings.
    pub fn params(&self) -> &LocalizerParams {
        &self.params
    }

    /// The camera model.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The marker points (metres, marker frame).
    pub fn marker_points(&self) -> &[Point3<f64>; 4] {
        &self.marker
    }

    /// Forgets the previous pose (call between unrelated frames or after a gap).
    pub fn reset(&mut self) {
        self.last_yaw_rad = None;
        self.last_position_m = None;
    }

    /// An external yaw (e.g. the flight controller's heading mapped to camera yaw, radians) used
    /// to pick among a square marker's four labelings when there is no previous pose.
    pub fn set_yaw_hint(&mut self, yaw_rad: Option<f64>) {
        self.yaw_hint_rad = yaw_rad.filter(|y| y.is_finite());
    }

    /// Localizes one frame. With `attitude_prior`, the `fls` method solves only yaw and position.
    pub fn process(
        &mut self,
        frame: &GrayView<'_>,
        attitude_prior: Option<AttitudePrior>,
    ) -> LocalizerOutput {
        let out = match self.params.method {
            Method::Fls if self.field.is_some() => self.process_field(
                frame,
                attitude_prior.filter(|p| p.roll_rad.is_finite() && p.pitch_rad.is_finite()),
            ),
            Method::Fls => self.process_fls(
                frame,
                attitude_prior.filter(|p| p.roll_rad.is_finite() && p.pitch_rad.is_finite()),
            ),
            Method::Reference => self.process_reference(frame),
        };
        if let (true, Some(p)) = (out.is_valid(), out.pose) {
            self.last_yaw_rad = Some(p.camera_rpy_rad().2);
            self.last_position_m = Some(p.camera_position_m());
        }
        out
    }

    fn focal(&self) -> (f64, f64) {
        (self.camera.fx, self.camera.fy)
    }

    /// RMS pixel distance between the measured points and the marker projected through the full
    /// camera model.
    fn pixel_rms(&self, pose: &Pose, measured_px: &[Point2<f64>; 4]) -> f64 {
        let mut s = 0.0;
        for (m, q) in self.marker.iter().zip(measured_px) {
            match self.camera.project(&pose.to_camera(m)) {
                Some(p) => s += (p - q).norm_squared(),
                None => return f64::INFINITY,
            }
        }
        (s / 4.0).sqrt()
    }

    fn plausible(&self, pose: &Pose) -> bool {
        let d = pose.t_m.norm();
        let c = pose.camera_position_m();
        pose.is_finite()
            && d >= self.params.min_distance_m
            && d <= self.params.max_distance_m
            // The marker frame's z points into the floor: the camera is above it at z < 0.
            && c.z < 0.0
            && self.marker.iter().all(|p| pose.to_camera(p).z > 0.0)
    }

    fn process_fls(&mut self, frame: &GrayView<'_>, prior: Option<AttitudePrior>) -> LocalizerOutput {
        if self.detector.detect(frame) == Detection::Flooded {
            return LocalizerOutput::reject(Status::Flooded, 0);
        }
        let blobs = self.detector.blobs();
        let n = blobs.len();
        if n < 4 || n > 4 + self.params.max_extra_blobs {
            return LocalizerOutput::reject(Status::BlobCount { found: n }, n);
        }
        let mut px = [Point2::origin(); 4 + MAX_EXTRA_BLOBS];
        for (p, b) in px.iter_mut().zip(blobs) {
            *p = b.centroid_px;
        }
        let mut out = LocalizerOutput::reject(Status::Valid, n);
        out.used_attitude_prior = prior.is_some();
        let gate = self.params.max_reprojection_px;
        let chosen = if n == 4 {
            let Some((rms, pose)) = self.fit4([px[0], px[1], px[2], px[3]], prior) else {
                return LocalizerOutput::reject(Status::NoSolution, n);
            };
            out.reprojection_px = Some(rms);
            if !(rms <= gate) {
                out.status = Status::Inconsistent { reprojection_px: rms };
                return out;
            }
            pose
        } else {
            // Extra blobs (opt-in): every 4-subset is fitted; the marker is the subset that passes
            // the gate — if several do, the one continuing the last pose, else the frame is
            // ambiguous and rejected (a wrong pose is worse than none for the flight controller).
            let mut passing: [(f64, Option<Pose>); 2] = [(f64::INFINITY, None); 2];
            let mut n_pass = 0usize;
            let mut best_rms = f64::INFINITY;
            let mut best_continuity = (f64::INFINITY, None);
            for a in 0..n {
                for b in a + 1..n {
                    for c in b + 1..n {
                        for d in c + 1..n {
                            let Some((rms, pose)) = self.fit4([px[a], px[b], px[c], px[d]], prior) else {
                                continue;
                            };
                            best_rms = best_rms.min(rms);
                            if !(rms <= gate) || !self.plausible(&pose) {
                                continue;
                            }
                            if n_pass < 2 {
                                passing[n_pass] = (rms, Some(pose));
                            }
                            n_pass += 1;
                            if let Some(last) = self.last_position_m {
                                let pose = self.resolve_turn(&pose).0;
                                let dist = (pose.camera_position_m() - last).norm();
                                if dist < best_continuity.0 {
                                    best_continuity = (dist, Some((rms, pose)));
                                }
                            }
                        }
                    }
                }
            }
            match (n_pass, best_continuity) {
                (0, _) => {
                    out.reprojection_px = best_rms.is_finite().then_some(best_rms);
                    out.status = if best_rms.is_finite() {
                        Status::Inconsistent { reprojection_px: best_rms }
                    } else {
                        Status::NoSolution
                    };
                    return out;
                }
                (1, _) => {
                    out.reprojection_px = Some(passing[0].0);
                    match passing[0].1 {
                        Some(p) => p,
                        None => return LocalizerOutput::reject(Status::NoSolution, n),
                    }
                }
                (_, (dist, Some((rms, pose)))) if dist <= self.params.continuity_m => {
                    out.reprojection_px = Some(rms);
                    pose
                }
                _ => {
                    out.status = Status::Ambiguous { candidates: n_pass };
                    return out;
                }
            }
        };
        let (pose, ambiguous) = self.resolve_turn(&chosen);
        out.yaw_ambiguous = ambiguous;
        if !self.plausible(&pose) {
            out.status = Status::Implausible;
            return out;
        }
        out.pose = Some(pose);
        out
    }

    /// For a square marker, the 90° turn continuing the previous yaw (or the yaw hint); the flag
    /// says that neither was available.
    fn resolve_turn(&self, pose: &Pose) -> (Pose, bool) {
        if !self.symmetric {
            return (*pose, false);
        }
        match self.last_yaw_rad.or(self.yaw_hint_rad) {
            Some(yaw_ref) => (closest_turn(pose, yaw_ref), false),
            None => (*pose, true),
        }
    }

    /// Orders four blobs to the marker points and solves; returns the best fit's pixel RMS and pose.
    fn fit4(&self, px: [Point2<f64>; 4], prior: Option<AttitudePrior>) -> Option<(f64, Pose)> {
        let order = angle_order(&px);
        let f = self.focal();
        let mut best: Option<(f64, Pose)> = None;
        // A square's four cyclic labelings fit equally well (they differ by a 90° turn of the
        // marker frame): solve one. An asymmetric marker: try all four and keep the best.
        let shifts = if self.symmetric { 1 } else { 4 };
        for k in 0..shifts {
            // image sorted[i] ↔ marker sorted[(i + k) % 4]; reorder the image points to the
            // marker's own indices.
            let mut ordered_px = [Point2::origin(); 4];
            for i in 0..4 {
                ordered_px[self.marker_sorted[(i + k) % 4]] = px[order[i]];
            }
            let undist = ordered_px.map(|p| self.camera.undistort(p, Undistort::Converge));
            let candidate = match prior {
                Some(a) => {
                    let hard =
                        attitude::solve(&self.marker, &undist, a.roll_rad, a.pitch_rad, f, &self.params.lm)
                            .map(|(p, _)| p);
                    match (hard, self.params.attitude_sigma_rad) {
                        (Some(p), Some(sigma)) => {
                            let (fused, _) = crate::pose::lm::refine_pose_with_tilt_prior(
                                &p,
                                &self.marker,
                                &undist,
                                f,
                                (a.roll_rad, a.pitch_rad),
                                self.params.centroid_sigma_px,
                                sigma,
                                &self.params.lm,
                            );
                            Some(fused).filter(Pose::is_finite).or(Some(p))
                        }
                        (h, _) => h,
                    }
                }
                None => self.solve_6dof(&undist, f),
            };
            if let Some(pose) = candidate {
                let rms = self.pixel_rms(&pose, &ordered_px);
                if !matches!(&best, Some(b) if b.0 <= rms) {
                    best = Some((rms, pose));
                }
            }
        }
        best
    }

    /// Full 6-DoF pose: both IPPE solutions refined by LM, the lower reprojection error kept.
    fn solve_6dof(&self, undist: &[Vector2<f64>; 4], f: (f64, f64)) -> Option<Pose> {
        let mut best: Option<(f64, Pose)> = None;
        for start in ippe::solve(&self.marker, undist).as_slice() {
            let (p, sse) = refine_pose(start, &self.marker, undist, f, &self.params.lm);
            if p.is_finite() && sse.is_finite() && !matches!(&best, Some(b) if b.0 <= sse) {
                best = Some((sse, p));
            }
        }
        best.map(|b| b.1)
    }

    fn process_reference(&mut self, frame: &GrayView<'_>) -> LocalizerOutput {
        let thr = self.params.blobs.threshold;
        let (moments, capped) = self.tracer.trace_frame(frame, thr, 4096);
        if capped {
            return LocalizerOutput::reject(Status::Flooded, 0);
        }
        let mut pts = [Point2::origin(); 4];
        let mut n = 0usize;
        for m in moments {
            // `m00 > 3` on the polygon area, centroid truncated to integers (the original).
            if m.area() > 3.0 {
                if let Some((cx, cy)) = m.centroid() {
                    if n < 4 {
                        pts[n] = Point2::new(cx.trunc(), cy.trunc());
                    }
                    n += 1;
                }
            }
        }
        if n != 4 {
            return LocalizerOutput::reject(Status::BlobCount { found: n }, n);
        }
        let order = angle_order(&pts);
        let sorted = order.map(|i| pts[i]);
        let undist = sorted.map(|p| self.camera.undistort(p, Undistort::FixedPoint(5)));
        // AP3P on points 0–2; of its roots, OpenCV's solvePnP keeps the one with the lowest
        // reprojection RMS of *all four* points projected through the full lens model against the
        // measured (distorted) pixels. That usually equals "the 4th point's error picks", but not
        // always: points 0–2 are off by the 5-iteration undistortion's residual, which differs
        // per root. Found on synthetic frames where the two rules disagree (3 of 243); with this
        // rule all of them match OpenCV 5.1.
        let roots = ap3p::solve3(
            &[self.marker[0], self.marker[1], self.marker[2]],
            &[undist[0], undist[1], undist[2]],
        );
        let Some(pose) = roots
            .into_iter()
            .map(|p| (self.pixel_rms(&p, &sorted), p))
            .filter(|(e, _)| e.is_finite())
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, p)| p)
        else {
            return LocalizerOutput::reject(Status::NoSolution, n);
        };
        let mut out = LocalizerOutput::reject(Status::Valid, n);
        out.reprojection_px = Some(self.pixel_rms(&pose, &sorted));
        out.yaw_ambiguous = self.symmetric;
        if !pose.is_finite() {
            out.status = Status::NoSolution;
            return out;
        }
        out.pose = Some(pose);
        out
    }

    /// The marker's size (largest LED distance), metres.
    pub fn marker_size_m(&self) -> f64 {
        marker_size(&self.marker)
    }
}

/// Of the four 90° turns of the marker frame, the one whose camera yaw is closest to `yaw_ref`.
fn closest_turn(pose: &Pose, yaw_ref: f64) -> Pose {
    let mut best = (f64::INFINITY, *pose);
    for k in 0..4 {
        let p = pose.turned_marker(k);
        let d = angle_diff(p.camera_rpy_rad().2, yaw_ref).abs();
        if d < best.0 {
            best = (d, p);
        }
    }
    best.1
}

pub use crate::pose::angle_diff;
