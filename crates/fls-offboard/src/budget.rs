//! The link budget of `fls fly`: every stream it sends and asks for, in bytes on the wire, against
//! what the link carries (DESIGN §5).
//!
//! The FLS talks to its flight controller over SERIAL1 at 115200 baud 8N1 (`SERIAL1_BAUD 115` in
//! its parameter file; the paper: "a serial port at a baud rate of 115200"): 11,520 bytes a second
//! each way. ODOMETRY at the localizer's 120 Hz alone is 29 kB/s, so on such a link fls chooses what
//! fits, in this order of preference ([`LinkPlan::choose`]):
//!
//! - **The position stream.** ODOMETRY (position, attitude, velocity) where the EKF takes
//!   ExternalNav velocity (`EK3_SRC1_VELXY 6`), else VISION_POSITION_ESTIMATE, which carries the
//!   position and attitude only: the drone's EKF takes no velocity from ExternalNav
//!   (`EK3_SRC1_VELXY 0`), so ODOMETRY's velocity would be bytes it drops. MAVLink 2 leaves out a
//!   payload's trailing zero bytes, so VISION_POSITION_ESTIMATE with an unknown covariance (zeros:
//!   ArduPilot then uses `VISO_POS_M_NSE`, GCS_Common.cpp `handle_common_vision_position_estimate_data`)
//!   and no reset yet is 44 bytes; after a localizer reset its `reset_counter` is not zero and the
//!   frame is 129 bytes whole. The stream gets a byte budget per second (a token bucket in the
//!   forwarder, [`PositionPacer`]), so the longer frame slows it instead of overrunning the wire.
//! - **The telemetry asked for**: LOCAL_POSITION_NED and ATTITUDE at 50, 25 or 10 Hz, the slow
//!   status messages at 5 Hz, and SIM_STATE (the true state, which only simulators send) at the
//!   same rate, 10 Hz, or not at all.
//!
//! A configuration fits when each direction needs at most [`HEADROOM`] of the wire; the rest is
//! left for commands, parameter reads, STATUSTEXTs and the streams the flight controller sends on
//! its own (its `SRn_` rates). A link with no byte rate of its own (TCP, UDP) takes the first
//! choice. When nothing fits, `fls fly` refuses before it connects, naming the baud, the need and
//! `SERIALn_BAUD`.

use std::fmt::Write as _;

use fls_mavlink::ardupilot::*;
use fls_mavlink::MavHeader;

use crate::link::{encode, Address};

/// The share of the wire each direction may use.
pub const HEADROOM: f64 = 0.7;

/// The localizer's rate: the fastest a position stream is sent, Hz (DESIGN §5).
pub const POSITION_RATE_HZ: f64 = 120.0;

/// Which MAVLink message carries the positions to the flight controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum PositionMessage {
    /// ODOMETRY: position, attitude and body-frame velocity.
    Odometry,
    /// VISION_POSITION_ESTIMATE: position and attitude.
    VisionPositionEstimate,
}

impl PositionMessage {
    /// The message's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Odometry => "ODOMETRY",
            Self::VisionPositionEstimate => "VISION_POSITION_ESTIMATE",
        }
    }

    /// Bytes of one frame as sent: (before any localizer reset, the largest).
    pub fn frame_bytes(self) -> (usize, usize) {
        match self {
            Self::Odometry => {
                let n = frame_len(&odometry_example());
                (n, n)
            }
            Self::VisionPositionEstimate => {
                (frame_len(&vision_position_example(0)), frame_len(&vision_position_example(1)))
            }
        }
    }
}

/// One direction of the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// fls → flight controller.
    Up,
    /// Flight controller → fls.
    Down,
}

/// One stream on the link.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Stream {
    /// The message's name.
    pub message: &'static str,
    /// Which way it goes.
    pub direction: Direction,
    /// Bytes of one frame on the wire (MAVLink 2, trailing zeros left out).
    pub frame_bytes: usize,
    /// Frames a second.
    pub rate_hz: f64,
}

impl Stream {
    /// Bytes a second.
    pub fn bytes_per_s(&self) -> f64 {
        self.frame_bytes as f64 * self.rate_hz
    }
}

