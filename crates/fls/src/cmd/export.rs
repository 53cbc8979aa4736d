//! `fls export`: pictures, animations and files for other tools, made by `fls-render` from a
//! trajectory file or a flight log. This file only reads arguments and files and writes results.
//! Every export with an example: docs/design.md §4.

use std::path::{Path, PathBuf};

use anyhow::Result;
use fls_lab::export::{self, LightSource};
use fls_render::blender::{blender_script, BlenderOptions};
use fls_render::exposure::TimedLight;
use fls_render::frames::BakedAnimation;
use fls_render::skyc::{ShowLimits, SkycOptions};
use fls_render::{AnimationOptions, LongExposureOptions};

use crate::exit::bad_input;

// Arguments of `fls export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// What to export.
    #[command(subcommand)]
    pub what: ExportCommand,
}

// The exports.
#[derive(clap::Subcommand, Debug)]
pub enum ExportCommand {
    /// Write a self-contained Blender script (3.4+) that builds the scene: the object "FLS" keyed at
    /// every setpoint (frame k+1 = setpoint k), lit exactly in lit fragments, a faint trail, a
    /// camera and a dark world. Run it with `blender -b --python SCRIPT.py [-- --render OUT.png]`.
    Blender(BlenderArgs),
    /// Write a long-exposure PNG: the LED's trail over one pass on black, lit parts only, with glow.
    LongExposure(LongExposureArgs),
    /// Write an animation of the light moving with its fading trail, at true timing: a GIF, or an
    /// APNG (animated PNG: exact colours and timing) when the output ends in .png or .apng.
    #[command(visible_alias = "animation")]
    Gif(GifArgs),
    /// Write a Skybrush show file (.skyc): takeoff, the passes with the light program, landing;
    /// validated against speed, acceleration and altitude limits first.
    Skyc(SkycArgs),
    /// Write per-frame animation data in the Blender-baked shape {"1": {"pos": [x,y,z], "led": {...}}, ...}.
    Frames(FramesArgs),
    /// Turn per-frame (Blender-baked) animation data into a trajectory file that can be flown.
    Trajectory(FromFramesArgs),
}

/// Where the light's path comes from: a trajectory or a flight log.
#[derive(clap::Args, Debug)]
#[group(required = true, multiple = false)]
pub struct SourceArgs {
    /// A trajectory: reference JSON (as `fls plan` writes) or the trajectory CSV (`.csv`).
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<PathBuf>,
    /// A flight log (`flight.csv` of `fls illuminate` or a real flight).
    #[arg(long, value_name = "FILE")]
    pub flight: Option<PathBuf>,
}

/// Arguments of `fls export blender`.
#[derive(clap::Args, Debug)]
pub struct BlenderArgs {
    /// A trajectory: reference JSON (as `fls plan` writes) or the trajectory CSV (`.csv`). Repeat
    /// it for several FLSs of one timed plan (`fls illuminate --fls K`'s `fls-<i>/trajectory.json`):
    /// one light each, `FLS 1` … `FLS K`, on one clock.
    #[arg(long, value_name = "FILE", conflicts_with = "flight")]
    pub trajectory: Vec<PathBuf>,
    /// A flight log (`flight.csv` of `fls illuminate` or a real flight). Repeat it for several FLSs
    /// of one letter (`<letter>/fls-<i>/flight.csv`, one clock `t_s`).
    #[arg(long, value_name = "FILE")]
    pub flight: Vec<PathBuf>,
    /// Several FLSs: each in its own colour (orange, cyan, magenta, lime) instead of --color.
    #[arg(long)]
    pub colour_per_fls: bool,
    /// The script to write.
    #[arg(short, long, value_name = "SCRIPT.py")]
    pub output: PathBuf,
    /// Frames per second when animating a flight log (a trajectory keeps its own fps).
    #[arg(long, default_value_t = 30.0, value_name = "FPS")]
    pub fps: f64,
    /// The LED's colour, #RRGGBB. Default #FFA500.
    #[arg(long = "led-color", alias = "color", default_value = "#FFA500", value_parser = super::parse_colour, value_name = "#RRGGBB|R,G,B")]
    pub color: [u8; 3],
    /// Emission strength while lit (Blender units). Default 20.
    #[arg(long, default_value_t = 20.0)]
    pub strength: f64,
    /// Leave out the faint trail curve along the lit path.
    #[arg(long)]
    pub no_trail: bool,
}

