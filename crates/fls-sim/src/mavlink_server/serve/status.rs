//! What SYS_STATUS, BATTERY_STATUS and EXTENDED_SYS_STATE say, as ArduCopter fills them: pure
//! functions of the vehicle's state and its parameters, so the rules are tested without a socket.
//!
//! Ground stations act on these fields: MAVProxy announces "fence breach" when the geofence's
//! health bit is clear and "Flight battery warning" when `battery_remaining` is at or below its
//! threshold (−1, "unknown", included); MAVSDK's `is_armable` is the pre-arm-check health bit and
//! its `landed_state` comes from EXTENDED_SYS_STATE.

use fls_core::params::Params;
use fls_mavlink::ardupilot::{
    MavBatteryChargeState, MavBatteryFault, MavBatteryFunction, MavBatteryMode, MavBatteryType,
    MavLandedState, MavSysStatusSensor as S, MavSysStatusSensorExtended, MavVtolState, BATTERY_STATUS_DATA,
    EXTENDED_SYS_STATE_DATA, SYS_STATUS_DATA,
};

/// What the sensor masks are made of, at one moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SensorInputs {
    /// Armed.
    pub armed: bool,
    /// The EKF has initialised (the AHRS is "initialised": enabled bit).
    pub ahrs_initialised: bool,
    /// The EKF is aligned and healthy (health bit).
    pub ahrs_healthy: bool,
    /// ExternalNav fixes arrive (AP_VisualOdom healthy).
    pub vision_healthy: bool,
    /// The position controller runs (GUIDED or LAND in the air, or a take-off).
    pub position_control_active: bool,
    /// The pre-arm checks would pass now (what the arming request checks: a home, or one the GPS
    /// stand-in can give, and a healthy position estimate).
    pub prearm_ok: bool,
    /// The battery failsafe has triggered (`AP_BattMonitor::has_failsafed`).
    pub battery_failsafe: bool,
    /// A fence is breached now (`AC_Fence::get_breaches`).
    pub fence_breached: bool,
}

/// A parameter's value, or `default` when the file lacks it.
fn param(params: &Params, name: &str, default: f64) -> f64 {
    params.get(name).unwrap_or(default)
}

