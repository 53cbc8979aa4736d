//! The admin analysis page: the paper's tables, the tests and the box plot, as one HTML page.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::analysis::{self, Acceptance, Report, ResponseRow};
use crate::legibility::MachineReading;

fn num(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_string(), |x| format!("{x:.digits$}"))
}

fn p_cell(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 0.05 => format!("<strong>{p:.4}</strong>"),
        Some(p) => format!("{p:.4}"),
        None => "–".into(),
    }
}

/// Renders the analysis of `rows` (already analysed into `rep`) as a full HTML page.
/// `machine`: the legibility recogniser's reading of each letter's stimulus, shown beside people's
/// detection rate.
pub fn render(
    rep: &Report,
    rows: &[ResponseRow],
    acc: &Acceptance,
    title: &str,
    machine: &BTreeMap<String, Option<MachineReading>>,
) -> String {
    let mut h = String::new();
    header(&mut h, rep, acc, title);
    letters_section(&mut h, rep, machine);
    if let Some(c) = &rep.conditions {
        conditions_section(&mut h, c, machine);
    }
    sequences_section(&mut h, rep);
    tests_section(&mut h, rep);
    h += "</tbody></table><p class=\"muted\">p-values below 0.05 are in bold.</p></section><section><h2>Durations</h2>";
    h += &analysis::boxplot_svg(
        &analysis::correct_durations_by_sequence(rows, acc),
        "Duration of correct answers by sequence",
    );
    h += "</section></main></body></html>";
    h
}

/// The page head, the title line and the acceptance rule.
fn header(h: &mut String, rep: &Report, acc: &Acceptance, title: &str) {
    let _ = write!(
        h,
        "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>Analysis · fls study</title>\
         <link rel=\"stylesheet\" href=\"/static/study.css\"></head><body class=\"admin\"><main class=\"wide\">\
         <p><a href=\"/admin\">← Admin</a></p><h1>Analysis</h1><p class=\"muted\">{} · {} responses from {} subjects · \
         acceptance: exact letter (trimmed, case-folded){}{} · <a href=\"?eight_as_s={}\">{}</a> · \
         <a href=\"/api/admin/analysis.json\">JSON</a> · <a href=\"/api/admin/responses.csv\">CSV</a></p>",
        html_escape(title),
        rep.responses,
        rep.subjects,
        if acc.synonyms.is_empty() {
            String::new()
        } else {
            format!(
                ", synonyms {}",
                html_escape(
                    &acc.synonyms.iter().map(|(k, v)| format!("{k}: {}", v.join(", "))).collect::<Vec<_>>().join("; ")
                )
            )
        },
        if acc.eight_as_s { ", “8” counts as S" } else { "" },
        !acc.eight_as_s,
        if acc.eight_as_s { "do not count “8” as S" } else { "count “8” as S" },
    );
}

/// Per letter (the paper's Table 2), with the machine's reading of each stimulus.
fn letters_section(h: &mut String, rep: &Report, machine: &BTreeMap<String, Option<MachineReading>>) {
    *h += "<section><h2>Per letter (paper Table 2)</h2><table><thead><tr><th>Letter</th><th>Answers</th>\
          <th>Detected</th><th>% detected</th><th>Mean confidence (correct)</th><th>Mean duration, correct (s)</th>\
          <th>Mean duration, all (s)</th><th title=\"fls legibility: what the recogniser reads in the stimulus's \
          long exposure, and the score of the letter\">Machine reading (score)</th></tr></thead><tbody>";
    for (l, s) in &rep.letters {
        let reading = machine
            .get(l)
            .and_then(Option::as_ref)
            .map_or_else(|| "–".to_string(), |m| format!("{} ({:.2})", html_escape(&m.read), m.score));
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.0}%</td><td>{}</td><td>{}</td><td>{}</td><td class=\"machine\">{reading}</td></tr>",
            html_escape(l),
            s.n,
            s.detected,
            s.detected_pct,
            num(s.mean_confidence_correct, 2),
            num(s.mean_duration_s, 2),
            num(s.mean_duration_all_s, 2)
        );
    }
    *h += "</tbody></table></section>";
}

