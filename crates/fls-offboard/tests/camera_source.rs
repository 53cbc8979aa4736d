//! `CameraSource` on fake frame sources: the reference data set's frames (fls-vision's fixtures,
//! with ground truth) and rendered flights. NED positions against the ground truth converted by
//! the DESIGN §2 rule, rejected frames, the attitude prior from the flight controller, the thread's
//! end; and `MavlinkVehicle` handing ATTITUDE to its position source.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fls_core::frames::ned_from_localizer_record;
use fls_mavlink::ardupilot::*;
use fls_mavlink::MavHeader;
use fls_offboard::camera_source::{CameraSource, CameraSourceConfig, CameraStats, PipelineConfig};
use fls_offboard::led::LogLed;
use fls_offboard::link::{self, Transport};
use fls_offboard::mavlink_vehicle::{FcAttitude, LinkConfig, MavlinkVehicle, PositionSample, PositionSource};
use fls_vision::source::{load_gray, Frame, FrameSource, GrayFrame};
use fls_vision::{CameraConfig, LocalizerParams, Pose, VisionError};
use nalgebra::{Point3, Rotation3, Vector3};
use serde_json::Value;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fls-vision/tests/fixtures")
}

fn config() -> CameraConfig {
    CameraConfig::load(&fixtures().join("innomaker_gs_camera_config.json")).unwrap()
}

/// Frames handed over one at a time by the test; ends when the sender is dropped or nothing comes
/// for 5 s (so a failing test cannot leave the camera thread waiting forever).
struct Channel {
    rx: Receiver<(GrayFrame, Option<f64>)>,
    current: Option<GrayFrame>,
    name: String,
}

impl FrameSource for Channel {
    fn next_frame(&mut self) -> fls_vision::Result<Option<Frame<'_>>> {
        let Ok((frame, timestamp_s)) = self.rx.recv_timeout(Duration::from_secs(5)) else { return Ok(None) };
        let frame = self.current.insert(frame);
        Ok(Some(Frame { view: frame.view(), timestamp_s, name: &self.name }))
    }
}

fn channel_source(settings: CameraSourceConfig) -> (Sender<(GrayFrame, Option<f64>)>, CameraSource) {
    let (tx, rx) = channel();
    let source = Channel { rx, current: None, name: "fake".into() };
    (tx, CameraSource::spawn(source, &config(), settings).unwrap())
}

