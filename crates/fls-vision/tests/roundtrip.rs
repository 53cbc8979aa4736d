//! Round trip for every solver: project known marker points with the camera model (distortion
//! included), undistort, solve, and recover the pose to 1e-9 (rotation-matrix entries and metres)
//! without noise. Random cameras, markers and poses (proptest).

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use fls_vision::pose::lm::{
    refine_pose, refine_pose_with_tilt_prior, refine_yaw_position, LmParams, YawPosition,
};
use fls_vision::pose::{ap3p, attitude, ippe, Pose};
use fls_vision::{CameraModel, Undistort};
use nalgebra::{Point3, Rotation3, Vector2, Vector3};
use proptest::prelude::*;

const TOL: f64 = 1e-9;

fn pose_err(a: &Pose, b: &Pose) -> f64 {
    let dr = (a.camera_from_marker.matrix() - b.camera_from_marker.matrix()).abs().max();
    let dt = (a.t_m - b.t_m).abs().max();
    dr.max(dt)
}

fn camera() -> impl Strategy<Value = CameraModel> {
    (
        300.0..1000.0f64,
        0.9..1.1f64,
        -0.5..0.2f64,
        -0.2..0.4f64,
        -0.002..0.002f64,
        -0.002..0.002f64,
        -0.3..0.1f64,
    )
        .prop_map(|(f, aspect, k1, k2, p1, p2, k3)| CameraModel {
            fx: f,
            fy: f * aspect,
            skew: 0.0,
            cx: 320.0,
            cy: 240.0,
            dist: [k1, k2, p1, p2, k3],
        })
}

fn marker() -> impl Strategy<Value = [Point3<f64>; 4]> {
    prop_oneof![
        Just([[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]]),
        Just([[-0.075, 0.075], [0.025, 0.075], [0.075, -0.075], [-0.075, -0.075]]),
        // A random convex quadrilateral: one point per quadrant.
        (0.01..0.1f64, 0.01..0.1f64, 0.01..0.1f64, 0.01..0.1f64).prop_map(|(a, b, c, d)| [
            [-a, -a * 0.8],
            [b, -b * 1.1],
            [c * 0.9, c],
            [-d, d]
        ]),
    ]
    .prop_map(|m| m.map(|p| Point3::new(p[0], p[1], 0.0)))
}

fn camera_pose() -> impl Strategy<Value = (Point3<f64>, f64, f64, f64)> {
    (-0.3..0.3f64, -0.3..0.3f64, 0.5..2.5f64, -0.25..0.25f64, -0.25..0.25f64, -3.1..3.1f64)
        .prop_map(|(x, y, h, roll, pitch, yaw)| (Point3::new(x, y, -h), roll, pitch, yaw))
}

