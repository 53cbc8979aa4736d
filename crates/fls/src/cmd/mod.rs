//! One module per subcommand: its clap arguments and a `run` function.

pub mod export;
pub mod fleet;
pub mod fly;
pub mod illuminate;
pub mod legibility;
pub mod letters;
pub mod localize;
pub mod metric;
pub mod plan;
pub mod sim;
pub mod sim_options;
pub mod study;

/// Reads a trajectory file given as `--trajectory` (the trajectory CSV by extension, else the
/// reference JSON: `Trajectory::read_file`).
pub fn read_trajectory(path: &std::path::Path) -> anyhow::Result<fls_core::Trajectory> {
    use anyhow::Context;
    if !path.is_file() {
        return Err(crate::exit::bad_input(format!("--trajectory {}: no such file", path.display())));
    }
    fls_core::Trajectory::read_file(path).with_context(|| format!("reading --trajectory {}", path.display()))
}

/// Reads a flight log given as `--flight` (`fls_lab::files::read_flight`).
pub fn read_flight(path: &std::path::Path) -> anyhow::Result<Vec<fls_core::flight_log::FlightRow>> {
    Ok(fls_lab::files::read_flight(path)?)
}

pub use fls_render::raster::parse_colour;
