//! Pinhole camera with OpenCV's 5-coefficient distortion model (k1, k2, p1, p2, k3), and the
//! reference camera-config JSON (DESIGN §3).
//!
//! The model is the one documented for OpenCV's `calibrateCamera` (Brown–Conrady, radial to r⁶
//! plus tangential), so configs calibrated with OpenCV mean the same thing here:
//!
//! ```text
//! x' = x (1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²)
//! y' = y (1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2y²) + 2 p2 x y
//! u  = fx x' + skew y' + cx,   v = fy y' + cy
//! ```

use crate::error::{Result, VisionError};
use nalgebra::{Matrix2, Point2, Point3, Vector2};
use serde_json::Value;
use std::path::Path;

/// How [`CameraModel::undistort`] inverts the distortion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Undistort {
    /// OpenCV's fixed-point iteration with a fixed count (`cv::undistortPoints` uses 5 by default);
    /// leaves up to ~0.07 px near the corners with the reference lens. Used by `--method reference`.
    FixedPoint(u32),
    /// Iterate to convergence: fixed-point start, then Newton steps until the distorted point
    /// matches to ~1e-15 (normalized units). The default.
    Converge,
}

/// Intrinsics and distortion of one camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    /// Focal length in x, pixels.
    pub fx: f64,
    /// Focal length in y, pixels.
    pub fy: f64,
    /// Skew term `camera_matrix[0][1]`, pixels (0 for nearly every camera).
    pub skew: f64,
    /// Principal point x, pixels (pixel (i, j) has its centre at u = i).
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Distortion `[k1, k2, p1, p2, k3]` in OpenCV's order.
    pub dist: [f64; 5],
}

impl CameraModel {
    /// A camera without distortion.
    pub fn pinhole(fx: f64, fy: f64, cx: f64, cy: f64) -> Self {
        CameraModel { fx, fy, skew: 0.0, cx, cy, dist: [0.0; 5] }
    }

    /// Applies the distortion to a normalized (z = 1) image point.
    pub fn distort_normalized(&self, p: Vector2<f64>) -> Vector2<f64> {
        let [k1, k2, p1, p2, k3] = self.dist;
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        Vector2::new(
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        )
    }

