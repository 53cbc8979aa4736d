//! An ArduCopter-style flight controller, driven by the parameter file.
//!
//! The cascade is ArduCopter 4.5's (`AC_PosControl`, `AC_AttitudeControl_Multi`,
//! `AP_MotorsMatrix`), reduced to what shapes a slow indoor flight:
//!
//! 1. **GUIDED targets** (position + velocity, optionally + acceleration) are fed to the
//!    **kinematic shaper** (`WPNAV_SPEED*`, `WPNAV_ACCEL*`, `PSC_JERK_*`), which produces the
//!    controller's target position, velocity and acceleration, and are then extrapolated by their own
//!    velocity and acceleration for the next loop — `ModeGuided::posvelaccel_control_run` →
//!    `AC_PosControl::input_pos_vel_accel_NE_m/_U_m` (advance the desired state, shape towards the
//!    command with its acceleration as feed-forward, advance the command). Without an acceleration
//!    feed-forward (the paper's FLS sends none) curves lag and swing outward.
//! 2. **Position P** (`PSC_POSXY_P`, `PSC_POSZ_P`, square-root limited) → **velocity PID**
//!    (`PSC_VELXY_*`, `PSC_VELZ_*`) plus the shaped velocity → acceleration target plus the shaped
//!    acceleration. Horizontal acceleration → lean angles (`ANGLE_MAX`), vertical → **acceleration
//!    PID** (`PSC_ACCZ_*`) around the hover throttle (`MOT_THST_HOVER`, learned in flight when
//!    `MOT_HOVER_LEARN` ≠ 0), low-passed at 2 Hz and boosted by 1/cos(tilt) (`ATC_ANGLE_BOOST`).
//! 3. **Attitude**: input shaping with time constant `ATC_INPUT_TC`, angle P (`ATC_ANG_*_P`) plus
//!    rate feed-forward (`ATC_RATE_FF_ENAB`) → **rate PID** (`ATC_RAT_*`, with its filters).
//! 4. **Mixer** for QUAD X with voltage compensation (`MOT_BAT_VOLT_MAX/MIN`) and the thrust
//!    curve (`MOT_THST_EXPO`, `MOT_SPIN_MIN/MAX`); `MOT_SPIN_ARM` on the ground.
//!
//! The geofence (ArduCopter's `AC_Fence`: maximum altitude and circle, pre-arm checks, breach)
//! is [`fence`]; `fls sim serve` checks it against the estimate and lands on a breach.
//!
//! Modes: disarmed; GUIDED (idle on the ground, take-off with the `TKOFF_SLEW_TIME` throttle ramp,
//! position + velocity targets with `GUID_TIMEOUT`); LAND (hold horizontal position, descend at
//! `LAND_SPEED`, detect touchdown as ArduCopter's land detector does, disarm).
//!
//! The controller sees only sensor data (gyro, accelerometer, the estimate of [`crate::estimator`],
//! battery voltage and current); the attitude it uses is the true one (ArduPilot's attitude
//! estimate is accurate to a fraction of a degree, far below the effects modelled here).

use fls_core::vehicle::FlightMode;
use nalgebra::{Point3, UnitQuaternion, Vector2, Vector3};

use crate::control::{
    limit_length, lowpass_alpha, shape_pos_vel_accel, shape_pos_vel_accel_2d, shape_vel_accel,
    sqrt_controller, sqrt_controller_2d, Pid, Pid2, PidGains, ShaperLimits,
};
use crate::estimator::{Estimator, EstimatorConfig};
use crate::params::Params;
use crate::physics::GRAVITY_MPS2;
use crate::SimError;

/// ArduCopter's land detector: all conditions must hold this long, s (`LAND_DETECTOR_TRIGGER_SEC`).
const LAND_DETECTOR_TRIGGER_S: f64 = 1.0;
/// Largest filtered acceleration for "not moving", m/s² (`LAND_DETECTOR_ACCEL_MAX`).
const LAND_DETECTOR_ACCEL_MAX_MPS2: f64 = 1.0;
/// Largest vertical speed for "landed", m/s (`LAND_DETECTOR_VEL_Z_MAX`, 1 m/s in ArduCopter).
const LAND_DETECTOR_VEL_Z_MAX_MPS: f64 = 1.0;
/// Throttle filter of the position-controlled modes, Hz (`POSCONTROL_THROTTLE_CUTOFF_FREQ_HZ`).
const THROTTLE_CUTOFF_HZ: f64 = 2.0;
/// Hover-throttle learning time constant, s (`AP_MOTORS_THST_HOVER_TC`).
const HOVER_LEARN_TC_S: f64 = 10.0;
/// Battery-voltage filter for the compensation, Hz (`AP_MOTORS_BATT_VOLT_FILT_HZ`).
const BATT_VOLT_FILT_HZ: f64 = 0.5;

