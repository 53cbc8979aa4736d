//! The mission runner: the reference flight procedure (DESIGN §5) against any [`Vehicle`].
//! (Its settings are in `config`, what it reports in `report`, its stages in flight order in
//! `stages`; the flight loop's shared machinery stays in this file, over 700 lines, because the
//! stages share one state machine's private state.)
//!
//! Sequence: preflight (a valid position estimate, battery above the threshold) → GUIDED → arm
//! (retries) → take off to `takeoff_altitude_m` and wait until reached → fly to the trajectory's
//! start over `approach_s` (interpolated setpoints at the trajectory's fps, so the stream never
//! jumps) → hold `hold_s` → fly the trajectory `repeat` times (setpoint `k` of a pass due `k·τ`
//! after the pass starts; the last pass skips its RETURN fragments; LED on only while a LIT
//! fragment's setpoint is active, in that fragment's colour and brightness from the
//! [`LedPlan`](crate::led::LedPlan)) → back to the hover point above the takeoff spot over `return_s`,
//! hover `hover_s` → LAND → wait for disarm.
//!
//! The runner ticks at `log_rate_hz` through [`Vehicle::wait_until`] and logs one [`FlightRow`] per
//! tick, in the letter frame, from before arming until after the disarm. On every tick in the air it
//! checks the failsafes (DESIGN §5): battery below `min_cell_voltage_v` per cell, no valid position
//! estimate for `localization_timeout_s`, the operator interrupt. Each one lands the vehicle and is
//! named in the [`MissionReport`]; so is a wait that times out. The runner never reads a clock of
//! its own: the vehicle's clock is the only time, so a simulated mission is deterministic.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use fls_core::flight_log::{FlightRow, Phase};
use fls_core::frames::{letter_from_ned, ned_from_letter, ned_velocity_from_letter};
use fls_core::vehicle::{FlightMode, LedCommand, NedSetpoint, Vehicle, VehicleState};
use fls_core::{SegmentState, Trajectory};
use nalgebra::{Point3, Vector3};

use crate::gate::FleetMember;
use crate::led::ResolvedLedPlan;
use crate::tracking::{AxisLead, OuterState};
use crate::OffboardError;

mod config;
mod guards;
mod report;
mod stages;

pub use config::MissionConfig;
pub use guards::{FlightBox, SOURCE_MOVE_MIN_M, SOURCE_MOVE_SHARE};
pub use report::{Failsafe, LedEvent, MissionReport};

/// Why the flight loop stopped early.
enum Stop {
    Failsafe(Failsafe),
    Link(String),
}

/// Which checks a tick runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Checks {
    /// Before takeoff: only the operator interrupt.
    Ground,
    /// From arming until LAND: every failsafe.
    Air,
    /// While landing and after: none (a landing is never interrupted).
    None,
}

/// One setpoint of a stream: due time after the stream's start, letter-frame position and
/// velocity, and the trajectory fragment it belongs to (`None` for the approach, hold and return),
/// whose style the LED shows while it is active.
#[derive(Debug, Clone, Copy)]
struct StreamPoint {
    due_s: f64,
    position: Point3<f64>,
    velocity: Vector3<f64>,
    /// The acceleration feed-forward; `None` when the trajectory carries none (then nothing of the
    /// mission sends one).
    acceleration: Option<Vector3<f64>>,
    /// The plan's point (logged as the setpoint); differs from `position` when the lead moves it.
    logged: Point3<f64>,
    fragment: Option<usize>,
}

/// The mission runner. Build it with the config, optionally an interrupt flag and an observer, then
/// [`MissionRunner::fly`].
pub struct MissionRunner<'o> {
    config: MissionConfig,
    interrupt: Option<Arc<AtomicBool>>,
    observer: Option<Observer<'o>>,
    fleet: Option<FleetMember>,
}

/// A callback that sees every logged row.
type Observer<'o> = Box<dyn FnMut(&FlightRow) + 'o>;

impl std::fmt::Debug for MissionRunner<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MissionRunner")
            .field("config", &self.config)
            .field("interrupt", &self.interrupt)
            .field("observer", &self.observer.is_some())
            .finish()
    }
}

