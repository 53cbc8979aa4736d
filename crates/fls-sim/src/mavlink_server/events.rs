//! The event log of `fls sim serve --out DIR`: `events.jsonl`.

use std::io::Write;
use std::path::PathBuf;

use super::ServerError;

/// The event log: one JSON object a line, `{"t_s": …, "event": …, …}`, flushed per line so a
/// killed server loses nothing.
pub(super) struct EventLog {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
}

impl EventLog {
    pub(super) fn create(path: &std::path::Path) -> Result<Self, ServerError> {
        let file = std::fs::File::create(path)
            .map_err(|source| ServerError::Io { path: path.to_path_buf(), source })?;
        Ok(Self { path: path.to_path_buf(), file: std::io::BufWriter::new(file) })
    }

    pub(super) fn write(
        &mut self,
        t_s: f64,
        event: &str,
        fields: serde_json::Value,
    ) -> Result<(), ServerError> {
        let mut line = serde_json::json!({ "t_s": (t_s * 1000.0).round() / 1000.0, "event": event });
        if let (Some(obj), serde_json::Value::Object(more)) = (line.as_object_mut(), fields) {
            obj.extend(more);
        }
        let io = |source| ServerError::Io { path: self.path.clone(), source };
        writeln!(self.file, "{line}").map_err(io)?;
        self.file.flush().map_err(io)
    }
}
