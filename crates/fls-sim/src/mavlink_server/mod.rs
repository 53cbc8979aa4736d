//! The virtual autopilot: [`SimVehicle`] behind a MAVLink 2 TCP or serial endpoint, in real time, answering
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
//!   [`PARAM_LIST_RATE_HZ`]), PARAM_SET, SET_GPS_GLOBAL_ORIGIN. Parameters are served under the
//!   names and in the units of [`ServerConfig::firmware`] (`fls_core::params::RENAMES`: 4.5.7's
//!   `PSC_POSXY_P` is 4.8.0's `PSC_NE_POS_P`), whatever spelling the parameter file uses; a name the
//!   firmware does not use is unknown, as on ArduCopter (no answer, a PARAM_SET ignored).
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
//! - The geofence as ArduCopter's (`crate::flight_controller::fence`, `serve/fence.rs`): the circle
//!   around the arming home and the ceiling, checked at 25 Hz; a breach says "<fences> breached"
//!   and lands; an arming request the fence's pre-arm check refuses gets AC_Fence's message.
//! - The event log (`events.jsonl`, [`ServerConfig::events_path`]): client connections, commands and
//!   their results, mode changes, arming, origin and home, failsafes, STATUSTEXTs, warnings.
//!
//! - The localizer record has one writer: the server holds `fls_core::shm::WriterLock` on it, and
//!   a second server on the same record is refused at [`MavlinkServer::open`].
//! - With `EK3_SRC1_POSZ 2` the EKF's height is the rangefinder stand-in's (the built-in
//!   localizer's height), also while ExternalNav is silent: a forwarded position that lies cannot
//!   lie about the height, as on the FLS.
//!
//! One TCP client at a time (a new connection replaces the old one, as a serial port has one
//! peer); the simulation keeps running between clients. `serial:DEVICE:BAUD` ([`Listen::Serial`])
//! serves the flight controller's end of a UART instead: the device is opened at start, and
//! whoever is on the other end is the client.

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use fls_core::params::FirmwareVersion;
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
    /// Another writer holds the localizer record.
    #[error(transparent)]
    Record(#[from] fls_core::shm::LockError),
}

/// Where `fls sim serve` listens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Listen {
    /// A loopback TCP port (a ground station or `fls fly --connect tcp:` connects to it).
    Tcp(SocketAddr),
    /// A serial device at a baud rate: the flight controller's end of a UART (`fls fly --connect
    /// serial:` on the other end, through a cable, a pseudo-terminal pair or a relay).
    Serial {
        /// The device, e.g. `/dev/ttyUSB0` or `/dev/pts/3`.
        device: String,
        /// Baud rate.
        baud: u32,
    },
}

impl std::fmt::Display for Listen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Tcp(a) => write!(f, "tcp:{a}"),
            Self::Serial { device, baud } => write!(f, "serial:{device}:{baud}"),
        }
    }
}

/// Reads a listen address as `fls sim serve --listen` takes it: `tcp:HOST:PORT`, as `fls fly
/// --connect` writes it, or `HOST:PORT`, as `fls study serve` does (only loopback addresses are
/// served), or `serial:DEVICE:BAUD`.
///
/// # Errors
/// A message quoting the text: not an address, not a loopback one, or a bad baud.
pub fn parse_listen(text: &str) -> Result<Listen, String> {
    if let Some(rest) = text.strip_prefix("serial:") {
        let (device, baud) = rest.rsplit_once(':').ok_or_else(|| {
            format!("{text:?}: expected serial:DEVICE:BAUD, e.g. serial:/dev/ttyUSB0:115200")
        })?;
        if device.is_empty() {
            return Err(format!("{text:?}: empty device"));
        }
        let baud: u32 = baud.parse().map_err(|_| format!("{text:?}: baud {baud:?} is not a number"))?;
        if !(1200..=12_000_000).contains(&baud) {
            return Err(format!("{text:?}: baud {baud} is outside 1200–12000000"));
        }
        return Ok(Listen::Serial { device: device.to_string(), baud });
    }
    let addr: SocketAddr = text.strip_prefix("tcp:").unwrap_or(text).parse().map_err(|_| {
        format!("{text:?}: expected tcp:127.0.0.1:PORT (or 127.0.0.1:PORT, or serial:DEVICE:BAUD)")
    })?;
    if !addr.ip().is_loopback() {
        return Err(format!("{text:?}: the simulator serves loopback addresses only (127.0.0.1)"));
    }
    Ok(Listen::Tcp(addr))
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
    /// Which ArduCopter release the parameters are named and scaled for (PARAM_VALUE, PARAM_SET).
    /// Default [`FirmwareVersion::FLS_DRONE`], the drone's 4.5.7.
    pub firmware: FirmwareVersion,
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
    /// `EK3_SRC1_POSZ` 2: the EKF's height is the rangefinder's, not ExternalNav's z.
    rangefinder_height: bool,
    /// The rangefinder stand-in's last height, NED z, m: the built-in localizer's (truth plus its
    /// noise), as fresh as its last fix.
    last_height_ned_m: Option<f64>,
    /// The rangefinder stand-in's height not yet handed out alone ([`LocalizationSource::poll_height`]).
    fresh_height: Option<f64>,
    /// When the last ExternalNav fix was handed to the EKF, simulation s.
    last_external_s: Option<f64>,
}

