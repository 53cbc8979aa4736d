//! What a flight over MAVLink (`fls fly`) leaves behind and how it ended: its log folder (given,
//! or a new `runs/fly-<UTC stamp>`; removed again when nothing flew), each vehicle's `flight.csv`
//! and typed `summary.json`, the fleet's `summary.json` beside them, and the ending (flown, a
//! failsafe that landed it, or a failure) that the CLI turns into its exit status.

use std::path::{Path, PathBuf};

use fls_core::files::{new_run_folder, write_atomic};
use fls_core::flight_log::{write_flight_csv, FlightRow, Phase};
use fls_core::Trajectory;
use fls_metric::{delta_traj_lit_mm, delta_traj_mm};
use serde::Serialize;

use crate::error::OffboardError;
use crate::fleet::FleetReport;
use crate::mavlink_vehicle::{AppliedTuning, TruthStats};
use crate::mission::{Failsafe, MissionConfig, MissionReport};
use crate::summary::{
    summarize, trajectory_window_s, write_summary, FlownRecord, Localization, RunContext, RunSummary,
};

/// Where a flight writes its log.
#[derive(Debug)]
pub struct LogFolder {
    /// The folder.
    pub dir: PathBuf,
    /// Made for this run (not given): removed again when the flight never started.
    made: bool,
}

impl LogFolder {
    /// `given` (created when missing), or a new `runs/fly-<UTC stamp>`.
    pub fn open(given: Option<&Path>) -> Result<Self, OffboardError> {
        match given {
            Some(dir) => {
                std::fs::create_dir_all(dir).map_err(|source| OffboardError::Write {
                    what: format!("creating --output {}", dir.display()),
                    source,
                })?;
                Ok(Self { dir: dir.to_path_buf(), made: false })
            }
            None => Ok(Self { dir: new_run_folder(Path::new("runs"), "fly-")?, made: true }),
        }
    }

    /// The connection failed before anything flew: remove the (empty) MAVLink logs, and the folder
    /// when this run made it.
    pub fn discard(&self) {
        for tlog in tlogs(&self.dir) {
            if std::fs::metadata(&tlog).is_ok_and(|m| m.len() == 0) {
                let _ = std::fs::remove_file(&tlog);
            }
        }
        if self.made {
            let _ = remove_empty_dirs(&self.dir);
        }
    }
}

/// The `mavlink.tlog` files in `dir` and its `fls-<i>` folders.
fn tlogs(dir: &Path) -> Vec<PathBuf> {
    let mut out = vec![dir.join("mavlink.tlog")];
    if let Ok(entries) = std::fs::read_dir(dir) {
        out.extend(entries.flatten().map(|e| e.path().join("mavlink.tlog")));
    }
    out.into_iter().filter(|p| p.is_file()).collect()
}

fn remove_empty_dirs(dir: &Path) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)?.flatten() {
        if entry.path().is_dir() {
            let _ = std::fs::remove_dir(entry.path());
        }
    }
    std::fs::remove_dir(dir)
}

/// What a flight's summary records besides the report: the levers flown, the flight-controller
/// parameters they set for it, and the Unix time of the log's t = 0.
#[derive(Debug, Clone)]
pub struct FlyRecord {
    /// The levers flown (`Levers::names`).
    pub levers: Vec<String>,
    /// The parameters set for the flight and put back after it.
    pub tuning: AppliedTuning,
    /// Unix time of the log's t = 0, s.
    pub start_unix_s: f64,
    /// Whether the rows' true positions came from the endpoint (SIM_STATE) and how often not.
    pub truth: TruthStats,
    /// The streams the link carried.
    pub link: crate::summary::LinkRecord,
    /// The flight controller's fence set for the flight ([`crate::fc_fence`]).
    pub fc_fence: Option<crate::fc_fence::FcFenceRecord>,
}

