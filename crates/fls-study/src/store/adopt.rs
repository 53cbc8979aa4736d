//! New studies made from the current one: shown from flight logs, or in conditions (`fls study
//! serve --flights DIR`, `--condition NAME=DIR`).

use super::Store;
use crate::StudyError;

impl Store {
    /// Makes the current study show these flight logs (letter → `flight.csv` text, e.g. from
    /// `fls illuminate --out DIR`) instead of its other stimuli: creates a new study that differs only
    /// in those stimuli, unless the current one already has them. When a log is of a letter the
    /// current study does not show, the new study shows exactly the flown letters instead, in a
    /// Williams design over them (each letter equally often in each position and after each other),
    /// with the current study's texts and settings. Returns the new study's id, if any.
    pub fn adopt_flight_logs(
        &mut self,
        logs: &std::collections::BTreeMap<String, String>,
    ) -> Result<Option<i64>, StudyError> {
        let (_, current) = self.current_study()?;
        let mut next = current.clone();
        let flown = |letter: &String, csv: &String| {
            (letter.clone(), crate::config::Stimulus::FlightLog { csv: csv.clone() })
        };
        if logs.keys().all(|l| current.letters.contains(l)) {
            next.stimuli.extend(logs.iter().map(|(l, c)| flown(l, c)));
        } else {
            let chars: Vec<char> = logs.keys().filter_map(|l| l.chars().next()).collect();
            next.letters = logs.keys().cloned().collect();
            next.sequences = crate::design::williams_design(&chars)?;
            next.stimuli = logs.iter().map(|(l, c)| flown(l, c)).collect();
            next.conditions.clear();
            next.condition_stimuli.clear();
            next.name = format!("Letters {} (flown)", next.letters.concat());
        }
        if next == current {
            return Ok(None);
        }
        if !next.name.ends_with("(flown)") {
            next.name = format!("{} (flown)", next.name);
        }
        self.create_study(&next).map(Some)
    }

    /// Makes the current study show each letter in these conditions (name → letter → what is
    /// shown, e.g. from `fls illuminate --fls K` runs): creates a new study that differs only in its
    /// conditions, unless the current one already has them. Returns the new study's id, if any.
    pub fn adopt_conditions(
        &mut self,
        conditions: &[(String, std::collections::BTreeMap<String, crate::config::Stimulus>)],
    ) -> Result<Option<i64>, StudyError> {
        let (_, current) = self.current_study()?;
        let mut next = current.clone();
        next.conditions = conditions.iter().map(|(name, _)| name.clone()).collect();
        next.condition_stimuli.clear();
        for (name, stimuli) in conditions {
            for (letter, stim) in stimuli {
                next.condition_stimuli.entry(letter.clone()).or_default().insert(name.clone(), stim.clone());
            }
        }
        if next == current {
            return Ok(None);
        }
        if !next.name.ends_with("(conditions)") {
            next.name = format!("{} (conditions)", next.name);
        }
        self.create_study(&next).map(Some)
    }
}