/// Picture options shared by `long-exposure` and `gif`.
#[derive(clap::Args, Debug)]
pub struct PictureArgs {
    /// Image width, pixels.
    #[arg(long, default_value_t = 480)]
    pub width: u32,
    /// Image height, pixels.
    #[arg(long, default_value_t = 640)]
    pub height: u32,
    /// The LED's colour, #RRGGBB.
    #[arg(long = "led-color", alias = "color", default_value = "#FFA500", value_parser = super::parse_colour, value_name = "#RRGGBB|R,G,B")]
    pub color: [u8; 3],
    /// Background colour, #RRGGBB.
    #[arg(long, default_value = "#000000", value_parser = super::parse_colour, value_name = "#RRGGBB|R,G,B")]
    pub background: [u8; 3],
    /// Width of the trail's bright core, pixels.
    #[arg(long, default_value_t = 4.0)]
    pub core_width: f64,
    /// Full width of the glow around it, pixels (0 or the core width: no glow).
    #[arg(long, default_value_t = 22.0)]
    pub glow_width: f64,
    /// Brightness of the glow, 0..1.
    #[arg(long, default_value_t = 0.5)]
    pub glow_strength: f64,
    /// For a flight log: which pass of the trajectory to show (1-based), or 0 for all passes.
    #[arg(long = "pass", default_value_t = 1, value_name = "N")]
    pub pass: u32,
}

impl PictureArgs {
    fn options(&self) -> LongExposureOptions {
        let picture = LongExposureOptions::picture(
            self.width,
            self.height,
            self.core_width,
            self.glow_width,
            self.glow_strength,
        );
        LongExposureOptions { color: self.color, background: self.background, ..picture }
    }
}

/// Arguments of `fls export long-exposure`.
#[derive(clap::Args, Debug)]
pub struct LongExposureArgs {
    /// A trajectory: reference JSON (as `fls plan` writes) or the trajectory CSV (`.csv`). With
    /// --flight (only together with --led-plan): the trajectory that was flown.
    #[arg(long, value_name = "FILE", required_unless_present = "flight")]
    pub trajectory: Option<PathBuf>,
    /// A flight log (`flight.csv` of `fls illuminate` or a real flight).
    #[arg(long, value_name = "FILE")]
    pub flight: Option<PathBuf>,
    /// The PNG to write.
    #[arg(short, long, value_name = "OUT.png")]
    pub output: PathBuf,
    #[command(flatten)]
    pub picture: PictureArgs,
    /// Draw each lit fragment in its colour and brightness from an LED plan (the JSON of `fls
    /// illuminate --led-plan`; --color is then not used). With --trajectory alone: a preview of the
    /// plan on the trajectory. With --flight, give --trajectory too — the trajectory that was flown:
    /// each row is matched to its fragment by the setpoint it logs, and lit only where its `led` is 1.
    #[arg(long, value_name = "FILE")]
    pub led_plan: Option<PathBuf>,
}

/// Arguments of `fls export gif`.
#[derive(clap::Args, Debug)]
pub struct GifArgs {
    #[command(flatten)]
    pub source: SourceArgs,
    /// The animation to write: OUT.gif, or OUT.png / OUT.apng for an animated PNG.
    #[arg(short, long, value_name = "OUT.gif")]
    pub output: PathBuf,
    #[command(flatten)]
    pub picture: PictureArgs,
    /// Frames per second of the animation (20 and 25 are exact in GIF's centiseconds).
    #[arg(long, default_value_t = 20.0)]
    pub fps: f64,
    /// Time constant of the trail's fading, s (0: only the light itself).
    #[arg(long, default_value_t = 1.5, value_name = "S")]
    pub trail: f64,
}

