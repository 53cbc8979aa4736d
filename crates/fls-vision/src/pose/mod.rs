//! Camera pose from 2D–3D correspondences of a planar marker: AP3P (Ke & Roumeliotis 2017), IPPE
//! (Collins & Bartoli 2014), Levenberg–Marquardt refinement, and the attitude-aided solver that
//! takes roll and pitch from the flight controller and solves only yaw and position.
//!
//! All solvers take *undistorted normalized* image points (`(x, y)` such that the ray is
//! `(x, y, 1)` in the camera frame, see [`crate::camera::CameraModel::undistort`]) and return
//! [`Pose`]s in OpenCV's convention: `X_cam = R · X_marker + t`. Derivations:
//! `docs/notes/vision.md`.

pub mod ap3p;
pub mod attitude;
pub mod ippe;
pub mod lm;

use nalgebra::{Point3, Rotation3, Vector2, Vector3};

/// `a − b` wrapped to (−π, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// A marker pose in the camera frame (solvePnP's `R`, `tvec`), from which the camera's pose in the
/// marker frame follows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation marker → camera.
    pub camera_from_marker: Rotation3<f64>,
    /// The marker origin in the camera frame, metres (solvePnP's `tvec`).
    pub t_m: Vector3<f64>,
}

impl Pose {
    /// The camera centre in the marker frame, metres: `−Rᵀ t`.
    pub fn camera_position_m(&self) -> Point3<f64> {
        Point3::from(-(self.camera_from_marker.inverse() * self.t_m))
    }

    /// Camera roll, pitch, yaw in radians with `marker_from_camera = Rz(yaw) Ry(pitch) Rx(roll)`
    /// (the dataset's convention, `ground_truth.json` → `conventions`).
    pub fn camera_rpy_rad(&self) -> (f64, f64, f64) {
        self.camera_from_marker.inverse().euler_angles()
    }

    /// The pose of a camera at `position_m` (marker frame) with the given roll, pitch, yaw.
    pub fn from_camera(position_m: Point3<f64>, roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> Self {
        let marker_from_camera = Rotation3::from_euler_angles(roll_rad, pitch_rad, yaw_rad);
        let r = marker_from_camera.inverse();
        Pose { camera_from_marker: r, t_m: -(r * position_m.coords) }
    }

    /// A marker point in the camera frame.
    pub fn to_camera(&self, p_marker: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.camera_from_marker * p_marker.coords + self.t_m)
    }

    /// Projects a marker point to undistorted normalized coordinates (`None` behind the camera).
    pub fn project_normalized(&self, p_marker: &Point3<f64>) -> Option<Vector2<f64>> {
        let p = self.to_camera(p_marker);
        if !(p.z > 0.0) {
            return None;
        }
        Some(Vector2::new(p.x / p.z, p.y / p.z))
    }

    /// Whether every number in the pose is finite.
    pub fn is_finite(&self) -> bool {
        self.t_m.iter().all(|v| v.is_finite())
            && self.camera_from_marker.matrix().iter().all(|v| v.is_finite())
    }

    /// The same physical pose with the marker frame turned by `k · 90°` about its z axis (what a
    /// symmetric square marker cannot tell apart).
    pub fn turned_marker(&self, k: i32) -> Pose {
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), f64::from(k) * std::f64::consts::FRAC_PI_2);
        Pose { camera_from_marker: self.camera_from_marker * rz, t_m: self.t_m }
    }
}

/// Sum of squared residuals in pixel-like units: normalized residuals scaled by `(fx, fy)`.
/// Points behind the camera count as a huge error.
pub fn reprojection_sse(pose: &Pose, object: &[Point3<f64>], image: &[Vector2<f64>], f: (f64, f64)) -> f64 {
    object
        .iter()
        .zip(image)
        .map(|(p, q)| match pose.project_normalized(p) {
            Some(x) => ((x.x - q.x) * f.0).powi(2) + ((x.y - q.y) * f.1).powi(2),
            None => 1e12,
        })
        .sum()
}

/// Solves the 3×3 least-squares problem for `t` given `R`: each point gives
/// `[1 0 −x; 0 1 −y] (R P + t) = 0`, linear in `t`.
pub(crate) fn translation_for_rotation(
    r: &Rotation3<f64>,
    object: &[Point3<f64>],
    image: &[Vector2<f64>],
) -> Option<Vector3<f64>> {
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    for (p, q) in object.iter().zip(image) {
        let rp = r * p.coords;
        for (row, b) in [
            (Vector3::new(1.0, 0.0, -q.x), -(rp.x - q.x * rp.z)),
            (Vector3::new(0.0, 1.0, -q.y), -(rp.y - q.y * rp.z)),
        ] {
            ata += row * row.transpose();
            atb += row * b;
        }
    }
    ata.try_inverse().map(|inv| inv * atb)
}

/// The rotation nearest a matrix whose columns are orthonormal up to rounding, by Gram–Schmidt on
/// the first two columns (the third is their cross product). Unlike an iterative polar
/// decomposition started at the identity, this is exact for rotations near 180°.
pub(crate) fn orthonormalize(m: &nalgebra::Matrix3<f64>) -> Rotation3<f64> {
    let c1 = m.column(0).normalize();
    let c2 = m.column(1) - c1 * c1.dot(&m.column(1));
    let c2 = c2.normalize();
    let c3 = c1.cross(&c2);
    Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[c1, c2, c3]))
}
