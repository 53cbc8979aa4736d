//! `fls study analyze` and `fls study design` from the command line: the paper's numbers, JSON keys,
//! exit code 2 with a message for bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use assert_cmd::Command;
use serde_json::Value;

/// The paper's §4.2 counts (S 4/20, E 6/20, O 9/20, N 13/20) in the export schema.
fn paper_csv() -> String {
    let seqs = ["NOSE", "OSEN", "SENO", "ENOS"];
    let mut rows = Vec::new();
    for i in 0..20 {
        let seq = seqs[i % 4];
        for (pos, l) in seq.chars().enumerate() {
            rows.push((format!("s{i:02}"), seq, pos, l, "?".to_string(), 60_000 + 1000 * i));
        }
    }
    for (l, k) in [('S', 4), ('E', 6), ('O', 9), ('N', 13)] {
        for r in rows.iter_mut().filter(|r| r.3 == l).take(k) {
            r.4 = l.to_string();
        }
    }
    let mut text = String::from("participant_id,sequence,position,letter,answer,confidence,duration_ms\n");
    for (id, seq, pos, l, a, d) in rows {
        text += &format!("{id},{seq},{pos},{l},{a},3,{d}\n");
    }
    text
}

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

#[test]
fn analyze_json_gives_the_papers_tests() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("paper.csv");
    std::fs::write(&csv, paper_csv()).unwrap();
    let svg = dir.path().join("box.svg");
    let out = fls()
        .args(["study", "analyze", "--csv"])
        .arg(&csv)
        .arg("--json")
        .arg("--svg")
        .arg(&svg)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    let chi = &r["chi_square"];
    assert!((chi["statistic"].as_f64().unwrap() - 9.583_333_333).abs() < 1e-6);
    assert!((chi["p"].as_f64().unwrap() - 0.022_461_160_9).abs() < 1e-6);
    assert_eq!((chi["dof"].as_u64(), chi["n"].as_u64()), (Some(3), Some(80)));
    let ns = r["pairwise"].as_array().unwrap().iter().find(|p| p["a"] == "N" && p["b"] == "S").unwrap();
    assert!((ns["p"].as_f64().unwrap() - 0.010_504_258_4).abs() < 1e-6);
    assert_eq!(r["letters"]["N"]["detected"], 13);
    assert_eq!(r["letters"]["S"]["detected_pct"], 20.0);
    for key in ["sequences", "subjects_by_correct", "anova", "tukey"] {
        assert!(!r[key].is_null(), "missing {key}");
    }
    assert_eq!(r["anova"]["df_between"], 3);
    assert_eq!(r["anova"]["df_within"], 32 - 4);
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    // Tables by default, and the acceptance options change the counts.
    let out = fls().args(["study", "analyze", "--csv"]).arg(&csv).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("chi-square") && text.contains("Tukey HSD"), "{text}");
    let out =
        fls().args(["study", "analyze", "--json", "--synonym", "S=?", "--csv"]).arg(&csv).output().unwrap();
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["letters"]["S"]["detected"], 20);
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    std::fs::write(
        &bad,
        "participant_id,sequence,position,letter,answer,confidence,duration_ms\np,NOSE,0,N,N,7,10\n",
    )
    .unwrap();
    let missing = dir.path().join("missing.csv");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--csv".into(), bad.display().to_string()], "confidence 7"),
        (vec!["--csv".into(), missing.display().to_string()], "--csv"),
        (vec!["--db".into(), missing.display().to_string()], "--db"),
        (vec!["--csv".into(), bad.display().to_string(), "--synonym".into(), "OO".into()], "--synonym"),
        (vec![], "--db"),
    ];
    for (args, want) in cases {
        let out = fls().args(["study", "analyze"]).args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
    let out = fls().args(["study", "design", "NOSE", "--kind", "latin"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = fls().args(["study", "serve", "--db", "x.db", "--listen", "nowhere"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    // --flights pointing at a folder without DIR/<LETTER>/flight.csv.
    let db = dir.path().join("s.db");
    let out = fls()
        .args(["study", "serve", "--listen", "127.0.0.1:0", "--db"])
        .arg(&db)
        .arg("--flights")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--flights"));
}

#[test]
fn design_prints_the_papers_square_and_a_williams_design() {
    let out = fls().args(["study", "design", "NOSE"]).output().unwrap();
    assert_eq!(String::from_utf8(out.stdout).unwrap(), "NOSE\nOSEN\nSENO\nENOS\n");
    let out = fls().args(["study", "design", "NOSE", "--kind", "williams"]).output().unwrap();
    assert_eq!(String::from_utf8(out.stdout).unwrap(), "NOES\nOSNE\nSEON\nENSO\n");
}

#[test]
fn analyze_reads_the_study_database() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("study.db");
    {
        let mut store = fls_study::Store::open(&db).unwrap();
        for _ in 0..4 {
            let p = store.create_participant().unwrap();
            for (pos, l) in p.sequence.chars().enumerate() {
                let r = fls_study::store::NewResponse {
                    letter: l.to_string(),
                    position: pos as i64,
                    answer: if l == 'N' { "n".into() } else { "?".into() },
                    confidence: 4,
                    duration_ms: 20_000 + 1000 * pos as i64,
                };
                store.add_response(&p.id, &r).unwrap().unwrap();
            }
        }
    }
    let out = fls().args(["study", "analyze", "--json", "--db"]).arg(&db).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["responses"], 16);
    assert_eq!(r["letters"]["N"]["detected"], 4);
    assert_eq!(r["letters"]["N"]["mean_confidence_correct"], 4.0);
    let out = fls().args(["study", "analyze", "--study", "9", "--db"]).arg(&db).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--study: no study 9"), "{out:?}");
    let out = fls().args(["study", "analyze", "--study", "last", "--db"]).arg(&db).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--study: \"last\" is not a study id or `all`"),
        "{out:?}"
    );
    let out = fls().args(["study", "analyze", "--json", "--study", "all", "--db"]).arg(&db).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(serde_json::from_slice::<Value>(&out.stdout).unwrap()["responses"], 16);
}

