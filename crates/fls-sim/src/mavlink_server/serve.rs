//! The autopilot's side of one simulated flight: state, telemetry, and the answers to every
//! message (see the module docs of [`super`]).

use std::collections::VecDeque;
use std::io::Write;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use fls_core::flight_log::{ViconFrame, ViconLog};
use fls_core::frames::{letter_from_ned, localizer_record_from_ned, DEFAULT_TAKEOFF_ALTITUDE_M};
use fls_core::shm::LocalizerRecord;
use fls_core::vehicle::{copter_mode_name, FlightMode, NedSetpoint, Vehicle};
use fls_mavlink::ardupilot::*;
use fls_mavlink::MavHeader;
use nalgebra::{Point3, Vector3};

use super::ekf::{EkfModel, Said, WARNING_PREFIX};
use super::events::EventLog;
use super::{
    gps_stand_in_location, lock, Client, Inbox, ServerConfig, ServerError, SourceShared, COMPONENT_ID,
    MODE_GUIDED, MODE_LAND, MODE_STABILIZE, PARAM_LIST_RATE_HZ, REQUESTABLE, SYSTEM_ID,
};
use crate::flight_controller::STABILIZE;
use crate::{SimError, SimVehicle};

mod fence;
mod status;
mod telemetry;

/// A stream of one message id: interval and next due time (s since start).
#[derive(Debug, Clone, Copy)]
struct Stream {
    id: u32,
    interval_s: Option<f64>,
    next_s: f64,
}

pub(super) struct Serve {
    vehicle: SimVehicle,
    shared: Arc<Mutex<SourceShared>>,
    pub(super) config: ServerConfig,
    client: Arc<Mutex<Option<Client>>>,
    start: Instant,
    streams: Vec<Stream>,
    next_heartbeat_s: f64,
    last_custom_mode: u32,
    ekf: EkfModel,
    shm: Option<fls_core::shm::RecordWriter>,
    next_blackout_write_s: f64,
    vicon: Vec<ViconFrame>,
    next_vicon_s: f64,
    /// How the simulation keeps up with the wall clock (stalls, a loaded CPU).
    pub(super) pace: Pace,
    next_vicon_write_s: f64,
    battery_warned: bool,
    /// Energy drawn from the pack since start, Wh (BATTERY_STATUS `energy_consumed`).
    consumed_wh: f64,
    last_energy_s: f64,
    pub(super) event_error: Option<ServerError>,
    statustext_id: u16,
    /// The parameters in the order PARAM_VALUE indexes them, named and scaled for
    /// [`ServerConfig::firmware`] (PARAM_SET changes their values).
    params: Vec<(String, f64)>,
    /// Each served parameter's name in the parameter file (`config.sim.params`), by index.
    file_names: Vec<String>,
    param_queue: VecDeque<usize>,
    next_param_s: f64,
    pub(super) events: Option<EventLog>,
    last_armed: bool,
    last_mode: u32,
    /// The geofence's breaches (`serve/fence.rs`).
    fence: crate::flight_controller::fence::Fence,
    /// Home for the fence, NED: where the estimate was at arming (ArduCopter resets home then).
    fence_home_ned: Option<Point3<f64>>,
    next_fence_s: f64,
}

impl Serve {
    pub(super) fn new(
        vehicle: SimVehicle,
        shared: Arc<Mutex<SourceShared>>,
        config: ServerConfig,
        client: Arc<Mutex<Option<Client>>>,
    ) -> Self {
        let s = |id: u32, hz: f64| Stream { id, interval_s: Some(1.0 / hz), next_s: 0.0 };
        let ekf = EkfModel::new(config.ekf_start_s);
        let (params, file_names, unconverted) = served_params(&config);
        let mut serve = Self {
            vehicle,
            shared,
            config,
            client,
            start: Instant::now(),
            // SIM_STATE (108) and EXTENDED_SYS_STATE (245): off until asked for, as on SITL.
            streams: vec![
                s(32, 10.0),
                s(30, 10.0),
                s(1, 2.0),
                s(147, 2.0),
                s(193, 2.0),
                s(33, 4.0),
                Stream { id: 108, interval_s: None, next_s: 0.0 },
                Stream { id: 245, interval_s: None, next_s: 0.0 },
            ],
            next_heartbeat_s: 0.0,
            last_custom_mode: MODE_STABILIZE,
            ekf,
            shm: None,
            next_blackout_write_s: 0.0,
            vicon: Vec::new(),
            next_vicon_s: 0.0,
            pace: Pace::default(),
            next_vicon_write_s: 1.0,
            battery_warned: false,
            consumed_wh: 0.0,
            last_energy_s: 0.0,
            event_error: None,
            statustext_id: 0,
            params,
            file_names,
            param_queue: VecDeque::new(),
            next_param_s: 0.0,
            events: None,
            last_armed: false,
            last_mode: MODE_STABILIZE,
            fence: Default::default(),
            fence_home_ned: None,
            next_fence_s: 0.0,
        };
        for (name, why) in unconverted {
            let firmware = serve.config.firmware.to_string();
            serve.event(
                "param_not_respelled",
                serde_json::json!({ "name": name, "firmware": firmware, "why": why }),
            );
        }
        serve
    }

