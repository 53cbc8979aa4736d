//! The link's two background threads: the reader that keeps the latest telemetry (and logs every
//! frame received), and the 1 Hz HEARTBEAT a ground station sends.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use fls_mavlink::ardupilot::*;
use nalgebra::{Point3, Vector3};

use super::truth::TruthFix;
use super::{lock, text_of, Outbox, Telemetry};
use crate::link::{FrameReader, Tlog};

pub(super) fn read_loop(
    reader: Box<dyn std::io::Read + Send>,
    telemetry: &Mutex<Telemetry>,
    tlog: Option<&Tlog>,
    stop: &AtomicBool,
) {
    let mut frames = FrameReader::new(reader);
    while !stop.load(Ordering::SeqCst) {
        let frame = frames.next_any(|bytes| {
            if let Some(t) = tlog {
                t.record(bytes);
            }
        });
        let Ok(frame) = frame else { return };
        let mut t = lock(telemetry);
        t.frames_received += 1;
        let Some((header, msg)) = frame else { continue };
        if let MavMessage::HEARTBEAT(hb) = &msg {
            // The first autopilot heard is ours (`is_none_or` is newer than our MSRV).
            let same_fc = match t.fc {
                None => true,
                Some(fc) => (u32::from(fc.0), fc.1) == (header.system_id, header.component_id),
            };
            // Only an autopilot's heartbeat counts (a GCS or another companion sends INVALID).
            if hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID && same_fc {
                t.fc = Some((u8::try_from(header.system_id).unwrap_or(u8::MAX), header.component_id));
                t.last_heartbeat = Some(Instant::now());
                t.custom_mode = hb.custom_mode;
                t.armed = hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
            }
            continue;
        }
        if t.fc.is_some_and(|(s, _)| u32::from(s) != header.system_id) {
            continue;
        }
        match msg {
            MavMessage::LOCAL_POSITION_NED(p) => {
                t.position_ned_m = Point3::new(p.x.into(), p.y.into(), p.z.into());
                t.velocity_ned_mps = Vector3::new(p.vx.into(), p.vy.into(), p.vz.into());
                t.last_local_position = Some(Instant::now());
            }
            MavMessage::ATTITUDE(a) => {
                t.rpy_rad = Vector3::new(a.roll.into(), a.pitch.into(), a.yaw.into());
                t.last_attitude = Some(Instant::now());
            }
            MavMessage::SYS_STATUS(s) if s.voltage_battery != u16::MAX => {
                t.battery_v = Some(f64::from(s.voltage_battery) / 1000.0)
            }
            MavMessage::BATTERY_STATUS(b) if t.battery_v.is_none() && b.voltages[0] != u16::MAX => {
                t.battery_v = Some(
                    b.voltages.iter().filter(|&&v| v != u16::MAX).map(|&v| f64::from(v)).sum::<f64>()
                        / 1000.0,
                );
            }
            MavMessage::EKF_STATUS_REPORT(e) => {
                t.ekf_flags = e.flags.bits();
                t.ekf_reported = true;
            }
            MavMessage::GLOBAL_POSITION_INT(g) => {
                t.global_lat_e7 = g.lat;
                t.global_seen = true;
            }
            MavMessage::GPS_GLOBAL_ORIGIN(g) => t.origin_lat_e7 = Some(g.latitude),
            MavMessage::SIM_STATE(s) => {
                if let Some(fix) = TruthFix::from_sim_state(s.lat_int, s.lon_int, s.alt, Instant::now()) {
                    t.sim_state = Some(fix);
                }
            }
            MavMessage::STATUSTEXT(s) => {
                let text = text_of(&s.text[..]);
                t.statustext.push(text);
            }
            MavMessage::PARAM_VALUE(p) => {
                let name = text_of(&p.param_id[..]);
                t.params.insert(name, p.param_value);
            }
            MavMessage::COMMAND_ACK(a) => t.acks.push((a.command as u32, a.result)),
            _ => {}
        }
    }
}

pub(crate) fn sleep_until(deadline: Instant, stop: &AtomicBool) -> bool {
    let now = Instant::now();
    if deadline > now {
        std::thread::sleep(deadline - now);
    }
    !stop.load(Ordering::SeqCst)
}

pub(super) fn heartbeat_loop(outbox: &Outbox, stop: &AtomicBool) {
    // A companion computer's heartbeat: MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID
    // (<https://mavlink.io/en/services/heartbeat.html>), 1 Hz.
    let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    });
    let start = Instant::now();
    let mut k = 0u32;
    while !stop.load(Ordering::SeqCst) {
        let _ = outbox.send("HEARTBEAT", &msg);
        k += 1;
        // Wake every 100 ms so a stop is seen quickly.
        let due = start + Duration::from_secs(u64::from(k));
        while Instant::now() < due && !stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(100).min(due.saturating_duration_since(Instant::now())));
        }
    }
}
