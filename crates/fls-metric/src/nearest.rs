//! Nearest-neighbour queries: to a set of points (a KD-tree, `kiddo`) and to a set of polylines.
//!
//! Both return *exact* nearest distances (not approximate): `kiddo`'s `nearest_one` is exact, and
//! the polyline query uses the vertex KD-tree only to bound the search (see
//! [`PolylineTarget::nearest_distance_m`] for the argument).

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::Point3;

/// A set of points to measure distances to.
#[derive(Debug, Clone)]
pub struct PointTarget {
    points: Vec<[f64; 3]>,
    tree: ImmutableKdTree<f64, 3>,
}

impl PointTarget {
    /// Builds the KD-tree. `None` when `points` is empty.
    pub fn new(points: &[Point3<f64>]) -> Option<Self> {
        if points.is_empty() {
            return None;
        }
        let points: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
        let tree = ImmutableKdTree::new_from_slice(&points);
        Some(Self { points, tree })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false: an empty target cannot be built.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Index of the nearest point to `q` and the distance to it, m.
    pub fn nearest(&self, q: &Point3<f64>) -> (usize, f64) {
        let found = self.tree.nearest_one::<SquaredEuclidean>(&[q.x, q.y, q.z]);
        let index = found.item as usize;
        // Recompute the distance from the stored point rather than trusting the tree's accumulated
        // squared distance, so every path through this crate computes |q − p| the same way.
        (index, distance_m(q, &self.points[index]))
    }

    /// Distance from `q` to the nearest point, m.
    pub fn nearest_distance_m(&self, q: &Point3<f64>) -> f64 {
        self.nearest(q).1
    }
}

/// A set of polylines (each a list of vertices joined by straight segments) to measure distances to.
#[derive(Debug, Clone)]
pub struct PolylineTarget {
    vertices: PointTarget,
    /// For each vertex, whether a segment joins it to the next vertex (false at a polyline's end).
    joined_to_next: Vec<bool>,
    /// Half the longest segment's length, m: the search radius margin.
    half_longest_segment_m: f64,
}

impl PolylineTarget {
    /// Builds the target from polylines; a polyline of one vertex is a point. `None` when there are
    /// no vertices at all.
    pub fn new(polylines: &[Vec<Point3<f64>>]) -> Option<Self> {
        let flat: Vec<Point3<f64>> = polylines.iter().flatten().copied().collect();
        let vertices = PointTarget::new(&flat)?;
        let mut joined_to_next = Vec::with_capacity(flat.len());
        let mut longest = 0.0_f64;
        for line in polylines {
            for (i, v) in line.iter().enumerate() {
                let joined = i + 1 < line.len();
                if joined {
                    longest = longest.max((line[i + 1] - v).norm());
                }
                joined_to_next.push(joined);
            }
        }
        Some(Self { vertices, joined_to_next, half_longest_segment_m: 0.5 * longest })
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.vertices.len()
    }

