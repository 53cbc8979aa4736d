//! Where a letter's Δ_Traj comes from (docs/notes/accuracy.md, "Attribution").
//!
//! A letter is flown under a chain of ablations, each removing one more source of error, with one
//! seed:
//!
//! 1. **full** — the run as configured (its localization, disturbances, the flight controller);
//! 2. **perfect localization** — the estimate the flight controller fuses is the true position, with
//!    no noise, bias, dropouts or latency;
//! 3. **no disturbances** — also no gusts, turbulence or IMU noise;
//! 4. **ideal tracker** — the vehicle is exactly on each setpoint at its due time and moves straight
//!    between consecutive setpoints ([`ideal_tracker_rows`]).
//!
//! Each component is the error the step removes: localization = E₁ − E₂, disturbances = E₂ − E₃,
//! controller = E₃ − E₄, planner = E₄ (what even an ideal tracker leaves: setpoint spacing against
//! the point form, the centroid shift of uneven sampling). The four telescope to E₁ exactly. A step
//! that *lowers* the error by chance (a gust that happens to push the vehicle back onto the path)
//! would give a negative component; it is reported as 0 and its amount kept in
//! [`Attribution::clamped_mm`], so the components then add up to E₁ + `clamped_mm`.

use fls_core::flight_log::{FlightRow, Phase};
use serde::{Deserialize, Serialize};

/// The `format` value of `attribution.json`.
pub const ATTRIBUTION_FORMAT: &str = "fls-attribution";

/// The four components, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Components {
    /// What the localization error adds (E₁ − E₂).
    pub localization: f64,
    /// What gusts, turbulence and IMU noise add (E₂ − E₃).
    pub disturbances: f64,
    /// What the flight controller's response to the setpoints adds (E₃ − E₄).
    pub controller: f64,
    /// What an ideal tracker still leaves (E₄).
    pub planner: f64,
}

impl Components {
    /// The sum of the four, mm.
    pub fn sum(&self) -> f64 {
        self.localization + self.disturbances + self.controller + self.planner
    }

    /// The components in display order with their names.
    pub fn named(&self) -> [(&'static str, f64); 4] {
        [
            ("localization", self.localization),
            ("disturbances", self.disturbances),
            ("controller", self.controller),
            ("planner", self.planner),
        ]
    }
}

/// A letter's attribution (`<letter>/attribution.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attribution {
    /// Always [`ATTRIBUTION_FORMAT`].
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// The letter.
    pub letter: String,
    /// Δ_Traj of the full run, mm (the letter's `summary.json` value).
    pub full_mm: f64,
    /// The four components, mm, each ≥ 0.
    pub components_mm: Components,
    /// Δ_Traj of each ablation in chain order: full, perfect localization, no disturbances, ideal
    /// tracker, mm.
    pub chain_mm: [f64; 4],
    /// The total of negative steps reported as 0, mm (0 when the components add up exactly).
    pub clamped_mm: f64,
}

impl Attribution {
    /// The attribution from the chain's four errors (mm): full, perfect localization, no
    /// disturbances, ideal tracker.
    pub fn from_chain(letter: &str, chain_mm: [f64; 4]) -> Self {
        let [e1, e2, e3, e4] = chain_mm;
        let steps = [e1 - e2, e2 - e3, e3 - e4, e4];
        let clamped_mm = steps.iter().filter(|d| **d < 0.0).map(|d| -d).sum();
        let c = steps.map(|d| d.max(0.0));
        Self {
            format: ATTRIBUTION_FORMAT.into(),
            version: 1,
            letter: letter.into(),
            full_mm: e1,
            components_mm: Components {
                localization: c[0],
                disturbances: c[1],
                controller: c[2],
                planner: c[3],
            },
            chain_mm,
            clamped_mm,
        }
    }
}

