//! `fls legibility`: which character a viewer would read in long-exposure pictures (PNG/JPEG) or in
//! the light of `fls illuminate` flights. The reading comes from `fls-legibility`; this file finds
//! the pictures, renders flights' long exposures and prints.

use std::path::PathBuf;

use anyhow::Result;
use fls_lab::reading::{intended_of_flight, letter_folders, letter_rows, read_flight_light, recognizer};
use fls_legibility::{Candidate, Reading};
use serde::Serialize;

use crate::exit::bad_input;

/// Arguments of `fls legibility`.
#[derive(clap::Args, Debug)]
pub struct LegibilityArgs {
    /// Pictures to read: PNG or JPEG, any size, light on a dark background.
    #[arg(value_name = "IMAGE")]
    pub images: Vec<PathBuf>,
    /// A letter folder of `fls illuminate` (with flight.csv and summary.json; with --fls K, the
    /// light of all its FLSs together), or a run folder holding such folders: its flown light is
    /// drawn as a long exposure and read; the intended letter comes from summary.json. Repeatable.
    #[arg(long, value_name = "DIR")]
    pub flight: Vec<PathBuf>,
    /// The characters the IMAGE pictures are meant to show, one per picture in order (e.g.
    /// `--intended NOSE` for four pictures): each reading then gives that character's rank and score.
    #[arg(long, value_name = "CHARS")]
    pub intended: Option<String>,
    /// How many candidates to list per picture.
    #[arg(long, default_value_t = 5, value_name = "N")]
    pub top: usize,
    /// Print one JSON array `[{"image", "candidates": [{"char", "score"}, …]}, …]` instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// One picture's reading as printed.
#[derive(Serialize)]
pub struct ReadingJson {
    /// The picture's path (for a flight: its folder).
    pub image: String,
    /// `image` or `flight`.
    pub source: &'static str,
    /// Best first; scores sum to ≤ 1; `none` first when no character is seen.
    pub candidates: Vec<Candidate>,
    /// The intended character, when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intended: Option<String>,
    /// Its rank among A–Z, 0–9 and none (1 = read as intended).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intended_rank: Option<usize>,
    /// Its score.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intended_score: Option<f64>,
}

impl ReadingJson {
    /// The printed form of `reading` of `image`, with the intended character's figures when known.
    pub fn new(image: String, source: &'static str, reading: Reading, intended: Option<String>) -> Self {
        let known = intended.as_deref().and_then(|c| reading.intended(c));
        let (intended_rank, intended_score) = (known.map(|k| k.0), known.map(|k| k.1));
        ReadingJson { image, source, candidates: reading.candidates, intended, intended_rank, intended_score }
    }
}

/// Runs `fls legibility`.
pub fn run(args: LegibilityArgs) -> Result<()> {
    if args.images.is_empty() && args.flight.is_empty() {
        return Err(bad_input("give at least one IMAGE or --flight DIR (see fls legibility --help)"));
    }
    if !(1..=37).contains(&args.top) {
        return Err(bad_input(format!("--top {}: must be between 1 and 37 (the classes)", args.top)));
    }
    let intended: Vec<Option<String>> = match &args.intended {
        None => vec![None; args.images.len()],
        Some(chars) => {
            let cs: Vec<char> = chars.chars().collect();
            if cs.len() != args.images.len() {
                return Err(bad_input(format!(
                    "--intended {chars:?}: {} characters for {} pictures (give one per IMAGE, in order)",
                    cs.len(),
                    args.images.len()
                )));
            }
            if let Some(c) = cs.iter().find(|c| !c.is_ascii_alphanumeric()) {
                return Err(bad_input(format!("--intended {chars:?}: {c:?} is not one of A–Z, 0–9")));
            }
            cs.iter().map(|c| Some(c.to_ascii_uppercase().to_string())).collect()
        }
    };
    let recognizer = recognizer(args.top)?;
    let mut out = Vec::new();
    for (path, want) in args.images.iter().zip(intended) {
        let reading = recognizer.read_file(path).map_err(|e| {
            if e.is_bad_input() {
                bad_input(e.to_string())
            } else {
                anyhow::Error::new(e)
            }
        })?;
        out.push(ReadingJson::new(path.display().to_string(), "image", reading, want));
    }
    for dir in &args.flight {
        for folder in letter_folders(dir)? {
            let rows = letter_rows(&folder)?;
            let Some(reading) = read_flight_light(&recognizer, &rows)? else {
                return Err(bad_input(format!(
                    "--flight {}: the LED was never on in flight.csv: no light to read",
                    folder.display()
                )));
            };
            out.push(ReadingJson::new(
                folder.display().to_string(),
                "flight",
                reading,
                intended_of_flight(&folder),
            ));
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", table(&out));
    }
    Ok(())
}

/// The readings as a text table.
pub fn table(rows: &[ReadingJson]) -> String {
    let width = rows.iter().map(|r| r.image.chars().count()).max().unwrap_or(7).max(7);
    let mut s =
        format!("{:<width$}  read   score  then                      intended (rank, score)\n", "picture");
    for r in rows {
        let (top, score) = r.candidates.first().map_or(("none", 0.0), |c| (c.char.as_str(), c.score));
        let then: Vec<String> =
            r.candidates.iter().skip(1).take(3).map(|c| format!("{} {:.2}", c.char, c.score)).collect();
        let want = match (&r.intended, r.intended_rank, r.intended_score) {
            (Some(c), Some(k), Some(p)) => format!("{c} ({k}, {p:.2})"),
            _ => "–".into(),
        };
        s += &format!("{:<width$}  {top:<5}  {score:.2}   {:<24}  {want}\n", r.image, then.join(", "));
    }
    s
}
