//! `fls export` as a library: each export reads its source files (a trajectory, a flight log, an
//! LED plan, baked frames), renders with `fls-render` and gives the output's bytes; outputs are
//! refused unless their extension is one the export writes. Errors name the flags the values came
//! from (`--trajectory`, `--flight`, `-o`, `--width`, …), as the rest of `fls-lab` does.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use fls_core::flight_log::FlightRow;
use fls_core::vehicle::LedCommand;
use fls_core::Trajectory;
use fls_offboard::led::LedPlan;
use fls_render::blender::BlenderScene;
use fls_render::exposure::{flight_light_timed, trajectory_light_timed, TimedLight};
use fls_render::frames::BakedAnimation;
use fls_render::led_light::{flight_light_styled, trajectory_light_styled};
use fls_render::skyc::{show_from_fleet, show_from_trajectory, write_skyc, ShowStats, SkycOptions};
use fls_render::{AnimationOptions, RenderError};
use nalgebra::Point3;

use crate::error::{LabError, Result};
use crate::files::{read_flight, read_trajectory};

/// The option fields of `fls-render` and the flags of `fls export` that set them.
const FLAGS: [(&str, &str); 13] = [
    ("width_px", "--width"),
    ("height_px", "--height"),
    ("core_width_px", "--core-width"),
    ("glow_width_px", "--glow-width"),
    ("glow_strength", "--glow-strength"),
    ("trail_s", "--trail"),
    ("max_speed_xy_mps", "--max-speed-xy"),
    ("max_speed_z_mps", "--max-speed-z"),
    ("max_accel_mps2", "--max-accel"),
    ("max_altitude_m", "--max-altitude"),
    ("min_flight_altitude_m", "--min-altitude"),
    ("takeoff_altitude_m", "--takeoff-altitude"),
    ("simplify_tolerance_m", "--simplify (in m)"),
];

/// A render error in the words of `fls export`: its option fields named by their flags, prefixed
/// with the file it concerns; bad input when it is about the input.
pub fn render_error(file: &Path, err: RenderError) -> LabError {
    let mut message = err.to_string();
    for (field, flag) in FLAGS {
        message = replace_word(&message, field, flag);
    }
    let path = file.display().to_string();
    let message = if message.contains(&path) { message } else { format!("{path}: {message}") };
    if err.is_bad_input() {
        LabError::BadInput(message)
    } else {
        LabError::Failed(message)
    }
}

/// `text` with every `word` that stands alone (not inside a longer name: `width_px` is not
/// replaced in `core_width_px`) replaced by `with`.
fn replace_word(text: &str, word: &str, with: &str) -> String {
    let in_name = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(word) {
        let (before, after) = (&rest[..at], &rest[at + word.len()..]);
        let whole = !in_name(before.chars().next_back()) && !in_name(after.chars().next());
        out.push_str(before);
        out.push_str(if whole { with } else { word });
        rest = after;
    }
    out.push_str(rest);
    out
}

/// Refuses an output name whose extension is not one of `allowed` (`-o x.jpg` for a PNG), instead
/// of writing another format under it.
pub fn check_output(path: &Path, allowed: &[&str]) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext {
        Some(e) if allowed.contains(&e.as_str()) => Ok(()),
        other => Err(LabError::BadInput(format!(
            "-o {}: this export writes {}; got {}",
            path.display(),
            allowed.iter().map(|a| format!(".{a}")).collect::<Vec<_>>().join(" or "),
            other.map_or("no extension".to_string(), |e| format!(".{e}"))
        ))),
    }
}

/// Writes an export's output, creating its folder.
pub fn write_output(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::files::create_dir(dir)?;
    }
    std::fs::write(path, bytes).map_err(|e| LabError::Failed(format!("writing {}: {e}", path.display())))
}

/// A title from a file's name (`E.json` → `E`).
pub fn title_of(path: &Path) -> String {
    path.file_stem().map_or_else(|| "FLS".to_string(), |s| s.to_string_lossy().into_owned())
}

