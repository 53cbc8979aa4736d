//! The machine's reading of each letter's stimulus, shown on the admin pages next to people's
//! detection rate: each stimulus's light drawn as one long exposure (`fls-render`, as
//! `fls illuminate` draws it) and read by `fls-legibility`.

use std::collections::{BTreeMap, HashMap};
use std::sync::{Mutex, PoisonError};

use fls_legibility::{glyph::Gray, LegibilityError, Recognizer};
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
    stimuli_of(config)
        .into_iter()
        .map(|(label, letter, condition)| (label, read_letter(config, letter, condition, recognizer)))
        .collect()
}

/// The study's stimuli: (label, letter, condition), the label as [`read_stimuli`] keys it.
fn stimuli_of(config: &StudyConfig) -> Vec<(String, &str, Option<&str>)> {
    if config.conditions.is_empty() {
        return config.letters.iter().map(|l| (l.clone(), l.as_str(), None)).collect();
    }
    let mut out = Vec::new();
    for l in &config.letters {
        for c in &config.conditions {
            out.push((format!("{l} ({c})"), l.as_str(), Some(c.as_str())));
        }
    }
    out
}

/// (study, letter, condition) → the machine's reading of that stimulus.
type Readings = HashMap<(i64, String, Option<String>), Option<MachineReading>>;

/// [`read_stimuli`] kept for a server's lifetime: the recogniser is built once, on the first
/// stimulus to read, and each stimulus (study, letter, condition) is drawn and read once. A study
/// never changes once created ([`crate::Store::create_study`] adds a new one), so a reading never
/// goes stale. The admin analysis pages refresh every few seconds; without this each refresh drew
/// and read every stimulus again, taking CPU from the participants' answers.
#[derive(Default)]
pub struct ReadingCache {
    inner: Mutex<CacheInner>,
}

#[derive(Default)]
struct CacheInner {
    recognizer: Option<Recognizer>,
    readings: Readings,
    work: CacheWork,
}

/// What a [`ReadingCache`] has done so far (the test of the cache, and a figure to report).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheWork {
    /// Recognisers built.
    pub recognizers_built: usize,
    /// Stimuli drawn and read.
    pub stimuli_read: usize,
}

impl ReadingCache {
    /// The readings of study `study_id`'s stimuli (its configuration `config`), as
    /// [`read_stimuli`] gives them, reading only the stimuli not read before. Blocking (it may
    /// draw and read); concurrent callers wait for each other, so nothing is read twice.
    ///
    /// # Errors
    /// The recogniser's, when the shipped network cannot be loaded.
    pub fn readings(
        &self,
        study_id: i64,
        config: &StudyConfig,
    ) -> Result<BTreeMap<String, Option<MachineReading>>, LegibilityError> {
        // A panic while reading leaves the map as it was before the insert: still usable.
        let mut guard = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        let CacheInner { recognizer, readings, work } = &mut *guard;
        let mut out = BTreeMap::new();
        for (label, letter, condition) in stimuli_of(config) {
            let key = (study_id, letter.to_string(), condition.map(String::from));
            let reading = match readings.get(&key) {
                Some(r) => r.clone(),
                None => {
                    let rec = match recognizer {
                        Some(r) => &*r,
                        None => {
                            work.recognizers_built += 1;
                            recognizer.insert(Recognizer::builtin()?)
                        }
                    };
                    work.stimuli_read += 1;
                    let r = read_letter(config, letter, condition, rec);
                    readings.insert(key, r.clone());
                    r
                }
            };
            out.insert(label, reading);
        }
        Ok(out)
    }

    /// What the cache has done so far.
    pub fn work(&self) -> CacheWork {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner).work
    }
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

    #[test]
    fn the_cache_reads_each_stimulus_once_per_study_and_builds_one_recognizer() {
        let cache = ReadingCache::default();
        let paper = StudyConfig::paper();
        assert_eq!(cache.work(), CacheWork::default());
        let first = cache.readings(1, &paper).unwrap();
        let n = paper.letters.len();
        assert_eq!(cache.work(), CacheWork { recognizers_built: 1, stimuli_read: n });
        for _ in 0..3 {
            assert_eq!(cache.readings(1, &paper).unwrap(), first, "the same readings from the cache");
        }
        assert_eq!(cache.work(), CacheWork { recognizers_built: 1, stimuli_read: n }, "nothing read again");
        assert_eq!(first, read_stimuli(&paper, &Recognizer::builtin().unwrap()));
        // Another study is read (its stimuli may differ), with the same recogniser; a study with
        // conditions is read per letter and condition.
        let mut two = paper.clone();
        two.conditions = vec!["a".into(), "b".into()];
        let with = cache.readings(2, &two).unwrap();
        assert_eq!(with.len(), 2 * n);
        assert!(with.contains_key("N (a)") && with.contains_key("E (b)"), "{:?}", with.keys());
        assert_eq!(cache.work(), CacheWork { recognizers_built: 1, stimuli_read: 3 * n });
        cache.readings(2, &two).unwrap();
        cache.readings(1, &paper).unwrap();
        assert_eq!(cache.work().stimuli_read, 3 * n);
    }
}