    /// Appends to the event log (a write error is kept for [`Serve::step`] to report).
    pub(super) fn event(&mut self, event: &str, fields: serde_json::Value) {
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
        let _ = fls_mavlink::write_v2_msg(&mut buf, header, msg);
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
            STABILIZE => self.last_custom_mode = MODE_STABILIZE,
            // ArduCopter stays in its mode when it disarms; so does the heartbeat.
            FlightMode::Disarmed | FlightMode::Other(_) => {}
        }
        self.last_custom_mode
    }

    pub(super) fn step(&mut self, inbox: &Inbox) -> Result<(), ServerError> {
        while let Ok((id, header, msg)) = inbox.try_recv() {
            if lock(&self.client).as_ref().is_some_and(|c| c.id == id) {
                self.handle(header, msg);
            }
        }
        let now = self.now_s();
        if let Some(text) = self.pace.step(now) {
            self.event(
                "overrun",
                serde_json::json!({ "behind_s": self.pace.last_gap_s, "overruns": self.pace.overruns }),
            );
            self.warn(&text);
        }
        // The physics catches up in its fixed steps, never one large one.
        self.vehicle.run_until(now);
        self.localizer_output(now)?;
        self.telemetry(now);
        self.send_queued_params(now);
        let fusing = self.fusing();
        let mut said = Vec::new();
        self.ekf.step(now, fusing, &mut said);
        self.say(said);
        self.fence_step(now);
        self.log_state_changes();
        if let Some(e) = self.event_error.take() {
            return Err(e);
        }
        if now >= self.next_vicon_s {
            self.next_vicon_s = now + 0.01;
            let p = letter_from_ned(&self.vehicle.truth().position_ned_m, DEFAULT_TAKEOFF_ALTITUDE_M);
            let unix = fls_core::clock::unix_s();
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
                serde_json::json!({ "from": copter_mode_name(self.last_mode), "to": copter_mode_name(mode) }),
            );
            self.last_mode = mode;
        }
    }

    /// Sends the queued PARAM_VALUEs that are due (PARAM_LIST_RATE_HZ).
    fn send_queued_params(&mut self, now: f64) {
        if self.param_queue.is_empty() {
            return;
        }
        while now >= self.next_param_s {
            let Some(i) = self.param_queue.pop_front() else { break };
            self.param_value(i);
            self.next_param_s += 1.0 / PARAM_LIST_RATE_HZ;
        }
        if self.param_queue.is_empty() {
            self.event("param_list_sent", serde_json::json!({ "count": self.params.len() }));
        }
    }

    pub(super) fn write_vicon(&self) -> Result<(), ServerError> {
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
        let Some(path) = &self.config.shm_path else { return Ok(()) };
        let writer = self.shm.get_or_insert_with(|| fls_core::shm::RecordWriter::new(path));
        writer.write(rec).map_err(|source| ServerError::Io { path: path.clone(), source })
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

    fn set_mode(&mut self, custom_mode: u32) -> MavResult {
        let r = match custom_mode {
            MODE_GUIDED => self.vehicle.set_mode(FlightMode::Guided),
            MODE_LAND => self.vehicle.set_mode(FlightMode::Land),
            MODE_STABILIZE => self.vehicle.set_mode(STABILIZE),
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
                use fls_core::ardupilot::{
                    TYPE_MASK_IGNORE_ACCELERATION, TYPE_MASK_IGNORE_POSITION, TYPE_MASK_IGNORE_VELOCITY,
                };
                let mask = t.type_mask.bits();
                let pos_ok = mask & TYPE_MASK_IGNORE_POSITION == 0;
                let vel = if mask & TYPE_MASK_IGNORE_VELOCITY == 0 {
                    Vector3::new(t.vx, t.vy, t.vz).cast::<f64>()
                } else {
                    Vector3::zeros()
                };
                // Bits 6–8 clear: the acceleration is a feed-forward (bit 9, "force", is not
                // supported by ArduCopter either and is ignored).
                let accel = (mask & TYPE_MASK_IGNORE_ACCELERATION == 0)
                    .then(|| Vector3::new(t.afx, t.afy, t.afz).cast::<f64>());
                if pos_ok {
                    let sp = NedSetpoint {
                        position_m: Point3::new(t.x, t.y, t.z).cast::<f64>(),
                        velocity_mps: vel,
                        acceleration_mps2: accel,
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
                let name = param_name(&p.param_id[..]);
                self.event("param_request_read", serde_json::json!({ "name": name, "index": p.param_index }));
                let found = if p.param_index >= 0 {
                    usize::try_from(p.param_index).ok().filter(|&i| i < self.params.len())
                } else {
                    self.params.iter().position(|(n, _)| *n == name)
                };
                if let Some(i) = found {
                    self.param_value(i);
                }
            }
            MavMessage::PARAM_SET(p) => {
                self.param_set(&param_name(&p.param_id[..]), f64::from(p.param_value))
            }
            MavMessage::PARAM_REQUEST_LIST(_) => {
                // Queued and paced (see PARAM_LIST_RATE_HZ); a second request restarts the list.
                let n = self.params.len();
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

    /// PARAM_SET, as ArduCopter answers it (`GCS_Param.cpp`): an unknown name or a non-finite
    /// value is ignored; otherwise the value (rounded for an integer parameter) is taken at once by
    /// the flight controller and echoed as PARAM_VALUE. A value the controller cannot fly with is
    /// refused: the old value is echoed, with a STATUSTEXT saying why.
    fn param_set(&mut self, name: &str, value: f64) {
        let Some(i) = self.params.iter().position(|(n, _)| n == name).filter(|_| value.is_finite()) else {
            self.event("param_set", serde_json::json!({ "name": name, "value": value, "result": "ignored" }));
            return;
        };
        let value = match self.param_type(i) {
            Some(1..=8) => value.round(),
            _ => f64::from(value as f32),
        };
        let old = self.params[i].1;
        let file_name = self.file_names[i].clone();
        let mut params = self.config.sim.params.clone();
        let result = match fls_core::params::convert(name, &file_name, value) {
            Err(e) => Err(e.to_string()),
            Ok(file_value) => {
                params.set(&file_name, file_value);
                self.vehicle.retune(&params).map_err(|e| e.to_string())
            }
        };
        let result = match result {
            Ok(()) => {
                self.params[i].1 = value;
                self.config.sim.params = params;
                "accepted".to_string()
            }
            Err(e) => {
                self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &format!("{name} {value} refused: {e}"));
                format!("refused: {e}")
            }
        };
        self.event(
            "param_set",
            serde_json::json!({ "name": name, "value": value, "old": old, "result": result }),
        );
        self.param_value(i);
    }

    /// The MAV_PARAM_TYPE of served parameter `index`: the file's type column when the firmware
    /// keeps the file's name or only renamed it; a rescaled parameter is a float (ArduPilot's 4.7
    /// renames to SI units made them so), as is one without a type.
    fn param_type(&self, index: usize) -> Option<u8> {
        let (served, file) = (self.params.get(index)?.0.as_str(), self.file_names.get(index)?.as_str());
        let plain = served == file
            || fls_core::params::rename_of(file)
                .is_some_and(|r| r.conversion == fls_core::params::Conversion::Scale(1.0));
        if plain {
            self.config.sim.params.mavlink_type(file)
        } else {
            None
        }
    }

    /// PARAM_VALUE of parameter `index` (of [`Serve::params`]).
    fn param_value(&self, index: usize) {
        let Some((name, value)) = self.params.get(index) else { return };
        let (name, value, count) = (name.as_str(), *value, self.params.len());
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
            param_type: match self.param_type(index) {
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
        let mut after_ack: Vec<u32> = Vec::new();
        let result = match c.command {
            MavCmd::MAV_CMD_DO_SET_MODE => self.set_mode(c.param2 as u32),
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM if c.param1 >= 0.5 => {
                let armed = self.vehicle.state().is_ok_and(|s| s.armed);
                if !armed && !matches!(self.custom_mode(), MODE_STABILIZE | MODE_GUIDED) {
                    // ArduCopter arms in the modes that allow it (`Mode::allows_arming`): of ours,
                    // STABILIZE and GUIDED, not LAND (AP_Arming_Copter `mandatory_checks`).
                    self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, "Arm: Mode not armable");
                    MAV_RESULT_FAILED
                } else if self.ekf.home().is_none() && !self.gps_stand_in() {
                    // What SITL answered with no origin (AP_Arming's AHRS check).
                    self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, "Arm: AHRS: waiting for home");
                    MAV_RESULT_FAILED
                } else if let Err(why) = self.fence_pre_arm() {
                    self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("Arm: {why}"));
                    MAV_RESULT_FAILED
                } else {
                    self.arm()
                }
            }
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
            // GCS_Common.cpp `handle_command_get_home_position`: FAILED until there is a home,
            // then HOME_POSITION and GPS_GLOBAL_ORIGIN.
            MavCmd::MAV_CMD_GET_HOME_POSITION if self.ekf.home().is_none() => MAV_RESULT_FAILED,
            MavCmd::MAV_CMD_GET_HOME_POSITION => {
                // Queued, so they follow the COMMAND_ACK as ArduPilot's stream loop sends them.
                after_ack = vec![242, 49];
                MAV_RESULT_ACCEPTED
            }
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
        for id in after_ack {
            self.send_message(id);
        }
    }

    /// Whether the vehicle has fresh position fixes, and whether any came by ExternalNav.
    fn fixes(&self) -> (bool, bool) {
        (self.vehicle.estimate_healthy(), lock(&self.shared).external_seen)
    }

    /// Whether the EKF fuses a position now.
    fn fusing(&self) -> bool {
        let (fresh, external) = self.fixes();
        self.ekf.fusing(self.now_s(), fresh, external)
    }

    /// Sends and logs what the EKF model said.
    fn say(&mut self, said: Vec<Said>) {
        for s in said {
            match s {
                Said::Text(severity, text) => self.statustext(severity, &text),
                Said::Event(kind, fields) => self.event(kind, fields),
                Said::Warning(text) => self.warn(&text),
            }
        }
    }

    /// [`EkfModel::gps_stand_in`] at an arming request.
    fn gps_stand_in(&mut self) -> bool {
        let (fresh, external) = self.fixes();
        let mut said = Vec::new();
        let done = self.ekf.gps_stand_in(self.now_s(), fresh, external, gps_stand_in_location(), &mut said);
        self.say(said);
        done
    }

    /// SET_GPS_GLOBAL_ORIGIN ([`EkfModel::set_origin`]); a taken origin is confirmed with
    /// GPS_GLOBAL_ORIGIN, as ArduPilot does (`send_message(MSG_ORIGIN)`).
    fn set_origin(&mut self, lat: i32, lon: i32, alt_mm: i32) -> &'static str {
        let mut said = Vec::new();
        let result = self.ekf.set_origin(self.now_s(), (lat, lon, alt_mm), &mut said);
        self.say(said);
        if result == "set" {
            self.send_message(49);
        }
        result
    }

    /// MAV_CMD_DO_SET_HOME ([`EkfModel::set_home`]): param1 = 1, or a zero latitude and
    /// longitude, means "here"; otherwise param1 must be 0 and param5–7 are the home.
    fn set_home(&mut self, c: &COMMAND_LONG_DATA) -> MavResult {
        let here = (c.param1 - 1.0).abs() < 1e-6 || (c.param5 == 0.0 && c.param6 == 0.0);
        if !here && c.param1 != 0.0 {
            return MavResult::MAV_RESULT_FAILED;
        }
        let given = ((c.param5 * 1e7) as i32, (c.param6 * 1e7) as i32, (c.param7 * 1000.0) as i32);
        let mut said = Vec::new();
        let result = self.ekf.set_home(self.now_s(), here, given, &mut said);
        self.say(said);
        result
    }

    fn arm(&mut self) -> MavResult {
        match self.vehicle.arm() {
            Ok(()) => {
                self.fence_armed();
                MavResult::MAV_RESULT_ACCEPTED
            }
            Err(e) => {
                self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("Arm: {}", reason(&e)));
                MavResult::MAV_RESULT_FAILED
            }
        }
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

fn reason(e: &SimError) -> String {
    match e {
        SimError::CommandRejected { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}

/// The parameter file's parameters as firmware `config.firmware` names and scales them, each with
/// its name in the file, and the ones that keep the file's name because their value cannot be
/// carried over (a redefined parameter, `ARMING_CHECK` → `ARMING_SKIPCHK`), with the reason.
#[allow(clippy::type_complexity)]
fn served_params(config: &ServerConfig) -> (Vec<(String, f64)>, Vec<String>, Vec<(String, String)>) {
    let mut served = Vec::new();
    let mut file_names = Vec::new();
    let mut unconverted = Vec::new();
    for (name, value) in config.sim.params.iter() {
        let want = fls_core::params::name_for(name, config.firmware);
        let (served_name, served_value) = match fls_core::params::convert(name, want, value) {
            Ok(v) => (want, v),
            Err(e) => {
                unconverted.push((name.to_string(), e.to_string()));
                (name, value)
            }
        };
        served.push((served_name.to_string(), served_value));
        file_names.push(name.to_string());
    }
    (served, file_names, unconverted)
}

/// A MAVLink parameter id: up to 16 bytes, NUL-terminated when shorter.
fn param_name(id: &[u8]) -> String {
    let end = id.iter().position(|&b| b == 0).unwrap_or(id.len());
    String::from_utf8_lossy(&id[..end]).into_owned()
}

/// A gap between two steps of the serving loop beyond which the simulator has fallen behind the
/// wall clock, s: the loop runs every 0.5 ms, the flight controller's loop every 2.5 ms, a
/// setpoint every 33 ms; 50 ms without a step is a stall (a stopped process, a starved CPU) that
/// the client sees as silence and the physics as a jump it then catches up with in fixed steps.
pub const OVERRUN_S: f64 = 0.05;

/// How far the serving loop has fallen behind the wall clock.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Pace {
    last_s: Option<f64>,
    /// Steps that came more than [`OVERRUN_S`] after the previous one.
    pub(super) overruns: u32,
    /// The longest such gap, s.
    pub(super) worst_s: f64,
    /// The last such gap, s.
    pub(super) last_gap_s: f64,
    last_warned_s: Option<f64>,
}

impl Pace {
    /// Takes the loop's step at wall time `now_s`; the warning to give when it came late (at most
    /// one a second, with the count since the last).
    pub(super) fn step(&mut self, now_s: f64) -> Option<String> {
        let gap = now_s - self.last_s.replace(now_s)?;
        if gap <= OVERRUN_S {
            return None;
        }
        self.overruns += 1;
        self.last_gap_s = gap;
        self.worst_s = self.worst_s.max(gap);
        if self.last_warned_s.is_some_and(|t| now_s - t < 1.0) {
            return None;
        }
        self.last_warned_s = Some(now_s);
        Some(format!(
            "{} the wall clock by {:.0} ms (overrun {} so far, worst {:.0} ms): a stall or a loaded CPU; physics caught up in fixed steps",
            fls_core::vehicle::SIMULATOR_FELL_BEHIND,
            gap * 1e3,
            self.overruns,
            self.worst_s * 1e3
        ))
    }
}

#[cfg(test)]
mod pace_tests {
    use super::*;

    #[test]
    fn a_stall_is_counted_and_warned_at_most_once_a_second() {
        let mut p = Pace::default();
        assert_eq!(p.step(0.0), None);
        assert_eq!(p.step(0.0005), None);
        let w = p.step(0.4005).unwrap();
        assert!(w.contains("fell behind") && w.contains("400 ms"), "{w}");
        // Another late step within the second is counted, not warned again.
        assert_eq!(p.step(0.5), None);
        assert_eq!((p.overruns, (p.worst_s * 1e3).round()), (2, 400.0));
        assert!(p.step(2.0).is_some());
    }
}