mod cascade;
pub mod fence;
mod settings;

pub use settings::FcParams;

/// What the flight controller's sensors report in one loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorInput {
    /// Gyro, body FRD, rad/s.
    pub gyro_body_radps: Vector3<f64>,
    /// Accelerometer (specific force), body FRD, m/s².
    pub accel_body_mps2: Vector3<f64>,
    /// Attitude (body → NED).
    pub attitude: UnitQuaternion<f64>,
    /// Battery voltage, V.
    pub battery_v: f64,
    /// Battery current, A.
    pub battery_a: f64,
    /// Pack resistance the battery monitor has learned, Ω (ArduPilot estimates it in flight).
    pub battery_resistance_ohm: f64,
}

/// GUIDED sub-modes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum GuidedSub {
    /// On the ground, motors at ground idle.
    Idle,
    /// Take-off to an altitude (up, m above the EKF origin); `throttle` is the ramp's present
    /// value while still on the ground.
    Takeoff { alt_up_m: f64, throttle: f64 },
    /// Position + velocity targets.
    PosVel,
}

/// A snapshot of the controller's internals (for logs and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FcTelemetry {
    /// Throttle demand before voltage compensation (ArduPilot's `get_throttle()`).
    pub throttle: f64,
    /// Learned hover throttle.
    pub thst_hover: f64,
    /// Shaped target position, NED, m.
    pub target_position_ned_m: Point3<f64>,
    /// Shaped target velocity, NED, m/s.
    pub target_velocity_ned_mps: Vector3<f64>,
    /// Commanded roll and pitch (after shaping), rad.
    pub target_roll_pitch_rad: Vector2<f64>,
    /// Land-detector verdict.
    pub land_complete: bool,
}

/// Seconds without a position fix after which the controller counts its position as lost.
pub const POSITION_LOST_S: f64 = 1.0;

/// The flight controller.
#[derive(Debug, Clone)]
pub struct FlightController {
    p: FcParams,
    dt_s: f64,
    mode: FlightMode,
    armed: bool,
    guided: GuidedSub,
    land_complete: bool,
    land_counter_s: f64,
    /// No position fix for [`POSITION_LOST_S`]: LAND flies level, without position control.
    position_lost: bool,
    estimator: Estimator,
    // Guided command (extrapolated each loop).
    cmd_pos_ned: Point3<f64>,
    cmd_vel_ned: Vector3<f64>,
    cmd_accel_ned: Vector3<f64>,
    last_cmd_s: f64,
    // Shaped targets: horizontal (NE) and vertical (up).
    pos_target_ne: Vector2<f64>,
    vel_desired_ne: Vector2<f64>,
    accel_desired_ne: Vector2<f64>,
    pos_target_up: f64,
    vel_desired_up: f64,
    accel_desired_up: f64,
    vel_pid_ne: Pid2,
    vel_pid_up: Pid,
    accel_pid_up: Pid,
    accel_limit_ne: Vector2<f64>,
    // Attitude.
    euler_target: Vector3<f64>,
    rate_pid: [Pid; 3],
    gyro_filt: Vector3<f64>,
    accel_up_filt: f64,
    accel_ned_land_filt: Vector3<f64>,
    throttle_in: f64,
    throttle_filt: f64,
    thst_hover: f64,
    batt_volt_filt: f64,
    limit_throttle_lower: bool,
    limit_throttle_upper: bool,
    time_s: f64,
}

/// The vertical acceleration PID's gains: `PSC_ACCZ_*`, with IMAX large enough to overpower the
/// hover throttle (as ArduPilot keeps it).
fn accel_z_gains(p: &FcParams) -> PidGains {
    PidGains { imax: p.accel_z.imax.max(p.thst_hover), ..p.accel_z }
}

