//! The run summary (`summary.json` per letter, DESIGN §3), built from a mission report and the
//! trajectory it flew. Pure: no files, no clock.

use std::path::Path;

use fls_core::flight_log::{FlightRow, Phase};
use fls_core::Trajectory;
use fls_metric::{delta_traj_lit_mm, delta_traj_mm, FlownLog, TargetShape, Window};
use serde::{Deserialize, Serialize};

use crate::led::LitFragmentStyle;
use crate::mission::MissionReport;

/// The `format` value of run summaries.
pub const SUMMARY_FORMAT: &str = "fls-run-summary";
/// The `version` of run summaries this build writes.
pub const SUMMARY_VERSION: u32 = 1;

/// Where the flight controller's position estimates came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Localization {
    /// The simulator's truth plus modelled localizer noise.
    Truth,
    /// The camera pipeline (real or rendered frames).
    Camera,
}

/// Which planning and tracking pipeline made and flew the setpoints (`fls illuminate --pipeline`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Pipeline {
    /// Ours: the paper's planner timing with acceleration feed-forward and the tracking levers
    /// (docs/notes/accuracy.md).
    #[default]
    Fls,
    /// The paper's: the reference profile, position + velocity setpoints only, no compensation.
    Paper,
}

impl Pipeline {
    /// `fls` or `paper`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Fls => "fls",
            Self::Paper => "paper",
        }
    }
}

/// What the summary needs besides the report and the trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunContext {
    /// The letter flown.
    pub letter: String,
    /// The simulation seed.
    pub seed: u64,
    /// The localization source.
    pub localization: Localization,
    /// The pipeline, when the run chose one (`fls illuminate`); `None` for a given trajectory file.
    pub pipeline: Option<Pipeline>,
    /// The fls pipeline's levers in effect (`fls illuminate --levers`); empty otherwise.
    pub levers: Vec<String>,
}

/// The planner settings the trajectory was made with (from its file; `None` when not recorded).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerSettings {
    /// Setpoints per second.
    pub fps: f64,
    /// `exact` or `reference`.
    pub profile: Option<String>,
    /// Maximum speed, m/s.
    pub speed_mps: Option<f64>,
    /// Acceleration, m/s² (0: constant speed).
    pub accel_mps2: Option<f64>,
    /// Letter width, m.
    pub width_m: Option<f64>,
    /// Letter height, m.
    pub height_m: Option<f64>,
}

/// `summary.json` for one letter (DESIGN §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Always [`SUMMARY_FORMAT`].
    pub format: String,
    /// Always [`SUMMARY_VERSION`].
    pub version: u32,
    /// The letter flown.
    pub letter: String,
    /// Δ_Traj, paper form (DESIGN §6), mm; `null` when no row was logged in `phase == trajectory`.
    pub delta_traj_mm: Option<f64>,
    /// `implausible` when Δ_Traj exceeds [`IMPLAUSIBLE_DELTA_TRAJ_MM`] (a flight that far off its
    /// drawing is no result, whatever else went right), `ok` otherwise; absent without a Δ_Traj.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<String>,
    /// Δ_Traj, lit form (DESIGN §6), mm; `null` when the LED was never on.
    pub delta_traj_lit_mm: Option<f64>,
    /// How Δ_Traj was computed: `points` (nearest setpoint) with centroid alignment.
    pub delta_traj_target: TargetShape,
    /// One pass without its RETURN fragments (lit and dark), s — the paper's illumination duration.
    pub illumination_s: f64,
    /// The lit fragments of one pass only, s.
    pub lit_s: f64,
    /// From the first arming attempt to the disarm, s.
    pub flight_s: f64,
    /// Passes asked for.
    pub repeats: u32,
    /// Passes flown to their end.
    pub passes_completed: u32,
    /// Whether the vehicle armed (`false`: the flight stopped before it left the ground).
    #[serde(default = "default_true")]
    pub armed: bool,
    /// Armed, flew, and was confirmed on the ground and disarmed at the end (`false` for a
    /// vehicle that never armed).
    pub landed: bool,
    /// `null`, or why the mission ended early (`battery`, `localization`, `interrupt`, …).
    pub failsafe: Option<String>,
    /// The vehicle's message when a command failed.
    pub error: Option<String>,
    /// The simulation seed.
    pub seed: u64,
    /// `truth` or `camera`.
    pub localization: Localization,
    /// `fls` or `paper` (`fls illuminate --pipeline`); absent for a given trajectory file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pipeline: Option<Pipeline>,
    /// The setpoints carried an acceleration feed-forward.
    #[serde(default)]
    pub feed_forward: bool,
    /// The fls pipeline's levers in effect (empty for the paper's pipeline).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub levers: Vec<String>,
    /// The per-axis lead the measured passes flew with, s (absent when none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_s: Option<crate::tracking::AxisLead>,
    /// The planner settings.
    pub planner: PlannerSettings,
    /// Rows in `flight.csv`.
    pub log_rows: usize,
    /// What the light showed: the colour and brightness of each LIT fragment, in flight order
    /// (`fragment` is the index among all fragments, `lit` among the LIT ones). The flight log's
    /// `led` column says only on/off; this says in which style. Every pass shows the same styles;
    /// `passes_completed` says how many passes showed them in full.
    #[serde(default)]
    pub led_fragments: Vec<LitFragmentStyle>,
    /// What a viewer would read in the letter's long exposure (`fls legibility`); absent when the
    /// LED was never on or the caller did not score it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub legibility: Option<LegibilityScore>,
    /// The text flown as one drawing (`--text`); absent for letters and shapes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
    /// How often the endpoint's simulator said it fell behind the wall clock during the flight
    /// (`fls sim serve`'s "fell behind" warning, at most one a second): such a flight measures the
    /// machine as well as the drone. Absent when it never did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulator_fell_behind: Option<u32>,
    /// The first and last log time of phase `trajectory`, s: the window of the paper form, which
    /// `fls metric` takes to measure a `vicon.json` beside the log ([`trajectory_window_s`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory_window_s: Option<[f64; 2]>,
    /// A real flight's record (`fls fly`); absent for simulated runs.
    #[serde(default, flatten, skip_serializing_if = "Option::is_none")]
    pub flown: Option<FlownRecord>,
}