/// What a flight asks of its link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkNeeds {
    /// Whether positions are forwarded (a position source other than `none`).
    pub forwards_positions: bool,
    /// Whether the EKF takes velocity from ExternalNav (`EK3_SRC1_VELXY` = 6).
    pub ekf_uses_external_velocity: bool,
    /// Setpoints a second (1/τ of the trajectory).
    pub setpoint_rate_hz: f64,
}

/// The streams `fls fly` sends and asks for on one link, chosen to fit it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LinkPlan {
    /// The link's baud rate, for a serial link.
    pub baud: Option<u32>,
    /// Bytes a second each way (8N1: baud/10), for a serial link.
    pub capacity_bps: Option<f64>,
    /// The position stream, when positions are forwarded.
    pub position: Option<PositionMessage>,
    /// Positions a second at most (the position stream's rate before any reset).
    pub position_rate_hz: f64,
    /// The byte budget of the position stream, B/s (`None`: no limit).
    pub position_budget_bps: Option<f64>,
    /// LOCAL_POSITION_NED and ATTITUDE, Hz.
    pub telemetry_rate_hz: f64,
    /// SIM_STATE, Hz (0: not asked for).
    pub truth_rate_hz: f64,
    /// Every stream, both ways.
    pub streams: Vec<Stream>,
}

/// Nothing fits the link.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the link at {baud} baud carries {capacity:.0} B/s each way ({headroom:.0} % of it is {usable:.0} B/s), \
     but the leanest flight needs {up:.0} B/s up and {down:.0} B/s down ({what}); use a faster link: \
     set SERIALn_BAUD on the flight controller (the FLS's SERIAL1_BAUD, in kbaud: 921 for 921600) and \
     --connect serial:DEVICE:BAUD to match"
)]
pub struct DoesNotFit {
    /// The baud rate.
    pub baud: u32,
    /// Bytes a second each way.
    pub capacity: f64,
    /// [`HEADROOM`] in percent.
    pub headroom: f64,
    /// What may be used.
    pub usable: f64,
    /// The leanest plan's uplink, B/s.
    pub up: f64,
    /// The leanest plan's downlink, B/s.
    pub down: f64,
    /// The leanest plan's position stream and rates.
    pub what: String,
}

impl LinkNeeds {
    /// What a flight of `trajectory` asks of its link, with the flight controller's `params` (for
    /// `EK3_SRC1_VELXY`), forwarding positions or not.
    pub fn of_flight(
        trajectory: &fls_core::Trajectory,
        params: &fls_core::params::Params,
        forwards_positions: bool,
    ) -> Self {
        Self {
            forwards_positions,
            // EK3_SRC1_VELXY 6: ExternalNav (AP_NavEKF_Source.h, SourceXY::EXTNAV).
            ekf_uses_external_velocity: params.get("EK3_SRC1_VELXY") == Some(6.0),
            setpoint_rate_hz: 1.0 / trajectory.tau_s(),
        }
    }
}

impl LinkPlan {
    /// The first configuration, in the module's order of preference, that fits `address`.
    ///
    /// # Errors
    /// [`DoesNotFit`] for a serial link too slow for the leanest one.
    pub fn choose(address: &Address, needs: &LinkNeeds) -> Result<Self, DoesNotFit> {
        let baud = match address {
            Address::Serial { baud, .. } => Some(*baud),
            _ => None,
        };
        let capacity = baud.map(fls_mavlink::serial::bytes_per_second);
        let positions: Vec<(PositionMessage, f64)> = if !needs.forwards_positions {
            vec![]
        } else if needs.ekf_uses_external_velocity {
            [120.0, 60.0, 30.0, 20.0].map(|r| (PositionMessage::Odometry, r)).to_vec()
        } else if capacity.is_none() {
            // A link with room for it: ODOMETRY, as the reference forwards (velocity included).
            vec![(PositionMessage::Odometry, POSITION_RATE_HZ)]
        } else {
            [120.0, 60.0, 30.0].map(|r| (PositionMessage::VisionPositionEstimate, r)).to_vec()
        };
        let positions: Vec<Option<(PositionMessage, f64)>> =
            if positions.is_empty() { vec![None] } else { positions.into_iter().map(Some).collect() };
        let mut leanest = None;
        for telemetry in [50.0, 25.0, 10.0] {
            for truth in [telemetry, 10.0, 0.0] {
                if truth > telemetry {
                    continue;
                }
                for &position in &positions {
                    let plan = Self::with(baud, capacity, position, telemetry, truth, needs);
                    match capacity {
                        None => return Ok(plan),
                        Some(c) if plan.up_bps() <= HEADROOM * c && plan.down_bps() <= HEADROOM * c => {
                            return Ok(plan.with_position_budget(c));
                        }
                        Some(_) => leanest = Some(plan),
                    }
                }
            }
        }
        // Not reached without a capacity (the first plan is taken), and with one the loop ran.
        let plan = leanest.unwrap_or_else(|| Self::with(baud, capacity, None, 10.0, 0.0, needs));
        let c = capacity.unwrap_or(f64::INFINITY);
        Err(DoesNotFit {
            baud: baud.unwrap_or(0),
            capacity: c,
            headroom: HEADROOM * 100.0,
            usable: HEADROOM * c,
            up: plan.up_bps(),
            down: plan.down_bps(),
            what: plan.summary(),
        })
    }

