//! [`SimVehicle`]: the simulated FLS behind `fls_core::vehicle::Vehicle` — physics, flight
//! controller, disturbances and the localization source, stepped in process.

use std::collections::VecDeque;

use fls_core::vehicle::{FlightMode, LedCommand, NedSetpoint, Vehicle, VehicleState};
use serde::{Deserialize, Serialize};

use crate::battery::Battery;
use crate::disturbance::{DisturbanceConfig, DisturbanceModel};
use crate::flight_controller::{FcParams, FcTelemetry, FlightController, SensorInput};
use crate::localization::{LocalizationNoise, LocalizationSource, PositionFix, TruthSample, TruthWithNoise};
use crate::params::Params;
use crate::physics::{Airframe, Quadrotor, ResolvedAirframe, GRAVITY_MPS2};
use crate::SimError;

/// Fixes needed before the estimate counts as healthy (0.1 s at 120 Hz).
const HEALTHY_MIN_FIXES: u64 = 12;
/// Largest age of the newest fix for a healthy estimate, s.
const HEALTHY_MAX_AGE_S: f64 = 0.2;

fn default_params() -> Params {
    Params::fls_default()
}

/// Everything that configures a simulated flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SimConfig {
    /// Seed of every random process (disturbances, IMU noise, localization). Default 1.
    pub seed: u64,
    /// Autopilot parameters. Default: the FLS v5.3 file (`Params::fls_default`).
    #[serde(default = "default_params")]
    pub params: Params,
    /// The airframe. Default: the reference drone (DESIGN §5).
    pub airframe: Airframe,
    /// Open-circuit battery voltage at the start, V. Default 8.4 (full 2S). Range: 3.27–4.20 V
    /// per cell.
    pub initial_battery_v: f64,
    /// Gusts, turbulence and IMU noise on. Default true.
    pub disturbances: bool,
    /// Disturbance strengths (used when `disturbances` is true).
    pub disturbance: DisturbanceConfig,
    /// The truth-plus-noise localization's settings.
    pub localization: LocalizationNoise,
    /// No position estimates reach the flight controller from `start_s` for `duration_s`
    /// (the localization failsafe test). Default `None`.
    pub blackout: Option<(f64, f64)>,
    /// Physics integration rate, Hz. Default 1200; must be a whole multiple of the flight
    /// controller's loop rate (`SCHED_LOOP_RATE`, 400 Hz) and ≥ 400.
    pub physics_rate_hz: f64,
    /// Where the vehicle stands at the start: (north, east) on the floor, m. Default (0, 0), the
    /// floor marker's centre. Several FLSs in one world each take off from their own spot.
    pub takeoff_spot_ne_m: [f64; 2],
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            params: Params::fls_default(),
            airframe: Airframe::default(),
            initial_battery_v: 8.4,
            disturbances: true,
            disturbance: DisturbanceConfig::default(),
            localization: LocalizationNoise::default(),
            blackout: None,
            physics_rate_hz: 1200.0,
            takeoff_spot_ne_m: [0.0, 0.0],
        }
    }
}