/// What `fls fly` adds to a flight's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlownRecord {
    /// Where the logged positions come from: the flight controller's estimate, or the endpoint's
    /// true position where it sends one (SIM_STATE).
    pub positions: String,
    /// Whether `x_m`…`z_m` hold the endpoint's true position (then `delta_traj_mm` is the true
    /// path's); else they hold the estimate.
    #[serde(default)]
    pub true_positions: bool,
    /// Δ_Traj of the flight controller's estimate (the `est_*` columns), mm.
    #[serde(default)]
    pub delta_traj_estimate_mm: Option<f64>,
    /// Its lit form, mm.
    #[serde(default)]
    pub delta_traj_estimate_lit_mm: Option<f64>,
    /// The flight controller's STATUSTEXT messages, in order.
    pub statustext: Vec<String>,
    /// The Unix time of the log's t = 0, s (to match a motion-capture log).
    pub start_unix_s: f64,
    /// Each flight-controller parameter a lever set for the flight and put back after it.
    pub fc_params_set: Vec<ParamChange>,
    /// The streams the link carried (the link budget's choice, `crate::budget`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkRecord>,
    /// The flight controller's geofence set for the flight and put back after it, with its breach
    /// (`crate::fc_fence`); absent when none was set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fc_fence: Option<crate::fc_fence::FcFenceRecord>,
}

/// The link budget's choice for a flight, as its summary keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkRecord {
    /// The serial link's baud rate; `None` for TCP or UDP.
    pub baud: Option<u32>,
    /// The message that carried the positions (`ODOMETRY`, `VISION_POSITION_ESTIMATE`), if any.
    pub position: Option<String>,
    /// Positions a second at most, Hz.
    pub position_rate_hz: f64,
    /// The position stream's byte budget, B/s (`None`: no limit).
    pub position_budget_bps: Option<f64>,
    /// LOCAL_POSITION_NED and ATTITUDE, Hz.
    pub telemetry_rate_hz: f64,
    /// SIM_STATE, Hz (0: not asked for).
    pub truth_rate_hz: f64,
    /// The planned uplink, B/s.
    pub up_bps: f64,
    /// The planned downlink, B/s.
    pub down_bps: f64,
}

/// A flight-controller parameter set for one flight (defined beside the fence, whose record holds
/// them, so the two modules do not import each other).
pub use crate::fc_fence::ParamChange;

/// The first and last log time of phase `trajectory` in `rows`, s.
pub fn trajectory_window_s(rows: &[FlightRow]) -> Option<[f64; 2]> {
    let mut it = rows.iter().filter(|r| r.phase == Phase::Trajectory).map(|r| r.t_s);
    let first = it.next()?;
    Some([first, it.next_back().unwrap_or(first)])
}

