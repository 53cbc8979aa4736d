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
//!
//! Our defaults files are written with the drone's ArduCopter 4.5.7 names; SITL ignores a name it
//! does not have without a word. So before each SITL a probe instance boots with `copter.parm`
//! alone and reports its parameter list (PARAM_REQUEST_LIST, [`param_names`]; once per test
//! process), and each of our files is rewritten for those names by `fls_core::params::RENAMES`
//! (`translate_defaults`: 4.8's `PSC_NE_POS_P` for `PSC_POSXY_P`, `WP_SPD` in m/s for
//! `WPNAV_SPEED` in cm/s, …) into the flight's folder; a name the firmware has under neither
//! spelling stops the test, naming both. (`param_names` and the rewriting are tested in CI against
//! `fls sim serve --firmware 4.8.0` and `4.5.7`.)
//! `FLS_SITL_INSTANCE` (default 0) picks SITL's instance number, hence its ports (5760 + 10·i);
//! `FLS_SITL_KEEP=DIR` keeps each flight's folder (letters and failsafes) in `DIR`.
//! `FLS_SITL_LETTERS` (default `N`) and `FLS_SITL_RUNS` (default 1) repeat the flight test for the
//! figures in docs/notes/sitl.md and docs/notes/accuracy.md; `FLS_SITL_PIPELINE` = `fls` (default:
//! `fls plan`'s exact profile with its acceleration feed-forward) or `paper` (the reference profile,
//! position + velocity only).
//!
//! The drone's localizer is stood in for by a thread that reads SITL's true pose (SIM_STATE, on
//! SITL's second MAVLink port) and writes it as the localizer's shared-memory record, which
//! `fls fly --position-source shm:PATH` forwards as ODOMETRY — the real drone's data path.
//!
//! SIM_STATE's position is SITL's `Location`: latitude and longitude in 1e-7 degrees, altitude in
//! centimetres, so steps of 11.1 mm north, 9.2 mm east (at the test's home) and 10 mm up, and a
//! moving vehicle's steps trail it by half a step on average (SITL truncates them towards zero from
//! an origin it moves once a second). Fed back as they are, the steps make SITL's quad wander by
//! 1–1.5 cm (σ) in a hover (docs/notes/sitl.md). So by default the thread feeds SIM_STATE's velocity
//! integrated and pulled towards the stepped position, shifted by that half step, with a 2 s time
//! constant (a complementary filter, [`Smoother`]); `FLS_SITL_FEED=quantized` feeds the steps, as
//! these tests did before 2026-12-24.
//!
//! Δ_Traj is measured on SITL's **exact** path: the SIM2 record of its DataFlash log, the physics
//! model's position from home in double-precision metres (read with pymavlink by
//! `tests/fixtures/sitl/sim2_csv.py`), put on the Unix clock by the `time_boot_ms` of the ATTITUDE
//! messages the thread received. It is also measured on SIM_STATE's stepped path, which is what
//! `fls fly`'s own log holds. The letter test checks the clock: the stepped path must match the
//! exact one best within 20 ms of its stamps.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, free_port, text, wait_listening, Kill};

use std::collections::BTreeSet;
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

/// The SITL binary, ArduPilot's copter defaults, and our defaults files (extnav.parm, then the
/// files of `FLS_SITL_EXTRA_DEFAULTS`), or a panic that says what to set (an opt-in test that was
/// asked to run must not pass without its peer).
fn sitl_setup() -> (PathBuf, PathBuf, Vec<PathBuf>) {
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
    let mut ours = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sitl/extnav.parm")];
    if let Ok(extra) = std::env::var("FLS_SITL_EXTRA_DEFAULTS") {
        for f in extra.split(',').filter(|f| !f.is_empty()) {
            assert!(Path::new(f).is_file(), "FLS_SITL_EXTRA_DEFAULTS: {f} is not a file");
            ours.push(PathBuf::from(f));
        }
    }
    (bin, copter, ours)
}

/// Our defaults files rewritten for a firmware with the parameters `known` into `dir` (same file
/// names), or the error of the first name the firmware has under neither spelling.
fn defaults_for(known: &BTreeSet<String>, ours: &[PathBuf], dir: &Path) -> Result<Vec<PathBuf>, String> {
    ours.iter()
        .map(|f| {
            let text = std::fs::read_to_string(f).map_err(|e| format!("{}: {e}", f.display()))?;
            let what = f.display().to_string();
            let out = fls_core::params::translate_defaults(&text, &what, &|n| known.contains(n))
                .map_err(|e| e.to_string())?;
            let to = dir.join(f.file_name().unwrap_or_default());
            std::fs::write(&to, out).map_err(|e| format!("{}: {e}", to.display()))?;
            Ok(to)
        })
        .collect()
}