/// Writes one vehicle's `flight.csv` and `summary.json` into `dir` and returns the summary. The
/// positions are the endpoint's truth where it sent one (SITL, `fls sim serve`), else what the
/// flight controller reported; the Δ_Traj of the estimate is in the summary either way. The run
/// has no seed (a real flight).
pub fn write_flight_log(
    dir: &Path,
    report: &MissionReport,
    trajectory: &Trajectory,
    statustexts: &[String],
    record: &FlyRecord,
) -> Result<RunSummary, OffboardError> {
    let rows = &report.rows;
    let mut csv = Vec::new();
    write_flight_csv(rows, &mut csv)?;
    write_atomic(&dir.join("flight.csv"), &csv)?;
    let context = RunContext {
        letter: trajectory.meta.letter.clone().unwrap_or_default(),
        seed: 0,
        localization: Localization::Truth,
        pipeline: None,
        levers: record.levers.clone(),
    };
    let mut summary = summarize(report, trajectory, &context);
    summary.trajectory_window_s = trajectory_window_s(rows);
    let behind = statustexts.iter().filter(|t| t.contains(fls_core::vehicle::SIMULATOR_FELL_BEHIND)).count();
    summary.simulator_fell_behind = (behind > 0).then(|| u32::try_from(behind).unwrap_or(u32::MAX));
    let true_positions = record.truth.reads > 0;
    let (delta_traj_estimate_mm, delta_traj_estimate_lit_mm) = if true_positions {
        let estimates: Vec<FlightRow> = rows
            .iter()
            .map(|r| FlightRow { x_m: r.est_x_m, y_m: r.est_y_m, z_m: r.est_z_m, ..r.clone() })
            .collect();
        (delta_traj_mm(&estimates, trajectory).ok(), delta_traj_lit_mm(&estimates, trajectory).ok())
    } else {
        (summary.delta_traj_mm, summary.delta_traj_lit_mm)
    };
    summary.flown = Some(FlownRecord {
        positions: positions_text(&record.truth),
        true_positions,
        delta_traj_estimate_mm,
        delta_traj_estimate_lit_mm,
        statustext: statustexts.to_vec(),
        start_unix_s: record.start_unix_s,
        fc_params_set: record.tuning.changes.clone(),
        link: Some(record.link.clone()),
        fc_fence: record.fc_fence.clone(),
    });
    let path = dir.join("summary.json");
    write_summary(&path, &summary)
        .map_err(|source| OffboardError::Write { what: format!("writing {}", path.display()), source })?;
    Ok(summary)
}

/// Where the log's positions (`x_m`…`z_m`) come from, as the summary says it.
fn positions_text(truth: &TruthStats) -> String {
    if truth.reads == 0 {
        return "as the flight controller reports them (LOCAL_POSITION_NED)".into();
    }
    let mut text =
        "the endpoint's true position (SIM_STATE), anchored to the flight controller's estimate on the \
                    ground; est_*: the estimate (LOCAL_POSITION_NED)"
            .to_string();
    if truth.stale_reads > 0 {
        text += &format!(
            "; {} state reads found SIM_STATE stale (over 0.5 s old): their rows hold the estimate",
            truth.stale_reads
        );
    }
    text
}

/// A vehicle of a fleet flight, as its summary names it.
#[derive(Debug, Clone)]
pub struct FleetMember {
    /// Its `--connect` address.
    pub connect: String,
    /// Its trajectory file.
    pub trajectory: String,
}

/// A vehicle of the fleet in the fleet summary.
#[derive(Serialize)]
struct DroneJson<'a> {
    fls: usize,
    connect: &'a str,
    trajectory: &'a str,
    landed: bool,
    failsafe: Option<Failsafe>,
    passes_completed: u32,
    /// The log time its first measured pass started, s (the same for all when in step).
    first_pass_t_s: Option<f64>,
}

/// `<log>/summary.json` of a fleet flight.
#[derive(Serialize)]
struct FleetFlightJson<'a> {
    format: &'static str,
    version: u32,
    fls: usize,
    /// Every vehicle on the ground and disarmed at the end.
    landed: bool,
    /// The vehicle whose failsafe landed the fleet (1-based), when, and why.
    first_failsafe: Option<FirstFailsafe>,
    /// The closest two vehicles came by their position estimates, m, when (log time, s), which.
    min_separation_m: f64,
    min_separation_t_s: f64,
    min_separation_fls: [usize; 2],
    /// The Unix time of every log's t = 0.
    start_unix_s: f64,
    /// Each vehicle's log is in `fls-<i>/` (flight.csv, summary.json, mavlink.tlog).
    drones: Vec<DroneJson<'a>>,
}

#[derive(Serialize)]
struct FirstFailsafe {
    fls: usize,
    t_s: f64,
    reason: Failsafe,
}

/// The first row of the trajectory phase.
fn first_pass_t(rows: &[FlightRow]) -> Option<f64> {
    rows.iter().find(|r| r.phase == Phase::Trajectory).map(|r| r.t_s)
}

