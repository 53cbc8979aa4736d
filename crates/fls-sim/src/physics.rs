//! The vehicle's physics: a 6-DoF rigid body (quaternion attitude) with four motors, drag, ground
//! contact and the battery, integrated with a fixed step.
//!
//! Frames: the world is `LOCAL_NED` (x north, y east, z down; the floor is z = 0) and the body is
//! FRD (x forward, y right, z down), as ArduPilot uses them (DESIGN §2). The attitude quaternion
//! rotates body vectors into the world.
//!
//! Integration is semi-implicit (symplectic) Euler: velocities first from the forces at the start
//! of the step, then positions from the new velocities, and the attitude by the exact exponential of
//! the new body rate. At the default 1200 Hz (three steps per 400 Hz flight-controller loop) the step
//! is 0.83 ms, 24× shorter than the motor time constant and ≥ 10× shorter than the period of the
//! fastest closed-loop mode (the rate loop, ≈ 15 Hz), so the integration error is far below the
//! model's own uncertainty; see `docs/simulator.md`.

use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::battery::{Battery, BatterySpec};
use crate::params::Params;
use crate::SimError;

/// Standard gravity, m/s² (the value ArduPilot uses, `GRAVITY_MSS`).
pub const GRAVITY_MPS2: f64 = 9.80665;
/// Air density at sea level, 15 °C, kg/m³ (ISA).
pub const AIR_DENSITY_KGPM3: f64 = 1.225;

/// The airframe: mass, geometry, motors, propellers, drag. Every default cites its source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Airframe {
    /// Take-off mass, kg. Default 0.153 (paper §2, DESIGN §5: 153 g).
    pub mass_kg: f64,
    /// Diagonal motor-to-motor distance, m. Default 0.060 (paper §2: "motor-to-motor distance of
    /// 6 cm"; read as the diagonal, the usual meaning of a frame's motor-to-motor size).
    pub motor_to_motor_m: f64,
    /// Principal moments of inertia about body x, y, z, kg·m². Default (8.4e-5, 6.2e-5, 1.3e-4):
    /// a 153 g body about 85 × 56 × 40 mm (the Raspberry Pi 5 and battery stack) plus four 6 g
    /// motors on the arms; the roll/pitch ratio follows the ratio of the autotuned rate gains
    /// (`ATC_RAT_RLL_P` / `ATC_RAT_PIT_P` = 1.35), since autotune makes P inversely proportional to
    /// control authority / inertia. Assumption, documented in `docs/simulator.md`.
    pub inertia_kgm2: Vector3<f64>,
    /// Total static thrust of the four motors at full throttle and 8.4 V, N. Default `None`: derived
    /// from `MOT_THST_HOVER` so that the hover throttle at a full battery is the learned one
    /// (m·g / MOT_THST_HOVER ≈ 7.5 N), the same rule ArduPilot's SITL uses.
    pub max_thrust_n: Option<f64>,
    /// Thrust-curve exponent (thrust ∝ (1−e)·u + e·u² of the effective drive u). Default `None`:
    /// `MOT_THST_EXPO` (0.35).
    pub thrust_expo: Option<f64>,
    /// Motor speed first-order time constant, s. Default 0.020 (assumption: brushless motors of
    /// 11xx–14xx size with 1.6–2" propellers measure 10–30 ms).
    pub motor_tau_s: f64,
    /// Motor speed at full drive and 8.4 V, rad/s. Default 4000 (≈ 38 000 rpm, a 2S micro motor
    /// under load; only scales the reported speed, the dynamics use the normalised speed).
    pub motor_max_speed_radps: f64,
    /// Propeller reaction torque per newton of thrust, m. Default 0.006 (Crazyflie 2.0
    /// identification, Förster 2015: k_M/k_F = 0.00596 m, a similar small propeller).
    pub torque_per_thrust_m: f64,
    /// Propeller diameter, m. Default 0.040 (the largest that fits a 60 mm diagonal quad X without
    /// overlap: adjacent motors are 42 mm apart).
    pub prop_diameter_m: f64,
    /// Rotor figure of merit (ideal / actual induced power). Default 0.55 (small propellers
    /// measure 0.4–0.6).
    pub figure_of_merit: f64,
    /// Motor × ESC efficiency. Default 0.78 (micro brushless motor ≈ 83 %, ESC ≈ 94 %).
    pub drive_efficiency: f64,
    /// Electrical power of everything but the motors, W. Default 5.0 (Raspberry Pi 5 running the
    /// light localizer ≈ 3.5 W, camera 0.5 W, flight controller + LED ring ≈ 1 W).
    pub avionics_power_w: f64,
    /// Linear (rotor) drag, N per m/s of air-relative velocity. Default 0.05 (rotor drag of the
    /// Crazyflie, ≈ 0.01 N/(m/s) at 30 g, scaled with hover thrust to 153 g). Assumption.
    pub drag_linear_nspm: f64,
    /// Quadratic (body) drag ½ρC_dA, N per (m/s)². Default 0.006 (C_d ≈ 1, frontal area ≈ 0.01 m²).
    pub drag_quadratic_nspm2: f64,
    /// Rotational damping, N·m per rad/s. Default 2e-5 (assumption; small against the controller).
    pub rotational_damping_nmps: f64,
    /// The battery. Default 2S 650 mAh (DESIGN §5, `BATT_CAPACITY`).
    pub battery: BatterySpec,
}