impl<'o> MissionRunner<'o> {
    /// A runner with these settings.
    pub fn new(config: MissionConfig) -> Self {
        Self { config, interrupt: None, observer: None, fleet: None }
    }

    /// The operator-interrupt flag: when it reads true on any tick, the vehicle lands
    /// (failsafe `interrupt`).
    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
    }

    /// A callback that sees every logged row as it is logged (e.g. for a progress bar).
    pub fn with_observer(mut self, observer: impl FnMut(&FlightRow) + 'o) -> Self {
        self.observer = Some(Box::new(observer));
        self
    }

    /// Flies as one of several vehicles started together in real time (`crate::fleet`): the log
    /// clock starts at the fleet's zero, the first pass waits at the fleet's start gate, and a
    /// failsafe raises the fleet's alarm so the others land.
    pub(crate) fn in_fleet(mut self, member: FleetMember) -> Self {
        self.fleet = Some(member);
        self
    }

    /// The settings.
    pub fn config(&self) -> &MissionConfig {
        &self.config
    }

    /// Flies the mission. Returns an error only when the settings or the trajectory are unusable;
    /// anything that goes wrong in flight ends in a landing and is reported.
    pub fn fly<V: Vehicle>(
        &mut self,
        vehicle: &mut V,
        trajectory: &Trajectory,
    ) -> Result<MissionReport, OffboardError> {
        self.config.validate()?;
        trajectory
            .validate("trajectory")
            .map_err(|e| OffboardError::InvalidTrajectory { message: e.to_string() })?;
        let led_plan = self.config.led.resolve(trajectory)?;
        let mut flight = Flight {
            vehicle,
            cfg: &self.config,
            interrupt: self.interrupt.as_deref(),
            observer: self.observer.as_deref_mut(),
            fleet: self.fleet.as_ref(),
            t0_s: 0.0,
            n_log: 0,
            rows: Vec::new(),
            phase: Phase::Ground,
            pass: 0,
            sp_letter: Point3::origin(),
            last_sent: None,
            led_plan: &led_plan,
            led: LedCommand::OFF,
            led_events: Vec::new(),
            checks: Checks::Ground,
            battery_low_since: None,
            last_state: None,
            setpoints_sent: 0,
            max_step_m: 0.0,
            led_on_ticks: 0,
            arm_attempts: 0,
            armed_at_s: None,
            disarmed_at_s: None,
            lead: AxisLead::ZERO,
            outer: OuterState::default(),
            last_send_s: None,
            source_fault: None,
            source_off_since: None,
            source_track: std::collections::VecDeque::new(),
            source_stale_since: None,
            fence: None,
            fence_breach: None,
            fc_mode_change: None,
        };
        let mut failsafe = None;
        let mut error = None;
        let mut passes_completed = 0;
        match flight.run(trajectory, &mut passes_completed) {
            Ok(()) => {}
            Err(Stop::Failsafe(f)) => failsafe = Some(f),
            Err(Stop::Link(message)) => {
                failsafe = Some(Failsafe::Link);
                error = Some(message);
            }
        }
        if failsafe.is_some() {
            if let Some(member) = &self.fleet {
                member.raise_alarm();
            }
        }
        if failsafe == Some(Failsafe::Fence) {
            error = error.or(flight.fence_breach.take());
        }
        if failsafe == Some(Failsafe::FlightController) {
            error = error.or(flight.fc_mode_change.take());
        }
        if failsafe == Some(Failsafe::PositionSource) {
            // Land on the flight controller's own estimate, not on the lying source.
            flight.vehicle.distrust_position_source();
            error = error.or(flight.source_fault.take());
        }
        let landed = flight.finish(&mut failsafe, &mut error);
        let end_s = flight.last_state.as_ref().map_or(flight.t0_s, |s| s.time_s);
        let flight_s = match (flight.armed_at_s, flight.disarmed_at_s) {
            (Some(a), Some(d)) => d - a,
            (Some(a), None) => end_s - a,
            _ => 0.0,
        };
        let tau = trajectory.tau_s();
        let pass_setpoints = trajectory.fragments.iter().filter(|f| f.state != SegmentState::Return);
        let illumination_s = pass_setpoints.map(|f| f.positions.len()).sum::<usize>() as f64 * tau;
        Ok(MissionReport {
            armed: flight.armed_at_s.is_some(),
            landed,
            failsafe,
            error,
            repeats: self.config.repeat,
            passes_completed,
            flight_s,
            illumination_s,
            led_on_s: flight.led_on_ticks as f64 / flight.cfg.log_rate_hz,
            arm_attempts: flight.arm_attempts,
            setpoints_sent: flight.setpoints_sent,
            max_setpoint_step_m: flight.max_step_m,
            led_fragments: led_plan.lit_styles(),
            led_commands: flight.led_events,
            lead: flight.lead,
            rows: flight.rows,
        })
    }
}

