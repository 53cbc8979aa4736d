//! ArduCopter's geofence (`AC_Fence`), reduced to what `fls fly` sets: the maximum altitude and
//! the circle around home, their pre-arm checks and their breach.
//!
//! Followed from ArduPilot's sources:
//! - `libraries/AC_Fence/AC_Fence.cpp`: the parameters (`FENCE_ENABLE`, `FENCE_TYPE` bits 1 max
//!   altitude, 2 circle centred on home, 4 polygon, 8 min altitude, `FENCE_ACTION`,
//!   `FENCE_ALT_MAX`, `FENCE_ALT_MIN`, `FENCE_RADIUS`, `FENCE_MARGIN`, all in metres), `present()`
//!   (a polygon counts only once one is uploaded — the simulator takes none), `pre_arm_check` and
//!   its messages, `check_fence_alt_max` (breached at `alt ≥ FENCE_ALT_MAX` above home),
//!   `check_fence_circle` (breached at a horizontal distance from home `≥ FENCE_RADIUS`),
//!   `record_breach` (breach mask and count) and the fence names of `get_fence_names`;
//! - `ArduCopter/fence.cpp` (`fence_checks_async` at 25 Hz, `fence_check`): a new breach while
//!   armed says "<fences> breached" (MAV_SEVERITY_NOTICE) unless landed, disarms a vehicle that is
//!   landed, and otherwise acts per `FENCE_ACTION`: 2 always LAND, 1 RTL or else LAND, …; 0 reports
//!   only.
//!
//! Not modelled: the minimum-altitude fence (type 8, enabled only once above it), the polygon,
//! the 20 m backup fences after a breach (a breached fence stays breached until the vehicle is
//! back inside), the 100 m "give up" distance, margin-breach notices, `FENCE_AUTOENABLE` and
//! `FENCE_OPTIONS`. The simulator has no RTL, so every action other than report-only lands (on
//! ArduCopter action 1 returns home first).

use nalgebra::Point3;

use crate::params::Params;

/// `FENCE_TYPE` bit: the maximum altitude above home.
pub const FENCE_TYPE_ALT_MAX: u8 = 1;
/// `FENCE_TYPE` bit: the circle of `FENCE_RADIUS` centred on home.
pub const FENCE_TYPE_CIRCLE: u8 = 2;
/// `FENCE_TYPE` bit: the uploaded inclusion/exclusion polygons and circles.
pub const FENCE_TYPE_POLYGON: u8 = 4;
/// `FENCE_TYPE` bit: the minimum altitude above home.
pub const FENCE_TYPE_ALT_MIN: u8 = 8;
/// `FENCE_ACTION` 0: report only.
pub const FENCE_ACTION_REPORT_ONLY: u8 = 0;
/// How often ArduCopter checks its fence, s (`fence_checks_async`: 25 Hz).
pub const FENCE_CHECK_INTERVAL_S: f64 = 0.04;

/// The fence's parameters as ArduCopter reads them (defaults: AC_Fence.cpp's `var_info`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FenceSettings {
    /// `FENCE_ENABLE` ≠ 0 (default 0).
    pub enabled: bool,
    /// `FENCE_TYPE` (default 7: max altitude, circle, polygon).
    pub types: u8,
    /// `FENCE_ACTION` (default 1: RTL or land).
    pub action: u8,
    /// `FENCE_ALT_MAX`, m above home (default 100).
    pub alt_max_m: f64,
    /// `FENCE_ALT_MIN`, m above home (default −10).
    pub alt_min_m: f64,
    /// `FENCE_RADIUS`, m from home (default 300).
    pub radius_m: f64,
    /// `FENCE_MARGIN`, m (default 2).
    pub margin_m: f64,
}

impl FenceSettings {
    /// From the vehicle's parameters (a missing one takes ArduPilot's default).
    pub fn from_params(params: &Params) -> Self {
        let p = |name: &str, default: f64| params.get(name).unwrap_or(default);
        Self {
            enabled: p("FENCE_ENABLE", 0.0) != 0.0,
            types: p("FENCE_TYPE", 7.0) as u8,
            action: p("FENCE_ACTION", 1.0) as u8,
            alt_max_m: p("FENCE_ALT_MAX", 100.0),
            alt_min_m: p("FENCE_ALT_MIN", -10.0),
            radius_m: p("FENCE_RADIUS", 300.0),
            margin_m: p("FENCE_MARGIN", 2.0),
        }
    }

    /// The configured fences that exist (`present()`): no polygon without an uploaded one.
    pub fn present(&self) -> u8 {
        self.types & (FENCE_TYPE_ALT_MAX | FENCE_TYPE_CIRCLE | FENCE_TYPE_ALT_MIN)
    }

