//! `fls plan` and `fls letters` through the binary: outputs, formats, pictures and bad input
//! (exit code 2, a message, no file, no panic).
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failed unwrap is a failed test

use std::path::Path;

use assert_cmd::Command;
use fls_core::Trajectory;

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

fn golden(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fls-mopl/tests/fixtures/trajectory_data")
        .join(format!("{name}.json"))
}

#[test]
fn plan_reference_reproduces_golden_n() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("N.json");
    fls()
        .args([
            "plan",
            "N",
            "--fps",
            "30",
            "--speed",
            "0.75",
            "--accel",
            "0.1",
            "--profile",
            "reference",
            "-o",
        ])
        .arg(&out)
        .assert()
        .success();
    let got = Trajectory::read_reference_file(&out).unwrap();
    let want = Trajectory::read_reference_file(&golden("N_0.4x0.6m_fps30_speed0.75_accel0.1")).unwrap();
    assert_eq!(got.setpoint_count(), want.setpoint_count());
    for (g, w) in got.fragments.iter().zip(&want.fragments) {
        assert_eq!(g.state, w.state);
        for (p, q) in g.positions.iter().zip(&w.positions) {
            assert!((p - q).abs().max() < 1e-4);
        }
    }
    // Our versioned keys are there, and the reference keys too.
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["format"], "fls-trajectory");
    assert_eq!(v["profile"], "reference");
    assert!(v["duration"].is_number() && v["duration_s"].is_number());
}

#[test]
fn several_letters_write_a_folder_with_every_format_and_picture() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plans");
    fls().args(["plan", "NOSE", "--format", "csv", "-o"]).arg(&out).arg("--svg").arg(&out).assert().success();
    for l in ["N", "O", "S", "E"] {
        let csv = std::fs::read_to_string(out.join(format!("{l}.csv"))).unwrap();
        assert!(csv.starts_with("t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,state\n"));
        let t = Trajectory::read_csv(csv.as_bytes(), l).unwrap();
        assert!(t.setpoint_count() > 100);
        let svg = std::fs::read_to_string(out.join(format!("{l}.svg"))).unwrap();
        assert!(svg.contains("#FFA500"), "{l}.svg has no lit segment colour");
    }
    let png = dir.path().join("E.png");
    fls().args(["plan", "E", "--format", "animation", "--png"]).arg(&png).assert().success();
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
}

#[test]
fn letters_json_lists_26_letters() {
    let out = fls().args(["letters", "--json"]).assert().success().get_output().stdout.clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let rows = v.as_array().unwrap();
    // The paper's 26 capitals, then futural's other 68 printable ASCII glyphs (the space aside).
    assert_eq!(rows.iter().filter(|r| r["source"] == "paper").count(), 26);
    assert_eq!(rows.iter().filter(|r| r["source"] == "futural").count(), 68);
    assert!(rows.iter().any(|r| r["letter"] == "n") && rows.iter().any(|r| r["letter"] == "7"));
    let n = rows.iter().find(|r| r["letter"] == "N").unwrap();
    assert_eq!(
        (n["lit"].as_u64(), n["dark"].as_u64(), n["return"].as_u64(), n["total"].as_u64()),
        (Some(3), Some(0), Some(1), Some(4))
    );
}

#[test]
fn strokes_file_in_metres_is_planned_as_given() {
    let dir = tempfile::tempdir().unwrap();
    let strokes = dir.path().join("v.json");
    std::fs::write(
        &strokes,
        r#"{"frame": "metres", "strokes": [[[-0.1, 0, 0.3], [0, 0, 0], [0.1, 0, 0.3]]]}"#,
    )
    .unwrap();
    let out = dir.path().join("v_plan.json");
    fls().args(["plan", "V", "--strokes"]).arg(&strokes).arg("-o").arg(&out).assert().success();
    let t = Trajectory::read_reference_file(&out).unwrap();
    assert_eq!(t.start_position, nalgebra::Point3::new(-0.1, 0.0, 0.3));
    let last = *t.fragments[0].positions.last().unwrap();
    assert_eq!(last, nalgebra::Point3::new(0.1, 0.0, 0.3));
}

