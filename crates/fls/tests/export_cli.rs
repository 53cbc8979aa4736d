//! `fls export`: each subcommand writes its file from a golden trajectory (the fixtures of
//! fls-render), and bad input exits with 2, names the problem and writes nothing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use assert_cmd::Command;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fls-render/tests/fixtures").join(name)
}

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

const E: &str = "E_0.4x0.6m_fps30_speed0.75_accel0.1.json";

#[test]
fn every_export_writes_its_file() {
    let dir = tempfile::tempdir().unwrap();
    let t = fixture(E);
    let out = |name: &str| dir.path().join(name);
    fls().args(["export", "blender", "--trajectory"]).arg(&t).arg("-o").arg(out("E.py")).assert().success();
    let script = std::fs::read_to_string(out("E.py")).unwrap();
    assert!(script.contains("DATA = json.loads(") && script.contains("\"FLS\""));
    fls()
        .args(["export", "long-exposure", "--trajectory"])
        .arg(&t)
        .arg("-o")
        .arg(out("E.png"))
        .assert()
        .success();
    assert!(std::fs::read(out("E.png")).unwrap().starts_with(b"\x89PNG"));
    fls()
        .args(["export", "gif", "--width", "64", "--height", "80", "--fps", "2", "--trajectory"])
        .arg(&t)
        .arg("-o")
        .arg(out("E.gif"))
        .assert()
        .success();
    assert!(std::fs::read(out("E.gif")).unwrap().starts_with(b"GIF89a"));
    fls()
        .args(["export", "animation", "--width", "64", "--height", "80", "--fps", "2", "--trajectory"])
        .arg(&t)
        .arg("-o")
        .arg(out("E.apng"))
        .assert()
        .success();
    let apng = std::fs::read(out("E.apng")).unwrap();
    assert!(apng.starts_with(b"\x89PNG") && apng.windows(4).any(|w| w == b"acTL"), "an animated PNG");
    fls().args(["export", "skyc", "--trajectory"]).arg(&t).arg("-o").arg(out("E.skyc")).assert().success();
    let show = fls_render::skyc::read_skyc(std::fs::File::open(out("E.skyc")).unwrap(), "E.skyc").unwrap();
    assert_eq!(show.drones.len(), 1);
    fls()
        .args(["export", "frames", "--trajectory"])
        .arg(&t)
        .arg("-o")
        .arg(out("E.frames.json"))
        .assert()
        .success();
    fls()
        .args(["export", "trajectory", "--fps", "30", "--frames"])
        .arg(out("E.frames.json"))
        .arg("-o")
        .arg(out("E2.json"))
        .assert()
        .success();
    let back = fls_core::Trajectory::read_reference_file(&out("E2.json")).unwrap();
    let original = fls_core::Trajectory::read_reference_file(&t).unwrap();
    assert_eq!(back.setpoint_count(), original.setpoint_count());
}

#[test]
fn bad_input_exits_2_names_the_problem_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.json");
    std::fs::write(&empty, r#"{"fps": 30, "duration": 1, "start_position": [0, 0, 0], "segments": []}"#)
        .unwrap();
    let truncated = dir.path().join("truncated.json");
    std::fs::write(&truncated, r#"{"fps": 30, "duration": 1, "start_pos"#).unwrap();
    let t = fixture(E);
    let out = dir.path().join("out.bin");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["blender".into(), "--trajectory".into(), "/no/such/file.json".into()], "no such file"),
        (vec!["long-exposure".into(), "--trajectory".into(), empty.display().to_string()], "segments"),
        (vec!["skyc".into(), "--trajectory".into(), truncated.display().to_string()], "line 1"),
        (
            vec![
                "skyc".into(),
                "--trajectory".into(),
                t.display().to_string(),
                "--max-speed-xy".into(),
                "0.1".into(),
            ],
            "--max-speed-xy",
        ),
        (
            vec![
                "skyc".into(),
                "--trajectory".into(),
                t.display().to_string(),
                "--repeat".into(),
                "0".into(),
            ],
            "repeat",
        ),
        (
            vec![
                "long-exposure".into(),
                "--trajectory".into(),
                t.display().to_string(),
                "--width".into(),
                "3".into(),
            ],
            "--width",
        ),
        (
            vec![
                "gif".into(),
                "--trajectory".into(),
                t.display().to_string(),
                "--color".into(),
                "red".into(),
            ],
            "#RRGGBB",
        ),
        (vec!["long-exposure".into(), "--flight".into(), t.display().to_string()], "no rows"),
        (
            vec![
                "trajectory".into(),
                "--fps".into(),
                "30".into(),
                "--frames".into(),
                t.display().to_string(),
            ],
            "no frames",
        ),
    ];
    for (args, needle) in cases {
        // An output name of the kind the export writes, so the input's error is the one reported.
        let ext = match args[0].as_str() {
            "blender" => "py",
            "skyc" => "skyc",
            "long-exposure" => "png",
            "gif" => "gif",
            _ => "json",
        };
        let out = out.with_extension(ext);
        let assert = fls().arg("export").args(&args).arg("-o").arg(&out).assert().code(2);
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} wrote a file");
    }
}
