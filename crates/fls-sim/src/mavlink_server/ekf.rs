//! The autopilot's EKF start-up, origin and home, as ArduCopter's (docs/notes/sitl.md): a pure
//! state machine over the server's clock, so its rules are tested without a socket.
//!
//! - Before the EKF's cores exist an origin is dropped without an answer (GCS_Common.cpp
//!   `set_ekf_origin` → AP_NavEKF3.cpp `setOriginLLH` fails while `core` is null).
//! - The filter's initialisation forgets an origin set before it (AP_NavEKF3.cpp `InitialiseFilter`:
//!   `common_origin_valid = false`; AP_NavEKF3_core.cpp `InitialiseVariables`: `validOrigin = false`).
//! - ExternalNav is fused with or without an origin (EKF3's AID_ABSOLUTE, `readyToUseExtNav`); the
//!   AHRS has a location only with an origin.
//! - Home needs an origin (ArduCopter/commands.cpp `Copter::set_home`); ArduCopter sets it itself once
//!   the EKF has a position (`update_home_from_EKF`). A home given while there is an origin but no
//!   location is accepted, and is what made SITL panic in `Copter::read_inertia`: we accept it too,
//!   with a warning.

use fls_mavlink::ardupilot::{MavResult, MavSeverity};

/// A location: latitude and longitude in 1e-7 degrees, altitude in mm.
pub type Location = (i32, i32, i32);

/// EKF_STATUS_REPORT flags (ArduPilot's `NavEKF3_core::send_status_report`,
/// libraries/AP_NavEKF3/AP_NavEKF3_Outputs.cpp, from `updateFilterStatus` in
/// AP_NavEKF3_Control.cpp), fls-core's vocabulary shared with `fls fly`: while fusing a position
/// source (AID_ABSOLUTE), 0x033f as SITL reports; aligned without one, in constant-position mode,
/// 0x00a7; not initialised, 0x0400.
pub use fls_core::ardupilot::{
    EKF_FLAGS_CONST_POS, EKF_FLAGS_EXTERNAL_NAV as EKF_FLAGS_HEALTHY,
    EKF_UNINITIALIZED as EKF_FLAGS_UNINITIALIZED,
};

/// Seconds from boot until the EKF's cores exist (its first EKF_STATUS_REPORT; an origin sent
/// earlier is dropped). ArduCopter SITL took 3.4 s (docs/notes/sitl.md); here every step takes a
/// little under half as long as on SITL, so that a client that connects at once can arm within 2 s
/// (the ground-station peer of the acceptance checks does).
pub const EKF_START_S: f64 = 0.5;
/// From the cores existing to the filter's initialisation, which forgets an earlier origin. SITL:
/// 3.4 → 4.35 s.
pub const EKF_INIT_AFTER_S: f64 = 0.5;
/// From the cores existing to tilt and yaw alignment. SITL: 3.4 → 5.7 s.
pub const EKF_ALIGN_AFTER_S: f64 = 1.0;

/// The start of every STATUSTEXT that warns of a client doing what would fault real ArduCopter
/// (our own tests fail on it).
pub const WARNING_PREFIX: &str = "fls sim: WARNING: ";

/// What the model has to say: the server sends the texts and logs the events.
#[derive(Debug, Clone, PartialEq)]
pub enum Said {
    /// A STATUSTEXT ArduPilot would send.
    Text(MavSeverity, String),
    /// An event-log line: its kind and fields.
    Event(&'static str, serde_json::Value),
    /// Something that would fault real ArduCopter: a loud STATUSTEXT and a `warning` event.
    Warning(String),
}

/// The EKF, its origin and the home.
#[derive(Debug, Clone)]
pub struct EkfModel {
    start_s: f64,
    origin: Option<Location>,
    home: Option<Location>,
    init_done: bool,
    align_done: bool,
    home_warned: bool,
}

impl EkfModel {
    /// An EKF whose cores exist `start_s` after boot.
    pub fn new(start_s: f64) -> Self {
        Self { start_s, origin: None, home: None, init_done: false, align_done: false, home_warned: false }
    }

    /// The EKF origin, if one is held.
    pub fn origin(&self) -> Option<Location> {
        self.origin
    }

    /// The home, if set.
    pub fn home(&self) -> Option<Location> {
        self.home
    }

    /// Whether the EKF's cores exist (it reports, and takes an origin).
    pub fn started(&self, now_s: f64) -> bool {
        now_s >= self.start_s
    }

