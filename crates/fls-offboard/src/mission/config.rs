//! The settings of a mission ([`MissionConfig`]) and their checks.

use serde::{Deserialize, Serialize};

use crate::led::LedPlan;
use crate::tracking::TrackingConfig;
use crate::OffboardError;

/// The settings of a mission. All times in seconds on the vehicle's clock, distances in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MissionConfig {
    /// Takeoff altitude above the takeoff spot, m; also the letter's bottom (DESIGN §2, §5).
    /// Default 1.0.
    pub takeoff_altitude_m: f64,
    /// How many times the trajectory is flown; the last pass skips its RETURN fragments (DESIGN §5).
    /// Default 3.
    pub repeat: u32,
    /// Log (and failsafe check) rate, Hz; at least 100 (DESIGN §3). Default 120, the localizer's rate.
    pub log_rate_hz: f64,
    /// Time to fly from the takeoff hover point to the trajectory's start, s (DESIGN §5). Default 3.
    pub approach_s: f64,
    /// Hold at the start before the first pass, s (DESIGN §5). Default 1.
    pub hold_s: f64,
    /// Time to fly from the trajectory's end back to the hover point, s. Default 3 (as the approach).
    pub return_s: f64,
    /// Hover at the hover point before landing, s. Default 1.
    pub hover_s: f64,
    /// Time logged on the ground before arming and after the disarm, s. Default 0.5.
    pub ground_s: f64,
    /// The LED's colour and brightness in each LIT fragment (DARK and RETURN are always dark): a
    /// default style and per-fragment overrides. Default white at full brightness everywhere, the
    /// paper's light.
    pub led: LedPlan,
    /// Arming attempts before giving up (the reference retries). Default 5.
    pub arm_attempts: u32,
    /// Wait between arming attempts, s. Default 1.
    pub arm_retry_interval_s: f64,
    /// Takeoff counts as reached at this fraction of `takeoff_altitude_m` (estimated altitude).
    /// Default 0.95, as ArduPilot's own takeoff examples.
    pub takeoff_reached_fraction: f64,
    /// Longest wait for the takeoff altitude, s; then land, failsafe `takeoff_timeout`. Default 15.
    pub takeoff_timeout_s: f64,
    /// Longest wait for touchdown and disarm after LAND, s; then report `landed: false`. Default 30
    /// (from 1.6 m at ArduCopter's `LAND_SPEED` 0.5 m/s takes about 4 s).
    pub land_timeout_s: f64,
    /// Longest wait before arming for a valid position estimate (the reference waits for a healthy
    /// EKF), s; then give up without arming, failsafe `localization`. Default 10.
    pub preflight_timeout_s: f64,
    /// Battery failsafe threshold per cell, V (DESIGN §5: 3.7 V). Default 3.7.
    pub min_cell_voltage_v: f64,
    /// The battery must stay below the threshold this long before the failsafe fires, s, so a single
    /// sample of load sag does not land the vehicle. Default 0.5. 0 fires on the first low sample.
    pub battery_low_for_s: f64,
    /// Position-estimate age that triggers the localization failsafe, s (DESIGN §5: 1 s). Default 1.
    pub localization_timeout_s: f64,
    /// The position source's check at takeoff: this long after the takeoff command, s, the
    /// estimate must be `source_rise_m` above where it was, else the source is not this vehicle's
    /// (failsafe `position_source`). Default 1.5: the simulated FLS's estimate is 0.4 m up by
    /// then; one fed a resting vehicle's record, 0.1 m (its IMU's share), while the vehicle itself
    /// climbs faster and faster.
    pub source_rise_s: f64,
    /// See `source_rise_s`, m. Default 0.2.
    pub source_rise_m: f64,
    /// In the air after the takeoff, the estimate farther than this from the setpoint, m, for
    /// `source_follow_s` means the source does not follow the vehicle (failsafe
    /// `position_source`). Default 0.5 (tracking errors are centimetres; a lead of 0.2 s at
    /// 0.75 m/s is 0.15 m).
    pub source_follow_m: f64,
    /// See `source_follow_m`, s; the move check looks back twice this long. Default 0.75.
    pub source_follow_s: f64,
    /// The flight's own geofence: the box of the trajectory, the hover point and the column down to
    /// the takeoff spot, grown by this margin, m; an estimate outside it lands the vehicle
    /// (failsafe `fence`). Default 0.5.
    pub fence_margin_m: f64,
    /// `fls fly` also sets the flight controller's geofence from the same box before arming
    /// (`crate::fc_fence`: circle and ceiling, land on a breach) and puts the vehicle's values back
    /// after landing. Default `true`; the in-process simulator has no such fence.
    pub fc_fence: bool,
    /// The flight controller's circle radius instead of the box's farthest corner, m: only for
    /// tests that make the flight controller's fence act before fls's own box does (no flag sets
    /// it; `FENCE_MARGIN` then at most half of it). Default `None`.
    pub fc_fence_radius_m: Option<f64>,
    /// The tracking levers: a dark rehearsal pass and a per-axis lead (crate::tracking). Default
    /// none (the paper's mission).
    pub tracking: TrackingConfig,
    /// Start the first pass exactly at this time of the mission's log clock (`t_s`: 0 at the
    /// mission's first vehicle state), s; the hold lasts until then, at least `hold_s`. Several
    /// FLSs flying one timed plan start together. Default `None` (after
    /// `hold_s`); a vehicle not ready in time ends with the failsafe `late_start`.
    pub start_at_s: Option<f64>,
    /// Fly the last pass's RETURN too (every pass ends back at the start). Default false (the
    /// paper: the last pass skips its return). Several FLSs keep it, so that their passes stay in
    /// step and each ends at its own parking spot.
    pub last_pass_return: bool,
}

