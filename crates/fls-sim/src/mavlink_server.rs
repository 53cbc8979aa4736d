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
use mavlink::ardupilotmega::*;
use mavlink::peek_reader::PeekReader;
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
/// EKF_STATUS_REPORT flags: what SITL reports healthy on ExternalNav (NOTES.md), before any fix,
/// and with only attitude.
const EKF_FLAGS_HEALTHY: u16 = 0x033f;
const EKF_FLAGS_UNINITIALIZED: u16 = 0x0400;
const EKF_FLAGS_ATTITUDE_ONLY: u16 = 0x0001;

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
        let mut state = Serve::new(vehicle, shared, self.config, client.clone());
        let mut next_id = 0u64;
        while !stop.load(Ordering::SeqCst) {
            if let Ok((stream, _)) = self.listener.accept() {
                next_id += 1;
                accept(stream, next_id, &client, tx.clone());
            }
            state.step(&rx)?;
            std::thread::sleep(Duration::from_micros(500));
        }
        state.write_vicon()?;
        Ok(())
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
        let mut r = PeekReader::new(reader);
        loop {
            match mavlink::read_v2_msg::<MavMessage, _>(&mut r) {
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
        }
    }

    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn send(&self, msg: &MavMessage) {
        let mut c = lock(&self.client);
        let Some(client) = c.as_mut() else { return };
        let header = MavHeader { system_id: SYSTEM_ID, component_id: COMPONENT_ID, sequence: client.seq };
        client.seq = client.seq.wrapping_add(1);
        let mut buf = Vec::with_capacity(64);
        let _ = mavlink::write_v2_msg(&mut buf, header, msg);
        if client.stream.write_all(&buf).is_err() {
            *c = None;
        }
    }

    fn statustext(&self, severity: MavSeverity, text: &str) {
        let mut t = [0u8; 50];
        for (d, s) in t.iter_mut().zip(text.bytes()) {
            *d = s;
        }
        self.send(&MavMessage::STATUSTEXT(STATUSTEXT_DATA { severity, text: t }));
    }

    fn ack(&self, command: MavCmd, result: MavResult) {
        self.send(&MavMessage::COMMAND_ACK(COMMAND_ACK_DATA { command, result }));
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
        if self.vehicle.estimate_healthy() {
            EKF_FLAGS_HEALTHY
        } else if lock(&self.shared).external_seen || self.vehicle.time_s() > 1.0 {
            EKF_FLAGS_ATTITUDE_ONLY
        } else {
            EKF_FLAGS_UNINITIALIZED
        }
    }

    fn telemetry(&mut self, now: f64) {
        if now >= self.next_heartbeat_s {
            self.next_heartbeat_s += 1.0;
            let armed = self.vehicle.state().is_ok_and(|s| s.armed);
            let custom_mode = self.custom_mode();
            let mut base =
                MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
            if custom_mode == MODE_GUIDED {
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
            193 => MavMessage::EKF_STATUS_REPORT(EKF_STATUS_REPORT_DATA {
                flags: EkfStatusFlags::from_bits_truncate(self.ekf_flags()),
                velocity_variance: 0.01,
                pos_horiz_variance: 0.01,
                pos_vert_variance: 0.01,
                ..Default::default()
            }),
            33 => {
                let Some((lat, lon, alt)) = self.origin else { return };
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

    fn handle(&mut self, _header: MavHeader, msg: MavMessage) {
        match msg {
            MavMessage::COMMAND_LONG(c) if c.target_system == SYSTEM_ID || c.target_system == 0 => {
                self.command(&c)
            }
            MavMessage::SET_MODE(m) if m.target_system == SYSTEM_ID => {
                self.set_mode(m.custom_mode);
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
                let params = self.vehicle_params();
                for (i, (n, v)) in params.iter().enumerate() {
                    self.param_value(n, *v, i, params.len());
                }
            }
            MavMessage::SET_GPS_GLOBAL_ORIGIN(o) => {
                let first = self.origin.is_none();
                self.origin = Some((o.latitude, o.longitude, o.altitude));
                self.send(&MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
                    latitude: o.latitude,
                    longitude: o.longitude,
                    altitude: o.altitude,
                }));
                if first {
                    self.statustext(
                        MavSeverity::MAV_SEVERITY_INFO,
                        &format!("Field Elevation Set: {}m", o.altitude / 1000),
                    );
                }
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
            param_id: id,
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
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

    fn command(&mut self, c: &COMMAND_LONG_DATA) {
        use MavResult::*;
        let result = match c.command {
            MavCmd::MAV_CMD_DO_SET_MODE => self.set_mode(c.param2 as u32),
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                let r = if c.param1 >= 0.5 {
                    self.vehicle.arm()
                } else {
                    self.vehicle.set_mode(FlightMode::Disarmed)
                };
                match r {
                    Ok(()) => MAV_RESULT_ACCEPTED,
                    Err(e) => {
                        self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("Arm: {}", reason(&e)));
                        MAV_RESULT_FAILED
                    }
                }
            }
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
            MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                self.send_message(c.param1 as u32);
                MAV_RESULT_ACCEPTED
            }
            MavCmd::MAV_CMD_DO_SET_HOME => MAV_RESULT_ACCEPTED,
            _ => MAV_RESULT_UNSUPPORTED,
        };
        self.ack(c.command, result);
    }
}

fn reason(e: &SimError) -> String {
    match e {
        SimError::CommandRejected { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}
