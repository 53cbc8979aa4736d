//! The virtual autopilot: [`SimVehicle`] behind a MAVLink 2 TCP endpoint, in real time, answering
//! like ArduCopter SITL (`fls sim serve`; what was checked on SITL and how: docs/notes/sitl.md).
//!
//! - HEARTBEAT at 1 Hz with MAV_TYPE_QUADROTOR and MAV_AUTOPILOT_ARDUPILOTMEGA, ArduCopter's custom
//!   mode numbers (STABILIZE 0, GUIDED 4, LAND 9) and its base_mode flags (MANUAL_INPUT always).
//! - COMMAND_LONG → COMMAND_ACK addressed to the requester: MAV_CMD_DO_SET_MODE (GUIDED, LAND,
//!   STABILIZE on the ground), MAV_CMD_COMPONENT_ARM_DISARM (in STABILIZE, the boot mode, or
//!   GUIDED, as ArduCopter; refused in LAND, and without a home: "Arm: AHRS: waiting for home"),
//!   MAV_CMD_NAV_TAKEOFF (MAV_RESULT_FAILED unless armed in GUIDED, as ArduCopter's
//!   `do_user_takeoff` refuses), MAV_CMD_NAV_LAND, MAV_CMD_SET_MESSAGE_INTERVAL,
//!   MAV_CMD_REQUEST_MESSAGE, MAV_CMD_DO_SET_HOME, MAV_CMD_GET_HOME_POSITION (FAILED before a
//!   home); anything else MAV_RESULT_UNSUPPORTED. Refusals come with a STATUSTEXT saying why, as
//!   ArduPilot's "Arm: …" messages do.
//! - SET_MODE, SET_POSITION_TARGET_LOCAL_NED (MAV_FRAME_LOCAL_NED), REQUEST_DATA_STREAM,
//!   PARAM_REQUEST_READ/LIST → PARAM_VALUE (each parameter's own type; a list paced at
//!   [`PARAM_LIST_RATE_HZ`]), SET_GPS_GLOBAL_ORIGIN.
//! - The EKF's start-up, origin and home follow ArduCopter's rules ([`EkfModel`]): an origin before
//!   the EKF exists is dropped, one before its initialisation forgotten; a home needs an origin and
//!   comes from the EKF position; a commanded home without a location — what made SITL panic — is
//!   accepted with a loud warning ([`WARNING_PREFIX`]).
//! - ExternalNav: ODOMETRY (only `frame_id` MAV_FRAME_LOCAL_FRD with `child_frame_id`
//!   MAV_FRAME_BODY_FRD, as ArduPilot; other pairs are dropped) and VISION_POSITION_ESTIMATE are the
//!   EKF's position fixes, fused with or without an origin. A client that sends none (a bare ground
//!   station) flies on the built-in localizer, which stands in for SITL's simulated GPS: it is fused
//!   once there is an origin, and gives one at the first arming request. From the first ExternalNav
//!   fix on, ExternalNav only — a forwarder that stops starves the EKF, as on the drone. With no
//!   shared-memory path the built-in localizer is the only source throughout.
//! - Streams (rates set by MAV_CMD_SET_MESSAGE_INTERVAL or REQUEST_DATA_STREAM): LOCAL_POSITION_NED
//!   and ATTITUDE at 10 Hz, SYS_STATUS, BATTERY_STATUS and EKF_STATUS_REPORT (once the EKF exists) at
//!   2 Hz, GLOBAL_POSITION_INT at 4 Hz (latitude 0 without a location); SIM_STATE (the true
//!   attitude, velocity and location, as SITL sends it) and EXTENDED_SYS_STATE (the landed state)
//!   only when asked for. SYS_STATUS and BATTERY_STATUS are filled as ArduCopter fills them
//!   (sensor masks, remaining capacity, no battery fault; `serve/status.rs`).
//! - The virtual localizer: the built-in truth-plus-noise source's output is written as the
//!   reference's shared-memory record (DESIGN §3) with `fls_core::frames::localizer_record_from_ned`,
//!   so `fls fly --position-source shm` forwards it — the real drone's data path.
//! - The event log (`events.jsonl`, [`ServerConfig::events_path`]): client connections, commands and
//!   their results, mode changes, arming, origin and home, failsafes, STATUSTEXTs, warnings.
//!
//! One TCP client at a time (a new connection replaces the old one, as a serial port has one
//! peer); the simulation keeps running between clients.

use std::collections::VecDeque;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use fls_mavlink::ardupilot::MavMessage;
use fls_mavlink::MavHeader;
use nalgebra::Point3;

use crate::localization::{LocalizationSource, PositionFix, TruthSample, TruthWithNoise};
use crate::{SimConfig, SimError, SimVehicle};

mod ekf;
mod events;
mod serve;

pub use ekf::{
    EkfModel, Location, Said, EKF_ALIGN_AFTER_S, EKF_FLAGS_CONST_POS, EKF_FLAGS_HEALTHY,
    EKF_FLAGS_UNINITIALIZED, EKF_INIT_AFTER_S, EKF_START_S, WARNING_PREFIX,
};
use events::EventLog;
use serve::Serve;