/// Where a light's path comes from.
#[derive(Debug, Clone, Copy)]
pub enum LightSource<'a> {
    /// A trajectory file (`--trajectory`).
    Trajectory(&'a Path),
    /// A flight log (`--flight`) and the pass to show (1-based; 0: every pass).
    Flight(&'a Path, u32),
}

impl LightSource<'_> {
    /// The file the light comes from.
    pub fn path(&self) -> &Path {
        match self {
            LightSource::Trajectory(p) | LightSource::Flight(p, _) => p,
        }
    }
}

/// The source's light samples `(t_s, position, led_on)`; a flight with no trajectory-phase rows in
/// the pass asked for is bad input.
pub fn timed_light(source: LightSource<'_>) -> Result<TimedLight> {
    match source {
        LightSource::Trajectory(path) => Ok(trajectory_light_timed(&read_trajectory(path)?)),
        LightSource::Flight(path, pass) => {
            let light = flight_light_timed(&read_flight(path)?, (pass != 0).then_some(pass));
            if light.is_empty() {
                let which = if pass == 0 { "any pass".to_string() } else { format!("pass {pass}") };
                return Err(LabError::BadInput(format!(
                    "--flight {}: no rows with phase `trajectory` in {which} (use --pass 0 for all passes)",
                    path.display()
                )));
            }
            Ok(light)
        }
    }
}

/// The light of `trajectory` (or, with `flight`, of that flight of it) in each lit fragment's
/// colour and brightness under `plan` (`plan_name` says how it was given, for messages).
pub fn styled_light(
    trajectory_path: &Path,
    flight: Option<(&Path, u32)>,
    plan: &LedPlan,
    plan_name: &str,
) -> Result<Vec<(Point3<f64>, LedCommand)>> {
    let trajectory = read_trajectory(trajectory_path)?;
    let name = trajectory_path.display().to_string();
    let resolved = crate::files::resolve_led_plan(plan, plan_name, &name, &trajectory)?;
    let style = |fragment: Option<usize>| {
        fragment
            .and_then(|f| resolved.by_fragment.get(f).copied().flatten())
            .map_or(LedCommand::OFF, |s| s.command())
    };
    let Some((flight_path, pass)) = flight else {
        return Ok(trajectory_light_styled(&trajectory, &style));
    };
    let rows = read_flight(flight_path)?;
    flight_light_styled(&rows, &trajectory, &style, pass).map_err(|e| match e {
        RenderError::NotThisTrajectory { matched, in_trajectory } => LabError::BadInput(format!(
            "--flight {}: only {matched} of its {in_trajectory} rows in phase `trajectory` log a setpoint of --trajectory {} (is it the trajectory that was flown?)",
            flight_path.display(),
            trajectory_path.display()
        )),
        other => LabError::BadInput(format!("--flight {}: {other} (use --pass 0 for all passes)", flight_path.display())),
    })
}

/// An animation of `light` (from the file `source`) as the output's extension asks: an APNG for
/// `.png` / `.apng`, else a GIF.
pub fn animation(
    light: &TimedLight,
    opts: &AnimationOptions,
    output: &Path,
    source: &Path,
) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    let apng =
        output.extension().is_some_and(|e| e.eq_ignore_ascii_case("png") || e.eq_ignore_ascii_case("apng"));
    let written = if apng {
        fls_render::animation::write_apng(light, opts, &mut bytes)
    } else {
        fls_render::animation::write_gif(light, opts, &mut bytes)
    };
    written.map(|()| bytes).map_err(|e| render_error(source, e))
}

