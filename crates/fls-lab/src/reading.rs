//! Reading a flight's light as a viewer would: its long exposure drawn and given to
//! fls-legibility's recogniser, and the reading in the form a run summary records.

use fls_core::vehicle::LedCommand;
use fls_legibility::{Reading, Recognizer};
use fls_offboard::{LegibilityScore, ScoredChar};

use crate::error::Result;

/// The recogniser shipped with fls, listing `top` candidates.
pub fn recognizer(top: usize) -> Result<Recognizer> {
    let mut r = Recognizer::builtin()?;
    r.top = top;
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
    }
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
}