/// Per sequence (Table 3) and subjects by number of correct letters (Table 4).
fn sequences_section(h: &mut String, rep: &Report) {
    *h += "<section><h2>Per sequence (Table 3)</h2><table><thead><tr><th>Sequence</th>\
          <th>Subjects</th><th>% detected</th><th>Mean duration, correct (s)</th><th>Mean duration, all (s)</th>\
          </tr></thead><tbody>";
    for (q, s) in &rep.sequences {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{:.0}%</td><td>{}</td><td>{}</td></tr>",
            html_escape(q),
            s.subjects,
            s.detected_pct,
            num(s.mean_duration_s, 2),
            num(s.mean_duration_all_s, 2)
        );
    }
    *h +=
        "</tbody></table></section><section><h2>Subjects by number of correct letters (Table 4)</h2><table>\
          <thead><tr><th>Correct letters</th><th>Subjects</th><th>% of subjects</th></tr></thead><tbody>";
    for (k, n) in &rep.subjects_by_correct {
        let pct = if rep.subjects == 0 { 0.0 } else { 100.0 * *n as f64 / rep.subjects as f64 };
        let _ = write!(h, "<tr><td>{k}</td><td>{n}</td><td>{pct:.0}%</td></tr>");
    }
}

/// The tests: chi-square with Yates pairs, ANOVA with Tukey pairs.
fn tests_section(h: &mut String, rep: &Report) {
    *h += "</tbody></table></section><section><h2>Tests</h2>";
    let c = &rep.chi_square;
    let _ = write!(
        h,
        "<p>Letter × detected, chi-square test of independence: χ²({}, N = {}) = {}, p = {}.</p>",
        c.dof,
        c.n,
        num(c.statistic, 3),
        p_cell(c.p)
    );
    *h += "<table><thead><tr><th>Pair of letters</th><th>χ² (Yates)</th><th>p</th></tr></thead><tbody>";
    for p in &rep.pairwise {
        let _ = write!(
            h,
            "<tr><td>{} vs {}</td><td>{}</td><td>{}</td></tr>",
            html_escape(&p.a),
            html_escape(&p.b),
            num(p.statistic, 3),
            p_cell(p.p)
        );
    }
    let a = &rep.anova;
    let _ = write!(
        h,
        "</tbody></table><p>Durations of correct answers by sequence, one-way ANOVA: F({}, {}) = {}, p = {}.</p>",
        a.df_between,
        a.df_within,
        num(a.f, 3),
        p_cell(a.p)
    );
    *h += "<table><thead><tr><th>Pair of sequences</th><th>Mean difference (s)</th><th>q</th><th>p (Tukey HSD)</th>\
          </tr></thead><tbody>";
    for t in &rep.tukey {
        let _ = write!(
            h,
            "<tr><td>{} vs {}</td><td>{:.2}</td><td>{:.3}</td><td>{}</td></tr>",
            html_escape(&t.a),
            html_escape(&t.b),
            t.mean_diff_s,
            t.q,
            p_cell(Some(t.p))
        );
    }
}

/// The condition factor: per condition, per letter × condition (with the machine's reading of each
/// stimulus), and the test of condition × detected.
fn conditions_section(
    h: &mut String,
    c: &analysis::ConditionReport,
    machine: &BTreeMap<String, Option<MachineReading>>,
) {
    *h += "<section><h2>Per condition</h2><table><thead><tr><th>Condition</th><th>Answers</th><th>Detected</th>\
           <th>% detected</th><th>Mean confidence (correct)</th><th>Mean duration, correct (s)</th></tr></thead><tbody>";
    for (name, s) in &c.by_condition {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.0}%</td><td>{}</td><td>{}</td></tr>",
            html_escape(name),
            s.n,
            s.detected,
            s.detected_pct,
            num(s.mean_confidence_correct, 2),
            num(s.mean_duration_s, 2)
        );
    }
    *h += "</tbody></table><table><thead><tr><th>Letter</th>";
    for name in c.by_condition.keys() {
        let _ = write!(h, "<th>{}</th>", html_escape(name));
    }
    *h += "</tr></thead><tbody>";
    for (letter, cells) in &c.by_letter {
        let _ = write!(h, "<tr><td>{}</td>", html_escape(letter));
        for name in c.by_condition.keys() {
            let shown = cells
                .get(name)
                .map_or_else(|| "–".to_string(), |s| format!("{:.0}% of {}", s.detected_pct, s.n));
            let reading = machine
                .get(&format!("{letter} ({name})"))
                .and_then(Option::as_ref)
                .map_or_else(String::new, |m| {
                    format!(" <span class=\"machine\">· {} ({:.2})</span>", html_escape(&m.read), m.score)
                });
            let _ = write!(h, "<td>{shown}{reading}</td>");
        }
        *h += "</tr>";
    }
    let t = &c.chi_square;
    let _ = write!(
        h,
        "</tbody></table><p>Condition × detected, chi-square test of independence: χ²({}, N = {}) = {}, p = {}. \
         Cells: % detected of the answers (the machine's reading of the stimulus and its score).</p></section>",
        t.dof,
        t.n,
        num(t.statistic, 3),
        p_cell(t.p)
    );
}

/// Escapes text for HTML.
pub(crate) fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}
