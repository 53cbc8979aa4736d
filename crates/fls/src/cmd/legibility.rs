//! `fls legibility`: which character a viewer would read in long-exposure pictures (PNG/JPEG) or in
//! the light of `fls illuminate` flights. The reading comes from `fls-legibility` and `fls_lab::reading`;
//! this file reads the flags and prints.

use std::path::PathBuf;

use anyhow::Result;
use fls_lab::reading::{self as lab, intended_chars, read_flights, readings_table, PictureReading};

use crate::exit::bad_input;

// Arguments of `fls legibility`.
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
    /// Read each IMAGE as a row of characters (a text flown with --text); with --json
    /// `[{"image", "text", "glyphs": [{"char", "score", "box": [x0, y0, x1, y1]}, …]}, …]`.
    #[arg(long, conflicts_with_all = ["flight", "intended"])]
    pub word: bool,
}

/// Runs `fls legibility`.
pub fn run(args: LegibilityArgs) -> Result<()> {
    if args.images.is_empty() && args.flight.is_empty() {
        return Err(bad_input("give at least one IMAGE or --flight DIR (see fls legibility --help)"));
    }
    let recognizer = lab::recognizer_listing(args.top)?;
    if args.word {
        print!("{}", lab::words_printed(&recognizer, &args.images, args.json)?);
        return Ok(());
    }
    let intended = intended_chars(args.intended.as_deref(), args.images.len())?;
    let mut out = Vec::new();
    for (path, want) in args.images.iter().zip(intended) {
        let reading = recognizer.read_file(path).map_err(|e| {
            if e.is_bad_input() {
                bad_input(e.to_string())
            } else {
                anyhow::Error::new(e)
            }
        })?;
        out.push(PictureReading::new(path.display().to_string(), "image", reading, want));
    }
    for dir in &args.flight {
        out.extend(read_flights(&recognizer, dir)?);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", readings_table(&out));
    }
    Ok(())
}
