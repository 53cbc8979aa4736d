//! The statistics of `fls study analyze` against scipy.stats, to 1e-6 absolute, on many generated
//! data sets (and the paper's counts). scipy is the oracle (tests/fixtures/scipy_oracle.py); when
//! python3 or scipy is missing this test fails and says so.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::process::Command;

use fls_study::analysis::{analyze, read_csv, write_csv, Acceptance, ResponseRow};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

const ORACLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/scipy_oracle.py");
const TOL: f64 = 1e-6;

fn oracle(csv_paths: &[std::path::PathBuf]) -> Vec<Value> {
    let out = Command::new("python3").arg(ORACLE).args(csv_paths).output().unwrap_or_else(|e| {
        panic!("cannot run python3 (needed as the scipy oracle; scripts/test installs numpy and scipy): {e}")
    });
    assert!(
        out.status.success(),
        "the scipy oracle failed (is scipy installed? `python3 -m pip install numpy scipy`):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("oracle prints JSON")
}

/// A data set shaped like a real study: `n` subjects, round-robin over `seqs`, per-letter detection
/// probabilities and per-sequence speeds drawn from the seed; answers in mixed case and spacing.
fn generate(seed: u64, n: usize, seqs: &[&str]) -> Vec<ResponseRow> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let letters: Vec<char> = seqs[0].chars().collect();
    let p_detect: BTreeMap<char, f64> = letters.iter().map(|&l| (l, rng.gen_range(0.15..0.85))).collect();
    let speed: Vec<f64> = seqs.iter().map(|_| rng.gen_range(0.4..1.6)).collect();
    let wrong = ["8", "circle", "Z", "I don't know", "M", "?", "a light"];
    let mut rows = Vec::new();
    for i in 0..n {
        let si = i % seqs.len();
        for (pos, l) in seqs[si].chars().enumerate() {
            let ok = rng.gen::<f64>() < p_detect[&l];
            let answer = if ok {
                match rng.gen_range(0..4) {
                    0 => l.to_ascii_lowercase().to_string(),
                    1 => format!("  {l} "),
                    _ => l.to_string(),
                }
            } else {
                wrong[rng.gen_range(0..wrong.len())].to_string()
            };
            // Gamma(4)-like durations: sum of four exponentials, in ms.
            let mean_ms = 25_000.0 * speed[si];
            let d: f64 = (0..4).map(|_| -(1.0 - rng.gen::<f64>()).ln() * mean_ms / 4.0).sum();
            rows.push(ResponseRow {
                participant_id: format!("p{i:03}"),
                sequence: seqs[si].to_string(),
                position: pos as u32,
                letter: l.to_string(),
                answer,
                confidence: rng.gen_range(1..=5),
                duration_ms: d as i64,
                condition: String::new(),
            });
        }
    }
    rows
}

fn near(what: &str, got: Option<f64>, want: &Value, bad: &mut Vec<String>) {
    match (got, want.as_f64()) {
        (Some(g), Some(w)) if (g - w).abs() <= TOL => {}
        (None, None) => {}
        (g, w) => bad.push(format!("{what}: ours {g:?}, scipy {w:?}")),
    }
}

/// Compares every data set with one run of the oracle; returns the number of values compared.
fn compare_all(sets: &[(String, Vec<ResponseRow>)]) -> usize {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut paths = Vec::new();
    let mut reports = Vec::new();
    for (i, (_, rows)) in sets.iter().enumerate() {
        let path = dir.path().join(format!("responses{i}.csv"));
        let mut buf = Vec::new();
        write_csv(rows, &mut buf).expect("csv");
        std::fs::write(&path, &buf).expect("write csv");
        // Analyse what was written, as `fls study analyze --csv` does.
        let back = read_csv(buf.as_slice(), "generated").expect("read back");
        reports.push(analyze(&back, &Acceptance::default()));
        paths.push(path);
    }
    let oracles = oracle(&paths);
    assert_eq!(oracles.len(), sets.len());
    let mut bad = Vec::new();
    let mut checked = 0;
    for ((label, _), (rep, o)) in sets.iter().zip(reports.iter().zip(&oracles)) {
        let before = bad.len();
        checked += compare(rep, o, &mut bad);
        if bad.len() > before {
            bad.insert(before, format!("-- {label}"));
        }
    }
    assert!(bad.is_empty(), "mismatches with scipy:\n{}", bad.join("\n"));
    checked
}

