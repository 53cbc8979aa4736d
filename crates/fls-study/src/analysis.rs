//! The analysis of a study's responses: acceptance rules, the paper's tables and its tests.
//!
//! Input is one [`ResponseRow`] per answer (the export schema, [`CSV_HEADER`]). [`analyze`] builds a
//! [`Report`]: per letter % detected, mean confidence and mean duration of correct answers (paper
//! Table 2); per sequence % detected and mean duration of correct answers (Table 3); subjects by
//! number of correct letters (Table 4); the chi-square test of independence of letter × detected over
//! all answers; pairwise chi-square tests with Yates' correction for every pair of letters; one-way
//! ANOVA of correct answers' durations (s) grouped by the subject's sequence, and Tukey's HSD on the
//! same groups. [`boxplot_svg`] draws those durations per sequence.

use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Read;

use serde::{Deserialize, Serialize};

mod boxplot;
pub use boxplot::boxplot_svg;

use crate::stats;
use crate::StudyError;

/// The header of the response CSV that the server exports and `fls study analyze --csv` reads.
pub const CSV_HEADER: &str = "participant_id,sequence,position,letter,answer,confidence,duration_ms";

/// One stored answer.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ResponseRow {
    /// The participant's id.
    pub participant_id: String,
    /// The participant's sequence, one character per letter (e.g. `NOSE`).
    pub sequence: String,
    /// 0-based position of this letter in the sequence.
    pub position: u32,
    /// The letter shown.
    pub letter: String,
    /// What the participant typed.
    pub answer: String,
    /// Confidence, 1 (not confident at all) to 5 (very confident).
    pub confidence: u8,
    /// Time from the start of the animation to the Next click, ms.
    pub duration_ms: i64,
    /// The condition the letter was shown in (a study with conditions, e.g. `2 FLSs`); empty
    /// otherwise. An optional last CSV column, `condition`.
    #[serde(default)]
    pub condition: String,
}

/// The first characters that make a spreadsheet read a cell as a formula or a command (OWASP "CSV
/// injection": `=`, `+`, `-`, `@`, tab, carriage return).
pub const FORMULA_STARTS: [char; 6] = ['=', '+', '-', '@', '\t', '\r'];

/// A text as the exports write it into a CSV cell: with a leading `'` when it starts with one of
/// [`FORMULA_STARTS`] (a spreadsheet then shows it as text, without the `'`), or with `'` itself
/// (so that [`restore_cell`] gives every text back exactly, and a spreadsheet still shows the
/// original). Every other text is written as it is.
pub fn neutralise_cell(text: &str) -> Cow<'_, str> {
    match text.chars().next() {
        Some(c) if c == '\'' || FORMULA_STARTS.contains(&c) => Cow::Owned(format!("'{text}")),
        _ => Cow::Borrowed(text),
    }
}

/// The text of a CSV cell written by [`neutralise_cell`]: one leading `'` removed, when there is one.
pub fn restore_cell(cell: &str) -> &str {
    cell.strip_prefix('\'').unwrap_or(cell)
}

/// Reads response rows from CSV with the [`CSV_HEADER`] columns (extra columns are ignored). Each
/// cell goes through [`restore_cell`], so the export reads back exactly.
pub fn read_csv(reader: impl Read, what: &str) -> Result<Vec<ResponseRow>, StudyError> {
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::Headers).from_reader(reader);
    let headers =
        rdr.headers().map_err(|e| StudyError::Csv { what: what.into(), message: e.to_string() })?.clone();
    for col in CSV_HEADER.split(',') {
        if !headers.iter().any(|h| h == col) {
            return Err(StudyError::Csv {
                what: what.into(),
                message: format!("missing column {col:?} (expected header {CSV_HEADER})"),
            });
        }
    }
    let mut rows = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2;
        let at_line =
            |e: csv::Error| StudyError::Csv { what: what.into(), message: format!("line {line}: {e}") };
        let cells: csv::StringRecord = rec.map_err(at_line)?.iter().map(restore_cell).collect();
        let row: ResponseRow = cells.deserialize(Some(&headers)).map_err(at_line)?;
        validate_row(&row)
            .map_err(|m| StudyError::Csv { what: what.into(), message: format!("line {line}: {m}") })?;
        rows.push(row);
    }
    Ok(rows)
}

