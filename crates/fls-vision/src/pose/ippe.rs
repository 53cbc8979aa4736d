//! IPPE: Infinitesimal Plane-based Pose Estimation (T. Collins, A. Bartoli, "Infinitesimal
//! Plane-Based Pose Estimation", IJCV 109, 2014). From the homography's Jacobian at the marker
//! centre it gives, in closed form, the two rotations that a planar target cannot tell apart from
//! a weak-perspective view (the "flip"), each with its least-squares translation.

use super::{translation_for_rotation, Pose};
use nalgebra::{Matrix2, Matrix3, Point3, Rotation3, SMatrix, SVector, Vector2, Vector3};

/// The homography `H` (normalized so `H[2][2] = 1`) mapping marker-plane points `(X, Y)` to
/// normalized image points, by DLT with point normalization (Hartley). Needs ≥ 4 points; uses the
/// first 4 exactly (the marker has 4).
pub fn homography(plane: &[Vector2<f64>], image: &[Vector2<f64>]) -> Option<Matrix3<f64>> {
    if plane.len() < 4 || image.len() < 4 {
        return None;
    }
    let norm = |pts: &[Vector2<f64>]| {
        let c = pts[..4].iter().sum::<Vector2<f64>>() / 4.0;
        let s = pts[..4].iter().map(|p| (p - c).norm()).sum::<f64>() / 4.0;
        if !(s > 0.0) {
            return None;
        }
        let k = std::f64::consts::SQRT_2 / s;
        Some(Matrix3::new(k, 0.0, -k * c.x, 0.0, k, -k * c.y, 0.0, 0.0, 1.0))
    };
    let tp = norm(plane)?;
    let ti = norm(image)?;
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    let mut b = SVector::<f64, 8>::zeros();
    for i in 0..4 {
        let p = tp * plane[i].push(1.0);
        let q = ti * image[i].push(1.0);
        let (x, y, u, v) = (p.x, p.y, q.x, q.y);
        let r0 = [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y];
        let r1 = [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y];
        for j in 0..8 {
            a[(2 * i, j)] = r0[j];
            a[(2 * i + 1, j)] = r1[j];
        }
        b[2 * i] = u;
        b[2 * i + 1] = v;
    }
    let h = a.lu().solve(&b)?;
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0);
    let full = ti.try_inverse()? * hn * tp;
    let s = full[(2, 2)];
    if !(s.abs() > 1e-300) {
        return None;
    }
    Some(full / s)
}

/// At most this many points go into [`solve`] (the marker has 4); more are ignored.
pub const MAX_POINTS: usize = 16;

/// The two IPPE poses for a planar marker (points with z = 0), best first by reprojection error
/// in normalized units; fewer when the points are degenerate. Allocation-free (the per-frame
/// path of the localizer).
pub fn solve(object: &[Point3<f64>], image: &[Vector2<f64>]) -> Solutions {
    let mut out = Solutions {
        poses: [Pose { camera_from_marker: Rotation3::identity(), t_m: Vector3::zeros() }; 2],
        len: 0,
    };
    let n = object.len().min(image.len()).min(MAX_POINTS);
    if n < 4 {
        return out;
    }
    // IPPE works about the model's origin; centre the model so the Jacobian is taken at the marker
    // centre, where the approximation is best.
    let centre = object[..n].iter().map(|p| p.coords).sum::<Vector3<f64>>() / n as f64;
    let mut plane = [Vector2::zeros(); MAX_POINTS];
    let mut centred = [Point3::origin(); MAX_POINTS];
    for i in 0..n {
        centred[i] = Point3::from(object[i].coords - centre);
        plane[i] = centred[i].coords.xy();
    }
    let Some(h) = homography(&plane[..n], &image[..n]) else { return out };
    let v = Vector2::new(h[(0, 2)], h[(1, 2)]);
    let j = Matrix2::new(
        h[(0, 0)] - h[(2, 0)] * v.x,
        h[(0, 1)] - h[(2, 1)] * v.x,
        h[(1, 0)] - h[(2, 0)] * v.y,
        h[(1, 1)] - h[(2, 1)] * v.y,
    );
    let mut errs = [f64::INFINITY; 2];
    for r in rotations_from_jacobian(v, j).into_iter().flatten() {
        let Some(t_c) = translation_for_rotation(&r, &centred[..n], &image[..n]) else { continue };
        // Back to the marker's own origin: X = R (P − c) + t_c.
        let pose = Pose { camera_from_marker: r, t_m: t_c - r * centre };
        if !pose.is_finite() {
            continue;
        }
        errs[out.len] = super::reprojection_sse(&pose, &object[..n], &image[..n], (1.0, 1.0));
        out.poses[out.len] = pose;
        out.len += 1;
    }
    if out.len == 2 && errs[1] < errs[0] {
        out.poses.swap(0, 1);
    }
    out
}