impl Default for MissionConfig {
    fn default() -> Self {
        Self {
            takeoff_altitude_m: fls_core::frames::DEFAULT_TAKEOFF_ALTITUDE_M,
            repeat: 3,
            log_rate_hz: 120.0,
            approach_s: 3.0,
            hold_s: 1.0,
            return_s: 3.0,
            hover_s: 1.0,
            ground_s: 0.5,
            led: LedPlan::default(),
            arm_attempts: 5,
            arm_retry_interval_s: 1.0,
            takeoff_reached_fraction: 0.95,
            takeoff_timeout_s: 15.0,
            land_timeout_s: 30.0,
            preflight_timeout_s: 10.0,
            min_cell_voltage_v: 3.7,
            battery_low_for_s: 0.5,
            localization_timeout_s: 1.0,
            source_rise_s: 1.5,
            source_rise_m: 0.2,
            source_follow_m: 0.5,
            source_follow_s: 0.75,
            fence_margin_m: 0.5,
            fc_fence: true,
            fc_fence_radius_m: None,
            tracking: TrackingConfig::default(),
            start_at_s: None,
            last_pass_return: false,
        }
    }
}

/// Arming, spin-up and the climb to a 1 m takeoff altitude in the simulator, s (measured: N flown
/// with `--pipeline paper --repeat 1` takes 31.2 s, of which 14.9 s the pass and 8.5 s the
/// approach, hold, return, hover and ground times; the rest is this and the landing).
const TAKEOFF_S: f64 = 4.5;

/// ArduCopter's final descent speed (`LAND_SPEED` 30 cm/s, the FLS's parameter file), m/s.
const LAND_SPEED_MPS: f64 = 0.3;

impl MissionConfig {
    /// How long a flight of `trajectory` takes from arming to disarming, s: take-off, approach and
    /// hold (or the wait for `start_at_s`), every pass the levers fly (the rehearsals and the measured passes, the last without
    /// its return unless the full last pass is asked for), the way back, hover, landing at
    /// `LAND_SPEED` and the time on the ground. Against the simulator (fls-lab's test
    /// `the_battery_checks_flight_time_estimate_agrees_with_the_simulator`): N with the paper's and
    /// the fls pipeline to 0.1 s, a two-FLS text 1.5 s short (of 91 s); it knows nothing of a
    /// failsafe or a stall.
    pub fn estimated_flight_s(&self, trajectory: &fls_core::Trajectory) -> f64 {
        let full = trajectory.duration_s();
        let ret = trajectory.return_duration_s();
        let rehearsals = if self.tracking.rehearsal { 1 + u32::from(self.tracking.learn) } else { 0 };
        let skip = !self.tracking.full_last_pass && !self.last_pass_return;
        let passes =
            f64::from(rehearsals + self.repeat) * full - if skip && self.repeat > 0 { ret } else { 0.0 };
        // A common start (several FLSs) waits for it when it is later than the FLS's own.
        let before = (TAKEOFF_S + self.approach_s + self.hold_s).max(self.start_at_s.unwrap_or(0.0));
        before
            + passes
            + self.return_s
            + self.hover_s
            + self.takeoff_altitude_m / LAND_SPEED_MPS
            + self.ground_s
    }

    /// Arming attempts (1 s apart) against a real flight controller: ArduCopter refuses to arm for
    /// some seconds after its EKF is ready ("Arm: Accels inconsistent" on SITL until its IMUs have
    /// agreed for a while), so keep asking for 20 s instead of the reference's 5.
    pub const REAL_FC_ARM_ATTEMPTS: u32 = 20;