    /// Distance from `q` to the nearest point on any segment (or lone vertex), m.
    ///
    /// Why the bounded search is exact: let `d₀` be the distance to the nearest vertex and `q*` the
    /// nearest point on the polylines, on segment `[a, b]` of length `L`, at distance `d* ≤ d₀`.
    /// Since `|q* − a| + |q* − b| = L`, one endpoint is within `d* + L/2 ≤ d₀ + L_max/2` of the
    /// query. So every segment that can hold `q*` has an endpoint among the vertices within that
    /// radius, and checking the segments next to those vertices finds it.
    pub fn nearest_distance_m(&self, q: &Point3<f64>) -> f64 {
        let (_, d0) = self.vertices.nearest(q);
        if self.half_longest_segment_m == 0.0 {
            return d0;
        }
        let r = d0 + self.half_longest_segment_m;
        // A relative margin keeps rounding in the tree's squared distances from dropping a vertex
        // that lies exactly on the bound.
        let r2 = r * r * (1.0 + 1e-9) + 1e-18;
        let pts = &self.vertices.points;
        let mut best = d0;
        for found in self.vertices.tree.within_unsorted::<SquaredEuclidean>(&[q.x, q.y, q.z], r2) {
            let i = found.item as usize;
            if self.joined_to_next[i] {
                best = best.min(segment_distance_m(q, &pts[i], &pts[i + 1]));
            }
            if i > 0 && self.joined_to_next[i - 1] {
                best = best.min(segment_distance_m(q, &pts[i - 1], &pts[i]));
            }
        }
        best
    }
}

/// Euclidean distance between a point and a stored coordinate triple, m.
pub(crate) fn distance_m(q: &Point3<f64>, p: &[f64; 3]) -> f64 {
    let (dx, dy, dz) = (q.x - p[0], q.y - p[1], q.z - p[2]);
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// Distance from `q` to the segment `[a, b]` (a point when `a == b`), m.
pub fn segment_distance_m(q: &Point3<f64>, a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let aq = [q.x - a[0], q.y - a[1], q.z - a[2]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    let t = if len2 > 0.0 {
        ((aq[0] * ab[0] + aq[1] * ab[1] + aq[2] * ab[2]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let foot = Point3::new(a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]);
    (q - foot).norm()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn segment_distance_cases() {
        let a = [0.0, 0.0, 0.0];
        let b = [1.0, 0.0, 0.0];
        assert_abs_diff_eq!(segment_distance_m(&Point3::new(0.5, 0.3, 0.0), &a, &b), 0.3, epsilon = 1e-15);
        assert_abs_diff_eq!(segment_distance_m(&Point3::new(2.0, 0.0, 0.0), &a, &b), 1.0, epsilon = 1e-15);
        assert_abs_diff_eq!(segment_distance_m(&Point3::new(-3.0, 4.0, 0.0), &a, &b), 5.0, epsilon = 1e-15);
        assert_abs_diff_eq!(segment_distance_m(&Point3::new(0.0, 0.0, 2.0), &a, &a), 2.0, epsilon = 1e-15);
    }

    #[test]
    fn many_points_on_one_plane_are_found() {
        // Letter trajectories are flat (y = 0 everywhere); the tree must cope with a whole axis of
        // equal values.
        let pts: Vec<Point3<f64>> =
            (0..1000).map(|i| Point3::new((i % 10) as f64, 0.0, (i / 10) as f64)).collect();
        let t = PointTarget::new(&pts).unwrap();
        let (i, d) = t.nearest(&Point3::new(3.2, 0.5, 7.0));
        assert_eq!(pts[i], Point3::new(3.0, 0.0, 7.0));
        assert_abs_diff_eq!(d, (0.04f64 + 0.25).sqrt(), epsilon = 1e-12);
    }

    #[test]
    fn polyline_between_vertices() {
        let line = vec![
            vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0)],
            vec![Point3::new(5.0, 5.0, 5.0)],
        ];
        let t = PolylineTarget::new(&line).unwrap();
        assert_abs_diff_eq!(t.nearest_distance_m(&Point3::new(0.5, 0.1, 0.0)), 0.1, epsilon = 1e-15);
        // The two polylines are not joined: the midpoint between them is far from both.
        let mid = Point3::new(3.0, 2.5, 2.5);
        let (a, b): (f64, f64) =
            ((mid - Point3::new(1.0, 0.0, 0.0)).norm(), (mid - Point3::new(5.0, 5.0, 5.0)).norm());
        let want = a.min(b);
        assert_abs_diff_eq!(t.nearest_distance_m(&mid), want, epsilon = 1e-12);
    }

    #[test]
    fn empty_targets_are_refused() {
        assert!(PointTarget::new(&[]).is_none());
        assert!(PolylineTarget::new(&[vec![], vec![]]).is_none());
    }
}
