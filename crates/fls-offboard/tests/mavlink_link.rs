//! `MavlinkVehicle` against a scripted flight controller on a loopback TCP socket: garbage bytes on
//! the link, COMMAND_ACK handling, ODOMETRY forwarding, heartbeat loss.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::net::TcpListener;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fls_core::vehicle::{FlightMode, NedSetpoint, Vehicle};
use fls_mavlink::ardupilot::*;
use fls_mavlink::MavHeader;
use fls_offboard::led::LogLed;
use fls_offboard::link::{self, Address, FrameReader};
use fls_offboard::mavlink_vehicle::{
    AppliedTuning, LinkConfig, MavlinkError, MavlinkVehicle, PositionSample, PositionSource,
};
use nalgebra::{Point3, Vector3};

fn heartbeat(armed: bool) -> MavMessage {
    let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if armed {
        base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 4,
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: base,
        system_status: MavState::MAV_STATE_STANDBY,
        mavlink_version: 3,
    })
}

fn frame(msg: &MavMessage) -> Vec<u8> {
    link::encode(MavHeader { system_id: 1, component_id: 1, sequence: 0 }, msg)
}

/// A RAW_IMU frame (id 27, CRC_EXTRA 144), as ArduPilot streams it: a message of its dialect that
/// fls-mavlink does not decode.
fn raw_imu_frame() -> Vec<u8> {
    let payload = [0x11u8, 0x22, 0x33, 0x44];
    let mut f = vec![0xFD, payload.len() as u8, 0, 0, 0, 1, 1, 27, 0, 0];
    f.extend(payload);
    let crc = fls_mavlink::calculate_crc(&f[1..], 144);
    f.extend(crc.to_le_bytes());
    f
}

/// A scripted FC: heartbeats and RAW_IMU every 100 ms with garbage between frames; acknowledges every
/// COMMAND_LONG (arming refused); records what it receives. Stops sending when `silent` is set.
struct FakeFc {
    received: Arc<Mutex<Vec<(Instant, MavMessage)>>>,
    silent: Arc<AtomicBool>,
    port: u16,
    /// The fake's parameters (name, value), as PARAM_REQUEST_READ and PARAM_SET find them.
    params: Arc<Mutex<Vec<(String, f32)>>>,
}

fn fake_fc() -> FakeFc {
    fake_fc_with(&[])
}

/// The PARAM_VALUE of parameter `i` of `params`.
fn param_value(params: &[(String, f32)], i: usize) -> MavMessage {
    let mut id = [0u8; 16];
    for (d, b) in id.iter_mut().zip(params[i].0.bytes()) {
        *d = b;
    }
    MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: params[i].1,
        param_count: params.len() as u16,
        param_index: i as u16,
        param_id: id.into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    })
}

fn id_text(id: &[u8]) -> String {
    id.iter().take_while(|b| **b != 0).map(|b| *b as char).collect()
}