/// The Blender scene of several trajectory files (one FLS each, on one clock) or several flight
/// logs (`fps` frames per second), titled by the first file.
pub fn blender_scene(trajectories: &[PathBuf], flights: &[PathBuf], fps: f64) -> Result<BlenderScene> {
    match (trajectories, flights) {
        ([], []) => Err(LabError::bad_input("give --trajectory FILE or --flight FILE")),
        (paths, []) => {
            let read: Vec<Trajectory> = paths.iter().map(|p| read_trajectory(p)).collect::<Result<_>>()?;
            BlenderScene::from_trajectories(&read, &title_of(&paths[0]))
                .map_err(|e| render_error(&paths[0], e))
        }
        (_, paths) => {
            let logs: Vec<Vec<FlightRow>> = paths.iter().map(|p| read_flight(p)).collect::<Result<_>>()?;
            BlenderScene::from_flights(&logs, fps, &title_of(&paths[0]))
                .map_err(|e| render_error(&paths[0], e))
        }
    }
}

/// A Skybrush show of the trajectory files (one drone; several fly one timed plan, every pass with
/// its return), validated against `opts.limits`: the `.skyc` file's bytes, what the show reaches
/// and how many drones it has. `opts.sources` become the files' names, the title `title` or else
/// the first file's name.
pub fn skyc(
    paths: &[PathBuf],
    title: Option<String>,
    mut opts: SkycOptions,
) -> Result<(Vec<u8>, ShowStats, usize)> {
    let Some(first) = paths.first() else {
        return Err(LabError::bad_input("give --trajectory FILE"));
    };
    let trajectories: Vec<Trajectory> = paths.iter().map(|p| read_trajectory(p)).collect::<Result<_>>()?;
    opts.title = title.unwrap_or_else(|| title_of(first));
    opts.sources = paths
        .iter()
        .map(|t| t.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()))
        .collect();
    opts.last_pass_return = trajectories.len() > 1;
    let built = if trajectories.len() == 1 {
        show_from_trajectory(&trajectories[0], &opts)
    } else {
        show_from_fleet(&trajectories, &opts)
    };
    let (show, _) = built.map_err(|e| render_error(first, e))?;
    let mut buf = Cursor::new(Vec::new());
    let stats = write_skyc(&show, &opts.limits, &mut buf).map_err(|e| render_error(first, e))?;
    Ok((buf.into_inner(), stats, show.drones.len()))
}