/// Writes response rows as CSV with the [`CSV_HEADER`] columns, and `condition` last when any row
/// has one. Every cell goes through [`neutralise_cell`]: no cell starts a formula in a spreadsheet.
pub fn write_csv(rows: &[ResponseRow], writer: impl std::io::Write) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(writer);
    let with_condition = rows.iter().any(|r| !r.condition.is_empty());
    let mut header: Vec<&str> = CSV_HEADER.split(',').collect();
    if with_condition {
        header.push("condition");
    }
    w.write_record(&header)?;
    for r in rows {
        let mut record = vec![
            r.participant_id.clone(),
            r.sequence.clone(),
            r.position.to_string(),
            r.letter.clone(),
            r.answer.clone(),
            r.confidence.to_string(),
            r.duration_ms.to_string(),
        ];
        if with_condition {
            record.push(r.condition.clone());
        }
        w.write_record(record.iter().map(|cell| neutralise_cell(cell).into_owned()))?;
    }
    w.flush()?;
    Ok(())
}

fn validate_row(r: &ResponseRow) -> Result<(), String> {
    if r.letter.chars().count() != 1 {
        return Err(format!("letter {:?} is not one character", r.letter));
    }
    if !(1..=5).contains(&r.confidence) {
        return Err(format!("confidence {} is outside 1..=5", r.confidence));
    }
    if r.duration_ms < 0 {
        return Err(format!("duration_ms {} is negative", r.duration_ms));
    }
    match r.sequence.chars().nth(r.position as usize) {
        Some(c) if r.letter.starts_with(c) => Ok(()),
        _ => Err(format!(
            "letter {:?} is not at position {} of sequence {:?}",
            r.letter, r.position, r.sequence
        )),
    }
}

/// When an answer counts as detecting its letter.
///
/// An answer and every accepted form are normalised the same way: surrounding whitespace trimmed,
/// inner runs of whitespace collapsed to one space, case folded (Unicode upper case). The answer is
/// correct when it equals the letter or one of the letter's synonyms. By default there are none; the
/// paper accepted "circular" for O and reports S both with and without "8".
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct Acceptance {
    /// Extra accepted answers per letter, e.g. `{"O": ["circular", "circle"]}`.
    pub synonyms: BTreeMap<String, Vec<String>>,
    /// Count "8" as S (the paper's alternative reading: 20% → 55% for S).
    pub eight_as_s: bool,
}

impl Acceptance {
    /// The paper's rules as it reports Table 2: "circular" accepted for O, "8" not accepted for S.
    pub fn paper() -> Self {
        let mut synonyms = BTreeMap::new();
        synonyms.insert("O".to_string(), vec!["circular".to_string()]);
        Self { synonyms, eight_as_s: false }
    }

    /// Reads an extra accepted answer `LETTER=ANSWER` (`fls study analyze --synonym O=circular`):
    /// the letter upper-cased, the answer as given.
    ///
    /// # Errors
    /// A message quoting the text when it is not one character, `=`, and a non-blank answer.
    pub fn parse_synonym(spec: &str) -> Result<(String, String), String> {
        spec.split_once('=')
            .filter(|(l, ans)| l.chars().count() == 1 && !ans.trim().is_empty())
            .map(|(letter, answer)| (letter.to_uppercase(), answer.to_string()))
            .ok_or_else(|| format!("{spec:?} is not LETTER=ANSWER"))
    }

    /// Trim, collapse whitespace, fold case.
    pub fn normalise(answer: &str) -> String {
        answer.split_whitespace().collect::<Vec<_>>().join(" ").to_uppercase()
    }