/// Flies `trajectory` with `config` and no interrupt flag: `MissionRunner::new(config).fly(…)`.
pub fn fly_mission<V: Vehicle>(
    vehicle: &mut V,
    trajectory: &Trajectory,
    config: &MissionConfig,
) -> Result<MissionReport, OffboardError> {
    MissionRunner::new(config.clone()).fly(vehicle, trajectory)
}

/// The setpoints of one pass of the trajectory, due `k·τ` after the pass starts (k = 1, 2, …);
/// with `skip_return` the RETURN fragments are left out (the last pass, DESIGN §5).
fn pass_stream(trajectory: &Trajectory, skip_return: bool) -> Vec<StreamPoint> {
    let tau = trajectory.tau_s();
    trajectory
        .fragments
        .iter()
        .enumerate()
        .filter(|(_, f)| !(skip_return && f.state == SegmentState::Return))
        .flat_map(|(i, f)| {
            f.positions
                .iter()
                .zip(&f.velocities)
                .enumerate()
                .map(move |(j, (p, v))| (i, *p, *v, f.accelerations.as_ref().map(|a| a[j])))
        })
        .enumerate()
        .map(|(k, (fragment, position, velocity, acceleration))| StreamPoint {
            due_s: (k + 1) as f64 * tau,
            position,
            velocity,
            acceleration,
            logged: position,
            fragment: Some(fragment),
        })
        .collect()
}

/// A smooth move from `from` to `to` over `duration_s` sampled every `tau_s` (due τ, 2τ, …, the
/// last exactly at `duration_s`): the cubic smoothstep 3s² − 2s³, which starts and ends at rest, with
/// its derivative as the velocity feed-forward (and, with `feed_forward`, its second derivative as
/// the acceleration). The largest step between setpoints is 1.5·|to − from|·τ/duration (the peak
/// speed of the smoothstep times τ).
fn move_stream(
    from: Point3<f64>,
    to: Point3<f64>,
    duration_s: f64,
    tau_s: f64,
    feed_forward: bool,
) -> Vec<StreamPoint> {
    let n = (duration_s / tau_s).ceil().max(1.0) as usize;
    let delta = to - from;
    (1..=n)
        .map(|k| {
            let t = (k as f64 * tau_s).min(duration_s);
            let s = t / duration_s;
            let shape = s * s * (3.0 - 2.0 * s);
            let rate = 6.0 * s * (1.0 - s) / duration_s;
            let accel = 6.0 * (1.0 - 2.0 * s) / (duration_s * duration_s);
            StreamPoint {
                due_s: t,
                position: from + delta * shape,
                velocity: delta * rate,
                acceleration: feed_forward.then(|| delta * accel),
                logged: from + delta * shape,
                fragment: None,
            }
        })
        .collect()
}

impl<V: Vehicle> Flight<'_, '_, V> {
    /// Lands whatever happened, unless the vehicle never left the ground, then stays a moment on
    /// the ground; whether it armed, flew and was confirmed landed (a vehicle that never armed has
    /// not landed). A landing that times out or loses the link adds its
    /// failsafe (and the link's message) when none came before.
    fn finish(&mut self, failsafe: &mut Option<Failsafe>, error: &mut Option<String>) -> bool {
        let airborne = self.armed_at_s.is_some();
        let landed = if airborne {
            match self.land() {
                Ok(true) => true,
                Ok(false) => {
                    *failsafe = failsafe.or(Some(Failsafe::LandTimeout));
                    false
                }
                Err(message) => {
                    if error.is_none() {
                        *error = Some(message);
                    }
                    *failsafe = failsafe.or(Some(Failsafe::Link));
                    false
                }
            }
        } else {
            // Never armed: it stayed on the ground, but nothing flew, so nothing landed.
            false
        };
        if landed || !airborne {
            // A short stretch on the ground after the disarm (or before giving up on the ground).
            if let Err(Stop::Link(message)) = self.ground_for(self.cfg.ground_s) {
                *error = error.take().or(Some(message));
            }
        }
        landed
    }
}