/// A fake flight controller with these parameters: it answers PARAM_REQUEST_READ of a name it has
/// and takes PARAM_SET of one (echoed as PARAM_VALUE); other names get no answer, as on ArduCopter.
fn fake_fc_with(initial: &[(&str, f32)]) -> FakeFc {
    let params = Arc::new(Mutex::new(initial.iter().map(|(n, v)| (n.to_string(), *v)).collect::<Vec<_>>()));
    let p = params.clone();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let received = Arc::new(Mutex::new(Vec::new()));
    let silent = Arc::new(AtomicBool::new(false));
    let (r, s) = (received.clone(), silent.clone());
    std::thread::spawn(move || {
        let (stream, _) = listener.accept().unwrap();
        stream.set_nodelay(true).unwrap();
        let writer = Arc::new(Mutex::new(stream.try_clone().unwrap()));
        let (w2, s2) = (writer.clone(), s.clone());
        std::thread::spawn(move || {
            let garbage: Vec<u8> =
                (0..64u8).map(|i| i.wrapping_mul(37) | 0x01).chain([0xFD, 0x20, 0x00, 0xFE]).collect();
            while !s2.load(Ordering::SeqCst) {
                let mut bytes = garbage.clone();
                bytes.extend(frame(&heartbeat(false)));
                bytes.extend(raw_imu_frame());
                if w2.lock().unwrap().write_all(&bytes).is_err() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        });
        let mut frames = FrameReader::new(stream);
        while let Ok((_, msg)) = frames.next_frame() {
            let answer = match &msg {
                MavMessage::PARAM_REQUEST_READ(r) => {
                    let ps = p.lock().unwrap();
                    ps.iter().position(|(n, _)| *n == id_text(&r.param_id[..])).map(|i| param_value(&ps, i))
                }
                MavMessage::PARAM_SET(set) => {
                    let mut ps = p.lock().unwrap();
                    let found = ps.iter().position(|(n, _)| *n == id_text(&set.param_id[..]));
                    found.map(|i| {
                        ps[i].1 = set.param_value;
                        param_value(&ps, i)
                    })
                }
                _ => None,
            };
            if let Some(a) = answer {
                let _ = writer.lock().unwrap().write_all(&frame(&a));
            }
            if let MavMessage::COMMAND_LONG(c) = &msg {
                let result = if c.command == MavCmd::MAV_CMD_COMPONENT_ARM_DISARM {
                    MavResult::MAV_RESULT_FAILED
                } else {
                    MavResult::MAV_RESULT_ACCEPTED
                };
                if !s.load(Ordering::SeqCst) {
                    let ack = frame(&MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                        command: c.command,
                        result,
                        ..Default::default()
                    }));
                    let _ = writer.lock().unwrap().write_all(&ack);
                }
            }
            r.lock().unwrap().push((Instant::now(), msg));
        }
    });
    FakeFc { received, silent, port, params }
}

struct Ticker(u32);
impl PositionSource for Ticker {
    fn poll(&mut self) -> Option<PositionSample> {
        self.0 += 1;
        Some(PositionSample {
            position_ned_m: Point3::new(0.0, 0.001 * f64::from(self.0), -1.0),
            timestamp_s: None,
            velocity_ned_mps: None,
        })
    }
}

/// A source that knows its velocity (as the camera source's Kalman filter does) and whose
/// positions alone would give a very different finite difference.
struct WithVelocity(u32);
impl PositionSource for WithVelocity {
    fn poll(&mut self) -> Option<PositionSample> {
        self.0 += 1;
        Some(PositionSample {
            position_ned_m: Point3::new(0.01 * f64::from(self.0 % 7), 0.0, -1.0),
            timestamp_s: None,
            velocity_ned_mps: Some(nalgebra::Vector3::new(0.3, -0.2, 0.05)),
        })
    }
}

/// The ODOMETRY messages among what the fake flight controller received.
fn odometry_of(got: &[(Instant, MavMessage)]) -> Vec<&ODOMETRY_DATA> {
    got.iter().filter_map(|(_, m)| if let MavMessage::ODOMETRY(o) = m { Some(o) } else { None }).collect()
}

fn connect_with(port: u16, source: Box<dyn PositionSource>) -> MavlinkVehicle {
    let addr = Address::parse(&format!("tcp:127.0.0.1:{port}")).unwrap();
    MavlinkVehicle::connect(&addr, LinkConfig::default(), Some(source), Box::new(LogLed::default()), None)
        .unwrap()
}

#[test]
fn the_tlog_keeps_every_frame_of_the_dialect_also_those_fls_does_not_decode() {
    let fc = fake_fc();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mavlink.tlog");
    let addr = Address::parse(&format!("tcp:127.0.0.1:{}", fc.port)).unwrap();
    let tlog = link::Tlog::create(&path).unwrap();
    let v = MavlinkVehicle::connect(
        &addr,
        LinkConfig::default(),
        Some(Box::new(Ticker(0))),
        Box::new(LogLed::default()),
        Some(tlog),
    )
    .unwrap();
    std::thread::sleep(Duration::from_millis(450));
    let frames = v.frames_received();
    drop(v);
    // Each record: 8 bytes of time, then the frame.
    let bytes = std::fs::read(&path).unwrap();
    let imu = raw_imu_frame();
    let kept = bytes.windows(imu.len()).filter(|w| *w == imu.as_slice()).count();
    assert!(kept >= 3, "{kept} RAW_IMU frames in the tlog after 0.45 s");
    assert!(frames >= 6, "frames received, heartbeats and RAW_IMU: {frames}");
}

