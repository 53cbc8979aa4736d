//! `fls fly` against real ArduCopter firmware: ArduCopter SITL (issue 11). Opt-in, because SITL is
//! built outside this repository and runs in real time:
//!
//! ```sh
//! FLS_SITL=/path/to/ardupilot/build/sitl/bin/arducopter \
//! FLS_SITL_DEFAULTS=/path/to/ardupilot/Tools/autotest/default_params/copter.parm \
//!     cargo test -p fls --test sitl -- --ignored --nocapture --test-threads 1
//! ```
//!
//! (`scripts/test` does this when `FLS_SITL` is set, and says plainly that these tests did not run
//! when it is not.) `FLS_SITL_DEFAULTS` defaults to `Tools/autotest/default_params/copter.parm`
//! beside the binary's `build/` folder; `tests/fixtures/sitl/extnav.parm` is added after it
//! (ExternalNav, no GPS), then the files of `FLS_SITL_EXTRA_DEFAULTS` (comma-separated; e.g.
//! `tests/fixtures/sitl/fls_outer_loops.parm`, the FLS's own position-controller gains).
//! `FLS_SITL_LETTERS` (default `N`) and `FLS_SITL_RUNS` (default 1) repeat the flight test for the
//! figures in docs/notes/sitl.md and docs/notes/accuracy.md; `FLS_SITL_PIPELINE` = `fls` (default:
//! `fls plan`'s exact profile with its acceleration feed-forward) or `paper` (the reference profile,
//! position + velocity only).
//!
//! The drone's localizer is stood in for by a thread that reads SITL's true pose (SIM_STATE, on
//! SITL's second MAVLink port) and writes it as the localizer's shared-memory record, which
//! `fls fly --position-source shm:PATH` forwards as ODOMETRY — the real drone's data path. The same
//! thread keeps the true path, against which Δ_Traj is measured (centroid-aligned).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, text, Kill};

use std::io::Write;
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fls_core::flight_log::{ViconFrame, ViconLog};
use fls_core::frames::{
    letter_from_ned, localizer_record_from_ned, ned_from_geodetic, Geodetic, DEFAULT_TAKEOFF_ALTITUDE_M,
};
use fls_core::shm::{encode_record, LocalizerRecord};
use fls_core::trajectory::Trajectory;
use fls_mavlink::ardupilot::*;
use fls_mavlink::MavHeader;
use fls_offboard::link::{encode, FrameReader};
use nalgebra::Point3;

/// SITL's home: `fls fly`'s default EKF origin (any fixed place works indoors).
const HOME: (f64, f64, f64) = (34.0205, -118.2856, 70.0);

/// The SITL binary and its defaults, or a panic that says what to set (an opt-in test that was
/// asked to run must not pass without its peer).
fn sitl_setup() -> (PathBuf, String) {
    let bin = std::env::var_os("FLS_SITL").map(PathBuf::from).expect(
        "FLS_SITL is not set: these tests need ArduCopter SITL (FLS_SITL=/path/to/arducopter); \
         they did not run",
    );
    assert!(bin.is_file(), "FLS_SITL={} is not a file", bin.display());
    let copter = std::env::var_os("FLS_SITL_DEFAULTS").map(PathBuf::from).unwrap_or_else(|| {
        // build/sitl/bin/arducopter → the source tree's copter defaults.
        let root = bin.ancestors().nth(4).map(Path::to_path_buf).unwrap_or_default();
        root.join("Tools/autotest/default_params/copter.parm")
    });
    assert!(
        copter.is_file(),
        "SITL defaults {} not found: set FLS_SITL_DEFAULTS to ArduPilot's Tools/autotest/default_params/copter.parm",
        copter.display()
    );
    let ours = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sitl/extnav.parm");
    let mut defaults = format!("{},{}", copter.display(), ours.display());
    if let Ok(extra) = std::env::var("FLS_SITL_EXTRA_DEFAULTS") {
        for f in extra.split(',').filter(|f| !f.is_empty()) {
            assert!(Path::new(f).is_file(), "FLS_SITL_EXTRA_DEFAULTS: {f} is not a file");
            defaults.push(',');
            defaults.push_str(f);
        }
    }
    (bin, defaults)
}

