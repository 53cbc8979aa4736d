//! Parameters over MAVLink ([`super::MavlinkVehicle`]): read one (PARAM_REQUEST_READ →
//! PARAM_VALUE), set one (PARAM_SET, confirmed by the PARAM_VALUE that ArduPilot sends back with the
//! new value), and a tuning set for one flight and put back after it ([`AppliedTuning`]).
//!
//! A parameter is asked for under every name it has had ([`fls_core::params::RENAMES`]: ArduCopter
//! 4.7 renamed `PSC_POSXY_P` to `PSC_NE_POS_P`, …) in one go, and used under the name the flight
//! controller answers to, its value converted to that name's units ([`MavlinkVehicle::find_param`]).
//! A parameter the firmware reports under neither name is an error naming both.
//!
//! ArduPilot stores a PARAM_SET in its EEPROM at once (`GCS_Param.cpp`, `handle_param_set` →
//! `save`), so a tuning meant for one flight must be undone: `fls fly` reads each old value first
//! and writes it back after landing.

use std::time::{Duration, Instant};

use fls_mavlink::ardupilot::*;

use super::{lock, param_id, MavlinkError, MavlinkVehicle};
use crate::fc_fence::ParamChange;

/// How long a PARAM_SET or a PARAM_REQUEST_READ waits for its PARAM_VALUE, s.
pub const PARAM_TIMEOUT_S: f64 = 3.0;
/// How often an unanswered request is sent again.
const RESEND: Duration = Duration::from_millis(500);

impl MavlinkVehicle {
    /// Finds a parameter under whichever of its spellings ([`fls_core::params::RENAMES`]) the
    /// flight controller reports: PARAM_REQUEST_READ for every spelling at once (again every
    /// [`RESEND`]), the first PARAM_VALUE wins. `Ok(None)` when none answers within `timeout_s`;
    /// otherwise the name as the flight controller spells it and the value in that name's units.
    ///
    /// # Errors
    /// A send error.
    pub fn find_param(&self, name: &str, timeout_s: f64) -> Result<Option<(String, f32)>, MavlinkError> {
        let mut names = vec![name.to_string()];
        if let Some(r) = fls_core::params::rename_of(name) {
            names.push(r.other(name).to_string());
        }
        let (sys, comp) = self.fc();
        let requests: Vec<MavMessage> = names
            .iter()
            .map(|n| {
                MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                    param_index: -1,
                    target_system: sys,
                    target_component: comp,
                    param_id: param_id(n).into(),
                })
            })
            .collect();
        {
            let mut t = lock(&self.telemetry);
            for n in &names {
                t.params.remove(n);
            }
        }
        let deadline = Instant::now() + Duration::from_secs_f64(timeout_s);
        let mut next_send = Instant::now();
        while Instant::now() < deadline {
            if Instant::now() >= next_send {
                for msg in &requests {
                    self.outbox.send("PARAM_REQUEST_READ", msg)?;
                }
                next_send = Instant::now() + RESEND;
            }
            {
                let t = lock(&self.telemetry);
                if let Some((n, v)) = names.iter().find_map(|n| t.params.get(n).map(|v| (n.clone(), *v))) {
                    return Ok(Some((n, v)));
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(None)
    }

    /// A parameter's value in the units of `name` (its ArduCopter 4.5 name), read under whichever
    /// spelling the flight controller uses ([`MavlinkVehicle::find_param`]); `None` when it does
    /// not answer, or the value does not convert.
    pub fn read_param_as(&self, name: &str, timeout_s: f64) -> Option<f64> {
        let (fc_name, value) = self.find_param(name, timeout_s).ok().flatten()?;
        fls_core::params::convert(&fc_name, name, f64::from(value)).ok()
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
    /// Finds each parameter under the name the flight controller uses
    /// ([`MavlinkVehicle::find_param`]), reads its value, then sets the new one (given in the units
    /// of the name in `tuning`, converted to the flight controller's). What is recorded is what the
    /// flight controller holds: its name, its old and new value in its units. On a failure the
    /// ones already set are put back before the error is returned.
    ///
    /// # Errors
    /// [`MavlinkError::ParamUnknown`] for a parameter the flight controller reports under none of
    /// its names, [`MavlinkError::ParamName`] for a value that does not convert,
    /// [`MavlinkError::ParamNotSet`], or a send error.
    pub fn apply(vehicle: &MavlinkVehicle, tuning: &[(&str, f64)]) -> Result<Self, MavlinkError> {
        let mut applied = Self::default();
        for &(name, value) in tuning {
            let step = Self::apply_one(vehicle, name, value);
            match step {
                Ok(change) => applied.changes.push(change),
                Err(e) => {
                    // Best effort: the error that stopped us is the one to report.
                    let _ = applied.restore(vehicle);
                    return Err(e);
                }
            }
        }
        Ok(applied)
    }

    fn apply_one(vehicle: &MavlinkVehicle, name: &str, value: f64) -> Result<ParamChange, MavlinkError> {
        let Some((fc_name, old)) = vehicle.find_param(name, PARAM_TIMEOUT_S)? else {
            return Err(MavlinkError::ParamUnknown {
                name: name.to_string(),
                other: fls_core::params::rename_of(name).map(|r| r.other(name).to_string()),
            });
        };
        let new = fls_core::params::convert(name, &fc_name, value)
            .map_err(|e| MavlinkError::ParamName(Box::new(e)))?;
        vehicle.set_param(&fc_name, new, PARAM_TIMEOUT_S)?;
        Ok(ParamChange { name: fc_name, old: f64::from(old), new })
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
