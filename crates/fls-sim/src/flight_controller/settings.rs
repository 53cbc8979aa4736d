//! The flight controller's settings ([`FcParams`]), read from an ArduPilot parameter file with
//! the units converted to SI.

use fls_core::params::positive;
use nalgebra::Vector3;

use crate::control::PidGains;
use crate::params::Params;
use crate::SimError;

/// The controller's settings, read from the parameter file (units converted to SI).
#[derive(Debug, Clone, PartialEq)]
pub struct FcParams {
    /// Main loop rate, Hz (`SCHED_LOOP_RATE`).
    pub loop_rate_hz: f64,
    /// Horizontal position P, 1/s (`PSC_POSXY_P`).
    pub pos_xy_p: f64,
    /// Vertical position P, 1/s (`PSC_POSZ_P`).
    pub pos_z_p: f64,
    /// Horizontal velocity PID (`PSC_VELXY_*`; `IMAX` in m/s²).
    pub vel_xy: PidGains,
    /// Vertical velocity PID (`PSC_VELZ_*`).
    pub vel_z: PidGains,
    /// Vertical acceleration PID in throttle per m/s² (`PSC_ACCZ_*` × 0.1, `IMAX` × 0.001).
    pub accel_z: PidGains,
    /// Lean-angle limit, rad (`PSC_ANGLE_MAX` when set, else `ANGLE_MAX`).
    pub angle_max_rad: f64,
    /// Angle P gains roll, pitch, yaw, 1/s (`ATC_ANG_RLL_P`, `ATC_ANG_PIT_P`, `ATC_ANG_YAW_P`).
    pub ang_p: Vector3<f64>,
    /// Attitude input time constant, s (`ATC_INPUT_TC`).
    pub input_tc_s: f64,
    /// Rate feed-forward enabled (`ATC_RATE_FF_ENAB`).
    pub rate_ff_enabled: bool,
    /// Rate PIDs roll, pitch, yaw (`ATC_RAT_*`).
    pub rate: [PidGains; 3],
    /// Largest yaw slew, rad/s (`ATC_SLEW_YAW`).
    pub yaw_slew_radps: f64,
    /// Angle boost (`ATC_ANGLE_BOOST`).
    pub angle_boost: bool,
    /// Hover throttle (`MOT_THST_HOVER`).
    pub thst_hover: f64,
    /// Learn the hover throttle in flight (`MOT_HOVER_LEARN` ≠ 0).
    pub hover_learn: bool,
    /// Thrust-curve exponent (`MOT_THST_EXPO`).
    pub thst_expo: f64,
    /// Actuator output when armed on the ground (`MOT_SPIN_ARM`).
    pub spin_arm: f64,
    /// Lowest flying actuator output (`MOT_SPIN_MIN`).
    pub spin_min: f64,
    /// Highest actuator output (`MOT_SPIN_MAX`).
    pub spin_max: f64,
    /// Voltage compensation range, V (`MOT_BAT_VOLT_MAX`, `MOT_BAT_VOLT_MIN`; 0 = off).
    pub batt_volt_max_v: f64,
    /// See `batt_volt_max_v`.
    pub batt_volt_min_v: f64,
    /// Yaw headroom kept by the mixer, fraction (`MOT_YAW_HEADROOM` / 1000).
    pub yaw_headroom: f64,
    /// Horizontal speed limit, m/s (`WPNAV_SPEED`).
    pub speed_xy_mps: f64,
    /// Climb-rate limit, m/s (`WPNAV_SPEED_UP`).
    pub speed_up_mps: f64,
    /// Descent-rate limit, m/s (`WPNAV_SPEED_DN`).
    pub speed_down_mps: f64,
    /// Horizontal acceleration limit, m/s² (`WPNAV_ACCEL`).
    pub accel_xy_mps2: f64,
    /// Vertical acceleration limit, m/s² (`WPNAV_ACCEL_Z`).
    pub accel_z_mps2: f64,
    /// Horizontal jerk limit, m/s³ (`PSC_JERK_XY`).
    pub jerk_xy_mps3: f64,
    /// Vertical jerk limit, m/s³ (`PSC_JERK_Z`).
    pub jerk_z_mps3: f64,
    /// Final descent speed, m/s (`LAND_SPEED`).
    pub land_speed_mps: f64,
    /// GUIDED velocity timeout, s (`GUID_TIMEOUT`).
    pub guid_timeout_s: f64,
    /// Take-off throttle ramp time, s (`TKOFF_SLEW_TIME`).
    pub takeoff_slew_s: f64,
    /// Take-off throttle limit (`TKOFF_THR_MAX`).
    pub takeoff_thr_max: f64,
    /// Battery cells (`OSD_CELL_COUNT` when > 0, else 2 — DESIGN §5).
    pub battery_cells: u32,
}

fn pid_from(params: &Params, prefix: &str, scale: f64, imax_scale: f64) -> PidGains {
    let g = |s: &str| params.get(&format!("{prefix}_{s}")).unwrap_or(0.0);
    PidGains {
        kp: g("P") * scale,
        ki: g("I") * scale,
        kd: g("D") * scale,
        ff: g("FF") * scale,
        imax: g("IMAX") * imax_scale,
        filt_t_hz: g("FLTT"),
        filt_e_hz: g("FLTE"),
        filt_d_hz: g("FLTD"),
    }
}