    /// The fences checked in flight: present, enabled, less the minimum altitude (not modelled).
    pub fn active(&self) -> u8 {
        if self.enabled {
            self.present() & !FENCE_TYPE_ALT_MIN
        } else {
            0
        }
    }

    /// AC_Fence's `pre_arm_check` for the fences modelled, with its messages (ArduCopter prefixes
    /// them "Arm: " on an arming request, AP_Arming.cpp `fence_checks`). `has_position`: the AHRS
    /// has a position relative to home (`get_relative_position_NE_home`). `breached`: the fences
    /// breached now.
    ///
    /// # Errors
    /// ArduCopter's message for the first check that fails.
    pub fn pre_arm_check(&self, has_position: bool, breached: u8) -> Result<(), String> {
        if self.enabled && self.present() == 0 && self.types & FENCE_TYPE_POLYGON == 0 {
            return Err("Fences enabled, but none selected".into());
        }
        if !self.enabled || self.types == 0 {
            return Ok(());
        }
        if self.types & (FENCE_TYPE_CIRCLE | FENCE_TYPE_POLYGON) != 0 && !has_position {
            return Err("Fence requires position".into());
        }
        if self.types & FENCE_TYPE_POLYGON != 0 {
            // No polygon is ever uploaded to the simulator; ArduCopter says this of a polygon
            // fence it cannot load.
            return Err("Polygon fence(s) invalid".into());
        }
        if self.radius_m < 0.0 {
            return Err("Invalid Circle FENCE_RADIUS value".into());
        }
        if self.radius_m < self.margin_m {
            return Err("Circle FENCE_MARGIN is greater than FENCE_RADIUS".into());
        }
        if self.alt_max_m < 0.0 {
            return Err("Invalid FENCE_ALT_MAX value".into());
        }
        if self.alt_min_m < -100.0 {
            return Err("Invalid FENCE_ALT_MIN value".into());
        }
        if breached != 0 {
            return Err(format!("Vehicle breaching {}", fence_names(breached)));
        }
        if self.margin_m < 0.0 {
            return Err("Invalid FENCE_MARGIN value".into());
        }
        if self.alt_max_m < self.alt_min_m {
            return Err("FENCE_ALT_MAX < FENCE_ALT_MIN".into());
        }
        if self.alt_max_m - self.alt_min_m <= 2.0 * self.margin_m {
            return Err("FENCE_MARGIN too big".into());
        }
        Ok(())
    }
}

/// What the fence found at one check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FenceCheck {
    /// Fences breached now for the first time (since they were last clear).
    pub new_breaches: u8,
    /// Fences breached now.
    pub breached: u8,
}

/// The fence in flight: the breached fences and their count, checked against the position
/// estimate relative to home.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Fence {
    breached: u8,
    breach_count: u16,
}

impl Fence {
    /// The fences breached now (`get_breaches`).
    pub fn breaches(&self) -> u8 {
        self.breached
    }

    /// How many breaches there have been (`get_breach_count`).
    pub fn breach_count(&self) -> u16 {
        self.breach_count
    }

    /// One check (`AC_Fence::check`) of `settings` with the estimate `position_ned_m` and `home_ned_m`
    /// (NED, m): altitude above home against `FENCE_ALT_MAX`, horizontal distance from home
    /// against `FENCE_RADIUS`. A fence no longer active is clear.
    pub fn check(
        &mut self,
        settings: &FenceSettings,
        position_ned_m: &Point3<f64>,
        home_ned_m: &Point3<f64>,
    ) -> FenceCheck {
        let active = settings.active();
        self.breached &= active;
        let rel = position_ned_m - home_ned_m;
        let mut new_breaches = 0;
        let mut test = |fence: u8, outside: bool| {
            if active & fence == 0 {
                return;
            }
            if outside {
                if self.breached & fence == 0 {
                    self.breached |= fence;
                    self.breach_count = self.breach_count.saturating_add(1).min(65500);
                    new_breaches |= fence;
                }
            } else {
                self.breached &= !fence;
            }
        };
        test(FENCE_TYPE_ALT_MAX, -rel.z >= settings.alt_max_m);
        test(FENCE_TYPE_CIRCLE, rel.x.hypot(rel.y) >= settings.radius_m);
        FenceCheck { new_breaches, breached: self.breached }
    }
}