fn compare(rep: &fls_study::analysis::Report, o: &Value, bad: &mut Vec<String>) -> usize {
    near("chi2", rep.chi_square.statistic, &o["chi2"], bad);
    near("chi2 p", rep.chi_square.p, &o["chi2_p"], bad);
    let mut checked = 2;
    for p in &rep.pairwise {
        let key = format!("{}{}", p.a, p.b);
        let w = &o["pairs"][&key];
        if w.is_null() {
            if p.p.is_some() {
                bad.push(format!("pair {key}: ours {:?}, scipy undefined", p.p));
            }
            continue;
        }
        near(&format!("pair {key} statistic"), p.statistic, &w[0], bad);
        near(&format!("pair {key} p"), p.p, &w[1], bad);
        checked += 2;
    }
    near("anova F", rep.anova.f, &o["anova_f"], bad);
    near("anova p", rep.anova.p, &o["anova_p"], bad);
    if let Some(df) = o["df"].as_array() {
        let want: Vec<u64> = df.iter().filter_map(Value::as_u64).collect();
        if want != [rep.anova.df_between as u64, rep.anova.df_within as u64] {
            bad.push(format!(
                "anova df: ours ({}, {}), scipy {want:?}",
                rep.anova.df_between, rep.anova.df_within
            ));
        }
    }
    checked += 2;
    if let Some(tk) = o["tukey"].as_object() {
        for (key, want) in tk {
            let (a, b) = key.split_once('|').expect("key a|b");
            match rep.tukey.iter().find(|t| t.a == a && t.b == b) {
                Some(t) => {
                    near(&format!("tukey {key} p"), Some(t.p), want, bad);
                    near(&format!("tukey {key} diff"), Some(t.mean_diff_s), &o["tukey_diff"][key], bad);
                    checked += 2;
                }
                None => bad.push(format!("tukey {key}: missing")),
            }
        }
    }
    checked
}

#[test]
fn paper_counts_match_scipy_and_the_paper() {
    let text = include_str!("fixtures/paper_counts.csv");
    let rows = read_csv(text.as_bytes(), "paper_counts.csv").expect("fixture");
    compare_all(&[("paper counts".into(), rows.clone())]);
    let rep = analyze(&rows, &Acceptance::default());
    // §4.2: χ²(3, N = 80) = 9.58, p = 0.023; N vs S p = 0.011 (scipy: 9.5833, 0.022461, 0.010504).
    assert!((rep.chi_square.statistic.unwrap() - 9.583_333_333).abs() < 1e-6);
    assert!((rep.chi_square.p.unwrap() - 0.022_461_160_9).abs() < 1e-6);
    assert_eq!((rep.chi_square.dof, rep.chi_square.n), (3, 80));
    let ns = rep.pairwise.iter().find(|p| p.a == "N" && p.b == "S").unwrap();
    assert!((ns.p.unwrap() - 0.010_504_258_4).abs() < 1e-6);
}

#[test]
fn generated_data_sets_match_scipy() {
    let paper = ["NOSE", "OSEN", "SENO", "ENOS"];
    let williams5 =
        ["ABECD", "BCADE", "CDBEA", "DECAB", "EADBC", "DCEBA", "EDACB", "AEBDC", "BACED", "CBDAE"];
    let mut sets = Vec::new();
    for seed in 0..30u64 {
        let n = [8, 12, 20, 24, 40, 80][seed as usize % 6];
        sets.push((format!("paper design, seed {seed}, n {n}"), generate(seed, n, &paper)));
    }
    for seed in 100..106u64 {
        sets.push((format!("5 letters, seed {seed}"), generate(seed, 30, &williams5)));
    }
    let checked = compare_all(&sets);
    assert!(checked > 500, "only {checked} values compared");
}
