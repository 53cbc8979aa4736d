//! The analysis report as text tables (`fls study analyze` without `--json`).

use std::fmt::Write as _;

use crate::analysis::Report;

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.digits$}"))
}

/// The report as the text tables `fls study analyze` prints.
pub fn tables(r: &Report) -> String {
    let mut text = String::new();
    let out = &mut text;
    let _ = writeln!(out, "{} responses from {} subjects\n", r.responses, r.subjects);
    let _ = writeln!(
        out,
        "letter  answers  detected  %detected  mean confidence (correct)  mean duration correct (s)"
    );
    for (l, s) in &r.letters {
        let _ = writeln!(
            out,
            "{l:<6}  {:>7}  {:>8}  {:>8.1}%  {:>25}  {:>25}",
            s.n,
            s.detected,
            s.detected_pct,
            opt(s.mean_confidence_correct, 2),
            opt(s.mean_duration_s, 2)
        );
    }
    let _ = writeln!(out, "\nsequence  subjects  %detected  mean duration correct (s)");
    for (q, s) in &r.sequences {
        let _ = writeln!(
            out,
            "{q:<8}  {:>8}  {:>8.1}%  {:>25}",
            s.subjects,
            s.detected_pct,
            opt(s.mean_duration_s, 2)
        );
    }
    let _ = writeln!(out, "\ncorrect letters  subjects");
    for (k, n) in &r.subjects_by_correct {
        let _ = writeln!(out, "{k:>15}  {n:>8}");
    }
    let c = &r.chi_square;
    let _ = writeln!(
        out,
        "\nchi-square (letter x detected): X2({}, N={}) = {}, p = {}",
        c.dof,
        c.n,
        opt(c.statistic, 4),
        opt(c.p, 4)
    );
    for p in &r.pairwise {
        let _ =
            writeln!(out, "  {} vs {} (Yates): X2 = {}, p = {}", p.a, p.b, opt(p.statistic, 4), opt(p.p, 4));
    }
    let an = &r.anova;
    let _ = writeln!(
        out,
        "one-way ANOVA, correct durations by sequence: F({}, {}) = {}, p = {}",
        an.df_between,
        an.df_within,
        opt(an.f, 4),
        opt(an.p, 4)
    );
    for t in &r.tukey {
        let _ =
            writeln!(out, "  Tukey HSD {} vs {}: diff = {:.2} s, p = {:.4}", t.a, t.b, t.mean_diff_s, t.p);
    }
    if let Some(c) = &r.conditions {
        let _ =
            writeln!(out, "\ncondition             answers  detected  %detected  mean confidence (correct)");
        for (name, s) in &c.by_condition {
            let _ = writeln!(
                out,
                "{name:<20}  {:>7}  {:>8}  {:>8.1}%  {:>25}",
                s.n,
                s.detected,
                s.detected_pct,
                opt(s.mean_confidence_correct, 2)
            );
        }
        let t = &c.chi_square;
        let _ = writeln!(
            out,
            "chi-square (condition x detected): X2({}, N={}) = {}, p = {}",
            t.dof,
            t.n,
            opt(t.statistic, 4),
            opt(t.p, 4)
        );
    }
    text
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::analysis::{analyze, read_csv, Acceptance};

    #[test]
    fn the_tables_name_every_letter_and_the_tests() {
        let csv = "participant_id,sequence,position,letter,answer,confidence,duration_ms\n\
                   1,NOSE,0,N,N,5,2000\n1,NOSE,1,O,O,4,3000\n2,OSEN,0,O,C,2,4000\n2,OSEN,3,N,N,5,2500\n";
        let rows = read_csv(csv.as_bytes(), "test").unwrap();
        assert_eq!(rows.len(), 4);
        let text = tables(&analyze(&rows, &Acceptance::default()));
        assert!(text.starts_with("4 responses from 2 subjects"), "{text}");
        for needle in ["\nN  ", "\nO  ", "chi-square (letter x detected)", "one-way ANOVA"] {
            assert!(text.contains(needle), "{needle:?} not in {text}");
        }
    }
}