/// Arguments of `fls export skyc`.
#[derive(clap::Args, Debug)]
pub struct SkycArgs {
    /// The trajectory: reference JSON or trajectory CSV. Repeat it for several FLSs flying one
    /// timed plan (the `fls-<i>/trajectory.json` of `fls illuminate --fls K`): one drone each, all
    /// passes starting together, every pass flying its return (each ends at its own spot).
    #[arg(long, value_name = "FILE", required = true)]
    pub trajectory: Vec<PathBuf>,
    /// The show file to write.
    #[arg(short, long, value_name = "SHOW.skyc")]
    pub output: PathBuf,
    /// Passes of the letter (the last without its return, as the reference flies).
    #[arg(long, default_value_t = 3)]
    pub repeat: u32,
    /// Altitude of the letter's bottom (z = 0), m.
    #[arg(long, default_value_t = 1.0, value_name = "M")]
    pub takeoff_altitude: f64,
    /// The LED's colour in lit fragments, #RRGGBB.
    #[arg(long = "led-color", alias = "color", default_value = "#FFFFFF", value_parser = super::parse_colour, value_name = "#RRGGBB|R,G,B")]
    pub color: [u8; 3],
    /// The show's title (default: the trajectory file's name).
    #[arg(long)]
    pub title: Option<String>,
    /// Maximum horizontal speed, m/s.
    #[arg(long, default_value_t = ShowLimits::default().max_speed_xy_mps, value_name = "MPS")]
    pub max_speed_xy: f64,
    /// Maximum vertical speed, m/s.
    #[arg(long, default_value_t = ShowLimits::default().max_speed_z_mps, value_name = "MPS")]
    pub max_speed_z: f64,
    /// Maximum acceleration, m/s² (default: g·tan 30°, the FLS's lean limit ANGLE_MAX).
    #[arg(long, default_value_t = ShowLimits::default().max_accel_mps2, value_name = "MPS2")]
    pub max_accel: f64,
    /// Maximum altitude, m.
    #[arg(long, default_value_t = ShowLimits::default().max_altitude_m, value_name = "M")]
    pub max_altitude: f64,
    /// Lowest altitude while the letter is lit, m (Skybrush's minNavAltitude).
    #[arg(long, default_value_t = ShowLimits::default().min_flight_altitude_m, value_name = "M")]
    pub min_altitude: f64,
    /// Fewer, longer segments: drop every keyframe that stays within MM millimetres of the straight
    /// segment over it at its time [default: 0, every setpoint a keyframe; 2 with --crazyflie].
    /// Skybrush stores positions to the millimetre, so the drone flies within MM + 1 mm of the plan.
    #[arg(long, value_name = "MM")]
    pub simplify: Option<f64>,
    /// The show is for Crazyflies: every drone's trajectory must fit the Crazyflie's 4 KiB
    /// trajectory memory (refused otherwise, with the size). Without it the limit is Skybrush's
    /// 65,535 bytes per block (ArduPilot's show firmware).
    #[arg(long)]
    pub crazyflie: bool,
}

/// Arguments of `fls export frames`.
#[derive(clap::Args, Debug)]
pub struct FramesArgs {
    /// The trajectory: reference JSON or trajectory CSV.
    #[arg(long, value_name = "FILE")]
    pub trajectory: PathBuf,
    /// The per-frame JSON to write.
    #[arg(short, long, value_name = "FRAMES.json")]
    pub output: PathBuf,
    /// The LED's colour in lit frames, #RRGGBB (written as r, g, b intensities 0..1).
    #[arg(long = "led-color", alias = "color", default_value = "#FFFFFF", value_parser = super::parse_colour, value_name = "#RRGGBB|R,G,B")]
    pub color: [u8; 3],
}

/// Arguments of `fls export trajectory`.
#[derive(clap::Args, Debug)]
pub struct FromFramesArgs {
    /// Per-frame animation data ({"1": {"pos": [x,y,z], "led": {...}}, ...}, letter frame, m).
    #[arg(long, value_name = "FILE")]
    pub frames: PathBuf,
    /// Frames per second of the animation (Blender's scene fps); one setpoint per frame.
    #[arg(long, value_name = "FPS")]
    pub fps: f64,
    /// The trajectory file to write (reference JSON; `.csv` writes the trajectory CSV).
    #[arg(short, long, value_name = "OUT.json")]
    pub output: PathBuf,
}

/// Runs `fls export`.
pub fn run(args: ExportArgs) -> Result<()> {
    match args.what {
        ExportCommand::Blender(a) => run_blender(a),
        ExportCommand::LongExposure(a) => run_long_exposure(a),
        ExportCommand::Gif(a) => run_gif(a),
        ExportCommand::Skyc(a) => run_skyc(a),
        ExportCommand::Frames(a) => run_frames(a),
        ExportCommand::Trajectory(a) => run_from_frames(a),
    }
}

/// The source's light (`fls_lab::export::timed_light`) and the file it came from.
fn timed_light(source: &SourceArgs, pass: u32) -> Result<(TimedLight, PathBuf)> {
    let from = match (&source.trajectory, &source.flight) {
        (Some(path), _) => LightSource::Trajectory(path),
        (None, Some(path)) => LightSource::Flight(path, pass),
        (None, None) => return Err(bad_input("give --trajectory FILE or --flight FILE")),
    };
    Ok((export::timed_light(from)?, from.path().to_path_buf()))
}

fn run_blender(a: BlenderArgs) -> Result<()> {
    export::check_output(&a.output, &["py"])?;
    let mut scene = export::blender_scene(&a.trajectory, &a.flight, a.fps)?;
    if a.colour_per_fls {
        scene.colour_each_fls();
    }
    let opts = BlenderOptions {
        led_color: a.color,
        emission_strength: a.strength,
        trail: !a.no_trail,
        ..BlenderOptions::default()
    };
    let from = a.trajectory.first().or(a.flight.first()).map_or(Path::new(""), PathBuf::as_path);
    let script = blender_script(&scene, &opts).map_err(|e| export::render_error(from, e))?;
    export::write_output(&a.output, script.as_bytes())?;
    let fls = if scene.drones.len() == 1 { String::new() } else { format!(", {} FLSs", scene.drones.len()) };
    println!("wrote {} ({} frames at {} fps{fls})", a.output.display(), scene.frames(), scene.fps);
    Ok(())
}