fn wait_for(cam: &CameraSource, what: impl Fn(&CameraStats) -> bool) -> CameraStats {
    let t0 = Instant::now();
    loop {
        let s = cam.stats();
        if what(&s) {
            return s;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "camera thread stuck: {s:?}");
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Sends one frame and returns what `poll` gives once the thread has processed it.
fn feed(
    tx: &Sender<(GrayFrame, Option<f64>)>,
    cam: &mut CameraSource,
    frame: GrayFrame,
) -> Option<PositionSample> {
    let n = cam.stats().frames;
    tx.send((frame, None)).unwrap();
    wait_for(cam, |s| s.frames > n);
    cam.poll()
}

struct Truth {
    file: String,
    expect_valid: bool,
    ned_m: Point3<f64>,
    rpy_rad: (f64, f64, f64),
}

/// The data set's frames with the truth in NED by the DESIGN §2 rule: the true `tvec` levelled
/// with the true roll and pitch (`Ry(pitch) Rx(roll) tvec`, what our localizer writes to the
/// record), then the reference controller's `(y, −x, −z)`.
fn truths() -> Vec<Truth> {
    let gt: Value =
        serde_json::from_str(&std::fs::read_to_string(fixtures().join("ground_truth.json")).unwrap())
            .unwrap();
    gt["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            let v = |k: &str, i: usize| f[k][i].as_f64().unwrap();
            let tvec = Vector3::new(v("tvec_m", 0), v("tvec_m", 1), v("tvec_m", 2));
            let rpy = (
                v("roll_pitch_yaw_deg", 0).to_radians(),
                v("roll_pitch_yaw_deg", 1).to_radians(),
                v("roll_pitch_yaw_deg", 2).to_radians(),
            );
            let record = Rotation3::from_euler_angles(rpy.0, rpy.1, 0.0) * tvec;
            Truth {
                file: f["file"].as_str().unwrap().to_string(),
                expect_valid: f["expect_valid"].as_bool().unwrap(),
                ned_m: Point3::from(ned_from_localizer_record(&record)),
                rpy_rad: rpy,
            }
        })
        .collect()
}

fn frame(file: &str) -> GrayFrame {
    load_gray(&fixtures().join("frames").join(file)).unwrap()
}

/// The flight controller's body roll and pitch for a camera attitude (marker frame), with the
/// drone's mount written out independently of the crate: camera x = body right, camera y = body
/// tail, optical axis = body down, i.e. `ned_from_body = Rz(90°) · marker_from_camera · Rz(−90°)`
/// for the marker laid x east, y south.
fn fc_attitude_for_camera(roll: f64, pitch: f64, yaw: f64) -> FcAttitude {
    let quarter = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    let ned_from_body = quarter * Rotation3::from_euler_angles(roll, pitch, yaw) * quarter.inverse();
    let (r, p, y) = ned_from_body.euler_angles();
    FcAttitude { roll_rad: r, pitch_rad: p, yaw_rad: y, received: Instant::now() }
}

fn unfiltered(localizer: LocalizerParams) -> CameraSourceConfig {
    // The data set's frames are independent poses, not a flight: no filter across them.
    let pipeline = PipelineConfig { localizer, filter: None, ..PipelineConfig::default() };
    CameraSourceConfig { pipeline, ..CameraSourceConfig::default() }
}

#[test]
fn fixture_frames_give_the_ground_truth_in_ned_and_rejected_frames_give_none() {
    let (tx, mut cam) = channel_source(unfiltered(LocalizerParams::default()));
    let mut errors = Vec::new();
    for t in truths() {
        let got = feed(&tx, &mut cam, frame(&t.file));
        match (t.expect_valid, got) {
            (true, Some(s)) => errors.push((s.position_ned_m - t.ned_m).norm()),
            (false, None) => {}
            (want, got) => panic!("{}: expected valid = {want}, got {got:?}", t.file),
        }
    }
    let stats = cam.stats();
    assert_eq!((stats.frames, stats.localized, stats.with_prior), (14, 6, 0), "{stats:?}");
    errors.sort_by(f64::total_cmp);
    // fls-vision's fixture test: median below 30 mm without a prior (the nearest symmetric copy
    // there; the NED record needs no such choice).
    assert_eq!(errors.len(), 6);
    assert!(errors[errors.len() / 2] < 0.03, "NED errors without a prior, m: {errors:?}");
    drop(tx);
    assert!(wait_for(&cam, |s| s.ended).error.is_none());
}

#[test]
fn the_flight_controllers_attitude_is_the_prior_and_makes_every_fix_millimetre_accurate() {
    // As fls-vision's fixture test: the prior is the truth, taken as exact.
    let (tx, mut cam) = channel_source(unfiltered(LocalizerParams {
        attitude_sigma_rad: None,
        ..LocalizerParams::default()
    }));
    let mut worst: f64 = 0.0;
    for t in truths().iter().filter(|t| t.expect_valid) {
        let (r, p, y) = t.rpy_rad;
        cam.observe_attitude(Some(fc_attitude_for_camera(r, p, y)));
        let got = feed(&tx, &mut cam, frame(&t.file)).unwrap_or_else(|| panic!("{} rejected", t.file));
        worst = worst.max((got.position_ned_m - t.ned_m).norm());
    }
    assert_eq!(cam.stats().with_prior, 6);
    assert!(worst < 0.01, "worst NED error with the attitude prior: {worst} m");
    drop(tx);
}

#[test]
fn a_stale_attitude_is_not_used() {
    let (tx, mut cam) = channel_source(unfiltered(LocalizerParams::default()));
    let t = &truths()[0];
    let mut att = fc_attitude_for_camera(t.rpy_rad.0, t.rpy_rad.1, t.rpy_rad.2);
    att.received = Instant::now() - Duration::from_secs(1);
    cam.observe_attitude(Some(att));
    assert!(feed(&tx, &mut cam, frame(&t.file)).is_some());
    assert_eq!(cam.stats().with_prior, 0);
    drop(tx);
}

#[test]
fn poll_gives_only_the_newest_frame_once() {
    let (tx, mut cam) = channel_source(unfiltered(LocalizerParams::default()));
    let gt = truths();
    let valid = gt.iter().find(|t| t.expect_valid).unwrap();
    let decoy = gt.iter().rev().find(|t| !t.expect_valid).unwrap();
    assert!(feed(&tx, &mut cam, frame(&valid.file)).is_some());
    assert!(cam.poll().is_none(), "the same fix twice");
    // A valid frame followed by a rejected one before anyone polled: the newest says "no fix".
    let n = cam.stats().frames;
    tx.send((frame(&valid.file), None)).unwrap();
    tx.send((frame(&decoy.file), None)).unwrap();
    wait_for(&cam, |s| s.frames >= n + 2);
    assert!(cam.poll().is_none());
    drop(tx);
}

#[test]
fn the_filter_tracks_a_rendered_flight_and_the_timestamps_are_the_frames() {
    let cfg = config();
    let (tx, mut cam) = channel_source(CameraSourceConfig::default());
    let v = Vector3::new(0.3, -0.2, 0.0);
    let (roll, pitch, yaw) = (0.02, -0.03, 0.3);
    let dt = 1.0 / 120.0;
    let mut last = None;
    for i in 0..120u32 {
        let c = Point3::new(-0.15, 0.1, -1.2) + v * (f64::from(i) * dt);
        let pose = Pose::from_camera(c, roll, pitch, yaw);
        let image = fls_vision::render::render(&cfg, &pose, &Default::default(), 640, 480, u64::from(i));
        let n = cam.stats().frames;
        tx.send((image, Some(100.0 + f64::from(i) * dt))).unwrap();
        wait_for(&cam, |s| s.frames > n);
        let got = cam.poll().unwrap_or_else(|| panic!("frame {i} not localized"));
        let record = fls_vision::shm::record_xyz_from_pose(
            &pose,
            Some(fls_vision::AttitudePrior { roll_rad: roll, pitch_rad: pitch }),
        );
        last = Some((got, Point3::from(ned_from_localizer_record(&record)), i));
    }
    let (got, want, i) = last.unwrap();
    assert!((got.position_ned_m - want).norm() < 0.01, "{} vs {want}", got.position_ned_m);
    assert_eq!(got.timestamp_s, Some(100.0 + f64::from(i) * dt));
    drop(tx);
}

/// Repeats one frame forever; says when it is dropped (the camera thread owns it).
struct Endless {
    frame: GrayFrame,
    dropped: Arc<AtomicBool>,
}

impl FrameSource for Endless {
    fn next_frame(&mut self) -> fls_vision::Result<Option<Frame<'_>>> {
        std::thread::sleep(Duration::from_millis(1));
        Ok(Some(Frame { view: self.frame.view(), timestamp_s: None, name: "endless" }))
    }
}

