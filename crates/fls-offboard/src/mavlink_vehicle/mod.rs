//! [`MavlinkVehicle`]: the [`Vehicle`] trait over a MAVLink 2 link to ArduCopter (or `fls sim serve`).
//!
//! Threads: a reader that keeps the latest vehicle state (HEARTBEAT mode and armed flag,
//! LOCAL_POSITION_NED, ATTITUDE, SYS_STATUS, BATTERY_STATUS, EKF_STATUS_REPORT, GLOBAL_POSITION_INT,
//! STATUSTEXT, PARAM_VALUE, COMMAND_ACK); our HEARTBEAT at 1 Hz; and the localization forwarder,
//! which reads a [`PositionSource`] at 120 Hz on a monotonic schedule (handing it the newest
//! ATTITUDE first, [`PositionSource::observe_attitude`]) and sends each new valid estimate as
//! ODOMETRY (`crate::odometry`). Commands are sent from the caller's thread. Every frame in both directions
//! can go to a [`Tlog`].
//!
//! ArduPilot references: ExternalNav ODOMETRY must use `frame_id = MAV_FRAME_LOCAL_FRD` and
//! `child_frame_id = MAV_FRAME_BODY_FRD` with the velocity in the body frame
//! (<https://ardupilot.org/dev/docs/mavlink-odometry.html>; shared/reference/ardupilot/NOTES.md);
//! without GPS the EKF needs SET_GPS_GLOBAL_ORIGIN
//! (<https://ardupilot.org/dev/docs/mavlink-get-set-home-and-origin.html>); GUIDED targets are
//! SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_LOCAL_NED
//! (<https://ardupilot.org/dev/docs/copter-commands-in-guided-mode.html>); modes are ArduCopter's
//! custom-mode numbers in MAV_CMD_DO_SET_MODE (GUIDED 4, LAND 9,
//! <https://ardupilot.org/copter/docs/parameters.html#fltmode1>).

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

pub use fls_core::ardupilot::copter_mode_name;
use fls_core::vehicle::{FlightMode, LedCommand, NedSetpoint, Vehicle, VehicleState};
use fls_mavlink::ardupilot::*;
use fls_mavlink::MavHeader;
use nalgebra::{Point3, Vector3};

use crate::budget::{LinkPlan, PositionMessage};
use crate::led::Led;
use crate::link::{self, Address, Tlog};
mod error;
mod forwarder;
mod params;
mod threads;
mod truth;

pub use crate::odometry::{
    FcAttitude, PositionSample, PositionSource, ShmSource, ODOMETRY_QUALITY_VALID, ODOMETRY_RESET_GAP_S,
};
pub use error::MavlinkError;
use forwarder::odometry_loop;
pub use params::AppliedTuning;
pub(crate) use threads::sleep_until;
use threads::{heartbeat_loop, read_loop};
pub use truth::TruthStats;

// ArduPilot's vocabulary (modes, EKF flags, type masks) is fls-core's, shared with `fls sim
// serve`. With acceleration we keep yaw commanded (0, as the original controller does): NOTES.md
// lists 3072 for position + velocity + acceleration with yaw *ignored*, but then ArduCopter falls
// back to `WP_YAW_BEHAVIOR`, which is 2 (face the direction of travel) in the FLS's parameter file,
// and the FLS would turn towards every stroke.
pub use fls_core::ardupilot::{
    COPTER_MODE_GUIDED, COPTER_MODE_LAND, EKF_FLAGS_REQUIRED as EKF_HEALTHY_FLAGS,
    TYPE_MASK_POS_VEL_ACCEL_YAW, TYPE_MASK_POS_VEL_YAW,
};