/// SYS_STATUS's present, enabled and health masks, built as ArduPilot builds them
/// (libraries/GCS_MAVLink/GCS.cpp `GCS::update_sensor_status_flags`, then ArduCopter/GCS_Copter.cpp
/// `GCS_Copter::update_vehicle_sensor_status_flags`), for the sensors the simulated drone has.
/// Left out, because the simulator has no such part: GPS (the drone flies indoors on ExternalNav),
/// RC receiver, rangefinder, proximity, terrain and the DataFlash log.
pub(super) fn sensor_masks(params: &Params, i: &SensorInputs) -> (S, S, S) {
    // Always there and healthy in the simulator: the IMU (gyro and accelerometer, calibrated), the
    // barometer, the motor outputs (no safety switch: BRD_SAFETY_DEFLT 0), Copter's rate, attitude
    // and yaw controllers, and the propulsion (no motor at its thrust limit).
    let mut present = S::MAV_SYS_STATUS_SENSOR_3D_GYRO
        | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        | S::MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
        | S::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
        | S::MAV_SYS_STATUS_SENSOR_YAW_POSITION
        | S::MAV_SYS_STATUS_SENSOR_PROPULSION
        | S::MAV_SYS_STATUS_AHRS
        | S::MAV_SYS_STATUS_SENSOR_BATTERY
        | S::MAV_SYS_STATUS_PREARM_CHECK
        // Copter always has a position controller; enabled and healthy only while it runs.
        | S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
        | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL;
    let mut enabled = present - S::MAV_SYS_STATUS_AHRS - S::MAV_SYS_STATUS_PREARM_CHECK;
    enabled -= S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL;
    let mut health = enabled;
    if i.ahrs_initialised {
        enabled |= S::MAV_SYS_STATUS_AHRS;
        if i.ahrs_healthy {
            health |= S::MAV_SYS_STATUS_AHRS;
        }
    }
    if i.position_control_active {
        let pc = S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL;
        enabled |= pc;
        health |= pc;
    }
    // The battery monitor (BATT_MONITOR 0 is none): healthy unless its failsafe triggered.
    if param(params, "BATT_MONITOR", 0.0) == 0.0 {
        enabled -= S::MAV_SYS_STATUS_SENSOR_BATTERY;
        health -= S::MAV_SYS_STATUS_SENSOR_BATTERY;
    } else if i.battery_failsafe {
        health -= S::MAV_SYS_STATUS_SENSOR_BATTERY;
    }
    // The compass (COMPASS_ENABLE): the simulator's is always healthy.
    if param(params, "COMPASS_ENABLE", 1.0) != 0.0 {
        present |= S::MAV_SYS_STATUS_SENSOR_3D_MAG;
        enabled |= S::MAV_SYS_STATUS_SENSOR_3D_MAG;
        health |= S::MAV_SYS_STATUS_SENSOR_3D_MAG;
    }
    // ExternalNav (VISO_TYPE, AP_VisualOdom): healthy while its fixes arrive.
    if param(params, "VISO_TYPE", 0.0) != 0.0 {
        present |= S::MAV_SYS_STATUS_SENSOR_VISION_POSITION;
        enabled |= S::MAV_SYS_STATUS_SENSOR_VISION_POSITION;
        if i.vision_healthy {
            health |= S::MAV_SYS_STATUS_SENSOR_VISION_POSITION;
        }
    }
    // The geofence (libraries/AC_Fence/AC_Fence.cpp `sys_status_present/enabled/failed`): present
    // when FENCE_TYPE has an altitude or circle fence (a polygon counts only once uploaded, and
    // the simulator takes none); enabled when also FENCE_ENABLE and an action other than report
    // only; healthy unless breached (`sys_status_failed`: present and a breach now).
    let fence_type = param(params, "FENCE_TYPE", 0.0) as u32;
    let fence_present = fence_type & (1 | 2 | 8) != 0;
    if fence_present {
        present |= S::MAV_SYS_STATUS_GEOFENCE;
        if param(params, "FENCE_ENABLE", 0.0) != 0.0 && param(params, "FENCE_ACTION", 1.0) != 0.0 {
            enabled |= S::MAV_SYS_STATUS_GEOFENCE;
        }
    }
    if !(fence_present && i.fence_breached) {
        health |= S::MAV_SYS_STATUS_GEOFENCE;
    }
    // The pre-arm checks: enabled when ARMING_CHECK enables any; healthy when armed or passing.
    if param(params, "ARMING_CHECK", 1.0) != 0.0 {
        enabled |= S::MAV_SYS_STATUS_PREARM_CHECK;
        if i.armed || i.prearm_ok {
            health |= S::MAV_SYS_STATUS_PREARM_CHECK;
        }
    }
    (present, enabled, health)
}

/// What the battery monitor knows: the pack's voltage (V), and with a current sensor (BATT_MONITOR
/// 4, analog voltage and current, as on the drone; 3 is voltage only) the current (A) and the
/// charge drawn since boot (mAh).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BatteryReading {
    /// Terminal voltage, V.
    pub voltage_v: f64,
    /// Current drawn, A.
    pub current_a: f64,
    /// Charge drawn since boot, mAh.
    pub consumed_mah: f64,
}

/// Whether the monitor measures current (AP_BattMonitor: the analog voltage-only monitor does not).
fn has_current(params: &Params) -> bool {
    !matches!(param(params, "BATT_MONITOR", 0.0) as i32, 0 | 3)
}

/// The remaining capacity in percent, or −1 when unknown, as AP_BattMonitor_Backend's
/// `capacity_remaining_pct`: counted down from BATT_CAPACITY by the charge drawn since boot (so
/// 100 at boot whatever the pack's voltage), unknown without a current sensor or with a capacity
/// of 10 mAh or less.
pub(super) fn remaining_pct(params: &Params, b: &BatteryReading) -> i8 {
    let capacity_mah = param(params, "BATT_CAPACITY", 0.0);
    if !has_current(params) || capacity_mah <= 10.0 {
        return -1;
    }
    (100.0 * (capacity_mah - b.consumed_mah) / capacity_mah).clamp(0.0, 100.0).floor() as i8
}

/// The current in centiamperes, or −1 without a current sensor (GCS_Common.cpp `send_sys_status`).
fn current_ca(params: &Params, b: &BatteryReading) -> i16 {
    if has_current(params) {
        (b.current_a * 100.0).round().clamp(-f64::from(i16::MAX), f64::from(i16::MAX)) as i16
    } else {
        -1
    }
}