/// Every parameter name an autopilot on 127.0.0.1:`port` reports: PARAM_REQUEST_LIST, then
/// PARAM_REQUEST_READ by index for any the list skipped, until all `param_count` have come.
fn param_names(port: u16, timeout: Duration) -> Result<BTreeSet<String>, String> {
    let deadline = Instant::now() + timeout;
    let stream = loop {
        match TcpStream::connect(("127.0.0.1", port)) {
            Ok(s) => break s,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(200)),
            Err(e) => return Err(format!("port {port}: {e}")),
        }
    };
    stream.set_read_timeout(Some(Duration::from_millis(200))).map_err(|e| e.to_string())?;
    let mut writer = stream.try_clone().map_err(|e| e.to_string())?;
    let mut seq = 0u8;
    let mut send = |msg: &MavMessage| {
        let h = MavHeader { system_id: 255, component_id: 190, sequence: seq };
        seq = seq.wrapping_add(1);
        let _ = writer.write_all(&encode(h, msg));
    };
    let heartbeat = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        mavlink_version: 3,
        ..Default::default()
    });
    let list =
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA { target_system: 1, target_component: 1 });
    let mut frames = FrameReader::new(stream);
    let mut by_index: std::collections::BTreeMap<u16, String> = Default::default();
    let mut count: Option<u16> = None;
    let mut last_new = Instant::now();
    let mut asked = Instant::now() - Duration::from_secs(10);
    while Instant::now() < deadline {
        if asked.elapsed() > Duration::from_secs(1) && last_new.elapsed() > Duration::from_millis(500) {
            send(&heartbeat);
            match count {
                None => send(&list),
                Some(n) => {
                    for i in (0..n).filter(|i| !by_index.contains_key(i)).take(50) {
                        send(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                            param_index: i as i16,
                            target_system: 1,
                            target_component: 1,
                            param_id: [0u8; 16].into(),
                        }));
                    }
                }
            }
            asked = Instant::now();
        }
        let Ok((_, msg)) = frames.next_frame() else { continue };
        if let MavMessage::PARAM_VALUE(p) = msg {
            let name: String = p.param_id[..].iter().take_while(|b| **b != 0).map(|b| *b as char).collect();
            count = Some(p.param_count);
            if by_index.insert(p.param_index, name).is_none() {
                last_new = Instant::now();
            }
            if by_index.len() >= usize::from(p.param_count) {
                return Ok(by_index.into_values().collect());
            }
        }
    }
    Err(format!(
        "port {port}: {} of {} parameters in {:.0} s",
        by_index.len(),
        count.map_or("?".to_string(), |c| c.to_string()),
        timeout.as_secs_f64()
    ))
}

/// The parameter names of the SITL binary `bin`, from a probe instance booted with ArduPilot's
/// copter defaults alone (once per test process: the binary does not change).
fn sitl_param_names(bin: &Path, copter: &Path, dir: &Path, instance: u16) -> BTreeSet<String> {
    static KNOWN: std::sync::OnceLock<BTreeSet<String>> = std::sync::OnceLock::new();
    KNOWN
        .get_or_init(|| {
            let probe = dir.join("probe");
            std::fs::create_dir_all(&probe).unwrap();
            let copter = copter.display().to_string();
            let sitl = Sitl::launch(bin, &copter, &probe, instance);
            param_names(sitl.port(), Duration::from_secs(60))
                .unwrap_or_else(|e| panic!("SITL's parameter list: {e}\n{}", sitl.log()))
        })
        .clone()
}

/// With `FLS_SITL_KEEP=DIR`, a flight's folder (plan, `fls fly`'s log, SITL's log and DataFlash
/// log, the true paths as `vicon.json` files) is copied to `DIR/<name>` when the flight is over, pass or fail.
struct Keep(PathBuf, String);

impl Drop for Keep {
    fn drop(&mut self) {
        if let Some(keep) = std::env::var_os("FLS_SITL_KEEP") {
            let to = Path::new(&keep).join(&self.1);
            let _ = std::fs::remove_dir_all(&to);
            let _ = std::fs::create_dir_all(&keep);
            let status = Command::new("cp").arg("-r").arg(&self.0).arg(&to).status();
            eprintln!("FLS_SITL_KEEP: {} → {} ({status:?})", self.0.display(), to.display());
        }
    }
}