/// Writes the fleet's `summary.json` (format `fls-fly-fleet`, version 1) into `dir`.
pub fn write_fleet_summary(
    dir: &Path,
    report: &FleetReport,
    members: &[FleetMember],
    start_unix_s: f64,
) -> Result<(), OffboardError> {
    let (d, t, (a, b)) = report.closest_approach();
    let summary = FleetFlightJson {
        format: "fls-fly-fleet",
        version: 1,
        fls: members.len(),
        landed: report.reports.iter().all(|r| r.landed),
        first_failsafe: report.first_failsafe.map(|(i, t_s, reason)| FirstFailsafe {
            fls: i + 1,
            t_s,
            reason,
        }),
        min_separation_m: d,
        min_separation_t_s: t,
        min_separation_fls: [a + 1, b + 1],
        start_unix_s,
        drones: report
            .reports
            .iter()
            .zip(members)
            .enumerate()
            .map(|(i, (r, m))| DroneJson {
                fls: i + 1,
                connect: &m.connect,
                trajectory: &m.trajectory,
                landed: r.landed,
                failsafe: r.failsafe,
                passes_completed: r.passes_completed,
                first_pass_t_s: first_pass_t(&r.rows),
            })
            .collect(),
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| OffboardError::Write {
        what: "encoding the fleet summary".into(),
        source: std::io::Error::other(e),
    })?;
    Ok(write_atomic(&dir.join("summary.json"), json.as_bytes())?)
}

/// How a flight ended, with what to tell the operator.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Ending {
    /// Every pass flown and landed.
    Flown(String),
    /// A failsafe ended it early and landed the vehicle(s): the log is complete, the flight is not
    /// a result (the CLI exits 3).
    Failsafe(String),
    /// Anything else: interrupted, a lost link, not confirmed landed (exit 1).
    Failed(String),
}

fn landed_text(report: &MissionReport) -> &'static str {
    if !report.armed {
        "never armed: it stayed on the ground"
    } else if report.landed {
        "landed and disarmed"
    } else {
        "NOT confirmed landed"
    }
}

/// A failsafe that landed the vehicle (or kept it from arming) is [`Ending::Failsafe`]; one that
/// did not land it a failure.
fn by_failsafe(message: String, report: &MissionReport) -> Ending {
    if report.landed || !report.armed {
        Ending::Failsafe(message)
    } else {
        Ending::Failed(message)
    }
}

impl Ending {
    /// A position-source failsafe's message with the source named as the operator gave it
    /// (`--position-source` of `fls fly`); other endings unchanged.
    pub fn naming_source(self, source: &str) -> Ending {
        let name = |m: String| {
            if m.starts_with("position-source failsafe") {
                format!("{m} (the position source: --position-source {source})")
            } else {
                m
            }
        };
        match self {
            Ending::Failsafe(m) => Ending::Failsafe(name(m)),
            Ending::Failed(m) => Ending::Failed(name(m)),
            flown => flown,
        }
    }

    /// A flight that flew but is implausible (`"verdict": "implausible"` in a summary: Δ_Traj over
    /// [`crate::summary::IMPLAUSIBLE_DELTA_TRAJ_MM`]) is a failure, not a success.
    pub fn judged(self, summaries: &[RunSummary]) -> Ending {
        let Ending::Flown(message) = self else { return self };
        let off: Vec<String> = summaries
            .iter()
            .enumerate()
            .filter(|(_, s)| s.verdict.as_deref() == Some("implausible"))
            .map(|(i, s)| {
                let who = if summaries.len() > 1 { format!("FLS {}: ", i + 1) } else { String::new() };
                format!("{who}Δ_Traj {:.0} mm", s.delta_traj_mm.unwrap_or(f64::NAN))
            })
            .collect();
        if off.is_empty() {
            return Ending::Flown(message);
        }
        Ending::Failed(format!(
            "implausible flight: {} (over {:.0} mm: the flight did not draw its trajectory; is the position source this vehicle's?); {message}",
            off.join(", "),
            crate::summary::IMPLAUSIBLE_DELTA_TRAJ_MM
        ))
    }

