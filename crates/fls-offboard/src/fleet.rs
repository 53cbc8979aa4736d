//! Several FLSs flying one timed plan (issue 14): every vehicle runs the same mission on its own
//! trajectory, all starting their first pass at the same vehicle time, and a failsafe of one lands
//! all.
//!
//! [`fly_fleet`] is for vehicles that do not interact and replay exactly (the simulator: each FLS
//! is its own deterministic physics on a clock that starts at 0, so running them one after another
//! is the same as running them side by side). It flies each vehicle; if any ended in a failsafe, the
//! others are flown again from a fresh vehicle, interrupted at the moment the first failsafe fired,
//! which is what flying them together would have done (their flights are identical up to then).
//!
//! [`fly_together`] is for vehicles in real time (`fls fly` with several `--connect`): one thread a
//! vehicle, all clocks on one zero, a start gate where every vehicle holds at its start until the
//! last one is there, and one alarm that lands all when any fails safe.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use fls_core::flight_log::{FlightRow, Phase};
use fls_core::vehicle::Vehicle;
use fls_core::Trajectory;

use crate::gate::{FleetMember, StartGate, GATE_POLL_S};
use crate::mission::{Failsafe, MissionConfig, MissionReport, MissionRunner};
use crate::OffboardError;

/// What happened to a fleet.
#[derive(Debug, Clone)]
pub struct FleetReport {
    /// One report per vehicle, in order.
    pub reports: Vec<MissionReport>,
    /// The vehicle (0-based) whose failsafe landed the fleet, with the time it fired (s) and why;
    /// `None` when no failsafe fired.
    pub first_failsafe: Option<(usize, f64, Failsafe)>,
}

impl FleetReport {
    /// The closest two vehicles came (true positions, rows matched by their time to the
    /// millisecond): distance (m), time (s) and the pair (0-based); infinite for fewer than two.
    pub fn closest_approach(&self) -> (f64, f64, (usize, usize)) {
        let logs: Vec<&[FlightRow]> = self.reports.iter().map(|r| r.rows.as_slice()).collect();
        let mut best = (f64::INFINITY, 0.0, (0, 0));
        let index: Vec<std::collections::HashMap<i64, &FlightRow>> = logs
            .iter()
            .map(|rows| rows.iter().map(|r| ((r.t_s * 1000.0).round() as i64, r)).collect())
            .collect();
        for (i, log) in logs.iter().enumerate() {
            for (j, other) in index.iter().enumerate().skip(i + 1) {
                for r in log.iter() {
                    if let Some(s) = other.get(&((r.t_s * 1000.0).round() as i64)) {
                        let d = ((r.x_m - s.x_m).powi(2) + (r.y_m - s.y_m).powi(2) + (r.z_m - s.z_m).powi(2))
                            .sqrt();
                        if d < best.0 {
                            best = (d, r.t_s, (i, j));
                        }
                    }
                }
            }
        }
        best
    }
}

/// Refuses trajectories that are not on one clock: the FLSs of one timed plan send their setpoints
/// together, pass for pass, so every trajectory must have the first one's setpoint rate. `names[i]`
/// names `trajectories[i]` in the message, which gives both names and both rates.
///
/// # Errors
/// The first trajectory whose rate differs from the first one's.
pub fn check_one_clock(names: &[String], trajectories: &[Trajectory]) -> Result<(), String> {
    let Some(first) = trajectories.first() else { return Ok(()) };
    let name = |i: usize| names.get(i).cloned().unwrap_or_else(|| format!("trajectory {}", i + 1));
    match trajectories.iter().position(|t| (t.fps - first.fps).abs() > 1e-9) {
        Some(i) => Err(format!(
            "{}: {} Hz, but {} is {} Hz: the FLSs of one plan share one clock",
            name(i),
            trajectories[i].fps,
            name(0),
            first.fps
        )),
        None => Ok(()),
    }
}

/// Most vehicles one `fls fly` drives.
pub const MAX_VEHICLES: usize = 8;

