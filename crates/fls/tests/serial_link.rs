//! The drone's link in the tests (issue 28): `fls fly --connect serial:A:115200` and `fls sim serve
//! --listen serial:B:115200` on the two ends of a UART stand-in (`fixtures/uart_pair.py`: two
//! pseudo-terminal pairs, 11,520 B/s each way, a 1 KiB FIFO per direction that drops on overflow,
//! as a UART does). N flies and lands over it, within 1.2× of the same flight's true Δ_Traj over
//! TCP, with fls's uplink within the link budget's 70 % and no byte dropped either way; the serial
//! flight runs as an unprivileged user in the `dialout` group (as on the Pi) when the test runs as
//! root. Real time: two flights of N, one pass each, ≈ 35 s each.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, free_port, text, Kill};

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

const BAUD: u32 = 115_200;
/// 115200 baud 8N1.
const WIRE_BPS: f64 = 11_520.0;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

fn plan_n(dir: &Path) -> PathBuf {
    let out = dir.join("N.json");
    let s = Command::new(fls()).args(["plan", "N", "-o"]).arg(&out).output().unwrap();
    assert!(s.status.success(), "{}", text(&s));
    out
}

/// Runs `cmd` to completion, killed after `timeout`.
fn run(mut cmd: Command, timeout: Duration) -> Output {
    common::wait_output(cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap(), timeout)
}

fn serve(listen: &str, shm: &Path, sim: &Path) -> Kill {
    let child = Command::new(fls())
        .args(["sim", "serve", "--listen", listen, "--seed", "1", "--shm"])
        .arg(shm)
        .arg("-o")
        .arg(sim)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    Kill(child)
}

