//! The study's SQLite store: studies, participants, presentations and responses.
//!
//! Durability: the database runs in WAL mode with `synchronous = FULL`, and every write is one
//! transaction (or a savepoint of a [`Store::batch`], the server's way to commit many requests with
//! one fsync) committed before the caller learns it succeeded, so a response the server has
//! acknowledged survives the process being killed (and a power cut, as far as the disk keeps its
//! promises). Every statement is parameterised; no SQL text is ever built from input.
//!
//! Rules a participant cannot break (checked inside the same transaction as the insert): answers
//! come in sequence order, one per position, for the letter at that position; once the sequence is
//! complete nothing more is accepted.

use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rusqlite::{params, Connection, OptionalExtension};

use crate::config::{StudyConfig, MAX_ANSWER_CHARS};
use crate::StudyError;

mod adopt;
mod reads;
pub use reads::{read_responses, AnalysisInput, ResponseSource, StudySelection};

/// The schema version this code writes (kept in `PRAGMA user_version`).
pub const SCHEMA_VERSION: i64 = 2;

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS studies (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    created_ms  INTEGER NOT NULL,
    config      TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS participants (
    id          TEXT PRIMARY KEY,
    study_id    INTEGER NOT NULL REFERENCES studies(id),
    arrival     INTEGER NOT NULL,
    sequence    TEXT NOT NULL,
    assignment  TEXT NOT NULL,
    created_ms  INTEGER NOT NULL,
    conditions  TEXT NOT NULL DEFAULT '',
    UNIQUE (study_id, arrival)
);
CREATE TABLE IF NOT EXISTS presentations (
    participant_id TEXT NOT NULL REFERENCES participants(id),
    position       INTEGER NOT NULL,
    shown_ms       INTEGER NOT NULL,
    PRIMARY KEY (participant_id, position)
);
CREATE TABLE IF NOT EXISTS responses (
    participant_id    TEXT NOT NULL REFERENCES participants(id),
    position          INTEGER NOT NULL,
    letter            TEXT NOT NULL,
    answer            TEXT NOT NULL,
    confidence        INTEGER NOT NULL CHECK (confidence BETWEEN 1 AND 5),
    duration_ms       INTEGER NOT NULL CHECK (duration_ms >= 0),
    server_elapsed_ms INTEGER,
    created_ms        INTEGER NOT NULL,
    PRIMARY KEY (participant_id, position)
);
CREATE TABLE IF NOT EXISTS assets (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    name        TEXT NOT NULL,
    mime        TEXT NOT NULL,
    data        BLOB NOT NULL,
    created_ms  INTEGER NOT NULL
);
";

/// A participant as the API shows them.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ParticipantState {
    /// The participant's id (random, 128 bits, hex).
    pub id: String,
    /// Their sequence of letters.
    pub sequence: String,
    /// Number of answers stored = the position of the next letter.
    pub position: usize,
    /// All letters answered.
    pub done: bool,
    /// The study they belong to.
    #[serde(skip)]
    pub study_id: i64,
    /// The condition of each position of their sequence (empty for a study without conditions).
    #[serde(skip)]
    pub conditions: Vec<String>,
}

impl ParticipantState {
    /// The condition of the letter at `position`, for a study with conditions.
    pub fn condition_at(&self, position: usize) -> Option<&str> {
        self.conditions.get(position).map(String::as_str)
    }
}

/// The `participants.conditions` column: a JSON list of condition names, '' for none.
fn conditions_column(conditions: &[String]) -> String {
    if conditions.is_empty() {
        String::new()
    } else {
        serde_json::to_string(conditions).unwrap_or_default()
    }
}

fn parse_conditions(text: &str) -> Vec<String> {
    serde_json::from_str(text).unwrap_or_default()
}

/// A participant as recorded, for the admin export.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParticipantRecord {
    /// The participant's id.
    pub id: String,
    /// Their study.
    pub study_id: i64,
    /// 0-based order of arrival in that study.
    pub arrival: i64,
    /// Their sequence.
    pub sequence: String,
    /// How the sequence was chosen (the design's assignment rule and its inputs).
    pub assignment: String,
    /// When they were created, ms since the Unix epoch.
    pub created_ms: i64,
    /// Answers stored.
    pub answers: i64,
}

