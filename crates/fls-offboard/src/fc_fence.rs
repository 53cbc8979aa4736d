//! The flight controller's own geofence for one flight, from the flight's box ([`FlightBox`]):
//! ArduCopter's circle centred on home and its maximum altitude, set before arming and put back
//! after landing (with the lever parameters' [`AppliedTuning`]).
//!
//! What ArduCopter does with these parameters (libraries/AC_Fence/AC_Fence.cpp, ArduCopter/fence.cpp;
//! modelled by `fls sim serve`, `fls_sim::flight_controller::fence`):
//! - `FENCE_TYPE` is a bitmask: 1 maximum altitude, 2 circle centred on home, 4 polygon (uploaded
//!   with the mission protocol), 8 minimum altitude. fls sets 3: the circle and the ceiling.
//! - `FENCE_RADIUS` (m) is the circle's radius around home — ArduCopter resets home to the current
//!   location at arming (ArduCopter/AP_Arming_Copter.cpp `arm`), the takeoff spot; `FENCE_ALT_MAX`
//!   (m) the ceiling above home. A breach is `distance ≥ FENCE_RADIUS` or `altitude ≥ FENCE_ALT_MAX`.
//! - `FENCE_ACTION` 2 always lands (1 would return home first, or land): fence.cpp `fence_check`
//!   switches to LAND with the STATUSTEXT "<fences> breached".
//! - `FENCE_MARGIN` (m) must be smaller than the radius ("Circle FENCE_MARGIN is greater than
//!   FENCE_RADIUS") and `FENCE_ALT_MAX − FENCE_ALT_MIN` more than twice it ("FENCE_MARGIN too big"),
//!   or the pre-arm check refuses to arm. The drone's file has 2 m (fls_v5.3.params), more than a
//!   letter's circle, so fls sets [`FC_FENCE_MARGIN_M`] for the flight.
//! - The circle needs a position relative to home before arming ("Fence requires position").
//! - No `FENCE_*` parameter was renamed up to 4.8 (`fls_core::params::RENAMES` has none; 4.7 added
//!   `FENCE_MARGIN_XY`, 0 by default: FENCE_MARGIN then applies).
//!
//! The flight controller's fence sees the same estimate as fls's own box guard, so it is the
//! backstop for what fls cannot do itself: a companion computer that stops, a link that drops,
//! and — on the FLS, whose height is the rangefinder's (`EK3_SRC1_POSZ 2`) — a climb that a lying
//! horizontal source cannot hide.

use fls_core::frames::letter_from_ned;
use fls_core::Trajectory;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::mission::FlightBox;
use crate::MissionConfig;

/// `FENCE_MARGIN` for the flight, m: smaller than any letter's circle, as the pre-arm check needs.
pub const FC_FENCE_MARGIN_M: f64 = 0.2;
/// `FENCE_TYPE` for the flight: 1 (maximum altitude) + 2 (circle centred on home).
pub const FC_FENCE_TYPE: u8 = 3;
/// `FENCE_ACTION` for the flight: 2, always land.
pub const FC_FENCE_ACTION_LAND: u8 = 2;

/// The flight controller's fence for one flight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FcFence {
    /// `FENCE_RADIUS`: the farthest corner of the flight's box from home, horizontally, m.
    pub radius_m: f64,
    /// `FENCE_ALT_MAX`: the box's top above home, m.
    pub alt_max_m: f64,
    /// `FENCE_MARGIN`, m ([`FC_FENCE_MARGIN_M`]).
    pub margin_m: f64,
    /// `FENCE_TYPE` ([`FC_FENCE_TYPE`]).
    pub fence_type: u8,
    /// `FENCE_ACTION` ([`FC_FENCE_ACTION_LAND`]).
    pub action: u8,
}

impl FcFence {
    /// The fence around `flight_box` for a vehicle whose home (its takeoff spot) is `home_letter`
    /// (letter frame, m): a circle through the box's farthest corner and a ceiling at its top,
    /// rounded up to the centimetre, the circle at least twice the margin.
    pub fn around(flight_box: &FlightBox, home_letter: &Point3<f64>) -> Self {
        let (lo, hi) = (flight_box.min, flight_box.max);
        let radius_m = [(lo.x, lo.y), (lo.x, hi.y), (hi.x, lo.y), (hi.x, hi.y)]
            .iter()
            .map(|(x, y)| (x - home_letter.x).hypot(y - home_letter.y))
            .fold(2.0 * FC_FENCE_MARGIN_M, f64::max);
        let up = |v: f64| (v * 100.0).ceil() / 100.0;
        Self {
            radius_m: up(radius_m),
            alt_max_m: up((hi.z - home_letter.z).max(2.0 * FC_FENCE_MARGIN_M)),
            margin_m: FC_FENCE_MARGIN_M,
            fence_type: FC_FENCE_TYPE,
            action: FC_FENCE_ACTION_LAND,
        }
    }

