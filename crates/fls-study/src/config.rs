//! A study's configuration: letters, sequences, assignment, acceptance rules, texts and stimuli.
//!
//! [`StudyConfig::paper`] is the study of the paper's §4.2, which the server runs when none is
//! configured: letters N, O, S, E, the cyclic Latin square NOSE, OSEN, SENO, ENOS assigned
//! round-robin, animated from the planner's golden trajectories at the paper's settings (N and E at
//! 0.75 m/s with 0.1 m/s² acceleration, S and O at a constant 0.25 m/s; 0.4 × 0.6 m; 30 fps).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::analysis::Acceptance;
use crate::design::{self, Assignment};
pub use crate::stimulus::Stimulus;
use crate::StudyError;

/// The four golden trajectories of the paper's letters (see `assets/README.md` for provenance).
pub const PAPER_TRAJECTORIES: [(&str, &str); 4] = [
    ("N", include_str!("../assets/stimuli/N_0.4x0.6m_fps30_speed0.75_accel0.1.json")),
    ("O", include_str!("../assets/stimuli/O_0.4x0.6m_fps30_speed0.25.json")),
    ("S", include_str!("../assets/stimuli/S_0.4x0.6m_fps30_speed0.25.json")),
    ("E", include_str!("../assets/stimuli/E_0.4x0.6m_fps30_speed0.75_accel0.1.json")),
];

/// The consent statement shown when none is configured.
pub const DEFAULT_CONSENT: &str = "You are invited to take part in a research study on how people perceive \
letters drawn in the air by a small drone carrying a light. You will watch a short looping animation of a \
moving light for each of a few items and describe what you saw. There are no right or wrong answers. The \
session takes about 10 minutes. We record only your typed answers, your confidence ratings and how long \
each item took; we do not record your name or any other identifying information. Taking part is voluntary \
and you may stop at any time by closing this page.";

/// The question the paper asked (§4.2); deliberately generic so as not to bias the answer.
pub const PAPER_QUESTION: &str = "What did you see? If unsure, provide your best guess.";

/// The longest answer accepted, in characters.
pub const MAX_ANSWER_CHARS: usize = 200;

/// The most conditions a study may have.
pub const MAX_CONDITIONS: usize = 8;

/// The configuration of one study. Every field has a default (the paper's study).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StudyConfig {
    /// A name shown to the admin.
    pub name: String,
    /// The consent statement shown before the first letter.
    pub consent_text: String,
    /// The question shown beside each animation.
    pub question: String,
    /// The letters, one character each.
    pub letters: Vec<String>,
    /// The sequences; each a permutation of the letters.
    pub sequences: Vec<String>,
    /// How participants are assigned a sequence.
    pub assignment: Assignment,
    /// Which answers count as correct in the analysis.
    pub acceptance: Acceptance,
    /// Letter → what is shown. Letters without an entry use the built-in trajectory when there is one.
    pub stimuli: BTreeMap<String, Stimulus>,
    /// A second factor besides the letter, e.g. how many FLSs draw it (`1 FLS` … `4 FLSs`): its
    /// levels' names. Empty (the default) for none, as in the paper. With conditions, each
    /// participant still sees each letter once, in the condition the design gives it
    /// ([`crate::design::condition_index`]: the conditions rotate over the letters, so every letter is
    /// shown in every condition equally often), and every letter needs a stimulus in every
    /// condition in `condition_stimuli`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub conditions: Vec<String>,
    /// Letter → condition → what is shown (with `conditions` only).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub condition_stimuli: BTreeMap<String, BTreeMap<String, Stimulus>>,
    /// How long the light's trail persists on screen, s; `None` keeps the whole pass (long exposure).
    pub trail_s: Option<f64>,
    /// The longest plausible duration of one answer, ms (default 3 h); longer ones are refused.
    pub max_duration_ms: i64,
}

impl Default for StudyConfig {
    fn default() -> Self {
        Self::paper()
    }
}

impl StudyConfig {
    /// The paper's study (§4.2).
    pub fn paper() -> Self {
        Self {
            name: "Letters drawn by one FLS (paper §4.2)".into(),
            consent_text: DEFAULT_CONSENT.into(),
            question: PAPER_QUESTION.into(),
            letters: design::PAPER_LETTERS.iter().map(|c| c.to_string()).collect(),
            sequences: design::PAPER_SEQUENCES.iter().map(|s| s.to_string()).collect(),
            assignment: Assignment::RoundRobin,
            acceptance: Acceptance::default(),
            stimuli: BTreeMap::new(),
            conditions: Vec::new(),
            condition_stimuli: BTreeMap::new(),
            trail_s: Some(1.0),
            max_duration_ms: 3 * 3600 * 1000,
        }
    }

