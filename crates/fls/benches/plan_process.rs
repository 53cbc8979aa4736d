//! The whole `fls plan` process, timed from outside (issue 29: "the 26 capitals as one whole
//! `fls plan` process ≤ 5 ms"): spawns the built binary N times per case and prints the median and
//! the minimum wall time from `spawn` to `wait`, with the cases that split it into its parts —
//! `fls --version` (exec, dynamic linking and argument parsing of the whole CLI: the floor of any
//! `fls` process), planning without writing, and planning with the 26 files written.
//!
//! ```text
//! cargo bench -p fls --bench plan_process            # the binary cargo builds beside the bench
//! FLS=target/release/fls RUNS=200 cargo bench -p fls --bench plan_process -- exact
//! ```
//!
//! `FLS` picks another binary (e.g. the release build, or an older one to compare); `RUNS` the
//! runs per case (default 100). Each case runs once untimed first (page cache, a warm binary).
//! On a shared machine the minimum is the figure least disturbed by other work; the median says
//! what a typical run costs.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const LETTERS: &str = "ABCDEFGHIJKLMNOPQRSTUVWXYZ";

fn main() {
    // `cargo bench` passes `--bench`; any other argument keeps the cases whose name contains it.
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    let fls = std::env::var_os("FLS").map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_fls")), PathBuf::from);
    let runs: usize = std::env::var("RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(100);
    let out = std::env::temp_dir().join(format!("fls-plan-process-{}", std::process::id()));
    let out_s = out.display().to_string();
    let cases: Vec<(&str, Vec<&str>, bool)> = vec![
        ("fls --version (process start, no planning)", vec!["--version"], false),
        ("plan A-Z, exact, nothing written", vec!["plan", LETTERS], false),
        ("plan A-Z -o DIR, exact (26 files)", vec!["plan", LETTERS, "-o", &out_s], true),
        ("plan A-Z, reference, nothing written", vec!["plan", LETTERS, "--profile", "reference"], false),
        (
            "plan A-Z -o DIR, reference (26 files)",
            vec!["plan", LETTERS, "--profile", "reference", "-o", &out_s],
            true,
        ),
    ];
    println!("binary: {} ({runs} runs per case)", fls.display());
    println!("| case | median ms | min ms |");
    println!("|---|---|---|");
    for (name, args, writes) in cases {
        if filter.as_ref().is_some_and(|f| !name.contains(f.as_str())) {
            continue;
        }
        let mut times = Vec::with_capacity(runs);
        for i in 0..=runs {
            if writes {
                // A fresh folder each run: the 26 files and the folder are created, as a user's first run.
                let _ = std::fs::remove_dir_all(&out);
            }
            let t0 = Instant::now();
            let status = Command::new(&fls)
                .args(&args)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .expect("run fls");
            let dt = t0.elapsed();
            assert!(status.success(), "{name}: {status}");
            if i > 0 {
                times.push(dt);
            }
        }
        times.sort_unstable();
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        println!("| {name} | {:.2} | {:.2} |", ms(times[times.len() / 2]), ms(times[0]));
    }
    let _ = std::fs::remove_dir_all(&out);
}
