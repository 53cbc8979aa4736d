//! The attitude-aided solver: roll and pitch come from the flight controller's IMU (in the
//! simulator from its estimator), the image gives yaw and position.
//!
//! Rotating each undistorted ray by the known tilt expresses it in the *levelled* camera frame,
//! whose z axis is the marker's z. There the marker plane is parallel to the image plane, so the
//! levelled image of the marker is a 2-D similarity of the marker points: `q = s Rot(−ψ) P + γ`
//! with `s = 1/height`. That is linear least squares in `(s cos ψ, s sin ψ, γ)` with a unique
//! solution — no flip ambiguity — which LM then refines on the true reprojection error.
//! Derivation: `docs/notes/vision.md`.

use super::lm::{refine_yaw_position, LmParams, YawPosition};
use super::Pose;
use nalgebra::{Point3, Rotation3, Vector2, Vector3};

/// `Ry(pitch) · Rx(roll)`: the camera's tilt, mapping camera-frame vectors into the levelled frame.
pub fn tilt_rotation(roll_rad: f64, pitch_rad: f64) -> Rotation3<f64> {
    Rotation3::from_euler_angles(roll_rad, pitch_rad, 0.0)
}

/// Closed-form yaw and position from the levelled rays (no refinement). `None` when a ray points
/// away from the floor or the points are degenerate.
pub fn solve_linear(
    object: &[Point3<f64>],
    image: &[Vector2<f64>],
    roll_rad: f64,
    pitch_rad: f64,
) -> Option<YawPosition> {
    let n = object.len().min(image.len());
    if n < 2 {
        return None;
    }
    let tilt = tilt_rotation(roll_rad, pitch_rad);
    let mut q = [Vector2::zeros(); 64];
    if n > q.len() {
        return None;
    }
    for i in 0..n {
        let r = tilt * Vector3::new(image[i].x, image[i].y, 1.0);
        if !(r.z > 1e-9) {
            return None;
        }
        q[i] = Vector2::new(r.x / r.z, r.y / r.z);
    }
    let pbar = object[..n].iter().map(|p| p.coords.xy()).sum::<Vector2<f64>>() / n as f64;
    let qbar = q[..n].iter().sum::<Vector2<f64>>() / n as f64;
    let (mut num_a, mut num_b, mut den) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let p = object[i].coords.xy() - pbar;
        let qq = q[i] - qbar;
        num_a += qq.x * p.x + qq.y * p.y;
        num_b += qq.x * p.y - qq.y * p.x;
        den += p.norm_squared();
    }
    if !(den > 0.0) {
        return None;
    }
    let (alpha, beta) = (num_a / den, num_b / den);
    let s = alpha.hypot(beta);
    if !(s > 0.0) || !s.is_finite() {
        return None;
    }
    let height = 1.0 / s;
    let yaw = beta.atan2(alpha);
    // γ = q̄ − [[α, β], [−β, α]] P̄, and c_xy = −h Rot(ψ) γ.
    let gamma = qbar - Vector2::new(alpha * pbar.x + beta * pbar.y, -beta * pbar.x + alpha * pbar.y);
    let (sn, cs) = yaw.sin_cos();
    let cxy = -height * Vector2::new(cs * gamma.x - sn * gamma.y, sn * gamma.x + cs * gamma.y);
    Some(YawPosition { yaw_rad: yaw, position_m: Vector3::new(cxy.x, cxy.y, -height) })
}

/// Yaw and position given roll and pitch: the linear solution refined by LM. Returns the pose and
/// its SSE (pixel-like units², see [`super::lm`]).
pub fn solve(
    object: &[Point3<f64>],
    image: &[Vector2<f64>],
    roll_rad: f64,
    pitch_rad: f64,
    f: (f64, f64),
    params: &LmParams,
) -> Option<(Pose, f64)> {
    let start = solve_linear(object, image, roll_rad, pitch_rad)?;
    let tilt = tilt_rotation(roll_rad, pitch_rad);
    let (s, sse) = refine_yaw_position(start, &tilt, object, image, f, params);
    let pose = s.to_pose(&tilt);
    (pose.is_finite() && sse.is_finite()).then_some((pose, sse))
}