impl SimConfig {
    /// Checks every field; the error names the field, the value and the bound.
    ///
    /// # Errors
    /// [`SimError::OutOfRange`], or a parameter error of the flight controller.
    pub fn validate(&self) -> Result<(), SimError> {
        self.airframe.validate()?;
        self.localization.validate()?;
        for (axis, v) in ["north", "east"].iter().zip(self.takeoff_spot_ne_m) {
            if !(v.is_finite() && v.abs() <= 100.0) {
                return Err(SimError::OutOfRange {
                    field: format!("takeoff_spot_ne_m.{axis}"),
                    value: v,
                    bound: "must be within ±100 m of the origin".into(),
                });
            }
        }
        let fc = FcParams::from_params(&self.params)?;
        let cells = f64::from(self.airframe.battery.cells);
        let (lo, hi) = (3.27 * cells, 4.2 * cells + 1e-9);
        if !(self.initial_battery_v.is_finite() && (lo..=hi).contains(&self.initial_battery_v)) {
            return Err(SimError::OutOfRange {
                field: "initial_battery_v".into(),
                value: self.initial_battery_v,
                bound: format!("must be in [{lo:.2}, {:.2}] V for {cells} cells", 4.2 * cells),
            });
        }
        let ratio = self.physics_rate_hz / fc.loop_rate_hz;
        if !(self.physics_rate_hz.is_finite() && ratio >= 1.0 && (ratio - ratio.round()).abs() < 1e-9)
            || self.physics_rate_hz > 20_000.0
        {
            return Err(SimError::OutOfRange {
                field: "physics_rate_hz".into(),
                value: self.physics_rate_hz,
                bound: format!(
                    "must be a whole multiple of SCHED_LOOP_RATE = {} Hz, at most 20000",
                    fc.loop_rate_hz
                ),
            });
        }
        if let Some((start_s, duration_s)) = self.blackout {
            if !(start_s.is_finite() && start_s >= 0.0) {
                return Err(SimError::OutOfRange {
                    field: "blackout.start_s".into(),
                    value: start_s,
                    bound: "must be ≥ 0".into(),
                });
            }
            if !(duration_s.is_finite() && duration_s > 0.0) {
                return Err(SimError::OutOfRange {
                    field: "blackout.duration_s".into(),
                    value: duration_s,
                    bound: "must be > 0".into(),
                });
            }
        }
        Ok(())
    }
}

/// Parses a localization blackout `START_S:DURATION_S` (simulation seconds, e.g. `25:2`) as
/// [`SimConfig::blackout`] takes it.
///
/// # Errors
/// A message quoting the text: not two numbers, a start below 0 or a duration not above 0.
pub fn parse_blackout(text: &str) -> Result<(f64, f64), String> {
    let bad = || format!("{text:?}: expected START_S:DURATION_S, e.g. 25:2");
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let start: f64 = a.trim().parse().map_err(|_| bad())?;
    let duration: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(start.is_finite() && start >= 0.0) {
        return Err(format!("{text:?}: START_S must be ≥ 0, got {start}"));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(format!("{text:?}: DURATION_S must be > 0, got {duration}"));
    }
    Ok((start, duration))
}

/// Parses a takeoff spot `NORTH,EAST` in metres from the origin (e.g. `0.6,-0.45`) as
/// [`SimConfig::takeoff_spot_ne_m`] takes it.
///
/// # Errors
/// A message quoting the text when it is not two numbers.
pub fn parse_takeoff_spot(text: &str) -> Result<[f64; 2], String> {
    let bad = || format!("{text:?}: expected NORTH,EAST in metres, e.g. 0.6,-0.45");
    let (n, e) = text.split_once(',').ok_or_else(bad)?;
    Ok([n.trim().parse().map_err(|_| bad())?, e.trim().parse().map_err(|_| bad())?])
}

/// The simulated FLS's limits: the motion limits of its parameters (fls-core's), with the
/// horizontal speed lowered to what drag allows at the lean limit.
pub type VehicleLimits = fls_core::params::MotionLimits;

/// The limits of a configuration (no vehicle needed): [`fls_core::params::MotionLimits`] of its
/// parameters, the horizontal speed at most the terminal speed at `ANGLE_MAX` for its airframe.
///
/// # Errors
/// A parameter error of the flight controller (every gain it needs is checked).
pub fn vehicle_limits(config: &SimConfig) -> Result<VehicleLimits, SimError> {
    FcParams::from_params(&config.params)?;
    let m = fls_core::params::MotionLimits::from_params(&config.params)?;
    let a = &config.airframe;
    // Terminal speed in level flight at the lean limit: c_l·v + c_q·v² = m·g·tan(θ).
    let f = a.mass_kg * GRAVITY_MPS2 * m.max_lean_rad.tan();
    let v_drag = if a.drag_quadratic_nspm2 > 0.0 {
        let (cq, cl) = (a.drag_quadratic_nspm2, a.drag_linear_nspm);
        (-cl + (cl * cl + 4.0 * cq * f).sqrt()) / (2.0 * cq)
    } else if a.drag_linear_nspm > 0.0 {
        f / a.drag_linear_nspm
    } else {
        f64::INFINITY
    };
    Ok(VehicleLimits { max_horizontal_speed_mps: m.max_horizontal_speed_mps.min(v_drag), ..m })
}

