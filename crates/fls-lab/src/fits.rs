//! Whether a drawing fits before anything flies (issue "words and shapes"): one battery pack's
//! flight time, and the floor marker staying in the downward camera's view.

use fls_core::Trajectory;
use fls_offboard::MissionConfig;
use fls_sim::{CameraLoopConfig, SimConfig};
use nalgebra::UnitQuaternion;

use crate::error::{LabError, Result};

/// Share of a full pack's hover endurance kept in reserve for the landing: flying a drawing draws
/// more than hovering (climbs, turns, gusts), and the battery failsafe must not be what ends it.
pub const LANDING_RESERVE: f64 = 0.2;

/// A pixel margin every marker LED keeps inside the image (as the simulator's own view test).
pub const VIEW_MARGIN_PX: f64 = 10.0;

/// What one pack allows: the hover endurance of a full pack in the simulator and the flight time
/// that leaves [`LANDING_RESERVE`] of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pack {
    /// Hover endurance of a full pack down to the failsafe voltage, s.
    pub endurance_s: f64,
    /// Longest flight planned on it, s.
    pub budget_s: f64,
}

impl Pack {
    /// The simulated FLS's full pack (8.4 V, whatever `--initial-battery-v` says: the question is
    /// whether the drawing fits a battery), to `mission`'s failsafe voltage.
    pub fn full(sim: &SimConfig, mission: &MissionConfig) -> Result<Pack> {
        let full = SimConfig { initial_battery_v: 8.4, ..sim.clone() };
        let endurance_s = fls_sim::hover_endurance_s(&full, mission.min_cell_voltage_v)
            .map_err(|e| LabError::bad_input(format!("the battery's endurance: {e}")))?;
        Ok(Pack { endurance_s, budget_s: endurance_s * (1.0 - LANDING_RESERVE) })
    }

    /// Whether flights of `trajectories` (each FLS's) all fit, and the longest's estimated time, s.
    pub fn fits(&self, mission: &MissionConfig, trajectories: &[&Trajectory]) -> (bool, f64) {
        let need = trajectories.iter().map(|t| mission.estimated_flight_s(t)).fold(0.0, f64::max);
        (need <= self.budget_s, need)
    }

    /// The most passes (`--repeat`) whose flight of `t` fits, 0 when not even one does.
    pub fn passes_that_fit(&self, mission: &MissionConfig, t: &Trajectory) -> u32 {
        (1..=mission.repeat)
            .rev()
            .find(|&r| MissionConfig { repeat: r, ..mission.clone() }.estimated_flight_s(t) <= self.budget_s)
            .unwrap_or(0)
    }

    /// The refusal of a drawing too long for one pack, with what would fit.
    pub fn refusal(&self, name: &str, need_s: f64, k: usize, hints: &[String]) -> LabError {
        let who =
            if k > 1 { format!("with --fls {k} the longest FLS's flight") } else { "the flight".into() };
        LabError::bad_input(format!(
            "{name}: {who} takes about {need_s:.0} s ({:.1} min), beyond one battery: a full pack hovers {:.0} s in \
             the simulator and {:.0}% is kept for the landing, so a flight may take {:.0} s. {}",
            need_s / 60.0,
            self.endurance_s,
            LANDING_RESERVE * 100.0,
            self.budget_s,
            if hints.is_empty() { "Use a smaller --height (a shorter path).".to_string() } else { format!("What would fit: {}.", hints.join("; ")) }
        ))
    }
}

/// The first setpoint of `t` from which the floor marker leaves the downward camera's view (level
/// flight, every LED [`VIEW_MARGIN_PX`] inside the image), in words; `None` when it stays in view.
pub fn out_of_view(camera: &CameraLoopConfig, takeoff_altitude_m: f64, t: &Trajectory) -> Option<String> {
    let level = UnitQuaternion::identity();
    let points = t.all_points();
    let (lo, hi) =
        points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.x), hi.max(p.x)));
    points.iter().enumerate().find_map(|(i, p)| {
        let ned = fls_core::frames::ned_from_letter(p, takeoff_altitude_m);
        (fls_sim::camera_loop::markers_in_view(camera, &ned, &level, VIEW_MARGIN_PX) == 0).then(|| {
            let (what, under) = match &camera.map {
                None => ("the floor marker out of the camera's view", "the marker is under x = 0".to_string()),
                Some(map) => (
                    "no marker of the map wholly in the camera's view",
                    format!("the map has {} markers", map.markers().len()),
                ),
            };
            format!(
                "setpoint {i} at x {:.2} m, y {:.2} m, z {:.2} m (altitude {:.2} m) puts {what} (the drawing spans \
                 x {lo:.2} … {hi:.2} m; {under})",
                p.x,
                p.y,
                p.z,
                takeoff_altitude_m + p.z
            )
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_pack_allows_minutes_and_a_long_flight_is_refused_with_hints() {
        let mission = MissionConfig::default();
        let pack = Pack::full(&SimConfig::default(), &mission).unwrap();
        assert!(pack.budget_s > 120.0 && pack.budget_s < pack.endurance_s, "{pack:?}");
        let e = pack.refusal("ABC", 600.0, 1, &["--repeat 1".into()]).to_string();
        assert!(e.contains("battery") && e.contains("600 s") && e.contains("--repeat 1"), "{e}");
        assert!(e.contains("--repeat 1"));
    }

    #[test]
    fn the_marker_leaves_the_view_of_a_wide_drawing_only() {
        let camera = CameraLoopConfig::from_params(&fls_sim::Params::fls_default()).unwrap();
        let strokes = |w: f64| fls_mopl::letters::Shape {
            name: "bar".into(),
            strokes: vec![vec![
                nalgebra::Point3::new(-w / 2.0, 0.0, 0.3),
                nalgebra::Point3::new(w / 2.0, 0.0, 0.3),
            ]],
            frame: fls_mopl::letters::StrokeFrame::Metres,
        };
        let plan =
            |w| fls_mopl::plan_shape(&strokes(w), &fls_mopl::PlannerSettings::default()).unwrap().trajectory;
        assert_eq!(out_of_view(&camera, 1.0, &plan(0.4)), None);
        let far = out_of_view(&camera, 1.0, &plan(4.0)).unwrap();
        assert!(far.contains("out of the camera's view") && far.contains("-2.00"), "{far}");
    }
}