struct Flight<'a, 'o, V: Vehicle> {
    /// Why the position source was found lying ([`Failsafe::PositionSource`]).
    source_fault: Option<String>,
    /// Since when the estimate has been farther than `source_follow_m` from the setpoint.
    source_off_since: Option<f64>,
    /// The estimate and the setpoint (letter frame) over the last 2·`source_follow_s`.
    source_track: std::collections::VecDeque<(f64, Point3<f64>, Point3<f64>)>,
    /// Since when the estimate has not changed at all (stale telemetry).
    source_stale_since: Option<f64>,
    /// The flight's own geofence, from the preflight on.
    fence: Option<FlightBox>,
    /// Where the estimate left it.
    fence_breach: Option<String>,
    /// What the flight controller did on its own ([`Failsafe::FlightController`]).
    fc_mode_change: Option<String>,
    vehicle: &'a mut V,
    cfg: &'a MissionConfig,
    interrupt: Option<&'a AtomicBool>,
    observer: Option<&'a mut (dyn FnMut(&FlightRow) + 'o)>,
    fleet: Option<&'a FleetMember>,
    /// The vehicle time of log tick 0, s.
    t0_s: f64,
    /// Ticks logged so far.
    n_log: u64,
    rows: Vec<FlightRow>,
    phase: Phase,
    pass: u32,
    /// The current setpoint, letter frame (logged in `sp_*`).
    sp_letter: Point3<f64>,
    last_sent: Option<Point3<f64>>,
    /// The style of each fragment.
    led_plan: &'a ResolvedLedPlan,
    /// The LED command in effect (logged as `led` = its `on`).
    led: LedCommand,
    led_events: Vec<LedEvent>,
    /// Which checks run on each tick.
    checks: Checks,
    battery_low_since: Option<f64>,
    last_state: Option<VehicleState>,
    setpoints_sent: u64,
    max_step_m: f64,
    led_on_ticks: u64,
    arm_attempts: u32,
    armed_at_s: Option<f64>,
    disarmed_at_s: Option<f64>,
    /// The lead the measured passes flew with.
    lead: AxisLead,
    /// The outer loop's state and the time of the last setpoint.
    outer: OuterState,
    last_send_s: Option<f64>,
}

fn link<E: std::error::Error>(what: &str) -> impl FnOnce(E) -> Stop + '_ {
    move |e| Stop::Link(format!("{what}: {e}"))
}

impl<V: Vehicle> Flight<'_, '_, V> {
    fn alt(&self) -> f64 {
        self.cfg.takeoff_altitude_m
    }

    fn next_log_time(&self) -> f64 {
        self.t0_s + self.n_log as f64 / self.cfg.log_rate_hz
    }

    /// Waits for the next log tick, reads the state, logs a row and (when on) checks the failsafes.
    fn tick(&mut self) -> Result<VehicleState, Stop> {
        let t = self.next_log_time();
        self.vehicle.wait_until(t).map_err(link("wait"))?;
        let state = self.vehicle.state().map_err(link("read state"))?;
        self.n_log += 1;
        let truth = state.true_position_ned_m.unwrap_or(state.position_ned_m);
        let p = letter_from_ned(&truth, self.alt());
        let e = letter_from_ned(&state.position_ned_m, self.alt());
        let row = FlightRow {
            t_s: t - self.t0_s,
            x_m: p.x,
            y_m: p.y,
            z_m: p.z,
            est_x_m: e.x,
            est_y_m: e.y,
            est_z_m: e.z,
            sp_x_m: self.sp_letter.x,
            sp_y_m: self.sp_letter.y,
            sp_z_m: self.sp_letter.z,
            led: u8::from(self.led.on),
            battery_v: state.battery_v,
            mode: state.mode.name().to_string(),
            phase: self.phase,
            pass: if self.phase == Phase::Trajectory { self.pass } else { 0 },
        };
        if self.led.on {
            self.led_on_ticks += 1;
        }
        if let Some(obs) = self.observer.as_mut() {
            obs(&row);
        }
        self.rows.push(row);
        self.last_state = Some(state.clone());
        match self.checks {
            Checks::Air => self.check(&state)?,
            Checks::Ground if self.interrupted() => return Err(Stop::Failsafe(Failsafe::Interrupt)),
            Checks::Ground | Checks::None => {}
        }
        Ok(state)
    }

