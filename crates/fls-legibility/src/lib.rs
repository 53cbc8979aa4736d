//! Legibility: which character a viewer would read in a long exposure of FLS light.
//!
//! A picture (PNG or JPEG, any size, light on dark) goes through three steps:
//! [`glyph::extract`] finds the light and scales it into a small square (or says there is none),
//! [`features::features`] describes its strokes' directions and places, and a small trained network
//! ([`model::Model`]) gives a probability for each class: A–Z, 0–9, the lower-case letters with
//! shapes of their own, and `none` (a lower-case c o s v w x z is read as its capital's class:
//! one glyph has no size to tell them apart; [`templates`]). The network shipped in
//! `model/legibility.json` was trained by `examples/train.rs` on [`synth`] pictures of
//! [`templates`] — never on `fls-render`'s pictures — and is loaded, checked and used by
//! [`Recognizer::builtin`].
//!
//! [`word`] reads a picture as a row of characters (`fls legibility --word`): it cuts the row into
//! glyphs, reads each with the one-glyph reader, and tells the case of c o s v w x z (and `g` from
//! `9`) from the glyphs' heights against the row's baseline and capital height.
//!
//! ```
//! let recognizer = fls_legibility::Recognizer::builtin().unwrap();
//! let blank = image::DynamicImage::new_luma8(64, 48);
//! let reading = recognizer.read(&blank, "blank").unwrap();
//! assert_eq!(reading.candidates[0].char, "none");
//! assert_eq!(recognizer.read_word(&blank, "blank").unwrap().text, "");
//! ```
//!
//! Prints nothing and touches no files except the pictures it is asked to read.
#![deny(missing_docs)]

pub mod error;
pub mod features;
pub mod glyph;
pub mod model;
pub mod synth;
pub mod templates;
pub mod word;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use error::LegibilityError;
pub use model::Model;
pub use word::{WordGlyph, WordReading};

/// The `char` of the candidate that says the picture holds no character.
pub const NONE: &str = "none";

/// The largest picture side `Recognizer::read_file` decodes, pixels: a long exposure is a few
/// hundred to a few thousand pixels; 4096 keeps a picture's float copies within a few hundred MB.
pub const MAX_PICTURE_SIDE_PX: u32 = 4096;

/// The trained network shipped with this crate.
const BUILTIN_MODEL: &str = include_str!("../model/legibility.json");

/// One reading of a character.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// `"A"`…`"Z"`, `"0"`…`"9"`, a lower-case letter or `"none"`.
    pub char: String,
    /// Its probability, 0…1.
    pub score: f64,
}

/// What the recogniser reads in one picture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reading {
    /// The best candidates, best first (at most [`Recognizer::top`]); their scores sum to ≤ 1.
    pub candidates: Vec<Candidate>,
    /// Every class's probability, in the model's class order (sums to 1).
    #[serde(skip)]
    pub probabilities: Vec<(String, f64)>,
}

impl Reading {
    /// The probability of `c` (a character or `none`; letters in either case), 0 when unknown.
    pub fn score_of(&self, c: &str) -> f64 {
        let c = normalise(c);
        self.probabilities.iter().find(|(k, _)| *k == c).map_or(0.0, |(_, p)| *p)
    }

    /// The 1-based rank of `c` among all classes (1 = read as `c`), `None` when not a class.
    pub fn rank_of(&self, c: &str) -> Option<usize> {
        let c = normalise(c);
        let p = self.probabilities.iter().find(|(k, _)| *k == c)?.1;
        Some(1 + self.probabilities.iter().filter(|(k, q)| *q > p || (*q == p && *k < c)).count())
    }

    /// The intended character's rank and score as printed (the score floored to 4 decimals, like
    /// the candidates'); `None` when `c` is not a class.
    pub fn intended(&self, c: &str) -> Option<(usize, f64)> {
        Some((self.rank_of(c)?, floor_score(self.score_of(c))))
    }

    /// The top candidate's character.
    pub fn top(&self) -> &str {
        self.candidates.first().map_or(NONE, |c| c.char.as_str())
    }
}