    /// Whether the filter has initialised.
    pub fn initialised(&self, now_s: f64) -> bool {
        now_s >= self.start_s + EKF_INIT_AFTER_S
    }

    /// Whether the filter has aligned its tilt and yaw.
    pub fn aligned(&self, now_s: f64) -> bool {
        now_s >= self.start_s + EKF_ALIGN_AFTER_S
    }

    /// Whether the EKF fuses a position: `fresh_fix`, the vehicle has recent position fixes;
    /// `external`, they come from ExternalNav (ODOMETRY). The built-in position source stands in for
    /// SITL's simulated GPS, which the EKF uses only once it has an origin.
    pub fn fusing(&self, now_s: f64, fresh_fix: bool, external: bool) -> bool {
        self.aligned(now_s) && fresh_fix && (external || self.origin.is_some())
    }

    /// Whether the AHRS has a location: an origin and an aligned filter (in constant-position mode
    /// the location is the origin). What GLOBAL_POSITION_INT shows and a home needs.
    pub fn has_location(&self, now_s: f64) -> bool {
        self.origin.is_some() && self.aligned(now_s)
    }

    /// EKF_STATUS_REPORT's flags.
    pub fn flags(&self, now_s: f64, fusing: bool) -> u16 {
        if !self.initialised(now_s) {
            EKF_FLAGS_UNINITIALIZED
        } else if !self.aligned(now_s) {
            0
        } else if fusing {
            EKF_FLAGS_HEALTHY
        } else {
            EKF_FLAGS_CONST_POS
        }
    }