/// One SITL instance in its own folder (instance `i`: ports 5760 + 10·i and 5762 + 10·i).
struct Sitl {
    _child: Kill,
    instance: u16,
    dir: PathBuf,
}

impl Sitl {
    fn start(dir: &Path, instance: u16) -> Self {
        let (bin, defaults) = sitl_setup();
        let port = 5760 + 10 * instance;
        assert!(
            std::net::TcpListener::bind(("0.0.0.0", port)).is_ok(),
            "port {port} is taken: is another ArduCopter SITL (instance {instance}) still running?"
        );
        let home = format!("{},{},{},0", HOME.0, HOME.1, HOME.2);
        let log = std::fs::File::create(dir.join("sitl.log")).unwrap();
        let child = Command::new(bin)
            .current_dir(dir)
            .args(["--model", "quad", "--speedup", "1", "--home", &home, "--defaults", &defaults, "-w"])
            .args(["-I", &instance.to_string()])
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap();
        let sitl = Self { _child: Kill(child), instance, dir: dir.to_path_buf() };
        let deadline = Instant::now() + Duration::from_secs(20);
        while !sitl.log().contains("Waiting for connection") {
            assert!(Instant::now() < deadline, "SITL did not start:\n{}", sitl.log());
            std::thread::sleep(Duration::from_millis(100));
        }
        sitl
    }

    fn port(&self) -> u16 {
        5760 + 10 * self.instance
    }

    fn log(&self) -> String {
        std::fs::read_to_string(self.dir.join("sitl.log")).unwrap_or_default()
    }
}

/// What the truth thread shares with the test.
#[derive(Default)]
struct Truth {
    /// True positions, letter frame, Unix time.
    frames: Vec<ViconFrame>,
    /// Stop writing valid records (the localization failsafe).
    blackout: bool,
    /// A SIM_BATT_VOLTAGE to set now (the battery failsafe).
    set_battery_v: Option<f32>,
    /// Highest true altitude above the start, m.
    max_up_m: f64,
}