/// ExternalNav silent this long, s: the rangefinder's heights are fused alone.
const EXTERNAL_SILENT_S: f64 = 0.1;

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl LocalizationSource for ServerSource {
    fn poll(&mut self, truth: &TruthSample) -> Option<PositionFix> {
        let fix = self.localizer.poll(truth);
        let mut s = lock(&self.shared);
        if let Some(f) = fix {
            s.localizer_out.push_back((f, *truth));
            self.last_height_ned_m = Some(f.position_ned_m.z);
            self.fresh_height = Some(f.position_ned_m.z);
        }
        if self.internal_only || !s.external_seen {
            return fix;
        }
        // ExternalNav gives the horizontal position; with EK3_SRC1_POSZ 2 (the FLS's file) the
        // height is the rangefinder's (AP_NavEKF_Source: the position sources are per axis), so a
        // forwarded position that lies cannot lie about the height.
        let height = self.last_height_ned_m.filter(|_| self.rangefinder_height);
        let fix = s.external.pop_front().map(|p| PositionFix {
            capture_time_s: truth.time_s,
            arrival_time_s: truth.time_s,
            position_ned_m: Point3::new(p.x, p.y, height.unwrap_or(p.z)),
        });
        if fix.is_some() {
            self.last_external_s = Some(truth.time_s);
        }
        fix
    }
    fn rate_hz(&self) -> f64 {
        self.localizer.rate_hz()
    }
    fn name(&self) -> &'static str {
        "truth"
    }
    /// The rangefinder goes on when ExternalNav stops (a forwarder that fails, or one cut off for
    /// lying): its height, on the built-in localizer's schedule, while no external fix is queued.
    fn poll_height(&mut self, truth: &TruthSample) -> Option<f64> {
        let silent = self.last_external_s.is_some_and(|t| truth.time_s - t > EXTERNAL_SILENT_S);
        if !self.rangefinder_height || self.internal_only || !silent {
            return None;
        }
        self.fresh_height.take()
    }
}

/// The virtual autopilot, bound and ready to [`MavlinkServer::run`].
pub struct MavlinkServer {
    endpoint: Endpoint,
    config: ServerConfig,
    /// The localizer record's one-writer lock, held while the server lives.
    _record_lock: Option<fls_core::shm::WriterLock>,
}

/// The bound end of the link.
enum Endpoint {
    Tcp(TcpListener),
    /// The serial port, opened; its one client is whoever is on the other end.
    Serial {
        name: String,
        ends: Option<fls_mavlink::serial::SerialEnds>,
    },
}

impl std::fmt::Debug for MavlinkServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MavlinkServer").field("endpoint", &self.endpoint_name()).finish_non_exhaustive()
    }
}

type Inbox = Receiver<(u64, MavHeader, MavMessage)>;

struct Client {
    id: u64,
    stream: Box<dyn Write + Send>,
    seq: u8,
}

impl MavlinkServer {
    /// Binds a TCP listener on `addr`, which must be a loopback address (the simulator is for this
    /// machine; port 0 picks a free port).
    ///
    /// # Errors
    /// [`ServerError::Listen`], [`ServerError::Sim`] for invalid settings, [`ServerError::Record`]
    /// when another writer holds the localizer record.
    pub fn bind(addr: SocketAddr, config: ServerConfig) -> Result<Self, ServerError> {
        Self::open(&Listen::Tcp(addr), config)
    }

    /// Binds `listen`: a loopback TCP port, or a serial device (opened now, 8N1).
    ///
    /// # Errors
    /// As [`MavlinkServer::bind`]; a serial device that cannot be opened is [`ServerError::Listen`].
    pub fn open(listen: &Listen, config: ServerConfig) -> Result<Self, ServerError> {
        config.sim.validate()?;
        // One writer per record: a second server (or `fls localize --shm`) on the same record would
        // feed one vehicle another's positions.
        let record_lock = config
            .shm_path
            .as_deref()
            .map(|p| fls_core::shm::WriterLock::acquire(p, &format!("fls sim serve --listen {listen}")))
            .transpose()?;
        let endpoint = match listen {
            Listen::Tcp(addr) => {
                if !addr.ip().is_loopback() {
                    return Err(ServerError::Listen {
                        address: addr.to_string(),
                        problem: "only loopback addresses (127.0.0.1) are served".into(),
                    });
                }
                Endpoint::Tcp(
                    TcpListener::bind(addr).map_err(|e| ServerError::Listen {
                        address: addr.to_string(),
                        problem: e.to_string(),
                    })?,
                )
            }
            Listen::Serial { device, baud } => {
                // Reads wait for bytes (a quiet line is no error); writes give up after 200 ms, so a
                // stalled wire cannot stall the simulation.
                let (reader, writer) = fls_mavlink::serial::open(
                    device,
                    *baud,
                    Duration::from_secs(3600),
                    Duration::from_millis(200),
                )
                .map_err(|e| ServerError::Listen { address: listen.to_string(), problem: e.to_string() })?;
                Endpoint::Serial { name: listen.to_string(), ends: Some((reader, writer)) }
            }
        };
        Ok(Self { endpoint, config, _record_lock: record_lock })
    }

