//! The virtual autopilot: [`SimVehicle`] behind a MAVLink 2 TCP endpoint, in real time, behaving
//! like ArduCopter for what the offboard controller uses (`fls sim serve`).
//!
//! - HEARTBEAT at 1 Hz with MAV_TYPE_QUADROTOR and MAV_AUTOPILOT_ARDUPILOTMEGA, ArduCopter's custom
//!   mode numbers (STABILIZE 0, GUIDED 4, LAND 9) and the armed flag, so pymavlink and ground
//!   stations map the mode names.
//! - COMMAND_LONG → COMMAND_ACK: MAV_CMD_DO_SET_MODE, MAV_CMD_COMPONENT_ARM_DISARM,
//!   MAV_CMD_NAV_TAKEOFF (MAV_RESULT_FAILED unless armed in GUIDED, as ArduCopter's
//!   `do_user_takeoff` refuses), MAV_CMD_NAV_LAND, MAV_CMD_SET_MESSAGE_INTERVAL,
//!   MAV_CMD_REQUEST_MESSAGE, MAV_CMD_DO_SET_HOME; anything else MAV_RESULT_UNSUPPORTED. Refusals
//!   come with a STATUSTEXT saying why, as ArduPilot's "Arm: …" messages do.
//! - SET_MODE, SET_POSITION_TARGET_LOCAL_NED (MAV_FRAME_LOCAL_NED), PARAM_REQUEST_READ/LIST →
//!   PARAM_VALUE, SET_GPS_GLOBAL_ORIGIN → GPS_GLOBAL_ORIGIN and a "Field Elevation Set" STATUSTEXT.
//! - ExternalNav: ODOMETRY (only `frame_id` MAV_FRAME_LOCAL_FRD with `child_frame_id`
//!   MAV_FRAME_BODY_FRD, as ArduPilot; other pairs are dropped) and VISION_POSITION_ESTIMATE are the
//!   EKF's position fixes. Until the first one arrives the EKF uses the built-in localizer, so a bare
//!   ground station can fly it (as SITL's simulated sensors allow); from then on, ExternalNav only —
//!   a forwarder that stops starves the EKF, as on the drone. With no shared-memory path the
//!   built-in localizer is the only source throughout.
//! - Streams (rates changeable by MAV_CMD_SET_MESSAGE_INTERVAL): LOCAL_POSITION_NED and ATTITUDE at
//!   10 Hz, SYS_STATUS, BATTERY_STATUS and EKF_STATUS_REPORT at 2 Hz, GLOBAL_POSITION_INT at 4 Hz
//!   once the origin is set.
//! - The virtual localizer: the built-in truth-plus-noise source's output is written as the
//!   reference's shared-memory record (DESIGN §3) with `fls_core::frames::localizer_record_from_ned`,
//!   so `fls fly --position-source shm` forwards it — the real drone's data path.
//!
//! One TCP client at a time (a new connection replaces the old one, as a serial port has one
//! peer); the simulation keeps running between clients.

use std::collections::VecDeque;
use std::io::Write;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fls_core::flight_log::{ViconFrame, ViconLog};
use fls_core::frames::{letter_from_ned, localizer_record_from_ned, DEFAULT_TAKEOFF_ALTITUDE_M};
use fls_core::shm::{encode_record, LocalizerRecord};
use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
use mavlink::dialects::ardupilotmega::*;
use mavlink::MavHeader;
use nalgebra::{Point3, Vector3};

use crate::localization::{LocalizationSource, PositionFix, TruthSample, TruthWithNoise};
use crate::{SimConfig, SimError, SimVehicle};

/// Our system and component id (an autopilot: MAV_COMP_ID_AUTOPILOT1).
const SYSTEM_ID: u8 = 1;
const COMPONENT_ID: u8 = 1;
/// ArduCopter custom modes (<https://ardupilot.org/copter/docs/parameters.html#fltmode1>).
const MODE_STABILIZE: u32 = 0;
const MODE_GUIDED: u32 = 4;
const MODE_LAND: u32 = 9;
/// EKF_STATUS_REPORT flags (ArduPilot's `NavEKF3_core::send_status_report`,
/// libraries/AP_NavEKF3/AP_NavEKF3_Outputs.cpp, from `updateFilterStatus` in
/// AP_NavEKF3_Control.cpp): fusing ExternalNav (AID_ABSOLUTE: attitude, velocities, relative and
/// absolute horizontal position, vertical position, the two predicted-position bits) — which EKF3
/// reports with or without an origin; aligned but with nothing to fuse (constant-position mode,
/// AID_NONE); and before the filter has initialised.
pub const EKF_FLAGS_HEALTHY: u16 = 0x033f;
/// Aligned without a position source: attitude, velocities and vertical position, in
/// constant-position mode (what SITL reported).
pub const EKF_FLAGS_CONST_POS: u16 = 0x00a7;
/// EKF_UNINITIALIZED.
pub const EKF_FLAGS_UNINITIALIZED: u16 = 0x0400;
/// Where the GPS stand-in says the vehicle is (1e-7 degrees, mm): SITL's default test site's
/// latitude and longitude are not ours to copy, so the same Los Angeles point as `fls fly`'s default
/// origin.
const GPS_STAND_IN_LOCATION: (i32, i32, i32) = (340_205_000, -1_182_856_000, 70_000);