impl Default for Airframe {
    fn default() -> Self {
        Self {
            mass_kg: 0.153,
            motor_to_motor_m: 0.060,
            inertia_kgm2: Vector3::new(8.4e-5, 6.2e-5, 1.3e-4),
            max_thrust_n: None,
            thrust_expo: None,
            motor_tau_s: 0.020,
            motor_max_speed_radps: 4000.0,
            torque_per_thrust_m: 0.006,
            prop_diameter_m: 0.040,
            figure_of_merit: 0.55,
            drive_efficiency: 0.78,
            avionics_power_w: 5.0,
            drag_linear_nspm: 0.05,
            drag_quadratic_nspm2: 0.006,
            rotational_damping_nmps: 2e-5,
            battery: BatterySpec::default(),
        }
    }
}

impl Airframe {
    /// Checks the fields; the error names the field, its value and the bound.
    ///
    /// # Errors
    /// [`SimError::OutOfRange`].
    pub fn validate(&self) -> Result<(), SimError> {
        let pos = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::OutOfRange {
                    field: format!("airframe.{field}"),
                    value: v,
                    bound: "must be finite and > 0".into(),
                })
            }
        };
        pos("mass_kg", self.mass_kg)?;
        pos("motor_to_motor_m", self.motor_to_motor_m)?;
        pos("inertia_kgm2.x", self.inertia_kgm2.x)?;
        pos("inertia_kgm2.y", self.inertia_kgm2.y)?;
        pos("inertia_kgm2.z", self.inertia_kgm2.z)?;
        pos("motor_tau_s", self.motor_tau_s)?;
        pos("motor_max_speed_radps", self.motor_max_speed_radps)?;
        pos("prop_diameter_m", self.prop_diameter_m)?;
        pos("figure_of_merit", self.figure_of_merit)?;
        pos("drive_efficiency", self.drive_efficiency)?;
        pos("battery.capacity_ah", self.battery.capacity_ah)?;
        if let Some(t) = self.max_thrust_n {
            pos("max_thrust_n", t)?;
        }
        for (field, v) in [
            ("torque_per_thrust_m", self.torque_per_thrust_m),
            ("avionics_power_w", self.avionics_power_w),
            ("drag_linear_nspm", self.drag_linear_nspm),
            ("drag_quadratic_nspm2", self.drag_quadratic_nspm2),
            ("rotational_damping_nmps", self.rotational_damping_nmps),
            ("battery.resistance_ohm", self.battery.resistance_ohm),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::OutOfRange {
                    field: format!("airframe.{field}"),
                    value: v,
                    bound: "must be finite and ≥ 0".into(),
                });
            }
        }
        if self.battery.cells == 0 {
            return Err(SimError::OutOfRange {
                field: "airframe.battery.cells".into(),
                value: 0.0,
                bound: "must be ≥ 1".into(),
            });
        }
        Ok(())
    }
}