/// Writes `summary` to `path` (pretty JSON, keys in alphabetical order), atomically: a reader
/// never sees half a file, and a failed write leaves the old one.
///
/// # Errors
/// The I/O error of writing or renaming.
pub fn write_summary(path: &Path, summary: &RunSummary) -> std::io::Result<()> {
    // Through a `Value`, whose map keeps its keys sorted, so every summary has one key order.
    let value = serde_json::to_value(summary).map_err(std::io::Error::other)?;
    let text = serde_json::to_string_pretty(&value).map_err(std::io::Error::other)?;
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text.as_bytes())?;
    std::fs::rename(&tmp, path)
}

/// The legibility recogniser's reading of a letter's long exposure.
///
/// For a text of two or more characters (`--text`) the picture is read as a row
/// (`fls legibility --word`): `read` is the row's text, `score` its least sure glyph's score,
/// `intended_score` the least score of an intended character at its glyph and `intended_rank` the
/// worst rank of one (1 = every glyph read as intended; both 0 and the number of classes + 1 when
/// the row holds another number of glyphs), `candidates` empty. A text of one character is scored
/// as a letter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegibilityScore {
    /// The character read: the top candidate (`none` when no character is seen).
    pub read: String,
    /// The top candidate's score, 0…1.
    pub score: f64,
    /// The intended letter's score, 0…1.
    pub intended_score: f64,
    /// The intended letter's rank among the recogniser's classes (A–Z, 0–9, the lower-case shapes
    /// and `none`; 1 = read as intended).
    pub intended_rank: usize,
    /// The best candidates, best first: `[{"char", "score"}, …]`.
    pub candidates: Vec<ScoredChar>,
    /// For a text: the picture read as a row of characters, spaces included; absent for a letter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
    /// For a text: each glyph of the row as read, left to right.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub glyphs: Vec<ScoredGlyph>,
}

/// One glyph of a text as read in its long exposure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoredGlyph {
    /// The character read.
    pub char: String,
    /// Its score, 0…1.
    pub score: f64,
    /// Its light in the long exposure: `[x0, y0, x1, y1]`, pixels (y down).
    #[serde(rename = "box")]
    pub box_px: [u32; 4],
}

/// A candidate character and its score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoredChar {
    /// `A`…`Z`, `0`…`9`, a lower-case letter or `none`.
    pub char: String,
    /// 0…1.
    pub score: f64,
}

/// The run summary in a log's folder (`summary.json` beside `flight.csv` or `vicon.json`, as
/// `fls illuminate` and `fls fly` write it), when there is one of this format.
pub fn summary_beside(log: &Path) -> Option<serde_json::Value> {
    let path = log.parent().unwrap_or(Path::new(".")).join("summary.json");
    let value: serde_json::Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    (value.get("format").and_then(|f| f.as_str()) == Some(SUMMARY_FORMAT)).then_some(value)
}

/// The row count a summary states for its `flight.csv` (`log_rows`), when it states one.
pub fn stated_log_rows(summary: &serde_json::Value) -> Option<u64> {
    summary.get("log_rows").and_then(|n| n.as_u64())
}

/// For a motion-capture log: the trajectory window a summary gives (`trajectory_window_s`, on
/// the flight log's clock), shifted by `start_unix_s` when the frames are stamped in Unix time
/// (`unix_stamped`, as `fls sim serve` stamps them).
pub fn summary_window_s(summary: &serde_json::Value, unix_stamped: bool) -> Option<[f64; 2]> {
    let w = summary.get("trajectory_window_s")?.as_array()?;
    let (a, b) = (w.first()?.as_f64()?, w.get(1)?.as_f64()?);
    let offset = if unix_stamped { summary.get("start_unix_s")?.as_f64()? } else { 0.0 };
    Some([a + offset, b + offset])
}

/// For a flight log given to `fls metric`: the numbers its summary states for a
/// `flight.csv` (`Err((rows, stated))` when the summary states another row count than the log
/// has: the log is cut short or not the one it describes) and, for a motion-capture log, the
/// trajectory window (`Ok(None)` without one).
pub fn log_context(
    log: &FlownLog,
    summary: Option<&serde_json::Value>,
) -> Result<Option<Window>, (usize, u64)> {
    let Some(summary) = summary else { return Ok(None) };
    match log {
        FlownLog::Flight(rows) => match stated_log_rows(summary) {
            Some(want) if want as usize != rows.len() => Err((rows.len(), want)),
            _ => Ok(None),
        },
        FlownLog::Vicon(v) => {
            let unix = v.frames.first().is_some_and(|f| f.t_s > 1e8);
            Ok(summary_window_s(summary, unix).and_then(|[a, b]| Window::new(a, b).ok()))
        }
    }
}