fn connect(port: u16) -> MavlinkVehicle {
    connect_with(port, Box::new(Ticker(0)))
}

#[test]
fn a_sources_own_velocity_is_what_odometry_carries() {
    let fc = fake_fc();
    let v = connect_with(fc.port, Box::new(WithVelocity(0)));
    std::thread::sleep(Duration::from_millis(400));
    drop(v);
    let got = fc.received.lock().unwrap();
    let odometry = odometry_of(&got);
    assert!(odometry.len() > 20, "{} ODOMETRY in 0.4 s", odometry.len());
    // No ATTITUDE from this flight controller: level, nose north, so body FRD = NED.
    for o in &odometry {
        assert!(
            (o.vx - 0.3).abs() < 1e-6 && (o.vy + 0.2).abs() < 1e-6 && (o.vz - 0.05).abs() < 1e-6,
            "ODOMETRY velocity {} {} {}",
            o.vx,
            o.vy,
            o.vz
        );
    }
}

#[test]
fn garbage_on_the_link_is_skipped_commands_are_acknowledged_odometry_flows() {
    let fc = fake_fc();
    let mut v = connect(fc.port);
    let t0 = Instant::now();
    while v.state().is_err() {
        assert!(t0.elapsed() < Duration::from_secs(3), "no heartbeat decoded through the garbage");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(600));
    assert!(v.frames_received() >= 4, "heartbeats between garbage: {}", v.frames_received());
    v.set_mode(FlightMode::Guided).unwrap();
    match v.arm() {
        Err(MavlinkError::CommandRefused { result, .. }) => assert!(result.contains("FAILED"), "{result}"),
        other => panic!("arming must be refused: {other:?}"),
    }
    v.send_setpoint(&NedSetpoint {
        position_m: Point3::new(0.0, 0.1, -1.0),
        velocity_mps: Default::default(),
        acceleration_mps2: None,
    })
    .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let s = v.state().unwrap();
    assert!(s.position_estimate_age_s.unwrap() < 0.05, "ODOMETRY forwarded");
    let got = fc.received.lock().unwrap();
    let odometry = odometry_of(&got);
    assert!(odometry.len() > 50, "{} ODOMETRY in ~1 s at 120 Hz", odometry.len());
    assert!(odometry
        .iter()
        .all(|o| o.frame_id == MavFrame::MAV_FRAME_LOCAL_FRD
            && o.child_frame_id == MavFrame::MAV_FRAME_BODY_FRD));
    let sp = got
        .iter()
        .find_map(|(_, m)| if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) = m { Some(t) } else { None })
        .unwrap();
    assert_eq!(sp.type_mask.bits(), 0b1001_1100_0000);
    assert_eq!(sp.coordinate_frame, MavFrame::MAV_FRAME_LOCAL_NED);
    assert!((sp.y - 0.1).abs() < 1e-6);
    assert_eq!((sp.afx, sp.afy, sp.afz), (0.0, 0.0, 0.0));
    drop(got);
    // With an acceleration feed-forward: the mask uses it (2048, yaw still commanded) and the
    // values travel in NED.
    v.send_setpoint(&NedSetpoint {
        position_m: Point3::new(0.0, 0.2, -1.0),
        velocity_mps: Vector3::new(0.1, 0.0, 0.0),
        acceleration_mps2: Some(Vector3::new(0.5, -0.25, 0.125)),
    })
    .unwrap();
    let non_finite = NedSetpoint {
        position_m: Point3::new(0.0, 0.2, -1.0),
        velocity_mps: Vector3::zeros(),
        acceleration_mps2: Some(Vector3::new(f64::NAN, 0.0, 0.0)),
    };
    assert!(matches!(v.send_setpoint(&non_finite), Err(MavlinkError::NonFinite)));
    std::thread::sleep(Duration::from_millis(300));
    let got = fc.received.lock().unwrap();
    let with_accel: Vec<_> = got
        .iter()
        .filter_map(
            |(_, m)| if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) = m { Some(t) } else { None },
        )
        .filter(|t| (t.y - 0.2).abs() < 1e-6)
        .collect();
    assert_eq!(with_accel.len(), 1, "the non-finite setpoint must not be sent");
    let t = with_accel[0];
    assert_eq!(t.type_mask.bits(), 0b1000_0000_0000);
    assert_eq!((t.afx, t.afy, t.afz), (0.5, -0.25, 0.125));
    assert_eq!(t.vx, 0.1);
}

