//! Separation over a timed plan: the rules (minimum distance, the downwash cylinder) and the check
//! of trajectories flown on one clock.

use nalgebra::Point3;

use super::{ClosestApproach, FleetOptions};
use crate::PlanError;
use fls_core::Trajectory;

/// The rules [`check_separation`] checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeparationRules {
    /// Closest two FLSs may come, centre to centre, m.
    pub min_separation_m: f64,
    /// Radius of the downwash cylinder below each FLS, m (0: not checked).
    pub downwash_radius_m: f64,
    /// Its depth, m.
    pub downwash_depth_m: f64,
}

impl From<&FleetOptions> for SeparationRules {
    fn from(o: &FleetOptions) -> Self {
        SeparationRules {
            min_separation_m: o.min_separation_m,
            downwash_radius_m: o.downwash_radius_m,
            downwash_depth_m: o.downwash_depth_m,
        }
    }
}

/// Positions of a trajectory on its clock: tick 0 the start, tick i ≥ 1 setpoint i.
pub(super) fn timeline(t: &Trajectory) -> Vec<Point3<f64>> {
    std::iter::once(t.start_position)
        .chain(t.fragments.iter().flat_map(|f| f.positions.iter().copied()))
        .collect()
}

/// Whether `a` and `b` keep `rules` (with `margin` added), and if not, why.
pub(super) fn conflict(
    a: &Point3<f64>,
    b: &Point3<f64>,
    rules: &SeparationRules,
    margin: f64,
) -> Option<(f64, &'static str)> {
    let d = (a - b).norm();
    if d < rules.min_separation_m + margin {
        return Some((d, "closer than the minimum separation"));
    }
    if rules.downwash_radius_m > 0.0 {
        let horizontal = ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt();
        let dz = (a.z - b.z).abs();
        if horizontal < rules.downwash_radius_m + margin && dz < rules.downwash_depth_m {
            return Some((horizontal, "in the downwash of the one above"));
        }
    }
    None
}

/// Checks trajectories flown on one clock (tick i of each at i·τ; each holds its last setpoint
/// after its end): every pair at least `min_separation_m` apart, and none inside the downwash
/// cylinder below another. Returns the closest approach, or the first violation naming both FLSs
/// (1-based), the time and the distance.
pub fn check_separation(
    trajectories: &[Trajectory],
    rules: &SeparationRules,
) -> Result<ClosestApproach, PlanError> {
    let tls: Vec<Vec<Point3<f64>>> = trajectories.iter().map(timeline).collect();
    let tau = trajectories.first().map_or(1.0, Trajectory::tau_s);
    let horizon = tls.iter().map(Vec::len).max().unwrap_or(0);
    let mut closest = ClosestApproach { distance_m: f64::INFINITY, t_s: 0.0, drones: (0, 0) };
    for t in 0..horizon {
        for i in 0..tls.len() {
            for j in i + 1..tls.len() {
                let (a, b) = (tls[i][t.min(tls[i].len() - 1)], tls[j][t.min(tls[j].len() - 1)]);
                let d = (a - b).norm();
                if d < closest.distance_m {
                    closest = ClosestApproach { distance_m: d, t_s: t as f64 * tau, drones: (i + 1, j + 1) };
                }
                if let Some((distance_m, what)) = conflict(&a, &b, rules, 0.0) {
                    let (below, above) = if a.z <= b.z { (i + 1, j + 1) } else { (j + 1, i + 1) };
                    let (a, b) =
                        if what.starts_with("in the downwash") { (below, above) } else { (i + 1, j + 1) };
                    return Err(PlanError::Separation {
                        a,
                        b,
                        t_s: t as f64 * tau,
                        distance_m,
                        what: what.into(),
                    });
                }
            }
        }
    }
    Ok(closest)
}
