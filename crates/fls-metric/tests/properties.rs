//! Property tests: the KD-tree and polyline queries against brute force, and the invariants of
//! DESIGN §6 (shift invariance, polyline ≤ points, symmetric forms). Tolerance 1e-12 m: both sides
//! compute the same Euclidean norms, only summation order differs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fls_metric::nearest::{segment_distance_m, PointTarget, PolylineTarget};
use fls_metric::{compare, rms, DeltaOptions, TargetShape, TrajectoryTarget};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = Point3<f64>> {
    // Letter-sized coordinates, with y often exactly 0 (flat letters) to exercise equal values.
    (-0.5..0.5f64, prop_oneof![Just(0.0), -0.05..0.05f64], -0.1..0.8f64)
        .prop_map(|(x, y, z)| Point3::new(x, y, z))
}

fn brute_nearest(q: &Point3<f64>, pts: &[Point3<f64>]) -> f64 {
    pts.iter().map(|p| (q - p).norm()).fold(f64::INFINITY, f64::min)
}

fn brute_polyline(q: &Point3<f64>, lines: &[Vec<Point3<f64>>]) -> f64 {
    let mut best = f64::INFINITY;
    for l in lines {
        for p in l {
            best = best.min((q - p).norm());
        }
        for w in l.windows(2) {
            best = best.min(segment_distance_m(q, &w[0].into(), &w[1].into()));
        }
    }
    best
}

fn centred(ps: &[Point3<f64>]) -> Vec<Point3<f64>> {
    let c = ps.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / ps.len() as f64;
    ps.iter().map(|p| p - c).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn kd_tree_matches_brute_force(pts in prop::collection::vec(point(), 1..300), qs in prop::collection::vec(point(), 1..50)) {
        let t = PointTarget::new(&pts).unwrap();
        for q in &qs {
            let (i, d) = t.nearest(q);
            prop_assert!((d - brute_nearest(q, &pts)).abs() < 1e-12);
            prop_assert!(((q - pts[i]).norm() - d).abs() < 1e-12);
        }
    }

    #[test]
    fn polyline_matches_brute_force(lines in prop::collection::vec(prop::collection::vec(point(), 1..40), 1..5), qs in prop::collection::vec(point(), 1..50)) {
        let t = PolylineTarget::new(&lines).unwrap();
        for q in &qs {
            prop_assert!((t.nearest_distance_m(q) - brute_polyline(q, &lines)).abs() < 1e-12);
        }
    }

    #[test]
    fn delta_traj_matches_brute_force(traj in prop::collection::vec(point(), 1..200), flown in prop::collection::vec(point(), 1..200)) {
        let r = compare(&flown, &TrajectoryTarget::from_points(traj.clone()), &DeltaOptions::default()).unwrap();
        let (f, p) = (centred(&flown), centred(&traj));
        let fwd: Vec<f64> = f.iter().map(|q| brute_nearest(q, &p)).collect();
        let rev: Vec<f64> = p.iter().map(|q| brute_nearest(q, &f)).collect();
        prop_assert!((r.delta_traj_m - rms(&fwd)).abs() < 1e-12);
        prop_assert!((r.reverse_rms_m - rms(&rev)).abs() < 1e-12);
        let hd = fwd.iter().chain(&rev).copied().fold(0.0, f64::max);
        prop_assert!((r.hausdorff_m - hd).abs() < 1e-12);
        prop_assert!((r.chamfer_m - 0.5 * (rms(&fwd) + rms(&rev))).abs() < 1e-12);
        prop_assert!(r.delta_traj_m <= r.hausdorff_m + 1e-15);
    }

    #[test]
    fn polyline_form_is_never_larger(traj in prop::collection::vec(point(), 2..100), flown in prop::collection::vec(point(), 1..100)) {
        let target = TrajectoryTarget::from_points(traj);
        let pts = compare(&flown, &target, &DeltaOptions::default()).unwrap();
        let line = compare(&flown, &target, &DeltaOptions { shape: TargetShape::Polyline, ..Default::default() }).unwrap();
        prop_assert!(line.delta_traj_m <= pts.delta_traj_m + 1e-15);
    }

    #[test]
    fn shifting_either_set_changes_nothing(traj in prop::collection::vec(point(), 1..100), flown in prop::collection::vec(point(), 1..100), s in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)) {
        let shift = Vector3::new(s.0, s.1, s.2);
        let target = TrajectoryTarget::from_points(traj.clone());
        let a = compare(&flown, &target, &DeltaOptions::default()).unwrap();
        let moved: Vec<Point3<f64>> = flown.iter().map(|p| p + shift).collect();
        let b = compare(&moved, &target, &DeltaOptions::default()).unwrap();
        prop_assert!((a.delta_traj_m - b.delta_traj_m).abs() < 1e-9);
        prop_assert!((a.reverse_rms_m - b.reverse_rms_m).abs() < 1e-9);
    }
}
