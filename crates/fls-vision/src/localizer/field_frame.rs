//! [`Localizer::process_field`]: one frame over a marker map (crate::field): blobs → levelled rays →
//! identified markers → one pose from all their LEDs → per-marker consistency.

use super::{AttitudePrior, Localizer, LocalizerOutput, LocalizerParams, Status};
use crate::blobs::Detection;
use crate::camera::Undistort;
use crate::field::locate::{identify, Identified, Identifier, IdentifyParams};
use crate::field::MarkerMap;
use crate::frame::GrayView;
use crate::pose::lm::{refine_pose, refine_pose_with_tilt_prior_weighted};
use crate::pose::{attitude, ippe, Pose};
use nalgebra::{Point2, Point3, Vector2, Vector3};

/// The map's markers must be told apart by the camera up to this height (metres): the FLS flies
/// at 1–1.8 m (issue 30's field frames), so 2 m leaves a margin.
pub const DISTINCT_AT_HEIGHT_M: f64 = 2.0;

/// A marker's weight in the pose grows from 0 to 1 as its LED nearest the image border goes from
/// [`EDGE_START_PX`] to `EDGE_START_PX + EDGE_RAMP_PX` inside (a smooth step), so a marker entering
/// or leaving the view moves the pose smoothly instead of by the difference between two solutions
/// (the tilt a wide baseline sees against the prior's). Its LEDs near the border are also the ones
/// the lens distorts most.
const EDGE_START_PX: f64 = 4.0;
/// See [`EDGE_START_PX`].
const EDGE_RAMP_PX: f64 = 60.0;

/// At most this many markers go into one pose (the attitude solver takes ≤ 64 points; more
/// markers than four in one 640×480 view add little).
const MAX_MARKERS_PER_POSE: usize = 6;

/// The map and the buffers of its per-frame work.
#[derive(Debug, Clone)]
pub(super) struct FieldState {
    pub(super) map: MarkerMap,
    identifier: Identifier,
    params: IdentifyParams,
    undistorted: Vec<Vector2<f64>>,
    levelled: Vec<Option<Vector2<f64>>>,
    identified: Vec<Identified>,
    object: Vec<Point3<f64>>,
    image: Vec<Vector2<f64>>,
    weights: Vec<f64>,
    pixels: Vec<Point2<f64>>,
    frame_size: (f64, f64),
}

impl FieldState {
    pub(super) fn new(map: &MarkerMap, params: &LocalizerParams) -> Self {
        FieldState {
            map: map.clone(),
            identifier: Identifier::new(map),
            params: IdentifyParams {
                height_range_m: (params.min_distance_m, params.max_distance_m),
                ..IdentifyParams::default()
            },
            undistorted: Vec::new(),
            levelled: Vec::new(),
            identified: Vec::new(),
            object: Vec::new(),
            image: Vec::new(),
            weights: Vec::new(),
            pixels: Vec::new(),
            frame_size: (0.0, 0.0),
        }
    }
}

impl Localizer {
    pub(super) fn process_field(
        &mut self,
        frame: &GrayView<'_>,
        prior: Option<AttitudePrior>,
    ) -> LocalizerOutput {
        if self.detector.detect(frame) == Detection::Flooded {
            return LocalizerOutput::reject(Status::Flooded, 0);
        }
        let Some(mut field) = self.field.take() else {
            return LocalizerOutput::reject(Status::NoSolution, 0);
        };
        field.frame_size = (frame.width() as f64, frame.height() as f64);
        let out = self.solve_field(&mut field, prior);
        self.field = Some(field);
        out
    }

