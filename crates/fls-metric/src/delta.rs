//! Δ_Traj and its variants on plain point sets (DESIGN §6). See `docs/notes/delta_traj.md`.

use fls_core::Trajectory;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::nearest::{PointTarget, PolylineTarget};
use crate::MetricError;

/// What "the nearest point of the trajectory" means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TargetShape {
    /// The trajectory's setpoints as a set of points (the paper's definition; the default).
    #[default]
    Points,
    /// The polylines through the setpoints: distance to the nearest point on any segment.
    Polyline,
}

impl TargetShape {
    /// `points` or `polyline`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Points => "points",
            Self::Polyline => "polyline",
        }
    }
}

/// How to compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct DeltaOptions {
    /// Points or polyline for the flown → trajectory direction. Default: points.
    pub shape: TargetShape,
    /// Translate each point set so its centroid is at the origin first. Default: true (DESIGN §6).
    pub align_centroids: bool,
}

impl Default for DeltaOptions {
    fn default() -> Self {
        Self { shape: TargetShape::Points, align_centroids: true }
    }
}

/// The intended side of a comparison: the trajectory's points, and the polylines through them.
///
/// The centroid used for alignment is always the centroid of [`TrajectoryTarget::points`], so the
/// point and polyline forms are aligned identically (and the polyline form is never larger).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryTarget {
    /// The points (setpoints).
    pub points: Vec<Point3<f64>>,
    /// Polylines whose vertices include every point of `points` (they may start with an extra vertex
    /// where a fragment begins, see [`TrajectoryTarget::lit`]).
    pub polylines: Vec<Vec<Point3<f64>>>,
    /// What was selected, for messages (`all setpoints`, `lit fragments`).
    pub selection: String,
}

impl TrajectoryTarget {
    /// Every setpoint: `start_position` and all fragments' positions (the paper form); one polyline
    /// through them in flight order.
    pub fn all(trajectory: &Trajectory) -> Self {
        let points = trajectory.all_points();
        Self { polylines: vec![points.clone()], points, selection: "all setpoints".into() }
    }

    /// The setpoints of the lit fragments only (the lit form). The polyline of each lit fragment
    /// starts at the point the fragment starts from (the previous fragment's last setpoint, or
    /// `start_position`), because the stroke is lit from there; that vertex is not one of `points`.
    pub fn lit(trajectory: &Trajectory) -> Self {
        let mut polylines = Vec::new();
        let mut previous = trajectory.start_position;
        for f in &trajectory.fragments {
            if f.state.is_lit() && !f.positions.is_empty() {
                let mut line = Vec::with_capacity(f.positions.len() + 1);
                line.push(previous);
                line.extend_from_slice(&f.positions);
                polylines.push(line);
            }
            if let Some(last) = f.positions.last() {
                previous = *last;
            }
        }
        Self { points: trajectory.lit_points(), polylines, selection: "lit fragments".into() }
    }

    /// Arbitrary points, joined in order into one polyline.
    pub fn from_points(points: Vec<Point3<f64>>) -> Self {
        Self { polylines: vec![points.clone()], points, selection: "given points".into() }
    }
}

/// Every number of one comparison. Distances in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeltaReport {
    /// The options used.
    pub options: DeltaOptions,
    /// Number of flown samples compared.
    pub flown_samples: usize,
    /// Number of trajectory points compared.
    pub trajectory_points: usize,
    /// **Δ_Traj** (DESIGN §6): RMS over flown samples of the distance to the nearest trajectory
    /// point (or polyline point, per `options.shape`), m.
    pub delta_traj_m: f64,
    /// The largest of those distances (directed Hausdorff, flown → trajectory), m.
    pub max_flown_to_trajectory_m: f64,
    /// The reverse direction, what the reference script computes: RMS over trajectory points of the
    /// distance to the nearest flown sample, m. Always point to point.
    pub reverse_rms_m: f64,
    /// The largest of those distances (directed Hausdorff, trajectory → flown), m.
    pub max_trajectory_to_flown_m: f64,
    /// Symmetric Chamfer distance: the mean of the two directed RMS distances,
    /// `(delta_traj_m + reverse_rms_m) / 2`, m.
    pub chamfer_m: f64,
    /// Hausdorff distance: the larger of the two directed maxima, m.
    pub hausdorff_m: f64,
    /// The shift applied to the flown samples (minus their centroid), m; zero without alignment.
    pub flown_shift_m: [f64; 3],
    /// The shift applied to the trajectory (minus its centroid), m; zero without alignment.
    pub trajectory_shift_m: [f64; 3],
}

