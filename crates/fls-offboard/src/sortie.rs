//! A flight over MAVLink from the connection to the written logs, as `fls fly` flies it: connect
//! each vehicle (its MAVLink log `mavlink.tlog` beside its flight log), wait for its flight
//! controller (heartbeat, origin, EKF), set the flight-controller parameters of the tracking
//! levers, fly (one vehicle with the [`MissionRunner`], several on one clock with
//! [`fly_together`]), put the parameters back, close the links and write every log
//! ([`crate::flight_record`]). The library never prints: what happens comes to the caller as
//! [`Progress`], in order.
//!
//! One vehicle logs in the log folder itself; several log in `fls-<i>/` inside it, with the
//! fleet's summary beside them. When a connection fails nothing flew, and the folder is left as
//! it was found ([`LogFolder::discard`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use fls_core::flight_log::{FlightRow, Phase};
use fls_core::Trajectory;

use crate::budget::LinkPlan;
use crate::camera_source::{CameraStats, CameraStatsHandle};
use crate::fc_fence::{breach_text, FcFence, FcFenceRecord};
use crate::flight_record::{
    write_fleet_summary, write_flight_log, Ending, FleetMember, FlyRecord, LogFolder,
};
use crate::led::Led;
use crate::link::{Address, LinkError, Tlog};
use crate::mavlink_vehicle::{AppliedTuning, LinkConfig, MavlinkError, MavlinkVehicle, PositionSource};
use crate::summary::RunSummary;
use crate::tracking::Levers;
use crate::{fly_together, MissionConfig, MissionReport, MissionRunner, OffboardError};

/// One vehicle to fly: where it is, what it flies, where its positions come from, its light.
pub struct Craft {
    /// Its address as the operator gave it (`--connect`), for the fleet summary.
    pub connect: String,
    /// That address, parsed.
    pub address: Address,
    /// The trajectory's file, for messages and the fleet summary.
    pub trajectory_name: String,
    /// The trajectory, checked.
    pub trajectory: Trajectory,
    /// Where its position estimates come from; `None`: the flight controller has its own source.
    pub source: Option<Box<dyn PositionSource>>,
    /// The counters of the live camera, when `source` is one.
    pub camera: Option<CameraStatsHandle>,
    /// Its light.
    pub led: Box<dyn Led>,
    /// The streams its link carries (the link budget's choice, [`LinkPlan::choose`]).
    pub link: LinkPlan,
}

/// What the flight is doing, for the caller to show. `fls` is the vehicle's number from 1 when
/// several fly together, `None` for a single vehicle.
#[derive(Debug)]
pub enum Progress<'a> {
    /// The link is up; next the flight controller's heartbeat, origin and EKF are awaited.
    Connected {
        /// Which vehicle.
        fls: Option<usize>,
        /// Its address.
        address: &'a Address,
    },
    /// The levers' flight-controller parameters are set for this flight.
    Tuned {
        /// Which vehicle.
        fls: Option<usize>,
        /// What was set, with the old values.
        applied: &'a AppliedTuning,
    },
    /// The flight controller's geofence is set for this flight.
    Fenced {
        /// Which vehicle.
        fls: Option<usize>,
        /// The fence.
        fence: &'a FcFence,
        /// What was set, with the old values.
        applied: &'a AppliedTuning,
    },
    /// Every flight controller is ready; the mission starts.
    Flying {
        /// How many vehicles fly.
        vehicles: usize,
        /// Passes over the trajectory.
        passes: u32,
        /// The trajectory file, when one vehicle flies.
        trajectory: Option<&'a str>,
    },
    /// A vehicle entered a new phase of the procedure (one report per change).
    Phase {
        /// Which vehicle.
        fls: Option<usize>,
        /// Its first log row in that phase.
        row: &'a FlightRow,
    },
    /// The levers' parameters are back to their old values.
    Restored {
        /// Which vehicle.
        fls: Option<usize>,
    },
    /// The levers' parameters could not be put back: the operator must set them by hand
    /// (ArduPilot keeps a PARAM_SET across reboots).
    NotRestored {
        /// Which vehicle.
        fls: Option<usize>,
        /// Why.
        error: &'a MavlinkError,
        /// `NAME VALUE` pairs to set.
        by_hand: Vec<String>,
    },
    /// The live camera's counters at the end of the flight.
    Camera {
        /// The counters.
        stats: CameraStats,
    },
    /// A vehicle's flight log and summary are written.
    Logged {
        /// Which vehicle.
        fls: Option<usize>,
        /// Its summary (with the Δ_Traj of the flight controller's estimate).
        summary: &'a RunSummary,
        /// Its folder.
        dir: &'a Path,
    },
}