    /// The fence of `trajectory` flown with `mission` by a vehicle whose estimate is at
    /// `position_ned_m` on the ground: the same box fls's own guard uses (the hover point above
    /// that spot, the column down to it, the trajectory, grown by `fence_margin_m`).
    pub fn for_flight(
        trajectory: &Trajectory,
        position_ned_m: &Point3<f64>,
        mission: &MissionConfig,
    ) -> Self {
        let alt = mission.takeoff_altitude_m;
        let home = letter_from_ned(position_ned_m, alt);
        let hover = Point3::new(home.x, home.y, 0.0);
        let ground = Point3::new(home.x, home.y, -alt);
        let fence = Self::around(&FlightBox::of(trajectory, hover, alt, mission.fence_margin_m), &ground);
        match mission.fc_fence_radius_m {
            // The margin stays under the radius, as the pre-arm check needs.
            Some(r) => Self { radius_m: r, margin_m: fence.margin_m.min(r / 2.0), ..fence },
            None => fence,
        }
    }

    /// The parameters to set, in order: the shape and the action first, `FENCE_ENABLE` last, so
    /// the fence is never on with the vehicle's old radius or margin (and, put back in reverse,
    /// off first).
    pub fn params(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("FENCE_RADIUS", self.radius_m),
            ("FENCE_ALT_MAX", self.alt_max_m),
            ("FENCE_MARGIN", self.margin_m),
            ("FENCE_ACTION", f64::from(self.action)),
            ("FENCE_TYPE", f64::from(self.fence_type)),
            ("FENCE_ENABLE", 1.0),
        ]
    }

    /// "circle 1.23 m around home, ceiling 2.10 m, land" for the operator.
    pub fn describe(&self) -> String {
        format!(
            "the flight controller's fence: circle {:.2} m around home, ceiling {:.2} m above it, margin {:.2} m, land on a breach",
            self.radius_m, self.alt_max_m, self.margin_m
        )
    }
}

/// A flight-controller parameter set for one flight (the fence's, the levers').
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamChange {
    /// The parameter.
    pub name: String,
    /// Its value before the flight (put back after it).
    pub old: f64,
    /// Its value during the flight.
    pub new: f64,
}

/// The flight controller's fence as a flight's summary keeps it (`"fc_fence"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FcFenceRecord {
    /// The fence set.
    #[serde(flatten)]
    pub fence: FcFence,
    /// Each `FENCE_*` parameter with the vehicle's value (put back after landing) and the flight's.
    pub set: Vec<ParamChange>,
    /// The flight controller's STATUSTEXT of a breach ("Circle fence breached"), if it said one.
    pub breach: Option<String>,
}

/// The first STATUSTEXT of `texts` that reports a fence breach (ArduCopter/fence.cpp:
/// "<fences> breached").
pub fn breach_text(texts: &[String]) -> Option<String> {
    texts.iter().find(|t| t.contains("fence") && t.contains("breached")).cloned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_circle_passes_through_the_farthest_corner_and_the_ceiling_is_the_top() {
        let b = FlightBox { min: Point3::new(-0.5, -0.5, -1.6), max: Point3::new(1.1, 0.7, 1.2) };
        let f = FcFence::around(&b, &Point3::new(0.0, 0.0, -1.6));
        assert_eq!(f.radius_m, 1.31, "hypot(1.1, 0.7) = 1.304 rounded up");
        assert_eq!(f.alt_max_m, 2.8);
        assert!(f.radius_m > f.margin_m && f.alt_max_m > 2.0 * f.margin_m, "ArduCopter's pre-arm rules");
        let names: Vec<&str> = f.params().iter().map(|p| p.0).collect();
        assert_eq!(names.last(), Some(&"FENCE_ENABLE"), "enabled last, so disabled first when put back");
        assert!(names.iter().all(|n| fls_core::params::rename_of(n).is_none()), "no FENCE_* was renamed");
    }

    #[test]
    fn a_tiny_box_still_gives_a_fence_the_flight_controller_arms_with() {
        let b = FlightBox { min: Point3::new(0.0, 0.0, -0.1), max: Point3::new(0.01, 0.01, 0.0) };
        let f = FcFence::around(&b, &Point3::new(0.0, 0.0, -0.1));
        assert!(f.radius_m >= 2.0 * FC_FENCE_MARGIN_M && f.alt_max_m >= 2.0 * FC_FENCE_MARGIN_M, "{f:?}");
    }

    #[test]
    fn a_breach_is_found_among_the_statustexts() {
        let texts =
            vec!["EKF3 IMU0 is using external nav data".to_string(), "Circle fence breached".to_string()];
        assert_eq!(breach_text(&texts).as_deref(), Some("Circle fence breached"));
        assert_eq!(breach_text(&texts[..1]), None);
    }
}