    /// Advances the start-up: initialisation forgets an earlier origin; ArduCopter sets home once
    /// the EKF fuses a position with a location; a home without a location, once the filter has a
    /// height, is where SITL panics.
    pub fn step(&mut self, now_s: f64, fusing: bool, said: &mut Vec<Said>) {
        if self.initialised(now_s) && !self.init_done {
            self.init_done = true;
            said.push(Said::Text(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 initialised".into()));
            if self.origin.take().is_some() {
                said.push(Said::Event(
                    "origin_lost",
                    serde_json::json!({ "why": "EKF initialised after the origin was set" }),
                ));
            }
        }
        if self.aligned(now_s) && !self.align_done {
            self.align_done = true;
            said.push(Said::Text(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 tilt alignment complete".into()));
        }
        if self.home.is_none() && self.has_location(now_s) && fusing {
            self.home = self.origin;
            said.push(Said::Event("home", serde_json::json!({ "home": self.home, "why": "EKF position" })));
        }
        if self.aligned(now_s) && self.home.is_some() && !self.has_location(now_s) && !self.home_warned {
            self.home_warned = true;
            said.push(Said::Warning(
                "home is set but the AHRS has no location: ArduCopter SITL panics here (Location cannot be (0, 0, 0))"
                    .into(),
            ));
        }
    }

    /// SET_GPS_GLOBAL_ORIGIN: returns what happened (for the event log); when taken, the texts
    /// ArduPilot sends are in `said` and the caller confirms with GPS_GLOBAL_ORIGIN.
    pub fn set_origin(&mut self, now_s: f64, origin: Location, said: &mut Vec<Said>) -> &'static str {
        if origin.0 == 0 && origin.1 == 0 {
            return "dropped: zero location";
        }
        if !self.started(now_s) {
            return "dropped: EKF not started";
        }
        if self.origin.is_some() {
            said.push(Said::Text(MavSeverity::MAV_SEVERITY_WARNING, "EKF3: origin already set".into()));
            return "dropped: origin already set";
        }
        self.origin = Some(origin);
        said.push(Said::Text(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 origin set".into()));
        said.push(Said::Text(
            MavSeverity::MAV_SEVERITY_INFO,
            format!("Field Elevation Set: {}m", origin.2 / 1000),
        ));
        "set"
    }

    /// MAV_CMD_DO_SET_HOME (GCS_Common.cpp `handle_command_do_set_home`): `here` (param1 = 1, or a
    /// zero latitude and longitude) asks for the current location; otherwise `given` is the home.
    pub fn set_home(&mut self, now_s: f64, here: bool, given: Location, said: &mut Vec<Said>) -> MavResult {
        if self.origin.is_none() {
            return MavResult::MAV_RESULT_FAILED;
        }
        if here {
            if !self.has_location(now_s) {
                return MavResult::MAV_RESULT_FAILED;
            }
            self.home = self.origin;
        } else {
            if !self.has_location(now_s) {
                self.home_warned = true;
                said.push(Said::Warning(
                    "home set while the EKF has an origin but no location: ArduCopter SITL panics here (Location cannot be (0, 0, 0))"
                        .into(),
                ));
            }
            self.home = Some(given);
        }
        said.push(Said::Event(
            "home",
            serde_json::json!({ "home": self.home, "why": "MAV_CMD_DO_SET_HOME" }),
        ));
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Whether [`EkfModel::gps_stand_in`] would give an origin and home now.
    pub fn gps_stand_in_ready(&self, now_s: f64, fresh_fix: bool, external: bool) -> bool {
        !external && self.origin.is_none() && self.aligned(now_s) && fresh_fix
    }

    /// A bare ground station (no ODOMETRY, no origin) flying on the built-in position source: that
    /// source stands in for SITL's simulated GPS and gives the EKF its origin and home at the first
    /// arming request once the EKF is aligned and has fixes. (SITL with GPS would set them itself
    /// some ten seconds after boot; we do it when asked, so that such a client can fly at once.)
    /// Returns whether it did.
    pub fn gps_stand_in(
        &mut self,
        now_s: f64,
        fresh_fix: bool,
        external: bool,
        location: Location,
        said: &mut Vec<Said>,
    ) -> bool {
        if !self.gps_stand_in_ready(now_s, fresh_fix, external) {
            return false;
        }
        self.origin = Some(location);
        self.home = self.origin;
        said.push(Said::Event(
            "origin",
            serde_json::json!({ "origin": self.origin, "why": "the built-in position source (GPS stand-in), at the first arming request of a client that sent no ODOMETRY and no origin" }),
        ));
        said.push(Said::Event("home", serde_json::json!({ "home": self.home, "why": "GPS stand-in" })));
        true
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use fls_mavlink::ardupilot::EkfStatusFlags as F;

    #[test]
    fn fls_cores_ekf_flags_are_the_dialects() {
        let healthy = F::EKF_ATTITUDE.bits()
            | F::EKF_VELOCITY_HORIZ.bits()
            | F::EKF_VELOCITY_VERT.bits()
            | F::EKF_POS_HORIZ_REL.bits()
            | F::EKF_POS_HORIZ_ABS.bits()
            | F::EKF_POS_VERT_ABS.bits()
            | F::EKF_PRED_POS_HORIZ_REL.bits()
            | F::EKF_PRED_POS_HORIZ_ABS.bits();
        assert_eq!(EKF_FLAGS_HEALTHY, healthy);
        let const_pos = F::EKF_ATTITUDE.bits()
            | F::EKF_VELOCITY_HORIZ.bits()
            | F::EKF_VELOCITY_VERT.bits()
            | F::EKF_POS_VERT_ABS.bits()
            | F::EKF_CONST_POS_MODE.bits();
        assert_eq!(EKF_FLAGS_CONST_POS, const_pos);
        assert_eq!(EKF_FLAGS_UNINITIALIZED, F::EKF_UNINITIALIZED.bits());
    }

    const ORIGIN: Location = (340_205_000, -1_182_856_000, 70_000);
    const START: f64 = 0.5;
    const INIT: f64 = START + EKF_INIT_AFTER_S;
    const ALIGNED: f64 = START + EKF_ALIGN_AFTER_S;

    fn warnings(said: &[Said]) -> usize {
        said.iter().filter(|s| matches!(s, Said::Warning(_))).count()
    }

    #[test]
    fn an_origin_before_the_ekf_exists_is_dropped() {
        let mut e = EkfModel::new(START);
        let mut said = Vec::new();
        assert_eq!(e.set_origin(0.2, ORIGIN, &mut said), "dropped: EKF not started");
        assert!(said.is_empty(), "no answer at all");
        assert_eq!(e.origin(), None);
    }

    #[test]
    fn an_origin_before_initialisation_is_forgotten_and_one_after_is_kept() {
        let mut e = EkfModel::new(START);
        let mut said = Vec::new();
        assert_eq!(e.set_origin(START + 0.1, ORIGIN, &mut said), "set");
        e.step(INIT, false, &mut said);
        assert_eq!(e.origin(), None);
        assert!(said.iter().any(|s| matches!(s, Said::Event("origin_lost", _))));
        assert_eq!(e.set_origin(INIT + 0.1, ORIGIN, &mut said), "set");
        e.step(ALIGNED + 1.0, false, &mut said);
        assert_eq!(e.origin(), Some(ORIGIN));
        assert_eq!(e.set_origin(ALIGNED + 2.0, ORIGIN, &mut said), "dropped: origin already set");
        assert_eq!(warnings(&said), 0);
    }

    #[test]
    fn the_start_up_that_crashed_sitl_is_warned_about() {
        // Origin in the window before initialisation, home by command, then initialisation.
        let mut e = EkfModel::new(START);
        let mut said = Vec::new();
        e.set_origin(START + 0.1, ORIGIN, &mut said);
        assert_eq!(e.set_home(START + 0.2, false, ORIGIN, &mut said), MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(warnings(&said), 1, "home without a location");
        e.step(INIT, true, &mut said);
        e.step(ALIGNED, true, &mut said);
        assert!(e.home().is_some() && !e.has_location(ALIGNED));
        // The first warning already said it; the home-without-location state is not said again.
        assert_eq!(warnings(&said), 1);
    }

    #[test]
    fn a_home_kept_after_the_origin_is_forgotten_warns() {
        let mut e = EkfModel::new(START);
        let mut said = Vec::new();
        e.set_origin(START + 0.1, ORIGIN, &mut said);
        e.step(START + 0.2, true, &mut said);
        // A home taken while there was an origin and (say) a location from elsewhere: force it.
        e.home = Some(ORIGIN);
        e.step(INIT, true, &mut said);
        e.step(ALIGNED, true, &mut said);
        assert_eq!(warnings(&said), 1, "{said:?}");
    }

    #[test]
    fn home_needs_an_origin_and_comes_from_the_ekf_position() {
        let mut e = EkfModel::new(START);
        let mut said = Vec::new();
        assert_eq!(e.set_home(ALIGNED, false, ORIGIN, &mut said), MavResult::MAV_RESULT_FAILED);
        assert_eq!(e.set_home(ALIGNED, true, ORIGIN, &mut said), MavResult::MAV_RESULT_FAILED);
        e.step(ALIGNED, true, &mut said);
        assert_eq!(e.home(), None, "no origin, no home");
        e.set_origin(ALIGNED + 0.1, ORIGIN, &mut said);
        e.step(ALIGNED + 0.2, true, &mut said);
        assert_eq!(e.home(), Some(ORIGIN));
        assert_eq!(e.set_home(ALIGNED + 0.3, true, ORIGIN, &mut said), MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(warnings(&said), 0);
    }

    #[test]
    fn the_flags_are_what_sitl_reported() {
        assert_eq!(
            (EKF_FLAGS_HEALTHY, EKF_FLAGS_CONST_POS, EKF_FLAGS_UNINITIALIZED),
            (0x033f, 0x00a7, 0x0400)
        );
    }

    #[test]
    fn flags_follow_the_start_up_and_externalnav_needs_no_origin() {
        let e = EkfModel::new(START);
        assert_eq!(e.flags(START + 0.1, false), EKF_FLAGS_UNINITIALIZED);
        assert_eq!(e.flags(INIT + 0.1, false), 0);
        assert_eq!(
            e.flags(ALIGNED, e.fusing(ALIGNED, true, false)),
            EKF_FLAGS_CONST_POS,
            "built-in source, no origin"
        );
        assert_eq!(
            e.flags(ALIGNED, e.fusing(ALIGNED, true, true)),
            EKF_FLAGS_HEALTHY,
            "ExternalNav, no origin"
        );
        assert!(!e.has_location(ALIGNED));
    }

    #[test]
    fn the_gps_stand_in_gives_origin_and_home_only_to_a_bare_ground_station() {
        let mut e = EkfModel::new(START);
        let mut said = Vec::new();
        assert!(!e.gps_stand_in(INIT, true, false, ORIGIN, &mut said), "not aligned yet");
        assert!(
            !e.gps_stand_in(ALIGNED, true, true, ORIGIN, &mut said),
            "an ExternalNav client sets its own origin"
        );
        assert!(e.gps_stand_in(ALIGNED, true, false, ORIGIN, &mut said));
        assert_eq!((e.origin(), e.home()), (Some(ORIGIN), Some(ORIGIN)));
        assert!(!e.gps_stand_in(ALIGNED, true, false, ORIGIN, &mut said), "once");
    }
}
