//! What `fls fly` is told to fly with, parsed before anything connects: the LED backend (`log`,
//! `spi:DEVICE:N`) and each vehicle's position source (`shm`, `shm:PATH`, `camera`, `none`). Every
//! refusal is a message naming the flag and the value (the CLI exits 2 with it).

use std::path::{Path, PathBuf};

use fls_vision::CameraConfig;

use crate::error::OffboardError;
use crate::led::{Led, LogLed};
use fls_vision::pipeline::{CameraPipeline, PipelineConfig};

/// The LED backend of `--led`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LedSpec {
    /// Record the commands only.
    Log,
    /// A WS2812 strip of `n_leds` on a Linux SPI device (the `spidev` feature).
    Spi {
        /// e.g. `/dev/spidev0.0`.
        device: String,
        /// LEDs on the strip, 1–1000.
        n_leds: usize,
    },
}

impl LedSpec {
    /// Parses `log` or `spi:DEVICE:N`.
    pub fn parse(text: &str) -> Result<Self, String> {
        if text == "log" {
            return Ok(LedSpec::Log);
        }
        let Some(rest) = text.strip_prefix("spi:") else {
            return Err(format!("--led {text:?}: expected log or spi:DEVICE:N"));
        };
        let (device, n) =
            rest.rsplit_once(':').ok_or_else(|| format!("--led {text:?}: expected spi:DEVICE:N"))?;
        let n_leds = n
            .parse()
            .ok()
            .filter(|n| (1..=1000).contains(n))
            .ok_or_else(|| format!("--led {text:?}: N must be 1–1000 LEDs"))?;
        Ok(LedSpec::Spi { device: device.to_string(), n_leds })
    }

    /// Opens the backend.
    pub fn open(&self) -> Result<Box<dyn Led>, OffboardError> {
        match self {
            LedSpec::Log => Ok(Box::new(LogLed::default())),
            LedSpec::Spi { device, n_leds } => open_spi(device, *n_leds),
        }
    }
}

#[cfg(feature = "spidev")]
fn open_spi(device: &str, n_leds: usize) -> Result<Box<dyn Led>, OffboardError> {
    Ok(Box::new(crate::led::SpiWs2812::open(device, n_leds)?))
}

#[cfg(not(feature = "spidev"))]
fn open_spi(device: &str, _n_leds: usize) -> Result<Box<dyn Led>, OffboardError> {
    Err(OffboardError::Unsupported(format!(
        "--led spi:{device}: this build has no SPI LED support; build with `--features spidev`"
    )))
}

/// One vehicle's `--position-source`, parsed (opened only when flying, not for a dry run).
#[derive(Debug, Clone)]
pub enum PositionSpec {
    /// The flight controller has its own source.
    None,
    /// The localizer's shared-memory record at this path.
    Shm(PathBuf),
    /// Our localizer on the drone's camera, with this config (checked).
    Camera(CameraConfig),
}

/// The message for a build without camera support.
pub const NO_CAMERA_SUPPORT: &str = "--position-source camera: this build has no camera support; build with \
                                     `--features v4l2` (cargo build --release --features v4l2)";

/// The record's path of `shm:PATH` (`None` for anything else, or an empty path).
fn shm_path(text: &str) -> Option<PathBuf> {
    text.strip_prefix("shm:").filter(|p| !p.is_empty()).map(PathBuf::from)
}

/// An opened position source (`None`: the flight controller's own) and, for a camera, the handle
/// to its statistics.
pub type OpenedSource = (
    Option<Box<dyn crate::mavlink_vehicle::PositionSource>>,
    Option<crate::camera_source::CameraStatsHandle>,
);

