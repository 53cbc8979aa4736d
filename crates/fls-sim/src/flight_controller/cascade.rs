//! The stages of one [`FlightController::update`](super::FlightController::update) loop, in
//! order: sensors into the estimator, the take-off ramp, the position controller's inputs, the
//! kinematic shaping, the horizontal and vertical loops, the attitude and rate loops, the land
//! detector. The mode logic and the mixer are `super`'s.

use nalgebra::{Point3, UnitQuaternion, Vector2, Vector3};

use super::*;

impl FlightController {
    /// Sensors: gyro filter (INS_GYRO_FILTER, 1st order here), earth-frame acceleration into the
    /// estimator, and the battery voltage for the thrust compensation.
    pub(super) fn read_sensors(&mut self, sensors: &SensorInput, p: &FcParams) {
        let dt = self.dt_s;
        self.gyro_filt += (sensors.gyro_body_radps - self.gyro_filt) * lowpass_alpha(dt, 100.0);
        let accel_ned = sensors.attitude * sensors.accel_body_mps2 + Vector3::new(0.0, 0.0, GRAVITY_MPS2);
        self.accel_up_filt += (-accel_ned.z - self.accel_up_filt) * lowpass_alpha(dt, 10.0);
        self.accel_ned_land_filt += (accel_ned - self.accel_ned_land_filt) * lowpass_alpha(dt, 1.0);
        self.estimator.predict(&accel_ned, self.land_complete);

        // Battery voltage for the compensation: a resting-voltage estimate (ArduPilot's
        // `voltage_resting_estimate`, V + I·R with its learned R), normalised and filtered.
        if p.batt_volt_max_v > 0.0 {
            let rest = sensors.battery_v + sensors.battery_a * sensors.battery_resistance_ohm;
            let v = rest.clamp(p.batt_volt_min_v, p.batt_volt_max_v) / p.batt_volt_max_v;
            self.batt_volt_filt += (v - self.batt_volt_filt) * lowpass_alpha(dt, BATT_VOLT_FILT_HZ);
        }
    }

    /// The take-off throttle ramp while still on the ground: the motors' outputs while it ramps,
    /// `None` once it lifted off (or when not taking off) and the position controller flies.
    pub(super) fn takeoff_ramp(
        &mut self,
        p: &FcParams,
        est_p: &Point3<f64>,
        est_v: &Vector3<f64>,
        yaw_now: f64,
    ) -> Option<[f64; 4]> {
        let GuidedSub::Takeoff { alt_up_m, throttle } = self.guided else { return None };
        if !self.land_complete {
            return None;
        }
        let ramp = if p.takeoff_slew_s > 0.0 { p.takeoff_thr_max / p.takeoff_slew_s } else { 1e9 };
        let thr = (throttle + ramp * self.dt_s).min(p.takeoff_thr_max);
        self.guided = GuidedSub::Takeoff { alt_up_m, throttle: thr };
        let climbing = -est_v.z > 0.1;
        if thr >= 0.9 * self.thst_hover || climbing {
            // Lift-off: hand over to the position controller, continuous in throttle.
            self.land_complete = false;
            self.throttle_in = thr;
            self.init_position_controller();
            self.cmd_pos_ned = Point3::new(est_p.x, est_p.y, -alt_up_m);
            self.cmd_vel_ned = Vector3::zeros();
            self.cmd_accel_ned = Vector3::zeros();
            None
        } else {
            self.throttle_in = thr;
            self.throttle_filt = thr;
            self.relax_attitude();
            self.euler_target.z = yaw_now;
            Some(self.mix(thr, Vector3::zeros()))
        }
    }

