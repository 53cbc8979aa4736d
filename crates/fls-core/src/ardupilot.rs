//! ArduPilot's vocabulary as fls speaks it, in one place for both sides of the link — `fls fly`
//! (fls-offboard) commanding a flight controller, and `fls sim serve` (fls-sim) answering as one:
//! ArduCopter's mode numbers, the EKF status flags, the position-target type masks and the rate at
//! which telemetry is requested. Plain numbers, so this crate needs no MAVLink dialect; the crates
//! that have one check these against its constants in their tests.

/// ArduCopter's STABILIZE mode (what it boots in).
pub const COPTER_MODE_STABILIZE: u32 = 0;
/// ArduCopter's GUIDED mode: setpoints from the companion computer.
pub const COPTER_MODE_GUIDED: u32 = 4;
/// ArduCopter's LAND mode.
pub const COPTER_MODE_LAND: u32 = 9;

/// The name of an ArduCopter custom mode (<https://ardupilot.org/copter/docs/parameters.html#fltmode1>).
pub fn copter_mode_name(custom_mode: u32) -> &'static str {
    match custom_mode {
        0 => "STABILIZE",
        1 => "ACRO",
        2 => "ALT_HOLD",
        3 => "AUTO",
        4 => "GUIDED",
        5 => "LOITER",
        6 => "RTL",
        7 => "CIRCLE",
        9 => "LAND",
        11 => "DRIFT",
        13 => "SPORT",
        16 => "POSHOLD",
        17 => "BRAKE",
        18 => "THROW",
        20 => "GUIDED_NOGPS",
        21 => "SMART_RTL",
        _ => "UNKNOWN",
    }
}

/// EKF_STATUS_REPORT bits (`EKF_STATUS_FLAGS`): attitude.
pub const EKF_ATTITUDE: u16 = 0x0001;
/// Horizontal velocity.
pub const EKF_VELOCITY_HORIZ: u16 = 0x0002;
/// Vertical velocity.
pub const EKF_VELOCITY_VERT: u16 = 0x0004;
/// Relative horizontal position.
pub const EKF_POS_HORIZ_REL: u16 = 0x0008;
/// Absolute horizontal position.
pub const EKF_POS_HORIZ_ABS: u16 = 0x0010;
/// Absolute vertical position.
pub const EKF_POS_VERT_ABS: u16 = 0x0020;
/// Constant-position mode (no position source).
pub const EKF_CONST_POS_MODE: u16 = 0x0080;
/// Predicted relative horizontal position.
pub const EKF_PRED_POS_HORIZ_REL: u16 = 0x0100;
/// Predicted absolute horizontal position.
pub const EKF_PRED_POS_HORIZ_ABS: u16 = 0x0200;
/// Not initialised.
pub const EKF_UNINITIALIZED: u16 = 0x0400;

/// The flags `fls fly` waits for before arming (0x003f): attitude, both velocities, relative and
/// absolute horizontal position, absolute vertical position — a subset of what a healthy
/// ExternalNav EKF reports.
pub const EKF_FLAGS_REQUIRED: u16 = EKF_ATTITUDE
    | EKF_VELOCITY_HORIZ
    | EKF_VELOCITY_VERT
    | EKF_POS_HORIZ_REL
    | EKF_POS_HORIZ_ABS
    | EKF_POS_VERT_ABS;
/// What a healthy ExternalNav EKF reports (ArduCopter SITL: 0x033f): the required flags and the
/// two predicted-position ones; `fls sim serve` reports this.
pub const EKF_FLAGS_EXTERNAL_NAV: u16 = EKF_FLAGS_REQUIRED | EKF_PRED_POS_HORIZ_REL | EKF_PRED_POS_HORIZ_ABS;
/// Aligned without a position source, in constant-position mode (SITL: 0x00a7).
pub const EKF_FLAGS_CONST_POS: u16 =
    EKF_ATTITUDE | EKF_VELOCITY_HORIZ | EKF_VELOCITY_VERT | EKF_POS_VERT_ABS | EKF_CONST_POS_MODE;

/// SET_POSITION_TARGET_LOCAL_NED type mask of the reference controller, 0b100111000000 = 2496:
/// position and velocity used, acceleration and yaw rate ignored, yaw commanded (DESIGN §5).
pub const TYPE_MASK_POS_VEL_YAW: u16 = 0b1001_1100_0000;
/// The same with the acceleration feed-forward used, 0b100000000000 = 2048.
pub const TYPE_MASK_POS_VEL_ACCEL_YAW: u16 = 0b1000_0000_0000;

/// Type-mask bits that make ArduCopter ignore the position (x, y, z).
pub const TYPE_MASK_IGNORE_POSITION: u16 = 0b111;
/// … the velocity (vx, vy, vz).
pub const TYPE_MASK_IGNORE_VELOCITY: u16 = 0b11_1000;
/// … the acceleration (afx, afy, afz).
pub const TYPE_MASK_IGNORE_ACCELERATION: u16 = 0b1_1100_0000;

/// The rate `fls fly` asks LOCAL_POSITION_NED and ATTITUDE at (MAV_CMD_SET_MESSAGE_INTERVAL), Hz.
pub const TELEMETRY_RATE_HZ: f64 = 50.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flags_fly_waits_for_are_among_those_a_healthy_ekf_reports() {
        assert_eq!(EKF_FLAGS_REQUIRED, 0x003f);
        assert_eq!(EKF_FLAGS_EXTERNAL_NAV, 0x033f);
        assert_eq!(EKF_FLAGS_CONST_POS, 0x00a7);
        assert_eq!(EKF_FLAGS_EXTERNAL_NAV & EKF_FLAGS_REQUIRED, EKF_FLAGS_REQUIRED);
        assert_ne!(EKF_FLAGS_CONST_POS & EKF_FLAGS_REQUIRED, EKF_FLAGS_REQUIRED);
        assert_eq!(copter_mode_name(COPTER_MODE_GUIDED), "GUIDED");
        assert_eq!(copter_mode_name(COPTER_MODE_LAND), "LAND");
        assert_eq!(TYPE_MASK_POS_VEL_YAW, 2496);
        for mask in [TYPE_MASK_POS_VEL_YAW, TYPE_MASK_POS_VEL_ACCEL_YAW] {
            assert_eq!(mask & (TYPE_MASK_IGNORE_POSITION | TYPE_MASK_IGNORE_VELOCITY), 0);
        }
        assert_eq!(TYPE_MASK_POS_VEL_YAW & TYPE_MASK_IGNORE_ACCELERATION, TYPE_MASK_IGNORE_ACCELERATION);
        assert_eq!(TYPE_MASK_POS_VEL_ACCEL_YAW & TYPE_MASK_IGNORE_ACCELERATION, 0);
    }
}
