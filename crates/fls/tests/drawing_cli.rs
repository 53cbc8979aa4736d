//! `fls plan --drawing` through the binary: an SVG drawing planned into the letter frame, and bad
//! drawings refused as bad input (exit code 2, a message, not a usage error, no file, no panic).
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failed unwrap is a failed test

use assert_cmd::Command;
use fls_core::{SegmentState, Trajectory};

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

#[test]
fn a_drawing_is_planned_in_the_letter_frame_and_named_by_its_file() {
    // A circle (r = 30) beside a triangle, 100 × 60 user units: width-limited, k = 0.4 / 100, so
    // the circle's centre at x = (30 − 50)·k = −0.08 m, z = 0.12 m, radius 0.12 m.
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("logo.svg");
    std::fs::write(
        &svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 60">
             <circle cx="30" cy="30" r="30" fill="none" stroke="black"/>
             <polygon points="70,60 100,60 85,0" fill="none" stroke="black"/></svg>"#,
    )
    .unwrap();
    let out = dir.path().join("logo.json");
    let assert = fls().args(["plan", "--drawing"]).arg(&svg).arg("-o").arg(&out).assert().success();
    let table = String::from_utf8_lossy(&assert.get_output().stdout).to_string();
    assert!(table.lines().nth(1).is_some_and(|row| row.trim_start().starts_with("logo")), "{table}");
    let t = Trajectory::read_reference_file(&out).unwrap();
    let lit: Vec<_> = t.fragments.iter().filter(|f| f.state == SegmentState::Lit).collect();
    assert_eq!(lit.len(), 4, "the circle and the triangle's three sides");
    let dark = t.fragments.iter().filter(|f| f.state == SegmentState::Dark).count();
    assert_eq!(dark, 1, "only between the circle and the triangle: the sides share their corners");
    let (centre, r) = (nalgebra::Point3::new(-0.08, 0.0, 0.12), 0.12);
    for p in &lit[0].positions {
        assert!(((p - centre).norm() - r).abs() < 0.1e-3, "{p} is off the circle");
    }
    let all = lit.iter().flat_map(|f| &f.positions);
    let (z_min, x_max) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(z, x), p| (z.min(p.z), x.max(p.x)));
    assert!(z_min.abs() < 1e-9 && (x_max - 0.2).abs() < 1e-9, "z from {z_min}, x to {x_max}");
}

#[test]
fn bad_drawings_exit_2_naming_the_problem_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let head = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100" viewBox="0 0 100 100">"#;
    let files = [
        ("not_xml.svg", "this is <not an svg & not xml\n".to_string()),
        (
            "empty.svg",
            format!(r#"{head}<defs><circle id="c" cx="50" cy="50" r="40" stroke="black"/></defs></svg>"#),
        ),
        ("dot.svg", format!(r#"{head}<path d="M 50 50 L 50 50" stroke="black"/></svg>"#)),
    ];
    for (name, text) in &files {
        std::fs::write(d.join(name), text).unwrap();
    }
    let cases = [
        ("not_xml.svg", "not well-formed XML"),
        ("empty.svg", "nothing drawable"),
        ("dot.svg", "zero-size drawing"),
        ("missing.svg", "cannot read the file"),
    ];
    for (name, want) in cases {
        let out = d.join("out.json");
        let assert = fls().args(["plan", "--drawing"]).arg(d.join(name)).arg("-o").arg(&out).assert().code(2);
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        assert!(stderr.contains(&format!("--drawing {}", d.join(name).display())), "{name}: {stderr}");
        assert!(stderr.contains(want), "{name}: stderr {stderr:?} lacks {want:?}");
        assert!(!stderr.contains("Usage") && !stderr.contains("panicked"), "{name}: {stderr}");
        assert!(!out.exists(), "{name} wrote a file");
    }
    // Nothing to plan at all is bad input too, naming the way out.
    let assert = fls().arg("plan").assert().code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("--drawing") && !stderr.contains("Usage"), "{stderr}");
}