impl FcParams {
    /// Reads and converts the parameters.
    ///
    /// # Errors
    /// [`SimError::ParamMissing`] for a gain the cascade cannot do without, [`SimError::OutOfRange`]
    /// for values the model cannot fly (e.g. a non-positive loop rate or hover throttle).
    pub fn from_params(p: &Params) -> Result<Self, SimError> {
        let req = |n: &str| p.require(n);
        let opt = |n: &str, d: f64| p.get(n).unwrap_or(d);
        // The motion envelope (lean limit, WPNAV speeds, GUID_TIMEOUT) is read once, by fls-core,
        // for the simulator and `fls fly` alike.
        let motion = fls_core::params::MotionLimits::from_params(p)?;
        let cells = match p.get("OSD_CELL_COUNT") {
            Some(c) if c >= 1.0 => c.round() as u32,
            _ => 2,
        };
        let mut vel_xy = pid_from(p, "PSC_VELXY", 1.0, 0.01);
        vel_xy.kp = req("PSC_VELXY_P")?;
        let mut vel_z = pid_from(p, "PSC_VELZ", 1.0, 0.01);
        vel_z.kp = req("PSC_VELZ_P")?;
        // PSC_ACCZ works in cm/s² in and throttle × 1000 out.
        let mut accel_z = pid_from(p, "PSC_ACCZ", 0.1, 0.001);
        accel_z.kp = req("PSC_ACCZ_P")? * 0.1;
        accel_z.ki = req("PSC_ACCZ_I")? * 0.1;
        let rate = [
            pid_from(p, "ATC_RAT_RLL", 1.0, 1.0),
            pid_from(p, "ATC_RAT_PIT", 1.0, 1.0),
            pid_from(p, "ATC_RAT_YAW", 1.0, 1.0),
        ];
        for (name, g) in ["ATC_RAT_RLL_P", "ATC_RAT_PIT_P", "ATC_RAT_YAW_P"].iter().zip(&rate) {
            positive(name, g.kp)?;
        }
        let volt_max = opt("MOT_BAT_VOLT_MAX", 0.0);
        let volt_min = opt("MOT_BAT_VOLT_MIN", 0.0);
        let thst_hover = req("MOT_THST_HOVER")?;
        if !(0.05..=0.9).contains(&thst_hover) {
            return Err(SimError::OutOfRange {
                field: "MOT_THST_HOVER".into(),
                value: thst_hover,
                bound: "must be in [0.05, 0.9]".into(),
            });
        }
        Ok(Self {
            loop_rate_hz: positive("SCHED_LOOP_RATE", opt("SCHED_LOOP_RATE", 400.0))?,
            pos_xy_p: positive("PSC_POSXY_P", req("PSC_POSXY_P")?)?,
            pos_z_p: positive("PSC_POSZ_P", req("PSC_POSZ_P")?)?,
            vel_xy,
            vel_z,
            accel_z,
            angle_max_rad: motion.max_lean_rad,
            ang_p: Vector3::new(
                positive("ATC_ANG_RLL_P", req("ATC_ANG_RLL_P")?)?,
                positive("ATC_ANG_PIT_P", req("ATC_ANG_PIT_P")?)?,
                positive("ATC_ANG_YAW_P", req("ATC_ANG_YAW_P")?)?,
            ),
            input_tc_s: opt("ATC_INPUT_TC", 0.15).max(0.01),
            rate_ff_enabled: opt("ATC_RATE_FF_ENAB", 1.0) != 0.0,
            rate,
            yaw_slew_radps: (opt("ATC_SLEW_YAW", 6000.0) / 100.0).to_radians(),
            angle_boost: opt("ATC_ANGLE_BOOST", 1.0) != 0.0,
            thst_hover,
            hover_learn: opt("MOT_HOVER_LEARN", 2.0) != 0.0,
            thst_expo: opt("MOT_THST_EXPO", 0.65).clamp(0.0, 1.0),
            spin_arm: opt("MOT_SPIN_ARM", 0.10),
            spin_min: opt("MOT_SPIN_MIN", 0.15),
            spin_max: opt("MOT_SPIN_MAX", 0.95),
            batt_volt_max_v: volt_max,
            batt_volt_min_v: volt_min,
            yaw_headroom: opt("MOT_YAW_HEADROOM", 200.0) / 1000.0,
            speed_xy_mps: motion.max_horizontal_speed_mps,
            speed_up_mps: motion.max_climb_mps,
            speed_down_mps: motion.max_descent_mps,
            // The shaper takes WPNAV_ACCEL as set (the motion limit is also capped by the lean).
            accel_xy_mps2: positive("WPNAV_ACCEL", opt("WPNAV_ACCEL", 250.0) / 100.0)?,
            accel_z_mps2: motion.max_vertical_accel_mps2,
            jerk_xy_mps3: positive("PSC_JERK_XY", opt("PSC_JERK_XY", 5.0))?,
            jerk_z_mps3: positive("PSC_JERK_Z", opt("PSC_JERK_Z", 5.0))?,
            land_speed_mps: positive("LAND_SPEED", opt("LAND_SPEED", 50.0) / 100.0)?,
            guid_timeout_s: motion.guided_timeout_s,
            takeoff_slew_s: opt("TKOFF_SLEW_TIME", 2.0).max(0.0),
            takeoff_thr_max: opt("TKOFF_THR_MAX", 0.9).clamp(0.1, 1.0),
            battery_cells: cells,
        })
    }
}
