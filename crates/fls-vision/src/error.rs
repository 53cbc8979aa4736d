//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in `fls-vision`. Errors about the caller's input say so through
/// [`VisionError::is_bad_input`], so the CLI can exit with code 2 (DESIGN §4).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VisionError {
    /// A camera-config field is missing, has the wrong shape or an impossible value.
    #[error("camera config {path}: field `{field}`: {reason}")]
    CameraConfig {
        /// The file (or `<memory>`).
        path: String,
        /// The JSON field, e.g. `camera_matrix[0][0]`.
        field: String,
        /// What is wrong with it, including the bad value.
        reason: String,
    },
    /// A marker-map field is missing, has the wrong shape or an impossible value, or the map's
    /// markers cannot be told apart.
    #[error("marker map {path}: field `{field}`: {reason}")]
    MarkerMap {
        /// The file (or `<memory>`).
        path: String,
        /// The JSON field, e.g. `markers[2].points_m[0][1]`.
        field: String,
        /// What is wrong with it, including the bad value.
        reason: String,
    },
    /// A settings struct has a field outside its bounds.
    #[error("setting `{field}` = {value}: {reason}")]
    InvalidSetting {
        /// The field name.
        field: &'static str,
        /// The offending value, formatted.
        value: String,
        /// The bound it violates.
        reason: String,
    },
    /// A frame's buffer does not match its declared size.
    #[error("frame of {width}x{height} (stride {stride}) needs {needed} bytes, got {got}")]
    FrameSize {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
        /// Row stride in bytes.
        stride: usize,
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        got: usize,
    },
    /// An image file could not be read or decoded.
    #[error("image {path}: {reason}")]
    Image {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A camera could not be opened, configured or read (the V4L2 frame source).
    #[error("camera {device}: {reason}")]
    Camera {
        /// The device node, e.g. `/dev/video0`.
        device: PathBuf,
        /// What went wrong, in words (with the formats or sizes the device offers when that helps).
        reason: String,
    },
    /// The camera device does not exist: a wrong path, or the camera is not connected (bad input;
    /// a device that exists but fails is [`VisionError::Camera`]).
    #[error("camera {device}: no such device (is the camera connected and its driver loaded? see `ls /dev/video*`)")]
    NoSuchCamera {
        /// The device node asked for.
        device: PathBuf,
    },
    /// A line of an attitude-prior file is not `{"file", "roll_rad", "pitch_rad"}`.
    #[error("{} line {line}: {reason}", path.display())]
    PriorFile {
        /// The file.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
        /// What is wrong with it, with the field and the value.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}

impl VisionError {
    /// Whether the error is about the caller's input (a bad file, field or setting) rather than the
    /// environment.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            VisionError::CameraConfig { .. }
                | VisionError::MarkerMap { .. }
                | VisionError::InvalidSetting { .. }
                | VisionError::NoSuchCamera { .. }
                | VisionError::FrameSize { .. }
                | VisionError::Image { .. }
                | VisionError::PriorFile { .. }
        )
    }
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, VisionError>;