/// An answer as submitted.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct NewResponse {
    /// The letter shown.
    pub letter: String,
    /// Its 0-based position in the sequence.
    pub position: i64,
    /// The answer typed.
    pub answer: String,
    /// Confidence 1–5.
    pub confidence: i64,
    /// Time from the start of the animation to the Next click, measured in the browser, ms.
    pub duration_ms: i64,
}

/// Why a submitted answer (or another participant action) was refused. Nothing is stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refusal {
    /// No such participant (HTTP 404).
    UnknownParticipant(String),
    /// Out of order: a skipped or repeated position, or the sequence is complete (HTTP 409).
    Conflict(String),
    /// A field is invalid (HTTP 422).
    Invalid(String),
}

impl Refusal {
    /// The message for the client.
    pub fn message(&self) -> &str {
        match self {
            Refusal::UnknownParticipant(m) | Refusal::Conflict(m) | Refusal::Invalid(m) => m,
        }
    }
}

/// The outcome of a store operation that a participant can get wrong.
pub type Checked<T> = Result<Result<T, Refusal>, StudyError>;

/// How far the current study has got.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Progress {
    /// The current study's id.
    pub study_id: i64,
    /// Its name.
    pub name: String,
    /// Participants created.
    pub participants: usize,
    /// Participants who answered every letter.
    pub completed: usize,
    /// Responses stored.
    pub responses: usize,
    /// Per sequence: (sequence, participants, completed).
    pub by_sequence: Vec<(String, usize, usize)>,
}

/// The SQLite store.
pub struct Store {
    conn: Connection,
    path: PathBuf,
    /// Studies never change once created, so their parsed configurations are kept (they may hold
    /// large stimuli such as flight logs).
    configs: HashMap<i64, Arc<StudyConfig>>,
}

/// An open transaction or savepoint of [`Store::atomically`]: finished explicitly, rolled back
/// when dropped unfinished (an error returned early, or a panic).
struct Open<'a> {
    conn: &'a Connection,
    finish: &'static str,
    rollback: &'static str,
    done: bool,
}

impl<'a> Open<'a> {
    fn begin(
        conn: &'a Connection,
        begin: &str,
        finish: &'static str,
        rollback: &'static str,
    ) -> rusqlite::Result<Self> {
        conn.execute_batch(begin)?;
        Ok(Self { conn, finish, rollback, done: false })
    }

    fn finish(&mut self) -> rusqlite::Result<()> {
        self.conn.execute_batch(self.finish)?;
        self.done = true;
        Ok(())
    }
}

impl Drop for Open<'_> {
    fn drop(&mut self) {
        if !self.done {
            // Nothing to report to: the error that ended the work early is the caller's.
            let _ = self.conn.execute_batch(self.rollback);
        }
    }
}

fn now_ms() -> i64 {
    fls_core::clock::unix_ms()
}

impl Store {
    /// Opens (creating when missing) the database at `path`; creates the paper's study when the
    /// database has none.
    pub fn open(path: &Path) -> Result<Self, StudyError> {
        let conn = Connection::open(path).map_err(|e| Self::db_err(path, e))?;
        let store = Self { conn, path: path.to_path_buf(), configs: HashMap::new() };
        store.init()?;
        Ok(store)
    }

    /// A second connection to the same database. In WAL mode its reads see every committed write
    /// and neither wait for nor hold up the other connection's commits.
    pub fn reopen(&self) -> Result<Self, StudyError> {
        Self::open(&self.path)
    }

    fn db_err(path: &Path, source: rusqlite::Error) -> StudyError {
        StudyError::Database { path: path.display().to_string(), source }
    }

    fn err(&self, source: rusqlite::Error) -> StudyError {
        Self::db_err(&self.path, source)
    }