    /// The Jacobian of [`Self::distort_normalized`] at `p`.
    fn distort_jacobian(&self, p: Vector2<f64>) -> Matrix2<f64> {
        let [k1, k2, p1, p2, k3] = self.dist;
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        // d(radial)/d(r2)
        let dradial = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);
        let dxx = radial + x * dradial * 2.0 * x + 2.0 * p1 * y + p2 * 6.0 * x;
        let dxy = x * dradial * 2.0 * y + 2.0 * p1 * x + p2 * 2.0 * y;
        let dyx = y * dradial * 2.0 * x + p1 * 2.0 * x + 2.0 * p2 * y;
        let dyy = radial + y * dradial * 2.0 * y + p1 * 6.0 * y + 2.0 * p2 * x;
        Matrix2::new(dxx, dxy, dyx, dyy)
    }

    /// Normalized (distorted) coordinates to pixels.
    pub fn normalized_to_pixel(&self, d: Vector2<f64>) -> Point2<f64> {
        Point2::new(self.fx * d.x + self.skew * d.y + self.cx, self.fy * d.y + self.cy)
    }

    /// Pixels to normalized (still distorted) coordinates.
    pub fn pixel_to_normalized(&self, px: Point2<f64>) -> Vector2<f64> {
        let y = (px.y - self.cy) / self.fy;
        let x = (px.x - self.cx - self.skew * y) / self.fx;
        Vector2::new(x, y)
    }

    /// Whether the radial distortion still grows with the radius out to normalized radius² `r2`:
    /// beyond its first turning point the polynomial folds back and would put points far outside
    /// the lens's field of view inside the image (with the innomaker lens, a floor point 55° off
    /// the axis lands 250 px from the centre). The derivative `1 + 3k1 u + 5k2 u² + 7k3 u³` (u = r²)
    /// is sampled at 8 points of `[0, r2]`: a real lens has at most one turning point, far apart
    /// from any other.
    fn radially_monotonic_to(&self, r2: f64) -> bool {
        let [k1, k2, _, _, k3] = self.dist;
        if k1 >= 0.0 && k2 >= 0.0 && k3 >= 0.0 {
            return true;
        }
        (1..=8).all(|i| {
            let u = r2 * f64::from(i) / 8.0;
            1.0 + u * (3.0 * k1 + u * (5.0 * k2 + u * 7.0 * k3)) > 0.0
        })
    }

    /// Projects a point in the camera frame (x right, y down, z forward) to pixels. `None` when
    /// the point is not in front of the camera, or beyond the lens model's field of view (where
    /// its radial distortion folds back).
    pub fn project(&self, p_cam: &Point3<f64>) -> Option<Point2<f64>> {
        if !(p_cam.z > 0.0) {
            return None;
        }
        let n = Vector2::new(p_cam.x / p_cam.z, p_cam.y / p_cam.z);
        if !self.radially_monotonic_to(n.norm_squared()) {
            return None;
        }
        Some(self.normalized_to_pixel(self.distort_normalized(n)))
    }

    /// Pixel to undistorted normalized coordinates (the ray through the pixel has direction
    /// `(x, y, 1)` in the camera frame).
    pub fn undistort(&self, px: Point2<f64>, method: Undistort) -> Vector2<f64> {
        let d = self.pixel_to_normalized(px);
        if self.dist == [0.0; 5] {
            return d;
        }
        let [k1, k2, p1, p2, k3] = self.dist;
        // Fixed-point iteration x ← (x_d − tangential(x)) / radial(x), as documented for OpenCV's
        // undistortPoints; it stops early (keeping the input) when the radial factor turns negative.
        let fixed_point = |n: u32| {
            let mut p = d;
            for _ in 0..n {
                let r2 = p.x * p.x + p.y * p.y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                if radial <= 0.0 {
                    return d;
                }
                let dx = 2.0 * p1 * p.x * p.y + p2 * (r2 + 2.0 * p.x * p.x);
                let dy = p1 * (r2 + 2.0 * p.y * p.y) + 2.0 * p2 * p.x * p.y;
                p = Vector2::new((d.x - dx) / radial, (d.y - dy) / radial);
            }
            p
        };
        match method {
            Undistort::FixedPoint(n) => fixed_point(n),
            Undistort::Converge => {
                let mut p = fixed_point(5);
                // Newton on distort(p) = d; converges quadratically from the fixed-point start.
                for _ in 0..20 {
                    let residual = self.distort_normalized(p) - d;
                    if !(residual.norm() > 1e-16) {
                        break;
                    }
                    let Some(inv) = self.distort_jacobian(p).try_inverse() else { break };
                    let step = inv * residual;
                    p -= step;
                    if !(step.norm() > 1e-17) {
                        break;
                    }
                }
                p
            }
        }
    }
}

/// A camera config as in the reference JSON files (DESIGN §3): intrinsics, distortion and the
/// marker's LED positions.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraConfig {
    /// The camera model.
    pub camera: CameraModel,
    /// The marker's LED positions in the marker frame, metres (z = 0 on the floor).
    pub marker_points_m: Vec<Point3<f64>>,
    /// A marker field (the config's optional `marker_map`, an embedded fls-marker-map object):
    /// the localizer then localizes over its markers ([`crate::Localizer::new`]) and
    /// `marker_points` may be left out. `None`: the one marker of `marker_points`.
    pub map: Option<crate::field::MarkerMap>,
}

fn field_err(path: &str, field: impl Into<String>, reason: impl Into<String>) -> VisionError {
    VisionError::CameraConfig { path: path.to_string(), field: field.into(), reason: reason.into() }
}

fn number(v: &Value, path: &str, field: &str) -> Result<f64> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(field_err(path, field, format!("expected a finite number, got {v}"))),
    }
}

fn array<'a>(v: &'a Value, path: &str, field: &str, len: Option<usize>) -> Result<&'a Vec<Value>> {
    let a = v.as_array().ok_or_else(|| field_err(path, field, format!("expected an array, got {v}")))?;
    if let Some(n) = len {
        if a.len() != n {
            return Err(field_err(path, field, format!("expected {n} elements, got {}", a.len())));
        }
    }
    Ok(a)
}