impl PositionSpec {
    /// Opens the source for a flight: none, the localizer's record, or the camera source that
    /// `open_camera` starts from the camera configuration (the capture device is the caller's).
    ///
    /// # Errors
    /// `open_camera`'s.
    pub fn open<E>(
        self,
        open_camera: impl FnOnce(&CameraConfig) -> Result<crate::camera_source::CameraSource, E>,
    ) -> Result<OpenedSource, E> {
        Ok(match self {
            PositionSpec::None => (None, None),
            PositionSpec::Shm(path) => (Some(Box::new(crate::mavlink_vehicle::ShmSource::new(path))), None),
            PositionSpec::Camera(config) => {
                let camera = open_camera(&config)?;
                let stats = camera.stats_handle();
                (Some(Box::new(camera)), Some(stats))
            }
        })
    }

    /// For a camera source: every setpoint of `t` keeps the floor marker in the camera's view at
    /// `image_px` ([`crate::preflight::check_marker_in_view`]); nothing to check for the others.
    ///
    /// # Errors
    /// The refusal in words, naming `name` and the setpoint.
    pub fn check_view(
        &self,
        name: &str,
        t: &fls_core::Trajectory,
        takeoff_altitude_m: f64,
        image_px: (u32, u32),
    ) -> Result<(), String> {
        match self {
            PositionSpec::Camera(camera) => {
                crate::preflight::check_marker_in_view(name, t, takeoff_altitude_m, camera, image_px)
                    .map_err(|e| format!("--position-source camera: {e}"))
            }
            _ => Ok(()),
        }
    }

    /// Parses one vehicle's source; `camera_config` is `--camera-config` (needed by, and only
    /// allowed with, `camera`), `camera_support` whether this build reads a camera.
    pub fn parse(text: &str, camera_config: Option<&Path>, camera_support: bool) -> Result<Self, String> {
        let spec = match text {
            "none" => PositionSpec::None,
            "shm" => PositionSpec::Shm(fls_core::shm::DEFAULT_SHM_PATH.into()),
            "camera" => {
                let Some(path) = camera_config else {
                    return Err("--position-source camera needs --camera-config CAM.json (the camera's \
                                camera_matrix, dist_coeffs and marker_points)"
                        .into());
                };
                let config = CameraConfig::load(path).map_err(|e| format!("--camera-config: {e}"))?;
                // The localizer's own checks of the config (four marker points, intrinsics), now
                // rather than after arming.
                CameraPipeline::new(&config, &PipelineConfig::default())
                    .map_err(|e| format!("--camera-config {}: {e}", path.display()))?;
                if !camera_support {
                    return Err(NO_CAMERA_SUPPORT.into());
                }
                PositionSpec::Camera(config)
            }
            other => match shm_path(other) {
                Some(path) => PositionSpec::Shm(path),
                None => {
                    return Err(format!(
                        "--position-source {other:?}: expected shm, shm:PATH, camera or none"
                    ))
                }
            },
        };
        if camera_config.is_some() && !matches!(spec, PositionSpec::Camera(_)) {
            return Err(format!("--camera-config is only used with --position-source camera (got {text})"));
        }
        Ok(spec)
    }

