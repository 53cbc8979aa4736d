//! The error type of `fls-legibility`.

/// Everything that can go wrong reading a picture or loading a model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LegibilityError {
    /// The picture could not be read or decoded (missing file, not PNG/JPEG, truncated).
    #[error("{path}: cannot read the picture: {message}")]
    Image {
        /// The picture's path (or a name for in-memory pictures).
        path: String,
        /// What the decoder said.
        message: String,
    },
    /// A picture too small to hold a character.
    #[error("{what}: {width}×{height} pixels is too small (at least 16×16)")]
    TooSmall {
        /// The picture.
        what: String,
        /// Its width, pixels.
        width: u32,
        /// Its height, pixels.
        height: u32,
    },
    /// A model file that does not fit this code (wrong version, sizes that disagree, non-finite weights).
    #[error("model {what}: field `{field}` {problem}")]
    Model {
        /// The model file.
        what: String,
        /// The offending field.
        field: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A model file that is not valid JSON of the model's shape.
    #[error("model {what}: {source}")]
    ModelJson {
        /// The model file.
        what: String,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// A bad argument to a function of this crate (named, with its value).
    #[error("{field} = {value}: {problem}")]
    Invalid {
        /// The argument.
        field: String,
        /// Its value.
        value: String,
        /// What is wrong with it.
        problem: String,
    },
}

impl LegibilityError {
    /// A bad argument, named with its value.
    pub fn invalid(field: &str, value: impl std::fmt::Display, problem: &str) -> Self {
        LegibilityError::Invalid { field: field.into(), value: value.to_string(), problem: problem.into() }
    }

    /// Whether the error comes from the caller's input (a bad picture or argument), not from us.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            LegibilityError::Image { .. }
                | LegibilityError::TooSmall { .. }
                | LegibilityError::Invalid { .. }
        )
    }
}