/// The SITL instance the tests start (`FLS_SITL_INSTANCE`, default 0): another number lets a second
/// run of these tests fly beside the first.
fn sitl_instance() -> u16 {
    std::env::var("FLS_SITL_INSTANCE").map_or(0, |i| {
        i.parse().unwrap_or_else(|_| panic!("FLS_SITL_INSTANCE={i}: use a small whole number"))
    })
}

/// One SITL instance in its own folder (instance `i`: ports 5760 + 10·i and 5762 + 10·i).
struct Sitl {
    _child: Kill,
    instance: u16,
    dir: PathBuf,
}

impl Sitl {
    /// SITL with ArduPilot's copter defaults and ours, written for the firmware's parameter names.
    fn start(dir: &Path, instance: u16) -> Self {
        let (bin, copter, ours) = sitl_setup();
        let known = sitl_param_names(&bin, &copter, dir, instance);
        let ours = defaults_for(&known, &ours, dir).unwrap_or_else(|e| panic!("SITL defaults: {e}"));
        let mut defaults = copter.display().to_string();
        for f in &ours {
            defaults.push(',');
            defaults.push_str(&f.display().to_string());
        }
        Self::launch(&bin, &defaults, dir, instance)
    }

    fn launch(bin: &Path, defaults: &str, dir: &Path, instance: u16) -> Self {
        let port = 5760 + 10 * instance;
        assert!(
            std::net::TcpListener::bind(("0.0.0.0", port)).is_ok(),
            "port {port} is taken: is another ArduCopter SITL (instance {instance}) still running?"
        );
        let home = format!("{},{},{},0", HOME.0, HOME.1, HOME.2);
        let log = std::fs::File::create(dir.join("sitl.log")).unwrap();
        let child = Command::new(bin)
            .current_dir(dir)
            .args(["--model", "quad", "--speedup", "1", "--home", &home, "--defaults", defaults, "-w"])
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
    /// True positions as SIM_STATE gives them (1-cm steps), letter frame, Unix time.
    frames: Vec<ViconFrame>,
    /// The same smoothed ([`Smoother`]), whether fed or not.
    smoothed: Vec<ViconFrame>,
    /// (SITL's boot time, s; Unix time of arrival, s) of each ATTITUDE on the second port: SITL's
    /// clock against ours, to put its log's SIM2 records on the Unix clock.
    clock: Vec<(f64, f64)>,
    /// Stop writing valid records (the localization failsafe).
    blackout: bool,
    /// A SIM_BATT_VOLTAGE to set now (the battery failsafe).
    set_battery_v: Option<f32>,
    /// Highest true altitude above the start, m.
    max_up_m: f64,
    /// The latest true altitude above the start, m.
    up_m: f64,
}

/// SIM_STATE's latitude and longitude steps at [`HOME`], m: one 1e-7-degree step each, through
/// the same flat-earth conversion the thread uses.
fn location_steps_m() -> [f64; 2] {
    let home = Geodetic { lat_deg: HOME.0, lon_deg: HOME.1, alt_m: 0.0 };
    let step =
        ned_from_geodetic(&Geodetic { lat_deg: HOME.0 + 1e-7, lon_deg: HOME.1 + 1e-7, alt_m: 0.0 }, &home);
    [step.x, step.y]
}

/// SIM_STATE's velocity integrated (trapezoids, arrival times) and pulled towards its stepped
/// position with time constant [`Smoother::TAU_S`]: the steps' error averages out once the
/// vehicle moves (it crosses a step many times a second), the velocity's drift is pulled back.
///
/// The steps are not rounded but **truncated towards zero**, from an origin SITL moves to the
/// (stepped) vehicle once a second (`Aircraft::update_position` → `Location::offset_latlng`, SITL
/// 4.7): moving, the reported position trails the true one by half a step on average (in flight,
/// 4.5–5.1 mm along the letter's axis, opposite signs for the two directions). So horizontally the
/// stepped position is first moved half a step along the net displacement of the last second (in
/// proportion below half a step), which an unmoving axis leaves alone.
#[derive(Default)]
struct Smoother {
    last: Option<(f64, [f64; 3], [f64; 3])>,
    /// (arrival time, north and east velocity) over the last [`Smoother::REBASE_S`].
    recent: std::collections::VecDeque<(f64, [f64; 2])>,
}

impl Smoother {
    const TAU_S: f64 = 2.0;
    /// How often SITL moves its location's origin to the vehicle, s.
    const REBASE_S: f64 = 1.0;

