//! Reading a flight's light as a viewer would: its long exposure drawn and given to
//! fls-legibility's recogniser, and the reading in the form a run summary records; finding the
//! letter folders of a run and their flown rows.

use std::path::{Path, PathBuf};

use fls_core::flight_log::FlightRow;
use fls_core::vehicle::LedCommand;
use fls_legibility::{Candidate, Reading, Recognizer, WordGlyph, WordReading};
use fls_offboard::{LegibilityScore, ScoredChar, ScoredGlyph};
use serde::Serialize;

use crate::error::{LabError, Result};
use crate::files::read_flight;

/// The recogniser shipped with fls, listing `top` candidates.
pub fn recognizer(top: usize) -> Result<Recognizer> {
    let mut r = Recognizer::builtin()?;
    r.top = top;
    Ok(r)
}

/// The recogniser for `fls legibility --top N`: `N` between 1 and the number of classes, else bad
/// input naming the flag.
pub fn recognizer_listing(top: usize) -> Result<Recognizer> {
    let r = recognizer(top)?;
    let classes = r.model().classes.len();
    if !(1..=classes).contains(&top) {
        return Err(LabError::bad_input(format!(
            "--top {top}: must be between 1 and {classes} (the classes)"
        )));
    }
    Ok(r)
}

/// The long exposure of `light` (samples with the LED command in effect) as `fls illuminate` draws
/// it, and what the recogniser reads in it; `None` when the LED was never on.
pub fn expose_and_read(
    recognizer: &Recognizer,
    light: &[(nalgebra::Point3<f64>, LedCommand)],
) -> Result<Option<(tiny_skia::Pixmap, Reading)>> {
    if !light.iter().any(|(_, led)| led.on) {
        return Ok(None);
    }
    let pixmap =
        fls_render::exposure::long_exposure_led(light, &fls_render::LongExposureOptions::default())?.pixmap;
    let reading = recognizer.read_gray(&fls_legibility::glyph::Gray::from_pixmap(&pixmap));
    Ok(Some((pixmap, reading)))
}

/// The summary form of the reading of a text's long exposure (`pixmap`, read as one glyph in
/// `reading`): the row read as a word, scored against `text` glyph by glyph (spaces aside); a text
/// of one character is scored as a letter (one glyph has no size to tell `c` from `C`).
pub fn score_of_text(
    recognizer: &Recognizer,
    pixmap: &tiny_skia::Pixmap,
    reading: &Reading,
    text: &str,
) -> LegibilityScore {
    let word = recognizer.read_word_gray(&fls_legibility::glyph::Gray::from_pixmap(pixmap));
    let intended: Vec<char> = text.chars().filter(|c| !c.is_whitespace()).collect();
    let mut score = match intended.as_slice() {
        [one] => score_of(reading, &one.to_string()),
        _ => {
            let unread = (0.0, reading.probabilities.len() + 1);
            let (intended_score, intended_rank) = if word.glyphs.len() == intended.len() {
                word.glyphs.iter().zip(&intended).fold((1.0f64, 1usize), |(s, r), (g, c)| {
                    let found = g.candidates.iter().position(|k| k.char == c.to_string());
                    let (gs, gr) =
                        found.map_or((0.0, g.candidates.len() + 1), |i| (g.candidates[i].score, i + 1));
                    (s.min(gs), r.max(gr))
                })
            } else {
                unread
            };
            LegibilityScore {
                read: word.text.clone(),
                score: word.glyphs.iter().map(|g| g.score).reduce(f64::min).unwrap_or(0.0),
                intended_score,
                intended_rank,
                candidates: Vec::new(),
                text: None,
                glyphs: Vec::new(),
            }
        }
    };
    score.glyphs = word
        .glyphs
        .iter()
        .map(|g| ScoredGlyph { char: g.char.clone(), score: g.score, box_px: g.box_px })
        .collect();
    score.text = Some(word.text);
    score
}

