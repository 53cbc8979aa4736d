//! `--led-plan` through the binary: bad plans exit 2 naming the field before any flight (fls
//! illuminate, fls fly --dry-run), a good plan flies and its summary says what each stroke showed.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failed unwrap is a failed test

use std::path::Path;

use assert_cmd::Command;

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// N has three lit fragments and a return: lit 0–2 are fragments 0–2, fragment 3 is the RETURN.
const BAD: [(&str, &str); 8] = [
    (
        r#"{"fragments": [{"lit": 0, "rgb": [255,0,0]}, {"lit": 2, "brightness": 1.5}]}"#,
        "fragments[1].brightness = 1.5",
    ),
    (r#"{"fragments": [{"lit": 5, "rgb": [255,0,0]}]}"#, "fragments[0].lit = 5"),
    (r#"{"fragments": [{"fragment": 3, "rgb": [255,0,0]}]}"#, "fragments[0].fragment = 3"),
    (r#"{"fragments": [{"lit": 0, "rgb": [256,0,0]}]}"#, "fragments[0].rgb = [256,0,0]"),
    (r#"{"fragments": [{"lit": 0, "color": [255,0,0]}]}"#, "fragments[0].color: unknown field"),
    (r#"{"default": {"brightness": -1}}"#, "default.brightness = -1"),
    (
        r#"{"fragments": [{"lit": 0, "rgb": [1,2,3]}, {"fragment": 0, "rgb": [4,5,6]}]}"#,
        "already styled by fragments[0]",
    ),
    (r#"{"fragments": [{"lit": 0, "#, "not valid JSON"),
];

#[test]
fn illuminate_refuses_a_bad_led_plan_before_any_flight_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (i, (text, want)) in BAD.iter().enumerate() {
        let plan = write(dir.path(), &format!("bad{i}.json"), text);
        let out = dir.path().join("never");
        let a = fls()
            .args(["illuminate", "N", "--localization", "truth", "--quiet", "--led-plan"])
            .arg(&plan)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(err.contains(want) && err.contains("--led-plan"), "{text}: {err}");
        assert!(!out.exists(), "{text}: created the output folder");
    }
    // Which letter could not take the plan is named (NOSE: O and S have one lit fragment each).
    let plan = write(dir.path(), "two.json", r#"{"fragments": [{"lit": 1, "rgb": [0,0,255]}]}"#);
    let a = fls()
        .args(["illuminate", "NOSE", "--localization", "truth", "--quiet", "--led-plan"])
        .arg(&plan)
        .arg("--out")
        .arg(dir.path().join("never"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains(": O: fragments[0].lit = 1") && err.contains("1 lit fragments (lit 0–0)"), "{err}");
    // The default in two places, and a missing file.
    let plan = write(dir.path(), "default.json", r#"{"default": {"rgb": [1,2,3]}}"#);
    let a = fls()
        .args(["illuminate", "N", "--led-color", "4,5,6", "--led-plan"])
        .arg(&plan)
        .arg("--out")
        .arg(dir.path().join("never"))
        .assert()
        .code(2);
    assert!(String::from_utf8_lossy(&a.get_output().stderr).contains("--led-color"));
    let a =
        fls().args(["illuminate", "N", "--led-plan"]).arg(dir.path().join("absent.json")).assert().code(2);
    assert!(String::from_utf8_lossy(&a.get_output().stderr).contains("cannot read the file"));
    // The default style's flags alone: a colour that is not one, a brightness out of range.
    for (flag, value, want) in
        [("--led-color", "255,0", "--led-color"), ("--led-brightness", "1.5", "--led-brightness 1.5")]
    {
        let a = fls()
            .args(["illuminate", "N", flag, value, "--out"])
            .arg(dir.path().join("never"))
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(err.contains(want), "{flag} {value}: {err}");
    }
    assert!(!dir.path().join("never").exists());
}

#[test]
fn illuminate_flies_a_two_colour_plan_and_says_what_each_stroke_showed() {
    let dir = tempfile::tempdir().unwrap();
    let plan = write(
        dir.path(),
        "plan.json",
        r#"{"default": {"rgb": [255,255,255], "brightness": 1.0},
            "fragments": [{"lit": 0, "rgb": [255,0,0]}, {"lit": 2, "brightness": 0.4}]}"#,
    );
    let out = dir.path().join("run");
    fls()
        .args(["illuminate", "N", "--repeat", "1", "--localization", "truth", "--quiet", "--led-plan"])
        .arg(&plan)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("N/summary.json")).unwrap()).unwrap();
    assert_eq!(s["landed"], true);
    let f = &s["led_fragments"];
    assert_eq!(f.as_array().unwrap().len(), 3, "{f}");
    assert_eq!((f[0]["fragment"].as_u64(), f[0]["lit"].as_u64()), (Some(0), Some(0)));
    assert_eq!(f[0]["rgb"], serde_json::json!([255, 0, 0]));
    assert_eq!(f[0]["brightness"].as_f64(), Some(1.0));
    assert_eq!(f[1]["rgb"], serde_json::json!([255, 255, 255]));
    assert_eq!(f[2]["rgb"], serde_json::json!([255, 255, 255]));
    assert!((f[2]["brightness"].as_f64().unwrap() - 0.4).abs() < 1e-6);
    assert!(out.join("N/long_exposure.png").exists());
    // The log's `led` keeps meaning on/off: the columns are DESIGN §3's.
    let csv = std::fs::read_to_string(out.join("N/flight.csv")).unwrap();
    assert!(csv.starts_with(
        "t_s,x_m,y_m,z_m,est_x_m,est_y_m,est_z_m,sp_x_m,sp_y_m,sp_z_m,led,battery_v,mode,phase,pass\n"
    ));
}

#[test]
fn fly_checks_the_led_plan_against_the_trajectory_before_connecting() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("N.json");
    fls().args(["plan", "N", "-o"]).arg(&t).assert().success();
    let fly = |plan: &Path| {
        let a = fls()
            .args(["fly", "--connect", "tcp:127.0.0.1:9", "--dry-run", "--trajectory"])
            .arg(&t)
            .arg("--led-plan")
            .arg(plan)
            .assert();
        let o = a.get_output();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).to_string())
    };
    for (i, (text, want)) in BAD.iter().enumerate() {
        let (code, err) = fly(&write(dir.path(), &format!("bad{i}.json"), text));
        assert_eq!(code, Some(2), "{text}: {err}");
        assert!(err.contains(want), "{text}: {err}");
    }
    let good = write(dir.path(), "good.json", r#"{"fragments": [{"fragment": 1, "rgb": [0,255,0]}]}"#);
    let (code, err) = fly(&good);
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn the_readmes_example_plan_fits_e_and_not_s() {
    // docs/examples/led-plan-E.json is the plan behind the README's four-colour E.
    let plan = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/led-plan-E.json");
    let dir = tempfile::tempdir().unwrap();
    for (letter, ok) in [("E", true), ("S", false)] {
        let t = dir.path().join(format!("{letter}.json"));
        fls().args(["plan", letter, "-o"]).arg(&t).assert().success();
        let a = fls()
            .args(["fly", "--connect", "tcp:127.0.0.1:9", "--dry-run", "--trajectory"])
            .arg(&t)
            .arg("--led-plan")
            .arg(&plan)
            .assert();
        let o = a.get_output();
        let err = String::from_utf8_lossy(&o.stderr);
        if ok {
            assert_eq!(o.status.code(), Some(0), "{letter}: {err}");
        } else {
            assert_eq!(o.status.code(), Some(2), "{letter}: {err}");
            assert!(err.contains("fragments[1].lit = 1"), "{letter}: {err}");
        }
    }
}
