//! `fls localize`: marker localization on recorded frames or a live camera (DESIGN §4).
//!
//! Files and the camera go through the same [`FrameSource`] loop, one JSON line (and one
//! shared-memory record) per frame. `--timing` on files re-runs the pipeline on the preloaded
//! frames (decode excluded); on a camera it times each frame's pipeline as it runs (capture
//! excluded).

use crate::exit::bad_input;
use anyhow::Context;
use fls_vision::output::{
    file_key, localize_frames, percentiles_us, read_attitude_priors, time_passes, FrameLoop, FrameLoopResult,
};
use fls_vision::shm::DEFAULT_SHM_PATH;
use fls_vision::source::{FileSource, FrameSource};
use fls_vision::{CameraConfig, Localizer, LocalizerParams, Method};
use std::io::{BufWriter, Write};

use fls_core::files::AtomicFile;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

// Localize the camera from frames of the 4-LED floor marker: one JSON line per frame (DESIGN §3).
#[derive(clap::Args, Debug)]
pub struct LocalizeArgs {
    /// Camera config JSON (camera_matrix, dist_coeffs k1,k2,p1,p2,k3, marker_points in metres).
    #[arg(long, value_name = "CAMERA.json")]
    pub config: PathBuf,
    /// Marker map (fls-marker-map JSON, DESIGN §2): localize over its markers instead of the
    /// config's one; each line then lists the `markers` used.
    #[arg(long, value_name = "MAP.json")]
    pub map: Option<PathBuf>,
    /// Frames: PNG or PGM files, or folders of them (taken sorted by name).
    #[arg(required_unless_present = "device", conflicts_with = "device", value_name = "FILES|DIR")]
    pub inputs: Vec<PathBuf>,
    /// Stream frames from a V4L2 camera instead (e.g. /dev/video0; GREY/Y8, else the Y bytes of
    /// YUYV/UYVY). Needs a build with `--features v4l2`. Runs until --frames or Ctrl-C.
    #[arg(long, value_name = "/dev/videoN")]
    pub device: Option<PathBuf>,
    /// Camera image width requested from --device, pixels (the size the config was calibrated at).
    #[arg(long, default_value_t = 640, value_name = "PX")]
    pub width: u32,
    /// Camera image height requested from --device, pixels.
    #[arg(long, default_value_t = 480, value_name = "PX")]
    pub height: u32,
    /// Camera frame rate requested from --device, Hz.
    #[arg(long, default_value_t = 120.0, value_name = "HZ")]
    pub fps: f64,
    /// Stop after N frames.
    #[arg(long, value_name = "N")]
    pub frames: Option<u64>,
    /// Pipeline: `fls` (ours: sub-pixel centroids, consistency gate, IPPE + LM or the
    /// attitude-aided solver) or `reference` (the original OpenCV pipeline, reproduced).
    #[arg(long, value_enum, default_value = "fls")]
    pub method: MethodArg,
    /// Roll/pitch prior, JSON lines {"file", "roll_rad", "pitch_rad"} (camera attitude, radians,
    /// dataset convention), matched by file name. Frames without a line are solved without one.
    /// Ignored by --method reference; not with --device (its frames have no file names).
    #[arg(long, value_name = "FILE", conflicts_with = "device")]
    pub attitude_prior: Option<PathBuf>,
    /// Write the per-frame JSON lines to this file instead of standard output (a summary line
    /// goes to standard output). (`--json-out` is an old spelling of it.)
    #[arg(short = 'o', long = "output", alias = "json-out", value_name = "FILE")]
    pub json_out: Option<PathBuf>,
    /// After processing, time the per-frame pipeline with all frames preloaded (decode excluded)
    /// and print `median_us=… p99_us=… frames=…`. With --device: each frame's pipeline as it
    /// runs (capture excluded).
    #[arg(long)]
    pub timing: bool,
    /// Passes over the frames for --timing (each frame timed on every pass). Default 5.
    #[arg(long, default_value_t = 5, value_name = "N")]
    pub timing_passes: usize,
    /// Also write the original's 40-byte shared-memory record after every frame (the time stamp is
    /// Unix time, s), to
    /// /dev/shm/pos_shared_mem or `--shm=PATH`.
    #[arg(long, value_name = "PATH", num_args = 0..=1, require_equals = true, default_missing_value = DEFAULT_SHM_PATH)]
    pub shm: Option<PathBuf>,
    /// Brightness threshold: a pixel is bright when its value is > this (0–255). Default 204
    /// (0.8·255, the original's).
    #[arg(long, default_value_t = 204, value_name = "DN")]
    pub threshold: u8,
    /// Reject a marker fit whose reprojection RMS exceeds this, pixels (fls method). Default 0.5.
    #[arg(long, default_value_t = 0.5, value_name = "PX")]
    pub max_reprojection_px: f64,
    /// Tolerate up to N bright blobs beyond the marker's four (0–4): every 4-subset is fitted and
    /// the consistent one kept (several: the one continuing the previous frame, else rejected).
    /// Default 0 rejects any frame with more than four blobs, as the reference data set requires.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub max_extra_blobs: usize,
    /// 1σ of the --attitude-prior's roll and pitch, degrees: the attitude-aided pose is refined
    /// in all six degrees of freedom with the prior as a Gaussian. 0 takes the prior as exact
    /// (only yaw and position are solved). Default 0.5.
    #[arg(long, default_value_t = 0.5, value_name = "DEG")]
    pub attitude_sigma_deg: f64,
}