/// A trajectory from per-frame (Blender-baked) animation data at `fps`, encoded as the output's
/// extension asks: the trajectory CSV for `.csv`, else the reference JSON.
pub fn trajectory_from_frames(frames: &Path, fps: f64, output: &Path) -> Result<(Trajectory, Vec<u8>)> {
    let what = frames.display().to_string();
    let text = fls_core::files::read_input_string(frames)
        .map_err(|e| crate::files::cannot_read("--frames", frames, e))?;
    let baked = BakedAnimation::from_json(&text, &what).map_err(|e| render_error(frames, e))?;
    let trajectory = baked.to_trajectory(fps, &what).map_err(|e| render_error(frames, e))?;
    let mut bytes = Vec::new();
    if output.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
        trajectory.write_csv(&mut bytes)?;
    } else {
        trajectory.write_reference_json(&mut bytes)?;
    }
    Ok((trajectory, bytes))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn n_file(dir: &Path) -> PathBuf {
        let request = crate::PlanRequest::default();
        let shapes = request.shapes("N").unwrap();
        let plans = request.plan(&shapes, false).unwrap();
        let path = dir.join("N.json");
        let mut bytes = Vec::new();
        plans[0].trajectory.write_reference_json(&mut bytes).unwrap();
        std::fs::write(&path, bytes).unwrap();
        path
    }

    #[test]
    fn outputs_follow_their_extension_or_are_refused() {
        assert!(check_output(Path::new("a/E.PNG"), &["png"]).is_ok());
        let err = check_output(Path::new("E.jpg"), &["gif", "png"]).unwrap_err();
        assert!(err.is_bad_input());
        assert_eq!(err.to_string(), "-o E.jpg: this export writes .gif or .png; got .jpg");
        assert!(check_output(Path::new("E"), &["py"]).unwrap_err().to_string().ends_with("got no extension"));
    }

    #[test]
    fn render_errors_name_the_flag_and_the_file() {
        let err = render_error(
            Path::new("E.json"),
            RenderError::invalid("width_px", 0, "must be between 16 and 8192"),
        );
        assert!(err.is_bad_input());
        assert_eq!(err.to_string(), "E.json: --width = 0: must be between 16 and 8192");
        assert!(!render_error(Path::new("E.json"), RenderError::NoFonts).is_bad_input());
        // A field whose name ends in another's is named by its own flag, not by a half-replaced one.
        let err = render_error(
            Path::new("E.json"),
            RenderError::invalid(
                "glow_width_px",
                900,
                "must be at least core_width_px and at most 400 pixels",
            ),
        );
        assert_eq!(
            err.to_string(),
            "E.json: --glow-width = 900: must be at least --core-width and at most 400 pixels"
        );
    }

    #[test]
    fn write_output_creates_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("deep/er/x.bin");
        write_output(&path, b"abc").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"abc");
    }

    #[test]
    fn a_skyc_show_takes_its_title_and_sources_from_the_files() {
        let dir = tempfile::tempdir().unwrap();
        let n = n_file(dir.path());
        let (bytes, stats, drones) = skyc(std::slice::from_ref(&n), None, SkycOptions::default()).unwrap();
        assert_eq!(drones, 1);
        assert!(stats.duration_s > 5.0);
        let show = fls_render::skyc::read_skyc(Cursor::new(bytes), "N.skyc").unwrap();
        assert_eq!(show.title.as_deref(), Some("N"));
        assert_eq!(show.sources, vec!["N.json".to_string()]);
        let err = skyc(&[n], Some("x".into()), SkycOptions { repeat: 0, ..Default::default() }).unwrap_err();
        assert!(err.is_bad_input());
        assert!(err.to_string().contains("N.json"), "{err}");
    }

    #[test]
    fn a_flight_light_of_an_empty_pass_is_refused_naming_the_pass() {
        let dir = tempfile::tempdir().unwrap();
        let n = n_file(dir.path());
        assert!(timed_light(LightSource::Trajectory(&n)).unwrap().len() > 100);
        let trajectory = read_trajectory(&n).unwrap();
        let rows: Vec<FlightRow> = trajectory
            .setpoints()
            .map(|sp| FlightRow {
                pass: 1,
                led: u8::from(sp.state.is_lit()),
                ..FlightRow::at(sp.t_s, sp.position, fls_core::flight_log::Phase::Trajectory)
            })
            .collect();
        let log = dir.path().join("flight.csv");
        let mut csv = Vec::new();
        fls_core::flight_log::write_flight_csv(&rows, &mut csv).unwrap();
        std::fs::write(&log, csv).unwrap();
        assert_eq!(timed_light(LightSource::Flight(&log, 1)).unwrap().len(), rows.len());
        assert_eq!(timed_light(LightSource::Flight(&log, 0)).unwrap().len(), rows.len());
        let err = timed_light(LightSource::Flight(&log, 9)).unwrap_err();
        assert!(err.is_bad_input());
        assert!(err.to_string().contains("in pass 9 (use --pass 0"), "{err}");
    }

    #[test]
    fn frames_become_a_trajectory_in_the_output_format() {
        let dir = tempfile::tempdir().unwrap();
        let n = read_trajectory(&n_file(dir.path())).unwrap();
        let frames = dir.path().join("f.json");
        std::fs::write(&frames, BakedAnimation::from_trajectory(&n, [255, 255, 255]).to_json()).unwrap();
        let (t, csv) = trajectory_from_frames(&frames, 30.0, Path::new("x.CSV")).unwrap();
        assert!(csv.starts_with(b"t_s,x_m"));
        assert_eq!(t.setpoint_count(), n.setpoint_count());
        let (_, json) = trajectory_from_frames(&frames, 30.0, Path::new("x.json")).unwrap();
        assert_eq!(json[0], b'{');
        let err =
            trajectory_from_frames(&dir.path().join("none.json"), 30.0, Path::new("x.json")).unwrap_err();
        assert!(err.is_bad_input() && err.to_string().starts_with("--frames "), "{err}");
    }
}