/// A flight whose Δ_Traj exceeds this, mm, is `"verdict": "implausible"`: ten times the paper's
/// worst letter's flown error (56 mm) would be 0.56 m, larger than the letters themselves; fls
/// flies every letter under 15 mm in the simulator and the paper under 60 mm, so 100 mm is past
/// any flight that drew its letter.
pub const IMPLAUSIBLE_DELTA_TRAJ_MM: f64 = 100.0;

/// The verdict on a Δ_Traj (see [`RunSummary::verdict`]).
pub fn verdict_of(delta_traj_mm: Option<f64>) -> Option<String> {
    delta_traj_mm.map(|d| if d > IMPLAUSIBLE_DELTA_TRAJ_MM { "implausible" } else { "ok" }.to_string())
}

fn default_true() -> bool {
    true
}

/// Builds the summary of one flown letter. Δ_Traj is computed from the report's rows (true
/// positions) exactly as `fls metric` computes it; a form with no samples is `None`.
pub fn summarize(report: &MissionReport, trajectory: &Trajectory, context: &RunContext) -> RunSummary {
    let m = &trajectory.meta;
    let delta = delta_traj_mm(&report.rows, trajectory).ok();
    RunSummary {
        format: SUMMARY_FORMAT.into(),
        version: SUMMARY_VERSION,
        letter: context.letter.clone(),
        delta_traj_mm: delta,
        verdict: verdict_of(delta),
        delta_traj_lit_mm: delta_traj_lit_mm(&report.rows, trajectory).ok(),
        delta_traj_target: TargetShape::Points,
        illumination_s: report.illumination_s,
        lit_s: trajectory.lit_duration_s(),
        flight_s: report.flight_s,
        repeats: report.repeats,
        passes_completed: report.passes_completed,
        armed: report.armed,
        landed: report.landed,
        failsafe: report.failsafe.map(|f| f.as_str().to_string()),
        error: report.error.clone(),
        seed: context.seed,
        localization: context.localization,
        pipeline: context.pipeline,
        feed_forward: trajectory.has_accelerations(),
        levers: context.levers.clone(),
        lead_s: (report.lead != crate::tracking::AxisLead::ZERO).then_some(report.lead),
        planner: PlannerSettings {
            fps: trajectory.fps,
            profile: m.profile.clone(),
            speed_mps: m.speed_mps,
            accel_mps2: m.accel_mps2,
            width_m: m.width_m,
            height_m: m.height_m,
        },
        log_rows: report.rows.len(),
        led_fragments: report.led_fragments.clone(),
        legibility: None,
        text: None,
        simulator_fell_behind: None,
        trajectory_window_s: None,
        flown: None,
    }
}

#[cfg(test)]
mod beside_tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_summary_beside_a_log_gives_its_row_count_and_window_and_others_are_ignored() {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("vicon.json");
        assert!(summary_beside(&log).is_none());
        std::fs::write(dir.path().join("summary.json"), r#"{"format": "other"}"#).unwrap();
        assert!(summary_beside(&log).is_none());
        let text = format!(
            r#"{{"format": "{SUMMARY_FORMAT}", "log_rows": 3031, "trajectory_window_s": [10.0, 25.0], "start_unix_s": 1.7e9}}"#
        );
        std::fs::write(dir.path().join("summary.json"), text).unwrap();
        let s = summary_beside(&log).unwrap();
        assert_eq!(stated_log_rows(&s), Some(3031));
        assert_eq!(summary_window_s(&s, false), Some([10.0, 25.0]));
        assert_eq!(summary_window_s(&s, true), Some([1.7e9 + 10.0, 1.7e9 + 25.0]));
    }

    #[test]
    fn a_log_is_checked_against_its_summary() {
        let summary: serde_json::Value = serde_json::from_str(
            r#"{"log_rows": 3, "trajectory_window_s": [10.0, 25.0], "start_unix_s": 1.7e9}"#,
        )
        .unwrap();
        assert_eq!(log_context(&FlownLog::Flight(vec![]), Some(&summary)), Err((0, 3)));
        assert_eq!(log_context(&FlownLog::Flight(vec![]), None), Ok(None));
        let vicon = br#"{"frames": [{"t_s": 1700000001.0, "tvec": [0, 0, 1]}]}"#;
        let vicon = FlownLog::parse(vicon, "vicon.json").unwrap();
        let w = log_context(&vicon, Some(&summary)).unwrap().unwrap();
        assert_eq!((w.t0_s, w.t1_s), (1.7e9 + 10.0, 1.7e9 + 25.0));
    }
}