/// The report as one line for the operator, to follow the command's own name and `": "` (`fls fly:
/// FLS 2: connected to …`): a vehicle of several is named `FLS i`.
impl std::fmt::Display for Progress<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let who = |fls: &Option<usize>| fls.map_or(String::new(), |i| format!("FLS {i}: "));
        let mm = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.1} mm"));
        match self {
            Progress::Connected { fls: None, address } => write!(
                f,
                "connected to {address}; waiting for the flight controller (heartbeat, origin, EKF)"
            ),
            Progress::Connected { fls: Some(i), address } => {
                write!(f, "FLS {i}: connected to {address}; waiting for heartbeat, origin, EKF")
            }
            Progress::Tuned { fls, applied } => {
                write!(f, "{}set for this flight: {}", who(fls), applied.describe())
            }
            Progress::Fenced { fls, fence, applied } => {
                write!(f, "{}{} ({})", who(fls), fence.describe(), applied.describe())
            }
            Progress::Flying { passes, trajectory: Some(path), .. } => {
                write!(f, "EKF healthy; flying {passes} pass(es) of {path}")
            }
            Progress::Flying { vehicles, passes, trajectory: None } => {
                write!(f, "{vehicles} flight controllers ready; flying {passes} pass(es) together")
            }
            Progress::Phase { fls, row } => write!(
                f,
                "{}{:7.2} s  {:<10} {}  {:.2} V",
                fls.map_or(String::new(), |i| format!("FLS {i} ")),
                row.t_s,
                row.phase.as_str(),
                row.mode,
                row.battery_v
            ),
            Progress::Restored { fls } => write!(f, "{}flight-controller parameters put back", who(fls)),
            Progress::NotRestored { fls, error, by_hand } => write!(
                f,
                "{}warning: could not put the parameters back ({error}); set them by hand: {}",
                who(fls),
                by_hand.join(", ")
            ),
            Progress::Camera { stats } => write!(
                f,
                "camera: {} frames, {} localized ({} with the flight controller's attitude){}",
                stats.frames,
                stats.localized,
                stats.with_prior,
                stats.error.as_ref().map(|e| format!("; stopped: {e}")).unwrap_or_default()
            ),
            Progress::Logged { fls, summary, dir } => {
                let (estimate, estimate_lit, truth) = match &summary.flown {
                    Some(flown) => {
                        (flown.delta_traj_estimate_mm, flown.delta_traj_estimate_lit_mm, flown.true_positions)
                    }
                    None => (summary.delta_traj_mm, summary.delta_traj_lit_mm, false),
                };
                // The true path's where the endpoint sent it (SIM_STATE: SITL, fls sim serve).
                let true_path = if truth {
                    format!(
                        ", of the true path {} (lit: {})",
                        mm(summary.delta_traj_mm),
                        mm(summary.delta_traj_lit_mm)
                    )
                } else {
                    String::new()
                };
                write!(
                    f,
                    "{}Δ_Traj of the flight controller's position estimate {} (lit: {}){true_path}; log in {}",
                    who(fls),
                    mm(estimate),
                    mm(estimate_lit),
                    dir.display()
                )
            }
        }
    }
}