    /// The smoothed north, east, down for a stepped `ned` and velocity `v_ned` that came at `t_s`.
    fn update(&mut self, t_s: f64, ned: [f64; 3], v_ned: [f64; 3]) -> [f64; 3] {
        self.recent.push_back((t_s, [v_ned[0], v_ned[1]]));
        while self.recent.front().is_some_and(|&(t, _)| t < t_s - Self::REBASE_S) {
            self.recent.pop_front();
        }
        let moved =
            self.recent.iter().zip(self.recent.iter().skip(1)).fold([0.0; 2], |d, ((t0, v0), (t1, v1))| {
                [0, 1].map(|i| d[i] + 0.5 * (v0[i] + v1[i]) * (t1 - t0))
            });
        let steps = location_steps_m();
        let mut ned = ned;
        for i in 0..2 {
            let half = 0.5 * steps[i];
            ned[i] += half * (moved[i] / half).clamp(-1.0, 1.0);
        }
        let out = match self.last {
            None => ned,
            Some((t0, p, v0)) => {
                let dt = (t_s - t0).clamp(0.0, 0.1);
                let k = (dt / Self::TAU_S).min(1.0);
                [0, 1, 2].map(|i| {
                    let predicted = p[i] + 0.5 * (v0[i] + v_ned[i]) * dt;
                    predicted + k * (ned[i] - predicted)
                })
            }
        };
        self.last = Some((t_s, out, v_ned));
        out
    }
}

/// Whether the stand-in localizer feeds SIM_STATE's smoothed path (the default) or its steps
/// (`FLS_SITL_FEED=quantized`, how these tests fed SITL before 2026-12-24).
fn feed_smoothed() -> bool {
    match std::env::var("FLS_SITL_FEED").as_deref() {
        Ok("quantized") => false,
        Err(_) | Ok("smoothed") => true,
        Ok(other) => panic!("FLS_SITL_FEED={other}: use quantized or smoothed"),
    }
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
    // SIM_STATE (108) at 100 Hz, ATTITUDE (30, SITL's clock) at 50 Hz.
    let interval = |id: f32, us: f32| {
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            param1: id,
            param2: us,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        })
    };
    let smoothed = feed_smoothed();
    let mut smoother = Smoother::default();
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
                send(&interval(108.0, 10_000.0));
                send(&interval(30.0, 20_000.0));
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
        let unix = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs_f64();
        let s = match msg {
            MavMessage::SIM_STATE(s) => s,
            MavMessage::ATTITUDE(a) => {
                truth.lock().unwrap().clock.push((f64::from(a.time_boot_ms) * 1e-3, unix));
                continue;
            }
            _ => continue,
        };
        got_state = true;
        let (lat, lon) = (f64::from(s.lat_int) * 1e-7, f64::from(s.lon_int) * 1e-7);
        let alt = f64::from(s.alt);
        let a0 = *alt0.get_or_insert(alt);
        // Flat earth around SITL's home; down from the height the vehicle started at, so that the
        // record says z = 0 on the ground (NOTES.md's height-datum trap).
        let home = Geodetic { lat_deg: HOME.0, lon_deg: HOME.1, alt_m: a0 };
        let ned = ned_from_geodetic(&Geodetic { lat_deg: lat, lon_deg: lon, alt_m: alt }, &home).coords;
        let v = [s.vn, s.ve, s.vd].map(f64::from);
        let smooth = nalgebra::Vector3::from(smoother.update(unix, [ned.x, ned.y, ned.z], v));
        let fed = if smoothed { smooth } else { ned };
        let blackout = {
            let mut t = truth.lock().unwrap();
            let p = letter_from_ned(&Point3::from(ned), DEFAULT_TAKEOFF_ALTITUDE_M);
            t.frames.push(ViconFrame { t_s: unix, tvec: [p.x, p.y, p.z] });
            let p = letter_from_ned(&Point3::from(smooth), DEFAULT_TAKEOFF_ALTITUDE_M);
            t.smoothed.push(ViconFrame { t_s: unix, tvec: [p.x, p.y, p.z] });
            t.max_up_m = t.max_up_m.max(-ned.z);
            t.up_m = -ned.z;
            t.blackout
        };
        let xyz = localizer_record_from_ned(&fed);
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

