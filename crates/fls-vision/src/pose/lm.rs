//! Levenberg–Marquardt refinement of reprojection error, for the full 6-DoF pose and for the
//! attitude-aided 4-DoF pose (yaw + position with roll and pitch held). Residuals are normalized
//! image residuals scaled by `(fx, fy)`, i.e. close to pixels for a lens with moderate distortion.
//! Analytic Jacobians; the rotation is updated multiplicatively (`R ← exp([ω]×) R`).

use super::Pose;
use nalgebra::{Point3, Rotation3, SMatrix, SVector, Vector2, Vector3};

/// Iteration limits of the refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmParams {
    /// At most this many accepted or rejected steps. Default 30.
    pub max_iterations: usize,
    /// Stop when a step's norm is below this (radians / metres). Default 1e-13.
    pub step_tolerance: f64,
}

impl Default for LmParams {
    fn default() -> Self {
        LmParams { max_iterations: 30, step_tolerance: 1e-10 }
    }
}

fn skew(v: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Generic LM on `N` parameters; `eval` returns the residual SSE and fills JᵀJ, Jᵀr at a state.
fn lm_loop<const N: usize, S: Copy>(
    mut state: S,
    params: &LmParams,
    eval: impl Fn(&S, bool) -> Option<(f64, SMatrix<f64, N, N>, SVector<f64, N>)>,
    apply: impl Fn(&S, &SVector<f64, N>) -> S,
) -> (S, f64) {
    let Some((mut cost, mut jtj, mut jtr)) = eval(&state, true) else { return (state, f64::INFINITY) };
    let mut lambda = 1e-3;
    let mut rejected = 0;
    for _ in 0..params.max_iterations {
        if cost < 1e-30 {
            break;
        }
        let mut a = jtj;
        for i in 0..N {
            a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
        }
        let Some(step) = cholesky_solve(a, -jtr) else {
            lambda *= 10.0;
            continue;
        };
        let cand = apply(&state, &step);
        match eval(&cand, true) {
            Some((c, j2, r2)) if c <= cost => {
                state = cand;
                rejected = 0;
                // Converged when the step is negligible or the cost no longer drops measurably
                // (rounding floor); without this, LM spends its iterations on rejected steps.
                let done = step.norm() < params.step_tolerance || cost - c <= 1e-8 * cost;
                cost = c;
                jtj = j2;
                jtr = r2;
                lambda = (lambda / 10.0).max(1e-12);
                if done {
                    break;
                }
            }
            _ => {
                lambda *= 10.0;
                rejected += 1;
                // Four rejections in a row (damping up 10⁴): at the minimum to rounding already.
                if rejected >= 4 {
                    break;
                }
            }
        }
    }
    (state, cost)
}

/// Solves `a · x = b` for a symmetric positive-definite `a` by Cholesky (`a = L·Lᵀ`), `None` when
/// `a` is not positive definite. Written out for the fixed N ≤ 6 of the LM steps: nalgebra's
/// generic `Cholesky` + `solve` were a third of the LM time here (not inlined, copies between
/// storages), this inlines to a few dozen fused multiply-adds.
#[inline]
fn cholesky_solve<const N: usize>(a: SMatrix<f64, N, N>, b: SVector<f64, N>) -> Option<SVector<f64, N>> {
    // `l` is L below the diagonal; `inv` holds 1 / L[i][i] (one division per row, not per entry).
    let mut l = [[0.0f64; N]; N];
    let mut inv = [0.0f64; N];
    for i in 0..N {
        for j in 0..i {
            let dot: f64 = l[i][..j].iter().zip(&l[j][..j]).map(|(p, q)| p * q).sum();
            l[i][j] = (a[(i, j)] - dot) * inv[j];
        }
        let d = a[(i, i)] - l[i][..i].iter().map(|v| v * v).sum::<f64>();
        if !(d > 0.0) {
            return None;
        }
        inv[i] = 1.0 / d.sqrt();
    }
    // L·y = b, then Lᵀ·x = y.
    let mut y = [0.0f64; N];
    for i in 0..N {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum * inv[i];
    }
    let mut x = SVector::<f64, N>::zeros();
    for i in (0..N).rev() {
        let mut sum = y[i];
        for k in i + 1..N {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum * inv[i];
    }
    Some(x)
}

/// Adds `jᵀj` and `jᵀr` of a 2-row Jacobian to the normal equations, element by element (the
/// generic matrix products did not inline).
#[inline]
fn add_normal_equations<const N: usize>(
    j: &SMatrix<f64, 2, N>,
    r: &Vector2<f64>,
    jtj: &mut SMatrix<f64, N, N>,
    jtr: &mut SVector<f64, N>,
) {
    for a in 0..N {
        let (ja0, ja1) = (j[(0, a)], j[(1, a)]);
        jtr[a] += ja0 * r.x + ja1 * r.y;
        for b in 0..N {
            jtj[(a, b)] += ja0 * j[(0, b)] + ja1 * j[(1, b)];
        }
    }
}

/// Accumulates one point's residual and its camera-point Jacobian into JᵀJ, Jᵀr.
/// `dx` is d(camera point)/d(params) (3×N). Returns `None` behind the camera.
fn accumulate<const N: usize>(
    x: &Vector3<f64>,
    q: &Vector2<f64>,
    dx: &SMatrix<f64, 3, N>,
    f: (f64, f64),
    acc: &mut (f64, SMatrix<f64, N, N>, SVector<f64, N>),
) -> Option<()> {
    accumulate_weighted(x, q, dx, f, 1.0, acc)
}

/// [`accumulate`] with the point's squared residual weighted by `w` (its residual and Jacobian
/// scaled by √w; `w = 1` leaves every bit as unweighted).
fn accumulate_weighted<const N: usize>(
    x: &Vector3<f64>,
    q: &Vector2<f64>,
    dx: &SMatrix<f64, 3, N>,
    f: (f64, f64),
    w: f64,
    acc: &mut (f64, SMatrix<f64, N, N>, SVector<f64, N>),
) -> Option<()> {
    if !(x.z > 1e-12) {
        return None;
    }
    let iz = 1.0 / x.z;
    let (u, v) = (x.x * iz, x.y * iz);
    let sw = w.sqrt();
    let r = Vector2::new((u - q.x) * f.0, (v - q.y) * f.1) * sw;
    let dpi = SMatrix::<f64, 2, 3>::new(f.0 * iz, 0.0, -f.0 * u * iz, 0.0, f.1 * iz, -f.1 * v * iz);
    let j = dpi * dx * sw;
    acc.0 += r.norm_squared();
    add_normal_equations(&j, &r, &mut acc.1, &mut acc.2);
    Some(())
}

/// The reprojection SSE, JᵀJ and Jᵀr of a full pose (R ← exp([ω]×)R, t ← t + δt) over all points;
/// `None` when a point is behind the camera. Shared by the plain and the prior-aware refinement.
/// `weights` (one per point, or empty for all 1) weigh the points' squared residuals.
fn pose_reprojection_terms(
    p: &Pose,
    object: &[Point3<f64>],
    image: &[Vector2<f64>],
    weights: &[f64],
    f: (f64, f64),
) -> Option<(f64, SMatrix<f64, 6, 6>, SVector<f64, 6>)> {
    let mut acc = (0.0, SMatrix::<f64, 6, 6>::zeros(), SVector::<f64, 6>::zeros());
    for (i, (pm, q)) in object.iter().zip(image).enumerate() {
        let rp = p.camera_from_marker * pm.coords;
        let x = rp + p.t_m;
        let mut dx = SMatrix::<f64, 3, 6>::zeros();
        dx.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew(&rp)));
        dx.fixed_view_mut::<3, 3>(0, 3).copy_from(&nalgebra::Matrix3::identity());
        accumulate_weighted(&x, q, &dx, f, weights.get(i).copied().unwrap_or(1.0), &mut acc)?;
    }
    Some(acc)
}

