//! `fls export long-exposure --led-plan`: the plan's colours on a trajectory and on a flight log
//! (matched to the trajectory flown), and the inputs it refuses.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fls() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fls"))
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// The README's plan: E's four strokes red, blue, yellow, dim green.
fn plan() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/led-plan-E.json")
}

/// Pixels close to each of the plan's stroke colours (a saturated core reads as the colour itself).
fn colour_counts(png: &Path) -> [usize; 3] {
    let img = image::open(png).unwrap().into_rgb8();
    let mut n = [0usize; 3];
    for p in img.pixels() {
        let [r, g, b] = p.0;
        n[0] += usize::from(r > 200 && g < 120 && b < 100); // red stroke (255, 60, 40)
        n[1] += usize::from(r < 120 && g > 150 && b > 200); // blue stroke (60, 200, 255)
        n[2] += usize::from(r > 200 && g > 170 && b < 100); // yellow stroke (255, 210, 40)
    }
    n
}

fn run(args: &[&str], paths: &[(&str, &Path)]) -> Output {
    let mut c = fls();
    c.args(["export", "long-exposure"]).args(args);
    for (flag, p) in paths {
        c.arg(flag).arg(p);
    }
    c.output().unwrap()
}

/// Flies `letter` in the simulator (truth localization: fast) into `out` and returns its folder.
fn illuminate(letter: &str, out: &Path) -> PathBuf {
    let o = fls()
        .args(["illuminate", letter, "--localization", "truth", "--quiet", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    out.join(letter)
}

#[test]
fn the_plans_colours_show_on_the_trajectory_and_on_the_flight() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = fls().args(["plan", "E", "-o"]).arg(d.join("E.json")).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = d.join("plan.png");
    let o = run(&[], &[("--trajectory", &d.join("E.json")), ("--led-plan", &plan()), ("-o", &out)]);
    assert!(o.status.success(), "{}", text(&o));
    let n = colour_counts(&out);
    assert!(n.iter().all(|&k| k > 100), "each stroke colour drawn: {n:?}");

    // Fly E and draw the log against the trajectory it flew.
    let e = illuminate("E", &d.join("run"));
    let flown = d.join("flown.png");
    let o = run(
        &["--pass", "0"],
        &[
            ("--flight", &e.join("flight.csv")),
            ("--trajectory", &e.join("trajectory.json")),
            ("--led-plan", &plan()),
            ("-o", &flown),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let m = colour_counts(&flown);
    assert!(m.iter().all(|&k| k > 100), "each stroke colour on the flight: {m:?}");
    // Without the plan the same log is one colour (the figures' orange): no blue stroke.
    let plain = d.join("plain.png");
    let o = run(&["--pass", "0"], &[("--flight", &e.join("flight.csv")), ("-o", &plain)]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(colour_counts(&plain)[1], 0);
}

#[test]
fn a_plan_needs_the_trajectory_flown_and_must_fit_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for letter in ["E", "S"] {
        let o = fls().args(["plan", letter, "-o"]).arg(d.join(format!("{letter}.json"))).output().unwrap();
        assert!(o.status.success(), "{}", text(&o));
    }
    // A flight log whose setpoints are E's.
    let e = illuminate("E", &d.join("run"));
    let flight = e.join("flight.csv");
    let out = d.join("x.png");
    let (plan, s_json, e_json) = (plan(), d.join("S.json"), d.join("E.json"));
    let cases: [(Vec<(&str, &Path)>, &str); 4] = [
        (vec![("--flight", &flight), ("--led-plan", &plan)], "--led-plan needs --trajectory"),
        (vec![("--trajectory", &s_json), ("--led-plan", &plan)], "fragments[1].lit = 1"),
        (
            vec![("--flight", &flight), ("--trajectory", &s_json), ("--led-plan", &plan)],
            "fragments[1].lit = 1",
        ),
        (vec![("--flight", &flight), ("--trajectory", &e_json)], "both together only with --led-plan"),
    ];
    for (paths, want) in cases {
        let mut all = paths.clone();
        all.push(("-o", &out));
        let o = run(&[], &all);
        assert_eq!(o.status.code(), Some(2), "{paths:?}: {}", text(&o));
        assert!(text(&o).contains(want), "{paths:?}: {}", text(&o));
        assert!(!out.exists(), "{paths:?}: nothing written");
    }
    // A log of another letter against E's trajectory matches no setpoint.
    let s = illuminate("S", &d.join("run_s"));
    let o = run(
        &[],
        &[
            ("--flight", &s.join("flight.csv")),
            ("--trajectory", &e.join("trajectory.json")),
            ("--led-plan", &plan),
            ("-o", &out),
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("rows in phase `trajectory` log a setpoint of --trajectory"), "{}", text(&o));
}