/// SITL's exact true path (SIM2 in its DataFlash log, `sim2_csv.py`) on the Unix clock, letter
/// frame, every 4th record (SITL writes it at 400 Hz); `None` when SITL left no log or pymavlink
/// cannot read it. `clock` is the truth thread's (SITL boot time, Unix arrival) pairs: the offset
/// of the two clocks is the smallest arrival − boot within a second of each record (the arrival
/// only ever lags).
fn exact_path(dir: &Path, clock: &[(f64, f64)]) -> Option<ViconLog> {
    let logs = dir.join("logs");
    let number = std::fs::read_to_string(logs.join("LASTLOG.TXT")).ok()?;
    let bin = logs.join(format!("{:08}.BIN", number.trim().parse::<u32>().ok()?));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sitl/sim2_csv.py");
    let out = Command::new("python3").arg(script).arg(&bin).output().ok()?;
    if !out.status.success() {
        eprintln!("sim2_csv.py on {}: {}", bin.display(), String::from_utf8_lossy(&out.stderr));
        return None;
    }
    let mut clock: Vec<(f64, f64)> = clock.iter().map(|&(boot, unix)| (boot, unix - boot)).collect();
    clock.sort_by(|a, b| a.0.total_cmp(&b.0));
    let offset_at = |boot: f64| {
        let from = clock.partition_point(|c| c.0 < boot - 1.0);
        let to = clock.partition_point(|c| c.0 <= boot + 1.0);
        clock[from..to].iter().map(|c| c.1).reduce(f64::min)
    };
    let mut down0 = None;
    let mut frames = Vec::new();
    for line in String::from_utf8_lossy(&out.stdout).lines().skip(1).step_by(4) {
        let v: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
        let [boot, n, e, d] = v[..] else { continue };
        let Some(offset) = offset_at(boot) else { continue };
        // Down from where the vehicle stood at the log's start, as the stepped path's.
        let d0 = *down0.get_or_insert(d);
        let p = letter_from_ned(&Point3::new(n, e, d - d0), DEFAULT_TAKEOFF_ALTITUDE_M);
        frames.push(ViconFrame { t_s: boot + offset, tvec: [p.x, p.y, p.z] });
    }
    (!frames.is_empty()).then_some(ViconLog { frames })
}

/// A true path kept in the flight's folder as a `vicon.json` (Unix time, letter frame), which
/// `fls metric` and the other readers of that format take.
fn write_path(path: &Path, log: &ViconLog) {
    log.write_json(std::fs::File::create(path).unwrap()).unwrap();
}

/// The mean offset and RMS distance about it, m, between `stepped` and `exact` (interpolated)
/// when `exact` is read `shift_s` later: the check of [`exact_path`]'s clock.
fn apart(stepped: &[ViconFrame], exact: &[ViconFrame], shift_s: f64) -> ([f64; 3], f64) {
    let mut d = Vec::with_capacity(stepped.len());
    for f in stepped {
        let t = f.t_s + shift_s;
        let i = exact.partition_point(|x| x.t_s < t);
        if i == 0 || i >= exact.len() {
            continue;
        }
        let (a, b) = (&exact[i - 1], &exact[i]);
        let w = (t - a.t_s) / (b.t_s - a.t_s);
        d.push([0, 1, 2].map(|k| f.tvec[k] - (a.tvec[k] + w * (b.tvec[k] - a.tvec[k]))));
    }
    let n = d.len().max(1) as f64;
    let mean = [0, 1, 2].map(|k| d.iter().map(|x| x[k]).sum::<f64>() / n);
    let rms =
        (d.iter().map(|x| (0..3).map(|k| (x[k] - mean[k]).powi(2)).sum::<f64>()).sum::<f64>() / n).sqrt();
    (mean, rms)
}

/// The shift in −0.2…0.2 s (2 ms grid) at which `exact` read later matches `path` best.
fn best_shift_s(path: &[ViconFrame], exact: &[ViconFrame]) -> f64 {
    (-100..=100)
        .map(|k| f64::from(k) * 0.002)
        .map(|shift| (apart(path, exact, shift).1, shift))
        .fold((f64::MAX, 0.0), |a, b| if b.0 < a.0 { b } else { a })
        .1
}

