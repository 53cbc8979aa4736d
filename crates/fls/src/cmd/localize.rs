//! `fls localize`: marker localization on recorded frames or a live camera (DESIGN §4).
//!
//! Files and the camera go through the same [`FrameSource`] loop, one JSON line (and one
//! shared-memory record) per frame. `--timing` on files re-runs the pipeline on the preloaded
//! frames (decode excluded); on a camera it times each frame's pipeline as it runs (capture
//! excluded).

use crate::exit::bad_input;
use anyhow::Context;
use fls_vision::shm::{write_record, ShmRecord, DEFAULT_SHM_PATH};
use fls_vision::source::{FileSource, FrameSource, GrayFrame};
use fls_vision::{AttitudePrior, CameraConfig, Localizer, LocalizerOutput, LocalizerParams, Method, Status};
use std::collections::HashMap;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Localize the camera from frames of the 4-LED floor marker.
///
/// Prints one JSON line per frame (or writes them to --output): file, valid, position_m (camera
/// in the marker frame, metres), rotation_rpy_rad (camera roll, pitch, yaw), reprojection_px,
/// tvec_m (marker in the camera frame), status, blobs, yaw_ambiguous.
#[derive(clap::Args, Debug)]
pub struct LocalizeArgs {
    /// Camera config JSON (camera_matrix, dist_coeffs k1,k2,p1,p2,k3, marker_points in metres).
    #[arg(long, value_name = "CAMERA.json")]
    pub config: PathBuf,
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

fn read_priors(path: &Path) -> anyhow::Result<HashMap<String, AttitudePrior>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_input(format!("--attitude-prior {}: {e}", path.display())))?;
    let mut out = HashMap::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let at = || format!("--attitude-prior {} line {}", path.display(), i + 1);
        let v: serde_json::Value =
            serde_json::from_str(line).map_err(|e| bad_input(format!("{}: not JSON: {e}", at())))?;
        let file = v
            .get("file")
            .and_then(|f| f.as_str())
            .ok_or_else(|| bad_input(format!("{}: field `file` missing or not a string", at())))?;
        let num = |k: &str| -> anyhow::Result<f64> {
            match v.get(k).and_then(|x| x.as_f64()) {
                Some(x) if x.is_finite() && x.abs() <= std::f64::consts::PI => Ok(x),
                _ => Err(bad_input(format!(
                    "{}: field `{k}` must be a finite angle in radians (|x| <= pi), got {}",
                    at(),
                    v.get(k).map_or("nothing".to_string(), |x| x.to_string())
                ))),
            }
        };
        let prior = AttitudePrior { roll_rad: num("roll_rad")?, pitch_rad: num("pitch_rad")? };
        out.insert(file_key(Path::new(file)), prior);
    }
    Ok(out)
}

fn file_key(p: &Path) -> String {
    p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
}

fn status_name(s: &Status) -> String {
    match s {
        Status::Valid => "valid".into(),
        Status::Flooded => "flooded".into(),
        Status::BlobCount { found } => format!("blob_count:{found}"),
        Status::Inconsistent { .. } => "inconsistent".into(),
        Status::NoSolution => "no_solution".into(),
        Status::Implausible => "implausible".into(),
        Status::Ambiguous { candidates } => format!("ambiguous:{candidates}"),
        _ => "other".into(),
    }
}

fn json_line(file: &Path, out: &LocalizerOutput) -> serde_json::Value {
    let pose = out.pose.filter(|_| out.is_valid());
    serde_json::json!({
        "file": file.display().to_string(),
        "valid": pose.is_some(),
        "position_m": pose.map(|p| { let c = p.camera_position_m(); [c.x, c.y, c.z] }),
        "rotation_rpy_rad": pose.map(|p| { let (r, pi, y) = p.camera_rpy_rad(); [r, pi, y] }),
        "tvec_m": pose.map(|p| [p.t_m.x, p.t_m.y, p.t_m.z]),
        "reprojection_px": out.reprojection_px.filter(|v| v.is_finite()),
        "status": status_name(&out.status),
        "blobs": out.blob_count,
        "yaw_ambiguous": out.yaw_ambiguous,
        "attitude_prior": out.used_attitude_prior,
    })
}