#[test]
fn a_silent_flight_controller_fails_every_call_after_2_s() {
    let fc = fake_fc();
    let mut v = connect(fc.port);
    let t0 = Instant::now();
    while v.state().is_err() {
        assert!(t0.elapsed() < Duration::from_secs(3));
        std::thread::sleep(Duration::from_millis(20));
    }
    fc.silent.store(true, Ordering::SeqCst);
    let t1 = Instant::now();
    while v.state().is_ok() {
        assert!(t1.elapsed() < Duration::from_secs(3), "still ok after 3 s of silence");
        std::thread::sleep(Duration::from_millis(20));
    }
    let e = v.state().unwrap_err().to_string();
    assert!(e.contains("HEARTBEAT"), "{e}");
    assert!(t1.elapsed() >= Duration::from_millis(1800));
    assert!(v.land().unwrap_err().to_string().contains("HEARTBEAT"));
}

/// A UDP peer on loopback: sends heartbeats to `to` (or, with `None`, to whoever spoke first) and
/// counts the frames it receives from the vehicle.
fn udp_peer(socket: std::net::UdpSocket, to: Option<std::net::SocketAddr>) -> Arc<Mutex<u32>> {
    let count = Arc::new(Mutex::new(0u32));
    let c = count.clone();
    socket.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
    std::thread::spawn(move || {
        let mut peer = to;
        let mut buf = [0u8; 2048];
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(5) {
            if let Some(p) = peer {
                let _ = socket.send_to(&frame(&heartbeat(false)), p);
            }
            if let Ok((n, from)) = socket.recv_from(&mut buf) {
                peer = peer.or(Some(from));
                let mut r = FrameReader::new(&buf[..n]);
                while r.next_frame().is_ok() {
                    *c.lock().unwrap() += 1;
                }
            }
        }
    });
    count
}