impl CameraConfig {
    /// Reads a config file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = fls_core::files::read_input_string(path).map_err(|e| match e {
            fls_core::CoreError::Io { path, source } => VisionError::Io { path, source },
            other => field_err(&path.display().to_string(), "<file>", other.to_string()),
        })?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// Parses a config; `origin` names the source in error messages.
    pub fn from_json_str(text: &str, origin: &str) -> Result<Self> {
        let v: Value = serde_json::from_str(text)
            .map_err(|e| field_err(origin, "<document>", format!("not JSON: {e}")))?;
        let get = |name: &str| v.get(name).ok_or_else(|| field_err(origin, name, "missing"));
        let km = array(get("camera_matrix")?, origin, "camera_matrix", Some(3))?;
        let mut k = [[0.0; 3]; 3];
        for (i, row) in km.iter().enumerate() {
            let row = array(row, origin, &format!("camera_matrix[{i}]"), Some(3))?;
            for (j, x) in row.iter().enumerate() {
                k[i][j] = number(x, origin, &format!("camera_matrix[{i}][{j}]"))?;
            }
        }
        for (i, j, want) in [(1, 0, 0.0), (2, 0, 0.0), (2, 1, 0.0), (2, 2, 1.0)] {
            if k[i][j] != want {
                return Err(field_err(
                    origin,
                    format!("camera_matrix[{i}][{j}]"),
                    format!("must be {want} for a pinhole camera matrix, got {}", k[i][j]),
                ));
            }
        }
        for (i, j) in [(0, 0), (1, 1)] {
            if !(k[i][j] > 0.0) {
                return Err(field_err(
                    origin,
                    format!("camera_matrix[{i}][{j}]"),
                    format!("focal length must be > 0, got {}", k[i][j]),
                ));
            }
        }
        let dc = array(get("dist_coeffs")?, origin, "dist_coeffs", None)?;
        // OpenCV accepts 4, 5, 8, 12 or 14 coefficients; this model has 5 (k1 k2 p1 p2 k3) and
        // takes 4 as k3 = 0. Longer vectors are refused rather than silently truncated.
        if dc.len() != 4 && dc.len() != 5 {
            return Err(field_err(
                origin,
                "dist_coeffs",
                format!("expected 5 numbers k1,k2,p1,p2,k3 (or 4), got {}", dc.len()),
            ));
        }
        let mut dist = [0.0; 5];
        for (i, x) in dc.iter().enumerate() {
            dist[i] = number(x, origin, &format!("dist_coeffs[{i}]"))?;
        }
        let map = match v.get("marker_map") {
            Some(m) => Some(crate::field::MarkerMap::from_value(m, &format!("{origin} (marker_map)"))?),
            None => None,
        };
        let mut pts = Vec::with_capacity(4);
        match (v.get("marker_points"), &map) {
            (None, Some(map)) => pts.extend(map.points().take(4).copied()),
            (mp, _) => {
                let mp = array(
                    mp.ok_or_else(|| field_err(origin, "marker_points", "missing"))?,
                    origin,
                    "marker_points",
                    None,
                )?;
                if mp.len() != 4 {
                    return Err(field_err(
                        origin,
                        "marker_points",
                        format!("expected 4 points, got {}", mp.len()),
                    ));
                }
                for (i, p) in mp.iter().enumerate() {
                    let p = array(p, origin, &format!("marker_points[{i}]"), Some(3))?;
                    let mut c = [0.0; 3];
                    for (j, x) in p.iter().enumerate() {
                        c[j] = number(x, origin, &format!("marker_points[{i}][{j}]"))?;
                    }
                    if c[2] != 0.0 {
                        return Err(field_err(
                            origin,
                            format!("marker_points[{i}][2]"),
                            format!("the marker must be planar with z = 0, got {}", c[2]),
                        ));
                    }
                    pts.push(Point3::new(c[0], c[1], c[2]));
                }
            }
        }
        let cfg = CameraConfig {
            camera: CameraModel { fx: k[0][0], fy: k[1][1], skew: k[0][1], cx: k[0][2], cy: k[1][2], dist },
            marker_points_m: pts,
            map,
        };
        // Degenerate markers (collinear or coincident points) have no pose.
        let area = crate::identify::signed_area(&cfg.marker_points_m);
        let size = crate::identify::marker_size(&cfg.marker_points_m);
        if !(size > 0.0) || !(area.abs() > 1e-3 * size * size) {
            return Err(field_err(origin, "marker_points", "points are coincident or collinear"));
        }
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn innomaker() -> CameraModel {
        CameraModel {
            fx: 670.11356945,
            fy: 669.75752644,
            skew: 0.0,
            cx: 305.8467491,
            cy: 236.02306028,
            dist: [-0.464781215, 0.318018954, -0.00000758043836, -0.000240260303, -0.138414356],
        }
    }

    #[test]
    fn undistort_converges_to_machine_precision_over_the_image() {
        let cam = innomaker();
        for u in (0..=640).step_by(40) {
            for v in (0..=480).step_by(40) {
                let px = Point2::new(u as f64, v as f64);
                let n = cam.undistort(px, Undistort::Converge);
                let back = cam.normalized_to_pixel(cam.distort_normalized(n));
                assert!((back - px).norm() < 1e-9, "{px} -> {back}");
            }
        }
    }

    #[test]
    fn five_fixed_point_iterations_leave_a_small_error_at_the_corner() {
        // The reference README says up to ~0.07 px near the corners with this lens.
        let cam = innomaker();
        let px = Point2::new(0.0, 0.0);
        let n = cam.undistort(px, Undistort::FixedPoint(5));
        let back = cam.normalized_to_pixel(cam.distort_normalized(n));
        let err = (back - px).norm();
        assert!(err > 1e-4 && err < 0.5, "{err}");
    }

    #[test]
    fn a_point_beyond_the_lens_fold_is_not_projected_into_the_image() {
        let cam = innomaker();
        // 20° off the axis: in the image; 55°: the polynomial has folded back (it would land
        // ≈ 250 px from the centre), so no pixel.
        let near = cam.project(&Point3::new(20f64.to_radians().tan(), 0.0, 1.0)).unwrap();
        assert!(near.x > 400.0 && near.x < 640.0, "{near}");
        assert_eq!(cam.project(&Point3::new(55f64.to_radians().tan(), 0.0, 1.0)), None);
        let pinhole = CameraModel::pinhole(500.0, 500.0, 320.0, 240.0);
        assert!(pinhole.project(&Point3::new(3.0, 0.0, 1.0)).is_some());
    }

    #[test]
    fn a_config_may_carry_a_marker_map_and_then_localizes_over_it() {
        let map = include_str!("../../../docs/examples/marker-map-3x1.json");
        let text = format!(
            r#"{{"camera_matrix": [[670, 0, 306], [0, 670, 236], [0, 0, 1]], "dist_coeffs": [0, 0, 0, 0, 0],
                "marker_map": {map}}}"#
        );
        let cfg = CameraConfig::from_json_str(&text, "cam.json").unwrap();
        assert_eq!(cfg.map.as_ref().map(|m| m.markers().len()), Some(10));
        assert_eq!(cfg.marker_points_m.len(), 4);
        let loc = crate::Localizer::new(&cfg, crate::LocalizerParams::default()).unwrap();
        assert_eq!(loc.map().map(|m| m.markers().len()), Some(10));
        // A bad map inside a config names both.
        let bad = text.replace("\"version\": 1", "\"version\": 7");
        let e = CameraConfig::from_json_str(&bad, "cam.json").unwrap_err().to_string();
        assert!(e.contains("cam.json (marker_map)") && e.contains("version"), "{e}");
        // Without a map, marker_points stays required.
        let none = r#"{"camera_matrix": [[1,0,0],[0,1,0],[0,0,1]], "dist_coeffs": [0,0,0,0,0]}"#;
        let e = CameraConfig::from_json_str(none, "c.json").unwrap_err().to_string();
        assert!(e.contains("marker_points") && e.contains("missing"), "{e}");
    }

    #[test]
    fn malformed_config_names_the_field() {
        let bad = r#"{"camera_matrix": [[1,0,0],[0,"x",0],[0,0,1]], "dist_coeffs": [0,0,0,0,0],
            "marker_points": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]]}"#;
        let e = CameraConfig::from_json_str(bad, "t.json").unwrap_err().to_string();
        assert!(e.contains("camera_matrix[1][1]"), "{e}");
        let bad = r#"{"camera_matrix": [[1,0,0],[0,1,0],[0,0,1]], "dist_coeffs": [0,0,0,0,0],
            "marker_points": [[0,0,0],[1,0,0],[1,1,0]]}"#;
        let e = CameraConfig::from_json_str(bad, "t.json").unwrap_err().to_string();
        assert!(e.contains("marker_points") && e.contains("got 3"), "{e}");
        let e = CameraConfig::from_json_str("{}", "t.json").unwrap_err().to_string();
        assert!(e.contains("camera_matrix") && e.contains("missing"), "{e}");
    }
}