    /// Whether `answer` detects `letter` under these rules.
    pub fn is_correct(&self, letter: &str, answer: &str) -> bool {
        let a = Self::normalise(answer);
        let l = Self::normalise(letter);
        if a == l {
            return true;
        }
        if self.eight_as_s && l == "S" && a == "8" {
            return true;
        }
        self.synonyms
            .iter()
            .filter(|(k, _)| Self::normalise(k) == l)
            .flat_map(|(_, v)| v.iter())
            .any(|s| Self::normalise(s) == a)
    }
}

/// Table 2, one letter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LetterStats {
    /// Answers given for this letter.
    pub n: usize,
    /// Correct answers.
    pub detected: usize,
    /// 100 · detected / n.
    pub detected_pct: f64,
    /// Mean confidence of the correct answers (null without any).
    pub mean_confidence_correct: Option<f64>,
    /// Mean duration of the correct answers, s (the paper's "their average duration").
    pub mean_duration_s: Option<f64>,
    /// Mean duration of all answers for this letter, s.
    pub mean_duration_all_s: Option<f64>,
}

/// Table 3, one sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceStats {
    /// Subjects who saw this sequence.
    pub subjects: usize,
    /// Answers given in this sequence.
    pub n: usize,
    /// Correct answers.
    pub detected: usize,
    /// 100 · detected / n.
    pub detected_pct: f64,
    /// Mean duration of the correct answers, s (the durations the ANOVA compares).
    pub mean_duration_s: Option<f64>,
    /// Mean duration of all answers in this sequence, s.
    pub mean_duration_all_s: Option<f64>,
}

/// A chi-square test in the report. Fields are null when the test is undefined (a zero margin).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChiSquareReport {
    /// The statistic.
    pub statistic: Option<f64>,
    /// Degrees of freedom.
    pub dof: usize,
    /// Number of answers.
    pub n: usize,
    /// The p-value.
    pub p: Option<f64>,
}

/// A pairwise chi-square test (Yates' correction) between two letters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairReport {
    /// First letter.
    pub a: String,
    /// Second letter.
    pub b: String,
    /// The Yates-corrected statistic (null when undefined).
    pub statistic: Option<f64>,
    /// Its p-value.
    pub p: Option<f64>,
}

/// One-way ANOVA of correct answers' durations by sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnovaReport {
    /// The F statistic (null when undefined).
    pub f: Option<f64>,
    /// Groups − 1.
    pub df_between: usize,
    /// Correct answers − groups.
    pub df_within: usize,
    /// The p-value.
    pub p: Option<f64>,
    /// The sequences compared (those with at least one correct answer), in this order.
    pub groups: Vec<String>,
}

/// One Tukey HSD comparison between two sequences.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TukeyReport {
    /// First sequence.
    pub a: String,
    /// Second sequence.
    pub b: String,
    /// mean(a) − mean(b) of correct answers' durations, s.
    pub mean_diff_s: f64,
    /// The studentized range statistic.
    pub q: f64,
    /// The p-value.
    pub p: f64,
}

/// Everything `fls study analyze --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Number of answers analysed.
    pub responses: usize,
    /// Number of distinct participants.
    pub subjects: usize,
    /// The acceptance rules used.
    pub acceptance: Acceptance,
    /// Table 2.
    pub letters: BTreeMap<String, LetterStats>,
    /// Table 3.
    pub sequences: BTreeMap<String, SequenceStats>,
    /// Table 4: number of correct letters → number of subjects (every count from 0 to the longest
    /// sequence's length is present).
    pub subjects_by_correct: BTreeMap<String, usize>,
    /// Letter × detected over all answers.
    pub chi_square: ChiSquareReport,
    /// Every pair of letters, Yates-corrected.
    pub pairwise: Vec<PairReport>,
    /// Durations (s) of correct answers by sequence.
    pub anova: AnovaReport,
    /// Tukey's HSD on the same groups.
    pub tukey: Vec<TukeyReport>,
    /// A study with conditions (e.g. how many FLSs drew the letter): Table 2's figures per
    /// condition, per letter in each condition, and the chi-square test of condition × detected.
    /// Absent without conditions.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub conditions: Option<ConditionReport>,
}