/// The stand-in localizer: SITL's true pose (SIM_STATE on SITL's second port) → the localizer's
/// shared-memory record at `shm`, written whole (temporary file and rename) each time.
fn truth_thread(port: u16, shm: PathBuf, truth: Arc<Mutex<Truth>>, stop: Arc<AtomicBool>) {
    let deadline = Instant::now() + Duration::from_secs(30);
    let stream = loop {
        match TcpStream::connect(("127.0.0.1", port)) {
            Ok(s) => break s,
            Err(_) if Instant::now() < deadline && !stop.load(Ordering::SeqCst) => {
                std::thread::sleep(Duration::from_millis(200));
            }
            Err(e) => panic!("SITL's second port {port}: {e}"),
        }
    };
    // Blocking reads: SITL sends on this port all the time (HEARTBEAT, then SIM_STATE at 100 Hz),
    // and closes it when it exits, which ends the thread.
    let mut writer = stream.try_clone().unwrap();
    let mut seq = 0u8;
    let mut send = |msg: &MavMessage| {
        let h = MavHeader { system_id: 255, component_id: 190, sequence: seq };
        seq = seq.wrapping_add(1);
        let _ = writer.write_all(&encode(h, msg));
    };
    // SIM_STATE (108) at 100 Hz.
    let interval = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        param1: 108.0,
        param2: 10_000.0,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    });
    let heartbeat = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        mavlink_version: 3,
        ..Default::default()
    });
    let mut frames = FrameReader::new(stream);
    let mut alt0: Option<f64> = None;
    let mut last_hb = Instant::now() - Duration::from_secs(2);
    let mut got_state = false;
    let tmp = shm.with_extension("tmp");
    while !stop.load(Ordering::SeqCst) {
        if last_hb.elapsed() > Duration::from_secs(1) {
            last_hb = Instant::now();
            send(&heartbeat);
            if !got_state {
                send(&interval);
            }
        }
        if let Some(v) = truth.lock().unwrap().set_battery_v.take() {
            let mut id = [0u8; 16];
            id[..16].copy_from_slice(b"SIM_BATT_VOLTAGE");
            send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
                param_value: v,
                target_system: 1,
                target_component: 1,
                param_id: id.into(),
                param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
            }));
        }
        let Ok((_, msg)) = frames.next_frame() else { return };
        let MavMessage::SIM_STATE(s) = msg else { continue };
        got_state = true;
        let (lat, lon) = (f64::from(s.lat_int) * 1e-7, f64::from(s.lon_int) * 1e-7);
        let alt = f64::from(s.alt);
        let a0 = *alt0.get_or_insert(alt);
        // Flat earth around SITL's home; down from the height the vehicle started at, so that the
        // record says z = 0 on the ground (NOTES.md's height-datum trap).
        let home = Geodetic { lat_deg: HOME.0, lon_deg: HOME.1, alt_m: a0 };
        let ned = ned_from_geodetic(&Geodetic { lat_deg: lat, lon_deg: lon, alt_m: alt }, &home).coords;
        let unix = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs_f64();
        let blackout = {
            let mut t = truth.lock().unwrap();
            let p = letter_from_ned(&Point3::from(ned), DEFAULT_TAKEOFF_ALTITUDE_M);
            t.frames.push(ViconFrame { t_s: unix, tvec: [p.x, p.y, p.z] });
            t.max_up_m = t.max_up_m.max(-ned.z);
            t.blackout
        };
        let xyz = localizer_record_from_ned(&ned);
        let rec = LocalizerRecord {
            valid: !blackout,
            xyz_m: [xyz.x as f32, xyz.y as f32, xyz.z as f32],
            rpy_rad: [s.roll, s.pitch, s.yaw],
            timestamp_s: Some(unix),
        };
        std::fs::write(&tmp, encode_record(&rec)).unwrap();
        std::fs::rename(&tmp, &shm).unwrap();
    }
}