/// The addresses of the vehicles of one `fls fly` (`--connect`, repeated), each flying one of
/// `trajectories` trajectory files in the same order: as many of each, at most [`MAX_VEHICLES`],
/// each address valid and given once.
///
/// # Errors
/// A message naming the flags and the address at fault.
pub fn vehicle_addresses(
    connects: &[String],
    trajectories: usize,
) -> Result<Vec<crate::link::Address>, String> {
    let k = connects.len();
    if trajectories != k {
        return Err(format!(
            "--connect given {k} times but --trajectory {trajectories} times: one trajectory per vehicle, in the same order"
        ));
    }
    if k > MAX_VEHICLES {
        return Err(format!("--connect given {k} times: at most {MAX_VEHICLES} vehicles"));
    }
    let mut addresses = Vec::with_capacity(k);
    for (i, connect) in connects.iter().enumerate() {
        addresses
            .push(crate::link::Address::parse(connect).map_err(|e| format!("--connect {connect}: {e}"))?);
        if connects[..i].contains(connect) {
            return Err(format!("--connect {connect} is given twice: one address per vehicle"));
        }
    }
    Ok(addresses)
}

/// When a report's failsafe fired: its first row after the trajectory began in which it lands or
/// heads home early, else its last row.
fn failsafe_time(report: &MissionReport) -> f64 {
    report.rows.iter().find(|r| r.phase == Phase::Land).or(report.rows.last()).map_or(0.0, |r| r.t_s)
}