/// How long the simulated FLS hovers on its pack before the battery failsafe would fire: from
/// `config.initial_battery_v`, drawing the rotor model's hover power (four motors each lifting a
/// quarter of the weight, and the avionics) through the battery model, until the terminal voltage
/// stays below `min_cell_v` per cell, s (0.1 s steps, at most an hour). Flying a letter draws a
/// little more than hovering (climbs, turns, gusts), so a caller keeps a reserve.
///
/// # Errors
/// [`SimError`] when the airframe or its parameters are invalid.
pub fn hover_endurance_s(config: &SimConfig, min_cell_v: f64) -> Result<f64, SimError> {
    let frame = ResolvedAirframe::new(&config.airframe, &config.params)?;
    let hover_w = config.airframe.avionics_power_w
        + 4.0 * frame.motor_power_w(config.airframe.mass_kg * GRAVITY_MPS2 / 4.0);
    let spec = config.airframe.battery;
    let mut battery = Battery::from_open_circuit_v(spec, config.initial_battery_v);
    let floor_v = min_cell_v * f64::from(spec.cells);
    let dt = 0.1;
    let mut t = 0.0;
    while t < 3600.0 {
        if battery.draw(hover_w, dt) < floor_v {
            return Ok(t);
        }
        t += dt;
    }
    Ok(t)
}

/// The simulated FLS: it starts disarmed, resting on the floor at the NED origin, nose north.
pub struct SimVehicle {
    quad: Quadrotor,
    fc: FlightController,
    disturbance: DisturbanceModel,
    source: Box<dyn LocalizationSource + Send>,
    in_flight: VecDeque<PositionFix>,
    blackout: Option<(f64, f64)>,
    substeps: u32,
    physics_dt_s: f64,
    substep_count: u64,
    last_fix_arrival_s: Option<f64>,
    fixes_received: u64,
    actuators: Option<[f64; 4]>,
    led: LedCommand,
    limits: VehicleLimits,
    seed: u64,
}

impl std::fmt::Debug for SimVehicle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimVehicle")
            .field("time_s", &self.time_s())
            .field("mode", &self.fc.mode())
            .field("armed", &self.fc.armed())
            .field("localization", &self.source.name())
            .finish_non_exhaustive()
    }
}

impl SimVehicle {
    /// A vehicle with the truth-plus-noise localization of `config.localization`.
    ///
    /// # Errors
    /// [`SimConfig::validate`]'s errors.
    pub fn new(config: SimConfig) -> Result<Self, SimError> {
        let source = TruthWithNoise::new(config.localization, config.seed);
        Self::with_source(config, Box::new(source))
    }

    /// A vehicle with another localization source (e.g. the camera pipeline).
    ///
    /// # Errors
    /// [`SimConfig::validate`]'s errors.
    pub fn with_source(
        config: SimConfig,
        source: Box<dyn LocalizationSource + Send>,
    ) -> Result<Self, SimError> {
        config.validate()?;
        let frame = ResolvedAirframe::new(&config.airframe, &config.params)?;
        let fc = FlightController::new(&config.params)?;
        let substeps = (config.physics_rate_hz * fc.dt_s()).round() as u32;
        let limits = vehicle_limits(&config)?;
        let mut quad = Quadrotor::new(frame, config.initial_battery_v);
        let [north, east] = config.takeoff_spot_ne_m;
        quad.state_mut().position_ned_m = nalgebra::Point3::new(north, east, 0.0);
        Ok(Self {
            quad,
            physics_dt_s: 1.0 / config.physics_rate_hz,
            fc,
            disturbance: DisturbanceModel::new(config.disturbance, config.disturbances, config.seed),
            source,
            in_flight: VecDeque::new(),
            blackout: config.blackout,
            substeps,
            substep_count: 0,
            last_fix_arrival_s: None,
            fixes_received: 0,
            actuators: None,
            led: LedCommand::OFF,
            limits,
            seed: config.seed,
        })
    }