/// Message ids MAV_CMD_REQUEST_MESSAGE can ask for.
const REQUESTABLE: &[u32] = &[1, 30, 32, 33, 49, 147, 148, 193, 242];

/// The start of every STATUSTEXT that warns of a client doing what would fault real ArduCopter
/// (our own tests fail on it).
pub const WARNING_PREFIX: &str = "fls sim: WARNING: ";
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

/// Seconds from boot until the simulated EKF's cores exist (its first EKF_STATUS_REPORT; an origin
/// sent earlier is dropped). ArduCopter SITL took 3.4 s (docs/notes/sitl.md); here every step takes
/// a little under half as long as on SITL, so that a client that connects at once can arm within
/// 2 s (the ground-station peer of the acceptance checks does).
pub const EKF_START_S: f64 = 0.5;
/// From the cores existing to the filter's initialisation, which forgets an origin set before it
/// (AP_NavEKF3.cpp `InitialiseFilter`: `common_origin_valid = false`; AP_NavEKF3_core.cpp
/// `InitialiseVariables`: `validOrigin = false`). SITL: 3.4 → 4.35 s.
pub const EKF_INIT_AFTER_S: f64 = 0.5;
/// From the cores existing to tilt and yaw alignment (the EKF then reports attitude and, without a
/// position source, constant-position mode). SITL: 3.4 → 5.7 s.
pub const EKF_ALIGN_AFTER_S: f64 = 1.0;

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
        let mut r = mavlink::MavlinkReader::new(reader);
        loop {
            match r.read_message::<MavMessage>(mavlink::MavlinkVersion::V2) {
                Ok((h, m)) => {
                    if tx.send((id, h, m)).is_err() {
                        return;
                    }
                }
                Err(mavlink::error::MessageReadError::Io(_)) => return,
                // A frame with a good CRC that does not decode: skip it, as ArduPilot does.
                Err(mavlink::error::MessageReadError::Parse(_)) => {}
            }
        }
    });
}

/// A stream of one message id: interval and next due time (s since start).
#[derive(Debug, Clone, Copy)]
struct Stream {
    id: u32,
    interval_s: Option<f64>,
    next_s: f64,
}

struct Serve {
    vehicle: SimVehicle,
    shared: Arc<Mutex<SourceShared>>,
    config: ServerConfig,
    client: Arc<Mutex<Option<Client>>>,
    start: Instant,
    streams: Vec<Stream>,
    next_heartbeat_s: f64,
    last_custom_mode: u32,
    origin: Option<(i32, i32, i32)>,
    shm: Option<std::fs::File>,
    next_blackout_write_s: f64,
    vicon: Vec<ViconFrame>,
    next_vicon_s: f64,
    next_vicon_write_s: f64,
    battery_warned: bool,
    event_error: Option<ServerError>,
    statustext_id: u16,
    ekf_init_done: bool,
    ekf_align_done: bool,
    home_warned: bool,
    home: Option<(i32, i32, i32)>,
    param_queue: VecDeque<usize>,
    next_param_s: f64,
    events: Option<EventLog>,
    last_armed: bool,
    last_mode: u32,
}

/// The event log: one JSON object a line, `{"t_s": …, "event": …, …}`, flushed per line so a
/// killed server loses nothing.
struct EventLog {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
}

impl EventLog {
    fn create(path: &std::path::Path) -> Result<Self, ServerError> {
        let file = std::fs::File::create(path)
            .map_err(|source| ServerError::Io { path: path.to_path_buf(), source })?;
        Ok(Self { path: path.to_path_buf(), file: std::io::BufWriter::new(file) })
    }

    fn write(&mut self, t_s: f64, event: &str, fields: serde_json::Value) -> Result<(), ServerError> {
        let mut line = serde_json::json!({ "t_s": (t_s * 1000.0).round() / 1000.0, "event": event });
        if let (Some(obj), serde_json::Value::Object(more)) = (line.as_object_mut(), fields) {
            obj.extend(more);
        }
        let io = |source| ServerError::Io { path: self.path.clone(), source };
        writeln!(self.file, "{line}").map_err(io)?;
        self.file.flush().map_err(io)
    }
}

impl Serve {
    fn new(
        vehicle: SimVehicle,
        shared: Arc<Mutex<SourceShared>>,
        config: ServerConfig,
        client: Arc<Mutex<Option<Client>>>,
    ) -> Self {
        let s = |id: u32, hz: f64| Stream { id, interval_s: Some(1.0 / hz), next_s: 0.0 };
        Self {
            vehicle,
            shared,
            config,
            client,
            start: Instant::now(),
            streams: vec![s(32, 10.0), s(30, 10.0), s(1, 2.0), s(147, 2.0), s(193, 2.0), s(33, 4.0)],
            next_heartbeat_s: 0.0,
            last_custom_mode: MODE_STABILIZE,
            origin: None,
            shm: None,
            next_blackout_write_s: 0.0,
            vicon: Vec::new(),
            next_vicon_s: 0.0,
            next_vicon_write_s: 1.0,
            battery_warned: false,
            event_error: None,
            statustext_id: 0,
            ekf_init_done: false,
            ekf_align_done: false,
            home_warned: false,
            home: None,
            param_queue: VecDeque::new(),
            next_param_s: 0.0,
            events: None,
            last_armed: false,
            last_mode: MODE_STABILIZE,
        }
    }