    fn interrupted(&self) -> bool {
        self.interrupt.is_some_and(|f| f.load(Ordering::SeqCst))
    }

    fn battery_low(&self, state: &VehicleState) -> bool {
        let cells = if state.battery_cells == 0 { 2 } else { state.battery_cells };
        state.battery_v < self.cfg.min_cell_voltage_v * f64::from(cells)
    }

    fn check(&mut self, state: &VehicleState) -> Result<(), Stop> {
        if self.interrupted() {
            return Err(Stop::Failsafe(Failsafe::Interrupt));
        }
        if self.battery_low(state) {
            let since = *self.battery_low_since.get_or_insert(state.time_s);
            if state.time_s - since >= self.cfg.battery_low_for_s {
                return Err(Stop::Failsafe(Failsafe::Battery));
            }
        } else {
            self.battery_low_since = None;
        }
        match state.position_estimate_age_s {
            Some(age) if age <= self.cfg.localization_timeout_s => {}
            _ => return Err(Stop::Failsafe(Failsafe::Localization)),
        }
        if state.armed && matches!(state.mode, FlightMode::Land | FlightMode::Other(_)) {
            self.fc_mode_change = Some(format!(
                "the flight controller switched to {} on its own in the air (its geofence or another of its failsafes)",
                state.mode.name()
            ));
            return Err(Stop::Failsafe(Failsafe::FlightController));
        }
        if let Some(fence) = &self.fence {
            let est = letter_from_ned(&state.position_ned_m, self.alt());
            if let Some(outside) = fence.outside(&est) {
                self.fence_breach = Some(outside);
                return Err(Stop::Failsafe(Failsafe::Fence));
            }
        }
        self.check_source_follows(state)
    }

    /// Logs ticks in the current phase for `duration_s`.
    fn ground_for(&mut self, duration_s: f64) -> Result<(), Stop> {
        let end = self.next_log_time() + duration_s;
        while self.next_log_time() < end - 1e-9 {
            self.tick()?;
        }
        Ok(())
    }

    /// Shows the style of `fragment` (off for `None` and for DARK and RETURN fragments), sending a
    /// command only when it differs from the one in effect: at a fragment boundary where the style
    /// changes, never within a fragment. `at_s` is the vehicle time of the change.
    fn set_led(&mut self, fragment: Option<usize>, at_s: f64) -> Result<(), Stop> {
        let cmd = fragment.map_or(LedCommand::OFF, |f| self.led_plan.command(f));
        if cmd != self.led {
            self.vehicle.set_led(cmd).map_err(link("set LED"))?;
            self.led = cmd;
            self.led_events.push(LedEvent {
                row: self.rows.len(),
                t_s: at_s - self.t0_s,
                pass: if self.phase == Phase::Trajectory { self.pass } else { 0 },
                fragment,
                command: cmd,
            });
        }
        Ok(())
    }