/// Settings of the link. Times in seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkConfig {
    /// Our system id. Default 1: a companion computer shares its vehicle's system id (MAVLink
    /// "Components" docs).
    pub system_id: u8,
    /// Our component id. Default 191, MAV_COMP_ID_ONBOARD_COMPUTER.
    pub component_id: u8,
    /// ODOMETRY forwarding rate, Hz. Default 120, the localizer's rate (DESIGN §5).
    pub odometry_rate_hz: f64,
    /// FC silence after which every call fails, s. Default 2 (issue 5).
    pub heartbeat_timeout_s: f64,
    /// Wait for the first HEARTBEAT, s. Default 10.
    pub connect_timeout_s: f64,
    /// Wait for one COMMAND_ACK, s. Default 1.5.
    pub ack_timeout_s: f64,
    /// Attempts per command. Default 3.
    pub command_attempts: u32,
    /// Wait for a healthy EKF, s. Default 30 (SITL takes ≈ 7.5 s, NOTES.md).
    pub ekf_timeout_s: f64,
    /// Rate requested for LOCAL_POSITION_NED and ATTITUDE, Hz. Default 50.
    pub telemetry_rate_hz: f64,
    /// Rate requested for SIM_STATE (the true state a simulator sends), Hz; 0 turns it off.
    /// Default 50.
    pub truth_rate_hz: f64,
    /// The message that carries the positions. Default ODOMETRY.
    pub position_message: PositionMessage,
    /// Bytes a second the position stream may use (`None`: no limit). Default `None`.
    pub position_budget_bps: Option<f64>,
    /// EKF origin sent with SET_GPS_GLOBAL_ORIGIN: latitude, longitude (degrees), altitude (m).
    /// Default [`fls_core::vehicle::DEFAULT_EKF_ORIGIN`].
    pub origin: (f64, f64, f64),
    /// The instant the vehicle clock ([`VehicleState::time_s`]) reads 0. Default `None`: when the
    /// link opens. Several vehicles flown together (`crate::fleet::fly_together`) share one, so a
    /// time means the same moment on all of them.
    pub epoch: Option<Instant>,
}

impl LinkConfig {
    /// This configuration with the streams of `plan` (the link budget's choice).
    pub fn with_plan(mut self, plan: &LinkPlan) -> Self {
        self.telemetry_rate_hz = plan.telemetry_rate_hz;
        self.truth_rate_hz = plan.truth_rate_hz;
        if let Some(m) = plan.position {
            self.position_message = m;
            self.odometry_rate_hz = plan.position_rate_hz;
        }
        self.position_budget_bps = plan.position_budget_bps;
        self
    }
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self {
            system_id: 1,
            component_id: 191,
            odometry_rate_hz: 120.0,
            heartbeat_timeout_s: 2.0,
            connect_timeout_s: 10.0,
            ack_timeout_s: 1.5,
            command_attempts: 3,
            ekf_timeout_s: 30.0,
            telemetry_rate_hz: fls_core::ardupilot::TELEMETRY_RATE_HZ,
            truth_rate_hz: fls_core::ardupilot::TELEMETRY_RATE_HZ,
            position_message: PositionMessage::Odometry,
            position_budget_bps: None,
            origin: fls_core::vehicle::DEFAULT_EKF_ORIGIN,
            epoch: None,
        }
    }
}

/// The latest state the reader has seen.
#[derive(Debug, Default)]
pub(crate) struct Telemetry {
    fc: Option<(u8, u8)>,
    last_heartbeat: Option<Instant>,
    custom_mode: u32,
    armed: bool,
    position_ned_m: Point3<f64>,
    velocity_ned_mps: Vector3<f64>,
    last_local_position: Option<Instant>,
    pub(crate) rpy_rad: Vector3<f64>,
    pub(crate) last_attitude: Option<Instant>,
    battery_v: Option<f64>,
    ekf_flags: u16,
    /// Whether an EKF_STATUS_REPORT arrived at all.
    ekf_reported: bool,
    /// GLOBAL_POSITION_INT's latitude: 0 while the AHRS has no location.
    global_lat_e7: i32,
    /// Whether GLOBAL_POSITION_INT arrived at all.
    global_seen: bool,
    /// GPS_GLOBAL_ORIGIN's latitude: the FC's confirmation that its EKF took the origin.
    origin_lat_e7: Option<i32>,
    params: HashMap<String, f32>,
    acks: Vec<(u32, MavResult)>,
    statustext: Vec<String>,
    /// When the forwarder last sent a valid position.
    pub(crate) last_position_sent: Option<Instant>,
    /// The latest SIM_STATE (the endpoint's true location), when it sends one.
    sim_state: Option<truth::TruthFix>,
    /// Frames received, for tests.
    frames_received: u64,
}

/// Sends frames with our header and sequence numbers, logging each.
pub(crate) struct Outbox {
    writer: Mutex<(Box<dyn std::io::Write + Send>, u8)>,
    tlog: Option<Arc<Tlog>>,
    system_id: u8,
    component_id: u8,
}

