//! The mission's stages in flight order, as [`Flight::run`](super) calls them: preflight, arm,
//! take-off, approach and hold, the passes (with the rehearsal, the lead and the learning of the
//! tracking levers), the return. The stream, the ticks and the failsafe checks are `super`'s.

use fls_core::flight_log::Phase;
use fls_core::frames::letter_from_ned;
use fls_core::vehicle::{FlightMode, Vehicle, VehicleState};
use fls_core::Trajectory;
use nalgebra::{Point3, Vector3};

use super::{link, move_stream, pass_stream, Checks, Failsafe, Flight, Stop, StreamPoint};
use crate::tracking::{identify_lead, AxisLead, Lead, Learning, Timeline};

impl<V: Vehicle> Flight<'_, '_, V> {
    /// On the ground: a valid position estimate (the reference waits for a healthy EKF) and a
    /// battery above the threshold. Returns the hover point above the takeoff spot, letter frame,
    /// where the mission starts and ends.
    pub(super) fn preflight(&mut self) -> Result<Point3<f64>, Stop> {
        let cfg = self.cfg;
        let first = self.vehicle.state().map_err(link("read state"))?;
        self.t0_s = self.fleet.and_then(|m| m.log_zero_s).unwrap_or(first.time_s);
        self.sp_letter = letter_from_ned(&first.position_ned_m, self.alt());
        self.last_state = Some(first);
        self.phase = Phase::Ground;
        self.ground_for(cfg.ground_s)?;
        let loc_ok =
            |s: &VehicleState| s.position_estimate_age_s.is_some_and(|a| a <= cfg.localization_timeout_s);
        let Some(state) = self.wait_for(cfg.preflight_timeout_s, loc_ok)? else {
            return Err(Stop::Failsafe(Failsafe::Localization));
        };
        if self.battery_low(&state) {
            return Err(Stop::Failsafe(Failsafe::Battery));
        }
        let home_ned = state.position_ned_m;
        Ok(letter_from_ned(&Point3::new(home_ned.x, home_ned.y, -self.alt()), self.alt()))
    }

    /// GUIDED, then arm with retries.
    pub(super) fn arm(&mut self) -> Result<(), Stop> {
        let cfg = self.cfg;
        self.vehicle.set_mode(FlightMode::Guided).map_err(link("set GUIDED"))?;
        while self.arm_attempts < cfg.arm_attempts {
            self.arm_attempts += 1;
            self.armed_at_s.get_or_insert(self.next_log_time());
            // A real link acknowledges the command before the heartbeat says "armed": give the
            // state up to one retry interval (at least one tick) to agree.
            if self.vehicle.arm().is_ok() && self.wait_for(cfg.arm_retry_interval_s, |s| s.armed)?.is_some() {
                return Ok(());
            }
            if self.arm_attempts < cfg.arm_attempts {
                let until = self.next_log_time() + cfg.arm_retry_interval_s;
                while self.next_log_time() < until {
                    self.tick()?;
                }
            }
        }
        self.armed_at_s = None;
        Err(Stop::Failsafe(Failsafe::ArmFailed))
    }

    /// Takes off to the hover point and waits until the altitude is reached.
    pub(super) fn take_off(&mut self, hover_letter: Point3<f64>) -> Result<VehicleState, Stop> {
        let cfg = self.cfg;
        self.checks = Checks::Air;
        self.phase = Phase::Takeoff;
        self.sp_letter = hover_letter;
        let ground_alt = self.last_state.as_ref().map_or(0.0, |s| -s.position_ned_m.z);
        self.vehicle.takeoff(self.alt()).map_err(link("take off"))?;
        let reached = self.alt() * cfg.takeoff_reached_fraction;
        let commanded_s = self.next_log_time();
        let deadline = commanded_s + cfg.takeoff_timeout_s;
        let mut checked = false;
        loop {
            let state = self.tick()?;
            let alt = -state.position_ned_m.z;
            if alt >= reached {
                return Ok(state);
            }
            // A climbing vehicle whose estimate stays on the ground is flown on positions that are
            // not its own: every second more it climbs on, faster (its controller winds up).
            if !checked && self.next_log_time() >= commanded_s + cfg.source_rise_s {
                checked = true;
                if alt - ground_alt >= cfg.source_rise_m {
                    continue;
                }
                self.source_fault = Some(format!(
                    "the position estimate rose {:.2} m in the {:.1} s after the takeoff command (at least {:.2} m expected): \
                     the position source does not follow this vehicle (or the vehicle does not climb)",
                    alt - ground_alt,
                    cfg.source_rise_s,
                    cfg.source_rise_m
                ));
                return Err(Stop::Failsafe(Failsafe::PositionSource));
            }
            if self.next_log_time() >= deadline {
                return Err(Stop::Failsafe(Failsafe::TakeoffTimeout));
            }
        }
    }