/// The condition factor of a study (see [`Report::conditions`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionReport {
    /// Condition → its answers' figures over all letters.
    pub by_condition: BTreeMap<String, LetterStats>,
    /// Letter → condition → figures.
    pub by_letter: BTreeMap<String, BTreeMap<String, LetterStats>>,
    /// Condition × detected over all answers.
    pub chi_square: ChiSquareReport,
}

fn mean_opt(xs: &[f64]) -> Option<f64> {
    (!xs.is_empty()).then(|| stats::mean(xs))
}

fn pct(k: usize, n: usize) -> f64 {
    if n == 0 {
        0.0
    } else {
        100.0 * k as f64 / n as f64
    }
}

/// The durations (s) of correct answers, grouped by the subject's sequence; only sequences with at
/// least one correct answer, in name order.
pub fn correct_durations_by_sequence(rows: &[ResponseRow], acc: &Acceptance) -> BTreeMap<String, Vec<f64>> {
    let mut groups: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for r in rows.iter().filter(|r| acc.is_correct(&r.letter, &r.answer)) {
        groups.entry(r.sequence.clone()).or_default().push(r.duration_ms as f64 / 1000.0);
    }
    groups
}

/// Table 2's figures of the answers `idx` (and their detected/missed counts for a test).
fn letter_stats(rows: &[ResponseRow], correct: &[bool], idx: &[usize]) -> (LetterStats, Vec<f64>) {
    let ok: Vec<usize> = idx.iter().copied().filter(|&i| correct[i]).collect();
    let conf: Vec<f64> = ok.iter().map(|&i| f64::from(rows[i].confidence)).collect();
    let dur_ok: Vec<f64> = ok.iter().map(|&i| rows[i].duration_ms as f64 / 1000.0).collect();
    let dur_all: Vec<f64> = idx.iter().map(|&i| rows[i].duration_ms as f64 / 1000.0).collect();
    let stats = LetterStats {
        n: idx.len(),
        detected: ok.len(),
        detected_pct: pct(ok.len(), idx.len()),
        mean_confidence_correct: mean_opt(&conf),
        mean_duration_s: mean_opt(&dur_ok),
        mean_duration_all_s: mean_opt(&dur_all),
    };
    (stats, vec![ok.len() as f64, (idx.len() - ok.len()) as f64])
}

/// The condition factor's figures, when any answer has a condition.
fn condition_report(rows: &[ResponseRow], correct: &[bool]) -> Option<ConditionReport> {
    let names: BTreeSet<&str> = rows.iter().map(|r| r.condition.as_str()).filter(|c| !c.is_empty()).collect();
    if names.is_empty() {
        return None;
    }
    let mut by_condition = BTreeMap::new();
    let mut table = Vec::new();
    for c in &names {
        let idx: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].condition == *c).collect();
        let (stats, counts) = letter_stats(rows, correct, &idx);
        table.push(counts);
        by_condition.insert((*c).to_string(), stats);
    }
    let mut by_letter: BTreeMap<String, BTreeMap<String, LetterStats>> = BTreeMap::new();
    let letters: BTreeSet<&str> = rows.iter().map(|r| r.letter.as_str()).collect();
    for l in letters {
        for c in &names {
            let idx: Vec<usize> =
                (0..rows.len()).filter(|&i| rows[i].letter == l && rows[i].condition == *c).collect();
            if !idx.is_empty() {
                by_letter
                    .entry(l.to_string())
                    .or_default()
                    .insert((*c).to_string(), letter_stats(rows, correct, &idx).0);
            }
        }
    }
    let chi = stats::chi_square_independence(&table, false);
    let n = rows.iter().filter(|r| !r.condition.is_empty()).count();
    let chi_square = ChiSquareReport {
        statistic: chi.map(|c| c.statistic),
        dof: names.len().saturating_sub(1),
        n,
        p: chi.map(|c| c.p),
    };
    Some(ConditionReport { by_condition, by_letter, chi_square })
}