impl Outbox {
    pub(crate) fn send(&self, name: &'static str, msg: &MavMessage) -> Result<(), MavlinkError> {
        let mut w = self.writer.lock().map_err(|_| MavlinkError::Send {
            message: name,
            source: std::io::Error::other("writer lock poisoned"),
        })?;
        let header = MavHeader {
            system_id: u32::from(self.system_id),
            component_id: self.component_id,
            sequence: w.1,
        };
        w.1 = w.1.wrapping_add(1);
        let bytes = link::encode(header, msg);
        w.0.write_all(&bytes).map_err(|source| MavlinkError::Send { message: name, source })?;
        if let Some(t) = &self.tlog {
            t.record(&bytes);
        }
        Ok(())
    }
}

/// The vehicle over MAVLink. [`MavlinkVehicle::connect`], then [`MavlinkVehicle::prepare`], then fly
/// it with the mission runner.
pub struct MavlinkVehicle {
    config: LinkConfig,
    start: Instant,
    telemetry: Arc<Mutex<Telemetry>>,
    outbox: Arc<Outbox>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
    led: Box<dyn Led>,
    has_source: bool,
    /// Set when the mission found the source lying: the forwarder sends nothing more.
    source_cut: Arc<AtomicBool>,
    battery_cells: u32,
    tlog: Option<Arc<Tlog>>,
    truth: truth::TrueTrack,
}

impl std::fmt::Debug for MavlinkVehicle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MavlinkVehicle").field("config", &self.config).finish_non_exhaustive()
    }
}

