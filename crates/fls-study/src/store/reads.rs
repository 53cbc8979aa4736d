//! Reading the store for the admin pages and exports: every response (the export schema), every
//! participant, the current study's progress, and uploaded files.

use rusqlite::{params, OptionalExtension};

use super::{now_ms, parse_conditions, ParticipantRecord, Progress, Store};
use crate::analysis::ResponseRow;
use crate::StudyError;

impl Store {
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