    /// The position controller's inputs this loop: LAND's descent rate (the returned climb rate,
    /// vertical velocity only), GUIDED's timeout, the end of the take-off climb.
    pub(super) fn position_inputs(&mut self, p: &FcParams) -> Option<f64> {
        let mut vertical_velocity_only: Option<f64> = None;
        match (self.mode, self.guided) {
            (FlightMode::Land, _) => {
                vertical_velocity_only = Some(-p.land_speed_mps);
            }
            (FlightMode::Guided, GuidedSub::PosVel) if self.time_s - self.last_cmd_s > p.guid_timeout_s => {
                self.cmd_vel_ned = Vector3::zeros();
                self.cmd_accel_ned = Vector3::zeros();
            }
            (FlightMode::Guided, GuidedSub::Takeoff { alt_up_m, .. })
                if (self.pos_target_up - alt_up_m).abs() < 0.01 && self.vel_desired_up.abs() < 0.02 =>
            {
                self.guided = GuidedSub::PosVel;
                self.cmd_pos_ned.z = -alt_up_m;
                self.cmd_vel_ned = Vector3::zeros();
                self.cmd_accel_ned = Vector3::zeros();
                self.last_cmd_s = self.time_s;
            }
            _ => {}
        }
        vertical_velocity_only
    }

    /// Advances the shaped targets by their own kinematics, shapes them towards the command
    /// (`AC_PosControl::input_pos_vel_accel_*`), then extrapolates the command.
    pub(super) fn shape_targets(&mut self, p: &FcParams, vertical_velocity_only: Option<f64>) {
        let dt = self.dt_s;
        self.pos_target_ne += self.vel_desired_ne * dt + self.accel_desired_ne * (0.5 * dt * dt);
        self.vel_desired_ne += self.accel_desired_ne * dt;
        self.pos_target_up += self.vel_desired_up * dt + self.accel_desired_up * (0.5 * dt * dt);
        self.vel_desired_up += self.accel_desired_up * dt;

        let lim_xy = ShaperLimits {
            vel_min: -p.speed_xy_mps,
            vel_max: p.speed_xy_mps,
            accel_min: -p.accel_xy_mps2,
            accel_max: p.accel_xy_mps2,
            jerk_max: p.jerk_xy_mps3,
        };
        let lim_z = ShaperLimits {
            vel_min: -p.speed_down_mps,
            vel_max: p.speed_up_mps,
            accel_min: -p.accel_z_mps2,
            accel_max: p.accel_z_mps2,
            jerk_max: p.jerk_z_mps3,
        };
        shape_pos_vel_accel_2d(
            Vector2::new(self.cmd_pos_ned.x, self.cmd_pos_ned.y),
            Vector2::new(self.cmd_vel_ned.x, self.cmd_vel_ned.y),
            Vector2::new(self.cmd_accel_ned.x, self.cmd_accel_ned.y),
            self.pos_target_ne,
            self.vel_desired_ne,
            &mut self.accel_desired_ne,
            &lim_xy,
            dt,
        );
        match vertical_velocity_only {
            Some(climb_mps) => {
                let mut lim = lim_z;
                lim.vel_min = lim.vel_min.min(climb_mps);
                shape_vel_accel(climb_mps, 0.0, self.vel_desired_up, &mut self.accel_desired_up, &lim, dt);
            }
            None => shape_pos_vel_accel(
                -self.cmd_pos_ned.z,
                -self.cmd_vel_ned.z,
                -self.cmd_accel_ned.z,
                self.pos_target_up,
                self.vel_desired_up,
                &mut self.accel_desired_up,
                &lim_z,
                dt,
            ),
        }
        // Advance the command by its own velocity and acceleration for the next loop (the guided
        // target is extrapolated between setpoints, `update_pos_vel_accel` on the command).
        if vertical_velocity_only.is_none() {
            self.cmd_pos_ned += self.cmd_vel_ned * dt + self.cmd_accel_ned * (0.5 * dt * dt);
            self.cmd_vel_ned += self.cmd_accel_ned * dt;
        }
    }