/// One flight of `letter` on a fresh SITL: its output, summary and true-path Δ_Traj.
struct Flight {
    out: Output,
    summary: serde_json::Value,
    /// On SIM_STATE's stepped path, and on SITL's exact one (SIM2).
    truth_mm: Option<f64>,
    exact_mm: Option<f64>,
    /// How much later the exact path matches the stepped one best ([`best_shift_s`]): ≈ 0 when
    /// [`exact_path`] put SIM2 on the right clock.
    clock_shift_s: Option<f64>,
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
    let sitl = Sitl::start(dir, sitl_instance());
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
    let delta_mm = |vicon: &ViconLog| {
        window.as_ref().and_then(|w| {
            fls_metric::log::vicon_form(vicon, &traj, &fls_metric::DeltaOptions::default(), Some(w))
                .ok()
                .map(|r| r.delta_traj_m * 1e3)
        })
    };
    let stepped = ViconLog { frames: truth.frames.clone() };
    let smoothed = ViconLog { frames: truth.smoothed.clone() };
    let truth_mm = delta_mm(&stepped);
    let exact = exact_path(dir, &truth.clock);
    write_path(&dir.join("stepped_path.json"), &stepped);
    write_path(&dir.join("smoothed_path.json"), &smoothed);
    // The clock check is the stepped path's best shift; the smoothed one's is printed with it.
    let clock_shift_s = exact.as_ref().map(|exact| {
        write_path(&dir.join("exact_path.json"), exact);
        let shifts = [("stepped", &stepped.frames), ("smoothed", &smoothed.frames)].map(|(name, path)| {
            let (mean, rms) = apart(path, &exact.frames, 0.0);
            let shift = best_shift_s(path, &exact.frames);
            println!(
                "  {name} − exact path: {:?} mm on average, {:.1} mm RMS about that; best {:+.0} ms later",
                mean.map(|m| (m * 1e4).round() / 10.0),
                rms * 1e3,
                shift * 1e3
            );
            shift
        });
        shifts[0]
    });
    let exact_mm = exact.as_ref().and_then(delta_mm);
    let estimate_mm = summary["delta_traj_estimate_mm"].as_f64();
    Flight {
        out,
        summary,
        truth_mm,
        exact_mm,
        clock_shift_s,
        estimate_mm,
        max_up_m: truth.max_up_m,
        sitl_log,
        elapsed_s,
    }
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
            let _keep = Keep(dir.path().to_path_buf(), format!("{letter}-{run}"));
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
            let exact_mm = f.exact_mm.expect("SITL's exact path (SIM2 in its DataFlash log)");
            // SIM2 is on the Unix clock: the stepped path matches it best within a few ms.
            let shift = f.clock_shift_s.unwrap();
            assert!(shift.abs() <= 0.02, "the exact path matches SIM_STATE's best {shift:+.3} s later");
            println!(
                "SITL {letter} run {run} (feed {}): Δ_Traj exact path {exact_mm:.1} mm, stepped path {truth_mm:.1} mm (fls fly's own: {fly_truth_mm:.1}), FC estimate {:.1} mm, top {:.3} m, {:.0} s",
                if feed_smoothed() { "smoothed" } else { "quantized" },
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
            // The stepped path is the exact one give or take its steps and SIM_STATE's own error
            // (1–2 mm in Δ_Traj in every flight measured).
            assert!(
                (exact_mm - truth_mm).abs() <= 0.5 * truth_mm + 1.0,
                "exact path {exact_mm:.1} mm vs SIM_STATE's {truth_mm:.1} mm"
            );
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

/// Flies N on SITL, does `fault` to the truth thread 3 s after the vehicle first is 0.8 m up
/// (airborne, at the end of the takeoff or in the approach), and checks that the fault came
/// airborne and that `fls fly` named the failsafe, landed and disarmed. (A fixed time from the
/// start was not enough: arming can take SITL 20 s and more, and a fault on the ground proves
/// nothing.)
fn failsafe_on_sitl(name: &str, fault: impl FnOnce(&mut Truth) + Send + 'static) {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan(dir.path(), "N");
    let _keep = Keep(dir.path().to_path_buf(), format!("{name}-failsafe"));
    let faulted_at_m = Arc::new(Mutex::new(None));
    let faulted = faulted_at_m.clone();
    let f = fly_on_sitl(dir.path(), &traj, &[], move |truth, _| {
        let deadline = Instant::now() + Duration::from_secs(120);
        while truth.lock().unwrap().up_m < 0.8 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(100));
        }
        std::thread::sleep(Duration::from_secs(3));
        let mut t = truth.lock().unwrap();
        *faulted.lock().unwrap() = Some(t.up_m);
        fault(&mut t);
    });
    let up = faulted_at_m.lock().unwrap().expect("the fault was done");
    assert!(up > 0.5, "the {name} fault came at {up:.2} m above the start, not airborne:\n{}", text(&f.out));
    assert_landed_without_panic(&f);
    let all = text(&f.out);
    assert!(all.to_lowercase().contains(name), "the {name} failsafe is named:\n{all}");
    println!("SITL {name} failsafe ({up:.2} m up): {}", all.lines().last().unwrap_or_default());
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

/// A path of `n` samples at 100 Hz: a 0.2 m, 0.1 Hz sine east, a slow drift north, a 0.3 m,
/// 0.07 Hz sine down (NED, m), and its velocity.
fn wavy(n: usize) -> Vec<(f64, [f64; 3], [f64; 3])> {
    use std::f64::consts::TAU;
    (0..n)
        .map(|i| {
            let t = i as f64 * 0.01;
            let p = [0.004 * t, 0.2 * (TAU * 0.1 * t).sin(), -1.0 + 0.3 * (TAU * 0.07 * t).sin()];
            let v =
                [0.004, 0.2 * TAU * 0.1 * (TAU * 0.1 * t).cos(), 0.3 * TAU * 0.07 * (TAU * 0.07 * t).cos()];
            (t, p, v)
        })
        .collect()
}

/// SITL's stepped location of a true NED path, horizontally: truncated towards zero from an
/// origin moved to the stepped position every [`Smoother::REBASE_S`] (as `Aircraft::update_position`
/// does); vertically: centimetres, floored.
struct SitlSteps {
    origin: [f64; 2],
    next_rebase_s: f64,
}

impl SitlSteps {
    fn step(&mut self, t: f64, p: [f64; 3]) -> [f64; 3] {
        let steps = location_steps_m();
        let q = [0, 1].map(|i| self.origin[i] + ((p[i] - self.origin[i]) / steps[i]).trunc() * steps[i]);
        if t >= self.next_rebase_s {
            self.origin = q;
            self.next_rebase_s += Smoother::REBASE_S;
        }
        [q[0], q[1], (p[2] / 0.01).floor() * 0.01]
    }
}

#[test]
fn the_smoother_recovers_a_moving_path_from_its_centimetre_steps() {
    let mut sitl = SitlSteps { origin: [0.0; 2], next_rebase_s: 0.37 };
    let (mut smoother, mut plain) = (Smoother::default(), Smoother::default());
    // The errors of the steps, the smoother and the unshifted filter against the truth, per sample.
    let mut err: [Vec<[f64; 3]>; 3] = Default::default();
    for (t, p, v) in wavy(6000) {
        let q = sitl.step(t, p);
        let s = smoother.update(t, q, v);
        // The same filter without the half-step shift: its window emptied, it sees no motion.
        plain.recent.clear();
        let u = plain.update(t, q, v);
        if t >= 5.0 {
            for (e, x) in err.iter_mut().zip([q, s, u]) {
                e.push([0, 1, 2].map(|k| x[k] - p[k]));
            }
        }
    }
    // RMS per axis about the mean (Δ_Traj aligns centroids).
    let rms = |e: &[[f64; 3]], k: usize| {
        let m = e.iter().map(|x| x[k]).sum::<f64>() / e.len() as f64;
        (e.iter().map(|x| (x[k] - m).powi(2)).sum::<f64>() / e.len() as f64).sqrt()
    };
    let [stepped, smoothed, unshifted] = [0, 1, 2].map(|j| [0, 1, 2].map(|k| rms(&err[j], k)));
    println!("east (moving), RMS about the mean: stepped {:.2} mm, smoothed {:.2} mm, without the half-step shift {:.2} mm", stepped[1] * 1e3, smoothed[1] * 1e3, unshifted[1] * 1e3);
    // Moving east: the truncated steps are off by ≈ a step/√3 about their mean, most of it the
    // half-step lag that flips with the direction; the smoother is well below, and the shift is
    // what takes the lag out.
    assert!(stepped[1] > 4.0e-3, "stepped {:?}", stepped);
    assert!(smoothed[1] < 1.5e-3, "smoothed {:?} against stepped {:?}", smoothed, stepped);
    assert!(unshifted[1] > 2.0 * smoothed[1], "without the shift {:?}, with {:?}", unshifted, smoothed);
    // Down (floored centimetres, a constant half-centimetre off): smoothed well below the steps.
    assert!(smoothed[2] < 0.5 * stepped[2], "down: smoothed {} stepped {}", smoothed[2], stepped[2]);
}

#[test]
fn the_clock_check_finds_a_path_read_late() {
    let frames = |delay_s: f64| -> Vec<ViconFrame> {
        wavy(2000).into_iter().map(|(t, p, _)| ViconFrame { t_s: t + delay_s, tvec: p }).collect()
    };
    let exact = frames(0.0);
    // The same path stamped 30 ms late: the exact one matches it 30 ms later, and 0 apart there.
    let late = frames(0.03);
    let shift = best_shift_s(&late, &exact);
    assert!((shift + 0.03).abs() < 1e-9 || (shift - 0.03).abs() < 1e-9, "{shift}");
    assert!(apart(&late, &exact, shift).1 < 1e-4);
    assert!(apart(&late, &exact, 0.0).1 > 2e-3, "{}", apart(&late, &exact, 0.0).1);
}

/// `fls sim serve --firmware FIRMWARE` on a free port, and the names it reports.
fn sim_param_names(firmware: &str) -> BTreeSet<String> {
    let port = free_port();
    let _sim = Kill(
        Command::new(fls())
            .args(["sim", "serve", "--listen", &format!("tcp:127.0.0.1:{port}"), "--shm", "none"])
            .args(["--firmware", firmware])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    wait_listening(port, "sim serve");
    param_names(port, Duration::from_secs(20)).unwrap()
}

#[test]
fn the_defaults_files_are_written_for_the_names_the_firmware_reports() {
    // Regression: ArduCopter 4.8.0-dev SITL ignored fls_outer_loops.parm's 4.5 names
    // (PSC_POSXY_P, …) without a word. The harness now reads the firmware's parameter list and
    // respells each file by fls_core::params::RENAMES; here against fls sim serve as 4.8 and 4.5.7.
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sitl");
    let ours = [fixtures.join("extnav.parm"), fixtures.join("fls_outer_loops.parm")];
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    let has = |text: &str, line: &str| text.lines().any(|l| l == line);

    let v4_8 = sim_param_names("4.8.0");
    assert!(v4_8.contains("PSC_NE_POS_P") && !v4_8.contains("PSC_POSXY_P"), "{} names", v4_8.len());
    let dir = tempfile::tempdir().unwrap();
    let out = defaults_for(&v4_8, &ours, dir.path()).unwrap();
    let (extnav, outer) = (read(&out[0]), read(&out[1]));
    assert!(has(&extnav, "GPS1_TYPE 0") && has(&extnav, "VISO_TYPE 1"), "{extnav}");
    for line in [
        "PSC_NE_POS_P 1.5",
        "PSC_NE_VEL_P 2",
        "PSC_NE_VEL_IMAX 10",
        "PSC_D_POS_P 3",
        "PSC_D_VEL_IMAX 10",
        "PSC_JERK_NE 5",
        "PSC_JERK_D 5",
        "ATC_ANGLE_MAX 30",
        "ATC_ACC_R_MAX 0",
        "WP_SPD 10",
        "WP_ACC 2.5",
        "WP_JERK 1",
    ] {
        assert!(has(&outer, line), "{line} missing from\n{outer}");
    }
    assert!(!outer.contains("PSC_POSXY_P") && !outer.contains("WPNAV_"), "{outer}");

    let v4_5 = sim_param_names("4.5.7");
    let dir = tempfile::tempdir().unwrap();
    let out = defaults_for(&v4_5, &ours, dir.path()).unwrap();
    let (extnav, outer) = (read(&out[0]), read(&out[1]));
    // extnav.parm was written with 4.6's GPS1_TYPE: 4.5.7 calls it GPS_TYPE.
    assert!(has(&extnav, "GPS_TYPE 0"), "{extnav}");
    assert!(has(&outer, "PSC_POSXY_P 1.5") && has(&outer, "WPNAV_SPEED 1000"), "{outer}");

    // A name neither firmware has: an error naming it (and both spellings of a renamed one).
    let bad = dir.path().join("bad.parm");
    std::fs::write(&bad, "PSC_POSXY_P 1.5\nSIM_NOT_A_PARAM 1\n").unwrap();
    let e = defaults_for(&v4_8, &[bad], dir.path()).unwrap_err();
    assert!(e.contains("line 2") && e.contains("SIM_NOT_A_PARAM"), "{e}");
    let only_new: BTreeSet<String> = ["VISO_TYPE".to_string()].into();
    let e = defaults_for(&only_new, &[fixtures.join("fls_outer_loops.parm")], dir.path()).unwrap_err();
    assert!(e.contains("ANGLE_MAX") && e.contains("ATC_ANGLE_MAX"), "{e}");
}