    /// Gives the flight controller changed parameters ([`FlightController::retune`]): what
    /// `fls sim serve` does with a PARAM_SET.
    ///
    /// # Errors
    /// As [`FlightController::retune`].
    pub fn retune(&mut self, params: &crate::params::Params) -> Result<(), SimError> {
        self.fc.retune(params)
    }

    /// The vehicle clock, s.
    pub fn time_s(&self) -> f64 {
        self.substep_count as f64 * self.physics_dt_s
    }

    /// The seed it was made with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// What the vehicle can fly.
    pub fn limits(&self) -> VehicleLimits {
        self.limits
    }

    /// Largest horizontal speed, m/s (see [`VehicleLimits`]).
    pub fn max_speed_mps(&self) -> f64 {
        self.limits.max_horizontal_speed_mps
    }

    /// The true state now.
    pub fn truth(&self) -> TruthSample {
        let s = self.quad.state();
        TruthSample {
            time_s: self.time_s(),
            position_ned_m: s.position_ned_m,
            velocity_ned_mps: s.velocity_ned_mps,
            attitude: s.attitude,
        }
    }

    /// The physical body (motor speeds, contact, …).
    pub fn body(&self) -> &crate::physics::BodyState {
        self.quad.state()
    }

    /// The battery.
    pub fn battery(&self) -> &Battery {
        self.quad.battery()
    }

    /// Whether a take-off is under way (ArduCopter's MAV_LANDED_STATE_TAKEOFF).
    pub fn taking_off(&self) -> bool {
        self.fc.taking_off()
    }

    /// The flight controller's internals.
    pub fn fc_telemetry(&self) -> FcTelemetry {
        self.fc.telemetry()
    }

    /// The last actuator outputs (0–1), `None` when disarmed.
    pub fn actuators(&self) -> Option<[f64; 4]> {
        self.actuators
    }

    /// The LED as last commanded.
    pub fn led(&self) -> LedCommand {
        self.led
    }

    /// The localization source's name (`truth`, `camera`).
    pub fn localization_name(&self) -> &'static str {
        self.source.name()
    }

    /// Whether the flight controller's position estimate is healthy (enough recent fixes).
    pub fn estimate_healthy(&self) -> bool {
        let now = self.time_s();
        self.fixes_received >= HEALTHY_MIN_FIXES
            && self.last_fix_arrival_s.is_some_and(|t| now - t <= HEALTHY_MAX_AGE_S)
    }

    fn in_blackout(&self, t: f64) -> bool {
        self.blackout.is_some_and(|(start, dur)| t >= start && t < start + dur)
    }

    /// Advances by one flight-controller loop (1/`SCHED_LOOP_RATE`).
    pub fn step(&mut self) {
        let dt = self.physics_dt_s;
        for _ in 0..self.substeps {
            let d = self.disturbance.step(dt);
            self.quad.step(self.actuators, &d, dt);
            self.substep_count += 1;
            let truth = self.truth();
            if let Some(fix) = self.source.poll(&truth) {
                self.in_flight.push_back(fix);
            }
            if let Some(z) = self.source.poll_height(&truth) {
                self.fc.fuse_height(z);
            }
        }
        let now = self.time_s();
        while let Some(fix) = self.in_flight.front().copied() {
            if fix.arrival_time_s > now + 1e-12 {
                break;
            }
            self.in_flight.pop_front();
            if self.in_blackout(fix.arrival_time_s) {
                continue;
            }
            self.fc.fuse_position(&fix.position_ned_m);
            self.last_fix_arrival_s = Some(fix.arrival_time_s);
            self.fixes_received += 1;
        }
        let s = self.quad.state();
        let (gyro, accel) = self.disturbance.imu(s.rate_body_radps, self.quad.specific_force_body_mps2());
        let b = self.quad.battery();
        let sensors = SensorInput {
            gyro_body_radps: gyro,
            accel_body_mps2: accel,
            attitude: s.attitude,
            battery_v: b.voltage_v,
            battery_a: b.current_a,
            battery_resistance_ohm: b.spec.resistance_ohm,
        };
        let lost =
            self.last_fix_arrival_s.is_none_or(|t| now - t > crate::flight_controller::POSITION_LOST_S);
        self.fc.set_position_lost(lost);
        self.actuators = self.fc.update(&sensors);
    }

    /// Steps until the clock reads at least `time_s`.
    pub fn run_until(&mut self, time_s: f64) {
        let half = 0.5 * self.physics_dt_s;
        while self.time_s() + half < time_s {
            self.step();
        }
    }
}

