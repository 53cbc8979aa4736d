//! Marker identification helpers: the marker's geometry (size, orientation, symmetry) and the
//! clockwise-on-screen ordering of blobs that matches the marker points.
//!
//! With the dataset's convention (marker z into the floor, camera looking along +z), the image of
//! the marker keeps the handedness of `marker_points` as seen on screen (x right, y down), so
//! sorting both by ascending `atan2` about their centres gives the same cyclic order; only the
//! starting point (a cyclic shift) remains. An asymmetric marker fixes the shift by reprojection
//! error; a square does not (the 90° ambiguity), which the localizer resolves from the previous
//! pose or an external yaw and reports otherwise.

use nalgebra::{Point2, Point3};

/// Shoelace area of the polygon through the points' x, y in the given order (positive for
/// ascending `atan2` order with y down on screen).
pub fn signed_area(pts: &[Point3<f64>]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        / 2.0
}

/// The largest distance between two marker points, metres.
pub fn marker_size(pts: &[Point3<f64>]) -> f64 {
    let mut m = 0.0f64;
    for (i, a) in pts.iter().enumerate() {
        for b in &pts[i + 1..] {
            m = m.max((a - b).norm());
        }
    }
    m
}

/// Whether turning the marker by 90° about its centre maps its point set onto itself (then the
/// four cyclic labelings are indistinguishable from the image).
pub fn is_quarter_turn_symmetric(pts: &[Point3<f64>]) -> bool {
    if pts.is_empty() {
        return false;
    }
    let c = pts.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / pts.len() as f64;
    let tol = 1e-9 * marker_size(pts).max(1e-12);
    pts.iter().all(|p| {
        let d = p.coords - c;
        let turned = nalgebra::Vector3::new(-d.y, d.x, d.z);
        pts.iter().any(|q| (q.coords - c - turned).norm() <= tol)
    })
}

/// Indices of the 2-D points sorted by ascending `atan2(y − ȳ, x − x̄)` about their mean (the
/// original's sort).
pub fn angle_order(pts: &[Point2<f64>; 4]) -> [usize; 4] {
    let cx = pts.iter().map(|p| p.x).sum::<f64>() / 4.0;
    let cy = pts.iter().map(|p| p.y).sum::<f64>() / 4.0;
    let mut idx = [0usize, 1, 2, 3];
    idx.sort_unstable_by(|&a, &b| {
        let ta = (pts[a].y - cy).atan2(pts[a].x - cx);
        let tb = (pts[b].y - cy).atan2(pts[b].x - cx);
        ta.total_cmp(&tb)
    });
    idx
}

/// The marker points' indices in ascending-angle order (same rule as [`angle_order`]).
pub fn marker_angle_order(marker: &[Point3<f64>; 4]) -> [usize; 4] {
    angle_order(&marker.map(|p| Point2::new(p.x, p.y)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_is_symmetric_and_dfrobot_is_not() {
        let sq = [[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]]
            .map(|p| Point3::new(p[0], p[1], 0.0));
        assert!(is_quarter_turn_symmetric(&sq));
        let df = [[-0.075, 0.075], [0.025, 0.075], [0.075, -0.075], [-0.075, -0.075]]
            .map(|p| Point3::new(p[0], p[1], 0.0));
        assert!(!is_quarter_turn_symmetric(&df));
        assert!(signed_area(&sq) > 0.0);
    }

    #[test]
    fn angle_order_is_ascending_atan2() {
        let p =
            [Point2::new(1.0, 1.0), Point2::new(-1.0, -1.0), Point2::new(1.0, -1.0), Point2::new(-1.0, 1.0)];
        // atan2: (-1,-1) -135°, (1,-1) -45°, (1,1) 45°, (-1,1) 135°.
        assert_eq!(angle_order(&p), [1, 2, 0, 3]);
    }
}