/// The heading the FLS holds, rad: north (the original controller commands yaw 0).
const YAW_TARGET_RAD: f64 = 0.0;

/// ArduCopter's STABILIZE, the mode it boots in, as the controller reports it once armed there
/// (disarmed, the boot mode is [`FlightMode::Disarmed`]: no mode chosen yet). Not flown: on the
/// ground the motors idle; a take-off needs GUIDED.
pub const STABILIZE: FlightMode = FlightMode::Other("STABILIZE");

impl FlightController {
    /// A disarmed controller at the NED origin.
    ///
    /// # Errors
    /// As [`FcParams::from_params`] and [`EstimatorConfig::from_params`].
    pub fn new(params: &Params) -> Result<Self, SimError> {
        let p = FcParams::from_params(params)?;
        let dt_s = 1.0 / p.loop_rate_hz;
        let estimator = Estimator::new(EstimatorConfig::from_params(params)?, dt_s);
        let accel_pid_up = Pid::new(accel_z_gains(&p));
        Ok(Self {
            vel_pid_ne: Pid2::new(p.vel_xy),
            vel_pid_up: Pid::new(p.vel_z),
            accel_pid_up,
            rate_pid: [Pid::new(p.rate[0]), Pid::new(p.rate[1]), Pid::new(p.rate[2])],
            thst_hover: p.thst_hover,
            p,
            dt_s,
            mode: FlightMode::Disarmed,
            armed: false,
            guided: GuidedSub::Idle,
            land_complete: true,
            position_lost: false,
            land_counter_s: 0.0,
            estimator,
            cmd_pos_ned: Point3::origin(),
            cmd_vel_ned: Vector3::zeros(),
            cmd_accel_ned: Vector3::zeros(),
            last_cmd_s: f64::NEG_INFINITY,
            pos_target_ne: Vector2::zeros(),
            vel_desired_ne: Vector2::zeros(),
            accel_desired_ne: Vector2::zeros(),
            pos_target_up: 0.0,
            vel_desired_up: 0.0,
            accel_desired_up: 0.0,
            accel_limit_ne: Vector2::zeros(),
            euler_target: Vector3::zeros(),
            gyro_filt: Vector3::zeros(),
            accel_up_filt: 0.0,
            accel_ned_land_filt: Vector3::zeros(),
            throttle_in: 0.0,
            throttle_filt: 0.0,
            batt_volt_filt: 1.0,
            limit_throttle_lower: false,
            limit_throttle_upper: false,
            time_s: 0.0,
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &FcParams {
        &self.p
    }

    /// Takes changed parameters at once, as ArduCopter takes a PARAM_SET of its controller
    /// gains: the position, velocity, acceleration and rate PIDs, the shaping and the limits. The
    /// loop rate, the estimator's settings and the learned hover throttle keep their start-up
    /// values (ArduCopter reads the first two at boot). The PIDs keep their integrators.
    ///
    /// # Errors
    /// As [`FcParams::from_params`]; nothing changes then.
    pub fn retune(&mut self, params: &Params) -> Result<(), SimError> {
        let mut p = FcParams::from_params(params)?;
        p.loop_rate_hz = self.p.loop_rate_hz;
        self.vel_pid_ne.gains = p.vel_xy;
        self.vel_pid_up.gains = p.vel_z;
        self.accel_pid_up.gains = accel_z_gains(&p);
        for (pid, gains) in self.rate_pid.iter_mut().zip(p.rate) {
            pid.gains = gains;
        }
        self.p = p;
        Ok(())
    }

    /// Loop period, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The selected mode (`Disarmed` before a mode is chosen and after a landing disarms).
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// Armed flag.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The land detector's verdict (true on the ground).
    pub fn land_complete(&self) -> bool {
        self.land_complete
    }

    /// The estimator.
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// Whether a take-off is in progress.
    pub fn taking_off(&self) -> bool {
        matches!(self.guided, GuidedSub::Takeoff { .. })
    }

    /// Internals for logs and tests.
    pub fn telemetry(&self) -> FcTelemetry {
        FcTelemetry {
            throttle: self.throttle_filt,
            thst_hover: self.thst_hover,
            target_position_ned_m: Point3::new(
                self.pos_target_ne.x,
                self.pos_target_ne.y,
                -self.pos_target_up,
            ),
            target_velocity_ned_mps: Vector3::new(
                self.vel_desired_ne.x,
                self.vel_desired_ne.y,
                -self.vel_desired_up,
            ),
            target_roll_pitch_rad: Vector2::new(self.euler_target.x, self.euler_target.y),
            land_complete: self.land_complete,
        }
    }

    /// Selects a mode. `Disarmed` disarms (refused in flight); `Other` modes are not simulated.
    ///
    /// # Errors
    /// [`SimError::CommandRejected`].
    pub fn set_mode(&mut self, mode: FlightMode) -> Result<(), SimError> {
        match mode {
            FlightMode::Guided => {
                if self.mode != FlightMode::Guided {
                    self.mode = FlightMode::Guided;
                    self.enter_guided_hold();
                }
                Ok(())
            }
            FlightMode::Land => {
                self.start_land();
                Ok(())
            }
            FlightMode::Disarmed => {
                if self.armed && !self.land_complete {
                    return Err(SimError::CommandRejected {
                        command: "set_mode",
                        reason: "cannot disarm in flight".into(),
                    });
                }
                self.disarm();
                Ok(())
            }
            // STABILIZE on the ground only: in the air it would need a pilot's sticks.
            STABILIZE if self.land_complete && !self.taking_off() => {
                self.mode = if self.armed { STABILIZE } else { FlightMode::Disarmed };
                self.guided = GuidedSub::Idle;
                Ok(())
            }
            FlightMode::Other(name) => Err(SimError::CommandRejected {
                command: "set_mode",
                reason: format!(
                    "mode {name} is not simulated (GUIDED and LAND are, STABILIZE on the ground)"
                ),
            }),
        }
    }

    /// Arms. `estimate_healthy` is the vehicle's verdict on the position estimate.
    ///
    /// ArduCopter arms in GUIDED and in STABILIZE, the mode it boots in (`Disarmed` here: no mode
    /// chosen yet); armed from there the controller is in STABILIZE ([`STABILIZE`]): motors at
    /// MOT_SPIN_ARM on the ground, no take-off until a mode that takes off is chosen (as a ground
    /// station's take-off does: GUIDED, then MAV_CMD_NAV_TAKEOFF).
    ///
    /// # Errors
    /// [`SimError::CommandRejected`] in another mode or without a healthy estimate.
    pub fn arm(&mut self, estimate_healthy: bool) -> Result<(), SimError> {
        if self.armed {
            return Ok(());
        }
        if !matches!(self.mode, FlightMode::Guided | FlightMode::Disarmed) {
            return Err(SimError::CommandRejected {
                command: "arm",
                reason: format!("mode {} cannot arm (GUIDED and STABILIZE can)", self.mode.name()),
            });
        }
        if !estimate_healthy {
            return Err(SimError::CommandRejected {
                command: "arm",
                reason: "position estimate not healthy (no recent external position)".into(),
            });
        }
        if self.mode == FlightMode::Disarmed {
            self.mode = STABILIZE;
        }
        self.armed = true;
        self.land_complete = true;
        self.guided = GuidedSub::Idle;
        Ok(())
    }

    /// Starts a take-off to `altitude_m` above the current position.
    ///
    /// # Errors
    /// [`SimError::CommandRejected`] unless armed, in GUIDED and on the ground.
    pub fn takeoff(&mut self, altitude_m: f64) -> Result<(), SimError> {
        if !(altitude_m.is_finite() && altitude_m > 0.0) {
            return Err(SimError::OutOfRange {
                field: "altitude_m".into(),
                value: altitude_m,
                bound: "must be finite and > 0".into(),
            });
        }
        if !self.armed {
            return Err(SimError::CommandRejected { command: "takeoff", reason: "not armed".into() });
        }
        if self.mode != FlightMode::Guided {
            // ArduCopter's Mode::do_user_takeoff refuses in a mode without a user take-off
            // (STABILIZE has none: ArduCopter/mode.h `has_user_takeoff`).
            return Err(SimError::CommandRejected {
                command: "takeoff",
                reason: format!("mode {} has no take-off; take-off needs GUIDED", self.mode.name()),
            });
        }
        if !self.land_complete {
            return Err(SimError::CommandRejected { command: "takeoff", reason: "already flying".into() });
        }
        let est = self.estimator.position_ned_m();
        self.guided = GuidedSub::Takeoff { alt_up_m: -est.z + altitude_m, throttle: 0.0 };
        Ok(())
    }

    /// A GUIDED position + velocity + acceleration target (NED; zero acceleration for a position +
    /// velocity target, as ArduCopter zeroes the fields a type mask ignores). Ignored unless flying
    /// in GUIDED, as ArduCopter ignores targets while landed.
    pub fn set_target(
        &mut self,
        position_ned_m: Point3<f64>,
        velocity_ned_mps: Vector3<f64>,
        accel_ned_mps2: Vector3<f64>,
    ) {
        if self.mode != FlightMode::Guided || !self.armed || self.land_complete {
            return;
        }
        if self.guided != GuidedSub::PosVel {
            self.guided = GuidedSub::PosVel;
        }
        self.cmd_pos_ned = position_ned_m;
        self.cmd_vel_ned = velocity_ned_mps;
        self.cmd_accel_ned = accel_ned_mps2;
        self.last_cmd_s = self.time_s;
    }

    /// Hands a fix of the external position source (arrived now) to the estimator.
    pub fn fuse_position(&mut self, position_ned_m: &Point3<f64>) -> bool {
        self.estimator.fuse(position_ned_m, self.time_s)
    }

    /// Fuses a height fix (NED z, m) alone: the rangefinder while there is no full fix.
    pub fn fuse_height(&mut self, z_ned_m: f64) -> bool {
        self.estimator.fuse_height(z_ned_m, self.time_s)
    }

    fn disarm(&mut self) {
        self.armed = false;
        self.mode = FlightMode::Disarmed;
        self.guided = GuidedSub::Idle;
        self.land_complete = true;
    }

    fn start_land(&mut self) {
        self.mode = FlightMode::Land;
        if !self.armed || self.land_complete {
            // LAND on the ground disarms at once.
            if self.armed {
                self.disarm();
                self.mode = FlightMode::Land;
            }
            return;
        }
        // A take-off in progress ends: LAND takes over (ArduCopter's mode change stops the
        // take-off), so the land detector, which waits while taking off, can declare touchdown.
        if self.taking_off() {
            self.guided = GuidedSub::PosVel;
        }
        // Hold the horizontal position where the shaped target is.
        self.cmd_pos_ned = Point3::new(self.pos_target_ne.x, self.pos_target_ne.y, -self.pos_target_up);
        self.cmd_vel_ned = Vector3::zeros();
        self.cmd_accel_ned = Vector3::zeros();
    }

    fn enter_guided_hold(&mut self) {
        if self.armed && !self.land_complete {
            self.guided = GuidedSub::PosVel;
            self.cmd_pos_ned = Point3::new(self.pos_target_ne.x, self.pos_target_ne.y, -self.pos_target_up);
            self.cmd_vel_ned = Vector3::zeros();
            self.cmd_accel_ned = Vector3::zeros();
            self.last_cmd_s = self.time_s;
        } else {
            self.guided = GuidedSub::Idle;
        }
    }

    /// Resets the position controller's targets to the estimate (ArduPilot's `init_*_controller`).
    fn init_position_controller(&mut self) {
        let p = self.estimator.position_ned_m();
        let v = self.estimator.velocity_ned_mps();
        self.pos_target_ne = Vector2::new(p.x, p.y);
        self.vel_desired_ne = Vector2::new(v.x, v.y);
        self.accel_desired_ne = Vector2::zeros();
        self.pos_target_up = -p.z;
        self.vel_desired_up = -v.z;
        self.accel_desired_up = 0.0;
        self.vel_pid_ne.reset();
        self.vel_pid_up.reset();
        self.accel_pid_up.reset();
        self.accel_pid_up.set_integrator(self.throttle_in - self.thst_hover);
    }

    fn relax_attitude(&mut self) {
        self.euler_target = Vector3::new(0.0, 0.0, self.euler_target.z);
        for pid in &mut self.rate_pid {
            pid.reset();
        }
    }

    /// Tells the controller whether its estimate still has position fixes: without them for
    /// [`POSITION_LOST_S`], LAND descends level with no horizontal position control, as
    /// ArduCopter's LAND does without a position estimate (`mode_land.cpp`: `nogps_run`, the
    /// pilot's lean only, and there is no pilot here), instead of chasing a dead-reckoned position.
    pub fn set_position_lost(&mut self, lost: bool) {
        self.position_lost = lost;
    }

    /// One loop: estimator, mode logic, cascade, mixer. Returns the four actuator outputs (0–1),
    /// or `None` when disarmed (motors unpowered).
    pub fn update(&mut self, sensors: &SensorInput) -> Option<[f64; 4]> {
        let dt = self.dt_s;
        self.time_s += dt;
        let p = self.p.clone();
        self.read_sensors(sensors, &p);

        if !self.armed {
            self.throttle_in = 0.0;
            self.throttle_filt = 0.0;
            self.init_position_controller();
            self.relax_attitude();
            return None;
        }

        let est_p = self.estimator.position_ned_m();
        let est_v = self.estimator.velocity_ned_mps();
        let (_, _, yaw_now) = sensors.attitude.euler_angles();

        // Which vertical/horizontal inputs this loop.
        let flying = match (self.mode, self.guided) {
            (FlightMode::Land, _) => !self.land_complete,
            (FlightMode::Guided, GuidedSub::PosVel) => !self.land_complete,
            (FlightMode::Guided, GuidedSub::Takeoff { .. }) => true,
            _ => false,
        };
        if !flying {
            // Ground idle: MOT_SPIN_ARM, controllers relaxed.
            self.throttle_in = 0.0;
            self.throttle_filt = 0.0;
            self.init_position_controller();
            self.relax_attitude();
            self.euler_target.z = yaw_now;
            return Some([p.spin_arm; 4]);
        }
        if let Some(out) = self.takeoff_ramp(&p, &est_p, &est_v, yaw_now) {
            return Some(out);
        }

        let vertical_velocity_only = self.position_inputs(&p);
        self.shape_targets(&p, vertical_velocity_only);
        let (roll_des, pitch_des) = self.horizontal_lean(&p, &est_p, &est_v);
        let (alt, climb) = self.vertical_throttle(&p, &est_p, &est_v, vertical_velocity_only, sensors);
        let rpy = self.attitude_rates(&p, roll_des, pitch_des, sensors);
        let out = self.mix(self.throttle_filt, rpy);
        if self.land_detected(alt, climb) && self.mode == FlightMode::Land {
            self.disarm();
            return None;
        }
        Some(out)
    }

    /// QUAD X mixer with voltage compensation and the thrust curve (`AP_MotorsMatrix`).
    fn mix(&mut self, throttle: f64, rpy: Vector3<f64>) -> [f64; 4] {
        let p = &self.p;
        let e = p.thst_expo;
        let v = if p.batt_volt_max_v > 0.0 { self.batt_volt_filt } else { 1.0 };
        let lift_max = v * (1.0 - e) + e * v * v;
        let comp = 1.0 / lift_max.max(0.1);
        let thr = throttle * comp;
        // Roll, pitch factors of QUAD X normalised to ±0.5, yaw ±0.5 (ArduPilot's normalisation).
        const ROLL: [f64; 4] = [-0.5, 0.5, 0.5, -0.5];
        const PITCH: [f64; 4] = [0.5, -0.5, 0.5, -0.5];
        const YAW: [f64; 4] = [0.5, 0.5, -0.5, -0.5];
        let mut rp = [0.0; 4];
        for i in 0..4 {
            rp[i] = comp * (rpy.x * ROLL[i] + rpy.y * PITCH[i]);
        }
        let (lo, hi) = rp.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let range = hi - lo;
        if range > 1.0 {
            for x in &mut rp {
                *x /= range;
            }
        }
        let range = range.min(1.0);
        let yaw_room = (1.0 - range).max(p.yaw_headroom.min(1.0));
        let yaw = (comp * rpy.z).clamp(-yaw_room, yaw_room);
        let mut rpy_out = [0.0; 4];
        for i in 0..4 {
            rpy_out[i] = rp[i] + yaw * YAW[i];
        }
        let (lo, hi) = rpy_out.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let thr_lo = (-lo).max(0.0);
        let thr_hi = (1.0 - hi).min(1.0);
        let thr_used = if thr_lo <= thr_hi { thr.clamp(thr_lo, thr_hi) } else { 0.5 * (thr_lo + thr_hi) };
        self.limit_throttle_lower = throttle <= 1e-6 || thr <= thr_lo + 1e-6;
        self.limit_throttle_upper = thr >= thr_hi - 1e-6;
        let mut out = [0.0; 4];
        for i in 0..4 {
            let thrust = (thr_used + rpy_out[i]).clamp(0.0, 1.0);
            // apply_thrust_curve_and_volt_scaling
            let ratio = if e > 0.0 {
                ((e - 1.0) + ((1.0 - e) * (1.0 - e) + 4.0 * e * lift_max * thrust).max(0.0).sqrt())
                    / (2.0 * e)
            } else {
                lift_max * thrust
            };
            let ratio = (ratio / v).clamp(0.0, 1.0);
            out[i] = p.spin_min + (p.spin_max - p.spin_min) * ratio;
        }
        out
    }
}

fn wrap_pi(a: f64) -> f64 {
    let mut x = a % std::f64::consts::TAU;
    if x > std::f64::consts::PI {
        x -= std::f64::consts::TAU;
    } else if x < -std::f64::consts::PI {
        x += std::f64::consts::TAU;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_of_the_fls_file() {
        let p = FcParams::from_params(&Params::fls_default()).unwrap();
        assert_eq!(p.loop_rate_hz, 400.0);
        assert_eq!(p.pos_xy_p, 1.5);
        assert!((p.accel_z.kp - 0.025).abs() < 1e-12);
        assert!((p.angle_max_rad - 30f64.to_radians()).abs() < 1e-12);
        assert_eq!(p.battery_cells, 2);
        assert!((p.land_speed_mps - 0.3).abs() < 1e-12);
    }

    #[test]
    fn a_retune_takes_the_gains_at_once_and_a_bad_value_changes_nothing() {
        let mut params = Params::fls_default();
        let mut fc = FlightController::new(&params).unwrap();
        params.set("PSC_POSXY_P", 2.0);
        params.set("PSC_VELXY_P", 6.0);
        params.set("SCHED_LOOP_RATE", 50.0);
        fc.retune(&params).unwrap();
        assert_eq!(fc.p.pos_xy_p, 2.0);
        assert_eq!(fc.vel_pid_ne.gains.kp, 6.0);
        assert_eq!(fc.p.loop_rate_hz, 400.0, "the loop rate is a boot-time parameter");
        assert_eq!(fc.dt_s(), 1.0 / 400.0);
        params.set("PSC_POSXY_P", -1.0);
        assert!(fc.retune(&params).unwrap_err().to_string().contains("PSC_POSXY_P"));
        assert_eq!(fc.p.pos_xy_p, 2.0);
    }

    #[test]
    fn arming_rules() {
        let mut fc = FlightController::new(&Params::fls_default()).unwrap();
        // ArduCopter arms in STABILIZE, its boot mode, but does not take off there.
        assert!(fc.arm(false).is_err());
        fc.arm(true).unwrap();
        assert_eq!(fc.mode(), STABILIZE);
        assert!(fc.armed());
        assert!(fc.takeoff(1.0).unwrap_err().to_string().contains("take-off needs GUIDED"));
        fc.set_mode(STABILIZE).unwrap();
        assert_eq!(fc.mode(), STABILIZE, "STABILIZE again, on the ground");
        fc.set_mode(FlightMode::Guided).unwrap();
        fc.takeoff(1.0).unwrap();
        assert!(fc.taking_off());
        assert!(fc.set_mode(STABILIZE).is_err(), "STABILIZE is not flown");
        let mut fc = FlightController::new(&Params::fls_default()).unwrap();
        fc.set_mode(FlightMode::Guided).unwrap();
        assert!(fc.arm(false).is_err());
        assert!(fc.takeoff(1.0).is_err());
        fc.arm(true).unwrap();
        fc.takeoff(1.0).unwrap();
        assert!(fc.set_mode(FlightMode::Other("ACRO")).is_err());
    }
}
