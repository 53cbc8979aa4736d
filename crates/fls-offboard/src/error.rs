//! The error type of `fls-offboard`.

/// What stops a mission before it starts. (Trouble in flight — a failsafe, a lost link — does not
/// return an error: the runner lands and says why in its `MissionReport`.)
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OffboardError {
    /// A setting is outside its allowed range.
    #[error("mission setting `{field}` = {value}: {bound}")]
    InvalidConfig {
        /// The field of `MissionConfig`.
        field: &'static str,
        /// Its value, as text.
        value: String,
        /// The bound it breaks.
        bound: String,
    },
    /// The LED plan does not fit (a field out of range, or a fragment the trajectory does not light).
    #[error("mission setting `led`: {0}")]
    LedPlan(#[from] crate::led::LedPlanError),
    /// The trajectory cannot be flown.
    #[error("trajectory: {message}")]
    InvalidTrajectory {
        /// What is wrong with it.
        message: String,
    },
    /// A log or summary could not be written.
    #[error("{what}: {source}")]
    Write {
        /// What was being written.
        what: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A file format of fls-core (encoding the flight log, creating a run folder).
    #[error(transparent)]
    Core(#[from] fls_core::CoreError),
    /// This build cannot drive what was asked for (a cargo feature is off); the message says how to
    /// build it.
    #[error("{0}")]
    Unsupported(String),
    /// The LED device failed.
    #[error(transparent)]
    Led(#[from] crate::led::LedError),
}