/// Builds the report for `rows` under the acceptance rules `acc`.
pub fn analyze(rows: &[ResponseRow], acc: &Acceptance) -> Report {
    let correct: Vec<bool> = rows.iter().map(|r| acc.is_correct(&r.letter, &r.answer)).collect();

    let letter_names: BTreeSet<String> = rows.iter().map(|r| r.letter.clone()).collect();
    let mut letters = BTreeMap::new();
    let mut table = Vec::new();
    for l in &letter_names {
        let idx: Vec<usize> = (0..rows.len()).filter(|&i| &rows[i].letter == l).collect();
        let (stats, counts) = letter_stats(rows, &correct, &idx);
        table.push(counts);
        letters.insert(l.clone(), stats);
    }
    let chi = stats::chi_square_independence(&table, false);
    let chi_square = ChiSquareReport {
        statistic: chi.map(|c| c.statistic),
        dof: letter_names.len().saturating_sub(1),
        n: rows.len(),
        p: chi.map(|c| c.p),
    };
    let (subjects, subjects_by_correct) = subjects_by_correct(rows, &correct);
    let (anova, tukey) = durations_by_sequence(rows, acc);
    Report {
        responses: rows.len(),
        subjects,
        acceptance: acc.clone(),
        letters,
        sequences: sequence_stats(rows, &correct),
        subjects_by_correct,
        chi_square,
        pairwise: pairwise(&letter_names, &table),
        anova,
        tukey,
        conditions: condition_report(rows, &correct),
    }
}

/// Per sequence: its subjects, responses, detections and mean durations.
fn sequence_stats(rows: &[ResponseRow], correct: &[bool]) -> BTreeMap<String, SequenceStats> {
    let mut sequences = BTreeMap::new();
    let seq_names: BTreeSet<String> = rows.iter().map(|r| r.sequence.clone()).collect();
    for s in &seq_names {
        let idx: Vec<usize> = (0..rows.len()).filter(|&i| &rows[i].sequence == s).collect();
        let subjects: BTreeSet<&str> = idx.iter().map(|&i| rows[i].participant_id.as_str()).collect();
        let ok: Vec<usize> = idx.iter().copied().filter(|&i| correct[i]).collect();
        let dur_ok: Vec<f64> = ok.iter().map(|&i| rows[i].duration_ms as f64 / 1000.0).collect();
        let dur_all: Vec<f64> = idx.iter().map(|&i| rows[i].duration_ms as f64 / 1000.0).collect();
        sequences.insert(
            s.clone(),
            SequenceStats {
                subjects: subjects.len(),
                n: idx.len(),
                detected: ok.len(),
                detected_pct: pct(ok.len(), idx.len()),
                mean_duration_s: mean_opt(&dur_ok),
                mean_duration_all_s: mean_opt(&dur_all),
            },
        );
    }
    sequences
}

/// How many subjects there are, and how many of them read 0, 1, 2, … letters correctly.
fn subjects_by_correct(rows: &[ResponseRow], correct: &[bool]) -> (usize, BTreeMap<String, usize>) {
    let mut per_subject: BTreeMap<&str, usize> = BTreeMap::new();
    for (r, &c) in rows.iter().zip(correct) {
        *per_subject.entry(r.participant_id.as_str()).or_default() += usize::from(c);
    }
    let max_letters = rows.iter().map(|r| r.sequence.chars().count()).max().unwrap_or(0);
    let mut by_correct: BTreeMap<String, usize> = (0..=max_letters).map(|k| (k.to_string(), 0)).collect();
    for &k in per_subject.values() {
        *by_correct.entry(k.to_string()).or_default() += 1;
    }
    (per_subject.len(), by_correct)
}