    /// The sources of `k` vehicles flown together: one `--position-source` per `--connect`
    /// (`shm:PATH` each, different records) or `none` once for all; a camera flies one vehicle.
    pub fn parse_fleet(
        list: &[String],
        k: usize,
        camera_config_given: bool,
    ) -> Result<Vec<Option<PathBuf>>, String> {
        let texts: Vec<&str> = match list {
            [one] if one == "none" => vec!["none"; k],
            list if list.len() == k => list.iter().map(String::as_str).collect(),
            list => {
                return Err(format!(
                    "--position-source given {} time(s) for {k} vehicles: give one per --connect (shm:PATH \
                     each, the localizer record of that FLS), or `none` once for all (the default, shm, \
                     names one record)",
                    list.len()
                ))
            }
        };
        let mut out: Vec<Option<PathBuf>> = Vec::with_capacity(k);
        for (i, text) in texts.iter().enumerate() {
            let spec = match *text {
                "none" => None,
                "camera" => {
                    return Err(
                        "--position-source camera flies one vehicle (one camera); with several give shm:PATH or none"
                            .into(),
                    )
                }
                "shm" => {
                    return Err(format!(
                        "--position-source shm for vehicle {}: with several vehicles name each one's record, shm:PATH",
                        i + 1
                    ))
                }
                other => match shm_path(other) {
                    Some(path) => Some(path),
                    None => return Err(format!("--position-source {other:?}: expected shm:PATH or none")),
                },
            };
            if let Some(p) = &spec {
                if out.iter().any(|o| o.as_ref() == Some(p)) {
                    return Err(format!(
                        "--position-source shm:{} is given for two vehicles: each FLS has its own record",
                        p.display()
                    ));
                }
            }
            out.push(spec);
        }
        if camera_config_given {
            return Err("--camera-config is only used with --position-source camera (one vehicle)".into());
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn opening_a_source_opens_a_camera_only_for_camera() {
        let never = |_: &CameraConfig| -> Result<crate::camera_source::CameraSource, String> {
            Err("no camera asked for".into())
        };
        let (source, stats) = PositionSpec::None.open(never).unwrap();
        assert!(source.is_none() && stats.is_none());
        let (source, stats) = PositionSpec::Shm(PathBuf::from("/dev/shm/fls-test")).open(never).unwrap();
        assert!(source.is_some() && stats.is_none());
    }

    #[test]
    fn led_specs_parse_and_name_the_flag_when_wrong() {
        assert_eq!(LedSpec::parse("log").unwrap(), LedSpec::Log);
        assert_eq!(
            LedSpec::parse("spi:/dev/spidev0.0:8").unwrap(),
            LedSpec::Spi { device: "/dev/spidev0.0".into(), n_leds: 8 }
        );
        for bad in ["blink", "spi:/dev/spidev0.0", "spi:/dev/spidev0.0:0", "spi:/dev/x:1001"] {
            assert!(LedSpec::parse(bad).unwrap_err().starts_with("--led"), "{bad}");
        }
        assert!(LedSpec::Log.open().is_ok());
    }

    #[test]
    fn position_sources_parse_for_one_vehicle_and_for_a_fleet() {
        assert!(matches!(PositionSpec::parse("none", None, false).unwrap(), PositionSpec::None));
        assert!(
            matches!(PositionSpec::parse("shm:/dev/shm/a", None, false).unwrap(), PositionSpec::Shm(p) if p == Path::new("/dev/shm/a"))
        );
        assert!(PositionSpec::parse("camera", None, true).unwrap_err().contains("needs --camera-config"));
        assert!(PositionSpec::parse("shm", Some(Path::new("c.json")), true)
            .unwrap_err()
            .contains("only used with"));
        assert!(PositionSpec::parse("udp", None, true)
            .unwrap_err()
            .contains("expected shm, shm:PATH, camera or none"));
        let list = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(PositionSpec::parse_fleet(&list(&["none"]), 3, false).unwrap(), vec![None, None, None]);
        assert_eq!(
            PositionSpec::parse_fleet(&list(&["shm:/a", "none"]), 2, false).unwrap(),
            vec![Some(PathBuf::from("/a")), None]
        );
        assert!(PositionSpec::parse_fleet(&list(&["shm:/a", "shm:/a"]), 2, false)
            .unwrap_err()
            .contains("two vehicles"));
        assert!(PositionSpec::parse_fleet(&list(&["shm"]), 2, false)
            .unwrap_err()
            .contains("given 1 time(s) for 2"));
        assert!(PositionSpec::parse_fleet(&list(&["camera", "none"]), 2, false)
            .unwrap_err()
            .contains("one vehicle"));
        assert!(PositionSpec::parse_fleet(&list(&["none"]), 2, true)
            .unwrap_err()
            .contains("--camera-config"));
    }
}