/// SYS_STATUS (GCS_Common.cpp `send_sys_status`): the masks, the pack's voltage, current and
/// remaining capacity; the extended masks empty (ArduCopter sets none of them).
pub(super) fn sys_status(params: &Params, i: &SensorInputs, b: &BatteryReading) -> SYS_STATUS_DATA {
    let (present, enabled, health) = sensor_masks(params, i);
    SYS_STATUS_DATA {
        onboard_control_sensors_present: present,
        onboard_control_sensors_enabled: enabled,
        onboard_control_sensors_health: health,
        voltage_battery: (b.voltage_v * 1000.0).round().clamp(0.0, 65534.0) as u16,
        current_battery: current_ca(params, b),
        battery_remaining: remaining_pct(params, b),
        // The generated defaults of bitmask fields are their first flag, not empty: say it.
        onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
        ..Default::default()
    }
}

/// BATTERY_STATUS of the one pack, as GCS_Common.cpp `send_battery_status` fills it for a monitor
/// without cell voltages: the total in the first cell, function and type unknown, no temperature
/// (INT16_MAX), consumed charge and energy (hJ) when the current is measured, no time estimate,
/// no fault (the analog monitor reports none: `get_mavlink_fault_bitmask` is 0).
pub(super) fn battery_status(params: &Params, b: &BatteryReading, consumed_wh: f64) -> BATTERY_STATUS_DATA {
    let mut voltages = [u16::MAX; 10];
    voltages[0] = (b.voltage_v * 1000.0).round().clamp(0.0, 65534.0) as u16;
    let counted = has_current(params);
    BATTERY_STATUS_DATA {
        voltages,
        current_battery: current_ca(params, b),
        current_consumed: if counted { b.consumed_mah.round() as i32 } else { -1 },
        energy_consumed: if counted { (consumed_wh * 36.0).round() as i32 } else { -1 },
        temperature: i16::MAX,
        battery_remaining: remaining_pct(params, b),
        battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_UNKNOWN,
        mavtype: MavBatteryType::MAV_BATTERY_TYPE_UNKNOWN,
        charge_state: MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_UNDEFINED,
        mode: MavBatteryMode::MAV_BATTERY_MODE_UNKNOWN,
        fault_bitmask: MavBatteryFault::empty(),
        ..Default::default()
    }
}

/// What the vehicle is doing, for EXTENDED_SYS_STATE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Flight {
    /// The land detector says landed (`ap.land_complete`).
    pub landed: bool,
    /// In LAND.
    pub landing: bool,
    /// A take-off is under way.
    pub taking_off: bool,
}