/// Refines all six degrees of freedom. Returns the refined pose and its SSE (pixel-like units²).
pub fn refine_pose(
    pose: &Pose,
    object: &[Point3<f64>],
    image: &[Vector2<f64>],
    f: (f64, f64),
    params: &LmParams,
) -> (Pose, f64) {
    let eval = |p: &Pose, _: bool| pose_reprojection_terms(p, object, image, &[], f);
    let apply = |p: &Pose, s: &SVector<f64, 6>| {
        let w = Vector3::new(s[0], s[1], s[2]);
        let dr = Rotation3::new(w);
        // With R ← dR·R the translation is independent: t ← t + δt.
        Pose { camera_from_marker: dr * p.camera_from_marker, t_m: p.t_m + Vector3::new(s[3], s[4], s[5]) }
    };
    lm_loop(*pose, params, eval, apply)
}

/// State of the attitude-aided refinement: yaw and camera position, roll/pitch fixed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YawPosition {
    /// Camera yaw, radians (dataset convention).
    pub yaw_rad: f64,
    /// Camera centre in the marker frame, metres.
    pub position_m: Vector3<f64>,
}

/// Refines yaw and position with the tilt `marker_from_camera = Rz(yaw) · tilt` held, where
/// `tilt = Ry(pitch) Rx(roll)`. Returns the refined state and its SSE.
pub fn refine_yaw_position(
    start: YawPosition,
    tilt: &Rotation3<f64>,
    object: &[Point3<f64>],
    image: &[Vector2<f64>],
    f: (f64, f64),
    params: &LmParams,
) -> (YawPosition, f64) {
    let tilt_t = tilt.inverse();
    let eval = |s: &YawPosition, _: bool| {
        let (sn, cs) = s.yaw_rad.sin_cos();
        // camera_from_marker = tiltᵀ Rz(ψ)ᵀ; d/dψ of Rz(ψ)ᵀ:
        let rz_t = nalgebra::Matrix3::new(cs, sn, 0.0, -sn, cs, 0.0, 0.0, 0.0, 1.0);
        let drz_t = nalgebra::Matrix3::new(-sn, cs, 0.0, -cs, -sn, 0.0, 0.0, 0.0, 0.0);
        let r = tilt_t.matrix() * rz_t;
        let dr = tilt_t.matrix() * drz_t;
        let mut acc = (0.0, SMatrix::<f64, 4, 4>::zeros(), SVector::<f64, 4>::zeros());
        for (pm, q) in object.iter().zip(image) {
            let d = pm.coords - s.position_m;
            let x = r * d;
            let mut dx = SMatrix::<f64, 3, 4>::zeros();
            dx.fixed_view_mut::<3, 1>(0, 0).copy_from(&(dr * d));
            dx.fixed_view_mut::<3, 3>(0, 1).copy_from(&(-r));
            accumulate(&x, q, &dx, f, &mut acc)?;
        }
        Some(acc)
    };
    let apply = |s: &YawPosition, d: &SVector<f64, 4>| YawPosition {
        yaw_rad: s.yaw_rad + d[0],
        position_m: s.position_m + Vector3::new(d[1], d[2], d[3]),
    };
    lm_loop(start, params, eval, apply)
}

