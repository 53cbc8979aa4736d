//! One module per subcommand: its clap arguments and a `run` function.

pub mod export;
pub mod figures;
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

/// Reads a flight log given as `--flight` (our `flight.csv`); an empty log is bad input.
pub fn read_flight(path: &std::path::Path) -> anyhow::Result<Vec<fls_core::flight_log::FlightRow>> {
    use crate::exit::bad_input;
    if !path.is_file() {
        return Err(bad_input(format!("--flight {}: no such file", path.display())));
    }
    let file =
        std::fs::File::open(path).map_err(|e| bad_input(format!("--flight {}: {e}", path.display())))?;
    let rows =
        fls_core::flight_log::read_flight_csv(std::io::BufReader::new(file), &path.display().to_string())?;
    if rows.is_empty() {
        return Err(bad_input(format!(
            "--flight {}: the log has no rows (expected flight.csv with a header t_s,x_m,y_m,z_m,...)",
            path.display()
        )));
    }
    Ok(rows)
}

/// A new folder `<root>/<prefix><UTC timestamp>`, or `…-2`, `…-3`, … when that exists: each run
/// gets its own folder, even two started in the same second (the folder is created here,
/// atomically, so two processes never both take one name).
pub fn new_run_folder(root: &std::path::Path, prefix: &str) -> anyhow::Result<std::path::PathBuf> {
    use anyhow::Context;
    std::fs::create_dir_all(root).with_context(|| format!("creating {}", root.display()))?;
    let stamp = format!("{prefix}{}", chrono::Utc::now().format("%Y%m%dT%H%M%SZ"));
    for n in 1..10_000 {
        let dir = if n == 1 { root.join(&stamp) } else { root.join(format!("{stamp}-{n}")) };
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e).with_context(|| format!("creating the output folder {}", dir.display())),
        }
    }
    anyhow::bail!("{}: 10 000 runs in one second; name the output folder", root.display())
}

/// Writes `bytes` to `path` through a temporary file in the same folder, so a reader never sees a
/// half-written file.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    use anyhow::Context;
    let tmp =
        path.with_extension(format!("{}.tmp", path.extension().and_then(|e| e.to_str()).unwrap_or("out")));
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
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