/// EXTENDED_SYS_STATE as ArduCopter sends it (ArduCopter/GCS_MAVLink_Copter.cpp `landed_state`):
/// on the ground while landed, else landing in a landing mode, taking off in a take-off, else in
/// the air; VTOL state undefined (a multicopter).
pub(super) fn extended_sys_state(f: Flight) -> EXTENDED_SYS_STATE_DATA {
    let landed_state = if f.landed {
        MavLandedState::MAV_LANDED_STATE_ON_GROUND
    } else if f.landing {
        MavLandedState::MAV_LANDED_STATE_LANDING
    } else if f.taking_off {
        MavLandedState::MAV_LANDED_STATE_TAKEOFF
    } else {
        MavLandedState::MAV_LANDED_STATE_IN_AIR
    };
    EXTENDED_SYS_STATE_DATA { vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED, landed_state }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn ground() -> SensorInputs {
        SensorInputs {
            armed: false,
            ahrs_initialised: true,
            ahrs_healthy: true,
            vision_healthy: true,
            position_control_active: false,
            prearm_ok: true,
            battery_failsafe: false,
            fence_breached: false,
        }
    }

    fn full() -> BatteryReading {
        BatteryReading { voltage_v: 8.39, current_a: 0.0, consumed_mah: 0.0 }
    }

    #[test]
    fn the_drones_parameters_give_a_healthy_fence_and_a_counted_battery() {
        // fls_v5.3.params: FENCE_TYPE 7, FENCE_ENABLE 0, BATT_MONITOR 4, BATT_CAPACITY 650,
        // ARMING_CHECK 0, VISO_TYPE 2, COMPASS_ENABLE 1.
        let p = Params::fls_default();
        let (present, enabled, health) = sensor_masks(&p, &ground());
        assert!(
            present.contains(S::MAV_SYS_STATUS_GEOFENCE) && !enabled.contains(S::MAV_SYS_STATUS_GEOFENCE)
        );
        assert!(health.contains(S::MAV_SYS_STATUS_GEOFENCE), "no breach: MAVProxy's 'fence breach'");
        assert!(health.contains(S::MAV_SYS_STATUS_SENSOR_VISION_POSITION | S::MAV_SYS_STATUS_SENSOR_BATTERY));
        // ARMING_CHECK 0: the pre-arm bit is present but neither enabled nor healthy (ArduPilot).
        assert!(present.contains(S::MAV_SYS_STATUS_PREARM_CHECK));
        assert!(
            !enabled.contains(S::MAV_SYS_STATUS_PREARM_CHECK)
                && !health.contains(S::MAV_SYS_STATUS_PREARM_CHECK)
        );
        // Nothing enabled that is not present.
        assert!(present.contains(enabled), "{present:?} {enabled:?}");
        let s = sys_status(&p, &ground(), &full());
        assert_eq!((s.battery_remaining, s.current_battery, s.voltage_battery), (100, 0, 8390));
        assert_eq!(s.onboard_control_sensors_present_extended, MavSysStatusSensorExtended::empty());
        let half = BatteryReading { consumed_mah: 325.0, ..full() };
        assert_eq!(remaining_pct(&p, &half), 50);
        let b = battery_status(&p, &full(), 0.0);
        assert_eq!(b.fault_bitmask, MavBatteryFault::empty(), "a full pack has no deep-discharge fault");
        assert_eq!((b.battery_remaining, b.voltages[0], b.voltages[1]), (100, 8390, u16::MAX));
    }

    #[test]
    fn prearm_fence_and_battery_follow_their_parameters() {
        let mut p = Params::fls_default();
        p.set("ARMING_CHECK", 1.0);
        let (_, enabled, health) = sensor_masks(&p, &ground());
        assert!(
            enabled.contains(S::MAV_SYS_STATUS_PREARM_CHECK)
                && health.contains(S::MAV_SYS_STATUS_PREARM_CHECK)
        );
        let waiting = SensorInputs { prearm_ok: false, ..ground() };
        assert!(!sensor_masks(&p, &waiting).2.contains(S::MAV_SYS_STATUS_PREARM_CHECK));
        let armed = SensorInputs { armed: true, ..waiting };
        assert!(sensor_masks(&p, &armed).2.contains(S::MAV_SYS_STATUS_PREARM_CHECK), "healthy when armed");
        p.set("FENCE_ENABLE", 1.0);
        assert!(sensor_masks(&p, &ground()).1.contains(S::MAV_SYS_STATUS_GEOFENCE));
        assert!(sensor_masks(&p, &ground()).2.contains(S::MAV_SYS_STATUS_GEOFENCE));
        let breached = SensorInputs { fence_breached: true, ..ground() };
        assert!(!sensor_masks(&p, &breached).2.contains(S::MAV_SYS_STATUS_GEOFENCE), "a breach is unhealthy");
        p.set("FENCE_TYPE", 4.0);
        assert!(
            !sensor_masks(&p, &ground()).0.contains(S::MAV_SYS_STATUS_GEOFENCE),
            "a polygon never uploaded"
        );
        let failsafe = SensorInputs { battery_failsafe: true, ..ground() };
        assert!(!sensor_masks(&p, &failsafe).2.contains(S::MAV_SYS_STATUS_SENSOR_BATTERY));
        p.set("BATT_MONITOR", 3.0);
        assert_eq!(remaining_pct(&p, &full()), -1, "voltage only: no capacity count");
        assert_eq!(sys_status(&p, &ground(), &full()).current_battery, -1);
        let flying = SensorInputs { position_control_active: true, ..ground() };
        let (_, e, h) = sensor_masks(&p, &flying);
        assert!(
            e.contains(S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL)
                && h.contains(S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL)
        );
    }

    #[test]
    fn landed_state_as_arducopter() {
        let f = |landed, landing, taking_off| {
            extended_sys_state(Flight { landed, landing, taking_off }).landed_state
        };
        assert_eq!(f(true, false, true), MavLandedState::MAV_LANDED_STATE_ON_GROUND);
        assert_eq!(f(false, false, true), MavLandedState::MAV_LANDED_STATE_TAKEOFF);
        assert_eq!(f(false, true, false), MavLandedState::MAV_LANDED_STATE_LANDING);
        assert_eq!(f(false, false, false), MavLandedState::MAV_LANDED_STATE_IN_AIR);
    }
}