/// The centroid of a non-empty point set.
pub fn centroid(points: &[Point3<f64>]) -> Point3<f64> {
    let sum: Vector3<f64> = points.iter().fold(Vector3::zeros(), |acc, p| acc + p.coords);
    Point3::from(sum / points.len() as f64)
}

/// Root mean square of distances (0 for none).
pub fn rms(distances_m: &[f64]) -> f64 {
    if distances_m.is_empty() {
        return 0.0;
    }
    (distances_m.iter().map(|d| d * d).sum::<f64>() / distances_m.len() as f64).sqrt()
}

fn check_finite(what: &'static str, points: &[Point3<f64>]) -> Result<(), MetricError> {
    for (index, p) in points.iter().enumerate() {
        if let Some(value) = p.coords.iter().copied().find(|v| !v.is_finite()) {
            return Err(MetricError::NonFinite { what, index, value });
        }
    }
    Ok(())
}

/// The aligned point sets and shifts of a comparison.
struct Aligned {
    flown: Vec<Point3<f64>>,
    target: TrajectoryTarget,
    flown_shift: Vector3<f64>,
    target_shift: Vector3<f64>,
}

fn align(
    flown: &[Point3<f64>],
    target: &TrajectoryTarget,
    options: &DeltaOptions,
) -> Result<Aligned, MetricError> {
    if flown.is_empty() {
        return Err(MetricError::NoFlownSamples { selection: "the flown point set is empty".into() });
    }
    if target.points.is_empty() {
        return Err(MetricError::NoTrajectoryPoints { selection: target.selection.clone() });
    }
    check_finite("flown", flown)?;
    check_finite("trajectory", &target.points)?;
    for line in &target.polylines {
        check_finite("trajectory", line)?;
    }
    let (flown_shift, target_shift) = if options.align_centroids {
        (-centroid(flown).coords, -centroid(&target.points).coords)
    } else {
        (Vector3::zeros(), Vector3::zeros())
    };
    let shift = |ps: &[Point3<f64>], s: &Vector3<f64>| ps.iter().map(|p| p + s).collect::<Vec<_>>();
    Ok(Aligned {
        flown: shift(flown, &flown_shift),
        target: TrajectoryTarget {
            points: shift(&target.points, &target_shift),
            polylines: target.polylines.iter().map(|l| shift(l, &target_shift)).collect(),
            selection: target.selection.clone(),
        },
        flown_shift,
        target_shift,
    })
}

/// For each flown sample (after alignment per `options`), the distance to the nearest point of the
/// trajectory (or polyline), m — the terms of Δ_Traj, in the samples' order (for "Δ_Traj over time").
pub fn flown_errors_m(
    flown: &[Point3<f64>],
    target: &TrajectoryTarget,
    options: &DeltaOptions,
) -> Result<Vec<f64>, MetricError> {
    let a = align(flown, target, options)?;
    forward_distances(&a, options.shape)
}

fn forward_distances(a: &Aligned, shape: TargetShape) -> Result<Vec<f64>, MetricError> {
    let no_points = || MetricError::NoTrajectoryPoints { selection: a.target.selection.clone() };
    Ok(match shape {
        TargetShape::Points => {
            let tree = PointTarget::new(&a.target.points).ok_or_else(no_points)?;
            a.flown.iter().map(|q| tree.nearest_distance_m(q)).collect()
        }
        TargetShape::Polyline => {
            let lines = PolylineTarget::new(&a.target.polylines).ok_or_else(no_points)?;
            a.flown.iter().map(|q| lines.nearest_distance_m(q)).collect()
        }
    })
}

/// Compares flown samples with a trajectory target: Δ_Traj and all its variants.
pub fn compare(
    flown: &[Point3<f64>],
    target: &TrajectoryTarget,
    options: &DeltaOptions,
) -> Result<DeltaReport, MetricError> {
    let a = align(flown, target, options)?;
    let forward = forward_distances(&a, options.shape)?;
    let flown_tree = PointTarget::new(&a.flown)
        .ok_or_else(|| MetricError::NoFlownSamples { selection: "the flown point set is empty".into() })?;
    let reverse: Vec<f64> = a.target.points.iter().map(|p| flown_tree.nearest_distance_m(p)).collect();
    let max = |d: &[f64]| d.iter().copied().fold(0.0_f64, f64::max);
    let (delta, reverse_rms) = (rms(&forward), rms(&reverse));
    let (max_fwd, max_rev) = (max(&forward), max(&reverse));
    Ok(DeltaReport {
        options: *options,
        flown_samples: flown.len(),
        trajectory_points: target.points.len(),
        delta_traj_m: delta,
        max_flown_to_trajectory_m: max_fwd,
        reverse_rms_m: reverse_rms,
        max_trajectory_to_flown_m: max_rev,
        chamfer_m: 0.5 * (delta + reverse_rms),
        hausdorff_m: max_fwd.max(max_rev),
        flown_shift_m: a.flown_shift.into(),
        trajectory_shift_m: a.target_shift.into(),
    })
}

