//! `fls-vision`: where a Flying Light Speck finds itself. A downward camera sees four IR LEDs on
//! the floor (paper §2; DESIGN §2, §5); this crate turns each frame into the camera's pose in the
//! marker frame.
//!
//! - [`camera`]: pinhole + OpenCV 5-coefficient distortion, projection, undistortion, and the
//!   reference camera-config JSON ([`CameraConfig`]).
//! - [`blobs`]: threshold, connected components, polygon-area filter and sub-pixel centroids in one
//!   bounded, allocation-free pass ([`BlobDetector`]).
//! - [`contours`]: Suzuki–Abe border following (what OpenCV's `findContours` implements), for the
//!   reference pipeline's contour-polygon moments.
//! - [`field`]: a marker map (several markers on the floor, told apart by their layouts), the
//!   identification of its markers in a frame and one pose from all of them
//!   ([`Localizer::with_map`]).
//! - [`identify`]: marker geometry and the clockwise ordering of blobs.
//! - [`pose`]: AP3P, IPPE, Levenberg–Marquardt, and the attitude-aided solver.
//! - [`localizer`]: the per-frame pipeline ([`Localizer::process`]), both our method and the
//!   original's (`Method::Reference`).
//! - [`kalman`]: constant-velocity filter for position and velocity (ODOMETRY).
//! - [`pipeline`]: the drone's camera pipeline (localizer → NED by the reference's record rule →
//!   filter), one for the real drone (`fls fly --position-source camera`) and the simulated one
//!   (`fls illuminate --localization camera`).
//! - [`shm`]: the original's shared-memory record (DESIGN §3).
//! - [`source`]: the [`FrameSource`] trait and [`FileSource`] (PNG/PGM files and folders);
//!   [`v4l2`]: a Linux V4L2 camera source (cargo feature `v4l2`).
//! - [`render`]: a camera renderer (LEDs as blurred spots through the lens, with noise) for the
//!   simulator and for tests.
//!
//! ```
//! use fls_vision::{render, CameraConfig, Localizer, LocalizerParams, AttitudePrior, Pose};
//! use nalgebra::Point3;
//! let cfg = CameraConfig::from_json_str(r#"{
//!     "camera_matrix": [[670.1, 0, 305.8], [0, 669.8, 236.0], [0, 0, 1]],
//!     "dist_coeffs": [-0.4648, 0.3180, 0.0, -0.0002, -0.1384],
//!     "marker_points": [[-0.02,-0.02,0],[0.02,-0.02,0],[0.02,0.02,0],[-0.02,0.02,0]]}"#, "example")?;
//! // Render what the camera sees 1.2 m above the marker, tilted a little.
//! let truth = Pose::from_camera(Point3::new(0.05, -0.03, -1.2), 0.03, -0.02, 0.4);
//! let frame = render::render(&cfg, &truth, &render::RenderParams::default(), 640, 480, 1);
//! let mut loc = Localizer::new(&cfg, LocalizerParams::default())?;
//! let out = loc.process(&frame.view(), Some(AttitudePrior { roll_rad: 0.03, pitch_rad: -0.02 }));
//! let p = out.pose.expect("marker in view").camera_position_m();
//! assert!((p - truth.camera_position_m()).norm() < 0.01);
//! # Ok::<(), fls_vision::VisionError>(())
//! ```
//!
//! It depends on no other fls crate besides `fls-core`: the simulator, the offboard controller and
//! the CLI depend on it. It never prints or exits; errors are [`VisionError`].

#![deny(missing_docs)]
// `!(x > 0.0)` is deliberate throughout: it is also true for NaN, which every check must reject.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod blobs;
pub mod camera;
pub mod contours;
pub mod error;
pub mod field;
pub mod frame;
pub mod identify;
pub mod kalman;
pub mod localizer;
pub mod output;
pub mod pipeline;
pub mod pose;
pub mod render;
pub mod shm;
pub mod source;
pub mod v4l2;

pub use blobs::{Blob, BlobDetector, BlobParams, Detection};
pub use camera::{CameraConfig, CameraModel, Undistort};
pub use error::{Result, VisionError};
pub use field::MarkerMap;
pub use frame::GrayView;
pub use kalman::{ConstantVelocityKf, KalmanEstimate, KalmanParams};
pub use localizer::{AttitudePrior, Localizer, LocalizerOutput, LocalizerParams, Method, Status};
pub use pose::Pose;
pub use shm::ShmRecord;
pub use source::{FileSource, Frame, FrameSource, GrayFrame};