impl Vehicle for SimVehicle {
    type Error = SimError;

    fn arm(&mut self) -> Result<(), SimError> {
        let healthy = self.estimate_healthy();
        self.fc.arm(healthy)
    }

    fn set_mode(&mut self, mode: FlightMode) -> Result<(), SimError> {
        self.fc.set_mode(mode)
    }

    fn takeoff(&mut self, altitude_m: f64) -> Result<(), SimError> {
        self.fc.takeoff(altitude_m)
    }

    fn send_setpoint(&mut self, setpoint: &NedSetpoint) -> Result<(), SimError> {
        if !setpoint.is_finite() {
            return Err(SimError::CommandRejected {
                command: "send_setpoint",
                reason: "non-finite value".into(),
            });
        }
        self.fc.set_target(
            setpoint.position_m,
            setpoint.velocity_mps,
            setpoint.acceleration_mps2.unwrap_or_else(nalgebra::Vector3::zeros),
        );
        Ok(())
    }

    fn land(&mut self) -> Result<(), SimError> {
        self.fc.set_mode(FlightMode::Land)
    }

    fn set_led(&mut self, led: LedCommand) -> Result<(), SimError> {
        self.led = led;
        Ok(())
    }

    fn state(&mut self) -> Result<VehicleState, SimError> {
        let now = self.time_s();
        let est = self.fc.estimator();
        Ok(VehicleState {
            time_s: now,
            armed: self.fc.armed(),
            mode: self.fc.mode(),
            position_ned_m: est.position_ned_m(),
            velocity_ned_mps: est.velocity_ned_mps(),
            true_position_ned_m: Some(self.quad.state().position_ned_m),
            battery_v: self.quad.battery().voltage_v,
            battery_cells: self.fc.params().battery_cells,
            position_estimate_age_s: self.last_fix_arrival_s.map(|t| (now - t).max(0.0)),
            landed: self.fc.land_complete(),
        })
    }

    /// Steps the simulation until the clock reads at least `time_s` (in whole flight-controller
    /// loops of 2.5 ms); a time already past returns at once, as sleeping until it would.
    ///
    /// # Errors
    /// [`SimError::TimeTravel`] for a non-finite time.
    fn wait_until(&mut self, time_s: f64) -> Result<(), SimError> {
        if !time_s.is_finite() {
            return Err(SimError::TimeTravel { requested_s: time_s, now_s: self.time_s() });
        }
        self.run_until(time_s);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_pack_hovers_minutes_and_a_low_one_less() {
        let full = hover_endurance_s(&SimConfig::default(), 3.7).unwrap();
        // DESIGN §5: one 650 mAh 2S pack hovers the 153 g FLS for about 4–5 minutes.
        assert!((180.0..420.0).contains(&full), "{full} s");
        let low =
            hover_endurance_s(&SimConfig { initial_battery_v: 7.7, ..SimConfig::default() }, 3.7).unwrap();
        assert!(low < 0.5 * full, "{low} vs {full}");
        assert_eq!(
            hover_endurance_s(&SimConfig { initial_battery_v: 7.3, ..SimConfig::default() }, 3.7).unwrap(),
            0.0
        );
    }

    #[test]
    fn config_validation_names_the_field() {
        let mut c = SimConfig { physics_rate_hz: 1000.0, ..Default::default() };
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("physics_rate_hz") && e.contains("1000"), "{e}");
        c.physics_rate_hz = 1200.0;
        c.initial_battery_v = 9.0;
        assert!(c.validate().unwrap_err().to_string().contains("initial_battery_v"));
        c.initial_battery_v = 7.55;
        c.blackout = Some((25.0, 0.0));
        assert!(c.validate().unwrap_err().to_string().contains("blackout.duration_s"));
        c.blackout = Some((25.0, 2.0));
        c.validate().unwrap();
    }

