//! Exit codes (DESIGN §4): 0 success, 2 bad input, 3 a flight ended early by a failsafe (it
//! landed; every file is written), 1 any other failure.
//!
//! Subcommands return `anyhow::Result`. An error built by [`bad_input`] (or a library error that
//! says it is about the input) exits with 2, one built by [`failsafe_abort`] with 3; everything else
//! with 1.

/// An error that carries its exit code: 2 for the user's input (a bad argument, field or file),
/// 3 for a flight a failsafe ended early.
#[derive(Debug)]
struct Coded {
    code: i32,
    message: String,
}

impl std::fmt::Display for Coded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Coded {}

/// Builds an `anyhow::Error` that exits with code 2.
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(Coded { code: 2, message: message.into() })
}

/// Builds an `anyhow::Error` that exits with code 3 (the flight landed, its files are written).
pub fn failsafe_abort(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(Coded { code: 3, message: message.into() })
}

/// The exit code for an error: 2 when any cause in its chain is about the input, 3 for a
/// failsafe-aborted flight.
pub fn code_for(err: &anyhow::Error) -> i32 {
    for cause in err.chain() {
        if let Some(coded) = cause.downcast_ref::<Coded>() {
            return coded.code;
        }
        if let Some(lab) = cause.downcast_ref::<fls_lab::LabError>() {
            if lab.is_bad_input() {
                return 2;
            }
        }
        if let Some(core) = cause.downcast_ref::<fls_core::CoreError>() {
            if core.is_bad_input() {
                return 2;
            }
        }
    }
    1
}

/// A flight's (or a run's) ending as the exit status: its message on success, exit 3 for a
/// failsafe that landed, 1 for any other failure.
pub fn of_ending(ending: fls_offboard::flight_record::Ending) -> anyhow::Result<String> {
    use fls_offboard::flight_record::Ending;
    match ending {
        Ending::Flown(message) => Ok(message),
        Ending::Failsafe(message) => Err(failsafe_abort(message)),
        Ending::Failed(message) => Err(anyhow::anyhow!(message)),
    }
}