/// Our system and component id (an autopilot: MAV_COMP_ID_AUTOPILOT1).
const SYSTEM_ID: u8 = 1;
const COMPONENT_ID: u8 = 1;
/// ArduCopter custom modes, fls-core's (shared with `fls fly`).
use fls_core::ardupilot::{
    COPTER_MODE_GUIDED as MODE_GUIDED, COPTER_MODE_LAND as MODE_LAND, COPTER_MODE_STABILIZE as MODE_STABILIZE,
};
/// Where the GPS stand-in says the vehicle is (1e-7 degrees, mm): `fls fly`'s default origin,
/// [`fls_core::vehicle::DEFAULT_EKF_ORIGIN`].
fn gps_stand_in_location() -> Location {
    let (lat, lon, alt) = fls_core::vehicle::DEFAULT_EKF_ORIGIN;
    ((lat * 1e7).round() as i32, (lon * 1e7).round() as i32, (alt * 1e3).round() as i32)
}

/// Message ids MAV_CMD_REQUEST_MESSAGE can ask for.
const REQUESTABLE: &[u32] = &[1, 30, 32, 33, 49, 147, 148, 193, 242, 245];

/// How many PARAM_VALUE messages a parameter list sends per second: ArduPilot queues the list and
/// sends what the link's bandwidth allows each loop (GCS_Param.cpp `queued_param_send`), never the
/// whole list at once; ArduCopter SITL sent its 1359 over TCP in 0.61 s (≈ 2200 a second).
pub const PARAM_LIST_RATE_HZ: f64 = 2000.0;

/// What can go wrong serving.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServerError {
    /// The listen address is refused or cannot be bound.
    #[error("listen address {address}: {problem}")]
    Listen {
        /// The address.
        address: String,
        /// What is wrong.
        problem: String,
    },
    /// Writing the shared-memory record or the motion-capture log failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The simulator's settings are invalid.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// Reads a listen address as `fls sim serve --listen` takes it: `tcp:HOST:PORT`, as `fls fly
/// --connect` writes it, or `HOST:PORT`, as `fls study serve` does. Only loopback addresses are
/// served ([`MavlinkServer::bind`]).
///
/// # Errors
/// A message quoting the text: not an address, or not a loopback one.
pub fn parse_listen(text: &str) -> Result<SocketAddr, String> {
    let addr: SocketAddr = text
        .strip_prefix("tcp:")
        .unwrap_or(text)
        .parse()
        .map_err(|_| format!("{text:?}: expected tcp:127.0.0.1:PORT (or 127.0.0.1:PORT)"))?;
    if !addr.ip().is_loopback() {
        return Err(format!("{text:?}: the simulator serves loopback addresses only (127.0.0.1)"));
    }
    Ok(addr)
}

/// Settings of the virtual autopilot.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// The simulated vehicle (seed, parameters, battery, …).
    pub sim: SimConfig,
    /// Where the virtual localizer writes its record; `None`: no record, the EKF uses the built-in
    /// localizer directly. Default `None`.
    pub shm_path: Option<PathBuf>,
    /// The virtual localizer writes invalid records from START_S for DURATION_S (wall-clock seconds
    /// since the server started): the localization failsafe test. Default `None`.
    pub localization_blackout: Option<(f64, f64)>,
    /// Where to keep `vicon.json` (the true trajectory, letter frame, Unix-time `t_s`), rewritten
    /// every second. Default `None`.
    pub vicon_path: Option<PathBuf>,
    /// Where to write the event log (JSON lines: modes, arming, commands and their results,
    /// failsafes, STATUSTEXTs sent, warnings). Default `None`.
    pub events_path: Option<PathBuf>,
    /// Seconds after start before the EKF exists and accepts an origin (ArduPilot starts EKF3 once
    /// the IMUs have settled; an origin sent before is dropped without an answer). Default
    /// [`EKF_START_S`].
    pub ekf_start_s: f64,
}

/// Shared between the server loop and the localization source inside the simulator.
#[derive(Debug, Default)]
struct SourceShared {
    localizer_out: VecDeque<(PositionFix, TruthSample)>,
    external: VecDeque<Point3<f64>>,
    external_seen: bool,
}

struct ServerSource {
    localizer: TruthWithNoise,
    shared: Arc<Mutex<SourceShared>>,
    internal_only: bool,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl LocalizationSource for ServerSource {
    fn poll(&mut self, truth: &TruthSample) -> Option<PositionFix> {
        let fix = self.localizer.poll(truth);
        let mut s = lock(&self.shared);
        if let Some(f) = fix {
            s.localizer_out.push_back((f, *truth));
        }
        if self.internal_only || !s.external_seen {
            return fix;
        }
        s.external.pop_front().map(|p| PositionFix {
            capture_time_s: truth.time_s,
            arrival_time_s: truth.time_s,
            position_ned_m: p,
        })
    }
    fn rate_hz(&self) -> f64 {
        self.localizer.rate_hz()
    }
    fn name(&self) -> &'static str {
        "truth"
    }
}