impl YawPosition {
    /// The full pose for a given tilt `Ry(pitch) Rx(roll)`.
    pub fn to_pose(&self, tilt: &Rotation3<f64>) -> Pose {
        let marker_from_camera = Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_rad) * tilt;
        let r = marker_from_camera.inverse();
        Pose { camera_from_marker: r, t_m: -(r * self.position_m) }
    }
}

/// Refines all six degrees of freedom with a Gaussian prior on the camera's roll and pitch: the
/// maximum a posteriori pose when image residuals have σ `sigma_px` per coordinate and the prior
/// angles σ `sigma_rad`. The prior enters as two residuals `(σ_px/σ_rad)(angle − prior)`, so the
/// cost stays in pixel units. Returns the refined pose and its SSE (prior terms included).
#[allow(clippy::too_many_arguments)]
pub fn refine_pose_with_tilt_prior(
    pose: &Pose,
    object: &[Point3<f64>],
    image: &[Vector2<f64>],
    f: (f64, f64),
    prior_rp_rad: (f64, f64),
    sigma_px: f64,
    sigma_rad: f64,
    params: &LmParams,
) -> (Pose, f64) {
    refine_pose_with_tilt_prior_weighted(
        pose,
        object,
        image,
        &[],
        f,
        prior_rp_rad,
        (sigma_px, sigma_rad),
        params,
    )
}