fn fly_command(connect: &str, traj: &Path, shm: &Path, log: &Path) -> Command {
    let mut c = Command::new(fls());
    c.args(["fly", "--connect", connect, "--repeat", "1", "--trajectory"])
        .arg(traj)
        .arg("--position-source")
        .arg(format!("shm:{}", shm.display()))
        .arg("-o")
        .arg(log);
    c
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Makes `path` readable and writable by an unprivileged user (the test's folder, its record).
fn open_up(path: &Path, mode: &str) {
    let s = Command::new("chmod").arg(mode).arg(path).status().unwrap();
    assert!(s.success(), "chmod {mode} {}", path.display());
}

#[test]
fn n_flies_over_a_115200_baud_uart_as_over_tcp_within_the_budget() {
    let dir = tempfile::tempdir().unwrap();
    open_up(dir.path(), "755");
    let traj = plan_n(dir.path());

    // 1. Over TCP: the reference figure.
    let port = free_port();
    let tcp_shm = dir.path().join("shm-tcp");
    let tcp_sim = dir.path().join("tcp-sim");
    let server = serve(&format!("tcp:127.0.0.1:{port}"), &tcp_shm, &tcp_sim);
    common::wait_listening(port, "sim serve");
    let tcp_log = dir.path().join("tcp-fly");
    let out = run(
        fly_command(&format!("tcp:127.0.0.1:{port}"), &traj, &tcp_shm, &tcp_log),
        Duration::from_secs(120),
    );
    assert!(out.status.success(), "TCP flight: {}", text(&out));
    std::thread::sleep(Duration::from_millis(1500)); // vicon.json is rewritten every second
    drop(server);
    let tcp_summary = common::summary(&tcp_log);
    let tcp_mm = common::true_delta_traj_mm(&tcp_sim, &tcp_summary, &traj);

    // 2. Over the UART stand-in, sim serve on one end and fls fly on the other.
    let stats = dir.path().join("uart.json");
    let mut relay = std::process::Command::new("python3")
        .arg(fixture("uart_pair.py"))
        .arg(&stats)
        .arg(WIRE_BPS.to_string())
        .arg("1024")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("python3 runs the UART stand-in");
    let mut line = String::new();
    BufReader::new(relay.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let relay = Kill(relay);
    let ends: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(ends.len(), 2, "the stand-in prints its two ends: {line:?}");
    let (fly_end, fc_end) = (ends[0], ends[1]);
    let ser_shm = dir.path().join("shm-serial");
    let ser_sim = dir.path().join("serial-sim");
    let server = serve(&format!("serial:{fc_end}:{BAUD}"), &ser_shm, &ser_sim);
    std::thread::sleep(Duration::from_millis(800));
    let ser_log = dir.path().join("serial-fly");
    let mut cmd = fly_command(&format!("serial:{fly_end}:{BAUD}"), &traj, &ser_shm, &ser_log);
    if is_root() {
        // As on the Pi: an ordinary user in the `dialout` group, the device root:dialout 0660.
        for (what, path, mode) in
            [("device", Path::new(fly_end), "660"), ("record", ser_shm.as_path(), "644")]
        {
            let s = Command::new("chgrp").arg("dialout").arg(path).status().unwrap();
            assert!(s.success(), "chgrp dialout {what} {}", path.display());
            open_up(path, mode);
        }
        std::fs::create_dir_all(&ser_log).unwrap();
        open_up(&ser_log, "777");
        let program = cmd.get_program().to_owned();
        let args: Vec<_> = cmd.get_args().map(ToOwned::to_owned).collect();
        cmd = Command::new("setpriv");
        cmd.args(["--reuid=nobody", "--regid=nogroup", "--groups=dialout", "--"]).arg(program).args(args);
    }
    let out = run(cmd, Duration::from_secs(150));
    assert!(out.status.success(), "serial flight: {}", text(&out));
    std::thread::sleep(Duration::from_millis(1500));
    drop(server);
    drop(relay); // SIGKILL: the stand-in's stats of the last second are the ones rewritten before
    let ser_summary = common::summary(&ser_log);
    let ser_mm = common::true_delta_traj_mm(&ser_sim, &ser_summary, &traj);

    assert_eq!(ser_summary["landed"], true, "{ser_summary}");
    assert_eq!(ser_summary["passes_completed"], 1);
    assert!(ser_mm <= 1.2 * tcp_mm, "serial Δ_Traj {ser_mm:.1} mm against TCP's {tcp_mm:.1} mm");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let up = s["up_offered_Bps"].as_f64().unwrap();
    assert!(up > 1000.0, "the flight sent over the wire: {s}");
    assert!(up <= 0.7 * WIRE_BPS, "uplink {up:.0} B/s above 70 % of {WIRE_BPS} B/s");
    assert_eq!(s["up_dropped_bytes"], 0, "{s}");
    assert_eq!(s["down_dropped_bytes"], 0, "{s}");
    // The summary says which streams the link carried.
    assert_eq!(ser_summary["link"]["position"], "VISION_POSITION_ESTIMATE", "{}", ser_summary["link"]);
    assert_eq!(tcp_summary["link"]["position"], "ODOMETRY");
    eprintln!(
        "serial Δ_Traj {ser_mm:.2} mm, TCP {tcp_mm:.2} mm; uplink {up:.0} B/s, downlink {:.0} B/s",
        s["down_offered_Bps"]
    );
}

#[test]
fn a_link_too_slow_for_the_flight_is_refused_before_connecting() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let o = Command::new(fls())
        .args(["fly", "--connect", "serial:/dev/fls-no-such-uart:19200", "--trajectory"])
        .arg(&traj)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let e = text(&o);
    assert!(e.contains("19200 baud") && e.contains("SERIALn_BAUD"), "{e}");
    // Not a word about the device: nothing was opened.
    assert!(!e.contains("No such file"), "{e}");
}

#[test]
fn dry_run_prints_the_link_budget() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let o = Command::new(fls())
        .args(["fly", "--connect", "serial:/dev/ttyAMA0:115200", "--dry-run", "--trajectory"])
        .arg(&traj)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    for want in
        ["VISION_POSITION_ESTIMATE", "| up |", "| down |", "115200 baud 8N1 = 11520 B/s", "limit 70 %"]
    {
        assert!(t.contains(want), "{want:?} in\n{t}");
    }
    for bad in [
        "serial:/dev/ttyAMA0:fast",
        "serial::115200",
        "serial:/dev/ttyAMA0:115200 --fence-margin 0",
        "serial:/dev/ttyAMA0:115200 --fence-margin -1",
    ] {
        let (bad, extra) = bad.split_once(' ').map_or((bad, None), |(a, b)| (a, Some(b)));
        if let Some(extra) = extra {
            let mut args: Vec<&str> = vec!["fly", "--connect", bad, "--dry-run"];
            args.extend(extra.split(' '));
            let o = Command::new(fls()).args(&args).arg("--trajectory").arg(&traj).output().unwrap();
            assert_eq!(o.status.code(), Some(2), "{extra}: {}", text(&o));
            assert!(text(&o).contains("--fence-margin"), "{extra}: {}", text(&o));
            continue;
        }
        let o = Command::new(fls())
            .args(["fly", "--connect", bad, "--dry-run", "--trajectory"])
            .arg(&traj)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", text(&o));
        assert!(text(&o).contains(bad), "{bad}: {}", text(&o));
    }
}

#[test]
fn sim_serve_names_a_serial_device_it_cannot_open() {
    let o = run(
        {
            let mut c = Command::new(fls());
            c.args(["sim", "serve", "--listen", "serial:/dev/fls-no-such-uart:115200", "--shm", "none"]);
            c
        },
        Duration::from_secs(20),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("serial:/dev/fls-no-such-uart:115200"), "{}", text(&o));
}
