//! What `fls localize` reads and writes around the localizer (DESIGN §4): the attitude-prior file
//! (JSON lines `{"file", "roll_rad", "pitch_rad"}`), the loop over a frame source that writes one
//! JSON line (and the shared-memory record) per frame, and the timing of the per-frame pipeline.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::error::{Result, VisionError};
use crate::field::MarkerMap;
use crate::localizer::{AttitudePrior, Localizer, LocalizerOutput, Status};
use crate::shm::{write_record, ShmRecord};
use crate::source::{FrameSource, GrayFrame};

/// The key a frame is matched to its prior by: its file name without the folder.
pub fn file_key(p: &Path) -> String {
    p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// Reads an attitude-prior file: one JSON object `{"file", "roll_rad", "pitch_rad"}` per line
/// (camera attitude, radians, |angle| ≤ π), keyed by [`file_key`]. Blank lines are skipped; a
/// line that is not such an object is [`VisionError::PriorFile`] naming the line and the field.
pub fn read_attitude_priors(path: &Path) -> Result<HashMap<String, AttitudePrior>> {
    let text = fls_core::files::read_input_string(path).map_err(|e| match e {
        fls_core::CoreError::Io { path, source } => VisionError::Io { path, source },
        other => VisionError::PriorFile { path: path.to_path_buf(), line: 0, reason: other.to_string() },
    })?;
    let mut out = HashMap::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let bad = |reason: String| VisionError::PriorFile { path: path.to_path_buf(), line: i + 1, reason };
        let v: serde_json::Value = serde_json::from_str(line).map_err(|e| bad(format!("not JSON: {e}")))?;
        let file = v
            .get("file")
            .and_then(|f| f.as_str())
            .ok_or_else(|| bad("field `file` missing or not a string".into()))?;
        let angle = |k: &str| -> Result<f64> {
            match v.get(k).and_then(|x| x.as_f64()) {
                Some(x) if x.is_finite() && x.abs() <= std::f64::consts::PI => Ok(x),
                _ => Err(bad(format!(
                    "field `{k}` must be a finite angle in radians (|x| <= pi), got {}",
                    v.get(k).map_or("nothing".to_string(), |x| x.to_string())
                ))),
            }
        };
        let prior = AttitudePrior { roll_rad: angle("roll_rad")?, pitch_rad: angle("pitch_rad")? };
        out.insert(file_key(Path::new(file)), prior);
    }
    Ok(out)
}

/// A status as the JSON line names it: `valid`, `flooded`, `blob_count:N`, `inconsistent`,
/// `no_solution`, `implausible`, `ambiguous:N`.
pub fn status_name(s: &Status) -> String {
    match s {
        Status::Valid => "valid".into(),
        Status::Flooded => "flooded".into(),
        Status::BlobCount { found } => format!("blob_count:{found}"),
        Status::Inconsistent { .. } => "inconsistent".into(),
        Status::NoSolution => "no_solution".into(),
        Status::NoMarker => "no_marker".into(),
        Status::Implausible => "implausible".into(),
        Status::Ambiguous { candidates } => format!("ambiguous:{candidates}"),
    }
}

/// One frame's JSON line: file, valid, position_m (camera in the marker frame, m),
/// rotation_rpy_rad, tvec_m (marker in the camera frame), reprojection_px, status, blobs,
/// yaw_ambiguous, attitude_prior; over a marker `map` also `markers`, the ids of the markers the
/// pose was solved from (empty when there is none).
pub fn json_line(file: &Path, out: &LocalizerOutput, map: Option<&MarkerMap>) -> serde_json::Value {
    let pose = out.pose.filter(|_| out.is_valid());
    let mut line = serde_json::json!({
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
    });
    if let Some(map) = map {
        let ids: Vec<&str> = out
            .markers()
            .filter(|_| pose.is_some())
            .filter_map(|i| map.markers().get(i).map(|m| m.id.as_str()))
            .collect();
        line["markers"] = serde_json::json!(ids);
    }
    line
}

/// The median and 99th percentile of `times_ns`, µs (sorts it); `None` when it is empty.
pub fn percentiles_us(times_ns: &mut [u64]) -> Option<(f64, f64)> {
    if times_ns.is_empty() {
        return None;
    }
    times_ns.sort_unstable();
    let q = |f: f64| times_ns[((times_ns.len() - 1) as f64 * f).round() as usize] as f64 / 1000.0;
    Some((q(0.5), q(0.99)))
}

