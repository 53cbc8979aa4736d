//! Reading the store for the admin pages and exports: every response (the export schema), every
//! participant, the current study's progress, and uploaded files.

use rusqlite::{params, OptionalExtension};

use super::{now_ms, parse_conditions, ParticipantRecord, Progress, Store};
use crate::analysis::{Acceptance, ResponseRow};
use crate::{StudyConfig, StudyError};

/// Which studies an analysis reads: the current one, one by id, or every study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StudySelection {
    /// The current (newest) study.
    Current,
    /// The study with this id.
    One(i64),
    /// Every study's responses together.
    All,
}

impl StudySelection {
    /// Parses the analysis's `study` option (`fls study analyze --study`, the admin pages'
    /// `?study=`): absent is the current study, `all` every study, else a study id.
    ///
    /// # Errors
    /// [`StudyError::Input`] naming the value.
    pub fn parse(text: Option<&str>) -> Result<Self, StudyError> {
        match text.map(str::trim) {
            None => Ok(Self::Current),
            Some("all") => Ok(Self::All),
            Some(v) => v.parse().map(Self::One).map_err(|_| StudyError::Input {
                message: format!("study: {v:?} is not a study id or `all`"),
            }),
        }
    }
}

/// Where `fls study analyze` reads its responses: a CSV export, or a study database and the study
/// in it (`--study`: an id or `all`; `None` the current study).
#[derive(Debug, Clone, Copy)]
pub enum ResponseSource<'a> {
    /// A CSV with the export schema (`--csv`).
    Csv(&'a std::path::Path),
    /// A study database (`--db`) and the study to read (`--study`).
    Db {
        /// The database file.
        path: &'a std::path::Path,
        /// The study: its id, `all`, or `None` for the current one.
        study: Option<&'a str>,
    },
}

/// The responses of `source` and the acceptance rules that score them: the default rules for a
/// CSV, the selected study's own for a database.
///
/// # Errors
/// [`StudyError::Input`] naming the flag (`--csv`, `--db`, `--study`) for a missing file or an
/// unknown study, the CSV's or the database's own errors otherwise.
pub fn read_responses(source: ResponseSource<'_>) -> Result<(Vec<ResponseRow>, Acceptance), StudyError> {
    let input = |message: String| StudyError::Input { message };
    match source {
        ResponseSource::Csv(path) => {
            let bytes =
                fls_core::files::read_input(path).map_err(|e| input(format!("--csv: cannot open {e}")))?;
            Ok((
                crate::analysis::read_csv(bytes.as_slice(), &path.display().to_string())?,
                Acceptance::default(),
            ))
        }
        ResponseSource::Db { path, study } => {
            if !path.is_file() {
                return Err(input(format!("--db: {} does not exist", path.display())));
            }
            let store = Store::open(path)?;
            // The selection's messages name the option `study`: as a flag it is `--study`.
            let as_flag = |e: StudyError| match e {
                StudyError::Input { message } => input(format!("--{message}")),
                other => other,
            };
            let selection = StudySelection::parse(study).map_err(as_flag)?;
            let chosen = store.analysis_input(selection).map_err(as_flag)?;
            Ok((chosen.rows, chosen.acceptance))
        }
    }
}

/// What an analysis reads: the selected studies' responses and the rules that score them.
#[derive(Debug, Clone)]
pub struct AnalysisInput {
    /// The responses, in the export schema.
    pub rows: Vec<ResponseRow>,
    /// The selected study's acceptance rules; for every study, the current study's.
    pub acceptance: Acceptance,
    /// The selected study's configuration; for every study, the current study's.
    pub config: StudyConfig,
    /// The id of the study whose configuration `config` is.
    pub config_study_id: i64,
    /// `study N: NAME`, or `all studies`.
    pub title: String,
}

impl Store {
    /// The responses of the `selection` and the acceptance rules of the study they belong to, for
    /// the analysis (`fls study analyze --db`, the admin's analysis pages).
    ///
    /// # Errors
    /// [`StudyError::Input`] for a study id the store does not have; the store's errors.
    pub fn analysis_input(&self, selection: StudySelection) -> Result<AnalysisInput, StudyError> {
        let (current, current_config) = self.current_study()?;
        let (id, config) = match selection {
            StudySelection::All => (None, current_config),
            StudySelection::Current => (Some(current), current_config),
            StudySelection::One(id) if id == current => (Some(id), current_config),
            StudySelection::One(id) => {
                let known: Option<i64> = self
                    .conn
                    .query_row("SELECT id FROM studies WHERE id = ?1", params![id], |r| r.get(0))
                    .optional()
                    .map_err(|e| self.err(e))?;
                if known.is_none() {
                    return Err(StudyError::Input { message: format!("study: no study {id}") });
                }
                (Some(id), self.study(id)?)
            }
        };
        let title = id.map_or_else(|| "all studies".to_string(), |id| format!("study {id}: {}", config.name));
        Ok(AnalysisInput {
            rows: self.responses(id)?,
            acceptance: config.acceptance.clone(),
            config,
            config_study_id: id.unwrap_or(current),
            title,
        })
    }