    fn solve_field(&self, st: &mut FieldState, prior: Option<AttitudePrior>) -> LocalizerOutput {
        let blobs = self.detector.blobs();
        let n = blobs.len();
        let tilt = prior.map(|a| attitude::tilt_rotation(a.roll_rad, a.pitch_rad));
        st.undistorted.clear();
        st.levelled.clear();
        st.pixels.clear();
        for b in blobs {
            let u = self.camera.undistort(b.centroid_px, Undistort::Converge);
            let r = match tilt {
                Some(t) => t * Vector3::new(u.x, u.y, 1.0),
                None => Vector3::new(u.x, u.y, 1.0),
            };
            st.undistorted.push(u);
            st.pixels.push(b.centroid_px);
            st.levelled.push((r.z > 1e-9).then(|| Vector2::new(r.x / r.z, r.y / r.z)));
        }
        identify(&mut st.identifier, &st.levelled, self.camera.fx, &st.params, &mut st.identified);
        st.identified.truncate(MAX_MARKERS_PER_POSE);
        if st.identified.is_empty() {
            return LocalizerOutput::reject(
                if n < 4 { Status::BlobCount { found: n } } else { Status::NoMarker },
                n,
            );
        }
        let mut out = LocalizerOutput::reject(Status::Valid, n);
        out.used_attitude_prior = prior.is_some();
        // Solve from all markers; drop the one the joint pose fits worst while any is off the gate.
        loop {
            let Some(pose) = self.joint_pose(st, prior) else {
                return LocalizerOutput { status: Status::NoSolution, ..out };
            };
            let per_marker: Vec<f64> = st.identified.iter().map(|m| self.marker_rms(st, m, &pose)).collect();
            let (worst, worst_rms) = per_marker
                .iter()
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, f64::INFINITY));
            if worst_rms <= self.params.max_reprojection_px {
                let sse: f64 = st
                    .identified
                    .iter()
                    .zip(&per_marker)
                    .map(|(m, r)| r * r * st.map.markers()[m.marker].points_m.len() as f64)
                    .sum();
                out.reprojection_px = Some((sse / st.object.len().max(1) as f64).sqrt());
                out.markers_used = st.identified.iter().fold(0u64, |acc, m| acc | 1u64 << m.marker);
                if !self.plausible_over(&pose, &st.object) {
                    out.status = Status::Implausible;
                    return out;
                }
                out.pose = Some(pose);
                return out;
            }
            if st.identified.len() == 1 {
                out.reprojection_px = Some(worst_rms);
                out.status = Status::Inconsistent { reprojection_px: worst_rms };
                return out;
            }
            st.identified.remove(worst);
        }
    }

    /// One pose from every identified marker's LEDs.
    fn joint_pose(&self, st: &mut FieldState, prior: Option<AttitudePrior>) -> Option<Pose> {
        st.object.clear();
        st.image.clear();
        st.weights.clear();
        let (w, h) = st.frame_size;
        for m in &st.identified {
            let marker = &st.map.markers()[m.marker];
            let border = (0..marker.points_m.len())
                .map(|k| {
                    let p = st.pixels[m.blobs[k]];
                    p.x.min(w - 1.0 - p.x).min(p.y).min(h - 1.0 - p.y)
                })
                .fold(f64::INFINITY, f64::min);
            let t = ((border - EDGE_START_PX) / EDGE_RAMP_PX).clamp(0.0, 1.0);
            // A floor keeps a marker that is alone at the border solvable (the prior then sets the
            // tilt, the image the rest).
            let weight = (t * t * (3.0 - 2.0 * t)).max(1e-3);
            for (k, p) in marker.points_m.iter().enumerate() {
                st.object.push(*p);
                st.image.push(st.undistorted[m.blobs[k]]);
                st.weights.push(weight);
            }
        }
        let f = self.focal();
        let lm = &self.params.lm;
        let pose = match prior {
            Some(a) => {
                let (hard, _) = attitude::solve(&st.object, &st.image, a.roll_rad, a.pitch_rad, f, lm)?;
                match self.params.attitude_sigma_rad {
                    Some(sigma) => {
                        let (fused, _) = refine_pose_with_tilt_prior_weighted(
                            &hard,
                            &st.object,
                            &st.image,
                            &st.weights,
                            f,
                            (a.roll_rad, a.pitch_rad),
                            (self.params.centroid_sigma_px, sigma),
                            lm,
                        );
                        if fused.is_finite() {
                            fused
                        } else {
                            hard
                        }
                    }
                    None => hard,
                }
            }
            None => {
                // IPPE on the best-identified marker (its two flip solutions), each refined by LM on
                // all the LEDs; the lower error wins.
                let first = st.identified.first()?;
                let len = st.map.markers()[first.marker].points_m.len();
                let mut best: Option<(f64, Pose)> = None;
                for start in ippe::solve(&st.object[..len], &st.image[..len]).as_slice() {
                    let (p, sse) = refine_pose(start, &st.object, &st.image, f, lm);
                    if p.is_finite() && sse.is_finite() && !matches!(&best, Some(b) if b.0 <= sse) {
                        best = Some((sse, p));
                    }
                }
                best?.1
            }
        };
        pose.is_finite().then_some(pose)
    }

    /// RMS pixel distance of one identified marker's LEDs through the full camera model.
    fn marker_rms(&self, st: &FieldState, m: &Identified, pose: &Pose) -> f64 {
        let marker = &st.map.markers()[m.marker];
        let mut s = 0.0;
        for (k, p) in marker.points_m.iter().enumerate() {
            match self.camera.project(&pose.to_camera(p)) {
                Some(q) => s += (q - st.pixels[m.blobs[k]]).norm_squared(),
                None => return f64::INFINITY,
            }
        }
        (s / marker.points_m.len() as f64).sqrt()
    }

    /// The camera above the floor, within the distance bounds of every LED used.
    fn plausible_over(&self, pose: &Pose, object: &[Point3<f64>]) -> bool {
        let c = pose.camera_position_m();
        pose.is_finite()
            && c.z < 0.0
            && object.iter().all(|p| {
                let q = pose.to_camera(p);
                let d = q.coords.norm();
                q.z > 0.0 && d >= self.params.min_distance_m && d <= self.params.max_distance_m
            })
    }
}
