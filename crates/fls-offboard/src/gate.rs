//! Where several vehicles flown together in real time meet (`crate::fleet::fly_together`): the
//! start gate at which each holds until the last is at its start, and what a mission needs to know
//! to fly as one of them.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

/// How often a vehicle holding at its start looks at the start gate, s.
pub(crate) const GATE_POLL_S: f64 = 0.25;

/// Where vehicles flown together meet before their first pass: each records the (shared) vehicle
/// time at which it reached its start; once all have, the fleet's first pass starts `lead_s` after
/// the last arrival, so every vehicle can finish the hold it is streaming and still hold `hold_s`.
#[derive(Debug)]
pub(crate) struct StartGate {
    arrivals: Mutex<Vec<Option<f64>>>,
    lead_s: f64,
    timeout_s: f64,
}

impl StartGate {
    pub(crate) fn new(members: usize, lead_s: f64, timeout_s: f64) -> Self {
        Self { arrivals: Mutex::new(vec![None; members]), lead_s, timeout_s }
    }

    /// Member `index` is at its start at vehicle time `t_s`.
    pub(crate) fn arrive(&self, index: usize, t_s: f64) {
        let mut arrivals = self.arrivals.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(slot) = arrivals.get_mut(index) {
            *slot = Some(t_s);
        }
    }

    /// The fleet's start (vehicle time, s) once every member has arrived.
    pub(crate) fn start_time(&self) -> Option<f64> {
        let arrivals = self.arrivals.lock().unwrap_or_else(PoisonError::into_inner);
        let last = arrivals.iter().try_fold(f64::NEG_INFINITY, |m, a| a.map(|a| m.max(a)))?;
        Some(last + self.lead_s)
    }

    /// How long a member waits at the gate before giving up (`late_start`), s.
    pub(crate) fn timeout_s(&self) -> f64 {
        self.timeout_s
    }
}

/// What a mission needs to fly as one of a fleet flown together.
#[derive(Debug, Clone)]
pub(crate) struct FleetMember {
    pub(crate) gate: Arc<StartGate>,
    pub(crate) index: usize,
    alarm: Arc<AtomicBool>,
    /// The vehicle time that is the log's `t_s = 0` for every member.
    pub(crate) log_zero_s: Option<f64>,
}

impl FleetMember {
    /// Member `index` of the fleet meeting at `gate`, whose failsafe raises `alarm`, logging from
    /// `log_zero_s` (vehicle time).
    pub(crate) fn new(gate: Arc<StartGate>, index: usize, alarm: Arc<AtomicBool>, log_zero_s: f64) -> Self {
        Self { gate, index, alarm, log_zero_s: Some(log_zero_s) }
    }

    /// This member failed safe: the others land.
    pub(crate) fn raise_alarm(&self) {
        self.alarm.store(true, Ordering::SeqCst);
    }
}