/// Flies `trajectories[i]` on `vehicle_for(i)` with `config` (give it `start_at_s` so all passes
/// start together, and `last_pass_return`), lands every vehicle when one fails safe (see the module
/// docs); `observer(i, row)` sees every row logged.
///
/// # Errors
/// The mission's errors, or the factory's.
pub fn fly_fleet<V: Vehicle, E: From<OffboardError>>(
    trajectories: &[Trajectory],
    config: &MissionConfig,
    mut vehicle_for: impl FnMut(usize) -> Result<V, E>,
    mut observer: impl FnMut(usize, &FlightRow),
) -> Result<FleetReport, E> {
    let mut reports = Vec::with_capacity(trajectories.len());
    for (i, t) in trajectories.iter().enumerate() {
        let mut vehicle = vehicle_for(i)?;
        let report = MissionRunner::new(config.clone())
            .with_observer(|row: &FlightRow| observer(i, row))
            .fly(&mut vehicle, t)?;
        reports.push(report);
    }
    let first_failsafe = reports
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.failsafe.map(|f| (i, failsafe_time(r), f)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((culprit, at_s, _)) = first_failsafe {
        for (i, t) in trajectories.iter().enumerate() {
            let own = reports[i].failsafe.map(|_| failsafe_time(&reports[i]));
            if i == culprit || own.is_some_and(|own| own <= at_s) {
                continue;
            }
            let flag = Arc::new(AtomicBool::new(false));
            let set = flag.clone();
            let mut vehicle = vehicle_for(i)?;
            let report = MissionRunner::new(config.clone())
                .with_interrupt(flag)
                .with_observer(|row: &FlightRow| {
                    if row.t_s >= at_s {
                        set.store(true, Ordering::Relaxed);
                    }
                })
                .fly(&mut vehicle, t)?;
            reports[i] = report;
        }
    }
    Ok(FleetReport { reports, first_failsafe })
}

/// Flies `trajectories[i]` on `vehicles[i]` side by side in real time, one thread a vehicle, with
/// `config` (its `start_at_s` is not used: the start gate times the first pass). The vehicles'
/// clocks must share one zero (`LinkConfig::epoch`); every log starts at `log_zero_s` on it, so all
/// rows share one clock. Each vehicle takes off and flies to its start on its own, then holds until
/// the last one is there; their first passes start together, and the passes keep in step (give
/// `config.last_pass_return`, so every pass takes the same time). A failsafe of any vehicle
/// interrupts the others, which land; so does `abort` (the operator's interrupt, shared).
/// `observer(i, row)` sees every row logged, from the vehicle's thread.
///
/// # Errors
/// A vehicle count that differs from the trajectories', a bad config or trajectory, trajectories at
/// different setpoint rates ([`check_one_clock`]); all checked before any vehicle moves.
pub fn fly_together<V: Vehicle + Send>(
    vehicles: &mut [V],
    trajectories: &[Trajectory],
    config: &MissionConfig,
    log_zero_s: f64,
    abort: &Arc<AtomicBool>,
    observer: &(dyn Fn(usize, &FlightRow) + Sync),
) -> Result<FleetReport, OffboardError> {
    if vehicles.len() != trajectories.len() || vehicles.is_empty() {
        return Err(OffboardError::InvalidConfig {
            field: "vehicles",
            value: vehicles.len().to_string(),
            bound: format!("must be one per trajectory ({}), at least one", trajectories.len()),
        });
    }
    config.validate()?;
    check_one_clock(&[], trajectories).map_err(|message| OffboardError::InvalidTrajectory { message })?;
    let mut max_tau = 0.0f64;
    for (i, t) in trajectories.iter().enumerate() {
        t.validate(&format!("trajectory {}", i + 1))
            .map_err(|e| OffboardError::InvalidTrajectory { message: e.to_string() })?;
        config.led.resolve(t)?;
        max_tau = max_tau.max(t.tau_s());
    }
    let lead_s = config.hold_s + GATE_POLL_S + max_tau;
    let timeout_s = f64::from(config.arm_attempts) * config.arm_retry_interval_s
        + config.takeoff_timeout_s
        + config.approach_s
        + config.preflight_timeout_s
        + lead_s;
    let gate = Arc::new(StartGate::new(vehicles.len(), lead_s, timeout_s));
    let config = MissionConfig { start_at_s: None, ..config.clone() };
    let results: Vec<Result<MissionReport, OffboardError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = vehicles
            .iter_mut()
            .zip(trajectories)
            .enumerate()
            .map(|(index, (vehicle, trajectory))| {
                let member = FleetMember::new(gate.clone(), index, abort.clone(), log_zero_s);
                let config = config.clone();
                let abort = abort.clone();
                scope.spawn(move || {
                    MissionRunner::new(config)
                        .with_interrupt(abort)
                        .with_observer(|row: &FlightRow| observer(index, row))
                        .in_fleet(member)
                        .fly(vehicle, trajectory)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
            .collect()
    });
    let reports = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    // The vehicle that landed the fleet: the first failsafe that was not the fleet's interrupt
    // (or, when the operator interrupted, the first interrupt).
    let failsafes =
        || reports.iter().enumerate().filter_map(|(i, r)| r.failsafe.map(|f| (i, failsafe_time(r), f)));
    let earliest = |a: &(usize, f64, Failsafe), b: &(usize, f64, Failsafe)| a.1.total_cmp(&b.1);
    let first_failsafe = failsafes()
        .filter(|(_, _, f)| *f != Failsafe::Interrupt)
        .min_by(earliest)
        .or_else(|| failsafes().min_by(earliest));
    Ok(FleetReport { reports, first_failsafe })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn a_fleet_has_one_trajectory_and_one_address_per_vehicle() {
        let connects = |list: &[&str]| list.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let two = connects(&["tcp:127.0.0.1:5760", "tcp:127.0.0.1:5770"]);
        assert_eq!(vehicle_addresses(&two, 2).unwrap().len(), 2);
        assert_eq!(
            vehicle_addresses(&two, 3).unwrap_err(),
            "--connect given 2 times but --trajectory 3 times: one trajectory per vehicle, in the same order"
        );
        let nine: Vec<String> = (0..9).map(|i| format!("tcp:127.0.0.1:{}", 5760 + i)).collect();
        assert_eq!(vehicle_addresses(&nine, 9).unwrap_err(), "--connect given 9 times: at most 8 vehicles");
        let twice = connects(&["tcp:127.0.0.1:5760", "tcp:127.0.0.1:5760"]);
        assert_eq!(
            vehicle_addresses(&twice, 2).unwrap_err(),
            "--connect tcp:127.0.0.1:5760 is given twice: one address per vehicle"
        );
        let bad = connects(&["tcp:127.0.0.1:5760", "carrier-pigeon"]);
        assert!(vehicle_addresses(&bad, 2).unwrap_err().starts_with("--connect carrier-pigeon: "));
    }

    fn at_fps(fps: f64) -> Trajectory {
        Trajectory {
            fps,
            reference_duration_s: 0.0,
            start_position: nalgebra::Point3::origin(),
            fragments: Vec::new(),
            meta: Default::default(),
        }
    }

    #[test]
    fn one_clock_names_the_odd_trajectory_and_both_rates() {
        let names = ["N.json".to_string(), "O.json".to_string(), "S.json".to_string()];
        assert_eq!(check_one_clock(&names, &[at_fps(30.0), at_fps(30.0)]), Ok(()));
        assert_eq!(check_one_clock(&names, &[]), Ok(()));
        let e = check_one_clock(&names, &[at_fps(30.0), at_fps(30.0), at_fps(20.0)]).unwrap_err();
        assert_eq!(e, "S.json: 20 Hz, but N.json is 30 Hz: the FLSs of one plan share one clock");
        // Without names, the trajectories are counted from 1.
        let e = check_one_clock(&[], &[at_fps(30.0), at_fps(25.0)]).unwrap_err();
        assert!(e.starts_with("trajectory 2: 25 Hz, but trajectory 1 is 30 Hz"), "{e}");
    }
}