/// A picture file decoded (PNG or JPEG, the format guessed from its bytes).
fn decode_file(path: &Path) -> Result<image::DynamicImage, LegibilityError> {
    let what = path.display().to_string();
    let mut reader = image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| LegibilityError::Image { path: what.clone(), message: e.to_string() })?;
    // A picture larger than MAX_PICTURE_SIDE_PX a side (or a decompression bomb declaring one) is
    // refused from its header, before it is decoded.
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_PICTURE_SIDE_PX);
    limits.max_image_height = Some(MAX_PICTURE_SIDE_PX);
    limits.max_alloc = Some(256 * 1024 * 1024);
    reader.limits(limits);
    reader.decode().map_err(|e| LegibilityError::Image { path: what, message: e.to_string() })
}

/// Refuses a picture too small to hold a character (under 16 × 16 pixels).
fn check_size(img: &image::DynamicImage, what: &str) -> Result<(), LegibilityError> {
    if img.width() < 16 || img.height() < 16 {
        return Err(LegibilityError::TooSmall {
            what: what.into(),
            width: img.width(),
            height: img.height(),
        });
    }
    Ok(())
}

/// A score as printed: floored to 4 decimals, so printed scores never sum to more than 1.
fn floor_score(p: f64) -> f64 {
    (p * 1e4).floor() / 1e4
}

/// The class name `c` is read as: `none`, a character's class ([`templates::class_of`]: `c` is
/// read as `C`, `a` as `a`), or `c` itself when it is neither.
fn normalise(c: &str) -> String {
    if c.eq_ignore_ascii_case(NONE) {
        return NONE.into();
    }
    let mut chars = c.chars();
    match (chars.next(), chars.next()) {
        (Some(ch), None) => templates::class_of(ch).map_or_else(|| c.to_string(), |k| k.to_string()),
        _ => c.to_string(),
    }
}

/// A loaded model, ready to read pictures.
#[derive(Debug, Clone)]
pub struct Recognizer {
    model: Model,
    /// How many candidates a reading lists (default 5).
    pub top: usize,
}

impl Recognizer {
    /// The network shipped with this crate (parsed and checked once per process).
    pub fn builtin() -> Result<Recognizer, LegibilityError> {
        static MODEL: std::sync::OnceLock<Result<Model, String>> = std::sync::OnceLock::new();
        let parsed = MODEL.get_or_init(|| {
            Model::from_json(BUILTIN_MODEL, "fls-legibility/model/legibility.json").map_err(|e| e.to_string())
        });
        match parsed {
            Ok(m) => Ok(Recognizer::new(m.clone())),
            Err(problem) => Err(LegibilityError::Model {
                what: "fls-legibility/model/legibility.json".into(),
                field: "(file)".into(),
                problem: problem.clone(),
            }),
        }
    }

    /// A recogniser with the given model.
    pub fn new(model: Model) -> Recognizer {
        Recognizer { model, top: 5 }
    }

    /// The model in use.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Reads a picture file (PNG or JPEG) of at most [`MAX_PICTURE_SIDE_PX`] a side: a larger one
    /// (or a decompression bomb declaring one) is refused before it is decoded.
    pub fn read_file(&self, path: &Path) -> Result<Reading, LegibilityError> {
        let img = decode_file(path)?;
        self.read(&img, &path.display().to_string())
    }

    /// Reads an encoded picture held in memory; `what` names it in errors.
    pub fn read_bytes(&self, bytes: &[u8], what: &str) -> Result<Reading, LegibilityError> {
        let img = image::load_from_memory(bytes)
            .map_err(|e| LegibilityError::Image { path: what.into(), message: e.to_string() })?;
        self.read(&img, what)
    }

    /// Reads a decoded picture; `what` names it in errors.
    pub fn read(&self, img: &image::DynamicImage, what: &str) -> Result<Reading, LegibilityError> {
        check_size(img, what)?;
        Ok(self.read_gray(&glyph::Gray::from_image(img)))
    }

    /// Reads a grey picture.
    pub fn read_gray(&self, gray: &glyph::Gray) -> Reading {
        let probabilities: Vec<(String, f64)> = match glyph::extract(gray) {
            Ok(g) => {
                let p = self.model.probabilities(&features::features(&g));
                self.model.classes.iter().cloned().zip(p.into_iter().map(f64::from)).collect()
            }
            Err(_) => {
                self.model.classes.iter().map(|c| (c.clone(), if c == NONE { 1.0 } else { 0.0 })).collect()
            }
        };
        let mut sorted = probabilities.clone();
        sorted.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        let candidates = sorted
            .into_iter()
            .take(self.top.max(1))
            .filter(|(_, p)| *p > 0.0)
            .map(|(char, score)| Candidate { char, score: floor_score(score) })
            .collect();
        Reading { candidates, probabilities }
    }
}