    /// Checks the configuration; the error names the field and the bad value.
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad = |m: String| Err(StudyError::InvalidConfig { message: m });
        let mut chars = Vec::new();
        for l in &self.letters {
            let mut it = l.chars();
            match (it.next(), it.next()) {
                (Some(c), None) => chars.push(c),
                _ => return bad(format!("letters: {l:?} is not one character")),
            }
        }
        design::validate_letters(&chars)?;
        if self.sequences.is_empty() {
            return bad("sequences: none given".into());
        }
        let mut sorted = chars.clone();
        sorted.sort_unstable();
        for s in &self.sequences {
            let mut c: Vec<char> = s.chars().collect();
            c.sort_unstable();
            if c != sorted {
                return bad(format!(
                    "sequences: {s:?} is not a permutation of the letters {}",
                    self.letters.concat()
                ));
            }
        }
        for (letter, stim) in &self.stimuli {
            if !self.letters.contains(letter) {
                return bad(format!("stimuli: {letter:?} is not one of the letters"));
            }
            crate::stimulus::compile(stim)
                .map_err(|m| StudyError::InvalidConfig { message: format!("stimuli.{letter}: {m}") })?;
        }
        self.validate_conditions()?;
        for l in &self.letters {
            if self.conditions.is_empty() && !self.stimuli.contains_key(l) && builtin_trajectory(l).is_none()
            {
                return bad(format!("stimuli: no stimulus for letter {l:?} and no built-in one"));
            }
        }
        if self.consent_text.trim().is_empty() {
            return bad("consent_text: empty".into());
        }
        if let Some(t) = self.trail_s {
            if !(t > 0.0 && t.is_finite()) {
                return bad(format!("trail_s: {t} is not a positive number of seconds"));
            }
        }
        if self.max_duration_ms <= 0 {
            return bad(format!("max_duration_ms: {} is not positive", self.max_duration_ms));
        }
        Ok(())
    }

    fn validate_conditions(&self) -> Result<(), StudyError> {
        let bad = |m: String| Err(StudyError::InvalidConfig { message: m });
        if self.conditions.len() > MAX_CONDITIONS {
            return bad(format!("conditions: {} given, at most {MAX_CONDITIONS}", self.conditions.len()));
        }
        for (i, c) in self.conditions.iter().enumerate() {
            if c.trim().is_empty() || c.chars().count() > 40 {
                return bad(format!("conditions: {c:?} must be a name of 1 to 40 characters"));
            }
            if self.conditions[..i].contains(c) {
                return bad(format!("conditions: {c:?} appears twice"));
            }
        }
        if self.conditions.is_empty() && !self.condition_stimuli.is_empty() {
            return bad("condition_stimuli: given without conditions".into());
        }
        for (letter, by_condition) in &self.condition_stimuli {
            if !self.letters.contains(letter) {
                return bad(format!("condition_stimuli: {letter:?} is not one of the letters"));
            }
            for (c, stim) in by_condition {
                if !self.conditions.contains(c) {
                    return bad(format!("condition_stimuli.{letter}: {c:?} is not one of the conditions"));
                }
                crate::stimulus::compile(stim).map_err(|m| StudyError::InvalidConfig {
                    message: format!("condition_stimuli.{letter}.{c}: {m}"),
                })?;
            }
        }
        for l in self.letters.iter().filter(|_| !self.conditions.is_empty()) {
            for c in &self.conditions {
                if self.condition_stimuli.get(l).and_then(|m| m.get(c)).is_none() {
                    return bad(format!(
                        "condition_stimuli: no stimulus for letter {l:?} in condition {c:?}"
                    ));
                }
            }
        }
        Ok(())
    }

    /// The stimulus for `letter` (in `condition`, for a study with conditions): the configured
    /// one, else the built-in trajectory.
    pub fn stimulus_for(&self, letter: &str, condition: Option<&str>) -> Option<Stimulus> {
        if let Some(c) = condition {
            return self.condition_stimuli.get(letter).and_then(|m| m.get(c)).cloned();
        }
        self.stimuli
            .get(letter)
            .cloned()
            .or_else(|| builtin_trajectory(letter).map(|j| Stimulus::Trajectory { json: j.to_string() }))
    }

    /// The condition of each position of `sequence` for the participant who arrived `arrival`-th
    /// (0-based); empty for a study without conditions.
    pub fn conditions_of(&self, sequence: &str, arrival: u64) -> Vec<String> {
        if self.conditions.is_empty() {
            return Vec::new();
        }
        sequence
            .chars()
            .map(|c| {
                let letter = self.letters.iter().position(|l| l.starts_with(c)).unwrap_or(0);
                let k = design::condition_index(arrival, self.sequences.len(), self.conditions.len(), letter);
                self.conditions[k].clone()
            })
            .collect()
    }
}

/// The built-in trajectory JSON of `letter`, if it is one of the paper's.
pub fn builtin_trajectory(letter: &str) -> Option<&'static str> {
    PAPER_TRAJECTORIES.iter().find(|(l, _)| *l == letter).map(|(_, j)| *j)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn paper_config_is_valid() {
        StudyConfig::paper().validate().unwrap();
    }

    #[test]
    fn sequence_that_is_not_a_permutation_is_refused() {
        let mut c = StudyConfig::paper();
        c.sequences.push("NOSS".into());
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("NOSS"), "{e}");
    }

    #[test]
    fn letter_without_stimulus_is_refused() {
        let mut c = StudyConfig::paper();
        c.letters.push("A".into());
        c.sequences = vec!["NOSEA".into()];
        assert!(c.validate().is_err());
    }
}
