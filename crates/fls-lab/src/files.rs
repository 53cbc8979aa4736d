//! Run folders and atomic writes (fls-core's), reading a `--trajectory` file and a `--flight` log.

use std::path::Path;

use crate::error::{LabError, Result, StepContext};

pub use fls_core::files::{new_run_folder, write_atomic};

/// Reads a flight log given as `--flight` (our `flight.csv`); a missing, unreadable or empty log
/// is bad input naming the flag and the file.
pub fn read_flight(path: &Path) -> Result<Vec<fls_core::flight_log::FlightRow>> {
    if !path.is_file() {
        return Err(LabError::BadInput(format!("--flight {}: no such file", path.display())));
    }
    let file = std::fs::File::open(path)
        .map_err(|e| LabError::BadInput(format!("--flight {}: {e}", path.display())))?;
    let rows =
        fls_core::flight_log::read_flight_csv(std::io::BufReader::new(file), &path.display().to_string())?;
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

/// Creates `dir` and its parents.
pub(crate) fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).step(|| format!("creating {}", dir.display()))
}
