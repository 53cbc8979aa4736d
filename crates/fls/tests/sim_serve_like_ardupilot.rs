//! `fls sim serve` answers like real ArduCopter (issue 11): the same probe
//! (`tests/fixtures/autopilot_probe.py`, pymavlink) runs against it and — opt-in, with
//! `FLS_SITL=/path/to/arducopter` — against ArduCopter SITL, and the answers are compared; and the
//! start-up that crashed SITL (origin at boot, then MAV_CMD_DO_SET_HOME) is warned about loudly.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, Kill};

use std::io::Write;
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use fls_mavlink::ardupilot::*;
use fls_mavlink::MavHeader;
use fls_offboard::link::{encode, FrameReader};

/// `fls sim serve` on a free port with its event log in `out`, once it listens; its EKF exists
/// `ekf_start_s` after start.
fn serve(out: &Path, ekf_start_s: &str) -> (Kill, u16) {
    let port = common::free_port();
    let child = Command::new(fls())
        .args(["sim", "serve", "--listen", &format!("tcp:127.0.0.1:{port}"), "--shm"])
        .arg(out.join("shm"))
        .arg("--out")
        .arg(out)
        .args(["--ekf-start-s", ekf_start_s])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    common::wait_listening_quietly(port, "sim serve");
    (Kill(child), port)
}

/// pymavlink must be there (scripts/test installs it): a missing peer fails, never skips.
fn probe(conn: &str) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/autopilot_probe.py");
    let o = Command::new("python3").arg(script).arg(conn).output().expect("python3");
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = stdout.lines().last().unwrap_or_default();
    serde_json::from_str(line).unwrap_or_else(|_| {
        panic!(
            "the probe printed no findings (is pymavlink installed? scripts/test installs it):\n{stdout}\n{}",
            String::from_utf8_lossy(&o.stderr)
        )
    })
}

fn findings(v: &serde_json::Value) -> Vec<(String, bool)> {
    v.as_object().unwrap().iter().filter_map(|(k, v)| v.as_bool().map(|b| (k.clone(), b))).collect()
}

/// When ArduCopter SITL's EKF cores exist after boot, s (docs/notes/sitl.md).
const SITL_EKF_START_S: &str = "3.4";

