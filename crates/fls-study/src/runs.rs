//! Stimuli from the run folders of `fls illuminate`: each letter's `DIR/<LETTER>/flight.csv`, or
//! with several FLSs its `DIR/<LETTER>/fls-<i>/flight.csv`.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::StudyError;
use crate::stimulus::Stimulus;

fn read(path: &Path) -> Result<String, StudyError> {
    fls_core::files::read_input_string(path)
        .map_err(|e| StudyError::Input { message: format!("reading {e}") })
}

/// The flight logs of a run folder, by letter: every `DIR/<LETTER>/flight.csv` whose folder is one
/// upper-case letter. An unreadable `dir` is [`StudyError::Input`]; no such log gives an empty map.
pub fn flight_logs(dir: &Path) -> Result<BTreeMap<String, String>, StudyError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| StudyError::Input { message: format!("--flights {}: {e}", dir.display()) })?;
    let mut logs = BTreeMap::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path().join("flight.csv");
        let one_letter = name.chars().count() == 1 && name.chars().all(|c| c.is_ascii_uppercase());
        if one_letter && path.is_file() {
            logs.insert(name, read(&path)?);
        }
    }
    Ok(logs)
}

/// What a letter's folder of an `fls illuminate` run shows: its flight log, or its FLSs' logs
/// (`fls-1/`, `fls-2/`, … until one is missing); `None` when it has neither.
pub fn letter_stimulus(dir: &Path) -> Result<Option<Stimulus>, StudyError> {
    let single = dir.join("flight.csv");
    if single.is_file() {
        return Ok(Some(Stimulus::FlightLog { csv: read(&single)? }));
    }
    let mut csvs = Vec::new();
    for i in 1.. {
        let p = dir.join(format!("fls-{i}")).join("flight.csv");
        if !p.is_file() {
            break;
        }
        csvs.push(read(&p)?);
    }
    Ok((!csvs.is_empty()).then_some(Stimulus::FleetFlightLogs { csvs }))
}

/// The stimuli of one condition (`fls study serve --condition NAME=DIR`): each of the study's
/// `letters` from its folder in `dir`, an `fls illuminate` run ([`letter_stimulus`]). A letter
/// without a log is [`StudyError::Input`], which names `what` (the flag as given), the folder and
/// the letters the study needs.
pub fn condition_stimuli(
    what: &str,
    dir: &Path,
    letters: &[String],
) -> Result<BTreeMap<String, Stimulus>, StudyError> {
    let mut stimuli = BTreeMap::new();
    for l in letters {
        let stimulus = letter_stimulus(&dir.join(l))?.ok_or_else(|| StudyError::Input {
            message: format!(
                "{what}: no {0}/{l}/flight.csv or {0}/{l}/fls-1/flight.csv (every letter of the study, {1}, needs one)",
                dir.display(),
                letters.concat()
            ),
        })?;
        stimuli.insert(l.clone(), stimulus);
    }
    Ok(stimuli)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_condition_needs_a_log_for_every_letter_of_the_study() {
        let root = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(root.path().join("N")).unwrap();
        std::fs::write(root.path().join("N/flight.csv"), "n").unwrap();
        let letters = ["N".to_string()];
        let got = condition_stimuli("--condition one=DIR", root.path(), &letters).unwrap();
        assert_eq!(got.len(), 1);
        let letters = ["N".to_string(), "O".to_string()];
        let err = condition_stimuli("--condition one=DIR", root.path(), &letters).unwrap_err();
        assert!(matches!(err, StudyError::Input { .. }), "{err:?}");
        let text = err.to_string();
        assert!(
            text.contains("--condition one=DIR") && text.contains("/O/flight.csv") && text.contains("NO"),
            "{text}"
        );
    }

    #[test]
    fn letters_are_found_by_their_one_letter_folders_and_fleets_by_their_fls_folders() {
        let root = tempfile::tempdir().unwrap();
        for (dir, text) in [("N", "n"), ("O/fls-1", "o1"), ("O/fls-2", "o2"), ("notes", "x")] {
            std::fs::create_dir_all(root.path().join(dir)).unwrap();
            std::fs::write(root.path().join(dir).join("flight.csv"), text).unwrap();
        }
        let logs = flight_logs(root.path()).unwrap();
        assert_eq!(logs.keys().cloned().collect::<String>(), "N");
        assert_eq!(
            letter_stimulus(&root.path().join("N")).unwrap(),
            Some(Stimulus::FlightLog { csv: "n".into() })
        );
        assert_eq!(
            letter_stimulus(&root.path().join("O")).unwrap(),
            Some(Stimulus::FleetFlightLogs { csvs: vec!["o1".into(), "o2".into()] })
        );
        assert_eq!(letter_stimulus(&root.path().join("S")).unwrap(), None);
        assert!(flight_logs(&root.path().join("none")).unwrap_err().is_bad_input());
    }
}
