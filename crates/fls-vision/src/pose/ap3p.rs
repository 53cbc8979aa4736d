//! AP3P: an algebraic solution of the perspective-three-point problem in the manner of T. Ke and
//! S. Roumeliotis, "An Efficient Algebraic Solution to the Perspective-Three-Point Problem"
//! (CVPR 2017), which the original localizer uses through OpenCV's `SOLVEPNP_AP3P`.
//!
//! As in Ke & Roumeliotis, the rotation is written as two rotations about known axes (the
//! direction of `p1 − p2` must lie in the plane of the first two rays; a second angle turns about
//! that direction), the depths and the translation are eliminated, and the two remaining angle
//! equations collapse to one quartic — here in `cot θ` — whose real roots give up to four poses
//! directly, without the intermediate triangle of Grunert-style solvers. With a fourth point, the
//! root with the smallest reprojection error of that point is kept (what OpenCV's solvePnP does
//! with AP3P and 4 points). Derivation: `docs/notes/vision.md`.

use super::lm::{refine_pose, LmParams};
use super::Pose;

const POLISH: LmParams = LmParams { max_iterations: 8, step_tolerance: 1e-15 };
use nalgebra::{Matrix3, Matrix4, Point3, Vector2, Vector3};

/// All poses (up to 4) placing `object[0..3]` on the rays through `image[0..3]` (undistorted
/// normalized coordinates). Poses with a point behind the camera are dropped.
pub fn solve3(object: &[Point3<f64>; 3], image: &[Vector2<f64>; 3]) -> Vec<Pose> {
    let mut out = Vec::with_capacity(4);
    let b: Vec<Vector3<f64>> = image.iter().map(|q| Vector3::new(q.x, q.y, 1.0).normalize()).collect();
    let (p1, p2, p3) = (object[0].coords, object[1].coords, object[2].coords);
    let d12 = p1 - p2;
    let l = d12.norm();
    let k3 = b[0].cross(&b[1]);
    let k3n = k3.norm();
    if !(l > 0.0) || !(k3n > 1e-15) {
        return out;
    }
    let k1 = d12 / l;
    let k3 = k3 / k3n;
    let n = k3.cross(&b[0]);
    let cos_a = b[0].dot(&b[1]);
    let sin_a = b[1].dot(&n);
    if !(sin_a > 1e-15) {
        return out;
    }
    let cot_a = cos_a / sin_a;
    let u = p3 - p1;
    let a = u.dot(&k1);
    let u_perp = u - a * k1;
    let h = u_perp.norm();
    if !(h > 1e-15 * l) {
        return out; // collinear object points
    }
    let m = u_perp / h;
    let beta = Vector3::new(b[2].dot(&b[0]), b[2].dot(&n), b[2].dot(&k3));
    let (b1, b2, b3) = (beta.x, beta.y, beta.z);
    // P = pc·c + ps·s, Q = a·s (see the notes); F1 = β2 P − β1 Q, F2 = sQ + cP, F3 = β2 s + β1 c.
    let (pc, ps) = (l + a, -l * cot_a);
    let (f1c, f1s) = (b2 * pc, b2 * ps - b1 * a);
    let (gcc, gcs, gss) = (pc, ps, a);
    let b3s = b3 * b3;
    let h2 = h * h;
    let kcc = f1c * f1c - h2 * b1 * b1;
    let kcs = 2.0 * f1c * f1s - 2.0 * h2 * b1 * b2;
    let kss = f1s * f1s - h2 * b2 * b2;
    let e0 = b3s * gcc * gcc + kcc;
    let e1 = 2.0 * b3s * gcc * gcs + kcs;
    let e2 = b3s * (gcs * gcs + 2.0 * gcc * gss) + kcc + kss;
    let e3 = 2.0 * b3s * gcs * gss + kcs;
    let e4 = b3s * gss * gss + kss;
    // Homogeneous quartic Σ e_k c^(4−k) s^k = 0; s ≠ 0 on valid poses (the second depth is
    // −L s / sin α), so divide by s⁴: e0 σ⁴ + e1 σ³ + e2 σ² + e3 σ + e4 = 0 with σ = cot θ.
    let roots = real_roots_quartic([e0, e1, e2, e3, e4]);
    let world = Matrix3::from_columns(&[k1, m, k1.cross(&m)]);
    for sigma in roots {
        let s = -1.0 / (1.0 + sigma * sigma).sqrt();
        let c = sigma * s;
        let lambda1 = l * (c - cot_a * s);
        if !(lambda1 > 0.0) {
            continue;
        }
        let p = pc * c + ps * s;
        let q = a * s;
        let f3 = b2 * s + b1 * c;
        if !(f3.abs() > 1e-300) {
            continue;
        }
        let x = -(b2 * p - b1 * q) / f3; // h sin φ
        let y = b3 * (s * q + c * p) / f3; // h cos φ
        let r = x.hypot(y);
        if !(r > 0.0) {
            continue;
        }
        let (sin_phi, cos_phi) = (x / r, y / r);
        let d = c * b[0] + s * n;
        let cm = cos_phi * k3 + sin_phi * d.cross(&k3);
        let cam = Matrix3::from_columns(&[d, cm, d.cross(&cm)]);
        let rot = cam * world.transpose();
        let rot = super::orthonormalize(&rot);
        let t = lambda1 * b[0] - rot * p1;
        let pose = Pose { camera_from_marker: rot, t_m: t };
        // Near a double root (the two planar "flip" solutions close together) the quartic's root
        // is only good to ~sqrt(ε); a few Gauss–Newton steps on the three exactly-determined
        // correspondences restore full precision without changing which solution this is.
        let (pose, _) = refine_pose(&pose, object, image, (1.0, 1.0), &POLISH);
        if pose.is_finite() && object.iter().all(|o| pose.to_camera(o).z > 0.0) {
            out.push(pose);
        }
    }
    out
}