/// The summary form of a reading of `letter`'s long exposure.
pub fn score_of(reading: &Reading, letter: &str) -> LegibilityScore {
    let (intended_rank, intended_score) =
        reading.intended(letter).unwrap_or((reading.probabilities.len() + 1, 0.0));
    LegibilityScore {
        read: reading.top().to_string(),
        score: reading.candidates.first().map_or(0.0, |c| c.score),
        intended_score,
        intended_rank,
        candidates: reading
            .candidates
            .iter()
            .map(|c| ScoredChar { char: c.char.clone(), score: c.score })
            .collect(),
        text: None,
        glyphs: Vec::new(),
    }
}

/// Reads the long exposure of a flight log's light (its `led` column, in the LED's default colour).
pub fn read_flight_light(recognizer: &Recognizer, rows: &[FlightRow]) -> Result<Option<Reading>> {
    let on = LedCommand { on: true, rgb: fls_render::LongExposureOptions::default().color, brightness: 1.0 };
    let light = fls_render::exposure::flight_light_led(rows, &vec![on; rows.len()], None)?;
    Ok(expose_and_read(recognizer, &light)?.map(|(_, reading)| reading))
}

/// Whether `dir` is a letter folder of `fls illuminate`: one FLS's `flight.csv`, or the
/// `fls-<i>/flight.csv` of several.
fn is_letter_folder(dir: &Path) -> bool {
    dir.join("flight.csv").is_file() || dir.join("fls-1").join("flight.csv").is_file()
}

/// The letter folders under `dir` (given as `--flight`): itself when it is one, else its
/// subfolders that are, sorted; none is bad input.
pub fn letter_folders(dir: &Path) -> Result<Vec<PathBuf>> {
    if is_letter_folder(dir) {
        return Ok(vec![dir.to_path_buf()]);
    }
    let entries =
        std::fs::read_dir(dir).map_err(|e| LabError::BadInput(format!("--flight {}: {e}", dir.display())))?;
    let mut out: Vec<PathBuf> =
        entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| is_letter_folder(p)).collect();
    out.sort();
    if out.is_empty() {
        return Err(LabError::BadInput(format!(
            "--flight {}: neither it nor a folder in it holds flight.csv (give a letter folder of `fls illuminate`)",
            dir.display()
        )));
    }
    Ok(out)
}

/// A letter folder's flown rows: its `flight.csv`, or every FLS's `fls-<i>/flight.csv` together
/// (their light is one picture).
pub fn letter_rows(dir: &Path) -> Result<Vec<FlightRow>> {
    if dir.join("flight.csv").is_file() {
        return read_flight(&dir.join("flight.csv"));
    }
    let mut rows = Vec::new();
    for i in 1.. {
        let path = dir.join(format!("fls-{i}")).join("flight.csv");
        if !path.is_file() {
            break;
        }
        rows.extend(read_flight(&path)?);
    }
    Ok(rows)
}

/// The letter a letter folder's `summary.json` says was meant, when it says.
pub fn intended_of_flight(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("letter")?.as_str().map(str::to_string)
}

