//! `fls study`: run the human-subject study's web app and analyse its responses (DESIGN §4).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use fls_study::analysis::{self, Acceptance};
use fls_study::store::{read_responses, ResponseSource};
use fls_study::{Store, StudyError};

use crate::exit::bad_input;

// Arguments of `fls study`.
#[derive(Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    command: StudyCommand,
}

#[derive(Subcommand)]
enum StudyCommand {
    /// Serve the participant pages, their JSON API and the admin pages (SQLite in WAL mode).
    ///
    /// With no study configured in the database it runs the paper's: letters N, O, S, E animated
    /// from the planner's trajectories, sequences NOSE, OSEN, SENO, ENOS assigned round-robin.
    Serve(ServeArgs),
    /// Analyse responses: the paper's tables, chi-square tests, ANOVA and Tukey's HSD.
    Analyze(AnalyzeArgs),
    /// Print the sequences of a design for a set of letters.
    Design(DesignArgs),
}

#[derive(Args)]
struct ServeArgs {
    /// The SQLite database (created when missing).
    #[arg(long, value_name = "FILE")]
    db: PathBuf,
    /// Address to listen on, HOST:PORT (or tcp:HOST:PORT, as `fls sim serve` writes it).
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "HOST:PORT")]
    listen: String,
    /// Token for the admin pages and API (`Authorization: Bearer TOKEN`). When omitted, a random
    /// one is generated and printed.
    #[arg(long, value_name = "TOKEN")]
    admin_token: Option<String>,
    /// Animate the letters from these flights: DIR/<LETTER>/flight.csv (the layout of
    /// `fls illuminate -o DIR`). Creates a new study with those stimuli when they are new; when DIR
    /// holds letters the current study does not show, the new study shows the flown letters (a
    /// Williams design over them).
    #[arg(long, value_name = "DIR", conflicts_with = "condition")]
    flights: Option<PathBuf>,
    /// Show each letter in conditions, e.g. drawn by 1, 2, 3 or 4 FLSs: NAME=DIR for each (repeat
    /// it), DIR a run folder of `fls illuminate` (DIR/<LETTER>/flight.csv, or with --fls K
    /// DIR/<LETTER>/fls-<i>/flight.csv). Every participant still sees each letter once; the
    /// conditions rotate over the letters so each letter is shown in each condition equally often.
    /// Creates a new study with those conditions when they are new, e.g.
    /// --condition "1 FLS=runs/k1" --condition "2 FLSs=runs/k2".
    #[arg(long, value_name = "NAME=DIR")]
    condition: Vec<String>,
}

#[derive(Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["db", "csv"])))]
struct AnalyzeArgs {
    /// Read responses from the study database.
    #[arg(long, value_name = "FILE")]
    db: Option<PathBuf>,
    /// Read responses from a CSV with the header
    /// participant_id,sequence,position,letter,answer,confidence,duration_ms.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// With --db: the study to analyse (its id, or `all`); default the current (newest) study.
    #[arg(long, value_name = "ID|all")]
    study: Option<String>,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
    /// Also accept ANSWER for LETTER (repeatable), e.g. --synonym O=circular.
    #[arg(long, value_name = "LETTER=ANSWER")]
    synonym: Vec<String>,
    /// Count the answer "8" as S (the paper reports S both ways).
    #[arg(long)]
    eight_as_s: bool,
    /// Write the box plot of correct answers' durations per sequence (SVG) here.
    #[arg(long, value_name = "PATH")]
    svg: Option<PathBuf>,
}

#[derive(Args)]
struct DesignArgs {
    /// The letters, e.g. NOSE.
    letters: String,
    /// `cyclic` (the paper's Latin square) or `williams` (balanced for first-order carry-over).
    #[arg(long, default_value = "cyclic")]
    kind: String,
}

/// Runs `fls study …`.
pub fn run(args: StudyArgs) -> Result<()> {
    match args.command {
        StudyCommand::Serve(a) => serve(a),
        StudyCommand::Analyze(a) => analyze(a),
        StudyCommand::Design(a) => design(a),
    }
}

/// Library errors about the input exit with 2, the rest with 1.
fn lift(e: StudyError) -> anyhow::Error {
    if e.is_bad_input() {
        bad_input(e.to_string())
    } else {
        anyhow::Error::new(e)
    }
}

fn serve(a: ServeArgs) -> Result<()> {
    let listen = fls_study::server::parse_listen(&a.listen).map_err(lift)?;
    let (token, made_here) = fls_study::server::admin_token(a.admin_token).map_err(lift)?;
    if made_here {
        eprintln!("admin token (none was given): {token}");
    }
    if let Some(dir) = &a.flights {
        eprintln!("{}", Store::open(&a.db).and_then(|mut s| s.adopt_flight_folder(dir)).map_err(lift)?);
    }
    if !a.condition.is_empty() {
        eprintln!(
            "{}",
            Store::open(&a.db).and_then(|mut s| s.adopt_condition_specs(&a.condition)).map_err(lift)?
        );
    }
    let db = a.db.clone();
    fls_study::server::serve(&a.db, listen, &token, |addr| {
        eprintln!(
            "fls study: serving http://{addr}/ (admin: http://{addr}/admin), database {}",
            db.display()
        );
    })
    .map_err(lift)
    .with_context(|| format!("serving the study from {}", a.db.display()))
}

fn analyze(a: AnalyzeArgs) -> Result<()> {
    if a.study.is_some() && a.csv.is_some() {
        return Err(bad_input("--study applies to --db only"));
    }
    let extra: Vec<(String, String)> = a
        .synonym
        .iter()
        .map(|s| Acceptance::parse_synonym(s).map_err(|e| bad_input(format!("--synonym: {e}"))))
        .collect::<Result<_>>()?;
    let source = match (&a.csv, &a.db) {
        (Some(path), _) => ResponseSource::Csv(path),
        (None, Some(path)) => ResponseSource::Db { path, study: a.study.as_deref() },
        (None, None) => return Err(bad_input("give --db FILE or --csv FILE")),
    };
    let (rows, mut acc) = read_responses(source).map_err(lift)?;
    for (letter, answer) in extra {
        acc.synonyms.entry(letter).or_default().push(answer);
    }
    if a.eight_as_s {
        acc.eight_as_s = true;
    }
    let report = analysis::analyze(&rows, &acc);
    if let Some(path) = &a.svg {
        let svg = analysis::boxplot_svg(
            &analysis::correct_durations_by_sequence(&rows, &acc),
            "Duration of correct answers by sequence",
        );
        std::fs::write(path, svg).with_context(|| format!("writing {}", path.display()))?;
    }
    let mut out = std::io::stdout().lock();
    if a.json {
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        write!(out, "{}", fls_study::report_text::tables(&report))?;
    }
    Ok(())
}

fn design(a: DesignArgs) -> Result<()> {
    let letters: Vec<char> = a.letters.chars().collect();
    let rows = match a.kind.as_str() {
        "cyclic" => fls_study::design::cyclic_latin_square(&letters),
        "williams" => fls_study::design::williams_design(&letters),
        other => return Err(bad_input(format!("--kind: {other:?} is not cyclic or williams"))),
    }
    .map_err(lift)?;
    let mut out = std::io::stdout().lock();
    for r in rows {
        writeln!(out, "{r}")?;
    }
    Ok(())
}
