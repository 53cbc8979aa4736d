//! The study server under a crowd: 200 participants at once on `fls study serve` (the real binary,
//! loopback only), each through the whole flow for the four letters of the paper's study (create,
//! then per letter: think, presentation, look, answer), one answer of every fourth a spreadsheet
//! formula. The server is SIGKILLed when half the answers are acknowledged and started again on the
//! same database and port; participants retry (bounded) and carry on. Two crowds, one after the
//! other on the same server: `quiet` (nobody on the admin pages) and `admin` (a researcher fetching
//! the progress, the CSV, the raw JSON and the analysis every second). Prints, per crowd, p50 / p99
//! of the answer requests and what the exports hold; exits 1 when an acknowledged answer is lost or
//! altered, a CSV cell starts a formula or a participant does not finish.
//!
//! ```text
//! cargo build --release -p fls
//! cargo run --release -p fls-study --example 03_crowd -- [--participants 200] [--admin-every-ms 1000]
//!     [--seconds 120] [--crowds quiet,admin] [--no-kill] [--busy-threads 0] [--fls target/release/fls]
//! ```
//!
//! `--busy-threads N` loads the machine as other work would: N threads of this process spin (at
//! normal priority) while each crowd runs. Each crowd's line says how busy the machine's cores were
//! meanwhile (from `/proc/stat`: everything, this test and the server included), since on a shared
//! machine the tail latency follows the other work.
//!
//! Bounded: at most 2000 participants, each crowd stops at `--seconds` (kill and restart included),
//! every retry loop is bounded. The shared code is `tests/common/crowd.rs` (also run in CI, smaller,
//! by `tests/crowd.rs`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/common/crowd.rs"]
mod crowd;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crowd::{Plan, Server, TOKEN};

/// P99 of the answer requests this should stay under while the admin pages refresh (issue 31).
const P99_GOAL_MS: f64 = 50.0;

fn usage(problem: &str) -> ! {
    eprintln!("03_crowd: {problem}");
    eprintln!(
        "usage: 03_crowd [--participants N (1..=2000)] [--admin-every-ms MS] [--seconds S] \
         [--crowds quiet,admin] [--no-kill] [--busy-threads N] [--fls PATH]"
    );
    std::process::exit(2)
}

/// (busy, total) CPU ticks of the whole machine so far, from the first line of `/proc/stat`
/// (`None` where there is none).
fn cpu_ticks() -> Option<(u64, u64)> {
    let text = std::fs::read_to_string("/proc/stat").ok()?;
    let ticks: Vec<u64> =
        text.lines().next()?.split_whitespace().skip(1).filter_map(|t| t.parse().ok()).collect();
    // user nice system idle iowait irq softirq steal …: idle and iowait are not busy.
    let total: u64 = ticks.iter().take(8).sum();
    let idle = ticks.get(3)? + ticks.get(4)?;
    Some((total - idle, total))
}

fn main() {
    let mut participants = 200usize;
    let mut admin_every_ms = 1000u64;
    let mut seconds = 120u64;
    let mut crowds = vec!["quiet".to_string(), "admin".to_string()];
    let mut kill = true;
    let mut busy_threads = 0usize;
    let mut fls = std::env::var_os("FLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/release/fls"));
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| usage(&format!("{a} needs a value")));
        match a.as_str() {
            "--participants" => {
                participants = value().parse().unwrap_or_else(|_| usage("--participants: a number"))
            }
            "--admin-every-ms" => {
                admin_every_ms = value().parse().unwrap_or_else(|_| usage("--admin-every-ms: a number"))
            }
            "--seconds" => seconds = value().parse().unwrap_or_else(|_| usage("--seconds: a number")),
            "--crowds" => crowds = value().split(',').map(str::to_string).collect(),
            "--no-kill" => kill = false,
            "--busy-threads" => {
                busy_threads = value().parse().unwrap_or_else(|_| usage("--busy-threads: a number"))
            }
            "--fls" => fls = PathBuf::from(value()),
            other => usage(&format!("unknown argument {other:?}")),
        }
    }
    if !(1..=2000).contains(&participants)
        || !(1..=600).contains(&seconds)
        || admin_every_ms == 0
        || busy_threads > 16
    {
        usage("--participants 1..=2000, --seconds 1..=600, --admin-every-ms > 0, --busy-threads 0..=16");
    }
    if let Some(c) = crowds.iter().find(|c| !matches!(c.as_str(), "quiet" | "admin")) {
        usage(&format!("--crowds: {c:?} is not quiet or admin"));
    }
    if !fls.is_file() {
        usage(&format!("no fls binary at {} (cargo build --release -p fls, or --fls PATH)", fls.display()));
    }

    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("study.db");
    let log = dir.path().join("server.log");
    let launch = {
        let (fls, db, log) = (fls.clone(), db.clone(), log.clone());
        move |port: u16| {
            let err = std::fs::OpenOptions::new().create(true).append(true).open(&log).unwrap();
            Command::new(&fls)
                .args(["study", "serve", "--db"])
                .arg(&db)
                .args(["--listen", &format!("127.0.0.1:{port}"), "--admin-token", TOKEN])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(err)
                .spawn()
                .unwrap()
        }
    };
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().build().unwrap();
    let server = Arc::new(Mutex::new(Server::start(launch)));
    println!(
        "fls study serve ({}) on {}, database {}",
        fls.display(),
        server.lock().unwrap().base(),
        db.display()
    );
    let mut failed = false;
    for (i, label) in crowds.iter().enumerate() {
        let plan = Plan {
            participants,
            think_ms: (300, 1500),
            look_ms: (200, 1000),
            admin_every: (label == "admin").then(|| Duration::from_millis(admin_every_ms)),
            kill_at_half: kill,
            deadline: Duration::from_secs(seconds),
            seed: 31 + i as u64,
        };
        let base = server.lock().unwrap().base();
        let stop = Arc::new(AtomicBool::new(false));
        let busy: Vec<_> = (0..busy_threads)
            .map(|_| {
                let stop = Arc::clone(&stop);
                std::thread::spawn(move || {
                    let mut x = 0u64;
                    while !stop.load(Ordering::Relaxed) {
                        x = std::hint::black_box(x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1));
                    }
                })
            })
            .collect();
        let cpu0 = cpu_ticks();
        let out = rt.block_on(crowd::run(Arc::clone(&server), &plan));
        let cores_busy = cpu0.zip(cpu_ticks()).map(|((b0, t0), (b1, t1))| {
            (b1 - b0) as f64 / (t1 - t0).max(1) as f64
                * std::thread::available_parallelism().map_or(1, |n| n.get()) as f64
        });
        stop.store(true, Ordering::Relaxed);
        for b in busy {
            b.join().unwrap();
        }
        let verdict = rt.block_on(crowd::verify(&base, &plan, &out));
        let p99 = crowd::quantile(&out.answer_ms, 0.99);
        println!("{}", crowd::summary(label, &plan, &out, &verdict));
        println!(
            "  machine: {} cores, {} busy meanwhile (everything; {busy_threads} busy threads of this test)",
            std::thread::available_parallelism().map_or(1, |n| n.get()),
            cores_busy.map_or("?".to_string(), |c| format!("{c:.2}")),
        );
        println!(
            "  answer p99 {p99:.1} ms: {} the {P99_GOAL_MS:.0} ms goal",
            if p99 <= P99_GOAL_MS { "within" } else { "OVER" }
        );
        failed |= !verdict.problems.is_empty();
    }
    drop(server);
    std::process::exit(i32::from(failed));
}
