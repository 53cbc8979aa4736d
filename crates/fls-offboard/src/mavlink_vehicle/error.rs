//! The link's error type.

use crate::led::LedError;
use crate::link::LinkError;

/// What can go wrong on the link.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MavlinkError {
    /// Opening the transport or the log failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// No HEARTBEAT from a flight controller after connecting.
    #[error("no HEARTBEAT from the flight controller within {seconds:.1} s of connecting")]
    NoHeartbeat {
        /// How long we waited, s.
        seconds: f64,
    },
    /// The flight controller's HEARTBEAT stopped.
    #[error("no HEARTBEAT from the flight controller for {seconds:.1} s (link lost or autopilot stopped)")]
    HeartbeatLost {
        /// Time since the last heartbeat, s.
        seconds: f64,
    },
    /// A command was answered with something other than MAV_RESULT_ACCEPTED.
    #[error("{command} refused by the flight controller: {result}{}", statustext.as_deref().map(|t| format!(" ({t})")).unwrap_or_default())]
    CommandRefused {
        /// The command.
        command: &'static str,
        /// The MAV_RESULT.
        result: String,
        /// The latest STATUSTEXT, which ArduPilot uses to say why.
        statustext: Option<String>,
    },
    /// A command got no COMMAND_ACK.
    #[error("{command}: no COMMAND_ACK after {attempts} attempts")]
    NoAck {
        /// The command.
        command: &'static str,
        /// Attempts made.
        attempts: u32,
    },
    /// The flight controller never confirmed the EKF origin (no GPS_GLOBAL_ORIGIN answer).
    #[error("the flight controller did not confirm the EKF origin within {seconds:.0} s (sent SET_GPS_GLOBAL_ORIGIN {attempts} times; no GPS_GLOBAL_ORIGIN came back; EKF_STATUS_REPORT flags {flags:#06x})")]
    OriginNotSet {
        /// How long we tried, s.
        seconds: f64,
        /// How many times the origin was sent.
        attempts: u32,
        /// The last EKF flags seen.
        flags: u16,
    },
    /// The EKF did not become healthy.
    #[error("the flight controller's EKF did not become healthy within {seconds:.0} s (EKF_STATUS_REPORT flags {flags:#06x}, want {want:#06x})")]
    EkfNotHealthy {
        /// How long we waited, s.
        seconds: f64,
        /// The last flags seen.
        flags: u16,
        /// The flags wanted.
        want: u16,
    },
    /// Writing to the link failed.
    #[error("sending {message}: {source}")]
    Send {
        /// The message.
        message: &'static str,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A setpoint had a non-finite value.
    #[error("setpoint with a non-finite value")]
    NonFinite,
    /// A PARAM_SET was not confirmed by a PARAM_VALUE with the new value.
    #[error("setting {name} to {value}: the flight controller did not confirm it within {seconds:.0} s{}", got.map(|g| format!(" (it reports {g})")).unwrap_or_default())]
    ParamNotSet {
        /// The parameter.
        name: String,
        /// The value asked for.
        value: f64,
        /// The value the flight controller last reported, if any.
        got: Option<f32>,
        /// How long we tried, s.
        seconds: f64,
    },
    /// The flight controller does not answer for a parameter under any of its names (unknown to
    /// this firmware, or no reply).
    #[error(
        "the flight controller does not report the parameter {name}{} (not a parameter of this firmware?)",
        other.as_ref().map(|o| format!(" under either name, {name} or {o}")).unwrap_or_default()
    )]
    ParamUnknown {
        /// The parameter, as fls names it (ArduCopter 4.5).
        name: String,
        /// Its other spelling ([`fls_core::params::RENAMES`]), also asked for.
        other: Option<String>,
    },
    /// A value could not be carried to the name the flight controller uses (boxed: the error
    /// travels in every `Result` of the link).
    #[error(transparent)]
    ParamName(Box<fls_core::CoreError>),
    /// The operator interrupted the preparation (before anything was armed).
    #[error("interrupted by the operator before arming")]
    Interrupted,
    /// The LED failed.
    #[error(transparent)]
    Led(#[from] LedError),
}
