//! New-user edges of the redesign issue, through the binary: a truncated log is not measured, a
//! `vicon.json` is measured in its run's window, `fly` reads every trajectory format, completions.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failed unwrap is a failed test

mod common;

use assert_cmd::Command;
use predicates::prelude::PredicateBooleanExt;

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

fn run_n(dir: &std::path::Path) -> std::path::PathBuf {
    fls()
        .args(["illuminate", "N", "--localization", "truth", "--repeat", "1", "--quiet", "--out"])
        .arg(dir)
        .assert()
        .success();
    dir.join("N")
}

fn summary_mm(n: &std::path::Path) -> f64 {
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(n.join("summary.json")).unwrap()).unwrap();
    s["delta_traj_mm"].as_f64().unwrap()
}

#[test]
fn a_log_cut_short_is_refused_and_names_the_row_counts() {
    let dir = tempfile::tempdir().unwrap();
    let n = run_n(&dir.path().join("r"));
    let full = std::fs::read_to_string(n.join("flight.csv")).unwrap();
    let lines: Vec<&str> = full.lines().collect();
    let cut = dir.path().join("r/cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::copy(n.join("summary.json"), cut.join("summary.json")).unwrap();
    std::fs::copy(n.join("trajectory.json"), cut.join("trajectory.json")).unwrap();
    std::fs::write(cut.join("flight.csv"), lines[..lines.len() / 2].join("\n") + "\n").unwrap();
    fls()
        .args(["metric", "--flight"])
        .arg(cut.join("flight.csv"))
        .arg("--trajectory")
        .arg(cut.join("trajectory.json"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("truncated").and(predicates::str::contains("log_rows")));
    // The whole log beside its summary is measured as before.
    let m = common::metric_json(&n.join("flight.csv"), &n.join("trajectory.json"));
    assert!((m["delta_traj_mm"].as_f64().unwrap() - summary_mm(&n)).abs() < 1e-9);
}

#[test]
fn a_runs_vicon_json_is_measured_in_its_trajectory_window() {
    let dir = tempfile::tempdir().unwrap();
    let n = run_n(&dir.path().join("r"));
    let out = fls()
        .args(["metric", "--json", "--flight"])
        .arg(n.join("vicon.json"))
        .arg("--trajectory")
        .arg(n.join("trajectory.json"))
        .assert()
        .success()
        .stderr(predicates::str::contains("trajectory window"))
        .get_output()
        .stdout
        .clone();
    let m: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let v = m["delta_traj_mm"].as_f64().unwrap();
    // Same samples as the summary's paper form (every row of the trajectory phase).
    assert!((v - summary_mm(&n)).abs() < 1e-6, "vicon.json {v} mm vs summary {} mm", summary_mm(&n));
    assert!(m["window_s"].is_array());
}

#[test]
fn fly_reads_the_trajectory_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("N.csv");
    fls().args(["plan", "N", "--format", "csv", "-o"]).arg(&csv).assert().success();
    fls()
        .args(["fly", "--connect", "tcp:127.0.0.1:9", "--dry-run", "--trajectory"])
        .arg(&csv)
        .assert()
        .success()
        .stdout(predicates::str::contains("not connecting"));
}

#[test]
fn completions_are_printed_for_each_shell() {
    for shell in ["bash", "zsh", "fish"] {
        let out = fls().args(["completions", shell]).assert().success().get_output().stdout.clone();
        let text = String::from_utf8(out).unwrap();
        assert!(
            text.contains("illuminate") && text.contains("pipeline") && text.contains("levers"),
            "{shell}"
        );
    }
    fls().args(["completions", "tcsh"]).assert().code(2);
}

#[test]
fn the_manual_page_is_roff_and_names_the_commands() {
    let out = fls().arg("manpage").assert().success().get_output().stdout.clone();
    let text = String::from_utf8(out).unwrap();
    assert!(text.starts_with(".ie") || text.contains(".TH"), "{}", &text[..text.len().min(200)]);
    assert!(text.contains("illuminate") && text.contains("completions"));
}

#[test]
fn a_reader_that_goes_away_early_gets_no_error() {
    use std::io::Read;
    use std::process::{Command as Std, Stdio};
    for args in [&["manpage"][..], &["completions", "bash"][..], &["study", "analyze", "--help"][..]] {
        let mut child = Std::new(assert_cmd::cargo::cargo_bin("fls"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Read one byte, then close the pipe as `head -c 1` does.
        let mut out = child.stdout.take().unwrap();
        let mut byte = [0u8; 1];
        let _ = out.read(&mut byte);
        drop(out);
        let status = child.wait().unwrap();
        let mut err = String::new();
        child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
        assert!(!err.contains("error") && !err.contains("panicked"), "{args:?}: {err}");
        assert!(status.success() || status.code() == Some(141), "{args:?}: {status:?}");
    }
}

#[test]
fn an_output_name_the_export_does_not_write_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("E.json");
    fls().args(["plan", "E", "-o"]).arg(&traj).assert().success();
    for (kind, name, says) in
        [("long-exposure", "x.jpg", ".png"), ("gif", "x.mp4", ".gif"), ("skyc", "x.zip", ".skyc")]
    {
        let out = dir.path().join(name);
        fls()
            .args(["export", kind, "--trajectory"])
            .arg(&traj)
            .arg("-o")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(predicates::str::contains(says).and(predicates::str::contains(name)));
        assert!(!out.exists(), "{kind}: nothing written under {name}");
    }
    fls()
        .args(["export", "long-exposure", "--trajectory"])
        .arg(&traj)
        .arg("-o")
        .arg(dir.path().join("x.PNG"))
        .assert()
        .success();
}

#[test]
fn a_shape_written_with_z_up_plans_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let strokes = dir.path().join("z_up.json");
    std::fs::write(&strokes, r#"{"strokes": [[[0, 0, 0], [0.4, 0, 1], [0.8, 0, 2]]]}"#).unwrap();
    let o = fls()
        .args(["plan", "Z", "--strokes"])
        .arg(&strokes)
        .arg("-o")
        .arg(dir.path().join("z.json"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("warning") && err.contains("same y") && err.contains("flat line"), "{err}");
}

#[test]
fn fly_to_a_closed_port_says_why_once_and_leaves_no_log_behind() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("n.json");
    fls().args(["plan", "N", "-o"]).arg(&traj).assert().success();
    let o = fls()
        .current_dir(dir.path())
        .args(["fly", "--connect", "tcp:127.0.0.1:9", "--position-source", "none", "--trajectory"])
        .arg(&traj)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("Connection refused").count(), 1, "{err}");
    let left: Vec<_> =
        std::fs::read_dir(dir.path().join("runs")).map(|d| d.flatten().collect()).unwrap_or_default();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn one_spelling_per_concept_and_the_old_ones_still_work() {
    let dir = tempfile::tempdir().unwrap();
    // -o/--output for every output, files and folders; --out stays an alias.
    let run = |args: &[&str], out: &std::path::Path| {
        fls()
            .args(["illuminate", "N", "--localization", "truth", "--repeat", "1", "--quiet"])
            .args(args)
            .arg(out)
            .assert()
            .success();
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("N/summary.json")).unwrap()).unwrap();
        s
    };
    // A colour is #RRGGBB or R,G,B wherever one is taken.
    let s = run(&["--led-color", "#FF0000", "-o"], &dir.path().join("a"));
    assert_eq!(s["led_fragments"][0]["rgb"], serde_json::json!([255, 0, 0]), "{s}");
    let s = run(&["--led-color", "0,255,0", "--out"], &dir.path().join("b"));
    assert_eq!(s["led_fragments"][0]["rgb"], serde_json::json!([0, 255, 0]));
    let traj = dir.path().join("a/N/trajectory.json");
    for flag in ["--led-color", "--color"] {
        fls()
            .args(["export", "long-exposure", "--trajectory"])
            .arg(&traj)
            .args([flag, "255,165,0", "--output"])
            .arg(dir.path().join(format!("x{flag}.png")))
            .assert()
            .success();
    }
    fls()
        .args(["export", "long-exposure", "--trajectory"])
        .arg(&traj)
        .args(["--led-color", "300,0,0", "-o"])
        .arg(dir.path().join("bad.png"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("#RRGGBB or R,G,B"));
    // --listen takes HOST:PORT with or without tcp: for both servers.
    let port = common::free_port();
    let mut sim = std::process::Command::new(assert_cmd::cargo::cargo_bin("fls"))
        .args(["sim", "serve", "--shm", "none", "--listen", &format!("127.0.0.1:{port}")])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    common::wait_listening(port, "sim serve");
    let _ = sim.kill();
    let _ = sim.wait();
    fls()
        .args(["study", "serve", "--listen", "tcp:not-an-address", "--db"])
        .arg(dir.path().join("s.db"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("or tcp:HOST:PORT"));
}

/// The subcommands are built only when run (`#[command(defer = true)]` in main.rs), so a `///`
/// doc on an `Args` struct (or a struct it flattens) would replace the command's own description
/// in its `--help`: each command's help must open with the line `fls --help` lists for it.
#[test]
fn each_command_s_help_opens_with_its_description_in_the_list() {
    let top = String::from_utf8(fls().arg("--help").output().unwrap().stdout).unwrap();
    let listed: Vec<(String, String)> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter(|l| !l.starts_with("   ")) // a wrapped description's next line
        .filter_map(|l| {
            let l = l.trim_start();
            let (name, about) = l.split_once(' ')?;
            (!about.trim().is_empty()).then(|| (name.to_owned(), about.trim().to_owned()))
        })
        .filter(|(name, _)| name != "help")
        .collect();
    assert!(listed.len() >= 13, "commands listed: {listed:?}");
    for (name, about) in listed {
        let help = String::from_utf8(fls().args([&name, "--help"]).output().unwrap().stdout).unwrap();
        // The list wraps long descriptions: compare the first words.
        let head: String = about.chars().take(40).collect();
        assert!(
            help.starts_with(&head),
            "`fls {name} --help` opens {:?}, the list says {about:?}",
            help.lines().next()
        );
    }
}
