//! The error type of `fls-sim`.

/// Everything that can go wrong configuring or commanding the simulated vehicle.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A parameter file could not be read, or a parameter is missing or out of range.
    #[error(transparent)]
    Params(#[from] fls_core::CoreError),
    /// A parameter or configuration field has a value outside what the simulator accepts.
    #[error("{field} = {value} is out of range: {bound}")]
    OutOfRange {
        /// The field or parameter, e.g. `physics_rate_hz` or `PSC_POSXY_P`.
        field: String,
        /// The offending value.
        value: f64,
        /// The bound it violates, in words (`must be a multiple of 400`).
        bound: String,
    },
    /// The flight controller refused a command (as ArduCopter would, with its reason).
    #[error("{command} rejected: {reason}")]
    CommandRejected {
        /// The command (`arm`, `takeoff`, `set_mode`, …).
        command: &'static str,
        /// Why, in ArduCopter's spirit (`not in GUIDED`, `position estimate not healthy`).
        reason: String,
    },
    /// The camera loop's vision pipeline refused a setting or the camera config.
    #[error("camera loop: {0}")]
    Vision(#[from] fls_vision::VisionError),
    /// `wait_until` was given a time that is not a finite number.
    #[error("wait_until({requested_s} s): not a usable time (vehicle clock {now_s} s)")]
    TimeTravel {
        /// The requested time, s.
        requested_s: f64,
        /// The vehicle clock, s.
        now_s: f64,
    },
}