/// Up to two poses (IPPE's pair), best first.
#[derive(Debug, Clone, Copy)]
pub struct Solutions {
    poses: [Pose; 2],
    len: usize,
}

impl Solutions {
    /// The poses found, best first.
    pub fn as_slice(&self) -> &[Pose] {
        &self.poses[..self.len]
    }

    /// Whether none was found.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl std::ops::Index<usize> for Solutions {
    type Output = Pose;
    fn index(&self, i: usize) -> &Pose {
        &self.as_slice()[i]
    }
}

/// IPPE's closed form: the two rotations whose plane Jacobian at the image point `v` is `j`.
fn rotations_from_jacobian(v: Vector2<f64>, j: Matrix2<f64>) -> [Option<Rotation3<f64>>; 2] {
    let p = Vector3::new(v.x, v.y, 1.0).normalize();
    // Rv turns the optical axis onto the ray through v.
    let rv = Rotation3::rotation_between(&Vector3::z(), &p).unwrap_or_else(Rotation3::identity);
    let rvm = rv.matrix();
    // B = [I | −v] Rv[:, 0..2]
    let b = Matrix2::new(
        rvm[(0, 0)] - v.x * rvm[(2, 0)],
        rvm[(0, 1)] - v.x * rvm[(2, 1)],
        rvm[(1, 0)] - v.y * rvm[(2, 0)],
        rvm[(1, 1)] - v.y * rvm[(2, 1)],
    );
    let Some(binv) = b.try_inverse() else { return [None, None] };
    let a = binv * j;
    // Largest singular value of the 2×2 A, in closed form.
    let fro2 = a.norm_squared();
    let det = a.determinant();
    let disc = (fro2 * fro2 - 4.0 * det * det).max(0.0);
    let gamma = ((fro2 + disc.sqrt()) / 2.0).sqrt();
    if !(gamma > 0.0) || !gamma.is_finite() {
        return [None, None];
    }
    let q = a / gamma;
    // Complete the 3×2 orthonormal matrix [q; bᵀ]: G = I − QᵀQ = b bᵀ.
    let g = Matrix2::identity() - q.transpose() * q;
    let b0 = g[(0, 0)].max(0.0).sqrt();
    let mut b1 = g[(1, 1)].max(0.0).sqrt();
    if g[(0, 1)] < 0.0 {
        b1 = -b1;
    }
    let mut out = [None, None];
    for (slot, sign) in out.iter_mut().zip([1.0, -1.0]) {
        let c1 = Vector3::new(q[(0, 0)], q[(1, 0)], sign * b0);
        let c2 = Vector3::new(q[(0, 1)], q[(1, 1)], sign * b1);
        let c3 = c1.cross(&c2);
        let m = Matrix3::from_columns(&[c1, c2, c3]);
        // Re-orthonormalize against rounding (the columns are orthonormal up to ~1e-12).
        let r = super::orthonormalize(&(rvm * m));
        *slot = Some(r);
    }
    out
}