    /// Appends to the event log (a write error is kept for [`Serve::step`] to report).
    fn event(&mut self, event: &str, fields: serde_json::Value) {
        let now = self.now_s();
        if let Some(log) = self.events.as_mut() {
            if let Err(e) = log.write(now, event, fields) {
                self.events = None;
                self.event_error = Some(e);
            }
        }
    }

    /// A warning: said loudly by STATUSTEXT (MAV_SEVERITY_CRITICAL, with the prefix
    /// [`WARNING_PREFIX`]) and in the event log.
    fn warn(&mut self, text: &str) {
        self.event("warning", serde_json::json!({ "text": text }));
        self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("{WARNING_PREFIX}{text}"));
    }

    /// Whether the EKF has started (it then accepts an origin).
    fn ekf_started(&self) -> bool {
        self.now_s() >= self.config.ekf_start_s
    }

    /// Whether the EKF fuses a position source (ExternalNav, or the built-in localizer when there is
    /// no record path): ArduPilot's AID_ABSOLUTE.
    fn ekf_fusing(&self) -> bool {
        // The built-in position source stands in for SITL's simulated GPS, which the EKF uses only
        // once it has an origin; ExternalNav is fused with or without one (EKF3's AID_ABSOLUTE:
        // SITL reported 0x033f on ODOMETRY alone, with GLOBAL_POSITION_INT at latitude 0).
        let external = lock(&self.shared).external_seen;
        self.ekf_aligned() && self.vehicle.estimate_healthy() && (external || self.origin.is_some())
    }

    /// Whether the AHRS has a location (an origin and an aligned filter; in constant-position mode
    /// the location is the origin): what GLOBAL_POSITION_INT shows and what a home needs.
    fn has_location(&self) -> bool {
        self.origin.is_some() && self.ekf_aligned()
    }

    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn send(&self, msg: &MavMessage) {
        let mut c = lock(&self.client);
        let Some(client) = c.as_mut() else { return };
        let header =
            MavHeader { system_id: u32::from(SYSTEM_ID), component_id: COMPONENT_ID, sequence: client.seq };
        client.seq = client.seq.wrapping_add(1);
        let mut buf = Vec::with_capacity(64);
        let _ = mavlink::write_v2_msg(&mut buf, header, msg);
        if client.stream.write_all(&buf).is_err() {
            *c = None;
        }
    }

    /// Sends a STATUSTEXT, in 50-byte chunks sharing one id when longer (MAVLink's STATUSTEXT
    /// chunking, as ArduPilot's GCS::send_textv), and logs it.
    fn statustext(&mut self, severity: MavSeverity, text: &str) {
        self.event("statustext", serde_json::json!({ "severity": format!("{severity:?}"), "text": text }));
        let bytes = text.as_bytes();
        let chunks: Vec<&[u8]> = if bytes.is_empty() { vec![bytes] } else { bytes.chunks(50).collect() };
        let id = if chunks.len() > 1 {
            self.statustext_id = self.statustext_id.wrapping_add(1).max(1);
            self.statustext_id
        } else {
            0
        };
        for (k, chunk) in chunks.iter().enumerate() {
            let mut t = [0u8; 50];
            t[..chunk.len()].copy_from_slice(chunk);
            self.send(&MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity,
                text: t.into(),
                id,
                chunk_seq: k.min(255) as u8,
            }));
        }
    }

    /// COMMAND_ACK addressed to the requester, as ArduPilot does (GCS_Common.cpp
    /// `handle_command_long`: `mavlink_msg_command_ack_send(chan, command, result, 0, 0,
    /// msg.sysid, msg.compid)`).
    fn ack(&self, command: MavCmd, result: MavResult, to: MavHeader) {
        self.send(&MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command,
            result,
            progress: 0,
            result_param2: 0,
            target_system: u8::try_from(to.system_id).unwrap_or(u8::MAX),
            target_component: to.component_id,
        }));
    }

    fn custom_mode(&mut self) -> u32 {
        let mode = self.vehicle.state().map_or(FlightMode::Disarmed, |s| s.mode);
        match mode {
            FlightMode::Guided => self.last_custom_mode = MODE_GUIDED,
            FlightMode::Land => self.last_custom_mode = MODE_LAND,
            // ArduCopter stays in its mode when it disarms; so does the heartbeat.
            FlightMode::Disarmed | FlightMode::Other(_) => {}
        }
        self.last_custom_mode
    }

    fn step(&mut self, inbox: &Inbox) -> Result<(), ServerError> {
        while let Ok((id, header, msg)) = inbox.try_recv() {
            if lock(&self.client).as_ref().is_some_and(|c| c.id == id) {
                self.handle(header, msg);
            }
        }
        let now = self.now_s();
        self.vehicle.run_until(now);
        self.localizer_output(now)?;
        self.telemetry(now);
        self.send_queued_params(now);
        self.ekf_events();
        self.log_state_changes();
        if let Some(e) = self.event_error.take() {
            return Err(e);
        }
        if now >= self.next_vicon_s {
            self.next_vicon_s = now + 0.01;
            let p = letter_from_ned(&self.vehicle.truth().position_ned_m, DEFAULT_TAKEOFF_ALTITUDE_M);
            let unix = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64());
            self.vicon.push(ViconFrame { t_s: unix, tvec: [p.x, p.y, p.z] });
        }
        if now >= self.next_vicon_write_s {
            self.next_vicon_write_s = now + 1.0;
            self.write_vicon()?;
        }
        Ok(())
    }

    /// Logs arming, disarming and mode changes however they came about (command, failsafe, landing).
    fn log_state_changes(&mut self) {
        let Ok(st) = self.vehicle.state() else { return };
        let mode = self.custom_mode();
        if st.armed != self.last_armed {
            self.last_armed = st.armed;
            let (x, y, z) = (st.position_ned_m.x, st.position_ned_m.y, st.position_ned_m.z);
            self.event(
                if st.armed { "armed" } else { "disarmed" },
                serde_json::json!({ "position_ned_m": [x, y, z], "battery_v": st.battery_v }),
            );
        }
        if mode != self.last_mode {
            self.event(
                "mode",
                serde_json::json!({ "from": copter_mode(self.last_mode), "to": copter_mode(mode) }),
            );
            self.last_mode = mode;
        }
    }

    /// Sends the queued PARAM_VALUEs that are due (PARAM_LIST_RATE_HZ).
    fn send_queued_params(&mut self, now: f64) {
        if self.param_queue.is_empty() {
            return;
        }
        let params = self.vehicle_params();
        while now >= self.next_param_s {
            let Some(i) = self.param_queue.pop_front() else { break };
            if let Some((n, v)) = params.get(i) {
                self.param_value(n, *v, i, params.len());
            }
            self.next_param_s += 1.0 / PARAM_LIST_RATE_HZ;
        }
        if self.param_queue.is_empty() {
            self.event("param_list_sent", serde_json::json!({ "count": params.len() }));
        }
    }

    fn write_vicon(&self) -> Result<(), ServerError> {
        let Some(path) = &self.config.vicon_path else { return Ok(()) };
        let io = |source| ServerError::Io { path: path.clone(), source };
        let log = ViconLog { frames: self.vicon.clone() };
        let mut buf = Vec::new();
        log.write_json(&mut buf).map_err(|e| io(std::io::Error::other(e.to_string())))?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, &buf).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    fn write_record(&mut self, rec: &LocalizerRecord) -> Result<(), ServerError> {
        use std::io::{Seek, SeekFrom};
        let Some(path) = self.config.shm_path.clone() else { return Ok(()) };
        let io = |source| ServerError::Io { path: path.clone(), source };
        if self.shm.is_none() {
            let f = std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(io)?;
            self.shm = Some(f);
        }
        if let Some(f) = self.shm.as_mut() {
            f.seek(SeekFrom::Start(0)).map_err(io)?;
            f.write_all(&encode_record(rec)).map_err(io)?;
        }
        Ok(())
    }

    /// Writes the virtual localizer's newest output as the shared-memory record.
    fn localizer_output(&mut self, now: f64) -> Result<(), ServerError> {
        let newest = {
            let mut s = lock(&self.shared);
            let n = s.localizer_out.back().copied();
            s.localizer_out.clear();
            n
        };
        let blackout = self.config.localization_blackout.is_some_and(|(a, d)| now >= a && now < a + d);
        if blackout {
            if now >= self.next_blackout_write_s {
                self.next_blackout_write_s = now + 1.0 / 120.0;
                self.write_record(&LocalizerRecord {
                    valid: false,
                    xyz_m: [0.0; 3],
                    rpy_rad: [0.0; 3],
                    timestamp_s: Some(now),
                })?;
            }
            return Ok(());
        }
        if let Some((fix, truth)) = newest {
            let xyz = localizer_record_from_ned(&fix.position_ned_m.coords);
            let (r, p, y) = truth.attitude.euler_angles();
            self.write_record(&LocalizerRecord {
                valid: true,
                xyz_m: [xyz.x as f32, xyz.y as f32, xyz.z as f32],
                rpy_rad: [r as f32, p as f32, y as f32],
                timestamp_s: Some(fix.capture_time_s),
            })?;
        }
        Ok(())
    }

    fn ekf_flags(&self) -> u16 {
        if !self.ekf_initialised() {
            EKF_FLAGS_UNINITIALIZED
        } else if !self.ekf_aligned() {
            0
        } else if self.ekf_fusing() {
            EKF_FLAGS_HEALTHY
        } else {
            EKF_FLAGS_CONST_POS
        }
    }

    /// Whether the filter has initialised (an origin set before is gone).
    fn ekf_initialised(&self) -> bool {
        self.now_s() >= self.config.ekf_start_s + EKF_INIT_AFTER_S
    }

    /// Whether the filter has aligned its tilt and yaw.
    fn ekf_aligned(&self) -> bool {
        self.now_s() >= self.config.ekf_start_s + EKF_ALIGN_AFTER_S
    }

    /// The EKF's start-up as ArduCopter's: the origin set before initialisation is forgotten;
    /// a home without a location once the EKF has a height is where SITL panics.
    fn ekf_events(&mut self) {
        if self.ekf_initialised() && !self.ekf_init_done {
            self.ekf_init_done = true;
            self.statustext(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 initialised");
            if self.origin.take().is_some() {
                self.event(
                    "origin_lost",
                    serde_json::json!({ "why": "EKF initialised after the origin was set" }),
                );
            }
        }
        if self.ekf_aligned() && !self.ekf_align_done {
            self.ekf_align_done = true;
            self.statustext(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 tilt alignment complete");
        }
        // ArduCopter sets home itself once the EKF has a position and a location
        // (ArduCopter/commands.cpp `update_home_from_EKF`); arming waits for it.
        if self.home.is_none() && self.has_location() && self.ekf_fusing() {
            self.home = self.origin;
            self.event("home", serde_json::json!({ "home": self.home, "why": "EKF position" }));
        }
        if self.ekf_aligned() && self.home.is_some() && !self.has_location() && !self.home_warned {
            self.home_warned = true;
            self.warn("home is set but the AHRS has no location: ArduCopter SITL panics here (Location cannot be (0, 0, 0))");
        }
    }

    fn telemetry(&mut self, now: f64) {
        if now >= self.next_heartbeat_s {
            self.next_heartbeat_s += 1.0;
            let armed = self.vehicle.state().is_ok_and(|s| s.armed);
            let custom_mode = self.custom_mode();
            // ArduCopter's GCS_MAVLINK_Copter::base_mode (ArduCopter/GCS_MAVLink_Copter.cpp):
            // STABILIZE, MANUAL_INPUT and CUSTOM_MODE always; GUIDED while the horizontal position
            // controller runs (SITL sets it in GUIDED even disarmed on the ground: base_mode 0x59;
            // in LAND while flying); SAFETY_ARMED when armed.
            let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
            if custom_mode == MODE_GUIDED || (armed && custom_mode == MODE_LAND) {
                base |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
            }
            if armed {
                base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
            }
            self.send(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode,
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                base_mode: base,
                system_status: if armed { MavState::MAV_STATE_ACTIVE } else { MavState::MAV_STATE_STANDBY },
                mavlink_version: 3,
            }));
        }
        let due: Vec<u32> = self
            .streams
            .iter_mut()
            .filter_map(|s| {
                let interval = s.interval_s?;
                if now < s.next_s {
                    return None;
                }
                // Keep the rhythm, but never queue a burst after a stall.
                s.next_s = (s.next_s + interval).max(now);
                Some(s.id)
            })
            .collect();
        for id in due {
            self.send_message(id);
        }
        let Ok(st) = self.vehicle.state() else { return };
        let cells = f64::from(st.battery_cells.max(1));
        if !self.battery_warned && st.battery_v < 3.7 * cells {
            self.battery_warned = true;
            self.event("failsafe", serde_json::json!({ "kind": "battery", "battery_v": st.battery_v }));
            self.statustext(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("Battery 1 is low {:.2}V", st.battery_v),
            );
        }
    }

    fn send_message(&mut self, id: u32) {
        let Ok(st) = self.vehicle.state() else { return };
        let boot_ms = (self.now_s() * 1000.0) as u32;
        let msg = match id {
            32 => MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: boot_ms,
                x: st.position_ned_m.x as f32,
                y: st.position_ned_m.y as f32,
                z: st.position_ned_m.z as f32,
                vx: st.velocity_ned_mps.x as f32,
                vy: st.velocity_ned_mps.y as f32,
                vz: st.velocity_ned_mps.z as f32,
            }),
            30 => {
                let t = self.vehicle.truth();
                let (roll, pitch, yaw) = t.attitude.euler_angles();
                MavMessage::ATTITUDE(ATTITUDE_DATA {
                    time_boot_ms: boot_ms,
                    roll: roll as f32,
                    pitch: pitch as f32,
                    yaw: yaw as f32,
                    ..Default::default()
                })
            }
            1 => MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                voltage_battery: (st.battery_v * 1000.0).round().clamp(0.0, 65534.0) as u16,
                current_battery: -1,
                battery_remaining: -1,
                ..Default::default()
            }),
            147 => {
                let mut voltages = [u16::MAX; 10];
                voltages[0] = (st.battery_v * 1000.0).round().clamp(0.0, 65534.0) as u16;
                MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
                    voltages,
                    current_battery: -1,
                    battery_remaining: -1,
                    battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
                    mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
                    ..Default::default()
                })
            }
            // No report before the EKF's cores exist (as SITL).
            193 if !self.ekf_started() => return,
            193 => MavMessage::EKF_STATUS_REPORT(EKF_STATUS_REPORT_DATA {
                flags: EkfStatusFlags::from_bits_truncate(self.ekf_flags()),
                velocity_variance: 0.01,
                pos_horiz_variance: 0.01,
                pos_vert_variance: 0.01,
                ..Default::default()
            }),
            33 => {
                // ArduPilot streams GLOBAL_POSITION_INT from boot; without a location (no origin,
                // or an EKF that fuses no position yet) its latitude and longitude are 0.
                let Some((lat, lon, alt)) = self.origin.filter(|_| self.has_location()) else {
                    self.send(&MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                        time_boot_ms: boot_ms,
                        hdg: u16::MAX,
                        ..Default::default()
                    }));
                    return;
                };
                // Small-offset flat-earth conversion of the local position (metres → 1e-7 degrees).
                let p = st.position_ned_m;
                let dlat = p.x / 6_378_137.0 * 180.0 / std::f64::consts::PI * 1e7;
                let dlon = p.y / (6_378_137.0 * (f64::from(lat) * 1e-7).to_radians().cos()) * 180.0
                    / std::f64::consts::PI
                    * 1e7;
                MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                    time_boot_ms: boot_ms,
                    lat: lat + dlat as i32,
                    lon: lon + dlon as i32,
                    alt: alt - (p.z * 1000.0) as i32,
                    relative_alt: -(p.z * 1000.0) as i32,
                    vx: (st.velocity_ned_mps.x * 100.0) as i16,
                    vy: (st.velocity_ned_mps.y * 100.0) as i16,
                    vz: (st.velocity_ned_mps.z * 100.0) as i16,
                    hdg: u16::MAX,
                })
            }
            49 => {
                let Some((lat, lon, alt)) = self.origin else { return };
                MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
                    latitude: lat,
                    longitude: lon,
                    altitude: alt,
                    time_usec: 0,
                })
            }
            242 => {
                let Some((lat, lon, alt)) = self.home else { return };
                MavMessage::HOME_POSITION(HOME_POSITION_DATA {
                    latitude: lat,
                    longitude: lon,
                    altitude: alt,
                    q: [1.0, 0.0, 0.0, 0.0],
                    ..Default::default()
                })
            }
            // What a ground station asks first; fls sim serve announces itself as ArduCopter 4.5.7
            // (the drone's firmware) with the capabilities the offboard controller relies on.
            148 => MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
                capabilities: MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2
                    | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                    | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST,
                flight_sw_version: (4 << 24) | (5 << 16) | (7 << 8) | 255,
                ..Default::default()
            }),
            _ => return,
        };
        self.send(&msg);
    }

    fn set_mode(&mut self, custom_mode: u32) -> MavResult {
        let r = match custom_mode {
            MODE_GUIDED => self.vehicle.set_mode(FlightMode::Guided),
            MODE_LAND => self.vehicle.set_mode(FlightMode::Land),
            other => {
                self.statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("Mode change to {other} failed: not simulated"),
                );
                return MavResult::MAV_RESULT_DENIED;
            }
        };
        match r {
            Ok(()) => {
                self.last_custom_mode = custom_mode;
                MavResult::MAV_RESULT_ACCEPTED
            }
            Err(e) => {
                self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &format!("Mode change failed: {e}"));
                MavResult::MAV_RESULT_DENIED
            }
        }
    }

    // SET_MODE and SET_GPS_GLOBAL_ORIGIN are deprecated in MAVLink but still what ArduPilot and the
    // reference controller use; we answer them as ArduPilot does.
    #[allow(deprecated)]
    fn handle(&mut self, header: MavHeader, msg: MavMessage) {
        match msg {
            MavMessage::COMMAND_LONG(c) if c.target_system == SYSTEM_ID || c.target_system == 0 => {
                self.command(&c, header)
            }
            MavMessage::SET_MODE(m) if m.target_system == SYSTEM_ID => {
                let result = self.set_mode(m.custom_mode);
                self.event(
                    "set_mode",
                    serde_json::json!({ "custom_mode": m.custom_mode, "result": format!("{result:?}") }),
                );
            }
            MavMessage::REQUEST_DATA_STREAM(r) if r.target_system == SYSTEM_ID || r.target_system == 0 => {
                self.request_data_stream(r.req_stream_id as u8, r.req_message_rate, r.start_stop);
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(t)
                if t.coordinate_frame == MavFrame::MAV_FRAME_LOCAL_NED =>
            {
                let mask = t.type_mask.bits();
                let pos_ok = mask & 0b111 == 0;
                let vel = if mask & 0b111000 == 0 {
                    Vector3::new(t.vx, t.vy, t.vz).cast::<f64>()
                } else {
                    Vector3::zeros()
                };
                if pos_ok {
                    let sp = NedSetpoint {
                        position_m: Point3::new(t.x, t.y, t.z).cast::<f64>(),
                        velocity_mps: vel,
                    };
                    let _ = self.vehicle.send_setpoint(&sp);
                }
            }
            MavMessage::ODOMETRY(o)
                if o.frame_id == MavFrame::MAV_FRAME_LOCAL_FRD
                    && o.child_frame_id == MavFrame::MAV_FRAME_BODY_FRD =>
            {
                self.external_fix(Point3::new(o.x, o.y, o.z).cast::<f64>());
            }
            MavMessage::VISION_POSITION_ESTIMATE(v) => {
                self.external_fix(Point3::new(v.x, v.y, v.z).cast::<f64>())
            }
            MavMessage::PARAM_REQUEST_READ(p) => {
                let name = {
                    let end = p.param_id.iter().position(|&b| b == 0).unwrap_or(16);
                    String::from_utf8_lossy(&p.param_id[..end]).into_owned()
                };
                self.event("param_request_read", serde_json::json!({ "name": name, "index": p.param_index }));
                let params: Vec<(String, f64)> = self.vehicle_params();
                let found = if p.param_index >= 0 {
                    params.get(p.param_index as usize).map(|x| (p.param_index as usize, x))
                } else {
                    params.iter().enumerate().find(|(_, (n, _))| *n == name)
                };
                if let Some((i, (n, v))) = found {
                    self.param_value(n, *v, i, params.len());
                }
            }
            MavMessage::PARAM_REQUEST_LIST(_) => {
                // Queued and paced (see PARAM_LIST_RATE_HZ); a second request restarts the list.
                let n = self.vehicle_params().len();
                self.param_queue = (0..n).collect();
                self.next_param_s = self.now_s();
                self.event("param_request_list", serde_json::json!({ "count": n }));
            }
            MavMessage::SET_GPS_GLOBAL_ORIGIN(o) => {
                let result = self.set_origin(o.latitude, o.longitude, o.altitude);
                self.event(
                    "set_gps_global_origin",
                    serde_json::json!({ "latitude": o.latitude, "longitude": o.longitude, "altitude_mm": o.altitude, "result": result }),
                );
            }
            _ => {}
        }
    }

    fn vehicle_params(&self) -> Vec<(String, f64)> {
        self.config.sim.params.iter().map(|(n, v)| (n.to_string(), v)).collect()
    }

    fn param_value(&self, name: &str, value: f64, index: usize, count: usize) {
        let mut id = [0u8; 16];
        for (d, s) in id.iter_mut().zip(name.bytes()) {
            *d = s;
        }
        self.send(&MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value as f32,
            param_count: count.min(u16::MAX as usize) as u16,
            param_index: index.min(u16::MAX as usize) as u16,
            param_id: id.into(),
            // Each parameter's own type, as ArduPilot sends it (GCS_Param.cpp uses the AP_Param
            // type); the drone's file records them in its type column.
            param_type: match self.config.sim.params.mavlink_type(name) {
                Some(1) => MavParamType::MAV_PARAM_TYPE_UINT8,
                Some(2) => MavParamType::MAV_PARAM_TYPE_INT8,
                Some(4) => MavParamType::MAV_PARAM_TYPE_INT16,
                Some(6) => MavParamType::MAV_PARAM_TYPE_INT32,
                _ => MavParamType::MAV_PARAM_TYPE_REAL32,
            },
        }));
    }

    fn external_fix(&mut self, p: Point3<f64>) {
        if self.config.shm_path.is_none() || !p.coords.iter().all(|v| v.is_finite()) {
            return;
        }
        let mut s = lock(&self.shared);
        s.external_seen = true;
        s.external.push_back(p);
        // Fixes are consumed every physics step; never let a burst pile up.
        while s.external.len() > 4 {
            s.external.pop_front();
        }
    }

    fn command(&mut self, c: &COMMAND_LONG_DATA, from: MavHeader) {
        use MavResult::*;
        let result = match c.command {
            MavCmd::MAV_CMD_DO_SET_MODE => self.set_mode(c.param2 as u32),
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM
                if c.param1 >= 0.5 && self.home.is_none() && self.gps_stand_in_origin() =>
            {
                self.arm()
            }
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM if c.param1 >= 0.5 && self.home.is_none() => {
                // What SITL answered with no origin (AP_Arming's AHRS check).
                self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, "Arm: AHRS: waiting for home");
                MAV_RESULT_FAILED
            }
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM if c.param1 >= 0.5 => self.arm(),
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => match self.vehicle.set_mode(FlightMode::Disarmed) {
                Ok(()) => MAV_RESULT_ACCEPTED,
                Err(e) => {
                    self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("Disarm: {}", reason(&e)));
                    MAV_RESULT_FAILED
                }
            },
            MavCmd::MAV_CMD_NAV_TAKEOFF => match self.vehicle.takeoff(f64::from(c.param7)) {
                Ok(()) => MAV_RESULT_ACCEPTED,
                Err(e) => {
                    self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &format!("Takeoff: {}", reason(&e)));
                    MAV_RESULT_FAILED
                }
            },
            MavCmd::MAV_CMD_NAV_LAND => match self.vehicle.set_mode(FlightMode::Land) {
                Ok(()) => {
                    self.last_custom_mode = MODE_LAND;
                    MAV_RESULT_ACCEPTED
                }
                Err(_) => MAV_RESULT_FAILED,
            },
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => {
                let id = c.param1 as u32;
                let interval = match c.param2 {
                    x if x < 0.0 => None,
                    0.0 => Some(0.5),
                    x => Some(f64::from(x) / 1e6),
                };
                match self.streams.iter_mut().find(|s| s.id == id) {
                    Some(s) => {
                        s.interval_s = interval.map(|i| i.max(0.002));
                        MAV_RESULT_ACCEPTED
                    }
                    None => MAV_RESULT_DENIED,
                }
            }
            // ArduPilot denies ids it cannot send (GCS_Common.cpp `handle_command_request_message`).
            MavCmd::MAV_CMD_REQUEST_MESSAGE if !REQUESTABLE.contains(&(c.param1 as u32)) => MAV_RESULT_DENIED,
            MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                self.send_message(c.param1 as u32);
                MAV_RESULT_ACCEPTED
            }
            MavCmd::MAV_CMD_DO_SET_HOME => self.set_home(c),
            _ => MAV_RESULT_UNSUPPORTED,
        };
        self.event(
            "command",
            serde_json::json!({
                "command": format!("{:?}", c.command),
                "params": [c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7],
                "from": [from.system_id, from.component_id],
                "result": format!("{result:?}"),
            }),
        );
        self.ack(c.command, result, from);
    }

    fn arm(&mut self) -> MavResult {
        match self.vehicle.arm() {
            Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
            Err(e) => {
                self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("Arm: {}", reason(&e)));
                MavResult::MAV_RESULT_FAILED
            }
        }
    }

    /// A bare ground station (no ODOMETRY, no origin) flying on the built-in position source:
    /// that source stands in for SITL's simulated GPS, and gives the EKF its origin and home at
    /// the first arming request once the EKF is aligned. (SITL with GPS would set them by itself
    /// some ten seconds after boot; we do it when asked, so that such a client can fly at once.)
    /// Returns whether it did.
    fn gps_stand_in_origin(&mut self) -> bool {
        let external = lock(&self.shared).external_seen;
        if external || self.origin.is_some() || !self.ekf_aligned() || !self.vehicle.estimate_healthy() {
            return false;
        }
        let (lat, lon, alt) = GPS_STAND_IN_LOCATION;
        self.origin = Some((lat, lon, alt));
        self.home = self.origin;
        self.event(
            "origin",
            serde_json::json!({ "origin": self.origin, "why": "the built-in position source (GPS stand-in), at the first arming request of a client that sent no ODOMETRY and no origin" }),
        );
        self.event("home", serde_json::json!({ "home": self.home, "why": "GPS stand-in" }));
        true
    }

    /// SET_GPS_GLOBAL_ORIGIN as ArduPilot takes it (GCS_Common.cpp `set_ekf_origin`,
    /// AP_NavEKF3.cpp `setOriginLLH`): dropped without an answer before the EKF has started or
    /// once an origin is set; otherwise the origin is set, announced by STATUSTEXT and confirmed by
    /// GPS_GLOBAL_ORIGIN. Returns what happened, for the event log.
    fn set_origin(&mut self, lat: i32, lon: i32, alt_mm: i32) -> &'static str {
        if lat == 0 && lon == 0 {
            return "dropped: zero location";
        }
        if !self.ekf_started() {
            return "dropped: EKF not started";
        }
        if self.origin.is_some() {
            self.statustext(MavSeverity::MAV_SEVERITY_WARNING, "EKF3: origin already set");
            return "dropped: origin already set";
        }
        self.origin = Some((lat, lon, alt_mm));
        self.statustext(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 origin set");
        self.statustext(MavSeverity::MAV_SEVERITY_INFO, &format!("Field Elevation Set: {}m", alt_mm / 1000));
        let unix_us = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_micros() as u64);
        self.send(&MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
            latitude: lat,
            longitude: lon,
            altitude: alt_mm,
            time_usec: unix_us,
        }));
        "set"
    }

    /// MAV_CMD_DO_SET_HOME as ArduCopter takes it (GCS_Common.cpp `handle_command_do_set_home`,
    /// ArduCopter/commands.cpp `Copter::set_home`): refused without an EKF origin; param1 = 1 (or a
    /// zero latitude and longitude) means "here", which needs a location. ArduCopter also accepts a
    /// given home while its AHRS has an origin but no location yet — and then `read_inertia`
    /// converts an all-zero location, which SITL turns into a panic ("Location cannot be (0, 0,
    /// 0)"). We accept it as well, but warn loudly.
    fn set_home(&mut self, c: &COMMAND_LONG_DATA) -> MavResult {
        let Some((_, _, origin_alt)) = self.origin else { return MavResult::MAV_RESULT_FAILED };
        let here = (c.param1 - 1.0).abs() < 1e-6 || (c.param5 == 0.0 && c.param6 == 0.0);
        if here {
            if !self.has_location() {
                return MavResult::MAV_RESULT_FAILED;
            }
            self.home = self.origin;
        } else {
            if c.param1 != 0.0 {
                return MavResult::MAV_RESULT_FAILED;
            }
            if !self.has_location() {
                self.home_warned = true;
                self.warn(
                    "home set while the EKF has an origin but no location: ArduCopter SITL panics here (Location cannot be (0, 0, 0))",
                );
            }
            self.home = Some(((c.param5 * 1e7) as i32, (c.param6 * 1e7) as i32, (c.param7 * 1000.0) as i32));
            let _ = origin_alt;
        }
        self.event("home", serde_json::json!({ "home": self.home }));
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// REQUEST_DATA_STREAM as ArduPilot takes it (GCS_Param.cpp `handle_request_data_stream`; the
    /// messages of each stream from GCS_MAVLink_Parameters.cpp): start_stop 0 stops, 1 sets the
    /// rate in Hz; MAV_DATA_STREAM_ALL sets every stream.
    fn request_data_stream(&mut self, stream_id: u8, rate_hz: u16, start_stop: u8) {
        let rate = match start_stop {
            0 => 0,
            1 => rate_hz,
            _ => return,
        };
        // MAV_DATA_STREAM_* ids: 0 ALL, 2 EXTENDED_STATUS, 6 POSITION, 10 EXTRA1, 12 EXTRA3.
        let ids: &[u32] = match stream_id {
            0 => &[1, 33, 32, 30, 147, 193],
            2 => &[1],
            6 => &[33, 32],
            10 => &[30],
            12 => &[147, 193],
            _ => &[],
        };
        for s in self.streams.iter_mut().filter(|s| ids.contains(&s.id)) {
            s.interval_s = (rate > 0).then(|| 1.0 / f64::from(rate));
        }
        self.event("request_data_stream", serde_json::json!({ "stream_id": stream_id, "rate_hz": rate }));
    }
}

/// ArduCopter's name of a custom mode number, for the event log.
fn copter_mode(custom_mode: u32) -> &'static str {
    match custom_mode {
        MODE_STABILIZE => "STABILIZE",
        MODE_GUIDED => "GUIDED",
        MODE_LAND => "LAND",
        _ => "OTHER",
    }
}

fn reason(e: &SimError) -> String {
    match e {
        SimError::CommandRejected { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}