/// Times the per-frame pipeline on preloaded frames: `passes` passes over `frames` (each from a
/// reset localizer), one time per frame and pass, ns.
pub fn time_passes(
    loc: &mut Localizer,
    frames: &[(GrayFrame, Option<AttitudePrior>)],
    passes: usize,
) -> Vec<u64> {
    let mut times_ns = Vec::with_capacity(frames.len() * passes);
    let views: Vec<_> = frames.iter().map(|(f, p)| (f.view(), *p)).collect();
    for _ in 0..passes {
        loc.reset();
        for (v, p) in &views {
            let t = Instant::now();
            let out = loc.process(v, *p);
            let dt = t.elapsed();
            std::hint::black_box(out);
            times_ns.push(dt.as_nanos() as u64);
        }
    }
    times_ns
}

/// How [`localize_frames`] runs.
#[derive(Debug, Clone, Default)]
pub struct FrameLoop {
    /// Stop after this many frames.
    pub limit: Option<u64>,
    /// Also write the shared-memory record after every frame (Unix time stamps).
    pub shm: Option<PathBuf>,
    /// Keep timings: a live source's per-frame pipeline times, or a finite source's frames for
    /// [`time_passes`].
    pub timing: bool,
    /// A live source (a camera): output is flushed after every frame, times are taken as it runs.
    pub live: bool,
}

/// What [`localize_frames`] did.
#[derive(Default)]
pub struct FrameLoopResult {
    /// Frames processed.
    pub frames: u64,
    /// Frames with a valid pose.
    pub valid: usize,
    /// With `timing` on a finite source: the frames and their priors, for [`time_passes`].
    pub preloaded: Vec<(GrayFrame, Option<AttitudePrior>)>,
    /// With `timing` on a live source: each frame's pipeline time, ns (capture excluded).
    pub live_times_ns: Vec<u64>,
}

/// Localizes every frame of `source` (until its end, `limit`, or `stop` is raised between frames),
/// writing one [`json_line`] per frame to `sink` and the shared-memory record when asked.
/// `prior_for` gives each frame's attitude prior by its name.
pub fn localize_frames(
    source: &mut dyn FrameSource,
    loc: &mut Localizer,
    prior_for: &dyn Fn(&str) -> Option<AttitudePrior>,
    options: &FrameLoop,
    sink: &mut dyn Write,
    stop: &AtomicBool,
) -> Result<FrameLoopResult> {
    let sink_error = |source| VisionError::Io { path: PathBuf::from("<output>"), source };
    let mut result = FrameLoopResult::default();
    let limit = options.limit.unwrap_or(u64::MAX);
    while result.frames < limit && !stop.load(Ordering::SeqCst) {
        let Some(frame) = source.next_frame()? else { break };
        result.frames += 1;
        let prior = prior_for(frame.name);
        let t = Instant::now();
        let out = loc.process(&frame.view, prior);
        let dt = t.elapsed();
        result.valid += usize::from(out.is_valid());
        writeln!(sink, "{}", json_line(Path::new(frame.name), &out, loc.map())).map_err(sink_error)?;
        if let Some(shm) = &options.shm {
            let ts = fls_core::clock::unix_s();
            write_record(shm, &ShmRecord::from_output(&out, prior, ts))?;
        }
        if options.timing {
            if options.live {
                result.live_times_ns.push(dt.as_nanos() as u64);
            } else {
                result.preloaded.push((GrayFrame::from_view(&frame.view), prior));
            }
        }
        if options.live {
            // Live output is read as it comes (a pipe, a log being tailed).
            sink.flush().map_err(sink_error)?;
        }
    }
    sink.flush().map_err(sink_error)?;
    Ok(result)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn priors_are_keyed_by_file_name_and_bad_lines_name_line_and_field() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("p.jsonl");
        std::fs::write(&p, "{\"file\": \"a/frame_0000.png\", \"roll_rad\": 0.03, \"pitch_rad\": 0.1}\n\n")
            .unwrap();
        let priors = read_attitude_priors(&p).unwrap();
        assert_eq!(priors["frame_0000.png"].pitch_rad, 0.1);
        std::fs::write(&p, "\n{\"file\": \"x.png\", \"roll_rad\": 4, \"pitch_rad\": 0}\n").unwrap();
        let e = read_attitude_priors(&p).unwrap_err();
        assert!(e.is_bad_input());
        assert!(e.to_string().contains("line 2") && e.to_string().contains("roll_rad"), "{e}");
        let missing = read_attitude_priors(&dir.path().join("none")).unwrap_err();
        assert!(matches!(missing, VisionError::Io { .. }), "{missing}");
    }

    #[test]
    fn percentiles_of_nothing_are_none() {
        assert_eq!(percentiles_us(&mut []), None);
        let mut t: Vec<u64> = (1..=100).map(|i| i * 1000).collect();
        assert_eq!(percentiles_us(&mut t), Some((51.0, 99.0)));
    }
}