fn percentiles_us(times_ns: &mut [u64]) -> (f64, f64) {
    times_ns.sort_unstable();
    let q = |f: f64| times_ns[((times_ns.len() - 1) as f64 * f).round() as usize] as f64 / 1000.0;
    (q(0.5), q(0.99))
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
    params.validate().map_err(|e| bad_input(format!("{size_flags}: {e}")))?;
    let camera = fls_vision::v4l2::V4l2Source::open(device, &params).map_err(|e| {
        if device.exists() {
            anyhow::Error::new(e).context(device_flag.to_string())
        } else {
            bad_input(format!("{device_flag}: {e}"))
        }
    })?;
    eprintln!(
        "{who}: {} streaming {} {}x{} at {}",
        device.display(),
        camera.format(),
        camera.size_px().0,
        camera.size_px().1,
        camera.rate_hz().map_or("the driver's rate".to_string(), |r| format!("{r:.1} Hz"))
    );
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
    let config = CameraConfig::load(&args.config).map_err(|e| match e {
        fls_vision::VisionError::Io { .. } => bad_input(format!("--config: {e}")),
        other => vision_err(other),
    })?;
    if args.max_reprojection_px.is_nan() || args.max_reprojection_px <= 0.0 {
        return Err(bad_input(format!(
            "--max-reprojection-px must be > 0, got {}",
            args.max_reprojection_px
        )));
    }
    if args.timing && args.timing_passes == 0 {
        return Err(bad_input("--timing-passes must be >= 1, got 0"));
    }
    if !args.attitude_sigma_deg.is_finite() || args.attitude_sigma_deg < 0.0 {
        return Err(bad_input(format!("--attitude-sigma-deg must be >= 0, got {}", args.attitude_sigma_deg)));
    }
    if args.max_extra_blobs > fls_vision::localizer::MAX_EXTRA_BLOBS {
        return Err(bad_input(format!("--max-extra-blobs must be 0..=4, got {}", args.max_extra_blobs)));
    }
    if args.frames == Some(0) {
        return Err(bad_input("--frames must be >= 1, got 0"));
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
    let priors = match &args.attitude_prior {
        Some(p) => Some(read_priors(p)?),
        None => None,
    };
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
    let mut loc = Localizer::new(&config, params).map_err(vision_err)?;
    // A camera runs until --frames or Ctrl-C/SIGTERM, which end the loop between frames so the
    // outputs are complete and flushed.
    let stop = Arc::new(AtomicBool::new(false));
    if live {
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(sig, stop.clone()).context("installing the signal handler")?;
        }
    }
    let mut sink: Box<dyn Write> = match &args.json_out {
        Some(p) => Box::new(BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("--output {}", p.display()))?,
        )),
        None => Box::new(BufWriter::new(std::io::stdout().lock())),
    };
    let (mut frames, mut valid) = (0u64, 0usize);
    // --timing: files keep their frames for the timed passes; a camera times as it goes.
    let mut preloaded: Vec<(GrayFrame, Option<AttitudePrior>)> = Vec::new();
    let mut live_times_ns: Vec<u64> = Vec::new();
    let limit = args.frames.unwrap_or(u64::MAX);
    while frames < limit && !stop.load(Ordering::SeqCst) {
        let Some(frame) = source.next_frame().map_err(vision_err)? else { break };
        frames += 1;
        let prior = prior_for(frame.name);
        let t = Instant::now();
        let out = loc.process(&frame.view, prior);
        let dt = t.elapsed();
        valid += usize::from(out.is_valid());
        writeln!(sink, "{}", json_line(Path::new(frame.name), &out))?;
        if let Some(shm) = &args.shm {
            let ts = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64());
            write_record(shm, &ShmRecord::from_output(&out, prior, ts))
                .with_context(|| format!("--shm {}", shm.display()))?;
        }
        if args.timing {
            if live {
                live_times_ns.push(dt.as_nanos() as u64);
            } else {
                preloaded.push((GrayFrame::from_view(&frame.view), prior));
            }
        }
        if live {
            // Live output is read as it comes (a pipe, a log being tailed).
            sink.flush()?;
        }
    }
    sink.flush()?;
    drop(sink);
    if args.json_out.is_some() {
        println!("frames={} valid={} method={:?}", frames, valid, args.method);
    }
    if args.timing && live && !live_times_ns.is_empty() {
        let (median, p99) = percentiles_us(&mut live_times_ns);
        println!("median_us={median:.1} p99_us={p99:.1} frames={}", live_times_ns.len());
    }
    if args.timing && !preloaded.is_empty() {
        let mut times_ns: Vec<u64> = Vec::with_capacity(preloaded.len() * args.timing_passes);
        let views: Vec<_> = preloaded.iter().map(|(f, p)| (f.view(), *p)).collect();
        for _ in 0..args.timing_passes {
            loc.reset();
            for (v, p) in &views {
                let t = Instant::now();
                let out = loc.process(v, *p);
                let dt = t.elapsed();
                std::hint::black_box(out);
                times_ns.push(dt.as_nanos() as u64);
            }
        }
        let (median, p99) = percentiles_us(&mut times_ns);
        println!("median_us={median:.1} p99_us={p99:.1} frames={}", preloaded.len());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: LocalizeArgs,
    }

    fn fixtures() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../fls-vision/tests/fixtures")
    }

    fn parse(extra: &[&str]) -> LocalizeArgs {
        let cfg = fixtures().join("innomaker_gs_camera_config.json");
        let frames = fixtures().join("frames");
        let mut argv = vec!["localize".to_string(), "--config".into(), cfg.display().to_string()];
        argv.extend(extra.iter().map(|s| s.to_string()));
        argv.push(frames.display().to_string());
        Cli::try_parse_from(argv).unwrap().args
    }

    fn lines(p: &Path) -> Vec<serde_json::Value> {
        std::fs::read_to_string(p).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
    }

    #[test]
    fn json_out_has_one_line_per_frame_with_the_contract_fields() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.jsonl");
        let shm = dir.path().join("shm");
        let out_s = out.display().to_string();
        let shm_s = format!("--shm={}", shm.display());
        run(parse(&["--json-out", &out_s, &shm_s])).unwrap();
        let rows = lines(&out);
        assert_eq!(rows.len(), 14);
        assert_eq!(rows.iter().filter(|r| r["valid"] == true).count(), 6);
        for r in &rows {
            for k in ["file", "valid", "position_m", "rotation_rpy_rad", "reprojection_px"] {
                assert!(r.get(k).is_some(), "{k} missing in {r}");
            }
            if r["valid"] == true {
                assert_eq!(r["position_m"].as_array().unwrap().len(), 3);
            }
        }
        // The last frame written to the record is frame_0123 (decoy): an invalid record.
        let rec = std::fs::read(&shm).unwrap();
        assert_eq!(rec.len(), 40);
        assert_eq!(rec[0], 0);
    }

    #[test]
    fn reference_method_and_prior_run() {
        let dir = tempfile::tempdir().unwrap();
        let prior = dir.path().join("p.jsonl");
        std::fs::write(
            &prior,
            "{\"file\": \"frame_0000.png\", \"roll_rad\": 0.0339, \"pitch_rad\": 0.1458}\n",
        )
        .unwrap();
        let out = dir.path().join("b.jsonl");
        let (p, o) = (prior.display().to_string(), out.display().to_string());
        run(parse(&["--attitude-prior", &p, "--json-out", &o])).unwrap();
        let rows = lines(&out);
        assert_eq!(rows[0]["attitude_prior"], true);
        assert_eq!(rows[1]["attitude_prior"], false);
        run(parse(&["--method", "reference", "--json-out", &o])).unwrap();
        assert_eq!(lines(&out).iter().filter(|r| r["valid"] == true).count(), 9);
    }

    #[test]
    fn frames_stops_after_n_frames_in_name_order() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("n.jsonl");
        let o = out.display().to_string();
        run(parse(&["--frames", "3", "--json-out", &o])).unwrap();
        let rows = lines(&out);
        let names: Vec<&str> = rows.iter().map(|r| r["file"].as_str().unwrap()).collect();
        assert_eq!(names.len(), 3);
        assert!(names[0].ends_with("frame_0000.png") && names[2].ends_with("frame_0002.png"), "{names:?}");
        assert_eq!(crate::exit::code_for(&run(parse(&["--frames", "0"])).unwrap_err()), 2);
    }

    #[cfg(not(feature = "v4l2"))]
    #[test]
    fn device_without_the_feature_exits_2_and_says_how_to_build() {
        let cfg = fixtures().join("innomaker_gs_camera_config.json");
        let argv = ["localize", "--config", cfg.to_str().unwrap(), "--device", "/dev/video0"];
        let e = run(Cli::try_parse_from(argv).unwrap().args).unwrap_err();
        assert_eq!(crate::exit::code_for(&e), 2);
        assert!(e.to_string().contains("--features v4l2") && e.to_string().contains("/dev/video0"), "{e}");
    }

    #[test]
    fn device_and_files_exclude_each_other() {
        let cfg = fixtures().join("innomaker_gs_camera_config.json");
        let argv = ["localize", "--config", cfg.to_str().unwrap(), "--device", "/dev/video0", "x.png"];
        assert!(Cli::try_parse_from(argv).is_err());
        assert!(Cli::try_parse_from(["localize", "--config", cfg.to_str().unwrap()]).is_err());
    }

    #[test]
    fn bad_inputs_exit_2_and_name_the_argument() {
        let dir = tempfile::tempdir().unwrap();
        let bad_cfg = dir.path().join("c.json");
        std::fs::write(&bad_cfg, r#"{"camera_matrix": [[1,0,0],[0,1,0],[0,0,1]], "dist_coeffs": [0,0,0]}"#)
            .unwrap();
        let mut a = parse(&[]);
        a.config = bad_cfg;
        let e = run(a).unwrap_err();
        assert_eq!(crate::exit::code_for(&e), 2);
        assert!(e.to_string().contains("dist_coeffs"), "{e}");

        let prior = dir.path().join("p.jsonl");
        std::fs::write(&prior, "{\"file\": \"x.png\", \"roll_rad\": \"a\", \"pitch_rad\": 0}\n").unwrap();
        let p = prior.display().to_string();
        let e = run(parse(&["--attitude-prior", &p])).unwrap_err();
        assert_eq!(crate::exit::code_for(&e), 2);
        assert!(e.to_string().contains("roll_rad") && e.to_string().contains("line 1"), "{e}");

        let mut a = parse(&[]);
        a.inputs = vec![dir.path().join("missing")];
        let e = run(a).unwrap_err();
        assert_eq!(crate::exit::code_for(&e), 2);
        assert!(e.to_string().contains("FILES|DIR"), "{e}");

        let e = run(parse(&["--max-reprojection-px=-1"])).unwrap_err();
        assert_eq!(crate::exit::code_for(&e), 2);
    }
}
