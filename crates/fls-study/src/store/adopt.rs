//! New studies made from the current one: shown from flight logs, or in conditions (`fls study
//! serve --flights DIR`, `--condition NAME=DIR`).

use std::path::Path;

use super::Store;
use crate::StudyError;

impl Store {
    /// `fls study serve --flights DIR`: every `DIR/<LETTER>/flight.csv` becomes its letter's
    /// stimulus ([`Store::adopt_flight_logs`]). Returns what changed, in words; a folder with no
    /// such log is [`StudyError::Input`].
    pub fn adopt_flight_folder(&mut self, dir: &Path) -> Result<String, StudyError> {
        let logs = crate::runs::flight_logs(dir)?;
        if logs.is_empty() {
            return Err(StudyError::Input {
                message: format!(
                    "--flights: no {}/<LETTER>/flight.csv (the layout of `fls illuminate -o DIR`)",
                    dir.display()
                ),
            });
        }
        let (_, before) = self.current_study()?;
        let flown = logs.keys().cloned().collect::<String>();
        Ok(match self.adopt_flight_logs(&logs)? {
            Some(id) if logs.keys().all(|l| before.letters.contains(l)) => {
                format!("study {id}: letters {flown} now animated from their flight logs")
            }
            Some(id) => format!(
                "study {id}: the flown letters {flown} (the study showed {}), each animated from its flight log",
                before.letters.concat()
            ),
            None => "the current study already shows these flight logs".to_string(),
        })
    }

    /// `fls study serve --condition NAME=DIR …`: each spec's run folder shows the current
    /// study's letters in condition NAME ([`crate::runs::condition_stimuli`],
    /// [`Store::adopt_conditions`]). Returns what changed, in words; a spec that is not NAME=DIR,
    /// or a folder without a letter's log, is [`StudyError::Input`].
    pub fn adopt_condition_specs(&mut self, specs: &[String]) -> Result<String, StudyError> {
        let (_, config) = self.current_study()?;
        let mut conditions = Vec::new();
        for spec in specs {
            let (name, dir) =
                spec.split_once('=').filter(|(n, d)| !n.trim().is_empty() && !d.is_empty()).ok_or_else(
                    || StudyError::Input { message: format!("--condition {spec:?}: expected NAME=DIR") },
                )?;
            let what = format!("--condition {spec:?}");
            let stimuli = crate::runs::condition_stimuli(&what, Path::new(dir), &config.letters)?;
            conditions.push((name.trim().to_string(), stimuli));
        }
        Ok(match self.adopt_conditions(&conditions)? {
            Some(id) => format!(
                "study {id}: letters {} shown in conditions {}",
                config.letters.concat(),
                conditions.iter().map(|(n, _)| format!("{n:?}")).collect::<Vec<_>>().join(", ")
            ),
            None => "the current study already has these conditions".to_string(),
        })
    }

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