/// Motor layout of ArduPilot's QUAD X (`FRAME_CLASS 1`, `FRAME_TYPE 1`): angle from the nose
/// (clockwise, degrees) and spin direction (+1 = counter-clockwise seen from above) of motors 1–4.
pub const QUAD_X_MOTORS: [(f64, f64); 4] = [(45.0, 1.0), (-135.0, 1.0), (-45.0, -1.0), (135.0, -1.0)];

/// The airframe resolved against the parameter file: the numbers the integrator uses.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedAirframe {
    /// The settings it came from.
    pub airframe: Airframe,
    /// Total thrust at full drive and 8.4 V, N.
    pub max_thrust_n: f64,
    /// Thrust-curve exponent.
    pub thrust_expo: f64,
    /// Voltage at which `max_thrust_n` holds (`MOT_BAT_VOLT_MAX`, else 4.2 V per cell), V.
    pub reference_voltage_v: f64,
    /// `MOT_SPIN_MIN`: the actuator output below which a motor makes no useful thrust.
    pub spin_min: f64,
    /// `MOT_SPIN_MAX`: the actuator output of full thrust.
    pub spin_max: f64,
    /// Motor positions in the body frame, m.
    pub motor_positions_m: [Vector3<f64>; 4],
    /// Spin direction per motor (+1 counter-clockwise from above).
    pub spin_dir: [f64; 4],
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
    induced_power_coeff: f64,
}

impl ResolvedAirframe {
    /// Resolves the optional fields from the parameters.
    ///
    /// # Errors
    /// [`SimError::ParamMissing`] for `MOT_THST_HOVER` when the thrust must be derived, and
    /// [`SimError::OutOfRange`] from [`Airframe::validate`] or for implausible motor parameters.
    pub fn new(airframe: &Airframe, params: &Params) -> Result<Self, SimError> {
        airframe.validate()?;
        let weight_n = airframe.mass_kg * GRAVITY_MPS2;
        let max_thrust_n = match airframe.max_thrust_n {
            Some(t) => t,
            None => {
                let hover = params.require("MOT_THST_HOVER")?;
                if !(0.05..=0.9).contains(&hover) {
                    return Err(SimError::OutOfRange {
                        field: "MOT_THST_HOVER".into(),
                        value: hover,
                        bound: "must be in [0.05, 0.9]".into(),
                    });
                }
                weight_n / hover
            }
        };
        let thrust_expo = airframe.thrust_expo.or_else(|| params.get("MOT_THST_EXPO")).unwrap_or(0.65);
        if !(0.0..=1.0).contains(&thrust_expo) {
            return Err(SimError::OutOfRange {
                field: "MOT_THST_EXPO".into(),
                value: thrust_expo,
                bound: "the simulator supports 0 ≤ expo ≤ 1".into(),
            });
        }
        let cells = f64::from(airframe.battery.cells);
        let reference_voltage_v = params.get("MOT_BAT_VOLT_MAX").filter(|v| *v > 0.0).unwrap_or(4.2 * cells);
        let spin_min = params.get("MOT_SPIN_MIN").unwrap_or(0.15);
        let spin_max = params.get("MOT_SPIN_MAX").unwrap_or(0.95);
        if !(0.0..1.0).contains(&spin_min) || spin_max <= spin_min || spin_max > 1.0 {
            return Err(SimError::OutOfRange {
                field: "MOT_SPIN_MIN/MOT_SPIN_MAX".into(),
                value: spin_min,
                bound: format!("need 0 ≤ MOT_SPIN_MIN < MOT_SPIN_MAX ≤ 1 (MOT_SPIN_MAX = {spin_max})"),
            });
        }
        let half = 0.5 * airframe.motor_to_motor_m;
        let mut motor_positions_m = [Vector3::zeros(); 4];
        let mut spin_dir = [0.0; 4];
        for (i, (angle_deg, dir)) in QUAD_X_MOTORS.iter().enumerate() {
            let a = angle_deg.to_radians();
            motor_positions_m[i] = Vector3::new(half * a.cos(), half * a.sin(), 0.0);
            spin_dir[i] = *dir;
        }
        let inertia = Matrix3::from_diagonal(&airframe.inertia_kgm2);
        let inertia_inv = Matrix3::from_diagonal(&airframe.inertia_kgm2.map(|v| 1.0 / v));
        let disk_area_m2 = std::f64::consts::PI * 0.25 * airframe.prop_diameter_m.powi(2);
        // Momentum theory: ideal induced power T^1.5 / sqrt(2ρA), divided by the figure of merit and
        // the drive efficiency to get electrical power.
        let induced_power_coeff = 1.0
            / ((2.0 * AIR_DENSITY_KGPM3 * disk_area_m2).sqrt()
                * airframe.figure_of_merit
                * airframe.drive_efficiency);
        Ok(Self {
            airframe: airframe.clone(),
            max_thrust_n,
            thrust_expo,
            reference_voltage_v,
            spin_min,
            spin_max,
            motor_positions_m,
            spin_dir,
            inertia,
            inertia_inv,
            induced_power_coeff,
        })
    }