/// Why a flight over MAVLink did not get to its end. (A failsafe is not an error: the vehicle
/// lands, the logs are written and the [`Ending`] says so.)
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SortieError {
    /// A step with one vehicle failed: connecting, preparing its flight controller, setting or
    /// closing.
    #[error("{}{step}", fls.map_or(String::new(), |i| format!("FLS {i}: ")))]
    Vehicle {
        /// Which vehicle (`None`: the only one).
        fls: Option<usize>,
        /// The step, e.g. `connecting to tcp:127.0.0.1:5760`.
        step: String,
        /// What went wrong.
        #[source]
        source: MavlinkError,
    },
    /// The MAVLink log could not be created.
    #[error(transparent)]
    Tlog(#[from] LinkError),
    /// The mission runner refused or failed.
    #[error("flying")]
    Flying(#[source] OffboardError),
    /// A log or summary could not be written.
    #[error(transparent)]
    Record(#[from] OffboardError),
}

/// How the flight is flown: the mission, the levers and where the logs go.
pub struct Sortie<'a> {
    /// The mission of every vehicle (several vehicles also fly the last pass's return, so they
    /// stay in step).
    pub mission: &'a MissionConfig,
    /// The tracking levers (their flight-controller parameters are set for the flight).
    pub levers: &'a Levers,
    /// Where the logs go.
    pub log: LogFolder,
    /// Raised (e.g. by SIGINT) to stop waiting or to end the flight early (the vehicles land).
    pub interrupt: &'a Arc<AtomicBool>,
    /// Told what happens.
    pub progress: &'a (dyn Fn(Progress) + Sync),
}

impl Sortie<'_> {
    /// Flies `crafts` (one, or several together) and writes their logs.
    ///
    /// # Errors
    /// [`SortieError`]: a connection, a flight controller that never got ready, parameters that
    /// could not be set, the mission runner's refusal, a log that could not be written.
    pub fn fly(self, crafts: Vec<Craft>) -> Result<Ending, SortieError> {
        match <[Craft; 1]>::try_from(crafts) {
            Ok([craft]) => self.fly_one(craft),
            Err(crafts) => self.fly_several(crafts),
        }
    }

    fn fly_one(self, craft: Craft) -> Result<Ending, SortieError> {
        let Craft { address, trajectory_name, trajectory, source, camera, led, link, .. } = craft;
        let tlog = Some(Tlog::create(&self.log.dir.join("mavlink.tlog"))?);
        let config = LinkConfig::default().with_plan(&link);
        let mut vehicle = match MavlinkVehicle::connect(&address, config, source, led, tlog) {
            Ok(v) => v,
            Err(source) => {
                self.log.discard();
                return Err(step(None, format!("connecting to {address}"), source));
            }
        };
        (self.progress)(Progress::Connected { fls: None, address: &address });
        vehicle
            .prepare_interruptible(self.interrupt)
            .map_err(|e| step(None, "preparing the flight controller", e))?;
        let fence = self.fence(&mut vehicle, &trajectory, None)?;
        let tuning = self.tune(&vehicle, None).inspect_err(|_| self.restore_fence(&vehicle, &fence, None))?;
        (self.progress)(Progress::Flying {
            vehicles: 1,
            passes: self.mission.repeat,
            trajectory: Some(&trajectory_name),
        });
        // The Unix time of the log's t = 0 (the runner starts its clock at its first state read,
        // now), so the log can be matched with a motion-capture log such as `fls sim serve
        // --out`'s vicon.json.
        let start_unix_s = fls_core::clock::unix_s();
        let phases = PhaseChanges::new(1);
        let report = MissionRunner::new(self.mission.clone())
            .with_interrupt(self.interrupt.clone())
            .with_observer(|row: &FlightRow| phases.report(self.progress, None, row))
            .fly(&mut vehicle, &trajectory);
        self.restore(&vehicle, &tuning, None);
        self.restore_fence(&vehicle, &fence, None);
        let mut report = report.map_err(SortieError::Flying)?;
        let (texts, truth) = (vehicle.statustexts(), vehicle.truth_stats());
        let fc_fence = fence_record(fence, &texts, &mut report);
        let closed = vehicle.close();
        if let Some(stats) = camera.map(|h| h.stats()) {
            (self.progress)(Progress::Camera { stats });
        }
        let levers = self.levers.names();
        let record = FlyRecord { levers, tuning, start_unix_s, truth, link: link.record(), fc_fence };
        let summary = self.log_flight(None, &self.log.dir, &report, &trajectory, &texts, &record)?;
        closed.map_err(|e| step(None, "closing the link", e))?;
        Ok(Ending::of_mission(&report, self.mission).judged(std::slice::from_ref(&summary)))
    }

    fn fly_several(self, crafts: Vec<Craft>) -> Result<Ending, SortieError> {
        let k = crafts.len();
        let mission = MissionConfig { last_pass_return: true, ..self.mission.clone() };
        let epoch = Instant::now();
        let dirs: Vec<PathBuf> = (1..=k).map(|i| self.log.dir.join(format!("fls-{i}"))).collect();
        let mut vehicles = Vec::with_capacity(k);
        let mut addresses = Vec::with_capacity(k);
        let mut trajectories = Vec::with_capacity(k);
        let mut members = Vec::with_capacity(k);
        let mut links = Vec::with_capacity(k);
        for (i, (craft, dir)) in crafts.into_iter().zip(&dirs).enumerate() {
            std::fs::create_dir_all(dir).map_err(|source| OffboardError::Write {
                what: format!("creating {}", dir.display()),
                source,
            })?;
            let tlog = Some(Tlog::create(&dir.join("mavlink.tlog"))?);
            let config = LinkConfig { epoch: Some(epoch), ..LinkConfig::default().with_plan(&craft.link) };
            match MavlinkVehicle::connect(&craft.address, config, craft.source, craft.led, tlog) {
                Ok(v) => vehicles.push(v),
                Err(source) => {
                    drop(vehicles);
                    self.log.discard();
                    return Err(step(Some(i + 1), format!("connecting to {}", craft.address), source));
                }
            }
            addresses.push(craft.address);
            links.push(craft.link.record());
            trajectories.push(craft.trajectory);
            members.push(FleetMember { connect: craft.connect, trajectory: craft.trajectory_name });
        }
        for (i, (v, address)) in vehicles.iter_mut().zip(&addresses).enumerate() {
            (self.progress)(Progress::Connected { fls: Some(i + 1), address });
            v.prepare_interruptible(self.interrupt)
                .map_err(|e| step(Some(i + 1), "preparing the flight controller", e))?;
        }
        let mut tunings = Vec::with_capacity(k);
        let mut fences = Vec::with_capacity(k);
        for i in 0..k {
            let set = self.fence(&mut vehicles[i], &trajectories[i], Some(i + 1)).and_then(|f| {
                fences.push(f);
                self.tune(&vehicles[i], Some(i + 1))
            });
            match set {
                Ok(t) => tunings.push(t),
                Err(e) => {
                    for (j, t) in tunings.iter().enumerate() {
                        self.restore(&vehicles[j], t, Some(j + 1));
                    }
                    for (j, f) in fences.iter().enumerate() {
                        self.restore_fence(&vehicles[j], f, Some(j + 1));
                    }
                    return Err(e);
                }
            }
        }
        (self.progress)(Progress::Flying { vehicles: k, passes: mission.repeat, trajectory: None });
        let log_zero_s = epoch.elapsed().as_secs_f64();
        let start_unix_s = fls_core::clock::unix_s();
        let phases = PhaseChanges::new(k);
        let observer = |i: usize, row: &FlightRow| phases.report(self.progress, Some(i + 1), row);
        let report =
            fly_together(&mut vehicles, &trajectories, &mission, log_zero_s, self.interrupt, &observer);
        for (i, ((v, t), f)) in vehicles.iter().zip(&tunings).zip(&fences).enumerate() {
            self.restore(v, t, Some(i + 1));
            self.restore_fence(v, f, Some(i + 1));
        }
        let mut report = report.map_err(SortieError::Flying)?;
        let closing: Vec<_> =
            vehicles.into_iter().map(|v| (v.statustexts(), v.truth_stats(), v.close())).collect();
        let names = self.levers.names();
        let mut summaries = Vec::with_capacity(k);
        let reports = report.reports.iter_mut().zip(&trajectories).zip(tunings).zip(fences);
        for (i, (((r, t), tuning), fence)) in reports.enumerate() {
            let (texts, truth, _) = &closing[i];
            let fc_fence = fence_record(fence, texts, r);
            let record = FlyRecord {
                levers: names.clone(),
                tuning,
                start_unix_s,
                truth: *truth,
                link: links[i].clone(),
                fc_fence,
            };
            summaries.push(self.log_flight(Some(i + 1), &dirs[i], r, t, texts, &record)?);
        }
        write_fleet_summary(&self.log.dir, &report, &members, start_unix_s)?;
        for (i, (_, _, closed)) in closing.into_iter().enumerate() {
            closed.map_err(|e| step(Some(i + 1), "closing the link", e))?;
        }
        Ok(Ending::of_fleet(&report).judged(&summaries))
    }

    /// Writes one vehicle's flight log and summary into `dir`, and says so.
    fn log_flight(
        &self,
        fls: Option<usize>,
        dir: &Path,
        report: &MissionReport,
        trajectory: &Trajectory,
        statustexts: &[String],
        record: &FlyRecord,
    ) -> Result<RunSummary, SortieError> {
        let summary = write_flight_log(dir, report, trajectory, statustexts, record)?;
        (self.progress)(Progress::Logged { fls, summary: &summary, dir });
        Ok(summary)
    }

    /// Sets the flight-controller parameters of the levers (`gains`) before arming.
    fn tune(&self, vehicle: &MavlinkVehicle, fls: Option<usize>) -> Result<AppliedTuning, SortieError> {
        let tuning = self.levers.fc_params();
        if tuning.is_empty() {
            return Ok(AppliedTuning::default());
        }
        let applied = AppliedTuning::apply(vehicle, tuning).map_err(|e| {
            let what = format!(
                "setting the flight controller's parameters of `--levers {}`",
                self.levers.names().join(",")
            );
            step(fls, what, e)
        })?;
        (self.progress)(Progress::Tuned { fls, applied: &applied });
        Ok(applied)
    }

    /// Sets the flight controller's geofence from the flight's box ([`FcFence::for_flight`], at
    /// the vehicle's position now, on the ground) before arming, unless the mission says not to.
    fn fence(
        &self,
        vehicle: &mut MavlinkVehicle,
        trajectory: &Trajectory,
        fls: Option<usize>,
    ) -> Result<Option<(FcFence, AppliedTuning)>, SortieError> {
        if !self.mission.fc_fence {
            return Ok(None);
        }
        let what = "setting the flight controller's geofence (FENCE_*)";
        let here = fls_core::vehicle::Vehicle::state(vehicle).map_err(|e| step(fls, what, e))?;
        let fence = FcFence::for_flight(trajectory, &here.position_ned_m, self.mission);
        let applied = AppliedTuning::apply(vehicle, &fence.params()).map_err(|e| step(fls, what, e))?;
        (self.progress)(Progress::Fenced { fls, fence: &fence, applied: &applied });
        Ok(Some((fence, applied)))
    }

    /// Puts the vehicle's `FENCE_*` values back after [`Sortie::fence`].
    fn restore_fence(
        &self,
        vehicle: &MavlinkVehicle,
        fence: &Option<(FcFence, AppliedTuning)>,
        fls: Option<usize>,
    ) {
        if let Some((_, applied)) = fence {
            self.restore(vehicle, applied, fls);
        }
    }

    /// Puts the parameters of [`Sortie::tune`] back, or says which to set by hand.
    fn restore(&self, vehicle: &MavlinkVehicle, tuning: &AppliedTuning, fls: Option<usize>) {
        if tuning.changes.is_empty() {
            return;
        }
        // A flight controller that has gone silent (the flight ended for that) would take every
        // parameter's timeout and retries to refuse: say what to set by hand at once instead (no
        // frame at all for 0.3 s, while telemetry streams at 10 Hz or more).
        let heard = vehicle.frames_received();
        std::thread::sleep(std::time::Duration::from_millis(300));
        let silent = vehicle.frames_received() == heard;
        let restored = if silent {
            Err(crate::mavlink_vehicle::MavlinkError::HeartbeatLost { seconds: 0.3 })
        } else {
            tuning.restore(vehicle)
        };
        match restored {
            Ok(()) => (self.progress)(Progress::Restored { fls }),
            Err(error) => {
                let by_hand = tuning.changes.iter().map(|c| format!("{} {}", c.name, c.old)).collect();
                (self.progress)(Progress::NotRestored { fls, error: &error, by_hand });
            }
        }
    }
}

/// The summary's record of the fence set; a flight the flight controller took over is told which
/// breach did it, in the flight controller's words.
fn fence_record(
    fence: Option<(FcFence, AppliedTuning)>,
    texts: &[String],
    report: &mut MissionReport,
) -> Option<FcFenceRecord> {
    let (fence, applied) = fence?;
    let breach = breach_text(texts);
    if let (Some(crate::Failsafe::FlightController), Some(b)) = (report.failsafe, &breach) {
        let said = report.error.take().unwrap_or_default();
        report.error = Some(format!("{said}: its geofence (STATUSTEXT \"{b}\")"));
    }
    Some(FcFenceRecord { fence, set: applied.changes, breach })
}

fn step(fls: Option<usize>, step: impl Into<String>, source: MavlinkError) -> SortieError {
    SortieError::Vehicle { fls, step: step.into(), source }
}

/// Each vehicle's last reported phase, so that [`Progress::Phase`] comes once per change.
struct PhaseChanges(Mutex<Vec<Option<Phase>>>);

impl PhaseChanges {
    fn new(vehicles: usize) -> Self {
        Self(Mutex::new(vec![None; vehicles]))
    }

    fn report(&self, progress: &(dyn Fn(Progress) + Sync), fls: Option<usize>, row: &FlightRow) {
        let mut last = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        let i = fls.map_or(0, |i| i - 1);
        if last[i] != Some(row.phase) {
            last[i] = Some(row.phase);
            progress(Progress::Phase { fls, row });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::led::LogLed;
    use fls_core::{Fragment, SegmentState};
    use nalgebra::{Point3, Vector3};

    fn line() -> Trajectory {
        let positions = (1..=30).map(|i| Point3::new(f64::from(i) * 0.01, 0.0, 0.2)).collect();
        Trajectory {
            fps: 30.0,
            reference_duration_s: 1.0,
            start_position: Point3::new(0.0, 0.0, 0.2),
            fragments: vec![Fragment::new(
                SegmentState::Lit,
                positions,
                vec![Vector3::new(0.3, 0.0, 0.0); 30],
            )],
            meta: Default::default(),
        }
    }

    /// A TCP address nobody listens on.
    fn closed_port() -> String {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        drop(listener);
        format!("tcp:127.0.0.1:{port}")
    }

    fn craft(connect: &str) -> Craft {
        Craft {
            connect: connect.to_string(),
            address: Address::parse(connect).unwrap(),
            trajectory_name: "line.json".to_string(),
            trajectory: line(),
            source: None,
            camera: None,
            led: Box::new(LogLed::default()),
            link: crate::budget::LinkPlan::choose(
                &Address::parse(connect).unwrap(),
                &crate::budget::LinkNeeds {
                    forwards_positions: false,
                    ekf_uses_external_velocity: false,
                    setpoint_rate_hz: 30.0,
                },
            )
            .unwrap(),
        }
    }

    #[test]
    fn a_refused_connection_names_the_vehicle_and_leaves_no_log() {
        let heard = Mutex::new(Vec::new());
        let progress = |p: Progress| heard.lock().unwrap().push(format!("{p:?}"));
        let interrupt = Arc::new(AtomicBool::new(false));
        let (mission, levers) = (MissionConfig::default(), Levers::default());
        for several in [false, true] {
            let dir = tempfile::tempdir().unwrap();
            let log = LogFolder::open(Some(dir.path())).unwrap();
            let sortie = Sortie {
                mission: &mission,
                levers: &levers,
                log,
                interrupt: &interrupt,
                progress: &progress,
            };
            let address = closed_port();
            let crafts =
                if several { vec![craft(&address), craft(&closed_port())] } else { vec![craft(&address)] };
            let err = sortie.fly(crafts).unwrap_err();
            let want = if several {
                format!("FLS 1: connecting to {address}")
            } else {
                format!("connecting to {address}")
            };
            assert_eq!(err.to_string(), want);
            assert!(matches!(err, SortieError::Vehicle { source: MavlinkError::Link(_), .. }), "{err:?}");
            // The empty MAVLink logs are gone: nothing flew.
            let left: Vec<_> = walk(dir.path());
            assert!(left.iter().all(|p| p.extension().is_none_or(|e| e != "tlog")), "{left:?}");
        }
        assert!(
            heard.lock().unwrap().is_empty(),
            "nothing connected, nothing to report: {:?}",
            heard.lock().unwrap()
        );
    }

    fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
        let mut out = Vec::new();
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            } else {
                out.push(p);
            }
        }
        out
    }

    #[test]
    fn phases_are_reported_once_per_change_and_vehicle() {
        let heard = Mutex::new(Vec::new());
        let progress = |p: Progress| {
            if let Progress::Phase { fls, row } = p {
                heard.lock().unwrap().push((fls, row.phase));
            }
        };
        let changes = PhaseChanges::new(2);
        for (fls, phase) in [
            (1, Phase::Takeoff),
            (1, Phase::Takeoff),
            (2, Phase::Takeoff),
            (1, Phase::Trajectory),
            (2, Phase::Takeoff),
        ] {
            changes.report(&progress, Some(fls), &FlightRow::at(0.0, Point3::origin(), phase));
        }
        let heard = heard.into_inner().unwrap();
        assert_eq!(
            heard,
            vec![(Some(1), Phase::Takeoff), (Some(2), Phase::Takeoff), (Some(1), Phase::Trajectory)]
        );
    }
}