    fn with(
        baud: Option<u32>,
        capacity_bps: Option<f64>,
        position: Option<(PositionMessage, f64)>,
        telemetry_rate_hz: f64,
        truth_rate_hz: f64,
        needs: &LinkNeeds,
    ) -> Self {
        let mut streams = Vec::new();
        let mut add = |message, direction, frame_bytes, rate_hz| {
            if rate_hz > 0.0 {
                streams.push(Stream { message, direction, frame_bytes, rate_hz });
            }
        };
        if let Some((m, rate)) = position {
            add(m.name(), Direction::Up, m.frame_bytes().0, rate);
        }
        add(
            "SET_POSITION_TARGET_LOCAL_NED",
            Direction::Up,
            frame_len(&setpoint_example()),
            needs.setpoint_rate_hz,
        );
        let heartbeat = frame_len(&heartbeat_example());
        add("HEARTBEAT", Direction::Up, heartbeat, 1.0);
        for (name, id, rate) in requested_streams(telemetry_rate_hz, truth_rate_hz) {
            add(name, Direction::Down, downlink_frame_bytes(id), rate);
        }
        add("HEARTBEAT", Direction::Down, heartbeat, 1.0);
        Self {
            baud,
            capacity_bps,
            position: position.map(|p| p.0),
            position_rate_hz: position.map_or(0.0, |p| p.1),
            position_budget_bps: None,
            telemetry_rate_hz,
            truth_rate_hz,
            streams,
        }
    }

    /// The position stream's share of the uplink: what the headroom leaves after the other streams.
    fn with_position_budget(mut self, capacity: f64) -> Self {
        if self.position.is_some() {
            let others: f64 = self
                .streams
                .iter()
                .filter(|s| {
                    s.direction == Direction::Up && Some(s.message) != self.position.map(|p| p.name())
                })
                .map(Stream::bytes_per_s)
                .sum();
            self.position_budget_bps = Some(HEADROOM * capacity - others);
        }
        self
    }

    /// The summary's record of this plan.
    pub fn record(&self) -> crate::summary::LinkRecord {
        crate::summary::LinkRecord {
            baud: self.baud,
            position: self.position.map(|m| m.name().to_string()),
            position_rate_hz: self.position_rate_hz,
            position_budget_bps: self.position_budget_bps,
            telemetry_rate_hz: self.telemetry_rate_hz,
            truth_rate_hz: self.truth_rate_hz,
            up_bps: self.up_bps(),
            down_bps: self.down_bps(),
        }
    }

    /// Bytes a second fls sends.
    pub fn up_bps(&self) -> f64 {
        self.total(Direction::Up)
    }

    /// Bytes a second fls asks the flight controller for.
    pub fn down_bps(&self) -> f64 {
        self.total(Direction::Down)
    }

    fn total(&self, direction: Direction) -> f64 {
        self.streams.iter().filter(|s| s.direction == direction).map(Stream::bytes_per_s).sum()
    }