/// The χ² test (with Yates's correction) of every pair of letters' correct/incorrect counts.
fn pairwise(letter_names: &BTreeSet<String>, table: &[Vec<f64>]) -> Vec<PairReport> {
    let names: Vec<&String> = letter_names.iter().collect();
    let mut pairwise = Vec::new();
    for i in 0..names.len() {
        for j in i + 1..names.len() {
            let r = stats::chi_square_independence(&[table[i].clone(), table[j].clone()], true);
            pairwise.push(PairReport {
                a: names[i].clone(),
                b: names[j].clone(),
                statistic: r.map(|c| c.statistic),
                p: r.map(|c| c.p),
            });
        }
    }
    pairwise
}

/// One-way ANOVA and Tukey's HSD of the correct answers' durations, grouped by sequence.
fn durations_by_sequence(rows: &[ResponseRow], acc: &Acceptance) -> (AnovaReport, Vec<TukeyReport>) {
    let groups = correct_durations_by_sequence(rows, acc);
    let group_names: Vec<String> = groups.keys().cloned().collect();
    let samples: Vec<Vec<f64>> = groups.into_values().collect();
    let n_correct: usize = samples.iter().map(Vec::len).sum();
    let an = stats::one_way_anova(&samples);
    let anova = AnovaReport {
        f: an.map(|a| a.f),
        df_between: samples.len().saturating_sub(1),
        df_within: n_correct.saturating_sub(samples.len()),
        p: an.map(|a| a.p),
        groups: group_names.clone(),
    };
    let tukey = stats::tukey_hsd(&samples)
        .unwrap_or_default()
        .into_iter()
        .map(|t| TukeyReport {
            a: group_names[t.a].clone(),
            b: group_names[t.b].clone(),
            mean_diff_s: t.mean_diff,
            q: t.q,
            p: t.p,
        })
        .collect();
    (anova, tukey)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn synonyms_are_one_letter_and_an_answer() {
        assert_eq!(
            Acceptance::parse_synonym("o=circular").unwrap(),
            ("O".to_string(), "circular".to_string())
        );
        assert_eq!(Acceptance::parse_synonym("S=a b=c").unwrap().1, "a b=c");
        for bad in ["OS=x", "O=", "O= ", "O", "=x"] {
            assert_eq!(Acceptance::parse_synonym(bad).unwrap_err(), format!("{bad:?} is not LETTER=ANSWER"));
        }
    }

    fn paper_rows() -> Vec<ResponseRow> {
        // The paper's counts, laid out as the acceptance check does: S 4, E 6, O 9, N 13 of 20.
        let seqs = ["NOSE", "OSEN", "SENO", "ENOS"];
        let mut rows = Vec::new();
        for i in 0..20 {
            let seq = seqs[i % 4];
            for (pos, l) in seq.chars().enumerate() {
                rows.push(ResponseRow {
                    participant_id: format!("s{i:02}"),
                    sequence: seq.into(),
                    position: pos as u32,
                    letter: l.to_string(),
                    answer: "?".into(),
                    confidence: 3,
                    duration_ms: 60_000 + 1000 * i as i64,
                    condition: String::new(),
                });
            }
        }
        for (l, k) in [("S", 4), ("E", 6), ("O", 9), ("N", 13)] {
            for r in rows.iter_mut().filter(|r| r.letter == l).take(k) {
                r.answer = l.to_lowercase();
            }
        }
        rows
    }

    #[test]
    fn paper_counts_give_the_papers_tests() {
        let rep = analyze(&paper_rows(), &Acceptance::default());
        assert_eq!(rep.letters["N"].detected, 13);
        assert!((rep.chi_square.statistic.unwrap() - 9.583_333_333).abs() < 1e-6);
        assert!((rep.chi_square.p.unwrap() - 0.022_461_160_9).abs() < 1e-6);
        let ns = rep.pairwise.iter().find(|p| p.a == "N" && p.b == "S").unwrap();
        assert!((ns.p.unwrap() - 0.010_504_258_4).abs() < 1e-6);
        assert_eq!(rep.subjects, 20);
        assert_eq!(rep.subjects_by_correct.values().sum::<usize>(), 20);
    }

    #[test]
    fn acceptance_rules() {
        let mut acc = Acceptance::default();
        assert!(acc.is_correct("N", "  n "));
        assert!(!acc.is_correct("O", "circular"));
        assert!(!acc.is_correct("S", "8"));
        acc = Acceptance::paper();
        assert!(acc.is_correct("O", "Circular"));
        acc.eight_as_s = true;
        assert!(acc.is_correct("S", " 8"));
        assert!(!acc.is_correct("N", "8"));
    }

    #[test]
    fn csv_round_trip() {
        let rows = paper_rows();
        let mut buf = Vec::new();
        write_csv(&rows, &mut buf).unwrap();
        assert!(String::from_utf8_lossy(&buf).starts_with(CSV_HEADER));
        assert_eq!(read_csv(buf.as_slice(), "test").unwrap(), rows);
        // With conditions: a last `condition` column, read back; the paper's rows have none.
        let mut with: Vec<ResponseRow> = rows.clone();
        for (i, r) in with.iter_mut().enumerate() {
            r.condition = format!("{} FLSs", 1 + i % 2);
        }
        let mut buf = Vec::new();
        write_csv(&with, &mut buf).unwrap();
        assert!(String::from_utf8_lossy(&buf).starts_with(&format!("{CSV_HEADER},condition\n")));
        assert_eq!(read_csv(buf.as_slice(), "test").unwrap(), with);
        let report = analyze(&with, &Acceptance::default());
        let c = report.conditions.unwrap();
        assert_eq!(c.by_condition["1 FLSs"].n + c.by_condition["2 FLSs"].n, rows.len());
        assert!(analyze(&rows, &Acceptance::default()).conditions.is_none());
    }

    #[test]
    fn csv_cells_that_a_spreadsheet_would_run_get_a_quote_and_read_back_exactly() {
        for start in FORMULA_STARTS {
            let text = format!("{start}1+1");
            assert_eq!(neutralise_cell(&text), format!("'{text}"), "{start:?}");
        }
        assert_eq!(neutralise_cell("'quoted"), "''quoted", "a leading quote is doubled");
        for plain in ["N", "circle", " =1", "8", "", "1-2"] {
            assert_eq!(neutralise_cell(plain), plain, "{plain:?} is not a formula");
        }
        // Through the export: no cell of the CSV starts a formula, and each answer reads back.
        let mut rows = paper_rows();
        let answers =
            ["=HYPERLINK(\"http://x\",\"y\")", "+1", "-2+3", "@SUM(A1)", "\t=1", "\r=1", "'=1", "-"];
        for (r, a) in rows.iter_mut().zip(answers) {
            r.answer = a.to_string();
        }
        rows[answers.len()].condition = "-1 m".into();
        let mut buf = Vec::new();
        write_csv(&rows, &mut buf).unwrap();
        let mut rdr = csv::Reader::from_reader(buf.as_slice());
        let starts: Vec<String> = rdr
            .records()
            .flat_map(|r| r.unwrap().iter().map(str::to_string).collect::<Vec<_>>())
            .filter(|c| c.starts_with(FORMULA_STARTS))
            .collect();
        assert!(starts.is_empty(), "formula cells: {starts:?}");
        let written = String::from_utf8(buf.clone()).unwrap();
        assert!(
            written.contains(",\"'=HYPERLINK(") && written.contains(",'-2+3,") && written.contains(",''=1,")
        );
        assert_eq!(read_csv(buf.as_slice(), "test").unwrap(), rows);
    }

    #[test]
    fn csv_with_a_letter_at_the_wrong_position_is_refused() {
        let text = format!("{CSV_HEADER}\np1,NOSE,1,N,N,3,100\n");
        let err = read_csv(text.as_bytes(), "x.csv").unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
        assert!(err.is_bad_input());
    }

    #[test]
    fn boxplot_is_svg() {
        let rep_rows = paper_rows();
        let g = correct_durations_by_sequence(&rep_rows, &Acceptance::default());
        let svg = boxplot_svg(&g, "durations");
        assert!(svg.starts_with("<svg") && svg.contains("NOSE"));
    }
}