    /// How one vehicle's mission ended.
    pub fn of_mission(report: &MissionReport, mission: &MissionConfig) -> Ending {
        let last_v = report.rows.iter().rev().find(|r| r.battery_v.is_finite()).map(|r| r.battery_v);
        let landed = landed_text(report);
        // A lost flight controller outranks whatever the runner noticed first (a silent autopilot
        // also stops the localizer's record in the simulator): say so first.
        if let Some(e) = report.error.as_deref().filter(|e| e.contains("HEARTBEAT")) {
            let why = report.failsafe.map_or(String::new(), |f| format!(" (mission failsafe: {f})"));
            return Ending::Failed(format!(
                "link failure: {e}{why}; stopped streaming, the flight controller's own failsafe takes over"
            ));
        }
        match report.failsafe {
            None if report.landed => Ending::Flown(format!(
                "flew {} pass(es) and landed; {} setpoints sent",
                report.passes_completed, report.setpoints_sent
            )),
            Some(Failsafe::Battery) => by_failsafe(
                format!(
                    "battery failsafe: battery below {} V per cell ({:.2} V); {landed}",
                    mission.min_cell_voltage_v,
                    last_v.unwrap_or(f64::NAN),
                ),
                report,
            ),
            Some(Failsafe::Localization) => by_failsafe(
                format!(
                    "localization failsafe: no valid position estimate for {} s; {landed}",
                    mission.localization_timeout_s,
                ),
                report,
            ),
            Some(Failsafe::PositionSource) => by_failsafe(
                format!(
                    "position-source failsafe: {}; stopped forwarding it and landed on the flight controller's own estimate; {landed}",
                    report.error.as_deref().unwrap_or("the position source does not follow this vehicle"),
                ),
                report,
            ),
            Some(Failsafe::Fence) => by_failsafe(
                format!(
                    "fence failsafe: {}; {landed}",
                    report.error.as_deref().unwrap_or("the position estimate left the flight's box")
                ),
                report,
            ),
            Some(Failsafe::FlightController) => by_failsafe(
                format!(
                    "flight-controller failsafe: {}; {landed}",
                    report.error.as_deref().unwrap_or("the flight controller left GUIDED on its own")
                ),
                report,
            ),
            Some(Failsafe::Interrupt) => {
                Ending::Failed(format!("interrupted by the operator (SIGINT/SIGTERM); {landed}"))
            }
            Some(Failsafe::Link) => Ending::Failed(format!(
                "link failure: {}; stopped streaming, the flight controller's own failsafe takes over",
                report.error.as_deref().unwrap_or("unknown")
            )),
            Some(other) => Ending::Failed(format!(
                "mission ended early ({other}){}; {landed}",
                report.error.as_deref().map(|e| format!(": {e}")).unwrap_or_default(),
            )),
            None => Ending::Failed("the vehicle did not end landed and disarmed".into()),
        }
    }