    /// Every response of study `study_id` (all studies when `None`), in participant arrival and
    /// position order, in the export schema.
    pub fn responses(&self, study_id: Option<i64>) -> Result<Vec<ResponseRow>, StudyError> {
        let mut st = self
            .conn
            .prepare(
                "SELECT r.participant_id, p.sequence, r.position, r.letter, r.answer, r.confidence, r.duration_ms, \
                 p.conditions \
                 FROM responses r JOIN participants p ON p.id = r.participant_id \
                 WHERE ?1 IS NULL OR p.study_id = ?1 ORDER BY p.study_id, p.arrival, r.position",
            )
            .map_err(|e| self.err(e))?;
        let rows = st
            .query_map(params![study_id], |r| {
                let position: u32 = r.get(2)?;
                let conditions = parse_conditions(&r.get::<_, String>(7)?);
                Ok(ResponseRow {
                    participant_id: r.get(0)?,
                    sequence: r.get(1)?,
                    position,
                    letter: r.get(3)?,
                    answer: r.get(4)?,
                    confidence: r.get(5)?,
                    duration_ms: r.get(6)?,
                    condition: conditions.get(position as usize).cloned().unwrap_or_default(),
                })
            })
            .map_err(|e| self.err(e))?
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| self.err(e))?;
        Ok(rows)
    }

    /// Every participant, in study and arrival order.
    pub fn participants(&self) -> Result<Vec<ParticipantRecord>, StudyError> {
        let mut st = self
            .conn
            .prepare(
                "SELECT p.id, p.study_id, p.arrival, p.sequence, p.assignment, p.created_ms, \
                 (SELECT COUNT(*) FROM responses r WHERE r.participant_id = p.id) \
                 FROM participants p ORDER BY p.study_id, p.arrival",
            )
            .map_err(|e| self.err(e))?;
        let rows = st
            .query_map([], |r| {
                Ok(ParticipantRecord {
                    id: r.get(0)?,
                    study_id: r.get(1)?,
                    arrival: r.get(2)?,
                    sequence: r.get(3)?,
                    assignment: r.get(4)?,
                    created_ms: r.get(5)?,
                    answers: r.get(6)?,
                })
            })
            .map_err(|e| self.err(e))?
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| self.err(e))?;
        Ok(rows)
    }

    /// Progress of the current study.
    pub fn progress(&self) -> Result<Progress, StudyError> {
        let (study_id, config) = self.current_study()?;
        let mut st = self
            .conn
            .prepare(
                "SELECT p.sequence, COUNT(r.position) FROM participants p \
                 LEFT JOIN responses r ON r.participant_id = p.id WHERE p.study_id = ?1 GROUP BY p.id",
            )
            .map_err(|e| self.err(e))?;
        let per: Vec<(String, i64)> = st
            .query_map(params![study_id], |r| Ok((r.get(0)?, r.get(1)?)))
            .map_err(|e| self.err(e))?
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| self.err(e))?;
        let is_done = |s: &str, n: i64| n as usize >= s.chars().count();
        let by_sequence = config
            .sequences
            .iter()
            .map(|s| {
                let of: Vec<_> = per.iter().filter(|(q, _)| q == s).collect();
                (s.clone(), of.len(), of.iter().filter(|(q, n)| is_done(q, *n)).count())
            })
            .collect();
        Ok(Progress {
            study_id,
            name: config.name,
            participants: per.len(),
            completed: per.iter().filter(|(s, n)| is_done(s, *n)).count(),
            responses: per.iter().map(|(_, n)| *n as usize).sum(),
            by_sequence,
        })
    }

    /// Stores an uploaded file (a video stimulus) and returns its id.
    pub fn add_asset(&self, name: &str, mime: &str, data: &[u8]) -> Result<i64, StudyError> {
        self.conn
            .execute(
                "INSERT INTO assets (name, mime, data, created_ms) VALUES (?1, ?2, ?3, ?4)",
                params![name, mime, data, now_ms()],
            )
            .map_err(|e| self.err(e))?;
        Ok(self.conn.last_insert_rowid())
    }

    /// An uploaded file: (mime type, bytes).
    pub fn asset(&self, id: i64) -> Result<Option<(String, Vec<u8>)>, StudyError> {
        self.conn
            .query_row("SELECT mime, data FROM assets WHERE id = ?1", params![id], |r| {
                Ok((r.get(0)?, r.get(1)?))
            })
            .optional()
            .map_err(|e| self.err(e))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn responses_come_from_a_csv_or_a_database_and_missing_ones_name_the_flag() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("r.csv");
        std::fs::write(&csv, format!("{}\n1,NOSE,0,N,N,4,1200\n", crate::analysis::CSV_HEADER)).unwrap();
        let (rows, acceptance) = read_responses(ResponseSource::Csv(&csv)).unwrap();
        assert_eq!((rows.len(), acceptance), (1, Acceptance::default()));
        let none = dir.path().join("none");
        let err = read_responses(ResponseSource::Csv(&none)).unwrap_err();
        assert!(err.is_bad_input() && err.to_string().starts_with("--csv: cannot open "), "{err}");
        let err = read_responses(ResponseSource::Db { path: &none, study: None }).unwrap_err();
        assert_eq!(err.to_string(), format!("--db: {} does not exist", none.display()));
        let db = dir.path().join("s.db");
        drop(Store::open(&db).unwrap());
        let err = read_responses(ResponseSource::Db { path: &db, study: Some("x") }).unwrap_err();
        assert!(err.is_bad_input() && err.to_string().starts_with("--study: \"x\""), "{err}");
        let (rows, _) = read_responses(ResponseSource::Db { path: &db, study: Some("all") }).unwrap();
        assert!(rows.is_empty());
    }
    use crate::store::NewResponse;

    /// One participant of the current study answering their first letter.
    fn answer_first(s: &mut Store) {
        let p = s.create_participant().unwrap();
        let letter = p.sequence.chars().next().unwrap().to_string();
        let r = NewResponse {
            letter: letter.clone(),
            position: 0,
            answer: letter,
            confidence: 3,
            duration_ms: 900,
        };
        s.add_response(&p.id, &r).unwrap().unwrap();
    }

    #[test]
    fn analysis_reads_the_selected_study_with_its_own_acceptance() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = Store::open(&dir.path().join("s.db")).unwrap();
        let (first, _) = s.current_study().unwrap();
        answer_first(&mut s);
        let mut second = StudyConfig { name: "eights".into(), ..StudyConfig::default() };
        second.acceptance.eight_as_s = true;
        let second_id = s.create_study(&second).unwrap();
        answer_first(&mut s);
        answer_first(&mut s);

        let current = s.analysis_input(StudySelection::Current).unwrap();
        assert_eq!((current.rows.len(), current.acceptance.eight_as_s), (2, true));
        assert_eq!(current.title, format!("study {second_id}: eights"));
        assert_eq!(current.config_study_id, second_id);
        let old = s.analysis_input(StudySelection::One(first)).unwrap();
        assert_eq!((old.rows.len(), old.acceptance.eight_as_s), (1, false), "study 1 keeps its own rules");
        assert!(old.title.starts_with(&format!("study {first}: ")), "{}", old.title);
        assert_eq!(old.config_study_id, first);
        let all = s.analysis_input(StudySelection::All).unwrap();
        assert_eq!((all.rows.len(), all.acceptance.eight_as_s, all.title.as_str()), (3, true, "all studies"));
        assert_eq!(all.config_study_id, second_id, "every study: the current study's configuration");
        let missing = s.analysis_input(StudySelection::One(99)).unwrap_err();
        assert!(missing.is_bad_input() && missing.to_string() == "study: no study 99", "{missing}");
    }

    #[test]
    fn study_option_forms() {
        assert_eq!(StudySelection::parse(None).unwrap(), StudySelection::Current);
        assert_eq!(StudySelection::parse(Some("all")).unwrap(), StudySelection::All);
        assert_eq!(StudySelection::parse(Some(" 3 ")).unwrap(), StudySelection::One(3));
        let e = StudySelection::parse(Some("third")).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("\"third\" is not a study id or `all`"), "{e}");
    }
}