    /// Steady-state thrust of one motor at actuator output `actuator` (0–1, ArduPilot's PWM
    /// fraction) and battery terminal voltage `voltage_v`, N.
    pub fn motor_static_thrust_n(&self, actuator: f64, voltage_v: f64) -> f64 {
        let ratio = ((actuator - self.spin_min) / (self.spin_max - self.spin_min)).clamp(0.0, 1.0);
        let u = ratio * (voltage_v / self.reference_voltage_v).max(0.0);
        let e = self.thrust_expo;
        0.25 * self.max_thrust_n * ((1.0 - e) * u + e * u * u).max(0.0)
    }

    /// Electrical power of one motor making `thrust_n`, W (momentum theory with losses).
    pub fn motor_power_w(&self, thrust_n: f64) -> f64 {
        let t = thrust_n.max(0.0);
        t * t.sqrt() * self.induced_power_coeff
    }
}

/// The full physical state.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyState {
    /// Position, NED, m.
    pub position_ned_m: Point3<f64>,
    /// Velocity, NED, m/s.
    pub velocity_ned_mps: Vector3<f64>,
    /// Attitude: rotates body (FRD) vectors into NED.
    pub attitude: UnitQuaternion<f64>,
    /// Body rates (FRD), rad/s.
    pub rate_body_radps: Vector3<f64>,
    /// Motor speeds normalised to the full-drive speed at the reference voltage (thrust ∝ ω²).
    pub motor_speed_norm: [f64; 4],
    /// Resting on the floor.
    pub on_ground: bool,
}

/// External disturbance acting during one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbance {
    /// Air velocity (wind), NED, m/s.
    pub wind_ned_mps: Vector3<f64>,
    /// Torque in the body frame, N·m.
    pub torque_body_nm: Vector3<f64>,
}

/// The simulated quadrotor: body, motors and battery.
#[derive(Debug, Clone)]
pub struct Quadrotor {
    frame: ResolvedAirframe,
    state: BodyState,
    battery: Battery,
    specific_force_body_mps2: Vector3<f64>,
    motor_thrust_n: [f64; 4],
}

impl Quadrotor {
    /// A quadrotor resting level on the floor at the NED origin, nose north, motors stopped.
    pub fn new(frame: ResolvedAirframe, initial_battery_v: f64) -> Self {
        let battery = Battery::from_open_circuit_v(frame.airframe.battery, initial_battery_v);
        Self {
            frame,
            state: BodyState {
                position_ned_m: Point3::origin(),
                velocity_ned_mps: Vector3::zeros(),
                attitude: UnitQuaternion::identity(),
                rate_body_radps: Vector3::zeros(),
                motor_speed_norm: [0.0; 4],
                on_ground: true,
            },
            battery,
            specific_force_body_mps2: Vector3::new(0.0, 0.0, -GRAVITY_MPS2),
            motor_thrust_n: [0.0; 4],
        }
    }