/// AP3P on the first three points, the fourth picking the root (the original's use). `None`
/// when no root puts all points in front of the camera.
pub fn solve4(object: &[Point3<f64>; 4], image: &[Vector2<f64>; 4], f: (f64, f64)) -> Option<Pose> {
    let poses = solve3(&[object[0], object[1], object[2]], &[image[0], image[1], image[2]]);
    poses
        .into_iter()
        .filter_map(|p| {
            let x = p.project_normalized(&object[3])?;
            let e = ((x.x - image[3].x) * f.0).powi(2) + ((x.y - image[3].y) * f.1).powi(2);
            Some((e, p))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, p)| p)
}

/// Real roots of `c[0] x⁴ + c[1] x³ + c[2] x² + c[3] x + c[4]`, from the companion matrix's
/// eigenvalues, each polished by Newton steps. Lower degree when leading coefficients vanish.
pub fn real_roots_quartic(c: [f64; 5]) -> Vec<f64> {
    let scale = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(scale > 0.0) || !scale.is_finite() {
        return Vec::new();
    }
    let c: Vec<f64> = c.iter().map(|v| v / scale).collect();
    let first = c.iter().position(|v| v.abs() > 1e-14).unwrap_or(4);
    let poly = &c[first..];
    let deg = poly.len() - 1;
    let mut roots = Vec::with_capacity(4);
    match deg {
        0 => {}
        1 => roots.push(-poly[1] / poly[0]),
        _ => {
            let mut comp = Matrix4::<f64>::zeros();
            for i in 0..deg {
                comp[(0, i)] = -poly[i + 1] / poly[0];
                if i + 1 < deg {
                    comp[(i + 1, i)] = 1.0;
                }
            }
            let sub = comp.view((0, 0), (deg, deg)).into_owned();
            if let Some(eig) = sub.try_schur(1e-15, 200).map(|s| s.complex_eigenvalues()) {
                for z in eig.iter() {
                    // Near-double real roots can come out as a complex pair with a small imaginary
                    // part; their real part is polished below and by the pose refinement.
                    if z.im.abs() <= 1e-4 * (1.0 + z.re.abs()) {
                        roots.push(z.re);
                    }
                }
            }
        }
    }
    let eval = |x: f64| poly.iter().fold((0.0, 0.0), |(p, dp), &a| (p * x + a, dp * x + p));
    for r in roots.iter_mut() {
        for _ in 0..4 {
            let (p, dp) = eval(*r);
            if !(dp.abs() > 0.0) {
                break;
            }
            let step = p / dp;
            if !step.is_finite() {
                break;
            }
            *r -= step;
            if step.abs() <= 1e-16 * (1.0 + r.abs()) {
                break;
            }
        }
    }
    roots.retain(|r| r.is_finite());
    roots
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(a: &Pose, b: &Pose) -> f64 {
        (a.camera_from_marker.matrix() - b.camera_from_marker.matrix())
            .abs()
            .max()
            .max((a.t_m - b.t_m).abs().max())
    }

    #[test]
    fn rotation_near_180_degrees_yaw_is_recovered() {
        // Regression: the rotation was assembled with nalgebra's iterative `from_matrix_eps`
        // started at the identity, which does not converge in 10 iterations for rotations near
        // 180° (a downward camera with yaw ≈ ±π); every AP3P root then came out ~0.1 off. Found by
        // the round-trip proptest (camera 0.5 m above the centre, roll −8.7°, yaw 160.7°).
        let m = [[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]]
            .map(|p| Point3::new(p[0], p[1], 0.0));
        for yaw in [2.8051215853352787, std::f64::consts::PI - 1e-6, -3.1] {
            let truth = Pose::from_camera(Point3::new(0.0, 0.0, -0.5), -0.1515, 0.0067, yaw);
            let obs = m.map(|p| truth.project_normalized(&p).unwrap());
            let best = solve3(&[m[0], m[1], m[2]], &[obs[0], obs[1], obs[2]])
                .iter()
                .map(|p| err(p, &truth))
                .fold(f64::INFINITY, f64::min);
            assert!(best < 1e-9, "yaw {yaw}: {best:e}");
            assert!(err(&solve4(&m, &obs, (670.0, 670.0)).unwrap(), &truth) < 1e-9);
        }
    }

    #[test]
    fn quartic_roots() {
        // (x − 1)(x + 2)(x − 3)(x − 0.5).
        let c = [1.0, -2.5, -4.0, 8.5, -3.0];
        let mut r = real_roots_quartic(c);
        r.sort_by(f64::total_cmp);
        let want = [-2.0, 0.5, 1.0, 3.0];
        assert_eq!(r.len(), 4);
        for (a, b) in r.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        // Degree drops when the leading coefficient vanishes: 2x − 4.
        assert_eq!(real_roots_quartic([0.0, 0.0, 0.0, 2.0, -4.0]), vec![2.0]);
        assert!(real_roots_quartic([0.0; 5]).is_empty());
    }
}