    /// Horizontal: position P → velocity PID → acceleration → the desired roll and pitch.
    pub(super) fn horizontal_lean(
        &mut self,
        p: &FcParams,
        est_p: &Point3<f64>,
        est_v: &Vector3<f64>,
    ) -> (f64, f64) {
        let dt = self.dt_s;
        let pos_ne = Vector2::new(est_p.x, est_p.y);
        let vel_ne = Vector2::new(est_v.x, est_v.y);
        if self.mode == FlightMode::Land && self.position_lost {
            // Level, no position control; the targets follow the estimate for when fixes return.
            self.pos_target_ne = pos_ne;
            self.vel_desired_ne = Vector2::zeros();
            self.accel_desired_ne = Vector2::zeros();
            self.vel_pid_ne.reset();
            return (0.0, 0.0);
        }
        let mut vel_target = sqrt_controller_2d(self.pos_target_ne - pos_ne, p.pos_xy_p, p.accel_xy_mps2, dt);
        vel_target = limit_length(vel_target, p.speed_xy_mps) + self.vel_desired_ne;
        let accel_pid = self.vel_pid_ne.update(vel_target, vel_ne, dt, self.accel_limit_ne);
        let mut accel_ne = accel_pid + self.accel_desired_ne;
        let accel_max = GRAVITY_MPS2 * p.angle_max_rad.tan();
        if accel_ne.norm() > accel_max {
            self.accel_limit_ne = accel_ne;
            accel_ne = limit_length(accel_ne, accel_max);
        } else {
            self.accel_limit_ne = Vector2::zeros();
        }
        let (sy, cy) = YAW_TARGET_RAD.sin_cos();
        let accel_fwd = accel_ne.x * cy + accel_ne.y * sy;
        let accel_right = -accel_ne.x * sy + accel_ne.y * cy;
        let pitch_des = (-accel_fwd / GRAVITY_MPS2).atan();
        let roll_des = (accel_right * pitch_des.cos() / GRAVITY_MPS2).atan();
        (roll_des, pitch_des)
    }

    /// Vertical: position P → velocity P → acceleration PID → throttle (with the angle boost and
    /// the hover-throttle learning). Returns the estimated altitude and climb rate.
    pub(super) fn vertical_throttle(
        &mut self,
        p: &FcParams,
        est_p: &Point3<f64>,
        est_v: &Vector3<f64>,
        vertical_velocity_only: Option<f64>,
        sensors: &SensorInput,
    ) -> (f64, f64) {
        let dt = self.dt_s;
        let alt = -est_p.z;
        let climb = -est_v.z;
        let vel_up_target = match vertical_velocity_only {
            Some(_) => {
                // LAND: the target position follows the vehicle (ArduPilot's land_at_climb_rate
                // keeps the position error small), the velocity loop does the work.
                self.pos_target_up = alt;
                self.vel_desired_up
            }
            None => {
                sqrt_controller(self.pos_target_up - alt, p.pos_z_p, p.accel_z_mps2, dt) + self.vel_desired_up
            }
        };
        let accel_up_target = self.vel_pid_up.update(
            vel_up_target,
            climb,
            dt,
            self.limit_throttle_lower,
            self.limit_throttle_upper,
        ) + self.accel_desired_up;
        let thr_pid = self.accel_pid_up.update(
            accel_up_target,
            self.accel_up_filt,
            dt,
            self.limit_throttle_lower,
            self.limit_throttle_upper,
        );
        let mut thr = thr_pid + self.thst_hover;
        if let GuidedSub::Takeoff { .. } = self.guided {
            thr = thr.min(p.takeoff_thr_max.max(self.thst_hover));
        }
        // Angle boost with the present tilt.
        let (roll_now, pitch_now, _) = sensors.attitude.euler_angles();
        if p.angle_boost {
            let cos_tilt = (roll_now.cos() * pitch_now.cos()).clamp(0.1, 1.0);
            thr /= cos_tilt;
        }
        self.throttle_in = thr.clamp(0.0, 1.0);
        self.throttle_filt += (self.throttle_in - self.throttle_filt) * lowpass_alpha(dt, THROTTLE_CUTOFF_HZ);

        // Hover-throttle learning (MOT_HOVER_LEARN), in steady flight only.
        if p.hover_learn && climb.abs() < 0.6 && roll_now.abs() < 0.087 && pitch_now.abs() < 0.087 {
            self.thst_hover += dt / (dt + HOVER_LEARN_TC_S) * (self.throttle_filt - self.thst_hover);
            self.thst_hover = self.thst_hover.clamp(0.125, 0.6875);
        }
        (alt, climb)
    }

