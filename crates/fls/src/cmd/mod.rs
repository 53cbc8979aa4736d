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

/// Parses a colour as every command takes it: `#RRGGBB` (the `#` optional) or `R,G,B` (0–255 each).
pub fn parse_colour(text: &str) -> Result<[u8; 3], String> {
    let bad = || format!("{text:?} is not a colour: use #RRGGBB or R,G,B, e.g. #FFA500 or 255,165,0");
    if text.contains(',') {
        let v: Vec<u8> =
            text.split(',').map(|p| p.trim().parse::<u8>()).collect::<Result<_, _>>().map_err(|_| bad())?;
        return <[u8; 3]>::try_from(v).map_err(|_| bad());
    }
    fls_render::raster::parse_hex_color(&format!("#{}", text.trim_start_matches('#'))).ok_or_else(bad)
}