/// Projects and undistorts, or `None` when a point leaves the image or lies beyond the fold of the
/// random distortion (where undistortion rightly returns the other, in-fold preimage); such cases
/// are skipped.
fn observe(cam: &CameraModel, m: &[Point3<f64>; 4], pose: &Pose) -> Option<[Vector2<f64>; 4]> {
    let mut out = [Vector2::zeros(); 4];
    for (i, p) in m.iter().enumerate() {
        let px = cam.project(&pose.to_camera(p))?;
        if !(0.0..640.0).contains(&px.x) || !(0.0..480.0).contains(&px.y) {
            return None;
        }
        let n = cam.undistort(px, Undistort::Converge);
        let truth = pose.project_normalized(p)?;
        if (n - truth).norm() > 1e-12 {
            return None;
        }
        out[i] = n;
    }
    Some(out)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn all_solvers_recover_the_pose(cam in camera(), m in marker(), (c, roll, pitch, yaw) in camera_pose()) {
        let truth = Pose::from_camera(c, roll, pitch, yaw);
        let Some(obs) = observe(&cam, &m, &truth) else { return Ok(()) };
        let f = (cam.fx, cam.fy);
        // PnP's conditioning worsens with (distance / marker size)²: a 4 cm marker seen from 2.3 m
        // (a case proptest found) loses about 3000× the rounding of a marker seen from its own
        // size away, so the closed forms get 1e-12·(d/s)² where that exceeds their tolerance.
        let size = (m[0] - m[2]).norm().max((m[1] - m[3]).norm());
        let conditioning = (c.coords.norm() / size).powi(2);
        let tol = TOL.max(1e-12 * conditioning);

        // AP3P: one of the roots of the first three points is the truth; the fourth picks it.
        let roots = ap3p::solve3(&[m[0], m[1], m[2]], &[obs[0], obs[1], obs[2]]);
        let best = roots.iter().map(|p| pose_err(p, &truth)).fold(f64::INFINITY, f64::min);
        prop_assert!(best < tol, "AP3P roots miss the truth by {best:e}");
        let p4 = ap3p::solve4(&m, &obs, f).expect("AP3P with 4 points");
        prop_assert!(pose_err(&p4, &truth) < tol, "AP3P+4th {:e}", pose_err(&p4, &truth));

        // IPPE: exact in exact arithmetic, but completing the rotation takes a square root of
        // 1 − |q|², which near a fronto-parallel view turns rounding (1e-16) into ~1e-8 (1.4e-6 in
        // that far case); so the closed form is checked to 1e-6 (or 1e-9·(d/s)²) and IPPE + LM (how
        // the localizer uses it) to 1e-9.
        let ip = ippe::solve(&m, &obs);
        prop_assert!(!ip.is_empty());
        let ippe_tol = 1e-6f64.max(1e-9 * conditioning);
        prop_assert!(pose_err(&ip[0], &truth) < ippe_tol, "IPPE {:e}", pose_err(&ip[0], &truth));
        let (ip_lm, _) = refine_pose(&ip[0], &m, &obs, f, &LmParams::default());
        prop_assert!(pose_err(&ip_lm, &truth) < TOL, "IPPE+LM {:e}", pose_err(&ip_lm, &truth));

        // LM from a perturbed start converges back. (The start stays well inside the basin: a
        // 4 cm marker at 2.5 m has its flip minimum only a few degrees away.)
        let start = Pose {
            camera_from_marker: Rotation3::new(Vector3::new(1e-3, -2e-3, 1.5e-3)) * truth.camera_from_marker,
            t_m: truth.t_m + Vector3::new(1e-3, -1e-3, 3e-3),
        };
        let (lm, _) = refine_pose(&start, &m, &obs, f, &LmParams::default());
        prop_assert!(pose_err(&lm, &truth) < TOL, "LM {:e}", pose_err(&lm, &truth));

        // Attitude-aided: exact roll/pitch give the exact yaw and position, in closed form and
        // after refinement.
        let lin = attitude::solve_linear(&m, &obs, roll, pitch).expect("linear");
        let tilt = attitude::tilt_rotation(roll, pitch);
        prop_assert!(pose_err(&lin.to_pose(&tilt), &truth) < TOL, "attitude linear {:e}", pose_err(&lin.to_pose(&tilt), &truth));
        let (ap, _) = attitude::solve(&m, &obs, roll, pitch, f, &LmParams::default()).expect("attitude");
        prop_assert!(pose_err(&ap, &truth) < TOL, "attitude {:e}", pose_err(&ap, &truth));
        let perturbed = YawPosition { yaw_rad: lin.yaw_rad + 0.05, position_m: lin.position_m + Vector3::new(0.02, -0.02, 0.05) };
        let (yp, _) = refine_yaw_position(perturbed, &tilt, &m, &obs, f, &LmParams::default());
        prop_assert!(pose_err(&yp.to_pose(&tilt), &truth) < TOL);

        // MAP with the prior as a Gaussian: at the truth both terms vanish, so it stays there.
        let (map, _) = refine_pose_with_tilt_prior(&start, &m, &obs, f, (roll, pitch), 0.02, 0.5f64.to_radians(), &LmParams::default());
        prop_assert!(pose_err(&map, &truth) < TOL, "MAP {:e}", pose_err(&map, &truth));

        // The conventions: camera position and roll/pitch/yaw read back.
        let (r, p, y) = ap.camera_rpy_rad();
        prop_assert!((r - roll).abs() < TOL && (p - pitch).abs() < TOL);
        prop_assert!(fls_vision::localizer::angle_diff(y, yaw).abs() < TOL);
        prop_assert!((ap.camera_position_m() - c).norm() < TOL);
    }
}
