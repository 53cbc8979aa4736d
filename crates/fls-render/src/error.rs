//! The error type of `fls-render`.

use std::path::PathBuf;

/// Everything that can go wrong drawing a picture or writing or reading an export.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The input holds nothing to draw or export (no points, no lit samples, no frames).
    #[error("{what}: {problem}")]
    Empty {
        /// What was empty (e.g. `trajectory`, `flight log rows in phase trajectory`).
        what: String,
        /// What was expected.
        problem: String,
    },
    /// An option or input value is out of range; names the field, the value and the bound.
    #[error("{field} = {value}: {problem}")]
    InvalidOption {
        /// The offending field, e.g. `width_px`.
        field: String,
        /// Its value, as text.
        value: String,
        /// What the allowed range is.
        problem: String,
    },
    /// No font could be found to draw the figure's text; install DejaVu (Debian `fonts-dejavu-core`).
    #[error("no fonts found for the figure's text: install a sans-serif font (Debian: apt-get install fonts-dejavu-core)")]
    NoFonts,
    /// The SVG we generated could not be parsed back (a bug) or rendered.
    #[error("SVG rendering failed: {0}")]
    Svg(String),
    /// Encoding or decoding an image (PNG, GIF) failed.
    #[error("image encoding failed: {0}")]
    Image(String),
    /// A show could not be exported because it breaks a limit (speed, acceleration, altitude).
    #[error("show validation failed: {0}")]
    Validation(String),
    /// A file (show, baked animation) is malformed; the message names the member or field.
    #[error("{what}: {problem}")]
    Format {
        /// The file or member (e.g. `show.skyc: show.json`).
        what: String,
        /// What is wrong, with the value.
        problem: String,
    },
    /// A flight log is not of the trajectory it is styled by: too few of its trajectory-phase rows
    /// log one of the trajectory's setpoints.
    #[error(
        "only {matched} of its {in_trajectory} rows in phase `trajectory` log a setpoint of the trajectory"
    )]
    NotThisTrajectory {
        /// Rows that log a setpoint of the trajectory.
        matched: usize,
        /// Rows in phase `trajectory`.
        in_trajectory: usize,
    },
    /// The pass asked for has no trajectory-phase rows.
    #[error("no rows with phase `trajectory` in pass {pass}")]
    EmptyPass {
        /// The pass (1-based).
        pass: u32,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
}

impl RenderError {
    /// True when the error is about the input (bad values, empty or malformed files), not the
    /// environment; the CLI exits with 2 for these.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Empty { .. }
            | Self::InvalidOption { .. }
            | Self::Validation(_)
            | Self::Format { .. }
            | Self::NotThisTrajectory { .. }
            | Self::EmptyPass { .. } => true,
            Self::Io { source, .. } => matches!(
                source.kind(),
                std::io::ErrorKind::NotFound
                    | std::io::ErrorKind::InvalidData
                    | std::io::ErrorKind::UnexpectedEof
            ),
            Self::NoFonts | Self::Svg(_) | Self::Image(_) => false,
        }
    }

    /// Shorthand for an [`RenderError::InvalidOption`].
    pub fn invalid(field: &str, value: impl std::fmt::Display, problem: &str) -> Self {
        Self::InvalidOption { field: field.into(), value: value.to_string(), problem: problem.into() }
    }

    /// Shorthand for an [`RenderError::Empty`].
    pub fn empty(what: &str, problem: &str) -> Self {
        Self::Empty { what: what.into(), problem: problem.into() }
    }
}