pub(crate) fn lock(t: &Mutex<Telemetry>) -> std::sync::MutexGuard<'_, Telemetry> {
    // A panicking reader thread cannot leave the telemetry half-written in a way that matters here.
    t.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn text_of(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

pub(crate) fn param_id(name: &str) -> [u8; 16] {
    let mut id = [0u8; 16];
    for (d, s) in id.iter_mut().zip(name.bytes()) {
        *d = s;
    }
    id
}

impl MavlinkVehicle {
    /// Opens the link and starts the reader, heartbeat and (with a source) ODOMETRY threads.
    ///
    /// # Errors
    /// [`MavlinkError::Link`] when the transport cannot be opened.
    pub fn connect(
        address: &Address,
        config: LinkConfig,
        source: Option<Box<dyn PositionSource>>,
        led: Box<dyn Led>,
        tlog: Option<Tlog>,
    ) -> Result<Self, MavlinkError> {
        let stop = Arc::new(AtomicBool::new(false));
        let transport = link::open(address, stop.clone())?;
        Ok(Self::with_transport(transport, config, source, led, tlog, stop))
    }

    /// Like [`MavlinkVehicle::connect`] over an already open transport (tests, benches).
    pub fn with_transport(
        transport: link::Transport,
        config: LinkConfig,
        source: Option<Box<dyn PositionSource>>,
        led: Box<dyn Led>,
        tlog: Option<Tlog>,
        stop: Arc<AtomicBool>,
    ) -> Self {
        let start = config.epoch.unwrap_or_else(Instant::now);
        let tlog = tlog.map(Arc::new);
        let telemetry = Arc::new(Mutex::new(Telemetry::default()));
        let outbox = Arc::new(Outbox {
            writer: Mutex::new((transport.writer, 0)),
            tlog: tlog.clone(),
            system_id: config.system_id,
            component_id: config.component_id,
        });
        let mut threads = Vec::new();
        {
            let (telemetry, tlog, stop) = (telemetry.clone(), tlog.clone(), stop.clone());
            let reader = transport.reader;
            threads.push(std::thread::spawn(move || read_loop(reader, &telemetry, tlog.as_deref(), &stop)));
        }
        {
            let (outbox, stop) = (outbox.clone(), stop.clone());
            threads.push(std::thread::spawn(move || heartbeat_loop(&outbox, &stop)));
        }
        let has_source = source.is_some();
        let source_cut = Arc::new(AtomicBool::new(false));
        if let Some(source) = source {
            let (outbox, telemetry, stop) = (outbox.clone(), telemetry.clone(), stop.clone());
            let cut = source_cut.clone();
            let stream = forwarder::PositionStream {
                rate_hz: config.odometry_rate_hz,
                message: config.position_message,
                budget_bps: config.position_budget_bps,
                cut,
            };
            threads.push(std::thread::spawn(move || {
                odometry_loop(source, stream, start, &outbox, &telemetry, &stop);
            }));
        }
        Self {
            config,
            start,
            telemetry,
            outbox,
            stop,
            threads,
            led,
            has_source,
            source_cut,
            battery_cells: 2,
            tlog,
            truth: Default::default(),
        }
    }

    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn fc(&self) -> (u8, u8) {
        lock(&self.telemetry).fc.unwrap_or((1, 1))
    }

    /// Fails when the flight controller has been silent for `heartbeat_timeout_s`.
    fn check_heartbeat(&self) -> Result<(), MavlinkError> {
        let t = lock(&self.telemetry);
        let age = t.last_heartbeat.map_or(self.start.elapsed(), |h| h.elapsed()).as_secs_f64();
        if age > self.config.heartbeat_timeout_s {
            return Err(MavlinkError::HeartbeatLost { seconds: age });
        }
        Ok(())
    }

    /// Whether a HEARTBEAT of the flight controller has come.
    pub fn heard_heartbeat(&self) -> bool {
        lock(&self.telemetry).last_heartbeat.is_some()
    }

    /// Frames received so far (any message).
    pub fn frames_received(&self) -> u64 {
        lock(&self.telemetry).frames_received
    }

    /// The STATUSTEXT messages received so far.
    pub fn statustexts(&self) -> Vec<String> {
        lock(&self.telemetry).statustext.clone()
    }

    /// How many state reads had the endpoint's true position (SIM_STATE: SITL, `fls sim serve`),
    /// and how many found it stale; all zero when the endpoint sends none (a real flight
    /// controller).
    pub fn truth_stats(&self) -> TruthStats {
        self.truth.stats()
    }

    /// Battery cells in use (from `OSD_CELL_COUNT` after [`MavlinkVehicle::prepare`], else 2).
    pub fn battery_cells(&self) -> u32 {
        self.battery_cells
    }

    /// Sends a COMMAND_LONG and waits for its COMMAND_ACK, retrying (with `confirmation` counting
    /// up, as the MAVLink command protocol asks) when none comes.
    ///
    /// # Errors
    /// [`MavlinkError::CommandRefused`], [`MavlinkError::NoAck`], [`MavlinkError::HeartbeatLost`].
    pub fn command(&self, name: &'static str, command: MavCmd, params: [f32; 7]) -> Result<(), MavlinkError> {
        let (sys, comp) = self.fc();
        for attempt in 0..self.config.command_attempts {
            self.check_heartbeat()?;
            lock(&self.telemetry).acks.retain(|(c, _)| *c != command as u32);
            let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                param1: params[0],
                param2: params[1],
                param3: params[2],
                param4: params[3],
                param5: params[4],
                param6: params[5],
                param7: params[6],
                command,
                target_system: sys,
                target_component: comp,
                confirmation: attempt.min(255) as u8,
            });
            self.outbox.send("COMMAND_LONG", &msg)?;
            let deadline = Instant::now() + Duration::from_secs_f64(self.config.ack_timeout_s);
            while Instant::now() < deadline {
                let found =
                    lock(&self.telemetry).acks.iter().find(|(c, _)| *c == command as u32).map(|a| a.1);
                match found {
                    Some(MavResult::MAV_RESULT_ACCEPTED) => return Ok(()),
                    Some(MavResult::MAV_RESULT_IN_PROGRESS) => {
                        lock(&self.telemetry).acks.retain(|(c, _)| *c != command as u32);
                    }
                    Some(other) => {
                        return Err(MavlinkError::CommandRefused {
                            command: name,
                            result: format!("{other:?}"),
                            statustext: lock(&self.telemetry).statustext.last().cloned(),
                        })
                    }
                    None => {}
                }
                std::thread::sleep(Duration::from_millis(2));
            }
        }
        Err(MavlinkError::NoAck { command: name, attempts: self.config.command_attempts })
    }

    /// The reference procedure before arming (DESIGN §5): wait for a heartbeat, request the
    /// streams, read `OSD_CELL_COUNT`, set the EKF origin once the EKF has started and wait until it
    /// is confirmed, then until the EKF is healthy and the FC has a location (see
    /// `wait_for_location`); home is left to ArduCopter, which sets it from its EKF position.
    ///
    /// # Errors
    /// [`MavlinkError::NoHeartbeat`], [`MavlinkError::EkfNotHealthy`], or a send error.
    pub fn prepare(&mut self) -> Result<(), MavlinkError> {
        self.prepare_interruptible(&AtomicBool::new(false))
    }

    /// [`MavlinkVehicle::prepare`] that gives up with [`MavlinkError::Interrupted`] as soon as
    /// `interrupt` reads true (Ctrl-C or SIGTERM while waiting for the EKF).
    ///
    /// # Errors
    /// As [`MavlinkVehicle::prepare`], and [`MavlinkError::Interrupted`].
    pub fn prepare_interruptible(&mut self, interrupt: &AtomicBool) -> Result<(), MavlinkError> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.config.connect_timeout_s);
        while lock(&self.telemetry).last_heartbeat.is_none() {
            if interrupt.load(Ordering::SeqCst) {
                return Err(MavlinkError::Interrupted);
            }
            if Instant::now() > deadline {
                return Err(MavlinkError::NoHeartbeat { seconds: self.config.connect_timeout_s });
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        // MAV_CMD_SET_MESSAGE_INTERVAL: param1 message id, param2 interval in µs
        // (<https://mavlink.io/en/messages/common.html#MAV_CMD_SET_MESSAGE_INTERVAL>).
        for (id, interval_us) in
            crate::budget::message_intervals(self.config.telemetry_rate_hz, self.config.truth_rate_hz)
        {
            // ArduPilot versions without the command fall back to their SRn_ rates; not fatal.
            let _ = self.command(
                "MAV_CMD_SET_MESSAGE_INTERVAL",
                MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
                [id as f32, interval_us, 0.0, 0.0, 0.0, 0.0, 0.0],
            );
        }
        if let Some(cells) = self.read_param_as("OSD_CELL_COUNT", 2.0) {
            if (1.0..=14.0).contains(&cells) {
                self.battery_cells = cells as u32;
            }
        }
        self.wait_for_location(interrupt)
    }

    /// The EKF part of the pre-arm sequence, in the order real ArduCopter needs it (found on
    /// ArduCopter SITL, docs/notes/sitl.md):
    ///
    /// 1. SYSTEM_TIME, then wait until the EKF has started and initialised (it reports, without
    ///    EKF_UNINITIALIZED): ArduPilot drops a SET_GPS_GLOBAL_ORIGIN that arrives before its EKF
    ///    cores exist, without any answer (GCS_Common.cpp `set_ekf_origin` → AP_NavEKF3.cpp
    ///    `setOriginLLH` returns false while `core` is null), and forgets one taken before the
    ///    filter initialises (`InitialiseFilter` clears `common_origin_valid`).
    /// 2. SET_GPS_GLOBAL_ORIGIN, repeated until the FC confirms it with GPS_GLOBAL_ORIGIN (sent when
    ///    the origin was taken, and on request while it holds one) — not until GLOBAL_POSITION_INT
    ///    shows a latitude, which also needs an aligned EKF.
    /// 3. Wait until the EKF is healthy, out of constant-position mode, *and* GLOBAL_POSITION_INT
    ///    shows a latitude: only then does the AHRS have a location.
    ///
    /// No MAV_CMD_DO_SET_HOME: ArduCopter sets home itself from its EKF position. A home set while
    /// the AHRS has an origin but no location is what crashed SITL (`Copter::read_inertia` converts
    /// an all-zero location: "Location cannot be (0, 0, 0)").
    fn wait_for_location(&mut self, interrupt: &AtomicBool) -> Result<(), MavlinkError> {
        let (lat, lon, alt) = self.config.origin;
        let unix_us = fls_core::clock::unix_us();
        self.outbox.send(
            "SYSTEM_TIME",
            &MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA { time_unix_usec: unix_us, time_boot_ms: 0 }),
        )?;
        let deadline = Instant::now() + Duration::from_secs_f64(self.config.ekf_timeout_s);
        let timeout = |t: &Telemetry| MavlinkError::EkfNotHealthy {
            seconds: self.config.ekf_timeout_s,
            flags: t.ekf_flags,
            want: EKF_HEALTHY_FLAGS,
        };
        // 1. The EKF has started (reports, and is past EKF_UNINITIALIZED).
        self.wait(interrupt, deadline, timeout, |t| {
            t.ekf_reported && t.ekf_flags & EkfStatusFlags::EKF_UNINITIALIZED.bits() == 0
        })?;
        // 2. The origin, until confirmed.
        let (sys, _) = self.fc();
        // SET_GPS_GLOBAL_ORIGIN is deprecated in MAVLink for MAV_CMD_DO_SET_GLOBAL_ORIGIN, but the
        // drone's ArduCopter 4.5.7 knows only the message.
        #[allow(deprecated)]
        let origin = MavMessage::SET_GPS_GLOBAL_ORIGIN(SET_GPS_GLOBAL_ORIGIN_DATA {
            latitude: (lat * 1e7) as i32,
            longitude: (lon * 1e7) as i32,
            altitude: (alt * 1000.0) as i32,
            target_system: sys,
            time_usec: unix_us,
        });
        let mut attempts = 0u32;
        let origin_deadline = Instant::now() + Duration::from_secs_f64(self.config.ekf_timeout_s);
        // Only a GPS_GLOBAL_ORIGIN from now on counts: one from before the EKF initialised may
        // describe an origin it has since forgotten.
        lock(&self.telemetry).origin_lat_e7 = None;
        // After each origin, ask for the FC's origin too (MAV_CMD_REQUEST_MESSAGE, GPS_GLOBAL_ORIGIN):
        // ArduPilot answers only while it holds one, so this also confirms an origin it already had
        // (a second flight without rebooting: "EKF3: origin already set", and no other answer).
        let (sys, comp) = self.fc();
        let ask_origin = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
            param1: 49.0,
            target_system: sys,
            target_component: comp,
            ..Default::default()
        });
        loop {
            if lock(&self.telemetry).origin_lat_e7.is_some() {
                break;
            }
            if interrupt.load(Ordering::SeqCst) {
                return Err(MavlinkError::Interrupted);
            }
            self.check_heartbeat()?;
            if Instant::now() > origin_deadline {
                return Err(MavlinkError::OriginNotSet {
                    seconds: self.config.ekf_timeout_s,
                    attempts,
                    flags: lock(&self.telemetry).ekf_flags,
                });
            }
            self.outbox.send("SET_GPS_GLOBAL_ORIGIN", &origin)?;
            std::thread::sleep(Duration::from_millis(50));
            self.outbox.send("COMMAND_LONG", &ask_origin)?;
            attempts += 1;
            let next = Instant::now() + Duration::from_millis(500);
            while Instant::now() < next && lock(&self.telemetry).origin_lat_e7.is_none() {
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        // 3. A healthy EKF that fuses a position, and a location.
        self.wait(interrupt, deadline, timeout, |t| {
            t.ekf_flags & EKF_HEALTHY_FLAGS == EKF_HEALTHY_FLAGS
                && t.ekf_flags
                    & (EkfStatusFlags::EKF_CONST_POS_MODE | EkfStatusFlags::EKF_UNINITIALIZED).bits()
                    == 0
                && t.global_seen
                && t.global_lat_e7 != 0
        })
    }

    /// Waits until `done` holds for the telemetry, failing with `timeout` at `deadline`, on a lost
    /// heartbeat, or when interrupted.
    fn wait(
        &self,
        interrupt: &AtomicBool,
        deadline: Instant,
        timeout: impl Fn(&Telemetry) -> MavlinkError,
        done: impl Fn(&Telemetry) -> bool,
    ) -> Result<(), MavlinkError> {
        loop {
            self.check_heartbeat()?;
            {
                let t = lock(&self.telemetry);
                if done(&t) {
                    return Ok(());
                }
                if Instant::now() > deadline {
                    return Err(timeout(&t));
                }
            }
            if interrupt.load(Ordering::SeqCst) {
                return Err(MavlinkError::Interrupted);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Stops the threads and flushes the MAVLink log.
    ///
    /// # Errors
    /// The log's write error.
    pub fn close(mut self) -> Result<(), MavlinkError> {
        self.shutdown();
        if let Some(t) = &self.tlog {
            t.flush()?;
        }
        Ok(())
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for MavlinkVehicle {
    fn drop(&mut self) {
        self.shutdown();
    }
}

impl Vehicle for MavlinkVehicle {
    type Error = MavlinkError;

    fn arm(&mut self) -> Result<(), MavlinkError> {
        // MAV_CMD_COMPONENT_ARM_DISARM, param1 = 1 arms.
        self.command(
            "MAV_CMD_COMPONENT_ARM_DISARM",
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    }

    fn set_mode(&mut self, mode: FlightMode) -> Result<(), MavlinkError> {
        let custom = match mode {
            FlightMode::Guided => COPTER_MODE_GUIDED,
            FlightMode::Land => COPTER_MODE_LAND,
            FlightMode::Disarmed => {
                return self.command(
                    "MAV_CMD_COMPONENT_ARM_DISARM",
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                    [0.0; 7],
                );
            }
            FlightMode::Other(name) => {
                return Err(MavlinkError::CommandRefused {
                    command: "MAV_CMD_DO_SET_MODE",
                    result: format!("mode {name} is not used by fls"),
                    statustext: None,
                })
            }
        };
        // MAV_CMD_DO_SET_MODE: param1 MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, param2 the custom mode.
        self.command(
            "MAV_CMD_DO_SET_MODE",
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, custom as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    }

    fn takeoff(&mut self, altitude_m: f64) -> Result<(), MavlinkError> {
        // MAV_CMD_NAV_TAKEOFF: param7 the altitude above home, m.
        self.command(
            "MAV_CMD_NAV_TAKEOFF",
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, altitude_m as f32],
        )
    }

    fn send_setpoint(&mut self, sp: &NedSetpoint) -> Result<(), MavlinkError> {
        self.check_heartbeat()?;
        if !sp.is_finite() {
            return Err(MavlinkError::NonFinite);
        }
        let (sys, comp) = self.fc();
        let (accel, mask) = match sp.acceleration_mps2 {
            Some(a) => (a.cast::<f32>(), TYPE_MASK_POS_VEL_ACCEL_YAW),
            None => (Default::default(), TYPE_MASK_POS_VEL_YAW),
        };
        let msg = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: (self.now_s() * 1000.0) as u32,
            x: sp.position_m.x as f32,
            y: sp.position_m.y as f32,
            z: sp.position_m.z as f32,
            vx: sp.velocity_mps.x as f32,
            vy: sp.velocity_mps.y as f32,
            vz: sp.velocity_mps.z as f32,
            afx: accel.x,
            afy: accel.y,
            afz: accel.z,
            yaw: 0.0,
            yaw_rate: 0.0,
            type_mask: PositionTargetTypemask::from_bits_truncate(mask),
            target_system: sys,
            target_component: comp,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        });
        self.outbox.send("SET_POSITION_TARGET_LOCAL_NED", &msg)
    }

    fn land(&mut self) -> Result<(), MavlinkError> {
        // MAV_CMD_NAV_LAND lands at the current position in GUIDED (ArduCopter switches to LAND).
        self.command("MAV_CMD_NAV_LAND", MavCmd::MAV_CMD_NAV_LAND, [0.0; 7])
    }

    fn set_led(&mut self, led: LedCommand) -> Result<(), MavlinkError> {
        Ok(self.led.set(led)?)
    }

    fn state(&mut self) -> Result<VehicleState, MavlinkError> {
        self.check_heartbeat()?;
        let now = Instant::now();
        let t = lock(&self.telemetry);
        let mode = match (t.armed, t.custom_mode) {
            (_, COPTER_MODE_GUIDED) => FlightMode::Guided,
            (true, COPTER_MODE_LAND) => FlightMode::Land,
            (false, _) => FlightMode::Disarmed,
            (true, m) => FlightMode::Other(copter_mode_name(m)),
        };
        let age = if self.has_source {
            t.last_position_sent.map(|s| (now - s).as_secs_f64())
        } else {
            let healthy = t.ekf_flags & EKF_HEALTHY_FLAGS == EKF_HEALTHY_FLAGS;
            t.last_local_position.filter(|_| healthy).map(|s| (now - s).as_secs_f64())
        };
        Ok(VehicleState {
            time_s: (now - self.start).as_secs_f64(),
            armed: t.armed,
            mode,
            position_ned_m: t.position_ned_m,
            velocity_ned_mps: t.velocity_ned_mps,
            true_position_ned_m: self.truth.position(t.sim_state.as_ref(), t.position_ned_m, t.armed, now),
            battery_v: t.battery_v.unwrap_or(f64::NAN),
            battery_cells: self.battery_cells,
            position_estimate_age_s: age,
            // ArduCopter disarms itself after touchdown in LAND (LAND_DISARM), so disarmed is down.
            landed: !t.armed,
        })
    }

    fn distrust_position_source(&mut self) {
        self.source_cut.store(true, Ordering::SeqCst);
    }

    fn wait_until(&mut self, time_s: f64) -> Result<(), MavlinkError> {
        if time_s.is_finite() {
            let due = self.start + Duration::from_secs_f64(time_s.max(0.0));
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        Ok(())
    }
}
