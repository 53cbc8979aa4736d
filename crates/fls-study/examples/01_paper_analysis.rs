//! The paper's §4.2 tests from its counts (S 4/20, E 6/20, O 9/20, N 13/20), and the time the
//! analysis takes for larger studies.
//!
//! `cargo run --release -p fls-study --example 01_paper_analysis`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use fls_study::analysis::{analyze, Acceptance, ResponseRow};
use fls_study::stats::studentized_range_sf;

fn rows(subjects: usize) -> Vec<ResponseRow> {
    let seqs = ["NOSE", "OSEN", "SENO", "ENOS"];
    let mut rows = Vec::new();
    for i in 0..subjects {
        let seq = seqs[i % 4];
        for (pos, l) in seq.chars().enumerate() {
            rows.push(ResponseRow {
                participant_id: format!("s{i:04}"),
                sequence: seq.into(),
                position: pos as u32,
                letter: l.to_string(),
                answer: "?".into(),
                confidence: 3,
                duration_ms: 40_000 + (i as i64 * 7919 + pos as i64 * 104_729) % 90_000,
                condition: String::new(),
            });
        }
    }
    // Detection rates of the paper: S 20%, E 30%, O 45%, N 65%.
    for (l, pct) in [("S", 20), ("E", 30), ("O", 45), ("N", 65)] {
        let k = subjects * pct / 100;
        for r in rows.iter_mut().filter(|r| r.letter == l).take(k) {
            r.answer = l.into();
        }
    }
    rows
}

fn main() {
    let rep = analyze(&rows(20), &Acceptance::default());
    let c = &rep.chi_square;
    println!(
        "chi-square({}, N = {}) = {:.4}, p = {:.6}   (paper: 9.58, p = 0.023)",
        c.dof,
        c.n,
        c.statistic.unwrap(),
        c.p.unwrap()
    );
    for p in &rep.pairwise {
        println!("  {} vs {} (Yates): chi2 = {:.4}, p = {:.6}", p.a, p.b, p.statistic.unwrap(), p.p.unwrap());
    }
    println!();
    println!("{:>9}  {:>12}", "subjects", "analyze (ms)");
    for n in [20, 200, 2000] {
        let data = rows(n);
        let t0 = Instant::now();
        let reps = 5;
        for _ in 0..reps {
            std::hint::black_box(analyze(&data, &Acceptance::default()));
        }
        println!("{n:>9}  {:>12.2}", t0.elapsed().as_secs_f64() * 1000.0 / f64::from(reps));
    }
    let t0 = Instant::now();
    let mut s = 0.0;
    for i in 0..100 {
        s += studentized_range_sf(2.0 + f64::from(i) * 0.03, 4, 28.0);
    }
    println!(
        "\nstudentized range sf (k = 4, df = 28): {:.3} ms per call (checksum {s:.6})",
        t0.elapsed().as_secs_f64() * 10.0
    );
}