#[test]
fn bad_input_exits_2_with_a_message_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let files = [
        ("one_point.json", "[[[0,0,0]]]"),
        ("truncated.json", "[[[0,0,0],[0,1"),
        ("wrong_shape.json", r#"{"x": 1}"#),
        ("coincident.json", "[[[0,0,0],[0,0,0]]]"),
        ("string.json", r#"[[[0,0,0],["a",1,0]]]"#),
    ];
    for (name, text) in files {
        std::fs::write(d.join(name), text).unwrap();
    }
    let s = |name: &str| d.join(name).display().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["7".into()], "unknown letter"),
        (vec!["".into()], "empty"),
        (vec!["N".into(), "--fps".into(), "0".into()], "fps"),
        (vec!["N".into(), "--fps".into(), "-30".into()], "fps"),
        (vec!["N".into(), "--speed".into(), "0".into()], "speed"),
        (vec!["N".into(), "--speed".into(), "nan".into()], "speed"),
        (vec!["N".into(), "--accel".into(), "-1".into()], "accel"),
        (vec!["N".into(), "--width".into(), "0".into()], "width"),
        (vec!["N".into(), "--height".into(), "inf".into()], "height"),
        (vec!["N".into(), "--profile".into(), "bogus".into()], "bogus"),
        (vec!["X".into(), "--strokes".into(), s("one_point.json")], "at least 2"),
        (vec!["X".into(), "--strokes".into(), s("truncated.json")], "line 1"),
        (vec!["X".into(), "--strokes".into(), s("wrong_shape.json")], "strokes"),
        (vec!["X".into(), "--strokes".into(), s("coincident.json")], "coincident"),
        (vec!["X".into(), "--strokes".into(), s("string.json")], "strokes[0][1][0]"),
        (vec!["X".into(), "--strokes".into(), s("missing.json")], "missing.json"),
    ];
    for (args, want) in cases {
        let out = d.join("out.json");
        let assert = fls().arg("plan").args(&args).arg("-o").arg(&out).assert().code(2);
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        assert!(stderr.contains(want), "{args:?}: stderr {stderr:?} lacks {want:?}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} wrote a file");
    }
}

#[test]
fn help_explains_units_and_defaults() {
    let out = fls().args(["plan", "--help"]).assert().success().get_output().stdout.clone();
    let help = String::from_utf8_lossy(&out);
    for want in ["m/s", "m/s²", "[default: 30]", "--strokes", "reference"] {
        assert!(help.contains(want), "--help lacks {want:?}");
    }
}

#[test]
fn a_text_is_one_drawing_and_an_unknown_character_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("hello.json");
    fls().args(["plan", "--text", "Hi 42", "-o"]).arg(&out).assert().success();
    let t: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let states: Vec<&str> =
        t["segments"].as_array().unwrap().iter().map(|s| s["state"].as_str().unwrap()).collect();
    assert_eq!(states.iter().filter(|s| **s == "RETURN").count(), 1, "{states:?}");
    assert!(states.iter().filter(|s| **s == "LIT").count() >= 6, "{states:?}");
    // One baseline: the lowest lit point is z = 0 (no descender in "Hi 42"), the highest the top of
    // the i's dot, one font unit (0.6 m / 21) above the cap height.
    let lit_z: Vec<f64> = t["segments"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["state"] == "LIT")
        .flat_map(|s| {
            s["position"].as_array().unwrap().iter().map(|p| p[2].as_f64().unwrap()).collect::<Vec<_>>()
        })
        .collect();
    let (lo, hi) = lit_z.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), z| (l.min(*z), h.max(*z)));
    assert!(lo.abs() < 0.005 && (hi - 0.6 * 22.0 / 21.0).abs() < 0.005, "z from {lo} to {hi}");
    // A one-capital text is the paper's letter itself.
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    fls().args(["plan", "--text", "N", "--profile", "reference", "-o"]).arg(&a).assert().success();
    fls().args(["plan", "N", "--profile", "reference", "-o"]).arg(&b).assert().success();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    for (text, named) in [("Aéb", "U+00E9"), ("☃", "U+2603")] {
        let bad = dir.path().join("bad.json");
        let assert = fls().args(["plan", "--text", text, "-o"]).arg(&bad).assert().code(2);
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        assert!(stderr.contains(named) && !stderr.contains("Usage"), "{stderr}");
        assert!(!bad.exists());
    }
    let assert = fls().args(["plan", "N", "--text", "N"]).assert().code(2);
    assert!(String::from_utf8_lossy(&assert.get_output().stderr).contains("give one of them"));
}

#[test]
fn a_text_shared_among_flss_is_written_per_fls_and_keeps_its_separation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("k3");
    fls().args(["plan", "--text", "HELLO", "--fls", "3", "-o"]).arg(&out).assert().success();
    let read = |i: usize| -> fls_core::Trajectory {
        fls_core::Trajectory::read_file(&out.join(format!("fls-{i}/trajectory.json"))).unwrap()
    };
    let fleet: Vec<fls_core::Trajectory> = (1..=3).map(read).collect();
    let lit = fleet.iter().filter(|t| t.fragments.iter().any(|f| f.state.is_lit())).count();
    assert!(lit >= 2, "{lit} FLSs draw");
    // Recomputed here: every pair at least the default 0.25 m apart at every setpoint time.
    let points: Vec<Vec<nalgebra::Point3<f64>>> = fleet.iter().map(|t| t.all_points()).collect();
    let n = points.iter().map(Vec::len).max().unwrap();
    for a in 0..3 {
        for b in a + 1..3 {
            for i in 0..n {
                let (p, q) = (points[a][i.min(points[a].len() - 1)], points[b][i.min(points[b].len() - 1)]);
                assert!(
                    (p - q).norm() >= 0.25,
                    "FLS {} and {} at setpoint {i}: {}",
                    a + 1,
                    b + 1,
                    (p - q).norm()
                );
            }
        }
    }
}