/// The fences of `mask` in ArduPilot's words (`get_fence_names`): "Circle fence",
/// "Max Alt and Circle fences", "Max Alt, Circle and Polygon fences".
pub fn fence_names(mask: u8) -> String {
    const NAMES: [&str; 4] = ["Max Alt", "Circle", "Polygon", "Min Alt"];
    let names: Vec<&str> = (0..4).filter(|i| mask & (1 << i) != 0).map(|i| NAMES[i]).collect();
    let list = match names.split_last() {
        None => return String::new(),
        Some((last, [])) => (*last).to_string(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    };
    format!("{list} fence{}", if names.len() > 1 { "s" } else { "" })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The settings `fls fly` gives: max altitude and circle, land, a 0.2 m margin.
    fn flight() -> FenceSettings {
        FenceSettings {
            enabled: true,
            types: 3,
            action: 2,
            alt_max_m: 2.3,
            alt_min_m: -10.0,
            radius_m: 1.2,
            margin_m: 0.2,
        }
    }

    #[test]
    fn the_drones_own_file_has_a_fence_that_is_off() {
        let s = FenceSettings::from_params(&Params::fls_default());
        assert!(!s.enabled);
        assert_eq!((s.types, s.action, s.margin_m, s.radius_m), (7, 1, 2.0, 300.0));
        assert_eq!(s.active(), 0, "disabled: nothing is checked");
        let mut f = Fence::default();
        let far = f.check(&s, &Point3::new(500.0, 0.0, -200.0), &Point3::origin());
        assert_eq!(far, FenceCheck::default(), "a disabled fence is never breached");
        assert_eq!(s.pre_arm_check(false, 0), Ok(()), "a disabled fence needs no position");
    }

    #[test]
    fn pre_arm_refusals_are_ardupilots() {
        let ok = flight();
        assert_eq!(ok.pre_arm_check(true, 0), Ok(()));
        assert_eq!(ok.pre_arm_check(false, 0).unwrap_err(), "Fence requires position");
        // The drone's FENCE_MARGIN of 2 m with a letter-sized circle.
        let wide_margin = FenceSettings { margin_m: 2.0, ..ok };
        assert_eq!(
            wide_margin.pre_arm_check(true, 0).unwrap_err(),
            "Circle FENCE_MARGIN is greater than FENCE_RADIUS"
        );
        let squeezed = FenceSettings { types: 1, alt_min_m: 2.0, alt_max_m: 2.3, ..ok };
        assert_eq!(squeezed.pre_arm_check(true, 0).unwrap_err(), "FENCE_MARGIN too big");
        let none = FenceSettings { types: 0, ..ok };
        assert_eq!(none.pre_arm_check(true, 0).unwrap_err(), "Fences enabled, but none selected");
        assert_eq!(ok.pre_arm_check(true, FENCE_TYPE_CIRCLE).unwrap_err(), "Vehicle breaching Circle fence");
        // The altitude fence alone needs no horizontal position.
        assert_eq!(FenceSettings { types: 1, ..ok }.pre_arm_check(false, 0), Ok(()));
    }

    #[test]
    fn a_breach_is_new_once_and_clears_inside() {
        let s = flight();
        let home = Point3::new(0.5, -0.5, 0.0);
        let mut f = Fence::default();
        let inside = f.check(&s, &Point3::new(1.0, 0.0, -2.0), &home);
        assert_eq!(inside, FenceCheck::default());
        // 1.2 m east of home, 0.2 m below the ceiling: the circle only.
        let out = f.check(&s, &Point3::new(0.5, 0.7, -2.1), &home);
        assert_eq!(out, FenceCheck { new_breaches: FENCE_TYPE_CIRCLE, breached: FENCE_TYPE_CIRCLE });
        let still = f.check(&s, &Point3::new(0.5, 0.8, -2.4), &home);
        assert_eq!(still, FenceCheck { new_breaches: FENCE_TYPE_ALT_MAX, breached: 3 }, "the ceiling is new");
        assert_eq!(f.breach_count(), 2);
        let back = f.check(&s, &Point3::new(0.5, -0.5, -1.0), &home);
        assert_eq!(back.breached, 0);
        // Disabling the fence clears it.
        f.check(&s, &Point3::new(5.0, 0.0, -1.0), &home);
        let off = FenceSettings { enabled: false, ..s };
        assert_eq!(f.check(&off, &Point3::new(5.0, 0.0, -1.0), &home).breached, 0);
    }

    #[test]
    fn fence_names_read_as_ardupilots() {
        assert_eq!(fence_names(2), "Circle fence");
        assert_eq!(fence_names(3), "Max Alt and Circle fences");
        assert_eq!(fence_names(7), "Max Alt, Circle and Polygon fences");
        assert_eq!(fence_names(0), "");
    }
}