    /// The mission `fls fly` flies on a real flight controller (or one that behaves as one): the
    /// defaults with these passes, takeoff altitude, light and tracking, and
    /// [`Self::REAL_FC_ARM_ATTEMPTS`]. Not validated.
    pub fn real_flight(repeat: u32, takeoff_altitude_m: f64, led: LedPlan, tracking: TrackingConfig) -> Self {
        Self {
            repeat,
            takeoff_altitude_m,
            led,
            arm_attempts: Self::REAL_FC_ARM_ATTEMPTS,
            tracking,
            ..Self::default()
        }
    }

    /// Checks every field; the error names the field, its value and the bound.
    pub fn validate(&self) -> Result<(), OffboardError> {
        fn check(
            ok: bool,
            field: &'static str,
            value: impl ToString,
            bound: &str,
        ) -> Result<(), OffboardError> {
            if ok {
                Ok(())
            } else {
                Err(OffboardError::InvalidConfig { field, value: value.to_string(), bound: bound.into() })
            }
        }
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let non_neg = |v: f64| v.is_finite() && v >= 0.0;
        check(
            self.takeoff_altitude_m.is_finite() && (0.2..=10.0).contains(&self.takeoff_altitude_m),
            "takeoff_altitude_m",
            self.takeoff_altitude_m,
            "must be between 0.2 and 10 m",
        )?;
        check((1..=1000).contains(&self.repeat), "repeat", self.repeat, "must be between 1 and 1000")?;
        check(
            self.log_rate_hz.is_finite() && (100.0..=2000.0).contains(&self.log_rate_hz),
            "log_rate_hz",
            self.log_rate_hz,
            "must be between 100 and 2000 Hz (DESIGN §3 asks for at least 100 rows per second)",
        )?;
        check(pos(self.approach_s), "approach_s", self.approach_s, "must be a positive number of seconds")?;
        check(non_neg(self.hold_s), "hold_s", self.hold_s, "must be a non-negative number of seconds")?;
        if let Some(at) = self.start_at_s {
            check(non_neg(at), "start_at_s", at, "must be a non-negative number of seconds")?;
        }
        check(pos(self.return_s), "return_s", self.return_s, "must be a positive number of seconds")?;
        check(non_neg(self.hover_s), "hover_s", self.hover_s, "must be a non-negative number of seconds")?;
        check(non_neg(self.ground_s), "ground_s", self.ground_s, "must be a non-negative number of seconds")?;
        self.led.validate()?;
        check(self.arm_attempts >= 1, "arm_attempts", self.arm_attempts, "must be at least 1")?;
        check(
            non_neg(self.arm_retry_interval_s),
            "arm_retry_interval_s",
            self.arm_retry_interval_s,
            "must be a non-negative number of seconds",
        )?;
        check(
            self.takeoff_reached_fraction.is_finite()
                && self.takeoff_reached_fraction > 0.0
                && self.takeoff_reached_fraction <= 1.0,
            "takeoff_reached_fraction",
            self.takeoff_reached_fraction,
            "must be in (0, 1]",
        )?;
        check(pos(self.takeoff_timeout_s), "takeoff_timeout_s", self.takeoff_timeout_s, "must be positive")?;
        check(pos(self.fence_margin_m), "fence_margin_m", self.fence_margin_m, "must be positive")?;
        if let Some(r) = self.fc_fence_radius_m {
            check(pos(r), "fc_fence_radius_m", r, "must be positive")?;
        }
        check(pos(self.source_rise_s), "source_rise_s", self.source_rise_s, "must be positive")?;
        check(pos(self.source_rise_m), "source_rise_m", self.source_rise_m, "must be positive")?;
        check(pos(self.source_follow_m), "source_follow_m", self.source_follow_m, "must be positive")?;
        check(pos(self.source_follow_s), "source_follow_s", self.source_follow_s, "must be positive")?;
        check(pos(self.land_timeout_s), "land_timeout_s", self.land_timeout_s, "must be positive")?;
        check(
            pos(self.preflight_timeout_s),
            "preflight_timeout_s",
            self.preflight_timeout_s,
            "must be positive",
        )?;
        check(
            self.min_cell_voltage_v.is_finite() && (0.0..=5.0).contains(&self.min_cell_voltage_v),
            "min_cell_voltage_v",
            self.min_cell_voltage_v,
            "must be between 0 and 5 V",
        )?;
        check(
            non_neg(self.battery_low_for_s),
            "battery_low_for_s",
            self.battery_low_for_s,
            "must be non-negative",
        )?;
        check(
            pos(self.localization_timeout_s),
            "localization_timeout_s",
            self.localization_timeout_s,
            "must be a positive number of seconds",
        )?;
        Ok(())
    }
}
