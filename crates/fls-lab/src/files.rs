//! Run folders and atomic writes (fls-core's), reading a `--trajectory` file and a `--flight` log.

use std::path::Path;

use crate::error::{LabError, Result, StepContext};

pub use fls_core::files::{new_run_folder, write_atomic};

/// The folder a drawing's files go in, named after it: letters, digits, `-`, `_` and `.` kept,
/// anything else (a space, a `/` of a text or shape name) `_`, so a name never leaves the run
/// folder or needs quoting.
pub fn folder_name(name: &str) -> String {
    let kept: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect();
    match kept.as_str() {
        "" | "." | ".." => format!("_{kept}"),
        _ => kept,
    }
}

/// The refusal of an input file `flag PATH` that cannot be read: `--params x.params: cannot read
/// the file: No such file or directory` (the reason without the path, which the flag's text has).
pub fn cannot_read(flag: &str, path: &Path, e: fls_core::CoreError) -> LabError {
    let reason = match e {
        fls_core::CoreError::Io { source, .. } => source.to_string(),
        fls_core::CoreError::Input { problem, .. } => problem,
        other => other.to_string(),
    };
    LabError::BadInput(format!("{flag} {}: cannot read the file: {reason}", path.display()))
}

/// Reads a flight log given as `--flight` (our `flight.csv`); a missing, unreadable or empty log
/// is bad input naming the flag and the file.
pub fn read_flight(path: &Path) -> Result<Vec<fls_core::flight_log::FlightRow>> {
    if !path.is_file() {
        return Err(LabError::BadInput(format!("--flight {}: no such file", path.display())));
    }
    let bytes = fls_core::files::read_input(path).map_err(|e| cannot_read("--flight", path, e))?;
    let rows = fls_core::flight_log::read_flight_csv(bytes.as_slice(), &path.display().to_string())?;
    if rows.is_empty() {
        return Err(LabError::BadInput(format!(
            "--flight {}: the log has no rows (expected flight.csv with a header t_s,x_m,y_m,z_m,...)",
            path.display()
        )));
    }
    Ok(rows)
}

/// Reads a trajectory file given as `--trajectory` (the trajectory CSV by extension, else the
/// reference JSON: `Trajectory::read_file`); a missing file is bad input naming the flag.
pub fn read_trajectory(path: &Path) -> Result<fls_core::Trajectory> {
    if !path.is_file() {
        return Err(LabError::BadInput(format!("--trajectory {}: no such file", path.display())));
    }
    fls_core::Trajectory::read_file(path).step(|| format!("reading --trajectory {}", path.display()))
}

/// The autopilot parameters of `--params FILE`, or the built-in FLS v5.3 file; an unreadable or
/// malformed file is bad input naming the flag and the file.
pub fn read_params(path: Option<&Path>) -> Result<fls_core::params::Params> {
    let Some(path) = path else { return Ok(fls_core::params::Params::fls_default()) };
    let text = fls_core::files::read_input_string(path).map_err(|e| cannot_read("--params", path, e))?;
    fls_core::params::Params::parse(&text)
        .map_err(|e| LabError::BadInput(format!("--params {}: {e}", path.display())))
}

/// How an LED plan was given, for messages: `--led-plan FILE` or `--led-color/--led-brightness`.
pub fn led_plan_source(plan_file: Option<&Path>) -> String {
    match plan_file {
        Some(path) => format!("--led-plan {}", path.display()),
        None => "--led-color/--led-brightness".to_string(),
    }
}

/// `plan` applied to the trajectory called `name` (a letter or a file), before anything flies: an
/// override naming a fragment the trajectory does not have, or one that is not lit, is bad input
/// naming how the plan was given (`source`, [`led_plan_source`]) and the trajectory.
pub fn resolve_led_plan(
    plan: &fls_offboard::led::LedPlan,
    source: &str,
    name: &str,
    trajectory: &fls_core::Trajectory,
) -> Result<fls_offboard::led::ResolvedLedPlan> {
    plan.resolve(trajectory).map_err(|e| LabError::BadInput(format!("{source}: {name}: {e}")))
}

/// The LED plan of `--led-plan FILE` (when given) with the default style of `--led-color R,G,B`
/// and `--led-brightness B` (`fls_offboard::led_plan_file::combine`), checked as far as it can be
/// without a trajectory; every refusal is bad input naming the flag or file.
pub fn read_led_plan(
    plan_file: Option<&Path>,
    led_color: Option<&str>,
    led_brightness: Option<f32>,
) -> Result<fls_offboard::led::LedPlan> {
    let text = match plan_file {
        Some(path) => {
            Some(fls_core::files::read_input_string(path).map_err(|e| cannot_read("--led-plan", path, e))?)
        }
        None => None,
    };
    let rgb = led_color
        .map(|c| {
            fls_render::raster::parse_colour(c).map_err(|e| LabError::BadInput(format!("--led-color: {e}")))
        })
        .transpose()?;
    fls_offboard::led_plan_file::combine(text.as_deref(), &led_plan_source(plan_file), rgb, led_brightness)
        .map_err(|e| LabError::BadInput(e.0))
}

/// Creates `dir` and its parents.
pub(crate) fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).step(|| format!("creating {}", dir.display()))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn params_come_from_the_file_or_are_the_built_in_ones() {
        assert_eq!(read_params(None).unwrap(), fls_core::params::Params::fls_default());
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("none.params");
        let err = read_params(Some(&missing)).unwrap_err();
        assert!(err.is_bad_input());
        assert!(err
            .to_string()
            .starts_with(&format!("--params {}: cannot read the file: ", missing.display())));
    }

    #[test]
    fn an_led_plan_from_flags_names_the_flag_it_refuses() {
        assert_eq!(led_plan_source(None), "--led-color/--led-brightness");
        assert_eq!(led_plan_source(Some(Path::new("c.json"))), "--led-plan c.json");
        assert!(read_led_plan(None, Some("#FF0000"), Some(0.5)).is_ok());
        let err = read_led_plan(None, Some("red"), None).unwrap_err();
        assert!(err.is_bad_input() && err.to_string().starts_with("--led-color: "), "{err}");
        let err = read_led_plan(Some(Path::new("/nonexistent/c.json")), None, None).unwrap_err();
        assert!(
            err.to_string().starts_with("--led-plan /nonexistent/c.json: cannot read the file: "),
            "{err}"
        );
        let err = read_led_plan(None, None, Some(2.0)).unwrap_err();
        assert_eq!(err.to_string(), "--led-brightness 2: must be between 0 and 1");
        assert!(err.is_bad_input());
    }
}