/// The rows an ideal tracker would log for the same mission: every row keeps its time, phase and
/// LED, and its true (and estimated) position becomes the point of the setpoint stream at that
/// time — exactly the setpoint at the moment it took effect, then straight towards the next one,
/// reached when that one takes effect. The setpoint in effect is the row's `sp_*` columns; a
/// change of those marks a new setpoint. After the last change the position stays on the last
/// setpoint.
pub fn ideal_tracker_rows(rows: &[FlightRow]) -> Vec<FlightRow> {
    let sp = |r: &FlightRow| [r.sp_x_m, r.sp_y_m, r.sp_z_m];
    // Indices where a new setpoint took effect.
    let mut changes: Vec<usize> = vec![0];
    for i in 1..rows.len() {
        if sp(&rows[i]) != sp(&rows[i - 1]) {
            changes.push(i);
        }
    }
    let mut out = rows.to_vec();
    for (w, &start) in changes.iter().enumerate() {
        let end = changes.get(w + 1).copied();
        let a = sp(&rows[start]);
        let (b, t0, t1) = match end {
            Some(e) => (sp(&rows[e]), rows[start].t_s, rows[e].t_s),
            None => (a, rows[start].t_s, rows[start].t_s),
        };
        for row in &mut out[start..end.unwrap_or(rows.len())] {
            let s = if t1 > t0 { ((row.t_s - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 0.0 };
            let p = [a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s, a[2] + (b[2] - a[2]) * s];
            (row.x_m, row.y_m, row.z_m) = (p[0], p[1], p[2]);
            (row.est_x_m, row.est_y_m, row.est_z_m) = (p[0], p[1], p[2]);
        }
    }
    out
}

/// True when `rows` hold any row in the trajectory phase (an attribution needs one).
pub fn has_trajectory_rows(rows: &[FlightRow]) -> bool {
    rows.iter().any(|r| r.phase == Phase::Trajectory)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    #[test]
    fn components_telescope_to_the_full_error() {
        let a = Attribution::from_chain("S", [30.0, 28.0, 20.0, 3.0]);
        assert_eq!(a.components_mm.localization, 2.0);
        assert_eq!(a.components_mm.disturbances, 8.0);
        assert_eq!(a.components_mm.controller, 17.0);
        assert_eq!(a.components_mm.planner, 3.0);
        assert!((a.components_mm.sum() - a.full_mm).abs() < 1e-12);
        assert_eq!(a.clamped_mm, 0.0);
    }

    #[test]
    fn a_step_that_lowers_the_error_is_zero_and_kept_as_clamped() {
        let a = Attribution::from_chain("N", [10.0, 10.5, 6.0, 2.0]);
        assert_eq!(a.components_mm.localization, 0.0);
        assert!((a.clamped_mm - 0.5).abs() < 1e-12);
        assert!((a.components_mm.sum() - (a.full_mm + a.clamped_mm)).abs() < 1e-12);
    }

    #[test]
    fn the_ideal_tracker_is_on_each_setpoint_when_it_takes_effect_and_straight_between() {
        let mut rows = Vec::new();
        for i in 0..12 {
            let t = i as f64 / 120.0;
            let k = (i / 4) as f64; // a new setpoint every 4 rows (30 Hz)
            let mut r = FlightRow::at(t, Point3::new(9.0, 9.0, 9.0), Phase::Trajectory);
            (r.sp_x_m, r.sp_y_m, r.sp_z_m) = (0.03 * k, 0.0, 0.0);
            rows.push(r);
        }
        let ideal = ideal_tracker_rows(&rows);
        assert_eq!(ideal[0].x_m, 0.0);
        assert!((ideal[2].x_m - 0.015).abs() < 1e-12, "{}", ideal[2].x_m);
        assert!((ideal[4].x_m - 0.03).abs() < 1e-12);
        // After the last change it stays on the last setpoint.
        assert!((ideal[11].x_m - 0.06).abs() < 1e-12);
        assert!(ideal.iter().all(|r| r.y_m == 0.0 && r.z_m == 0.0 && r.est_x_m == r.x_m));
        assert!(has_trajectory_rows(&ideal));
    }
}
