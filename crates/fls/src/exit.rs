//! Exit codes (DESIGN §4): 0 success, 2 bad input, 3 a flight ended early by a failsafe (it
//! landed; every file is written), 1 any other failure.
//!
//! Subcommands return `anyhow::Result`. An error whose chain holds a [`BadInput`] (or a library
//! error that says it is about the input) exits with 2, one that holds a [`FailsafeAbort`] with 3;
//! everything else with 1.

/// Marks an error as caused by the user's input (a bad argument, field or file).
#[derive(Debug)]
pub struct BadInput(pub String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Builds an `anyhow::Error` that exits with code 2.
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(BadInput(message.into()))
}

/// Marks a run whose flight a failsafe ended early (landed, files written): exit 3.
#[derive(Debug)]
pub struct FailsafeAbort(pub String);

impl std::fmt::Display for FailsafeAbort {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FailsafeAbort {}

/// Builds an `anyhow::Error` that exits with code 3.
pub fn failsafe_abort(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(FailsafeAbort(message.into()))
}

/// The exit code for an error: 2 when any cause in its chain is about the input, 3 for a
/// failsafe-aborted flight.
pub fn code_for(err: &anyhow::Error) -> i32 {
    for cause in err.chain() {
        if cause.is::<BadInput>() {
            return 2;
        }
        if cause.is::<FailsafeAbort>() {
            return 3;
        }
        if let Some(core) = cause.downcast_ref::<fls_core::CoreError>() {
            if core.is_bad_input() {
                return 2;
            }
        }
    }
    1
}
