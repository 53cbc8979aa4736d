//! The machine's reading of each letter's stimulus, shown on the admin pages next to people's
//! detection rate: each stimulus's light drawn as one long exposure (`fls-render`, as
//! `fls illuminate` draws it) and read by `fls-legibility`.

use std::collections::BTreeMap;

use fls_legibility::{glyph::Gray, Recognizer};
use nalgebra::Point3;
use serde::Serialize;

use crate::stimulus::{compile, PageStimulus};
use crate::StudyConfig;

/// What the recogniser reads in one letter's stimulus.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MachineReading {
    /// The character read (top candidate; `none` when none is seen).
    pub read: String,
    /// The score of the letter the stimulus is meant to show, 0…1.
    pub score: f64,
    /// Its rank among the recogniser's classes (A–Z, 0–9, the lower-case shapes and `none`; 1 = read
    /// as meant).
    pub rank: usize,
}

/// The reading of each of the study's letters (with conditions: of each letter in each condition,
/// keyed `LETTER (CONDITION)`); `None` for a stimulus that is a video (no light path to draw) or
/// shows no light.
pub fn read_stimuli(
    config: &StudyConfig,
    recognizer: &Recognizer,
) -> BTreeMap<String, Option<MachineReading>> {
    if config.conditions.is_empty() {
        return config
            .letters
            .iter()
            .map(|l| (l.clone(), read_letter(config, l, None, recognizer)))
            .collect();
    }
    let mut out = BTreeMap::new();
    for l in &config.letters {
        for c in &config.conditions {
            out.insert(format!("{l} ({c})"), read_letter(config, l, Some(c), recognizer));
        }
    }
    out
}

fn read_letter(
    config: &StudyConfig,
    letter: &str,
    condition: Option<&str>,
    recognizer: &Recognizer,
) -> Option<MachineReading> {
    let paths = match compile(&config.stimulus_for(letter, condition)?).ok()? {
        PageStimulus::Path(path) => vec![path],
        PageStimulus::Paths { paths } => paths,
        PageStimulus::Video { .. } => return None,
    };
    // Every FLS's light in one picture, each run its own polyline (no stroke between two FLSs).
    let mut light: Vec<(Point3<f64>, bool)> = Vec::new();
    for path in &paths {
        if let Some((&x, &z)) = path.x_m.first().zip(path.z_m.first()) {
            light.push((Point3::new(x, 0.0, z), false));
        }
        light.extend(
            path.x_m
                .iter()
                .zip(&path.z_m)
                .zip(&path.lit)
                .map(|((&x, &z), &lit)| (Point3::new(x, 0.0, z), lit)),
        );
    }
    let exposure =
        fls_render::exposure::long_exposure(&light, &fls_render::LongExposureOptions::default()).ok()?;
    let reading = recognizer.read_gray(&Gray::from_pixmap(&exposure.pixmap));
    let (rank, score) = reading.intended(letter)?;
    Some(MachineReading { read: reading.top().to_string(), score, rank })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_built_in_stimuli_read_as_their_letters() {
        let r = Recognizer::builtin().unwrap();
        let readings = read_stimuli(&StudyConfig::paper(), &r);
        assert_eq!(readings.len(), StudyConfig::paper().letters.len());
        for (letter, reading) in &readings {
            let m = reading.as_ref().unwrap_or_else(|| panic!("{letter}: no reading"));
            assert_eq!(&m.read, letter, "{letter}: {m:?}");
            assert_eq!(m.rank, 1);
            assert!(m.score > 0.5 && m.score <= 1.0, "{letter}: {m:?}");
        }
    }
}