fn run_long_exposure(a: LongExposureArgs) -> Result<()> {
    export::check_output(&a.output, &["png"])?;
    if let Some(plan_path) = &a.led_plan {
        return run_long_exposure_led(&a, plan_path);
    }
    if a.trajectory.is_some() && a.flight.is_some() {
        return Err(bad_input(
            "give --trajectory FILE or --flight FILE (both together only with --led-plan, which needs the trajectory flown)",
        ));
    }
    let source = SourceArgs { trajectory: a.trajectory.clone(), flight: a.flight.clone() };
    let (timed, from) = timed_light(&source, a.picture.pass)?;
    let light: Vec<_> = timed.iter().map(|(_, p, on)| (*p, *on)).collect();
    let png = fls_render::long_exposure_png(&light, &a.picture.options())
        .map_err(|e| export::render_error(&from, e))?;
    export::write_output(&a.output, &png)?;
    println!("wrote {}", a.output.display());
    Ok(())
}

/// `fls export long-exposure --led-plan`: every sample in the colour and brightness its fragment
/// shows under the plan.
fn run_long_exposure_led(a: &LongExposureArgs, plan_path: &Path) -> Result<()> {
    let Some(traj_path) = &a.trajectory else {
        return Err(bad_input(
            "--led-plan needs --trajectory FILE (with --flight: the trajectory that was flown, to know each row's fragment)",
        ));
    };
    let options = crate::cmd::sim_options::LedOptions::from_plan_file(plan_path.to_path_buf());
    let flight = a.flight.as_deref().map(|f| (f, a.picture.pass));
    let light = export::styled_light(traj_path, flight, &options.plan()?, &options.plan_name())?;
    let from = a.flight.as_deref().unwrap_or(traj_path);
    let png = fls_render::exposure::long_exposure_led_png(&light, &a.picture.options())
        .map_err(|e| export::render_error(from, e))?;
    export::write_output(&a.output, &png)?;
    println!("wrote {}", a.output.display());
    Ok(())
}

fn run_gif(a: GifArgs) -> Result<()> {
    export::check_output(&a.output, &["gif", "png", "apng"])?;
    let (timed, from) = timed_light(&a.source, a.picture.pass)?;
    let opts = AnimationOptions {
        exposure: a.picture.options(),
        fps: a.fps,
        trail_s: a.trail,
        show_dark_head: true,
    };
    let bytes = export::animation(&timed, &opts, &a.output, &from)?;
    export::write_output(&a.output, &bytes)?;
    println!("wrote {}", a.output.display());
    Ok(())
}

fn run_skyc(a: SkycArgs) -> Result<()> {
    export::check_output(&a.output, &["skyc"])?;
    let limits = ShowLimits {
        max_speed_xy_mps: a.max_speed_xy,
        max_speed_z_mps: a.max_speed_z,
        max_accel_mps2: a.max_accel,
        max_altitude_m: a.max_altitude,
        min_flight_altitude_m: a.min_altitude,
        crazyflie: a.crazyflie,
    };
    let opts = SkycOptions {
        simplify_tolerance_m: a.simplify.unwrap_or(if a.crazyflie { 2.0 } else { 0.0 }) / 1000.0,
        repeat: a.repeat,
        takeoff_altitude_m: a.takeoff_altitude,
        led_color: a.color,
        limits,
        ..SkycOptions::default()
    };
    let (bytes, stats, drones) = export::skyc(&a.trajectory, a.title.clone(), opts)?;
    export::write_output(&a.output, &bytes)?;
    print!("{}", stats.describe(&a.output.display().to_string(), drones, a.crazyflie));
    Ok(())
}

fn run_frames(a: FramesArgs) -> Result<()> {
    export::check_output(&a.output, &["json"])?;
    let trajectory = fls_lab::files::read_trajectory(&a.trajectory)?;
    let baked = BakedAnimation::from_trajectory(&trajectory, a.color);
    export::write_output(&a.output, baked.to_json().as_bytes())?;
    println!("wrote {} ({} frames)", a.output.display(), baked.frames.len());
    Ok(())
}

fn run_from_frames(a: FromFramesArgs) -> Result<()> {
    export::check_output(&a.output, &["json", "csv"])?;
    let (trajectory, bytes) = export::trajectory_from_frames(&a.frames, a.fps, &a.output)?;
    export::write_output(&a.output, &bytes)?;
    println!(
        "wrote {} ({} setpoints in {} fragments)",
        a.output.display(),
        trajectory.setpoint_count(),
        trajectory.fragments.len()
    );
    Ok(())
}
