//! The geofence in `fls sim serve`, as ArduCopter runs `AC_Fence`
//! ([`crate::flight_controller::fence`]): checked at 25 Hz against the EKF's position estimate
//! relative to home (ArduCopter/fence.cpp `fence_checks_async`), home being where the estimate was
//! at arming (ArduCopter/AP_Arming_Copter.cpp `arm`: home is reset to the current location unless
//! locked); a new breach in the air says "<fences> breached" and lands (FENCE_ACTION ≠ 0), on the
//! ground it disarms (ArduCopter/fence.cpp `fence_check`); the pre-arm checks refuse an arming
//! request with AC_Fence's message.

use fls_core::vehicle::{FlightMode, Vehicle};
use fls_mavlink::ardupilot::MavSeverity;

use super::Serve;
use crate::flight_controller::fence::{
    fence_names, FenceSettings, FENCE_ACTION_REPORT_ONLY, FENCE_CHECK_INTERVAL_S,
};

impl Serve {
    /// The fence's parameters as they are now (PARAM_SET changes them at once).
    fn fence_settings(&self) -> FenceSettings {
        FenceSettings::from_params(&self.config.sim.params)
    }

    /// AC_Fence's pre-arm check at an arming request: a position relative to home is a home and a
    /// fused position.
    pub(super) fn fence_pre_arm(&mut self) -> Result<(), String> {
        let has_position = self.ekf.home().is_some() && self.fusing();
        self.fence_settings().pre_arm_check(has_position, self.fence.breaches())
    }

    /// At arming: home (for the fence) is the estimate's position now.
    pub(super) fn fence_armed(&mut self) {
        self.fence_home_ned = self.vehicle.state().ok().map(|s| s.position_ned_m);
        self.next_fence_s = self.now_s();
    }

    /// Whether a fence is breached now (SYS_STATUS's geofence health).
    pub(super) fn fence_breached(&self) -> bool {
        self.fence.breaches() != 0
    }

    /// One fence check when due; a new breach is acted on as ArduCopter's `fence_check` does.
    pub(super) fn fence_step(&mut self, now_s: f64) {
        if now_s < self.next_fence_s {
            return;
        }
        self.next_fence_s = now_s + FENCE_CHECK_INTERVAL_S;
        let (Some(home), Ok(st)) = (self.fence_home_ned, self.vehicle.state()) else { return };
        let settings = self.fence_settings();
        let before = self.fence.breaches();
        let check = self.fence.check(&settings, &st.position_ned_m, &home);
        if check.breached == 0 && before != 0 {
            if !st.landed {
                self.statustext(MavSeverity::MAV_SEVERITY_NOTICE, "Fence breach cleared");
            }
            self.event("fence_cleared", serde_json::json!({}));
        }
        if check.new_breaches == 0 || !st.armed {
            return;
        }
        let names = fence_names(check.new_breaches);
        if !st.landed {
            self.statustext(MavSeverity::MAV_SEVERITY_NOTICE, &format!("{names} breached"));
        }
        let rel = st.position_ned_m - home;
        let action = if settings.action == FENCE_ACTION_REPORT_ONLY {
            "report"
        } else if st.mode == FlightMode::Land {
            // ArduCopter's set_mode to the mode it is in changes nothing.
            "landing already"
        } else if st.landed {
            let _ = self.vehicle.set_mode(FlightMode::Disarmed);
            "disarm"
        } else {
            match self.vehicle.set_mode(FlightMode::Land) {
                Ok(()) => "land",
                Err(_) => "land refused",
            }
        };
        self.event(
            "fence_breach",
            serde_json::json!({
                "fences": names,
                "mask": check.new_breaches,
                "breach_count": self.fence.breach_count(),
                "from_home_m": rel.x.hypot(rel.y),
                "above_home_m": -rel.z,
                "action": action,
            }),
        );
    }
}