    /// The current state.
    pub fn state(&self) -> &BodyState {
        &self.state
    }

    /// Mutable state (tests and scenario set-up: e.g. start in the air).
    pub fn state_mut(&mut self) -> &mut BodyState {
        &mut self.state
    }

    /// The battery.
    pub fn battery(&self) -> &Battery {
        &self.battery
    }

    /// The resolved airframe.
    pub fn frame(&self) -> &ResolvedAirframe {
        &self.frame
    }

    /// What an ideal accelerometer measures now (specific force, body frame), m/s².
    pub fn specific_force_body_mps2(&self) -> Vector3<f64> {
        self.specific_force_body_mps2
    }

    /// Thrust of each motor in the last step, N.
    pub fn motor_thrust_n(&self) -> [f64; 4] {
        self.motor_thrust_n
    }

    /// Advances by `dt_s` with the four actuator outputs (0–1; `None` = motors unpowered).
    pub fn step(&mut self, actuators: Option<[f64; 4]>, disturbance: &Disturbance, dt_s: f64) {
        let f = &self.frame;
        let a = &f.airframe;
        let s = &mut self.state;
        let v_batt = self.battery.voltage_v;

        // Motors: first-order lag of the normalised speed towards its steady state; thrust ∝ ω².
        let lag = 1.0 - (-dt_s / a.motor_tau_s).exp();
        let per_motor_max = 0.25 * f.max_thrust_n;
        let mut thrust = [0.0; 4];
        let mut power_w = a.avionics_power_w;
        for i in 0..4 {
            let target = match actuators {
                Some(out) => (f.motor_static_thrust_n(out[i], v_batt) / per_motor_max).sqrt(),
                None => 0.0,
            };
            s.motor_speed_norm[i] += (target - s.motor_speed_norm[i]) * lag;
            thrust[i] = per_motor_max * s.motor_speed_norm[i] * s.motor_speed_norm[i];
            power_w += f.motor_power_w(thrust[i]);
        }
        self.motor_thrust_n = thrust;
        self.battery.draw(power_w, dt_s);

        // Forces and torques in the body frame.
        let total_thrust: f64 = thrust.iter().sum();
        let mut torque = disturbance.torque_body_nm - s.rate_body_radps * a.rotational_damping_nmps;
        for (i, t) in thrust.iter().enumerate() {
            let r = f.motor_positions_m[i];
            // r × (0, 0, −T) = (−r_y·T, r_x·T, 0); the reaction torque of a counter-clockwise
            // propeller turns the body clockwise seen from above, which is +yaw in FRD.
            torque += Vector3::new(-r.y * t, r.x * t, f.spin_dir[i] * a.torque_per_thrust_m * t);
        }
        let thrust_world = s.attitude * Vector3::new(0.0, 0.0, -total_thrust);
        let air_vel = s.velocity_ned_mps - disturbance.wind_ned_mps;
        let drag = -air_vel * (a.drag_linear_nspm + a.drag_quadratic_nspm2 * air_vel.norm());
        let gravity = Vector3::new(0.0, 0.0, a.mass_kg * GRAVITY_MPS2);
        let mut force = thrust_world + drag + gravity;

        // Ground contact: while resting on the floor the floor carries whatever pushes down, and
        // friction holds the vehicle; it lifts off once the net force points up.
        if s.on_ground {
            if force.z < 0.0 {
                s.on_ground = false;
            } else {
                force = Vector3::zeros();
                s.velocity_ned_mps = Vector3::zeros();
                s.rate_body_radps = Vector3::zeros();
            }
        }

        let accel = force / a.mass_kg;
        // The accelerometer measures everything but gravity, in the body frame.
        self.specific_force_body_mps2 = s.attitude.inverse() * (accel - Vector3::new(0.0, 0.0, GRAVITY_MPS2));

        if !s.on_ground {
            let w = s.rate_body_radps;
            let w_dot = f.inertia_inv * (torque - w.cross(&(f.inertia * w)));
            s.velocity_ned_mps += accel * dt_s;
            s.position_ned_m += s.velocity_ned_mps * dt_s;
            s.rate_body_radps += w_dot * dt_s;
            s.attitude *= UnitQuaternion::from_scaled_axis(s.rate_body_radps * dt_s);
            if s.position_ned_m.z >= 0.0 {
                // Touchdown: an inelastic contact that levels the vehicle (it sits on its legs).
                s.position_ned_m.z = 0.0;
                s.velocity_ned_mps = Vector3::zeros();
                s.rate_body_radps = Vector3::zeros();
                let (_, _, yaw) = s.attitude.euler_angles();
                s.attitude = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
                s.on_ground = true;
                self.specific_force_body_mps2 = s.attitude.inverse() * Vector3::new(0.0, 0.0, -GRAVITY_MPS2);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> Quadrotor {
        let frame = ResolvedAirframe::new(&Airframe::default(), &Params::fls_default()).unwrap();
        Quadrotor::new(frame, 8.4)
    }

    #[test]
    fn free_fall_at_g_with_motors_off() {
        let mut q = quad();
        q.state_mut().position_ned_m = Point3::new(0.0, 0.0, -10.0);
        q.state_mut().on_ground = false;
        let dt = 1.0 / 1200.0;
        for _ in 0..600 {
            q.step(None, &Disturbance::default(), dt);
        }
        // After 0.5 s: v = g·t less drag (about 10 % on average over 0..4.9 m/s for this small,
        // draggy airframe); the exact g check is without drag below.
        let vz = q.state().velocity_ned_mps.z;
        assert!(vz > 0.85 * GRAVITY_MPS2 * 0.5 && vz < GRAVITY_MPS2 * 0.5 + 1e-9, "{vz}");
        let frame = Airframe { drag_linear_nspm: 0.0, drag_quadratic_nspm2: 0.0, ..Default::default() };
        let mut q = Quadrotor::new(ResolvedAirframe::new(&frame, &Params::fls_default()).unwrap(), 8.4);
        q.state_mut().position_ned_m = Point3::new(0.0, 0.0, -10.0);
        q.state_mut().on_ground = false;
        q.step(None, &Disturbance::default(), dt);
        let first_v = q.state().velocity_ned_mps.z;
        for _ in 0..599 {
            q.step(None, &Disturbance::default(), dt);
        }
        let accel = (q.state().velocity_ned_mps.z - first_v) / (599.0 * dt);
        approx::assert_relative_eq!(accel, 9.81, epsilon = 0.01);
        // The accelerometer reads zero in free fall.
        assert!(q.specific_force_body_mps2().norm() < 1e-9);
    }

    #[test]
    fn sits_on_the_floor_and_lifts_off_with_enough_thrust() {
        let mut q = quad();
        let dt = 1.0 / 1200.0;
        for _ in 0..1200 {
            q.step(Some([0.1; 4]), &Disturbance::default(), dt);
        }
        assert!(q.state().on_ground);
        assert_eq!(q.state().position_ned_m, Point3::origin());
        for _ in 0..600 {
            q.step(Some([0.6; 4]), &Disturbance::default(), dt);
        }
        assert!(!q.state().on_ground);
        assert!(q.state().position_ned_m.z < -0.1);
        // Equal motors: no rotation.
        assert!(q.state().rate_body_radps.norm() < 1e-9);
    }

    #[test]
    fn motor_geometry_gives_arducopter_signs() {
        let f = ResolvedAirframe::new(&Airframe::default(), &Params::fls_default()).unwrap();
        // Motor 1 front right, 2 rear left, 3 front left, 4 rear right.
        let p = f.motor_positions_m;
        assert!(p[0].x > 0.0 && p[0].y > 0.0);
        assert!(p[1].x < 0.0 && p[1].y < 0.0);
        assert!(p[2].x > 0.0 && p[2].y < 0.0);
        assert!(p[3].x < 0.0 && p[3].y > 0.0);
        approx::assert_relative_eq!((p[0] - p[1]).norm(), 0.060, epsilon = 1e-12);
        approx::assert_relative_eq!(f.max_thrust_n, 0.153 * GRAVITY_MPS2 / 0.199573636, epsilon = 1e-6);
    }
}