    /// One line: the position stream and the rates.
    pub fn summary(&self) -> String {
        let position = match self.position {
            Some(m) => format!("{} at {:.0} Hz", m.name(), self.position_rate_hz),
            None => "no positions".to_string(),
        };
        let truth = if self.truth_rate_hz > 0.0 {
            format!("SIM_STATE {:.0} Hz", self.truth_rate_hz)
        } else {
            "no SIM_STATE".to_string()
        };
        format!("{position}, telemetry {:.0} Hz, {truth}", self.telemetry_rate_hz)
    }

    /// The budget as a Markdown table, with the totals against the link (`fls fly --dry-run`).
    pub fn table(&self) -> String {
        let mut t =
            String::from("| direction | message | bytes/frame | rate (Hz) | B/s |\n|---|---|---|---|---|\n");
        for s in &self.streams {
            let dir = match s.direction {
                Direction::Up => "up",
                Direction::Down => "down",
            };
            let _ = writeln!(
                t,
                "| {dir} | {} | {} | {:.0} | {:.0} |",
                s.message,
                s.frame_bytes,
                s.rate_hz,
                s.bytes_per_s()
            );
        }
        match (self.baud, self.capacity_bps) {
            (Some(baud), Some(c)) => {
                let pct = |b: f64| 100.0 * b / c;
                let _ = writeln!(
                    t,
                    "\nlink: {baud} baud 8N1 = {c:.0} B/s each way; up {:.0} B/s ({:.0} %), down {:.0} B/s ({:.0} %); limit {:.0} % ({:.0} B/s)",
                    self.up_bps(),
                    pct(self.up_bps()),
                    self.down_bps(),
                    pct(self.down_bps()),
                    HEADROOM * 100.0,
                    HEADROOM * c
                );
                if let (Some(m), Some(budget)) = (self.position, self.position_budget_bps) {
                    let (first, reset) = m.frame_bytes();
                    let _ = writeln!(
                        t,
                        "position stream: {} within {budget:.0} B/s: {:.0} Hz of {first}-byte frames{}",
                        m.name(),
                        self.position_rate_hz.min(budget / first as f64),
                        if reset > first {
                            format!(
                                ", {:.0} Hz of {reset}-byte frames after a localizer reset",
                                (budget / reset as f64).min(self.position_rate_hz)
                            )
                        } else {
                            String::new()
                        }
                    );
                }
            }
            _ => {
                let _ = writeln!(
                    t,
                    "\nlink: no byte rate of its own (not serial); up {:.0} B/s, down {:.0} B/s",
                    self.up_bps(),
                    self.down_bps()
                );
            }
        }
        t
    }
}

/// The MAV_CMD_SET_MESSAGE_INTERVAL requests for telemetry and SIM_STATE at these rates: (message
/// id, interval µs; -1 turns a stream off).
pub fn message_intervals(telemetry_hz: f64, truth_hz: f64) -> Vec<(u32, f32)> {
    requested_streams(telemetry_hz, truth_hz)
        .into_iter()
        .map(|(_, id, rate)| (id, if rate > 0.0 { (1e6 / rate) as f32 } else { -1.0 }))
        .collect()
}

/// The streams `fls fly` asks the flight controller for: (name, message id, Hz).
fn requested_streams(telemetry_hz: f64, truth_hz: f64) -> Vec<(&'static str, u32, f64)> {
    vec![
        ("LOCAL_POSITION_NED", 32, telemetry_hz),
        ("ATTITUDE", 30, telemetry_hz),
        ("SIM_STATE", 108, truth_hz),
        ("SYS_STATUS", 1, 5.0),
        ("BATTERY_STATUS", 147, 5.0),
        ("EKF_STATUS_REPORT", 193, 5.0),
        ("GLOBAL_POSITION_INT", 33, 5.0),
    ]
}

/// Frame bytes of a message the flight controller sends: every field set (the largest it can be).
fn downlink_frame_bytes(id: u32) -> usize {
    let msg = match id {
        32 => MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
            time_boot_ms: 1,
            x: 1.0,
            y: 1.0,
            z: 1.0,
            vx: 1.0,
            vy: 1.0,
            vz: 1.0,
        }),
        30 => MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: 1,
            roll: 1.0,
            pitch: 1.0,
            yaw: 1.0,
            rollspeed: 1.0,
            pitchspeed: 1.0,
            yawspeed: 1.0,
        }),
        33 => MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            time_boot_ms: 1,
            lat: 1,
            lon: 1,
            alt: 1,
            relative_alt: 1,
            vx: 1,
            vy: 1,
            vz: 1,
            hdg: 1,
        }),
        // The others: their whole payload (the dialect's length, extensions included), the most
        // they can be.
        108 => return full_frame_len(SIM_STATE_DATA::ENCODED_LEN),
        1 => return full_frame_len(SYS_STATUS_DATA::ENCODED_LEN),
        147 => return full_frame_len(BATTERY_STATUS_DATA::ENCODED_LEN),
        193 => return full_frame_len(EKF_STATUS_REPORT_DATA::ENCODED_LEN),
        _ => return 0,
    };
    frame_len(&msg)
}

