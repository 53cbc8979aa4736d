//! The load test of `examples/03_crowd.rs`, small enough for CI: 20 participants at once through the
//! whole flow (one answer of every fourth a formula) with a researcher fetching the admin progress,
//! CSV, raw JSON and analysis every 200 ms, the server SIGKILLed when half the answers are
//! acknowledged and restarted on the same database and port. Every acknowledged answer must be
//! stored as sent, no CSV cell may start a formula, every participant must finish.
//!
//! The server runs in a child process: this test binary re-executes itself running only
//! `crowd_server_entry_point` with `FLS_STUDY_CROWD_DB` and `FLS_STUDY_CROWD_PORT` set.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "common/crowd.rs"]
mod crowd;

use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crowd::{Plan, Server, TOKEN};

const DB_ENV: &str = "FLS_STUDY_CROWD_DB";
const PORT_ENV: &str = "FLS_STUDY_CROWD_PORT";

/// Not a test of its own: the body of the child server process (does nothing in a normal run).
#[test]
fn crowd_server_entry_point() {
    let (Ok(db), Ok(port)) = (std::env::var(DB_ENV), std::env::var(PORT_ENV)) else { return };
    let listen = format!("127.0.0.1:{port}").parse().unwrap();
    fls_study::server::serve(std::path::Path::new(&db), listen, TOKEN, |_| {}).unwrap();
}

#[test]
fn a_crowd_keeps_every_acknowledged_answer_across_a_sigkill_with_the_admin_refreshing() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("study.db");
    let launch = move |port: u16| {
        Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "crowd_server_entry_point", "--nocapture", "--test-threads=1"])
            .env(DB_ENV, &db)
            .env(PORT_ENV, port.to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    let plan = Plan {
        participants: 20,
        think_ms: (20, 150),
        look_ms: (10, 100),
        admin_every: Some(Duration::from_millis(200)),
        kill_at_half: true,
        deadline: Duration::from_secs(60),
        seed: 7,
    };
    let server = Arc::new(Mutex::new(Server::start(launch)));
    let base = server.lock().unwrap().base();
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().build().unwrap();
    let (out, verdict) = rt.block_on(async {
        let out = crowd::run(Arc::clone(&server), &plan).await;
        let verdict = crowd::verify(&base, &plan, &out).await;
        (out, verdict)
    });
    let line = crowd::summary("crowd", &plan, &out, &verdict);
    println!("{line}");
    assert!(verdict.problems.is_empty(), "{line}");
    let (acked_at_kill, _) = out.kill.expect("killed at half");
    assert!(acked_at_kill >= 40, "{line}");
    assert_eq!(out.acked.len() + verdict.stored_unacked, 80, "every answer stored once: {line}");
    let formulas = out.sent.values().filter(|a| crowd::FORMULAS.contains(&a.as_str())).count();
    assert_eq!(formulas, 5, "every fourth participant typed a formula: {line}");
    assert!(out.admin_ms.values().all(|v| !v.is_empty()), "each admin route answered: {line}");
    // Not a latency goal (CI machines are shared), a sign that nothing waits on something slow:
    // the answer path's p99 under a second with the admin pages refreshing.
    assert!(crowd::quantile(&out.answer_ms, 0.99) < 1000.0, "{line}");
}