    /// Attitude: input shaping, angle P + feed-forward → rate PID; the roll, pitch, yaw outputs.
    pub(super) fn attitude_rates(
        &mut self,
        p: &FcParams,
        roll_des: f64,
        pitch_des: f64,
        sensors: &SensorInput,
    ) -> Vector3<f64> {
        let dt = self.dt_s;
        let desired = Vector3::new(
            roll_des.clamp(-p.angle_max_rad, p.angle_max_rad),
            pitch_des.clamp(-p.angle_max_rad, p.angle_max_rad),
            YAW_TARGET_RAD,
        );
        let mut euler_rate = Vector3::zeros();
        for axis in 0..3 {
            let mut err = desired[axis] - self.euler_target[axis];
            if axis == 2 {
                err = wrap_pi(err);
            }
            let mut rate = sqrt_controller(err, 1.0 / p.input_tc_s, 0.0, dt);
            if axis == 2 {
                rate = rate.clamp(-p.yaw_slew_radps, p.yaw_slew_radps);
            }
            euler_rate[axis] = rate;
            self.euler_target[axis] += rate * dt;
        }
        let (r, pt, y) = (self.euler_target.x, self.euler_target.y, self.euler_target.z);
        let q_target = UnitQuaternion::from_euler_angles(r, pt, y);
        let err_body = (sensors.attitude.inverse() * q_target).scaled_axis();
        let ff_body = if p.rate_ff_enabled {
            Vector3::new(
                euler_rate.x - euler_rate.z * pt.sin(),
                euler_rate.y * r.cos() + euler_rate.z * r.sin() * pt.cos(),
                -euler_rate.y * r.sin() + euler_rate.z * r.cos() * pt.cos(),
            )
        } else {
            Vector3::zeros()
        };
        let rate_target = err_body.component_mul(&p.ang_p) + ff_body;
        let mut rpy = Vector3::zeros();
        for axis in 0..3 {
            rpy[axis] = self.rate_pid[axis].update(rate_target[axis], self.gyro_filt[axis], dt, false, false);
            rpy[axis] = rpy[axis].clamp(-1.0, 1.0);
        }
        rpy
    }

    /// The land detector (ArduCopter `land_detector.cpp`, simplified): true on the loop it
    /// declares the vehicle landed (the caller disarms in LAND; in GUIDED the vehicle idles).
    pub(super) fn land_detected(&mut self, alt: f64, climb: f64) -> bool {
        if self.land_complete {
            return false;
        }
        let accel_stationary = self.accel_ned_land_filt.norm() <= LAND_DETECTOR_ACCEL_MAX_MPS2;
        let descent_low = climb.abs() < LAND_DETECTOR_VEL_Z_MAX_MPS;
        let low = alt < 2.0;
        if self.limit_throttle_lower && accel_stationary && descent_low && low && !self.taking_off() {
            self.land_counter_s += self.dt_s;
        } else {
            self.land_counter_s = 0.0;
        }
        if self.land_counter_s < LAND_DETECTOR_TRIGGER_S {
            return false;
        }
        self.land_complete = true;
        self.land_counter_s = 0.0;
        if self.mode != FlightMode::Land {
            self.guided = GuidedSub::Idle;
        }
        true
    }
}