/// One picture's reading as `fls legibility` prints it.
#[derive(Debug, Serialize)]
pub struct PictureReading {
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

impl PictureReading {
    /// The printed form of `reading` of `image`, with the intended character's figures when known.
    pub fn new(image: String, source: &'static str, reading: Reading, intended: Option<String>) -> Self {
        let known = intended.as_deref().and_then(|c| reading.intended(c));
        let (intended_rank, intended_score) = (known.map(|k| k.0), known.map(|k| k.1));
        PictureReading {
            image,
            source,
            candidates: reading.candidates,
            intended,
            intended_rank,
            intended_score,
        }
    }
}

/// One picture read as a row of characters, as `fls legibility --word` prints it.
#[derive(Debug, Serialize)]
pub struct PictureWord {
    /// The picture's path.
    pub image: String,
    /// The characters read left to right, a space for each wide gap.
    pub text: String,
    /// Each glyph: its character, score and box in the picture.
    pub glyphs: Vec<WordGlyph>,
}

/// Reads each picture as a row of characters; a picture that cannot be read is bad input naming it.
pub fn read_words(recognizer: &Recognizer, images: &[PathBuf]) -> Result<Vec<PictureWord>> {
    let mut out = Vec::new();
    for path in images {
        let WordReading { text, glyphs, .. } = recognizer.read_word_file(path)?;
        out.push(PictureWord { image: path.display().to_string(), text, glyphs });
    }
    Ok(out)
}

/// `fls legibility --word`'s output: each picture read as a row, as JSON (`json`) or a table.
pub fn words_printed(recognizer: &Recognizer, images: &[PathBuf], json: bool) -> Result<String> {
    let words = read_words(recognizer, images)?;
    Ok(if json { serde_json::to_string_pretty(&words)? + "\n" } else { words_table(&words) })
}

/// The word readings as a text table: each picture's text, then its glyphs as `char score`.
pub fn words_table(rows: &[PictureWord]) -> String {
    let width = rows.iter().map(|r| r.image.chars().count()).max().unwrap_or(7).max(7);
    let mut s = format!("{:<width$}  text                  glyphs (char score)\n", "picture");
    for r in rows {
        let glyphs: Vec<String> = r.glyphs.iter().map(|g| format!("{} {:.2}", g.char, g.score)).collect();
        let text = format!("{:?}", r.text);
        s += &format!("{:<width$}  {text:<20}  {}\n", r.image, glyphs.join(", "));
    }
    s
}

/// The characters `pictures` pictures are meant to show (`--intended CHARS`, one per picture, in
/// order; a lower-case letter is meant as its own character, read as its class: `c` as `C`); `None`
/// for each when not given.
pub fn intended_chars(chars: Option<&str>, pictures: usize) -> Result<Vec<Option<String>>> {
    let Some(chars) = chars else { return Ok(vec![None; pictures]) };
    let cs: Vec<char> = chars.chars().collect();
    if cs.len() != pictures {
        return Err(LabError::bad_input(format!(
            "--intended {chars:?}: {} characters for {pictures} pictures (give one per IMAGE, in order)",
            cs.len()
        )));
    }
    if let Some(c) = cs.iter().find(|c| !c.is_ascii_alphanumeric()) {
        return Err(LabError::bad_input(format!("--intended {chars:?}: {c:?} is not one of A–Z, a–z, 0–9")));
    }
    Ok(cs.iter().map(|c| Some(c.to_string())).collect())
}

/// The reading of every letter folder under `dir` (`fls legibility --flight DIR`), the intended
/// letter from each folder's summary; a folder whose LED was never on is bad input.
pub fn read_flights(recognizer: &Recognizer, dir: &Path) -> Result<Vec<PictureReading>> {
    let mut out = Vec::new();
    for folder in letter_folders(dir)? {
        let rows = letter_rows(&folder)?;
        let Some(reading) = read_flight_light(recognizer, &rows)? else {
            return Err(LabError::bad_input(format!(
                "--flight {}: the LED was never on in flight.csv: no light to read",
                folder.display()
            )));
        };
        out.push(PictureReading::new(
            folder.display().to_string(),
            "flight",
            reading,
            intended_of_flight(&folder),
        ));
    }
    Ok(out)
}

/// The readings as a text table.
pub fn readings_table(rows: &[PictureReading]) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dark_flight_has_nothing_to_read() {
        let r = recognizer(3).unwrap();
        let off = LedCommand { on: false, rgb: [255, 255, 255], brightness: 1.0 };
        let light = vec![(nalgebra::Point3::new(0.0, 0.0, 1.0), off); 10];
        assert!(expose_and_read(&r, &light).unwrap().is_none());
    }

    #[test]
    fn a_lit_vertical_bar_reads_as_some_character_with_its_rank() {
        let r = recognizer(5).unwrap();
        let on = LedCommand { on: true, rgb: [255, 255, 255], brightness: 1.0 };
        let light: Vec<_> = (0..200)
            .map(|i| (nalgebra::Point3::new(0.0, 0.0, 1.0 + 0.6 * f64::from(i) / 199.0), on))
            .collect();
        let (_, reading) = expose_and_read(&r, &light).unwrap().expect("the LED was on");
        let score = score_of(&reading, "I");
        assert!(score.intended_rank >= 1 && score.candidates.len() <= 5);
        assert!((0.0..=1.0).contains(&score.intended_score));
    }