    #[test]
    fn config_round_trips_through_json() {
        let c = SimConfig { seed: 9, blackout: Some((1.0, 2.0)), ..Default::default() };
        let text = serde_json::to_string(&c).unwrap();
        let back: SimConfig = serde_json::from_str(&text).unwrap();
        assert_eq!(
            (back.seed, back.blackout, back.airframe.clone()),
            (c.seed, c.blackout, c.airframe.clone())
        );
        // serde_json parses floats to within an ulp or so, not always bit-exactly.
        for ((n1, v1), (n2, v2)) in back.params.iter().zip(c.params.iter()) {
            assert_eq!(n1, n2);
            assert!((v1 - v2).abs() <= 1e-12 * v2.abs().max(1.0), "{n1}");
        }
        let partial: SimConfig = serde_json::from_str(r#"{"seed": 3}"#).unwrap();
        assert_eq!(partial.seed, 3);
        assert_eq!(partial.params.len(), Params::fls_default().len());
    }

    #[test]
    fn a_vehicle_stands_on_its_takeoff_spot_and_a_bad_spot_is_refused() {
        let mut v =
            SimVehicle::new(SimConfig { takeoff_spot_ne_m: [-0.6, 0.45], ..Default::default() }).unwrap();
        let s = v.state().unwrap();
        let p = s.true_position_ned_m.unwrap();
        assert!((p.x + 0.6).abs() < 1e-12 && (p.y - 0.45).abs() < 1e-12, "{s:?}");
        // The flight controller's estimate follows once position fixes arrive.
        v.wait_until(1.0).unwrap();
        let e = v.state().unwrap().position_ned_m;
        assert!((e.x + 0.6).abs() < 0.05 && (e.y - 0.45).abs() < 0.05, "{e:?}");
        let err = SimVehicle::new(SimConfig { takeoff_spot_ne_m: [f64::NAN, 0.0], ..Default::default() })
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("takeoff_spot_ne_m.north"), "{err}");
    }

    #[test]
    fn limits_of_the_fls() {
        let l = vehicle_limits(&SimConfig::default()).unwrap();
        assert!(l.max_horizontal_speed_mps > 5.0 && l.max_horizontal_speed_mps <= 10.0);
        assert_eq!(l.max_climb_mps, 2.5);
        assert_eq!(l.max_descent_mps, 1.5);
    }

    #[test]
    fn blackouts_parse_from_start_and_duration() {
        assert_eq!(parse_blackout("25:2").unwrap(), (25.0, 2.0));
        assert_eq!(parse_blackout(" 0 : 0.5 ").unwrap(), (0.0, 0.5));
        let bad = [("25", "expected"), ("a:2", "expected"), ("-1:2", "START_S"), ("3:0", "DURATION_S")];
        for (text, says) in bad.into_iter().chain([("3:inf", "DURATION_S")]) {
            let e = parse_blackout(text).unwrap_err();
            assert!(e.starts_with(&format!("{text:?}: ")) && e.contains(says), "{e}");
        }
        assert_eq!(parse_takeoff_spot("0.6,-0.45").unwrap(), [0.6, -0.45]);
        assert!(parse_takeoff_spot("0.6").unwrap_err().starts_with("\"0.6\": expected NORTH,EAST"));
        assert!(parse_takeoff_spot("a,b").is_err());
    }
}