impl Drop for Endless {
    fn drop(&mut self) {
        self.dropped.store(true, Ordering::SeqCst);
    }
}

#[test]
fn dropping_the_source_stops_its_thread() {
    let dropped = Arc::new(AtomicBool::new(false));
    let source = Endless { frame: frame("frame_0000.png"), dropped: dropped.clone() };
    let cam = CameraSource::spawn(source, &config(), CameraSourceConfig::default()).unwrap();
    let handle = cam.stats_handle();
    wait_for(&cam, |s| s.frames >= 3);
    drop(cam);
    // `drop` joined the thread, which dropped the frame source on its way out.
    assert!(dropped.load(Ordering::SeqCst));
    let after = handle.stats();
    assert!(after.ended && after.localized >= 3, "{after:?}");
    std::thread::sleep(Duration::from_millis(20));
    assert_eq!(handle.stats().frames, after.frames, "no frames after the drop");
}

struct Failing;
impl FrameSource for Failing {
    fn next_frame(&mut self) -> fls_vision::Result<Option<Frame<'_>>> {
        Err(VisionError::Camera { device: "/dev/video7".into(), reason: "no frame for 1.0 s".into() })
    }
}

#[test]
fn a_failing_frame_source_ends_the_thread_and_its_error_names_the_device() {
    let mut cam = CameraSource::spawn(Failing, &config(), CameraSourceConfig::default()).unwrap();
    let s = wait_for(&cam, |s| s.ended);
    assert!(s.error.as_deref().unwrap().contains("/dev/video7"), "{s:?}");
    assert!(cam.poll().is_none());
}

/// Records what the vehicle hands it.
struct Recorder(Arc<Mutex<Vec<Option<FcAttitude>>>>);
impl PositionSource for Recorder {
    fn poll(&mut self) -> Option<PositionSample> {
        None
    }
    fn observe_attitude(&mut self, attitude: Option<FcAttitude>) {
        self.0.lock().unwrap().push(attitude);
    }
}

#[test]
fn the_vehicle_hands_the_flight_controllers_attitude_to_its_position_source() {
    let header = MavHeader { system_id: 1, component_id: 1, sequence: 0 };
    let mut bytes = link::encode(
        header,
        &MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 4,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        }),
    );
    bytes.extend(link::encode(
        header,
        &MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: 0,
            roll: 0.1,
            pitch: -0.05,
            yaw: 1.5,
            rollspeed: 0.0,
            pitchspeed: 0.0,
            yawspeed: 0.0,
        }),
    ));
    let seen = Arc::new(Mutex::new(Vec::new()));
    let transport = Transport { reader: Box::new(Cursor::new(bytes)), writer: Box::new(std::io::sink()) };
    let vehicle = MavlinkVehicle::with_transport(
        transport,
        LinkConfig::default(),
        Some(Box::new(Recorder(seen.clone()))),
        Box::new(LogLed::default()),
        None,
        Arc::new(AtomicBool::new(false)),
    );
    let t0 = Instant::now();
    let got = loop {
        if let Some(Some(a)) = seen.lock().unwrap().last().copied() {
            break a;
        }
        assert!(t0.elapsed() < Duration::from_secs(2), "no attitude handed over: {:?}", seen.lock().unwrap());
        std::thread::sleep(Duration::from_millis(5));
    };
    drop(vehicle);
    assert!((got.roll_rad - 0.1).abs() < 1e-6 && (got.pitch_rad + 0.05).abs() < 1e-6, "{got:?}");
    assert!((got.yaw_rad - 1.5).abs() < 1e-6);
    assert!(got.received.elapsed() < Duration::from_secs(2));
}
