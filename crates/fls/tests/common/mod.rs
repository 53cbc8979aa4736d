//! Helpers shared by the integration tests that run `fls` and its peers as processes
//! (`mod common;` in each; integration test files share nothing otherwise).
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Child, Output};

/// The `fls` binary under test.
pub fn fls() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_fls"))
}

/// A child process killed (and reaped) when dropped, so a failing test leaves nothing running.
pub struct Kill(pub Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A free TCP port on 127.0.0.1.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Waits (up to 10 s) until something listens on 127.0.0.1:`port` — a server just started.
/// The probe connection is a client of its own; `fls sim serve` drops it when the next one comes.
pub fn wait_listening(port: u16, what: &str) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(std::time::Instant::now() < deadline, "{what} did not listen on 127.0.0.1:{port}");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// A process's stdout and stderr, for failure messages.
pub fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// `fls metric --json` of a flight log against a trajectory (it must succeed).
pub fn metric_json(flight: &std::path::Path, trajectory: &std::path::Path) -> serde_json::Value {
    let o = std::process::Command::new(fls())
        .args(["metric", "--json", "--flight"])
        .arg(flight)
        .arg("--trajectory")
        .arg(trajectory)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// A run's `summary.json`.
pub fn summary(dir: &std::path::Path) -> serde_json::Value {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Δ_Traj (mm) of the simulator's true path (`fls sim serve -o SIM`'s vicon.json, rewritten every
/// second: call after the server has run a second past the flight) in the flight's trajectory
/// window, by `fls metric`.
pub fn true_delta_traj_mm(
    sim: &std::path::Path,
    fly_summary: &serde_json::Value,
    trajectory: &std::path::Path,
) -> f64 {
    let start = fly_summary["start_unix_s"].as_f64().unwrap();
    let w = &fly_summary["trajectory_window_s"];
    let window = format!("{}:{}", start + w[0].as_f64().unwrap(), start + w[1].as_f64().unwrap());
    let m = std::process::Command::new(fls())
        .args(["metric", "--json", "--window", &window, "--flight"])
        .arg(sim.join("vicon.json"))
        .arg("--trajectory")
        .arg(trajectory)
        .output()
        .unwrap();
    assert!(m.status.success(), "{}", text(&m));
    let v: serde_json::Value = serde_json::from_slice(&m.stdout).unwrap();
    v["delta_traj_mm"].as_f64().unwrap_or_else(|| panic!("no delta_traj_mm in {v}"))
}

/// Waits (up to 10 s) until something listens on 127.0.0.1:`port`, without connecting to it (a
/// connection would be a client of its own): reads the kernel's table of listening sockets.
pub fn wait_listening_quietly(port: u16, what: &str) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    while !std::fs::read_to_string("/proc/net/tcp")
        .unwrap_or_default()
        .lines()
        .any(|l| l.contains(&format!(":{port:04X} 00000000:0000 0A")))
    {
        assert!(std::time::Instant::now() < deadline, "{what} did not listen on 127.0.0.1:{port}");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Waits for `child` to end, killing it after `timeout`; its output.
pub fn wait_output(child: Child, timeout: std::time::Duration) -> Output {
    let id = child.id();
    let watchdog = std::thread::spawn(move || {
        std::thread::sleep(timeout);
        let _ = std::process::Command::new("kill").arg("-9").arg(id.to_string()).status();
    });
    let out = child.wait_with_output().unwrap();
    drop(watchdog);
    out
}

/// `fls plan N` at 30 fps, 0.25 m/s, constant speed, written to `dir/N.json` (the flights' usual
/// trajectory).
pub fn plan_n(dir: &std::path::Path) -> std::path::PathBuf {
    let out = dir.join("N.json");
    let s = std::process::Command::new(fls())
        .args(["plan", "N", "--fps", "30", "--speed", "0.25", "--accel", "0", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    out
}

/// `fls sim serve --listen tcp:127.0.0.1:<a free port>` with the arguments `more` adds, quiet, once
/// it accepts connections; with its port. (The readiness probe was a client: the server drops it
/// when the next one connects.)
pub fn sim_serve(more: impl FnOnce(&mut std::process::Command)) -> (Kill, u16) {
    let port = free_port();
    let mut c = std::process::Command::new(fls());
    c.args(["sim", "serve", "--listen", &format!("tcp:127.0.0.1:{port}")]);
    more(&mut c);
    let child = c.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    wait_listening(port, "sim serve");
    (Kill(child), port)
}