/// The letter with the paper's settings, the trajectory `fls illuminate LETTER` flies: constant
/// 0.25 m/s for S and O, up to 0.75 m/s at 0.1 m/s² for the others. `FLS_SITL_PIPELINE=paper`: the
/// reference profile, position + velocity (`--pipeline paper`); `fls`: the reference timing with the
/// acceleration feed-forward and a smooth return, flown with the tracking levers (`--pipeline fls`).
fn plan(dir: &Path, letter: &str) -> PathBuf {
    let out = dir.join(format!("{letter}.json"));
    let paper: &[&str] = if matches!(letter, "S" | "O") { &["--speed", "0.25", "--accel", "0"] } else { &[] };
    let profile: &[&str] = match std::env::var("FLS_SITL_PIPELINE").as_deref() {
        Ok("paper") => &["--profile", "reference"],
        Ok("fls") => &["--profile", "reference", "--feed-forward", "--smooth-return", "--even-spacing"],
        Err(_) => &[],
        Ok(other) => panic!("FLS_SITL_PIPELINE={other}: use fls or paper"),
    };
    let o = Command::new(fls())
        .args(["plan", letter])
        .args(paper)
        .args(profile)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// One flight of `letter` on a fresh SITL: its output, summary and true-path Δ_Traj.
struct Flight {
    out: Output,
    summary: serde_json::Value,
    truth_mm: Option<f64>,
    estimate_mm: Option<f64>,
    max_up_m: f64,
    sitl_log: String,
    elapsed_s: f64,
}

/// Flies `trajectory` on a fresh SITL with `fls fly`; `during` runs on the truth record while
/// the flight goes on (failsafe tests).
fn fly_on_sitl(
    dir: &Path,
    trajectory: &Path,
    extra: &[&str],
    during: impl FnOnce(&Arc<Mutex<Truth>>, &Path) + Send + 'static,
) -> Flight {
    let sitl = Sitl::start(dir, 0);
    let shm = dir.join("pos_shared_mem");
    let truth = Arc::new(Mutex::new(Truth::default()));
    let stop = Arc::new(AtomicBool::new(false));
    let log = dir.join("fly");
    let started = Instant::now();
    let child = Command::new(fls())
        .args(["fly", "--connect", &format!("tcp:127.0.0.1:{}", sitl.port()), "--trajectory"])
        .arg(trajectory)
        .arg("--position-source")
        .arg(format!("shm:{}", shm.display()))
        .arg("--log")
        .arg(&log)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = {
        let (truth, stop, shm) = (truth.clone(), stop.clone(), shm.clone());
        let port = sitl.port() + 2;
        std::thread::spawn(move || truth_thread(port, shm, truth, stop))
    };
    let watcher = {
        let (truth, log) = (truth.clone(), log.clone());
        std::thread::spawn(move || during(&truth, &log))
    };
    let id = child.id();
    let watchdog = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_secs(300));
        let _ = Command::new("kill").arg("-9").arg(id.to_string()).status();
    });
    let out = child.wait_with_output().unwrap();
    drop(watchdog);
    let _ = watcher.join();
    stop.store(true, Ordering::SeqCst);
    let _ = t.join();
    let elapsed_s = started.elapsed().as_secs_f64();
    std::thread::sleep(Duration::from_millis(500));
    let sitl_log = sitl.log();
    drop(sitl);
    let summary: serde_json::Value = std::fs::read(log.join("summary.json"))
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or(serde_json::Value::Null);
    let traj = Trajectory::read_reference_file(trajectory).unwrap();
    let truth = truth.lock().unwrap();
    let window =
        summary["trajectory_window_s"].as_array().zip(summary["start_unix_s"].as_f64()).map(|(w, t0)| {
            let a = w[0].as_f64().unwrap_or(0.0) + t0;
            let b = w[1].as_f64().unwrap_or(0.0) + t0;
            fls_metric::log::Window::new(a, b).unwrap()
        });
    let vicon = ViconLog { frames: truth.frames.clone() };
    let truth_mm = window.as_ref().and_then(|w| {
        fls_metric::log::vicon_form(&vicon, &traj, &fls_metric::DeltaOptions::default(), Some(w))
            .ok()
            .map(|r| r.delta_traj_m * 1e3)
    });
    let estimate_mm = summary["delta_traj_estimate_mm"].as_f64();
    Flight { out, summary, truth_mm, estimate_mm, max_up_m: truth.max_up_m, sitl_log, elapsed_s }
}

fn assert_landed_without_panic(f: &Flight) {
    assert!(!f.sitl_log.contains("PANIC"), "SITL panicked:\n{}", f.sitl_log);
    assert!(f.summary["landed"].as_bool() == Some(true), "not landed: {}\n{}", f.summary, text(&f.out));
    assert!(text(&f.out).contains("landed"), "{}", text(&f.out));
}

