//! The crate's one error type.

/// Everything that can go wrong in the study crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A response CSV could not be read or has a bad row.
    #[error("{what}: {message}")]
    Csv {
        /// The file or source being read.
        what: String,
        /// What is wrong, naming the line and column.
        message: String,
    },
    /// An input file or folder (a run folder of flights) cannot be read.
    #[error("{message}")]
    Input {
        /// What could not be read and why.
        message: String,
    },
    /// A study design (letters, sequences, assignment) is not usable.
    #[error("invalid design: {message}")]
    InvalidDesign {
        /// What is wrong, naming the field and value.
        message: String,
    },
    /// A study configuration is not usable.
    #[error("invalid study configuration: {message}")]
    InvalidConfig {
        /// What is wrong, naming the field and value.
        message: String,
    },
    /// The SQLite store failed.
    #[error("study database {path}: {source}")]
    Database {
        /// The database file.
        path: String,
        /// The underlying error.
        #[source]
        source: rusqlite::Error,
    },
    /// Stored data is inconsistent (for example a participant with an unknown sequence).
    #[error("study database {path}: {message}")]
    Corrupt {
        /// The database file.
        path: String,
        /// What is inconsistent.
        message: String,
    },
    /// Serving failed (binding the address, the server loop).
    #[error("server: {message}")]
    Server {
        /// What failed.
        message: String,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
}

impl StudyError {
    /// True when the error is about the caller's input (a bad file, option or configuration), so the
    /// CLI exits with code 2 (DESIGN §4).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Self::Csv { .. } | Self::Input { .. } | Self::InvalidDesign { .. } | Self::InvalidConfig { .. }
        )
    }
}