    /// How a fleet's flight ended: flown when every vehicle flew every pass and landed; a failsafe
    /// when one landed them all (not a lost link); else a failure.
    pub fn of_fleet(report: &FleetReport) -> Ending {
        let all_landed = report.reports.iter().all(|r| r.landed);
        let not_landed: Vec<String> = report
            .reports
            .iter()
            .enumerate()
            .filter(|(_, r)| !r.landed)
            .map(|(i, _)| (i + 1).to_string())
            .collect();
        let landing = || {
            if all_landed {
                "all landed and disarmed".to_string()
            } else {
                format!("FLS {} NOT confirmed landed", not_landed.join(", "))
            }
        };
        match report.first_failsafe {
            None if all_landed => {
                let passes: Vec<String> =
                    report.reports.iter().map(|r| r.passes_completed.to_string()).collect();
                Ending::Flown(format!(
                    "{} FLSs flew {} pass(es) together and landed",
                    report.reports.len(),
                    passes.join("/")
                ))
            }
            Some((_, _, Failsafe::Interrupt)) => Ending::Failed(format!(
                "interrupted by the operator (SIGINT/SIGTERM); every FLS was told to land; {}",
                landing()
            )),
            Some((i, t, reason)) => {
                let what = report.reports[i].error.as_deref().map(|e| format!(": {e}")).unwrap_or_default();
                let message = format!(
                    "FLS {}'s {reason} failsafe at {t:.2} s{what}; every FLS was told to land; {}",
                    i + 1,
                    landing()
                );
                if all_landed && reason != Failsafe::Link {
                    Ending::Failsafe(message)
                } else {
                    Ending::Failed(message)
                }
            }
            None => Ending::Failed(format!("FLS {} did not end landed and disarmed", not_landed.join(", "))),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn report(landed: bool, failsafe: Option<Failsafe>, error: Option<&str>) -> MissionReport {
        MissionReport {
            rows: Vec::new(),
            armed: true,
            landed,
            failsafe,
            error: error.map(String::from),
            repeats: 3,
            passes_completed: if failsafe.is_none() { 3 } else { 1 },
            flight_s: 60.0,
            illumination_s: 14.9,
            led_on_s: 40.0,
            arm_attempts: 1,
            setpoints_sent: 1500,
            max_setpoint_step_m: 0.03,
            led_fragments: Vec::new(),
            led_commands: Vec::new(),
            lead: crate::tracking::AxisLead::ZERO,
        }
    }

    #[test]
    fn a_vehicle_that_never_armed_has_not_landed_and_says_it_stayed_on_the_ground() {
        let mission = MissionConfig::default();
        let r = MissionReport { armed: false, ..report(false, Some(Failsafe::Localization), None) };
        match Ending::of_mission(&r, &mission) {
            Ending::Failsafe(m) => assert!(m.contains("never armed: it stayed on the ground"), "{m}"),
            other => panic!("{other:?}"),
        }
        let r = MissionReport { armed: false, ..report(false, Some(Failsafe::ArmFailed), None) };
        assert!(matches!(Ending::of_mission(&r, &mission), Ending::Failed(m) if m.contains("never armed")));
    }

    #[test]
    fn a_failsafe_that_landed_is_a_failsafe_ending_and_one_that_did_not_is_a_failure() {
        let mission = MissionConfig::default();
        assert!(
            matches!(Ending::of_mission(&report(true, None, None), &mission), Ending::Flown(m) if m.contains("flew 3 pass(es)"))
        );
        let battery = Ending::of_mission(&report(true, Some(Failsafe::Battery), None), &mission);
        assert!(
            matches!(&battery, Ending::Failsafe(m) if m.starts_with("battery failsafe") && m.ends_with("landed and disarmed")),
            "{battery:?}"
        );
        let up = Ending::of_mission(&report(false, Some(Failsafe::Localization), None), &mission);
        assert!(matches!(&up, Ending::Failed(m) if m.contains("NOT confirmed landed")), "{up:?}");
        // A silent flight controller outranks the failsafe the runner noticed first.
        let lost = Ending::of_mission(
            &report(true, Some(Failsafe::Localization), Some("no HEARTBEAT for 3 s")),
            &mission,
        );
        assert!(
            matches!(&lost, Ending::Failed(m) if m.starts_with("link failure: no HEARTBEAT")),
            "{lost:?}"
        );
        assert!(matches!(Ending::of_mission(&report(false, None, None), &mission), Ending::Failed(_)));
    }

    #[test]
    fn a_fleet_is_flown_only_when_all_landed_and_a_lost_link_is_never_a_clean_failsafe() {
        let all = FleetReport {
            reports: vec![report(true, None, None), report(true, None, None)],
            first_failsafe: None,
        };
        assert_eq!(
            Ending::of_fleet(&all),
            Ending::Flown("2 FLSs flew 3/3 pass(es) together and landed".into())
        );
        let battery = FleetReport {
            reports: vec![report(true, Some(Failsafe::Battery), None), report(true, None, None)],
            first_failsafe: Some((0, 20.0, Failsafe::Battery)),
        };
        assert!(
            matches!(Ending::of_fleet(&battery), Ending::Failsafe(m) if m.starts_with("FLS 1's battery failsafe at 20.00 s"))
        );
        let link = FleetReport { first_failsafe: Some((1, 5.0, Failsafe::Link)), ..battery.clone() };
        assert!(matches!(Ending::of_fleet(&link), Ending::Failed(_)));
        let stuck = FleetReport {
            reports: vec![report(true, None, None), report(false, None, None)],
            first_failsafe: None,
        };
        assert_eq!(Ending::of_fleet(&stuck), Ending::Failed("FLS 2 did not end landed and disarmed".into()));
    }

    #[test]
    fn a_log_folder_made_for_a_flight_that_never_started_is_removed() {
        let root = tempfile::tempdir().unwrap();
        let given = root.path().join("given");
        let log = LogFolder::open(Some(&given)).unwrap();
        std::fs::write(log.dir.join("mavlink.tlog"), b"").unwrap();
        log.discard();
        // A folder the operator named stays (only its empty tlog goes).
        assert!(given.is_dir() && !given.join("mavlink.tlog").exists());
    }
}