#[test]
#[ignore = "needs ArduCopter SITL: set FLS_SITL=/path/to/arducopter (scripts/test runs it then)"]
fn sitl_flies_letters_and_lands() {
    let letters = std::env::var("FLS_SITL_LETTERS").unwrap_or_else(|_| "N".into());
    let runs: u32 = std::env::var("FLS_SITL_RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(1);
    for letter in letters.split(',').map(str::trim).filter(|l| !l.is_empty()) {
        for run in 1..=runs {
            let dir = tempfile::tempdir().unwrap();
            let traj = plan(dir.path(), letter);
            let levers: &[&str] = match std::env::var("FLS_SITL_PIPELINE").as_deref() {
                Ok("fls") => &["--levers", "fullpass,rehearsal,lead,gains"],
                _ => &[],
            };
            let f = fly_on_sitl(dir.path(), &traj, levers, |_, _| {});
            assert!(
                f.out.status.success(),
                "fls fly failed:\n{}\nFC said: {}\nSITL:\n{}",
                text(&f.out),
                f.summary["statustext"],
                f.sitl_log
            );
            assert_landed_without_panic(&f);
            if !levers.is_empty() {
                // `gains`: ArduCopter confirmed each PARAM_SET and took the old values back.
                assert!(text(&f.out).contains("parameters put back"), "{}", text(&f.out));
            }
            let truth_mm = f.truth_mm.expect("a true path in the trajectory window");
            // `fls fly` asked SITL for SIM_STATE on its own link too: its log's true path and
            // this test's (SIM_STATE on the second port) are the same flight.
            assert_eq!(f.summary["true_positions"], true, "{}", f.summary);
            let fly_truth_mm = f.summary["delta_traj_mm"].as_f64().unwrap();
            println!(
                "SITL {letter} run {run}: Δ_Traj true path {truth_mm:.1} mm (fls fly's own: {fly_truth_mm:.1}), FC estimate {:.1} mm, top {:.3} m, {:.0} s",
                f.estimate_mm.unwrap_or(f64::NAN),
                f.max_up_m,
                f.elapsed_s
            );
            assert!(
                (fly_truth_mm - truth_mm).abs() <= 0.15 * truth_mm + 1.0,
                "fls fly's true path {fly_truth_mm:.1} mm vs the second port's {truth_mm:.1} mm"
            );
            // It followed the letter: the paper's own figures are 42–56 mm.
            assert!(truth_mm < 80.0, "{letter}: Δ_Traj of the true path {truth_mm:.1} mm");
            // And at the right height: the takeoff altitude plus the letter (no height-datum offset).
            let traj = Trajectory::read_reference_file(&traj).unwrap();
            let top = traj.setpoints().map(|s| s.position.z).fold(f64::MIN, f64::max);
            assert!(
                (f.max_up_m - (top + DEFAULT_TAKEOFF_ALTITUDE_M)).abs() < 0.15,
                "top {:.3} m",
                f.max_up_m
            );
        }
    }
}

/// Flies N on SITL, does `fault` to the truth thread 25 s after the start (airborne, in the
/// approach or the passes), and checks that `fls fly` named the failsafe, landed and disarmed.
fn failsafe_on_sitl(name: &str, fault: impl FnOnce(&mut Truth) + Send + 'static) {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan(dir.path(), "N");
    let f = fly_on_sitl(dir.path(), &traj, &[], move |truth, _| {
        std::thread::sleep(Duration::from_secs(25));
        fault(&mut truth.lock().unwrap());
    });
    assert_landed_without_panic(&f);
    let all = text(&f.out);
    assert!(all.to_lowercase().contains(name), "the {name} failsafe is named:\n{all}");
    println!("SITL {name} failsafe: {}", all.lines().last().unwrap_or_default());
}

#[test]
#[ignore = "needs ArduCopter SITL: set FLS_SITL=/path/to/arducopter (scripts/test runs it then)"]
fn sitl_battery_failsafe_lands_and_disarms() {
    // The simulated battery drops to 7.0 V: below 3.7 V a cell for the 2-cell default.
    failsafe_on_sitl("battery", |t| t.set_battery_v = Some(7.0));
}

#[test]
#[ignore = "needs ArduCopter SITL: set FLS_SITL=/path/to/arducopter (scripts/test runs it then)"]
fn sitl_localization_failsafe_lands_and_disarms() {
    // The localizer stops giving valid records.
    failsafe_on_sitl("localization", |t| t.blackout = true);
}