    fn send(&mut self, p: &StreamPoint, at_s: f64) -> Result<(), Stop> {
        self.set_led(p.fragment, at_s)?;
        let mut position = p.position;
        if let (Some(gains), Phase::Trajectory, Some(state)) =
            (self.cfg.tracking.outer, self.phase, self.last_state.as_ref())
        {
            let est = letter_from_ned(&state.position_ned_m, self.alt());
            let dt = self.last_send_s.map_or(0.0, |t| at_s - t);
            position += self.outer.correct(&gains, p.logged - est, dt);
        }
        self.last_send_s = Some(at_s);
        let sp = NedSetpoint {
            position_m: ned_from_letter(&position, self.alt()),
            velocity_mps: ned_velocity_from_letter(&p.velocity),
            acceleration_mps2: p.acceleration.as_ref().map(ned_velocity_from_letter),
        };
        self.vehicle.send_setpoint(&sp).map_err(link("send setpoint"))?;
        if let Some(last) = self.last_sent {
            self.max_step_m = self.max_step_m.max((p.position - last).norm());
        }
        self.last_sent = Some(p.position);
        self.sp_letter = p.logged;
        self.setpoints_sent += 1;
        Ok(())
    }

    /// Plan − estimate (letter frame) at each point's due time, from the rows logged since
    /// `first_row` while `points` were streamed from `start_s` (the nearest row in time).
    fn pass_errors(
        &self,
        first_row: usize,
        start_s: f64,
        points: &[StreamPoint],
    ) -> Vec<Option<Vector3<f64>>> {
        let rows = &self.rows[first_row.min(self.rows.len())..];
        points
            .iter()
            .map(|p| {
                let t = start_s + p.due_s - self.t0_s;
                let i = rows.partition_point(|r| r.t_s < t);
                let near = [i.checked_sub(1), Some(i)]
                    .into_iter()
                    .flatten()
                    .filter_map(|k| rows.get(k))
                    .min_by(|a, b| (a.t_s - t).abs().total_cmp(&(b.t_s - t).abs()))?;
                ((near.t_s - t).abs() <= 1.0 / self.cfg.log_rate_hz)
                    .then(|| p.logged - Point3::new(near.est_x_m, near.est_y_m, near.est_z_m))
            })
            .collect()
    }

    /// Streams the hold at the start in whole setpoint periods until the fleet's start gate opens
    /// (every vehicle at its start, `crate::fleet`). Returns where the streamed hold ends and the
    /// fleet's start (vehicle clock); `late_start` when the gate stays shut for its timeout.
    fn wait_at_gate(
        &mut self,
        member: &FleetMember,
        start_s: f64,
        hold: &StreamPoint,
        tau_s: f64,
    ) -> Result<(f64, f64), Stop> {
        member.gate.arrive(member.index, start_s);
        let n = (crate::gate::GATE_POLL_S / tau_s).ceil().max(1.0) as usize;
        let chunk: Vec<StreamPoint> =
            (1..=n).map(|k| StreamPoint { due_s: k as f64 * tau_s, ..*hold }).collect();
        let chunk_s = n as f64 * tau_s;
        let mut until = start_s;
        loop {
            if let Some(at) = member.gate.start_time() {
                return Ok((until, at));
            }
            if until - start_s > member.gate.timeout_s() {
                return Err(Stop::Failsafe(Failsafe::LateStart));
            }
            self.stream(until, &chunk, chunk_s)?;
            until += chunk_s;
        }
    }

    /// Streams `points` (due times after `start_s`) while logging ticks, until `start_s + duration_s`.
    /// A setpoint due at the same time as a tick is sent first, so the row shows it.
    fn stream(&mut self, start_s: f64, points: &[StreamPoint], duration_s: f64) -> Result<(), Stop> {
        let end = start_s + duration_s;
        let mut k = 0;
        loop {
            let next_log = self.next_log_time();
            match points.get(k) {
                Some(p) if start_s + p.due_s <= next_log || next_log >= end => {
                    self.vehicle.wait_until(start_s + p.due_s).map_err(link("wait"))?;
                    self.send(p, start_s + p.due_s)?;
                    k += 1;
                }
                _ if next_log < end => {
                    self.tick()?;
                }
                _ => return Ok(()),
            }
        }
    }

    /// Waits (logging) until `done` holds, at most `timeout_s`; `Ok(None)` on timeout.
    fn wait_for(
        &mut self,
        timeout_s: f64,
        mut done: impl FnMut(&VehicleState) -> bool,
    ) -> Result<Option<VehicleState>, Stop> {
        let deadline = self.next_log_time() + timeout_s;
        loop {
            let state = self.tick()?;
            if done(&state) {
                return Ok(Some(state));
            }
            // Judged on the log schedule, not the vehicle's clock, so a vehicle whose clock stalls
            // cannot make this wait forever.
            if self.next_log_time() >= deadline {
                return Ok(None);
            }
        }
    }