    /// The bound address (with the port chosen when 0 was asked for).
    ///
    /// # Errors
    /// The operating system's error; a serial endpoint has no socket address.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        match &self.endpoint {
            Endpoint::Tcp(l) => l.local_addr(),
            Endpoint::Serial { name, .. } => {
                Err(std::io::Error::other(format!("{name} is a serial endpoint, not a socket")))
            }
        }
    }

    /// What the server listens on, as `--listen` spells it (the port chosen for port 0).
    pub fn endpoint_name(&self) -> String {
        match &self.endpoint {
            Endpoint::Tcp(l) => l.local_addr().map_or_else(|e| format!("tcp ({e})"), |a| format!("tcp:{a}")),
            Endpoint::Serial { name, .. } => name.clone(),
        }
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
            rangefinder_height: self.config.sim.params.get("EK3_SRC1_POSZ") == Some(2.0),
            last_height_ned_m: None,
            fresh_height: None,
            last_external_s: None,
        };
        let vehicle = SimVehicle::with_source(self.config.sim.clone(), Box::new(source))?;
        let (tx, rx) = channel();
        let client: Arc<Mutex<Option<Client>>> = Arc::new(Mutex::new(None));
        let mut endpoint = self.endpoint;
        if let Endpoint::Tcp(listener) = &endpoint {
            listener
                .set_nonblocking(true)
                .map_err(|e| ServerError::Listen { address: "listener".into(), problem: e.to_string() })?;
        }
        let events = self.config.events_path.as_deref().map(EventLog::create).transpose()?;
        let mut state = Serve::new(vehicle, shared, self.config, client.clone());
        state.events = events;
        state.event(
            "start",
            serde_json::json!({ "seed": state.config.sim.seed, "ekf_start_s": state.config.ekf_start_s }),
        );
        let mut next_id = 0u64;
        while !stop.load(Ordering::SeqCst) {
            match &mut endpoint {
                Endpoint::Tcp(listener) => {
                    if let Ok((stream, peer)) = listener.accept() {
                        next_id += 1;
                        accept(stream, next_id, &client, tx.clone());
                        state.event("client", serde_json::json!({ "id": next_id, "peer": peer.to_string() }));
                    }
                }
                Endpoint::Serial { name, ends } => {
                    // The wire's other end is the one client, for as long as the server runs.
                    if let Some((reader, writer)) = ends.take() {
                        next_id += 1;
                        *lock(&client) = Some(Client { id: next_id, stream: Box::new(writer), seq: 0 });
                        spawn_reader(reader, next_id, tx.clone());
                        state.event("client", serde_json::json!({ "id": next_id, "peer": name.clone() }));
                    }
                }
            }
            state.step(&rx)?;
            std::thread::sleep(Duration::from_micros(500));
        }
        let pace = state.pace;
        state.event("stop", serde_json::json!({ "overruns": pace.overruns, "worst_behind_s": pace.worst_s }));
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
    *lock(client) = Some(Client { id, stream: Box::new(stream), seq: 0 });
    spawn_reader(reader, id, tx);
}

/// Reads the client's frames on a thread of its own, into the server's inbox, until the link ends.
fn spawn_reader(reader: impl Read + Send + 'static, id: u64, tx: Sender<(u64, MavHeader, MavMessage)>) {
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
        assert_eq!(
            parse_listen("tcp:127.0.0.1:5760").unwrap(),
            Listen::Tcp("127.0.0.1:5760".parse().unwrap())
        );
        assert_eq!(parse_listen("[::1]:5770").unwrap(), Listen::Tcp("[::1]:5770".parse().unwrap()));
        assert_eq!(
            parse_listen("serial:/dev/ttyUSB0:115200").unwrap(),
            Listen::Serial { device: "/dev/ttyUSB0".into(), baud: 115_200 }
        );
        for bad in ["serial:/dev/ttyUSB0", "serial::115200", "serial:/dev/x:fast", "serial:/dev/x:12"] {
            assert!(parse_listen(bad).unwrap_err().starts_with(&format!("{bad:?}")), "{bad}");
        }
        assert_eq!(
            parse_listen("10.0.0.1:5760").unwrap_err(),
            "\"10.0.0.1:5760\": the simulator serves loopback addresses only (127.0.0.1)"
        );
        assert!(parse_listen("localhost").unwrap_err().starts_with("\"localhost\": expected tcp:"));
    }
}