    /// A text planned and drawn as `fls illuminate --text` draws its long exposure, and its reading.
    fn text_exposure(r: &Recognizer, text: &str) -> (tiny_skia::Pixmap, Reading) {
        use fls_mopl::text::{layout, Font, TextLayout};
        let l = TextLayout { height_m: 0.6, capital_width_m: 0.4, spacing_m: 0.0 };
        let shape = layout(text, Font::futural(), &l).unwrap().shape;
        let plan = fls_mopl::plan_shape(&shape, &fls_mopl::PlannerSettings::default()).unwrap();
        let on = LedCommand { on: true, rgb: [255, 165, 0], brightness: 1.0 };
        let off = LedCommand { on: false, ..on };
        let light: Vec<_> = fls_render::exposure::trajectory_light(&plan.trajectory)
            .into_iter()
            .map(|(p, lit)| (p, if lit { on } else { off }))
            .collect();
        expose_and_read(r, &light).unwrap().expect("lit")
    }

    #[test]
    fn a_text_is_scored_glyph_by_glyph_and_one_character_as_a_letter() {
        let r = recognizer(5).unwrap();
        let (pixmap, reading) = text_exposure(&r, "Go 9");
        let s = score_of_text(&r, &pixmap, &reading, "Go 9");
        assert_eq!((s.text.as_deref(), s.read.as_str(), s.intended_rank), (Some("Go 9"), "Go 9", 1), "{s:?}");
        assert!(s.intended_score > 0.5 && s.score >= s.intended_score && s.candidates.is_empty(), "{s:?}");
        assert_eq!(s.glyphs.iter().map(|g| g.char.as_str()).collect::<Vec<_>>(), ["G", "o", "9"]);
        // As many glyphs as intended, one of them read otherwise: its rank counts.
        let wrong = score_of_text(&r, &pixmap, &reading, "Go 8");
        assert!(wrong.intended_rank > 1 && wrong.intended_score < 0.5, "{wrong:?}");
        // Another number of glyphs is not the text at all.
        let short = score_of_text(&r, &pixmap, &reading, "Go");
        assert_eq!((short.intended_rank, short.intended_score), (reading.probabilities.len() + 1, 0.0));
        // One character is scored as a letter: a picture of one glyph has no size, so c is read
        // when its class C is.
        let (pixmap, reading) = text_exposure(&r, "c");
        let one = score_of_text(&r, &pixmap, &reading, "c");
        assert_eq!((one.read.as_str(), one.intended_rank), ("C", 1), "{one:?}");
        assert_eq!(one.text.map(|t| t.to_ascii_lowercase()), Some("c".to_string()));
    }

    #[test]
    fn intended_characters_are_one_per_picture() {
        assert_eq!(intended_chars(None, 2).unwrap(), [None, None]);
        assert_eq!(intended_chars(Some("nO"), 2).unwrap(), [Some("n".to_string()), Some("O".to_string())]);
        for (chars, n, says) in [("NOS", 2, "3 characters for 2 pictures"), ("N?", 2, "'?' is not one of")] {
            let e = intended_chars(Some(chars), n).unwrap_err();
            assert!(e.is_bad_input() && e.to_string().contains(says), "{e}");
        }
    }

    #[test]
    fn the_table_lists_each_reading_with_its_intended_rank() {
        let c = |ch: &str, score| Candidate { char: ch.into(), score };
        let row = PictureReading {
            image: "n.png".into(),
            source: "image",
            candidates: vec![c("N", 0.7), c("H", 0.2)],
            intended: Some("N".into()),
            intended_rank: Some(1),
            intended_score: Some(0.7),
        };
        let t = readings_table(&[row]);
        assert!(t.lines().nth(1).unwrap().starts_with("n.png    N      0.70   H 0.20"), "{t}");
        assert!(t.contains("N (1, 0.70)"), "{t}");
    }
}