    /// Approaches the trajectory's start over `approach_s` from where the vehicle is, then holds
    /// there (in a fleet, until every vehicle is at its start). Returns when the first pass starts.
    pub(super) fn approach_and_hold(
        &mut self,
        trajectory: &Trajectory,
        state: &VehicleState,
    ) -> Result<f64, Stop> {
        let cfg = self.cfg;
        let tau = trajectory.tau_s();
        let feed_forward = trajectory.has_accelerations();
        let here = letter_from_ned(&state.position_ned_m, self.alt());
        self.phase = Phase::Approach;
        let start = self.next_log_time();
        self.stream(
            start,
            &move_stream(here, trajectory.start_position, cfg.approach_s, tau, feed_forward),
            cfg.approach_s,
        )?;
        self.phase = Phase::Hold;
        let start = start + cfg.approach_s;
        let hold = StreamPoint {
            due_s: 0.0,
            position: trajectory.start_position,
            velocity: Vector3::zeros(),
            acceleration: feed_forward.then(Vector3::zeros),
            logged: trajectory.start_position,
            fragment: None,
        };
        // In a fleet flown together, hold until every vehicle is at its start; they all start at
        // the gate's time.
        let (start, start_at) = match self.fleet {
            Some(member) => {
                let (holding_until, at) = self.wait_at_gate(member, start, &hold, tau)?;
                (holding_until, Some(at))
            }
            None => (start, cfg.start_at_s.map(|at| self.t0_s + at)),
        };
        // Whole setpoint periods only, so no hold setpoint falls after the hold ends.
        let hold_s = match start_at {
            Some(at) if at + 1e-9 < start + cfg.hold_s => return Err(Stop::Failsafe(Failsafe::LateStart)),
            Some(at) => at - start,
            None => cfg.hold_s,
        };
        let n_hold = (hold_s / tau + 1e-9).floor() as usize;
        let holds: Vec<StreamPoint> =
            (1..=n_hold).map(|k| StreamPoint { due_s: k as f64 * tau, ..hold }).collect();
        self.stream(start, &holds, hold_s)?;
        Ok(start + hold_s)
    }

    /// The passes to fly, in order: the rehearsal(s) (LED off, not measured) when the levers ask
    /// for them, then the measured passes (the last without its return unless `full_last_pass`);
    /// and the number of setpoints of a full pass.
    pub(super) fn pass_plan(&self, trajectory: &Trajectory) -> (Vec<(Phase, u32, Vec<StreamPoint>)>, usize) {
        let cfg = self.cfg;
        let tracking = cfg.tracking;
        let full = pass_stream(trajectory, false);
        let last_pass = pass_stream(trajectory, !cfg.last_pass_return);
        let mut passes: Vec<(Phase, u32, Vec<StreamPoint>)> = Vec::new();
        if tracking.rehearsal {
            let dark: Vec<StreamPoint> = full.iter().map(|p| StreamPoint { fragment: None, ..*p }).collect();
            // Learning needs one rehearsal flown with the lead to learn from before the first
            // measured pass.
            if tracking.learn {
                passes.push((Phase::Rehearsal, 0, dark.clone()));
            }
            passes.push((Phase::Rehearsal, 0, dark));
        }
        for pass in 1..=cfg.repeat {
            let skip_return = pass == cfg.repeat && !tracking.full_last_pass;
            passes.push((
                Phase::Trajectory,
                pass,
                if skip_return { last_pass.clone() } else { full.clone() },
            ));
        }
        (passes, full.len())
    }

