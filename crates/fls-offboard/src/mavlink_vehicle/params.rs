//! Parameters over MAVLink ([`super::MavlinkVehicle`]): read one (PARAM_REQUEST_READ →
//! PARAM_VALUE), set one (PARAM_SET, confirmed by the PARAM_VALUE that ArduPilot sends back with the
//! new value), and a tuning set for one flight and put back after it ([`AppliedTuning`]).
//!
//! ArduPilot stores a PARAM_SET in its EEPROM at once (`GCS_Param.cpp`, `handle_param_set` →
//! `save`), so a tuning meant for one flight must be undone: `fls fly` reads each old value first
//! and writes it back after landing.

use std::time::{Duration, Instant};

use fls_mavlink::ardupilot::*;

use super::{lock, param_id, MavlinkError, MavlinkVehicle};
use crate::summary::ParamChange;

/// How long a PARAM_SET or a PARAM_REQUEST_READ waits for its PARAM_VALUE, s.
pub const PARAM_TIMEOUT_S: f64 = 3.0;
/// How often an unanswered request is sent again.
const RESEND: Duration = Duration::from_millis(500);

impl MavlinkVehicle {
    /// Reads one parameter (PARAM_REQUEST_READ → PARAM_VALUE), `None` when the FC does not answer.
    pub fn read_param(&self, name: &str, timeout_s: f64) -> Option<f32> {
        let (sys, comp) = self.fc();
        let msg = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: sys,
            target_component: comp,
            param_id: param_id(name).into(),
        });
        self.await_param("PARAM_REQUEST_READ", &msg, name, timeout_s, |_| true).ok().flatten()
    }

    /// Sets one parameter and waits until the flight controller reports the new value.
    ///
    /// # Errors
    /// [`MavlinkError::ParamNotSet`] when no PARAM_VALUE with the value comes back in `timeout_s`,
    /// or a send error.
    pub fn set_param(&self, name: &str, value: f64, timeout_s: f64) -> Result<(), MavlinkError> {
        let (sys, comp) = self.fc();
        let msg = MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: value as f32,
            target_system: sys,
            target_component: comp,
            param_id: param_id(name).into(),
            // ArduPilot looks the parameter up by name and converts to its own type.
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        });
        let wanted = value as f32;
        let confirmed = |v: f32| (v - wanted).abs() <= 1e-6 * wanted.abs().max(1.0);
        match self.await_param("PARAM_SET", &msg, name, timeout_s, confirmed)? {
            Some(_) => Ok(()),
            None => Err(MavlinkError::ParamNotSet {
                name: name.to_string(),
                value,
                got: lock(&self.telemetry).params.get(name).copied(),
                seconds: timeout_s,
            }),
        }
    }

    /// Sends `msg` (again every [`RESEND`]) until a PARAM_VALUE for `name` arrives whose value
    /// `accept`s, or `timeout_s` passes (`Ok(None)`). Older PARAM_VALUEs of `name` do not count.
    fn await_param(
        &self,
        what: &'static str,
        msg: &MavMessage,
        name: &str,
        timeout_s: f64,
        accept: impl Fn(f32) -> bool,
    ) -> Result<Option<f32>, MavlinkError> {
        lock(&self.telemetry).params.remove(name);
        let deadline = Instant::now() + Duration::from_secs_f64(timeout_s);
        let mut next_send = Instant::now();
        while Instant::now() < deadline {
            if Instant::now() >= next_send {
                self.outbox.send(what, msg)?;
                next_send = Instant::now() + RESEND;
            }
            if let Some(v) = lock(&self.telemetry).params.get(name).copied().filter(|v| accept(*v)) {
                return Ok(Some(v));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(None)
    }
}

/// Parameters set for one flight, with the values they had before ([`AppliedTuning::apply`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AppliedTuning {
    /// Each parameter with its old and new value, in the order they were set (what the flight's
    /// summary records as `fc_params_set`).
    pub changes: Vec<ParamChange>,
}

impl AppliedTuning {
    /// Reads each parameter's value, then sets the new one; on a failure the ones already set are
    /// put back before the error is returned.
    ///
    /// # Errors
    /// [`MavlinkError::ParamUnknown`] for a parameter the flight controller does not report,
    /// [`MavlinkError::ParamNotSet`], or a send error.
    pub fn apply(vehicle: &MavlinkVehicle, tuning: &[(&str, f64)]) -> Result<Self, MavlinkError> {
        let mut applied = Self::default();
        for &(name, value) in tuning {
            let step = match vehicle.read_param(name, PARAM_TIMEOUT_S) {
                None => Err(MavlinkError::ParamUnknown { name: name.to_string() }),
                Some(old) => vehicle.set_param(name, value, PARAM_TIMEOUT_S).map(|()| f64::from(old)),
            };
            match step {
                Ok(old) => applied.changes.push(ParamChange { name: name.to_string(), old, new: value }),
                Err(e) => {
                    // Best effort: the error that stopped us is the one to report.
                    let _ = applied.restore(vehicle);
                    return Err(e);
                }
            }
        }
        Ok(applied)
    }

    /// Puts every parameter back to its old value (all are tried; the first error is returned).
    ///
    /// # Errors
    /// The first [`MavlinkError`] of a parameter that could not be put back.
    pub fn restore(&self, vehicle: &MavlinkVehicle) -> Result<(), MavlinkError> {
        let mut first = None;
        for c in self.changes.iter().rev() {
            if let Err(e) = vehicle.set_param(&c.name, c.old, PARAM_TIMEOUT_S) {
                first.get_or_insert(e);
            }
        }
        first.map_or(Ok(()), Err)
    }

    /// "NAME old → new, …" for the operator.
    pub fn describe(&self) -> String {
        let items: Vec<String> =
            self.changes.iter().map(|c| format!("{} {} → {}", c.name, c.old, c.new)).collect();
        items.join(", ")
    }
}
