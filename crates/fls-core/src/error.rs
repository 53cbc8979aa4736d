//! The error type of `fls-core`.

use std::path::PathBuf;

/// Everything that can go wrong reading, writing or validating the shared file formats.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// A file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A file or folder could not be created or written where the caller asked (not the input's
    /// fault: a full disk, a read-only folder).
    #[error("{what}: {source}")]
    Write {
        /// What was being done, e.g. `writing runs/x/summary.json.tmp`.
        what: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The text is not valid JSON, or not of the expected shape (serde's message names line and column).
    #[error("{what}: {message}")]
    Parse {
        /// What was being read (a file name or a description).
        what: String,
        /// The parser's message, with line and column where known.
        message: String,
    },
    /// An input that is not a regular file, or too large to be one of ours (a FIFO, a device such
    /// as /dev/zero, a folder, a file over [`crate::files::MAX_INPUT_BYTES`]).
    #[error("{path}: {problem}")]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the size and the limit.
        problem: String,
    },
    /// A field has a value outside what the format allows.
    #[error("{what}: field `{field}` {problem}")]
    Invalid {
        /// What was being read or checked.
        what: String,
        /// The offending field, e.g. `segments[2].velocity`.
        field: String,
        /// What is wrong with it, including the value.
        problem: String,
    },
    /// A line of a parameter file could not be read.
    #[error("parameter file line {line}: {problem}")]
    ParamSyntax {
        /// 1-based line number.
        line: usize,
        /// What is wrong, quoting the text.
        problem: String,
    },
    /// A needed parameter is missing from the parameter set (under every name it has had).
    #[error("parameter {name} is missing (also looked for {aliases:?})")]
    ParamMissing {
        /// The parameter's name in ArduCopter 4.5.
        name: String,
        /// The other names it is known by.
        aliases: Vec<String>,
    },
    /// A parameter's value is outside what can be used.
    #[error("{name} = {value} is out of range: {bound}")]
    ParamRange {
        /// The parameter.
        name: String,
        /// Its value.
        value: f64,
        /// The bound it violates, in words.
        bound: String,
    },
    /// A firmware version that is not `major.minor.patch` (e.g. `4.5.7`).
    #[error("firmware version {text:?}: expected MAJOR.MINOR.PATCH, e.g. 4.5.7 or 4.8.0")]
    FirmwareVersion {
        /// The text given.
        text: String,
    },
    /// A value cannot be carried from one spelling of a parameter to the other.
    #[error("{from} cannot be converted to {to}: {why}")]
    ParamNotConvertible {
        /// The name the value is given under.
        from: String,
        /// The name it was to be given under.
        to: String,
        /// Why not.
        why: String,
    },
    /// A parameter file names a parameter the firmware it is for does not have under either
    /// spelling.
    #[error("{what} line {line}: the firmware has no parameter {name}{}", other.as_ref().map(|o| format!(" (nor {o}, its other name)")).unwrap_or_default())]
    ParamUnknownToFirmware {
        /// The file.
        what: String,
        /// 1-based line number.
        line: usize,
        /// The name in the file.
        name: String,
        /// Its other spelling, when the parameter was renamed.
        other: Option<String>,
    },
    /// The file declares a format or version this build does not know.
    #[error("{what}: unsupported {key} {value:?} (this build reads {supported})")]
    Unsupported {
        /// What was being read.
        what: String,
        /// `format` or `version`.
        key: String,
        /// The declared value.
        value: String,
        /// What is supported.
        supported: String,
    },
}

impl CoreError {
    /// Shorthand for an [`CoreError::Invalid`].
    pub fn invalid(what: impl Into<String>, field: impl Into<String>, problem: impl Into<String>) -> Self {
        Self::Invalid { what: what.into(), field: field.into(), problem: problem.into() }
    }

    /// True when the error is about the input (a bad file or value), not the environment.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Io { source, .. } => matches!(
                source.kind(),
                std::io::ErrorKind::NotFound
                    | std::io::ErrorKind::InvalidData
                    | std::io::ErrorKind::UnexpectedEof
            ),
            Self::Write { .. } => false,
            Self::Parse { .. }
            | Self::Input { .. }
            | Self::Invalid { .. }
            | Self::Unsupported { .. }
            | Self::ParamSyntax { .. }
            | Self::ParamMissing { .. }
            | Self::ParamRange { .. }
            | Self::FirmwareVersion { .. }
            | Self::ParamNotConvertible { .. }
            | Self::ParamUnknownToFirmware { .. } => true,
        }
    }
}