fn header() -> MavHeader {
    MavHeader { system_id: 1, component_id: 191, sequence: 0 }
}

fn frame_len(msg: &MavMessage) -> usize {
    encode(header(), msg).len()
}

/// A frame with no byte left out: 10 header bytes, the whole payload, 2 CRC bytes.
fn full_frame_len(payload: usize) -> usize {
    10 + payload + 2
}

fn odometry_example() -> MavMessage {
    let mut c = [0.0f32; 21];
    c[0] = f32::NAN;
    MavMessage::ODOMETRY(ODOMETRY_DATA {
        time_usec: 1,
        x: 1.0,
        y: 1.0,
        z: 1.0,
        q: [1.0; 4],
        vx: 1.0,
        vy: 1.0,
        vz: 1.0,
        rollspeed: f32::NAN,
        pitchspeed: f32::NAN,
        yawspeed: f32::NAN,
        pose_covariance: c,
        velocity_covariance: c,
        frame_id: MavFrame::MAV_FRAME_LOCAL_FRD,
        child_frame_id: MavFrame::MAV_FRAME_BODY_FRD,
        reset_counter: 1,
        estimator_type: MavEstimatorType::MAV_ESTIMATOR_TYPE_VISION,
        quality: 100,
    })
}

/// VISION_POSITION_ESTIMATE as the forwarder sends it: the covariance unknown (zeros).
pub(crate) fn vision_position_example(reset_counter: u8) -> MavMessage {
    MavMessage::VISION_POSITION_ESTIMATE(VISION_POSITION_ESTIMATE_DATA {
        usec: 1,
        x: 1.0,
        y: 1.0,
        z: 1.0,
        roll: 1.0,
        pitch: 1.0,
        yaw: 1.0,
        covariance: [0.0; 21],
        reset_counter,
    })
}

fn setpoint_example() -> MavMessage {
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms: 1,
        x: 1.0,
        y: 1.0,
        z: 1.0,
        vx: 1.0,
        vy: 1.0,
        vz: 1.0,
        afx: 1.0,
        afy: 1.0,
        afz: 1.0,
        yaw: 0.0,
        yaw_rate: 0.0,
        type_mask: PositionTargetTypemask::from_bits_truncate(fls_core::ardupilot::TYPE_MASK_POS_VEL_YAW),
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
    })
}

fn heartbeat_example() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 4,
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// Paces the position stream to its byte budget: a token bucket of one second's budget, filled at
/// the budget's rate, from which each frame takes its length. Without a budget every frame goes.
#[derive(Debug, Clone)]
pub struct PositionPacer {
    budget_bps: Option<f64>,
    tokens: f64,
    last_s: Option<f64>,
}

impl PositionPacer {
    /// A pacer for `budget_bps` bytes a second (`None`: no limit).
    pub fn new(budget_bps: Option<f64>) -> Self {
        // A tenth of a second's worth to start: enough for a frame, not a burst the wire's buffers
        // would drop.
        Self { budget_bps, tokens: budget_bps.map_or(0.0, |b| 0.1 * b), last_s: None }
    }