/// `--method` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Ours.
    Fls,
    /// The original pipeline.
    Reference,
}

fn vision_err(e: fls_vision::VisionError) -> anyhow::Error {
    if e.is_bad_input() {
        bad_input(e.to_string())
    } else {
        anyhow::Error::new(e)
    }
}

/// A file read for `flag`: a file that cannot be read is bad input naming the flag.
fn flagged<T>(r: Result<T, fls_vision::VisionError>, flag: &str) -> anyhow::Result<T> {
    r.map_err(|e| match e {
        fls_vision::VisionError::Io { .. } => bad_input(format!("{flag}: {e}")),
        other => vision_err(other),
    })
}

/// The camera behind --device.
#[cfg(feature = "v4l2")]
fn open_camera(device: &Path, args: &LocalizeArgs) -> anyhow::Result<Box<dyn FrameSource>> {
    let size = (args.width, args.height, args.fps);
    Ok(Box::new(open_v4l2(device, size, "--device", "--width/--height/--fps", "fls localize")?))
}

/// Opens a V4L2 camera at `width_px`×`height_px` and `rate_hz` (`fls localize --device`, `fls fly
/// --position-source camera`) and says on stderr what the driver agreed to. Errors name the flags:
/// bad sizes or a missing device are bad input (exit 2), a device that exists but fails is not.
#[cfg(feature = "v4l2")]
pub(crate) fn open_v4l2(
    device: &Path,
    (width_px, height_px, rate_hz): (u32, u32, f64),
    device_flag: &str,
    size_flags: &str,
    who: &str,
) -> anyhow::Result<fls_vision::v4l2::V4l2Source> {
    let params = fls_vision::v4l2::CaptureParams { width_px, height_px, rate_hz, ..Default::default() };
    let camera = fls_vision::v4l2::V4l2Source::open(device, &params).map_err(|e| {
        let flag = if matches!(e, fls_vision::VisionError::InvalidSetting { .. }) {
            size_flags
        } else {
            device_flag
        };
        if e.is_bad_input() {
            bad_input(format!("{flag}: {e}"))
        } else {
            anyhow::Error::new(e).context(flag.to_string())
        }
    })?;
    eprintln!("{who}: {}", camera.describe());
    Ok(camera)
}

/// Without the `v4l2` feature there is no camera source.
#[cfg(not(feature = "v4l2"))]
fn open_camera(device: &Path, _args: &LocalizeArgs) -> anyhow::Result<Box<dyn FrameSource>> {
    Err(bad_input(format!(
        "--device {}: this build has no camera support; build with `--features v4l2` \
         (cargo build --release --features v4l2)",
        device.display()
    )))
}