    /// Flies the passes from `pass_start`: pass p starts where pass p − 1 ended, so setpoint k of
    /// every pass is due k·τ after its pass starts and the stream keeps its rhythm across passes.
    /// Returns when the last pass ended.
    pub(super) fn fly_passes(
        &mut self,
        trajectory: &Trajectory,
        mut pass_start: f64,
        passes_completed: &mut u32,
    ) -> Result<f64, Stop> {
        let tau = trajectory.tau_s();
        let tracking = self.cfg.tracking;
        let (passes, full_len) = self.pass_plan(trajectory);
        let mut learning = Learning::new(full_len);
        // All of them as one timeline, so a lead reaches across pass boundaries.
        let all: Vec<_> = passes
            .iter()
            .flat_map(|(_, _, ps)| ps.iter().map(|p| (p.position, p.velocity, p.acceleration)))
            .collect();
        let timeline = Timeline { points: &all, tau_s: tau };
        let mut lead = match tracking.lead {
            Lead::Fixed { horizontal_s, vertical_s } => AxisLead { horizontal_s, vertical_s },
            Lead::None | Lead::Identify => AxisLead::ZERO,
        };
        // With a rehearsal the lead comes in over its last quarter (learned on the first three).
        let rehearsal_len = if tracking.rehearsal { full_len } else { 0 };
        let ramp_from = rehearsal_len * 3 / 4;
        let ramp = |k: usize| {
            if k >= rehearsal_len {
                1.0
            } else if k < ramp_from {
                0.0
            } else {
                (k - ramp_from) as f64 / (rehearsal_len - ramp_from) as f64
            }
        };
        let mut offset = 0;
        for (i, (phase, pass, points)) in passes.iter().enumerate() {
            self.phase = *phase;
            self.pass = *pass;
            let duration = points.last().map_or(0.0, |p| p.due_s);
            let learned = &learning;
            let led = |range: std::ops::Range<usize>, lead: &AxisLead| -> Vec<StreamPoint> {
                range
                    .map(|j| {
                        let p = points[j];
                        let (position, velocity, acceleration) =
                            timeline.led(offset + j, lead, ramp(offset + j));
                        let sent = StreamPoint { position, velocity, acceleration, logged: p.position, ..p };
                        if !tracking.learn {
                            return sent;
                        }
                        let (du, dv, da) = learned.kinematics(j, tau);
                        StreamPoint {
                            position: position + du,
                            velocity: velocity + dv,
                            acceleration: acceleration.map(|a| a + da),
                            ..sent
                        }
                    })
                    .collect()
            };
            let first_row = self.rows.len();
            // The (first) rehearsal identifies the lead.
            let identify = *phase == Phase::Rehearsal && i == 0;
            if identify && tracking.lead == Lead::Identify {
                let head = led(0..ramp_from, &AxisLead::ZERO);
                self.stream(pass_start, &head, head.last().map_or(0.0, |p| p.due_s))?;
                lead = identify_lead(&self.rows[first_row..]).unwrap_or(AxisLead::ZERO);
                self.stream(pass_start, &led(ramp_from..points.len(), &lead), duration)?;
            } else {
                self.stream(pass_start, &led(0..points.len(), &lead), duration)?;
            }
            // Learn from every pass flown with the full lead (not from the first of two rehearsals).
            if tracking.learn && !identify {
                let errors = self.pass_errors(first_row, pass_start, points);
                learning.update(&errors);
            }
            pass_start += duration;
            offset += points.len();
            if *phase == Phase::Trajectory {
                *passes_completed = *pass;
            }
        }
        self.lead = lead;
        self.set_led(None, pass_start)?;
        Ok(pass_start)
    }

    /// Back to the hover point above the takeoff spot and hover (landing is `fly`'s).
    pub(super) fn return_to(
        &mut self,
        trajectory: &Trajectory,
        hover_letter: Point3<f64>,
        start: f64,
    ) -> Result<(), Stop> {
        let cfg = self.cfg;
        let tau = trajectory.tau_s();
        let feed_forward = trajectory.has_accelerations();
        self.phase = Phase::Return;
        self.pass = 0;
        let mut back = move_stream(self.sp_letter, hover_letter, cfg.return_s, tau, feed_forward);
        let n_hover = (cfg.hover_s / tau + 1e-9).floor() as usize;
        back.extend((1..=n_hover).map(|k| StreamPoint {
            due_s: cfg.return_s + k as f64 * tau,
            position: hover_letter,
            velocity: Vector3::zeros(),
            acceleration: feed_forward.then(Vector3::zeros),
            logged: hover_letter,
            fragment: None,
        }));
        self.stream(start, &back, cfg.return_s + cfg.hover_s)?;
        Ok(())
    }
}