#[test]
fn udpout_and_udpin_carry_frames_both_ways() {
    // udpout: we send to the peer's port; the peer answers to where our datagrams come from.
    let peer = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = peer.local_addr().unwrap().port();
    let got = udp_peer(peer, None);
    let addr = Address::parse(&format!("udpout:127.0.0.1:{port}")).unwrap();
    let mut v = MavlinkVehicle::connect(
        &addr,
        LinkConfig::default(),
        Some(Box::new(Ticker(0))),
        Box::new(LogLed::default()),
        None,
    )
    .unwrap();
    let t0 = Instant::now();
    while v.state().is_err() {
        assert!(t0.elapsed() < Duration::from_secs(3), "no heartbeat back over udpout");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    assert!(*got.lock().unwrap() > 10, "ODOMETRY reached the peer");
    drop(v);
    // udpin: we listen; replies go to the peer that spoke.
    let free = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let listen = free.local_addr().unwrap();
    drop(free);
    let addr = Address::parse(&format!("udpin:{listen}")).unwrap();
    let mut v = MavlinkVehicle::connect(
        &addr,
        LinkConfig::default(),
        Some(Box::new(Ticker(0))),
        Box::new(LogLed::default()),
        None,
    )
    .unwrap();
    let peer = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let got = udp_peer(peer, Some(listen));
    let t0 = Instant::now();
    while v.state().is_err() {
        assert!(t0.elapsed() < Duration::from_secs(3), "no heartbeat over udpin");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    assert!(*got.lock().unwrap() > 10, "replies reached the peer that spoke");
}

/// A source that goes quiet for 0.7 s after its 30th estimate (a localizer that lost the marker).
struct WithGap {
    n: u32,
    quiet_until: Option<Instant>,
}
impl PositionSource for WithGap {
    fn poll(&mut self) -> Option<PositionSample> {
        if let Some(t) = self.quiet_until {
            if Instant::now() < t {
                return None;
            }
        }
        self.n += 1;
        if self.n == 30 {
            self.quiet_until = Some(Instant::now() + Duration::from_millis(700));
        }
        Some(PositionSample {
            position_ned_m: Point3::new(0.0, 0.0, -1.0),
            timestamp_s: None,
            velocity_ned_mps: None,
        })
    }
}

#[test]
fn odometry_carries_quality_estimator_and_a_reset_after_a_gap() {
    let fc = fake_fc();
    let v = connect_with(fc.port, Box::new(WithGap { n: 0, quiet_until: None }));
    std::thread::sleep(Duration::from_millis(1400));
    drop(v);
    let got = fc.received.lock().unwrap();
    let odometry = odometry_of(&got);
    assert!(odometry.len() > 60, "{} ODOMETRY", odometry.len());
    assert!(odometry.iter().all(|o| o.quality == 100), "every forwarded estimate has full quality");
    assert!(odometry.iter().all(|o| o.estimator_type == MavEstimatorType::MAV_ESTIMATOR_TYPE_VISION));
    let counters: Vec<u8> = odometry.iter().map(|o| o.reset_counter).collect();
    assert_eq!(counters[0], 0);
    assert_eq!(counters[..29].iter().filter(|&&c| c != 0).count(), 0, "no reset before the gap");
    assert_eq!(*counters.last().unwrap(), 1, "one reset after the 0.7 s gap: {counters:?}");
    assert!(counters.windows(2).all(|w| w[1] == w[0] || w[1] == w[0] + 1));
}

fn param_of(fc: &FakeFc, name: &str) -> Option<f32> {
    fc.params.lock().unwrap().iter().find(|(n, _)| n == name).map(|(_, v)| *v)
}

#[test]
fn tuning_is_set_under_the_names_and_units_of_the_firmware_and_put_back() {
    // An ArduCopter 4.8 flight controller: PSC_NE_POS_P, and PSC_NE_VEL_IMAX in m/s² where 4.5's
    // PSC_VELXY_IMAX was in cm/s² (AC_PosControl.cpp convert_parameters, × 0.01).
    let fc = fake_fc_with(&[("PSC_NE_POS_P", 1.5), ("PSC_NE_VEL_IMAX", 10.0)]);
    let v = connect(fc.port);
    let applied = AppliedTuning::apply(&v, &[("PSC_POSXY_P", 2.0), ("PSC_VELXY_IMAX", 500.0)]).unwrap();
    let got: Vec<(&str, f64, f64)> =
        applied.changes.iter().map(|c| (c.name.as_str(), c.old, c.new)).collect();
    assert_eq!(got, [("PSC_NE_POS_P", 1.5, 2.0), ("PSC_NE_VEL_IMAX", 10.0, 5.0)]);
    assert_eq!((param_of(&fc, "PSC_NE_POS_P"), param_of(&fc, "PSC_NE_VEL_IMAX")), (Some(2.0), Some(5.0)));
    applied.restore(&v).unwrap();
    assert_eq!((param_of(&fc, "PSC_NE_POS_P"), param_of(&fc, "PSC_NE_VEL_IMAX")), (Some(1.5), Some(10.0)));
    // The drone's 4.5.7 names on a 4.5.7 flight controller: unchanged.
    let old = fake_fc_with(&[("PSC_POSXY_P", 1.5)]);
    let v = connect(old.port);
    let applied = AppliedTuning::apply(&v, &[("PSC_POSXY_P", 2.0)]).unwrap();
    assert_eq!(applied.changes[0].name, "PSC_POSXY_P");
    assert_eq!(param_of(&old, "PSC_POSXY_P"), Some(2.0));
}

#[test]
fn a_parameter_under_neither_name_is_an_error_naming_both_and_undoes_what_was_set() {
    let fc = fake_fc_with(&[("PSC_NE_VEL_P", 2.0)]);
    let v = connect(fc.port);
    let e = AppliedTuning::apply(&v, &[("PSC_VELXY_P", 6.0), ("PSC_POSXY_P", 2.0)]).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, MavlinkError::ParamUnknown { .. }), "{msg}");
    assert!(msg.contains("PSC_POSXY_P") && msg.contains("PSC_NE_POS_P"), "{msg}");
    assert_eq!(param_of(&fc, "PSC_NE_VEL_P"), Some(2.0), "the gain set first was put back");
}