    fn run(&mut self, trajectory: &Trajectory, passes_completed: &mut u32) -> Result<(), Stop> {
        let hover_letter = self.preflight()?;
        self.fence = Some(FlightBox::of(trajectory, hover_letter, self.alt(), self.cfg.fence_margin_m));
        self.arm()?;
        let state = self.take_off(hover_letter)?;
        let pass_start = self.approach_and_hold(trajectory, &state)?;
        let pass_start = self.fly_passes(trajectory, pass_start, passes_completed)?;
        self.return_to(trajectory, hover_letter, pass_start)
    }

    /// LAND and wait for touchdown and disarm. `Ok(true)` when landed and disarmed in time.
    fn land(&mut self) -> Result<bool, String> {
        self.checks = Checks::None;
        self.pass = 0;
        self.phase = Phase::Land;
        let now_s = self.last_state.as_ref().map_or(self.next_log_time(), |s| s.time_s);
        let led_off = self.set_led(None, now_s);
        let land = self.vehicle.land().map_err(|e| format!("land: {e}"));
        // Keep logging even when a command failed: the state may still tell us we are down.
        let mut first_error = match (led_off, land) {
            (Err(Stop::Link(m)), _) | (_, Err(m)) => Some(m),
            _ => None,
        };
        let timeout = self.cfg.land_timeout_s;
        let result = self.wait_for(timeout, |s| !s.armed && s.landed);
        let landed = match result {
            Ok(Some(state)) => {
                self.disarmed_at_s = Some(state.time_s);
                true
            }
            Ok(None) => false,
            Err(Stop::Link(m)) => {
                first_error = first_error.or(Some(m));
                false
            }
            Err(Stop::Failsafe(_)) => false,
        };
        self.phase = Phase::Ground;
        match first_error {
            Some(m) if !landed => Err(m),
            _ => Ok(landed),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn default_config_is_valid_and_round_trips() {
        let c = MissionConfig::default();
        c.validate().unwrap();
        let text = serde_json::to_string(&c).unwrap();
        let back: MissionConfig = serde_json::from_str(&text).unwrap();
        assert_eq!(back, c);
        // Missing fields take their defaults.
        let partial: MissionConfig = serde_json::from_str(r#"{"repeat": 2}"#).unwrap();
        assert_eq!(partial.repeat, 2);
        assert_eq!(partial.takeoff_altitude_m, 1.0);
    }

    #[test]
    fn validate_names_field_value_and_bound() {
        let c = MissionConfig { log_rate_hz: 50.0, ..Default::default() };
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("log_rate_hz") && e.contains("50") && e.contains("100"), "{e}");
        let c = MissionConfig { repeat: 0, ..Default::default() };
        assert!(c.validate().unwrap_err().to_string().contains("repeat"));
        let c = MissionConfig { approach_s: f64::NAN, ..Default::default() };
        assert!(c.validate().unwrap_err().to_string().contains("approach_s"));
    }

    #[test]
    fn move_stream_is_smooth_and_ends_on_target() {
        let from = Point3::new(0.0, 0.0, 0.0);
        let to = Point3::new(-0.2, 0.0, 0.0);
        let s = move_stream(from, to, 3.0, 1.0 / 30.0, false);
        assert_eq!(s.len(), 90);
        assert!((s.last().unwrap().position - to).norm() < 1e-12);
        assert!((s.last().unwrap().due_s - 3.0).abs() < 1e-12);
        let mut prev = from;
        for p in &s {
            assert!((p.position - prev).norm() <= 1.5 * 0.2 / 90.0 + 1e-12);
            prev = p.position;
        }
    }

    #[test]
    fn failsafe_names() {
        assert_eq!(Failsafe::Battery.as_str(), "battery");
        assert_eq!(Failsafe::Localization.as_str(), "localization");
        assert_eq!(Failsafe::Interrupt.as_str(), "interrupt");
        assert_eq!(serde_json::to_string(&Some(Failsafe::Battery)).unwrap(), "\"battery\"");
    }
}