/// Runs `fls localize`.
pub fn run(args: LocalizeArgs) -> anyhow::Result<()> {
    let config = flagged(CameraConfig::load(&args.config), "--config")?;
    let (r, a) = (args.max_reprojection_px, args.attitude_sigma_deg);
    let refused = [
        (r.is_nan() || r <= 0.0).then(|| format!("--max-reprojection-px must be > 0, got {r}")),
        (args.timing && args.timing_passes == 0).then(|| "--timing-passes must be >= 1, got 0".into()),
        (!a.is_finite() || a < 0.0).then(|| format!("--attitude-sigma-deg must be >= 0, got {a}")),
        (args.max_extra_blobs > fls_vision::localizer::MAX_EXTRA_BLOBS)
            .then(|| format!("--max-extra-blobs must be 0..=4, got {}", args.max_extra_blobs)),
        (args.frames == Some(0)).then(|| "--frames must be >= 1, got 0".into()),
    ];
    if let Some(why) = refused.into_iter().flatten().next() {
        return Err(bad_input(why));
    }
    let mut params = LocalizerParams {
        method: match args.method {
            MethodArg::Fls => Method::Fls,
            MethodArg::Reference => Method::Reference,
        },
        max_reprojection_px: args.max_reprojection_px,
        max_extra_blobs: args.max_extra_blobs,
        attitude_sigma_rad: (args.attitude_sigma_deg > 0.0).then(|| args.attitude_sigma_deg.to_radians()),
        ..LocalizerParams::default()
    };
    params.blobs.threshold = args.threshold;
    let priors = args.attitude_prior.as_deref().map(read_attitude_priors).transpose();
    let priors = priors.map_err(|e| bad_input(format!("--attitude-prior {e}")))?;
    let prior_for = |name: &str| priors.as_ref().and_then(|m| m.get(&file_key(Path::new(name))).copied());
    let live = args.device.is_some();
    let mut source: Box<dyn FrameSource> = match &args.device {
        Some(device) => open_camera(device, &args)?,
        None => {
            let files = FileSource::open(&args.inputs).map_err(|e| bad_input(format!("FILES|DIR: {e}")))?;
            if files.files().is_empty() {
                return Err(bad_input("FILES|DIR: no PNG or PGM frames found"));
            }
            Box::new(files)
        }
    };
    let map = args.map.as_deref().map(|m| flagged(fls_vision::MarkerMap::load(m), "--map")).transpose()?;
    let mut loc = Localizer::over(&config, map.as_ref(), params).map_err(vision_err)?;
    // One writer per record (two would mix two vehicles' positions), held until the command ends.
    let _record_lock = args
        .shm
        .as_deref()
        .map(|p| fls_core::shm::WriterLock::acquire(p, "fls localize --shm"))
        .transpose()
        .map_err(|e| bad_input(format!("--shm: {e}")))?;
    // A camera runs until --frames or Ctrl-C/SIGTERM, which end the loop between frames so the
    // outputs are complete and flushed.
    let stop = if live { super::stop_on_signals()? } else { Arc::new(AtomicBool::new(false)) };
    // Written whole or not at all (a frame that fails leaves no half-written file).
    let mut out = args.json_out.as_deref().map(AtomicFile::create).transpose().context("--output")?;
    let mut sink: Box<dyn Write> = match &mut out {
        Some(file) => Box::new(BufWriter::new(file)),
        None => Box::new(BufWriter::new(std::io::stdout().lock())),
    };
    let options = FrameLoop { limit: args.frames, shm: args.shm.clone(), timing: args.timing, live };
    let run = localize_frames(source.as_mut(), &mut loc, &prior_for, &options, &mut sink, &stop).map_err(
        |e| match (&e, &args.shm) {
            (fls_vision::VisionError::Io { path, .. }, Some(shm)) if path == shm => {
                anyhow::Error::new(e).context(format!("--shm {}", shm.display()))
            }
            _ => vision_err(e),
        },
    )?;
    drop(sink); // flushed by localize_frames
    out.map(AtomicFile::commit).transpose()?;
    let FrameLoopResult { frames, valid, preloaded, mut live_times_ns } = run;
    if args.json_out.is_some() {
        println!("frames={} valid={} method={:?}", frames, valid, args.method);
    }
    if let (true, Some((median, p99))) = (args.timing && live, percentiles_us(&mut live_times_ns)) {
        println!("median_us={median:.1} p99_us={p99:.1} frames={}", live_times_ns.len());
    }
    let mut times_ns = time_passes(&mut loc, &preloaded, args.timing_passes);
    if let Some((median, p99)) = percentiles_us(&mut times_ns) {
        println!("median_us={median:.1} p99_us={p99:.1} frames={}", preloaded.len());
    }
    Ok(())
}