/// Δ_Traj of the paper's definition on plain point sets, m: centroid alignment, nearest point (KD-tree),
/// RMS. The building block of [`crate::delta_traj_mm`].
pub fn delta_traj_points_m(
    flown: &[Point3<f64>],
    trajectory_points: &[Point3<f64>],
) -> Result<f64, MetricError> {
    let target = TrajectoryTarget::from_points(trajectory_points.to_vec());
    Ok(rms(&flown_errors_m(flown, &target, &DeltaOptions::default())?))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn square_path(n: usize) -> Vec<Point3<f64>> {
        // A dense square outline in the x–z plane.
        let mut v = Vec::new();
        for i in 0..n {
            let s = i as f64 / n as f64;
            v.push(Point3::new(s, 0.0, 0.0));
            v.push(Point3::new(1.0, 0.0, s));
            v.push(Point3::new(1.0 - s, 0.0, 1.0));
            v.push(Point3::new(0.0, 0.0, 1.0 - s));
        }
        v
    }

    #[test]
    fn offset_by_d_everywhere_gives_d() {
        // A straight line of setpoints and the same line flown 7 mm off in depth (y): every flown
        // sample is exactly 7 mm from its setpoint and farther from every other. Without alignment
        // Δ_Traj is 7 mm; with alignment the two centroids differ by exactly the offset, which
        // alignment removes.
        let traj: Vec<Point3<f64>> = (0..100).map(|i| Point3::new(i as f64 * 0.01, 0.0, 0.0)).collect();
        let flown: Vec<Point3<f64>> = traj.iter().map(|p| p + Vector3::new(0.0, 0.007, 0.0)).collect();
        let target = TrajectoryTarget::from_points(traj.clone());
        let raw = DeltaOptions { align_centroids: false, ..Default::default() };
        let r = compare(&flown, &target, &raw).unwrap();
        assert_abs_diff_eq!(r.delta_traj_m, 0.007, epsilon = 1e-15);
        assert_abs_diff_eq!(r.reverse_rms_m, 0.007, epsilon = 1e-15);
        assert_abs_diff_eq!(r.hausdorff_m, 0.007, epsilon = 1e-15);
        assert_abs_diff_eq!(r.chamfer_m, 0.007, epsilon = 1e-15);
        assert_abs_diff_eq!(delta_traj_points_m(&flown, &traj).unwrap(), 0.0, epsilon = 1e-15);
    }

    #[test]
    fn offset_perpendicular_to_a_ring_survives_alignment() {
        // A ring of setpoints in the x–z plane and the same ring flown 5 mm in front (y): the
        // centroids differ only in y, by 5 mm; after alignment the ring sits 0 mm off. A ring flown
        // *radially* 5 mm larger keeps its centroid, so Δ_Traj is the 5 mm offset, by hand:
        // every flown sample lies at radius 0.205 with its setpoint at radius 0.2 on the same ray.
        let n = 720;
        let ring = |r: f64| -> Vec<Point3<f64>> {
            (0..n)
                .map(|i| {
                    let a = i as f64 * std::f64::consts::TAU / n as f64;
                    Point3::new(r * a.cos(), 0.0, 0.3 + r * a.sin())
                })
                .collect()
        };
        let traj = ring(0.2);
        let bigger = ring(0.205);
        assert_abs_diff_eq!(delta_traj_points_m(&bigger, &traj).unwrap(), 0.005, epsilon = 1e-12);
        let shifted: Vec<Point3<f64>> = traj.iter().map(|p| p + Vector3::new(0.0, 0.005, 0.0)).collect();
        assert_abs_diff_eq!(delta_traj_points_m(&shifted, &traj).unwrap(), 0.0, epsilon = 1e-12);
    }

    #[test]
    fn centroid_alignment_cancels_a_shift() {
        let traj = square_path(50);
        let shift = Vector3::new(0.3, -0.2, 0.11);
        let flown: Vec<Point3<f64>> = traj.iter().map(|p| p + shift).collect();
        let target = TrajectoryTarget::from_points(traj.clone());
        let aligned = compare(&flown, &target, &DeltaOptions::default()).unwrap();
        assert_abs_diff_eq!(aligned.delta_traj_m, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(aligned.hausdorff_m, 0.0, epsilon = 1e-12);
        let raw =
            compare(&flown, &target, &DeltaOptions { align_centroids: false, ..Default::default() }).unwrap();
        assert!(raw.delta_traj_m > 0.1, "{raw:?}");
    }

    #[test]
    fn polyline_form_never_exceeds_point_form() {
        // Sparse setpoints; flown samples between them: the polyline is closer.
        let traj: Vec<Point3<f64>> = (0..=10).map(|i| Point3::new(i as f64 * 0.1, 0.0, 0.0)).collect();
        let flown: Vec<Point3<f64>> = (0..=100).map(|i| Point3::new(i as f64 * 0.01, 0.002, 0.0)).collect();
        let target = TrajectoryTarget::from_points(traj);
        let raw = DeltaOptions { align_centroids: false, shape: TargetShape::Points };
        let points = compare(&flown, &target, &raw).unwrap();
        let line = compare(&flown, &target, &DeltaOptions { shape: TargetShape::Polyline, ..raw }).unwrap();
        assert!(line.delta_traj_m <= points.delta_traj_m);
        // On the polyline, every sample is exactly 2 mm off.
        assert_abs_diff_eq!(line.delta_traj_m, 0.002, epsilon = 1e-15);
        // Point form by hand: offsets along x cycle through 0, 10, 20, 30, 40, 50, 40, … mm.
        let mut sum = 0.0;
        for i in 0..=100 {
            let along = (i % 10).min(10 - i % 10) as f64 * 0.01;
            sum += along * along + 0.002 * 0.002;
        }
        assert_abs_diff_eq!(points.delta_traj_m, (sum / 101.0).sqrt(), epsilon = 1e-15);
    }

    #[test]
    fn reverse_direction_counts_unflown_parts() {
        // Flying only half the line: forward error 0, reverse error from the unflown half.
        let traj: Vec<Point3<f64>> = (0..=4).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        let flown = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(2.0, 0.0, 0.0)];
        let raw = DeltaOptions { align_centroids: false, ..Default::default() };
        let r = compare(&flown, &TrajectoryTarget::from_points(traj), &raw).unwrap();
        assert_eq!(r.delta_traj_m, 0.0);
        assert_abs_diff_eq!(r.reverse_rms_m, (5.0f64 / 5.0).sqrt(), epsilon = 1e-15); // 0,0,0,1,2 → (1+4)/5
        assert_eq!(r.max_trajectory_to_flown_m, 2.0);
        assert_eq!(r.hausdorff_m, 2.0);
        assert_abs_diff_eq!(r.chamfer_m, 0.5, epsilon = 1e-15);
    }

    #[test]
    fn lit_target_joins_each_stroke_to_its_start() {
        use fls_core::{Fragment, SegmentState, TrajectoryMeta};
        let p = |x: f64, z: f64| Point3::new(x, 0.0, z);
        let frag = |state, ps: Vec<Point3<f64>>| Fragment {
            state,
            velocities: vec![Vector3::zeros(); ps.len()],
            positions: ps,
            accelerations: None,
        };
        let t = Trajectory {
            fps: 30.0,
            reference_duration_s: 0.0,
            start_position: p(0.0, 0.0),
            fragments: vec![
                frag(SegmentState::Lit, vec![p(0.0, 0.1), p(0.0, 0.2)]),
                frag(SegmentState::Dark, vec![p(0.1, 0.2)]),
                frag(SegmentState::Lit, vec![p(0.1, 0.1)]),
                frag(SegmentState::Return, vec![p(0.0, 0.0)]),
            ],
            meta: TrajectoryMeta::default(),
        };
        let lit = TrajectoryTarget::lit(&t);
        assert_eq!(lit.points, vec![p(0.0, 0.1), p(0.0, 0.2), p(0.1, 0.1)]);
        assert_eq!(
            lit.polylines,
            vec![vec![p(0.0, 0.0), p(0.0, 0.1), p(0.0, 0.2)], vec![p(0.1, 0.2), p(0.1, 0.1)]]
        );
        let all = TrajectoryTarget::all(&t);
        assert_eq!(all.points.len(), 6);
    }

    #[test]
    fn empty_and_non_finite_inputs_are_errors() {
        let t = TrajectoryTarget::from_points(vec![Point3::origin()]);
        assert!(matches!(
            compare(&[], &t, &DeltaOptions::default()),
            Err(MetricError::NoFlownSamples { .. })
        ));
        let empty = TrajectoryTarget::from_points(vec![]);
        assert!(matches!(
            compare(&[Point3::origin()], &empty, &DeltaOptions::default()),
            Err(MetricError::NoTrajectoryPoints { .. })
        ));
        let nan = [Point3::origin(), Point3::new(0.0, f64::NAN, 0.0)];
        assert!(matches!(
            compare(&nan, &t, &DeltaOptions::default()),
            Err(MetricError::NonFinite { what: "flown", index: 1, .. })
        ));
    }
}