/// [`refine_pose_with_tilt_prior`] with each point's squared image residual weighted (`weights`, one
/// per point; empty for all 1): a marker near the image border counts less, so the pose moves
/// smoothly as it leaves the view. `sigmas` = (σ_px, σ_rad).
#[allow(clippy::too_many_arguments)]
pub fn refine_pose_with_tilt_prior_weighted(
    pose: &Pose,
    object: &[Point3<f64>],
    image: &[Vector2<f64>],
    weights: &[f64],
    f: (f64, f64),
    prior_rp_rad: (f64, f64),
    (sigma_px, sigma_rad): (f64, f64),
    params: &LmParams,
) -> (Pose, f64) {
    let w = sigma_px / sigma_rad;
    let eval = |p: &Pose, _: bool| {
        let mut acc = pose_reprojection_terms(p, object, image, weights, f)?;
        // Roll and pitch depend only on the marker's z axis seen from the camera, r3 = R e_z
        // (the third row of Rᵀ = Rz Ry Rx): roll = atan2(r3.y, r3.z), pitch = −asin(r3.x). With
        // R ← exp([ω]×) R, dr3/dω = −[r3]×.
        let r3 = p.camera_from_marker.matrix().column(2).into_owned();
        let yz2 = r3.y * r3.y + r3.z * r3.z;
        if !(yz2 > 1e-12) {
            return None;
        }
        let cx = (1.0 - r3.x * r3.x).max(1e-12).sqrt();
        let (roll, pitch) = (r3.y.atan2(r3.z), -r3.x.clamp(-1.0, 1.0).asin());
        let r0 = Vector2::new(
            w * super::angle_diff(roll, prior_rp_rad.0),
            w * super::angle_diff(pitch, prior_rp_rad.1),
        );
        let d_roll = Vector3::new(0.0, r3.z, -r3.y) / yz2;
        let d_pitch = Vector3::new(-1.0 / cx, 0.0, 0.0);
        let dr3 = -skew(&r3);
        let mut j = SMatrix::<f64, 2, 6>::zeros();
        j.fixed_view_mut::<1, 3>(0, 0).copy_from(&(w * d_roll.transpose() * dr3));
        j.fixed_view_mut::<1, 3>(1, 0).copy_from(&(w * d_pitch.transpose() * dr3));
        acc.0 += r0.norm_squared();
        add_normal_equations(&j, &r0, &mut acc.1, &mut acc.2);
        Some(acc)
    };
    let apply = |p: &Pose, s: &SVector<f64, 6>| {
        let w = Vector3::new(s[0], s[1], s[2]);
        Pose {
            camera_from_marker: Rotation3::new(w) * p.camera_from_marker,
            t_m: p.t_m + Vector3::new(s[3], s[4], s[5]),
        }
    };
    lm_loop(*pose, params, eval, apply)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solve_matches_nalgebra_and_refuses_indefinite_matrices() {
        // Deterministic SPD matrices A = MᵀM + εI from a simple generator.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..200 {
            let m = SMatrix::<f64, 6, 6>::from_fn(|_, _| next());
            let a = m.transpose() * m + SMatrix::<f64, 6, 6>::identity() * 1e-3;
            let b = SVector::<f64, 6>::from_fn(|_, _| next());
            let ours = cholesky_solve(a, b).expect("SPD");
            let theirs = a.cholesky().expect("SPD").solve(&b);
            assert!((ours - theirs).norm() <= 1e-9 * (1.0 + theirs.norm()), "{ours} vs {theirs}");
            assert!((a * ours - b).norm() < 1e-9, "residual");
        }
        let indefinite = SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 1.0);
        assert!(cholesky_solve(indefinite, SVector::<f64, 2>::new(1.0, 1.0)).is_none());
        let nan = SMatrix::<f64, 2, 2>::new(f64::NAN, 0.0, 0.0, 1.0);
        assert!(cholesky_solve(nan, SVector::<f64, 2>::new(1.0, 1.0)).is_none());
    }

    #[test]
    fn normal_equations_are_jt_j_and_jt_r() {
        let j = SMatrix::<f64, 2, 4>::new(1.0, -2.0, 0.5, 3.0, 0.25, 4.0, -1.0, 2.0);
        let r = Vector2::new(0.3, -0.7);
        let (mut jtj, mut jtr) = (SMatrix::<f64, 4, 4>::identity(), SVector::<f64, 4>::zeros());
        add_normal_equations(&j, &r, &mut jtj, &mut jtr);
        assert!((jtj - (SMatrix::<f64, 4, 4>::identity() + j.transpose() * j)).norm() < 1e-15);
        assert!((jtr - j.transpose() * r).norm() < 1e-15);
    }
}