/// The virtual autopilot, bound and ready to [`MavlinkServer::run`].
pub struct MavlinkServer {
    listener: TcpListener,
    config: ServerConfig,
}

impl std::fmt::Debug for MavlinkServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MavlinkServer")
            .field("addr", &self.listener.local_addr().ok())
            .finish_non_exhaustive()
    }
}

type Inbox = Receiver<(u64, MavHeader, MavMessage)>;

struct Client {
    id: u64,
    stream: TcpStream,
    seq: u8,
}

impl MavlinkServer {
    /// Binds a TCP listener on `addr`, which must be a loopback address (the simulator is for this
    /// machine; port 0 picks a free port).
    ///
    /// # Errors
    /// [`ServerError::Listen`], [`ServerError::Sim`] for invalid settings.
    pub fn bind(addr: SocketAddr, config: ServerConfig) -> Result<Self, ServerError> {
        if !addr.ip().is_loopback() {
            return Err(ServerError::Listen {
                address: addr.to_string(),
                problem: "only loopback addresses (127.0.0.1) are served".into(),
            });
        }
        config.sim.validate()?;
        let listener = TcpListener::bind(addr)
            .map_err(|e| ServerError::Listen { address: addr.to_string(), problem: e.to_string() })?;
        Ok(Self { listener, config })
    }

    /// The bound address (with the port chosen when 0 was asked for).
    ///
    /// # Errors
    /// The operating system's error.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// Serves in real time until `stop` is set.
    ///
    /// # Errors
    /// [`ServerError::Io`] when the record or the log cannot be written.
    pub fn run(self, stop: &AtomicBool) -> Result<(), ServerError> {
        let shared = Arc::new(Mutex::new(SourceShared::default()));
        let source = ServerSource {
            localizer: TruthWithNoise::new(self.config.sim.localization, self.config.sim.seed),
            shared: shared.clone(),
            internal_only: self.config.shm_path.is_none(),
        };
        let vehicle = SimVehicle::with_source(self.config.sim.clone(), Box::new(source))?;
        let (tx, rx) = channel();
        let client: Arc<Mutex<Option<Client>>> = Arc::new(Mutex::new(None));
        self.listener
            .set_nonblocking(true)
            .map_err(|e| ServerError::Listen { address: "listener".into(), problem: e.to_string() })?;
        let events = self.config.events_path.as_deref().map(EventLog::create).transpose()?;
        let mut state = Serve::new(vehicle, shared, self.config, client.clone());
        state.events = events;
        state.event(
            "start",
            serde_json::json!({ "seed": state.config.sim.seed, "ekf_start_s": state.config.ekf_start_s }),
        );
        let mut next_id = 0u64;
        while !stop.load(Ordering::SeqCst) {
            if let Ok((stream, peer)) = self.listener.accept() {
                next_id += 1;
                accept(stream, next_id, &client, tx.clone());
                state.event("client", serde_json::json!({ "id": next_id, "peer": peer.to_string() }));
            }
            state.step(&rx)?;
            std::thread::sleep(Duration::from_micros(500));
        }
        state.event("stop", serde_json::json!({}));
        state.write_vicon()?;
        state.event_error.take().map_or(Ok(()), Err)
    }
}

fn accept(
    stream: TcpStream,
    id: u64,
    client: &Mutex<Option<Client>>,
    tx: Sender<(u64, MavHeader, MavMessage)>,
) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_nodelay(true);
    // A stalled client must not stall the simulation.
    let _ = stream.set_write_timeout(Some(Duration::from_millis(200)));
    let Ok(reader) = stream.try_clone() else { return };
    *lock(client) = Some(Client { id, stream, seq: 0 });
    std::thread::spawn(move || {
        let mut r = fls_mavlink::MavlinkReader::new(reader);
        loop {
            match r.read_message_with_dialect(&fls_mavlink::Ardupilot, fls_mavlink::MavlinkVersion::V2) {
                Ok((h, m)) => {
                    if tx.send((id, h, m)).is_err() {
                        return;
                    }
                }
                Err(fls_mavlink::error::MessageReadError::Io(_)) => return,
                // A frame with a good CRC that does not decode (a message outside fls-mavlink's
                // subset, which the stand-in does not handle, or a bad value): skip it, as
                // ArduPilot does.
                Err(fls_mavlink::error::MessageReadError::Parse(_)) => {}
            }
        }
    });
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn listen_addresses_are_loopback_with_or_without_tcp() {
        assert_eq!(parse_listen("tcp:127.0.0.1:5760").unwrap(), "127.0.0.1:5760".parse().unwrap());
        assert_eq!(parse_listen("[::1]:5770").unwrap().port(), 5770);
        assert_eq!(
            parse_listen("10.0.0.1:5760").unwrap_err(),
            "\"10.0.0.1:5760\": the simulator serves loopback addresses only (127.0.0.1)"
        );
        assert!(parse_listen("localhost").unwrap_err().starts_with("\"localhost\": expected tcp:"));
    }
}