    /// Whether a frame of `bytes` may go at `now_s` (and, if so, takes its bytes).
    pub fn admit(&mut self, bytes: usize, now_s: f64) -> bool {
        let Some(budget) = self.budget_bps else { return true };
        if let Some(last) = self.last_s {
            self.tokens = (self.tokens + (now_s - last).max(0.0) * budget).min(0.1 * budget);
        }
        self.last_s = Some(now_s);
        if self.tokens >= bytes as f64 {
            self.tokens -= bytes as f64;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn needs() -> LinkNeeds {
        LinkNeeds { forwards_positions: true, ekf_uses_external_velocity: false, setpoint_rate_hz: 30.0 }
    }

    fn serial(baud: u32) -> Address {
        Address::Serial { device: "/dev/ttyAMA0".into(), baud }
    }

    #[test]
    fn frame_sizes_as_encoded() {
        // ODOMETRY: 233 payload bytes (quality is the last and not zero) + 12.
        assert_eq!(PositionMessage::Odometry.frame_bytes(), (245, 245));
        // VISION_POSITION_ESTIMATE: the zero covariance and reset counter are trailing zeros.
        assert_eq!(PositionMessage::VisionPositionEstimate.frame_bytes(), (44, 129));
        assert_eq!(frame_len(&setpoint_example()), 65);
        assert_eq!(frame_len(&heartbeat_example()), 21);
    }

    #[test]
    fn tcp_keeps_odometry_at_120_hz_and_the_full_telemetry() {
        let plan = LinkPlan::choose(&Address::Tcp("127.0.0.1:5760".parse().unwrap()), &needs()).unwrap();
        assert_eq!(plan.position, Some(PositionMessage::Odometry));
        assert_eq!((plan.position_rate_hz, plan.telemetry_rate_hz, plan.truth_rate_hz), (120.0, 50.0, 50.0));
        assert!(plan.up_bps() > 29_000.0, "{}", plan.up_bps());
        assert_eq!(plan.position_budget_bps, None);
    }

    #[test]
    fn the_drones_115200_link_gets_vision_position_estimates_within_70_percent() {
        let plan = LinkPlan::choose(&serial(115_200), &needs()).unwrap();
        assert_eq!(plan.position, Some(PositionMessage::VisionPositionEstimate));
        assert_eq!(plan.position_rate_hz, 120.0);
        assert!(plan.up_bps() <= 0.7 * 11_520.0, "{}", plan.table());
        assert!(plan.down_bps() <= 0.7 * 11_520.0, "{}", plan.table());
        let budget = plan.position_budget_bps.unwrap();
        assert!(budget >= 44.0 * 120.0, "120 Hz of short frames fit: {budget}");
        let t = plan.table();
        assert!(t.contains("115200 baud 8N1 = 11520 B/s"), "{t}");
        assert!(t.contains("after a localizer reset"), "{t}");
    }

    #[test]
    fn velocity_for_the_ekf_means_odometry_at_a_lower_rate() {
        let n = LinkNeeds { ekf_uses_external_velocity: true, ..needs() };
        let plan = LinkPlan::choose(&serial(115_200), &n).unwrap();
        assert_eq!(plan.position, Some(PositionMessage::Odometry));
        assert!(plan.position_rate_hz < 120.0);
        assert!(plan.up_bps() <= 0.7 * 11_520.0);
        let fast = LinkPlan::choose(&serial(921_600), &n).unwrap();
        assert_eq!((fast.position_rate_hz, fast.truth_rate_hz), (120.0, 50.0));
    }

    #[test]
    fn a_link_too_slow_is_refused_naming_the_baud_and_serialn_baud() {
        let e = LinkPlan::choose(&serial(19_200), &needs()).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("19200 baud") && m.contains("SERIALn_BAUD"), "{m}");
        assert!(e.up > e.usable || e.down > e.usable);
    }

    #[test]
    fn intervals_turn_sim_state_off_when_it_is_not_asked_for() {
        let iv = message_intervals(25.0, 0.0);
        assert!(iv.contains(&(108, -1.0)));
        assert!(iv.contains(&(32, 40_000.0)));
        assert_eq!(iv.len(), 7);
    }

    #[test]
    fn the_pacer_keeps_a_stream_within_its_budget() {
        // 120 Hz offered, 129-byte frames, 6000 B/s: about 46 a second get through.
        let mut p = PositionPacer::new(Some(6000.0));
        let sent = (0..1200).filter(|k| p.admit(129, f64::from(*k) / 120.0)).count();
        let rate = sent as f64 / 10.0;
        assert!((44.0..=47.5).contains(&rate), "{rate}");
        let mut free = PositionPacer::new(None);
        assert!((0..100).all(|k| free.admit(129, f64::from(k) / 1000.0)));
    }
}