    fn init(&self) -> Result<(), StudyError> {
        let c = &self.conn;
        let mode: String =
            c.query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0)).map_err(|e| self.err(e))?;
        if !mode.eq_ignore_ascii_case("wal") {
            return Err(StudyError::Corrupt {
                path: self.path.display().to_string(),
                message: format!("could not switch to WAL journal mode (got {mode})"),
            });
        }
        // FULL: the WAL is fsynced at every commit, so a commit that returned is on disk.
        c.execute_batch("PRAGMA synchronous = FULL; PRAGMA foreign_keys = ON; PRAGMA busy_timeout = 5000;")
            .map_err(|e| self.err(e))?;
        let version: i64 = c.query_row("PRAGMA user_version", [], |r| r.get(0)).map_err(|e| self.err(e))?;
        if version > SCHEMA_VERSION {
            return Err(StudyError::Corrupt {
                path: self.path.display().to_string(),
                message: format!("schema version {version} is newer than this program's {SCHEMA_VERSION}"),
            });
        }
        c.execute_batch(SCHEMA).map_err(|e| self.err(e))?;
        // Version 1 databases: participants without their conditions (studies without conditions).
        let has_conditions: bool = c
            .prepare("SELECT 1 FROM pragma_table_info('participants') WHERE name = 'conditions'")
            .and_then(|mut st| st.exists([]))
            .map_err(|e| self.err(e))?;
        if !has_conditions {
            c.execute_batch("ALTER TABLE participants ADD COLUMN conditions TEXT NOT NULL DEFAULT ''")
                .map_err(|e| self.err(e))?;
        }
        c.execute_batch(&format!("PRAGMA user_version = {SCHEMA_VERSION}")).map_err(|e| self.err(e))?;
        let studies: i64 =
            c.query_row("SELECT COUNT(*) FROM studies", [], |r| r.get(0)).map_err(|e| self.err(e))?;
        if studies == 0 {
            self.create_study(&StudyConfig::paper())?;
        }
        Ok(())
    }

    /// Adds a study and makes it the current one (the newest study is current).
    pub fn create_study(&self, config: &StudyConfig) -> Result<i64, StudyError> {
        config.validate()?;
        let text = serde_json::to_string(config)
            .map_err(|e| StudyError::InvalidConfig { message: e.to_string() })?;
        self.conn
            .execute("INSERT INTO studies (created_ms, config) VALUES (?1, ?2)", params![now_ms(), text])
            .map_err(|e| self.err(e))?;
        Ok(self.conn.last_insert_rowid())
    }

    /// The current study: its id and configuration.
    pub fn current_study(&self) -> Result<(i64, StudyConfig), StudyError> {
        let (id, text): (i64, String) = self
            .conn
            .query_row("SELECT id, config FROM studies ORDER BY id DESC LIMIT 1", [], |r| {
                Ok((r.get(0)?, r.get(1)?))
            })
            .map_err(|e| self.err(e))?;
        self.parse_config(id, &text).map(|c| (id, c))
    }

    /// The configuration of study `id`.
    pub fn study(&self, id: i64) -> Result<StudyConfig, StudyError> {
        let text: String = self
            .conn
            .query_row("SELECT config FROM studies WHERE id = ?1", params![id], |r| r.get(0))
            .map_err(|e| self.err(e))?;
        self.parse_config(id, &text)
    }

    /// The configuration of study `id`, parsed once and then kept.
    pub fn study_shared(&mut self, id: i64) -> Result<Arc<StudyConfig>, StudyError> {
        if let Some(c) = self.configs.get(&id) {
            return Ok(Arc::clone(c));
        }
        let c = Arc::new(self.study(id)?);
        self.configs.insert(id, Arc::clone(&c));
        Ok(c)
    }

    fn parse_config(&self, id: i64, text: &str) -> Result<StudyConfig, StudyError> {
        serde_json::from_str(text).map_err(|e| StudyError::Corrupt {
            path: self.path.display().to_string(),
            message: format!("study {id}: configuration: {e}"),
        })
    }

    /// All studies: (id, name, created_ms).
    pub fn studies(&self) -> Result<Vec<(i64, String, i64)>, StudyError> {
        let mut st = self
            .conn
            .prepare("SELECT id, config, created_ms FROM studies ORDER BY id")
            .map_err(|e| self.err(e))?;
        let rows = st
            .query_map([], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?, r.get::<_, i64>(2)?)))
            .map_err(|e| self.err(e))?
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| self.err(e))?;
        Ok(rows
            .into_iter()
            .map(|(id, text, t)| {
                let name = serde_json::from_str::<StudyConfig>(&text).map(|c| c.name).unwrap_or_default();
                (id, name, t)
            })
            .collect())
    }

    /// Runs `f` atomically: in an IMMEDIATE transaction of its own, committed when `f` returns
    /// `Ok` and rolled back otherwise, or, inside a [`Store::batch`], in a savepoint of the batch's
    /// transaction (committed with the batch, rolled back alone).
    fn atomically<T>(&self, f: impl FnOnce(&Connection) -> Result<T, StudyError>) -> Result<T, StudyError> {
        let mut open = if self.conn.is_autocommit() {
            Open::begin(&self.conn, "BEGIN IMMEDIATE", "COMMIT", "ROLLBACK")
        } else {
            Open::begin(
                &self.conn,
                "SAVEPOINT atomically",
                "RELEASE atomically",
                "ROLLBACK TO atomically; RELEASE atomically",
            )
        }
        .map_err(|e| self.err(e))?;
        let value = f(&self.conn)?; // `open` rolls back when dropped unfinished
        open.finish().map_err(|e| self.err(e))?;
        Ok(value)
    }

    /// Runs `run(store, job)` for each of `jobs`, in order, inside one IMMEDIATE transaction, each
    /// in a savepoint of its own (a job for which `run` returns false, or panics, is rolled back
    /// alone), and commits them together: one commit, so one fsync, for the lot. The server's writer
    /// batches the requests that arrive while the previous commit is on its way to the disk.
    ///
    /// # Errors
    /// When the transaction cannot be begun, a savepoint cannot be taken or released, SQLite
    /// rolled the transaction back itself (a full disk, an I/O error) or the commit fails: then
    /// none of the jobs run so far may count as stored (those that ran after SQLite's own rollback
    /// may be: stored, not acknowledged), and the jobs not run yet are dropped.
    pub fn batch<J>(
        &mut self,
        jobs: impl IntoIterator<Item = J>,
        mut run: impl FnMut(&mut Self, J) -> bool,
    ) -> Result<(), StudyError> {
        self.conn.execute_batch("BEGIN IMMEDIATE").map_err(|e| self.err(e))?;
        let outcome = (|| {
            for job in jobs {
                self.conn.execute_batch("SAVEPOINT job")?;
                let ok = catch_unwind(AssertUnwindSafe(|| run(self, job))).unwrap_or(false);
                if self.conn.is_autocommit() {
                    // SQLite ended the transaction itself: nothing of the batch is certain.
                    return Err(rusqlite::Error::SqliteFailure(
                        rusqlite::ffi::Error::new(rusqlite::ffi::SQLITE_ABORT),
                        Some("the batch's transaction was rolled back by SQLite".into()),
                    ));
                }
                let end = if ok { "RELEASE job" } else { "ROLLBACK TO job; RELEASE job" };
                self.conn.execute_batch(end)?;
            }
            self.conn.execute_batch("COMMIT")
        })();
        outcome.map_err(|e| {
            if !self.conn.is_autocommit() {
                // The error is the one to report; a failed rollback means there is nothing left to roll back.
                let _ = self.conn.execute_batch("ROLLBACK");
            }
            self.err(e)
        })
    }

    /// Creates a participant in the current study with the next sequence of its design.
    pub fn create_participant(&mut self) -> Result<ParticipantState, StudyError> {
        let path = self.path.clone();
        self.atomically(|tx| {
            let (study_id, text): (i64, String) = tx
                .query_row("SELECT id, config FROM studies ORDER BY id DESC LIMIT 1", [], |r| {
                    Ok((r.get(0)?, r.get(1)?))
                })
                .map_err(|e| Self::db_err(&path, e))?;
            let config: StudyConfig = serde_json::from_str(&text).map_err(|e| StudyError::Corrupt {
                path: path.display().to_string(),
                message: format!("study {study_id}: configuration: {e}"),
            })?;
            let arrival: i64 = tx
                .query_row("SELECT COUNT(*) FROM participants WHERE study_id = ?1", params![study_id], |r| {
                    r.get(0)
                })
                .map_err(|e| Self::db_err(&path, e))?;
            let k = u64::try_from(arrival).unwrap_or(0);
            let m = config.sequences.len();
            let idx = config.assignment.sequence_index(k, m);
            let sequence = config.sequences.get(idx).cloned().ok_or_else(|| StudyError::Corrupt {
                path: path.display().to_string(),
                message: format!("study {study_id} has no sequence {idx}"),
            })?;
            let id = format!("{:032x}", rand::random::<u128>());
            let conditions = config.conditions_of(&sequence, k);
            tx.execute(
            "INSERT INTO participants (id, study_id, arrival, sequence, assignment, created_ms, conditions) \
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
            params![
                id,
                study_id,
                arrival,
                sequence,
                config.assignment.describe(k, m),
                now_ms(),
                conditions_column(&conditions)
            ],
        )
        .map_err(|e| Self::db_err(&path, e))?;
            Ok(ParticipantState { id, sequence, position: 0, done: false, study_id, conditions })
        })
    }

    /// The participant `id`, or `None` when unknown.
    pub fn participant(&self, id: &str) -> Result<Option<ParticipantState>, StudyError> {
        Self::participant_in(&self.conn, id).map_err(|e| self.err(e))
    }

    fn participant_in(conn: &Connection, id: &str) -> Result<Option<ParticipantState>, rusqlite::Error> {
        let row: Option<(String, i64, String)> = conn
            .prepare_cached("SELECT sequence, study_id, conditions FROM participants WHERE id = ?1")?
            .query_row(params![id], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
            .optional()?;
        let Some((sequence, study_id, conditions)) = row else { return Ok(None) };
        let answered: i64 = conn
            .prepare_cached("SELECT COUNT(*) FROM responses WHERE participant_id = ?1")?
            .query_row(params![id], |r| r.get(0))?;
        let position = usize::try_from(answered).unwrap_or(0);
        let done = position >= sequence.chars().count();
        Ok(Some(ParticipantState {
            id: id.to_string(),
            sequence,
            position,
            done,
            study_id,
            conditions: parse_conditions(&conditions),
        }))
    }

    /// Records that the letter at `position` is being shown to participant `id` (the first time
    /// only: a reload keeps the original time) and returns the participant and the letter.
    pub fn record_presentation(&mut self, id: &str, position: i64) -> Checked<(ParticipantState, String)> {
        let path = self.path.clone();
        self.atomically(|tx| {
            let Some(p) = Self::participant_in(tx, id).map_err(|e| Self::db_err(&path, e))? else {
                return Ok(Err(Refusal::UnknownParticipant(format!("no participant with id {id:?}"))));
            };
            if p.done {
                return Ok(Err(Refusal::Conflict("this participant has answered every letter".into())));
            }
            if position != p.position as i64 {
                return Ok(Err(Refusal::Conflict(format!(
                    "position {position} is not the participant's current position {}",
                    p.position
                ))));
            }
            let letter = p.sequence.chars().nth(p.position).map(String::from).unwrap_or_default();
            tx.prepare_cached(
            "INSERT OR IGNORE INTO presentations (participant_id, position, shown_ms) VALUES (?1, ?2, ?3)",
        )
        .and_then(|mut st| st.execute(params![id, position, now_ms()]))
        .map_err(|e| Self::db_err(&path, e))?;
            Ok(Ok((p, letter)))
        })
    }

    /// Validates and stores an answer; returns once it is committed. A refused answer stores nothing.
    pub fn add_response(&mut self, id: &str, r: &NewResponse) -> Checked<ParticipantState> {
        let path = self.path.clone();
        // A participant's study never changes, so its limits can be read before the transaction.
        let study_id: Option<i64> = self
            .conn
            .prepare_cached("SELECT study_id FROM participants WHERE id = ?1")
            .and_then(|mut st| st.query_row(params![id], |row| row.get(0)).optional())
            .map_err(|e| Self::db_err(&path, e))?;
        let max_duration_ms = match study_id {
            Some(sid) => self.study_shared(sid)?.max_duration_ms,
            None => StudyConfig::paper().max_duration_ms,
        };
        self.atomically(|tx| {
            let Some(p) = Self::participant_in(tx, id).map_err(|e| Self::db_err(&path, e))? else {
                return Ok(Err(Refusal::UnknownParticipant(format!("no participant with id {id:?}"))));
            };
            if p.done {
                return Ok(Err(Refusal::Conflict(
                    "this participant has already answered every letter".into(),
                )));
            }
            if r.position != p.position as i64 {
                let why = if r.position < p.position as i64 { "already answered" } else { "skips ahead" };
                return Ok(Err(Refusal::Conflict(format!(
                    "position {} {why}: the next position for this participant is {}",
                    r.position, p.position
                ))));
            }
            let expected = p.sequence.chars().nth(p.position).map(String::from).unwrap_or_default();
            if r.letter != expected {
                return Ok(Err(Refusal::Invalid(format!(
                    "letter {:?} is not the letter at position {} (expected {expected:?})",
                    r.letter, r.position
                ))));
            }
            if !(1..=5).contains(&r.confidence) {
                return Ok(Err(Refusal::Invalid(format!("confidence {} is outside 1..=5", r.confidence))));
            }
            let chars = r.answer.chars().count();
            if chars > MAX_ANSWER_CHARS {
                return Ok(Err(Refusal::Invalid(format!(
                    "answer is {chars} characters long; at most {MAX_ANSWER_CHARS} are allowed"
                ))));
            }
            if r.answer.trim().is_empty() {
                return Ok(Err(Refusal::Invalid("answer is empty; please give your best guess".into())));
            }
            if r.answer.chars().any(|c| c.is_control() && c != '\t') {
                return Ok(Err(Refusal::Invalid("answer contains control characters".into())));
            }
            if r.duration_ms < 0 || r.duration_ms > max_duration_ms {
                return Ok(Err(Refusal::Invalid(format!(
                    "duration_ms {} is outside 0..={max_duration_ms}",
                    r.duration_ms
                ))));
            }
            let now = now_ms();
            let shown: Option<i64> = tx
                .prepare_cached(
                    "SELECT shown_ms FROM presentations WHERE participant_id = ?1 AND position = ?2",
                )
                .and_then(|mut st| st.query_row(params![id, r.position], |row| row.get(0)).optional())
                .map_err(|e| Self::db_err(&path, e))?;
            let server_elapsed_ms = shown.map(|s| now - s);
            if let Some(elapsed) = server_elapsed_ms {
                // The browser's interval (animation start → click) lies inside the server's (letter
                // requested → answer received); allow 2 s for clock granularity and scheduling.
                if r.duration_ms > elapsed + 2000 {
                    return Ok(Err(Refusal::Invalid(format!(
                        "duration_ms {} is longer than the {elapsed} ms since the letter was shown",
                        r.duration_ms
                    ))));
                }
            }
            tx.prepare_cached(
                "INSERT INTO responses (participant_id, position, letter, answer, confidence, duration_ms, \
             server_elapsed_ms, created_ms) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
            )
            .and_then(|mut st| {
                st.execute(params![
                    id,
                    r.position,
                    r.letter,
                    r.answer,
                    r.confidence,
                    r.duration_ms,
                    server_elapsed_ms,
                    now
                ])
            })
            .map_err(|e| Self::db_err(&path, e))?;
            let position = p.position + 1;
            let done = position >= p.sequence.chars().count();
            Ok(Ok(ParticipantState { position, done, ..p }))
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn answer(letter: &str, position: i64) -> NewResponse {
        NewResponse {
            letter: letter.into(),
            position,
            answer: letter.into(),
            confidence: 3,
            duration_ms: 1000,
        }
    }

    #[test]
    fn a_batch_commits_its_jobs_together_and_rolls_back_a_failed_one_alone() {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("s.db");
        let mut s = Store::open(&db).unwrap();
        let other = Store::open(&db).unwrap(); // another connection: sees only what is committed
        let ps: Vec<ParticipantState> = (0..4).map(|_| s.create_participant().unwrap()).collect();
        let first = |p: &ParticipantState| answer(&p.sequence[..1], 0);
        let seen_by_other = || other.responses(None).unwrap().len();
        let mut seen_inside = Vec::new();
        s.batch(0..4, |s, i| {
            let p = &ps[i];
            match i {
                // Stored, then the job fails: its answer goes, the others stay.
                1 => {
                    s.add_response(&p.id, &first(p)).unwrap().unwrap();
                    false
                }
                // Stored, then the job panics: the same.
                2 => {
                    s.add_response(&p.id, &first(p)).unwrap().unwrap();
                    panic!("a job that panics")
                }
                _ => {
                    s.add_response(&p.id, &first(p)).unwrap().unwrap();
                    seen_inside.push((s.participant(&p.id).unwrap().unwrap().position, seen_by_other()));
                    true
                }
            }
        })
        .unwrap();
        // Inside the batch each job sees its own answer; the other connection sees none of them
        // before the one commit.
        assert_eq!(seen_inside, [(1, 0), (1, 0)]);
        let stored: Vec<String> =
            other.responses(None).unwrap().into_iter().map(|r| r.participant_id).collect();
        let mut want = vec![ps[0].id.clone(), ps[3].id.clone()];
        want.sort_by_key(|id| ps.iter().position(|p| &p.id == id));
        assert_eq!(stored, want);
        for (i, p) in ps.iter().enumerate() {
            assert_eq!(s.participant(&p.id).unwrap().unwrap().position, usize::from(i == 0 || i == 3), "{i}");
        }
        // Outside a batch each write is its own transaction again.
        s.add_response(&ps[1].id, &first(&ps[1])).unwrap().unwrap();
        assert_eq!(seen_by_other(), 3);
    }

    #[test]
    fn round_robin_and_ordered_answers() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = Store::open(&dir.path().join("s.db")).unwrap();
        let seqs: Vec<String> = (0..5).map(|_| s.create_participant().unwrap().sequence).collect();
        assert_eq!(seqs, ["NOSE", "OSEN", "SENO", "ENOS", "NOSE"]);
        let p = s.create_participant().unwrap(); // OSEN
        assert!(matches!(s.add_response(&p.id, &answer("S", 1)).unwrap(), Err(Refusal::Conflict(_))));
        assert!(matches!(s.add_response(&p.id, &answer("N", 0)).unwrap(), Err(Refusal::Invalid(_))));
        assert!(s.add_response(&p.id, &answer("O", 0)).unwrap().is_ok());
        assert!(matches!(s.add_response(&p.id, &answer("O", 0)).unwrap(), Err(Refusal::Conflict(_))));
        let mut bad = answer("S", 1);
        bad.confidence = 0;
        assert!(matches!(s.add_response(&p.id, &bad).unwrap(), Err(Refusal::Invalid(_))));
        bad = answer("S", 1);
        bad.answer = "x".repeat(201);
        assert!(matches!(s.add_response(&p.id, &bad).unwrap(), Err(Refusal::Invalid(_))));
        bad = answer("S", 1);
        bad.duration_ms = -1;
        assert!(matches!(s.add_response(&p.id, &bad).unwrap(), Err(Refusal::Invalid(_))));
        assert!(matches!(
            s.add_response("nope", &answer("N", 0)).unwrap(),
            Err(Refusal::UnknownParticipant(_))
        ));
        assert_eq!(s.responses(None).unwrap().len(), 1);
        assert_eq!(s.participant(&p.id).unwrap().unwrap().position, 1);
    }

    #[test]
    fn a_version_1_database_gains_the_conditions_column_and_keeps_its_answers() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v1.db");
        {
            // The schema as version 1 wrote it: participants without `conditions`.
            let c = Connection::open(&path).unwrap();
            c.execute_batch(&SCHEMA.replace("    conditions  TEXT NOT NULL DEFAULT '',\n", "")).unwrap();
            c.execute_batch("PRAGMA user_version = 1").unwrap();
            c.execute(
                "INSERT INTO studies (created_ms, config) VALUES (0, ?1)",
                params![serde_json::to_string(&StudyConfig::paper()).unwrap()],
            )
            .unwrap();
            c.execute("INSERT INTO participants (id, study_id, arrival, sequence, assignment, created_ms) VALUES ('p', 1, 0, 'NOSE', 'rr', 0)", []).unwrap();
            c.execute("INSERT INTO responses (participant_id, position, letter, answer, confidence, duration_ms, created_ms) VALUES ('p', 0, 'N', 'n', 3, 100, 0)", []).unwrap();
        }
        let mut s = Store::open(&path).unwrap();
        let rows = s.responses(None).unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].condition, "");
        let p = s.participant("p").unwrap().unwrap();
        assert!(p.conditions.is_empty());
        let next = s.create_participant().unwrap();
        assert_eq!(next.sequence, "OSEN");
    }

    #[test]
    fn reopened_store_keeps_everything() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        let id = {
            let mut s = Store::open(&path).unwrap();
            let p = s.create_participant().unwrap();
            s.add_response(&p.id, &answer("N", 0)).unwrap().unwrap();
            p.id
        };
        let mut s = Store::open(&path).unwrap();
        assert_eq!(s.participant(&id).unwrap().unwrap().position, 1);
        assert_eq!(s.create_participant().unwrap().sequence, "OSEN");
        assert_eq!(s.studies().unwrap().len(), 1);
    }

    #[test]
    fn flight_logs_make_a_new_study_once() {
        use fls_core::flight_log::{write_flight_csv, FlightRow, Phase};
        let rows: Vec<FlightRow> = (0..100)
            .map(|i| FlightRow {
                led: 1,
                battery_v: 8.0,
                mode: "GUIDED".into(),
                pass: 1,
                ..FlightRow::at(
                    f64::from(i) / 100.0,
                    nalgebra::Point3::new(f64::from(i) / 500.0, 0.0, 0.2),
                    Phase::Trajectory,
                )
                .with_estimate(nalgebra::Point3::origin())
                .with_setpoint(nalgebra::Point3::origin())
            })
            .collect();
        let mut csv = Vec::new();
        write_flight_csv(&rows, &mut csv).unwrap();
        let logs = [("N".to_string(), String::from_utf8(csv).unwrap())].into_iter().collect();
        let dir = tempfile::tempdir().unwrap();
        let mut s = Store::open(&dir.path().join("s.db")).unwrap();
        assert_eq!(s.adopt_flight_logs(&logs).unwrap(), Some(2));
        assert_eq!(s.adopt_flight_logs(&logs).unwrap(), None);
        let (_, c) = s.current_study().unwrap();
        assert!(matches!(c.stimulus_for("N", None), Some(crate::config::Stimulus::FlightLog { .. })));
        assert!(matches!(c.stimulus_for("O", None), Some(crate::config::Stimulus::Trajectory { .. })));
        // Letters the study does not show: a new study of exactly the flown letters.
        let other: std::collections::BTreeMap<String, String> =
            ["A", "B", "N"].iter().map(|l| (l.to_string(), logs["N"].clone())).collect();
        assert_eq!(s.adopt_flight_logs(&other).unwrap(), Some(3));
        let (_, c) = s.current_study().unwrap();
        assert_eq!(c.letters, ["A", "B", "N"]);
        assert_eq!(c.name, "Letters ABN (flown)");
        assert!(crate::design::is_carryover_balanced(&c.sequences), "{:?}", c.sequences);
        assert!(["A", "B", "N"]
            .iter()
            .all(|l| matches!(c.stimulus_for(l, None), Some(crate::config::Stimulus::FlightLog { .. }))));
        c.validate().unwrap();
        assert_eq!(s.adopt_flight_logs(&other).unwrap(), None);
    }

    #[test]
    fn duration_longer_than_the_server_saw_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = Store::open(&dir.path().join("s.db")).unwrap();
        let p = s.create_participant().unwrap();
        s.record_presentation(&p.id, 0).unwrap().unwrap();
        let mut r = answer("N", 0);
        r.duration_ms = 60_000;
        assert!(matches!(s.add_response(&p.id, &r).unwrap(), Err(Refusal::Invalid(_))));
        r.duration_ms = 10;
        assert!(s.add_response(&p.id, &r).unwrap().is_ok());
    }
}