#[test]
fn serve_shows_the_letters_drawn_by_one_and_by_two_flss_as_conditions() {
    let dir = tempfile::tempdir().unwrap();
    for k in [1, 2] {
        let out = fls()
            .args(["illuminate", "NOSE", "--fls", &k.to_string(), "--localization", "truth", "--repeat", "1"])
            .args(["--quiet", "--out"])
            .arg(dir.path().join(format!("k{k}")))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let db = dir.path().join("study.db");
    let spec = |name: &str, k: usize| format!("{name}={}", dir.path().join(format!("k{k}")).display());
    // Bad specs are refused before serving.
    let out =
        fls().args(["study", "serve", "--db"]).arg(&db).args(["--condition", "nodir"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected NAME=DIR"));
    let out = fls()
        .args(["study", "serve", "--db"])
        .arg(&db)
        .args(["--condition", "x=/nonexistent"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("fls-1/flight.csv"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The good ones make a study with the factor; the server starts (stopped once it listens).
    let seen =
        serve_until_listening(&db, &["--condition", &spec("1 FLS", 1), "--condition", &spec("2 FLSs", 2)]);
    assert!(seen.contains("shown in conditions \"1 FLS\", \"2 FLSs\""), "{seen}");
    let mut store = fls_study::Store::open(&db).unwrap();
    let (_, config) = store.current_study().unwrap();
    assert_eq!(config.conditions, ["1 FLS", "2 FLSs"]);
    for l in ["N", "O", "S", "E"] {
        let by = &config.condition_stimuli[l];
        assert!(matches!(by["1 FLS"], fls_study::config::Stimulus::FlightLog { .. }), "{l}");
        match &by["2 FLSs"] {
            fls_study::config::Stimulus::FleetFlightLogs { csvs } => assert_eq!(csvs.len(), 2, "{l}"),
            other => panic!("{l}: {other:?}"),
        }
    }
    let p = store.create_participant().unwrap();
    assert_eq!(p.conditions, ["1 FLS", "2 FLSs", "1 FLS", "2 FLSs"]);
}

#[test]
fn serve_takes_flights_of_letters_the_study_does_not_show() {
    // The default study shows N, O, S, E; these flights are of A and B.
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let out = fls()
        .args(["illuminate", "AB", "--localization", "truth", "--repeat", "1", "--quiet", "--out"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let db = dir.path().join("study.db");
    let seen = serve_until_listening(&db, &["--flights", run.to_str().unwrap()]);
    assert!(seen.contains("the flown letters AB (the study showed NOSE)"), "{seen}");
    let mut store = fls_study::Store::open(&db).unwrap();
    let (_, config) = store.current_study().unwrap();
    assert_eq!(config.letters, ["A", "B"]);
    for l in ["A", "B"] {
        assert!(matches!(config.stimuli[l], fls_study::config::Stimulus::FlightLog { .. }), "{l}");
    }
    let p = store.create_participant().unwrap();
    assert_eq!(p.sequence.len(), 2);
}

/// Starts `fls study serve` on a free port with `extra`, reads its stderr until it listens, stops
/// it and returns what it said.
fn serve_until_listening(db: &std::path::Path, extra: &[&str]) -> String {
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("fls"))
        .args(["study", "serve", "--listen", "127.0.0.1:0", "--admin-token", "t", "--db"])
        .arg(db)
        .args(extra)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    let t0 = std::time::Instant::now();
    while !seen.contains("serving http://") {
        let mut line = String::new();
        if std::io::BufRead::read_line(&mut stderr, &mut line).unwrap() == 0 {
            break;
        }
        seen += &line;
        assert!(t0.elapsed() < std::time::Duration::from_secs(60), "{seen}");
    }
    let _ = child.kill();
    let _ = child.wait();
    seen
}