fn events(out: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(out.join("events.jsonl"))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn sim_serve_answers_the_probe_as_ardupilot_does() {
    let dir = tempfile::tempdir().unwrap();
    // SITL's EKF timing, so that the probe's boot-time origin comes before the EKF exists on both,
    // however slowly python starts.
    let (_sim, port) = serve(dir.path(), SITL_EKF_START_S);
    let v = probe(&format!("tcp:127.0.0.1:{port}"));
    let f = findings(&v);
    assert!(f.len() >= 12, "{v}");
    let wrong: Vec<_> = f.iter().filter(|(_, ok)| !ok).collect();
    assert!(wrong.is_empty(), "fls sim serve differs from ArduCopter on {wrong:?}: {v}");
    // The event log saw it all: the refused home and arming, the origin taken after the EKF
    // initialised, and no warning (the probe did nothing that faults ArduCopter).
    let ev = events(dir.path());
    let kinds: Vec<&str> = ev.iter().filter_map(|e| e["event"].as_str()).collect();
    assert!(kinds.contains(&"command") && kinds.contains(&"set_gps_global_origin"), "{kinds:?}");
    assert!(!kinds.contains(&"warning"), "{ev:?}");
    let origins: Vec<&str> = ev
        .iter()
        .filter(|e| e["event"] == "set_gps_global_origin")
        .filter_map(|e| e["result"].as_str())
        .collect();
    // The boot-time origin did not hold: dropped before the EKF existed, or forgotten when it
    // initialised.
    let lost = kinds.contains(&"origin_lost");
    assert!(
        origins.first().is_some_and(|r| r.starts_with("dropped")) || lost,
        "the boot-time origin: {origins:?}"
    );
    assert_eq!(origins.last(), Some(&"set"), "{origins:?}");
}

#[test]
#[ignore = "needs ArduCopter SITL: set FLS_SITL=/path/to/arducopter (scripts/test runs it then)"]
fn sim_serve_and_sitl_give_the_same_answers() {
    let bin =
        std::env::var_os("FLS_SITL").map(PathBuf::from).expect("FLS_SITL is not set: this test did not run");
    let copter = std::env::var_os("FLS_SITL_DEFAULTS")
        .map(PathBuf::from)
        .unwrap_or_else(|| bin.ancestors().nth(4).unwrap().join("Tools/autotest/default_params/copter.parm"));
    let ours = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sitl/extnav.parm");
    let dir = tempfile::tempdir().unwrap();
    let _sitl = Kill(
        Command::new(bin)
            .current_dir(dir.path())
            .args(["--model", "quad", "--speedup", "1", "--home", "34.0205,-118.2856,70,0", "-w", "-I", "1"])
            .arg("--defaults")
            .arg(format!("{},{}", copter.display(), ours.display()))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    std::thread::sleep(Duration::from_secs(2));
    let sitl = probe("tcp:127.0.0.1:5770");
    let sim_dir = tempfile::tempdir().unwrap();
    let (_sim, port) = serve(sim_dir.path(), SITL_EKF_START_S);
    let sim = probe(&format!("tcp:127.0.0.1:{port}"));
    println!("SITL:          {sitl}\nfls sim serve: {sim}");
    assert!(findings(&sitl).iter().all(|(_, ok)| *ok), "the probe's findings do not hold on SITL: {sitl}");
    assert_eq!(findings(&sim), findings(&sitl));
}

/// Sends one frame as a companion computer would (system 1, component 191).
fn send(w: &mut TcpStream, seq: &mut u8, msg: &MavMessage) {
    let h = MavHeader { system_id: 1, component_id: 191, sequence: *seq };
    *seq = seq.wrapping_add(1);
    w.write_all(&encode(h, msg)).unwrap();
}

/// The start-up of `fls fly` before issue 11 — what crashed ArduCopter SITL — replayed against
/// `fls sim serve`: SYSTEM_TIME and SET_GPS_GLOBAL_ORIGIN from the start, ten tries until the origin
/// shows, then MAV_CMD_DO_SET_HOME. (The old code waited 0.3 s between tries; 0.1 s here, so that
/// one lands in the simulator's half-second window before its EKF initialises even on a loaded
/// machine, as one landed in SITL's.) The home is taken while the EKF has no
/// location (and its origin is then forgotten as the EKF initialises): `fls sim serve` must say so
/// loudly, by STATUSTEXT and in its event log.
#[test]
#[allow(deprecated)] // SET_GPS_GLOBAL_ORIGIN: what ArduPilot and the old start-up use
fn the_start_up_that_crashed_sitl_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    // The default timing: the EKF exists 0.5 s after start and initialises at 1.0 s — the window in
    // which an origin is taken and then forgotten.
    let (_sim, port) = serve(dir.path(), "0.5");
    let stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let mut w = stream.try_clone().unwrap();
    let texts = std::sync::Arc::new(std::sync::Mutex::new(Vec::<String>::new()));
    let origin_seen = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        let (texts, origin_seen) = (texts.clone(), origin_seen.clone());
        std::thread::spawn(move || {
            let mut frames = FrameReader::new(stream);
            while let Ok((_, msg)) = frames.next_frame() {
                match msg {
                    MavMessage::STATUSTEXT(s) => {
                        let end = s.text.iter().position(|&b| b == 0).unwrap_or(50);
                        texts.lock().unwrap().push(String::from_utf8_lossy(&s.text[..end]).into_owned());
                    }
                    MavMessage::GPS_GLOBAL_ORIGIN(_) => {
                        origin_seen.store(true, std::sync::atomic::Ordering::SeqCst)
                    }
                    MavMessage::GLOBAL_POSITION_INT(g) if g.lat != 0 => {
                        origin_seen.store(true, std::sync::atomic::Ordering::SeqCst)
                    }
                    _ => {}
                }
            }
        });
    }
    let mut seq = 0u8;
    send(&mut w, &mut seq, &MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA { time_unix_usec: 1, time_boot_ms: 0 }));
    let origin = MavMessage::SET_GPS_GLOBAL_ORIGIN(SET_GPS_GLOBAL_ORIGIN_DATA {
        latitude: 340_205_000,
        longitude: -1_182_856_000,
        altitude: 70_000,
        target_system: 1,
        time_usec: 0,
    });
    for _ in 0..10 {
        send(&mut w, &mut seq, &origin);
        std::thread::sleep(Duration::from_millis(100));
        if origin_seen.load(std::sync::atomic::Ordering::SeqCst) {
            break;
        }
    }
    send(
        &mut w,
        &mut seq,
        &MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_DO_SET_HOME,
            param5: 34.0205,
            param6: -118.2856,
            param7: 70.0,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }),
    );
    std::thread::sleep(Duration::from_secs(2));
    let texts = texts.lock().unwrap().clone();
    let warned = texts.iter().any(|t| t.starts_with("fls sim: WARNING"));
    assert!(warned, "no warning STATUSTEXT: {texts:?}");
    let ev = events(dir.path());
    let warnings: Vec<_> = ev.iter().filter(|e| e["event"] == "warning").collect();
    assert!(!warnings.is_empty(), "no warning in events.jsonl: {ev:?}");
    assert!(
        warnings
            .iter()
            .any(|e| e["text"].as_str().is_some_and(|t| t.contains("Location cannot be (0, 0, 0)"))),
        "{warnings:?}"
    );
    assert!(
        ev.iter().any(|e| e["event"] == "origin_lost"),
        "the origin set before the EKF initialised is forgotten: {ev:?}"
    );
}

#[test]
fn bad_serve_options_exit_2_and_name_the_option() {
    for (args, names) in [
        (vec!["--ekf-start-s", "-1"], "--ekf-start-s"),
        (vec!["--ekf-start-s", "nan"], "--ekf-start-s"),
        (vec!["--listen", "tcp:0.0.0.0:5760"], "--listen"),
    ] {
        let o = Command::new(fls()).args(["sim", "serve"]).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(names), "{args:?}: {err}");
    }
}
