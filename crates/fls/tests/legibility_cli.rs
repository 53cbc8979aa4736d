//! `fls legibility` through the binary (issue 15): pictures drawn by an independent renderer
//! (Pillow: tests/fixtures/legibility_renders.py) read right, a dark noisy picture reads `none`,
//! flights of `fls illuminate` are read from their light and scored in their summary, bad input
//! exits 2 naming the argument.
//!
//! python3 with Pillow and numpy is required (scripts/test installs them): when missing, the test
//! fails saying so, it never skips.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use assert_cmd::Command;

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

fn json_of(cmd: &mut Command) -> serde_json::Value {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "fls failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn check_candidates(reading: &serde_json::Value) {
    let c = reading["candidates"].as_array().unwrap();
    assert!(!c.is_empty() && c.len() <= 5, "{reading}");
    let scores: Vec<f64> = c.iter().map(|x| x["score"].as_f64().unwrap()).collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "not best first: {scores:?}");
    assert!(scores.iter().sum::<f64>() <= 1.0 + 1e-9, "scores sum over 1: {scores:?}");
}

#[test]
fn pictures_by_an_independent_renderer_read_right_and_noise_reads_none() {
    let dir = tempfile::tempdir().unwrap();
    let plans = dir.path().join("plans");
    fls().args(["plan", "ABCDEFGHIJKLMNOPQRSTUVWXYZ", "-o"]).arg(&plans).assert().success();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/legibility_renders.py");
    let mut right = 0;
    let mut misses = Vec::new();
    for seed in ["1", "2"] {
        let pics = dir.path().join(format!("pics{seed}"));
        let out =
            std::process::Command::new("python3").arg(&script).arg(&plans).arg(&pics).arg(seed).output();
        let out = out.unwrap_or_else(|e| panic!("this test needs python3 with Pillow and numpy: {e}"));
        assert!(
            out.status.success(),
            "the Pillow renderer failed; it needs python3 with Pillow and numpy (scripts/test installs them):\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let paths: Vec<String> = String::from_utf8_lossy(&out.stdout).lines().map(str::to_string).collect();
        assert_eq!(paths.len(), 27);
        let res = json_of(fls().arg("legibility").args(&paths).arg("--json"));
        let res = res.as_array().unwrap();
        assert_eq!(res.len(), 27);
        for (r, path) in res.iter().zip(&paths) {
            assert_eq!(r["image"], path.as_str());
            check_candidates(r);
            let name = Path::new(path).file_stem().unwrap().to_string_lossy().to_string();
            let top = r["candidates"][0]["char"].as_str().unwrap();
            if name == "blank" {
                assert_eq!(top, "none", "blank read as {top}");
            } else if top == name {
                right += 1;
            } else {
                misses.push(format!("{name}->{top}"));
            }
        }
    }
    // Stated threshold: at least 24 of 26 on each set (here over two sets: 48 of 52).
    assert!(right >= 48, "{right}/52 right; misses {misses:?}");
}

#[test]
fn illuminate_scores_its_letters_and_flights_read_back_the_same() {
    let dir = tempfile::tempdir().unwrap();
    fls()
        .args(["illuminate", "N", "--localization", "truth", "--repeat", "1", "--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("N/summary.json")).unwrap()).unwrap();
    let leg = &s["legibility"];
    assert_eq!(leg["read"], "N", "{leg}");
    assert_eq!(leg["intended_rank"], 1);
    let p = leg["intended_score"].as_f64().unwrap();
    assert!(p > 0.5 && p <= 1.0, "{p}");
    check_candidates(leg);
    let table = std::fs::read_to_string(dir.path().join("table.md")).unwrap();
    assert!(table.contains("Read as") && table.contains(&format!("N ({p:.2})")), "{table}");
    // The run folder and the letter folder both work; the intended letter comes from the summary.
    for flight in [dir.path().to_path_buf(), dir.path().join("N")] {
        let res = json_of(fls().arg("legibility").arg("--flight").arg(&flight).arg("--json"));
        let r = &res.as_array().unwrap()[0];
        assert_eq!(r["source"], "flight");
        assert_eq!(r["intended"], "N");
        assert_eq!(r["intended_rank"], 1);
        check_candidates(r);
    }
    // The long exposure illuminate wrote reads as the summary says.
    let res = json_of(fls().arg("legibility").arg(dir.path().join("N/long_exposure.png")).args([
        "--intended",
        "N",
        "--json",
    ]));
    assert_eq!(res[0]["candidates"][0]["char"], "N");
    assert!((res[0]["intended_score"].as_f64().unwrap() - p).abs() < 0.02, "{res} vs {p}");
    let text = fls().arg("legibility").arg(dir.path().join("N/long_exposure.png")).output().unwrap();
    assert!(String::from_utf8_lossy(&text.stdout).contains("read"), "table header");
}

#[test]
fn a_text_flown_reads_back_as_a_word_with_each_glyphs_box() {
    // Issue 29: `fls legibility --word --json` prints [{"image", "text", "glyphs": [{"char",
    // "score", "box"}]}], case kept, and `fls illuminate --text` puts the same reading in its summary.
    let dir = tempfile::tempdir().unwrap();
    fls()
        .args(["illuminate", "--text", "Go 9", "--localization", "truth", "--repeat", "1", "--seed", "1"])
        .args(["--quiet", "-o"])
        .arg(dir.path())
        .assert()
        .success();
    let folder = dir.path().join("Go_9");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap()).unwrap();
    let leg = &s["legibility"];
    assert_eq!(leg["text"], "Go 9", "{leg}");
    assert_eq!(leg["read"], "Go 9", "{leg}");
    assert_eq!(leg["intended_rank"], 1, "{leg}");
    let png = folder.join("long_exposure.png");
    let res = json_of(fls().arg("legibility").arg(&png).args(["--word", "--json"]));
    let r = &res.as_array().unwrap()[0];
    assert_eq!(r["image"], png.display().to_string().as_str());
    assert_eq!(r["text"], "Go 9", "{r}");
    let glyphs = r["glyphs"].as_array().unwrap();
    let chars: Vec<&str> = glyphs.iter().map(|g| g["char"].as_str().unwrap()).collect();
    assert_eq!(chars, ["G", "o", "9"]);
    let mut right_edge = 0;
    for (g, in_summary) in glyphs.iter().zip(leg["glyphs"].as_array().unwrap()) {
        let score = g["score"].as_f64().unwrap();
        assert!(score > 0.5 && score <= 1.0, "{g}");
        let b: Vec<u64> = g["box"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
        assert!(b.len() == 4 && b[0] < b[2] && b[1] < b[3] && b[2] <= 480 && b[3] <= 640, "{g}");
        assert!(b[0] >= right_edge, "boxes not left to right: {r}");
        right_edge = b[2];
        assert_eq!(g["box"], in_summary["box"], "the summary read the same picture");
    }
    let table = fls().arg("legibility").arg(&png).arg("--word").output().unwrap();
    assert!(String::from_utf8_lossy(&table.stdout).contains("\"Go 9\""), "table");
    // --word reads pictures: with --flight it is a usage error.
    let out = fls().arg("legibility").arg(&png).arg("--word").arg("--flight").arg(&folder).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bad_input_exits_2_naming_the_argument() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.png");
    std::fs::write(&junk, b"not a picture").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec![], "IMAGE"),
        (vec![dir.path().join("missing.png").display().to_string()], "missing.png"),
        (vec![junk.display().to_string()], "junk.png"),
        (vec![junk.display().to_string(), "--intended".into(), "NO".into()], "--intended"),
        (vec![junk.display().to_string(), "--top".into(), "0".into()], "--top"),
        (vec!["--flight".into(), dir.path().display().to_string()], "flight.csv"),
    ];
    for (args, needle) in cases {
        let out = fls().arg("legibility").args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
