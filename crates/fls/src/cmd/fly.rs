//! `fls fly`: the offboard controller — the reference flight procedure (DESIGN §5) over MAVLink to
//! ArduCopter or `fls sim serve`, with the same mission runner as `fls illuminate`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use fls_core::params::MotionLimits;
use fls_core::Trajectory;
use fls_offboard::budget::{LinkNeeds, LinkPlan};
use fls_offboard::camera_source::CameraSource;
use fls_offboard::flight_record::LogFolder;
use fls_offboard::link::Address;
use fls_offboard::sortie::{Craft, Progress, Sortie};
use fls_offboard::sources::{LedSpec, PositionSpec};
use fls_offboard::tracking::Levers;
use fls_offboard::MissionConfig;
use fls_vision::CameraConfig;

use crate::cmd::sim_options::{check_feasible, LedOptions, VolumeArgs};
use crate::exit::bad_input;

mod fleet;

// Arguments of `fls fly`.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  fls fly --connect serial:/dev/ttyAMA0:115200 --trajectory N.json         # the FLS (SERIAL1_BAUD 115)\n  fls fly --connect tcp:127.0.0.1:5760 --trajectory E/fls-1/trajectory.json --position-source shm:/dev/shm/fls1 \\\n          --connect tcp:127.0.0.1:5770 --trajectory E/fls-2/trajectory.json --position-source shm:/dev/shm/fls2 -o runs/E2   # two FLSs, one letter\n  fls fly --connect tcp:127.0.0.1:5760 --trajectory N.json -o runs/fly   # fls sim serve or SITL\n  fls fly --connect tcp:127.0.0.1:5760 --trajectory N.json --dry-run\n  fls fly --connect serial:/dev/ttyAMA0:115200 --trajectory N.json --position-source camera --camera-config CAM.json   # our localizer on the drone's camera (--features v4l2)"
)]
pub struct FlyArgs {
    /// The flight controller: serial:DEVICE:BAUD, udpin:HOST:PORT, udpout:HOST:PORT or tcp:HOST:PORT.
    /// Repeat it (with one --trajectory each, in the same order) to fly several FLSs together: the
    /// `fls-<i>/trajectory.json` files of `fls illuminate --fls K`, each vehicle standing below its
    /// trajectory's start (--dry-run prints where); they start their first pass together.
    #[arg(long, value_name = "ADDRESS", required = true)]
    connect: Vec<String>,
    /// Tracking levers of the fls pipeline (docs/notes/accuracy.md), or `none` (the paper's mission).
    #[arg(long, value_name = "LIST", default_value = "none", long_help = format!(
        "Tracking levers of the fls pipeline (docs/notes/accuracy.md): {}. `none` flies the paper's mission. \
         The acceleration feed-forward comes with the trajectory file (`fls plan` writes it for the exact profile).",
        Levers::help(true)
    ))]
    levers: String,
    /// The trajectory: reference JSON (DESIGN §3), or the trajectory CSV (`.csv`, `fls plan --format
    /// csv`).
    #[arg(long, value_name = "FILE", required = true)]
    trajectory: Vec<PathBuf>,
    /// Passes over the trajectory; the last skips its return segment.
    #[arg(long, default_value_t = 3, value_name = "N")]
    repeat: u32,
    #[command(flatten)]
    volume: VolumeArgs,
    /// Where position estimates come from (forwarded as the link budget chooses, DESIGN §5): the
    /// localizer's record (shm: /dev/shm/pos_shared_mem, or shm:PATH), the camera (our localizer on
    /// live frames with the FC's attitude as prior; --camera-config, `--features v4l2`; the marker
    /// must stay in view), or none (the FC has its own). Several vehicles: one per --connect, or `none`.
    #[arg(long, default_value = "shm", value_name = "shm[:PATH]|camera|none")]
    position_source: Vec<String>,
    /// Camera config for --position-source camera (camera_matrix, dist_coeffs, marker_points;
    /// DESIGN §3), calibrated at --camera-width × --camera-height.
    #[arg(long, value_name = "CAM.json")]
    camera_config: Option<PathBuf>,
    /// V4L2 device for --position-source camera.
    #[arg(long, default_value = "/dev/video0", value_name = "/dev/videoN")]
    camera_device: PathBuf,
    /// Image width requested from the camera, pixels.
    #[arg(long, default_value_t = 640, value_name = "PX")]
    camera_width: u32,
    /// Image height requested from the camera, pixels.
    #[arg(long, default_value_t = 480, value_name = "PX")]
    camera_height: u32,
    /// Frame rate requested from the camera, Hz.
    #[arg(long, default_value_t = 120.0, value_name = "HZ")]
    camera_fps: f64,
    /// Folder for flight.csv, summary.json and mavlink.tlog (every frame sent and received)
    /// [default: a new runs/fly-<UTC timestamp>; nothing is left there when the connection fails].
    /// (`--log` is an old spelling of it.)
    #[arg(short = 'o', long = "output", alias = "log", value_name = "DIR")]
    log: Option<PathBuf>,
    /// Check the trajectory and print the plan; do not connect.
    #[arg(long)]
    dry_run: bool,
    /// The light: `log` (record the commands only) or `spi:DEVICE:N` (a WS2812 strip of N LEDs on a
    /// Linux SPI device, e.g. spi:/dev/spidev0.0:8; needs the `spidev` cargo feature).
    #[arg(long, default_value = "log", value_name = "log|spi:DEVICE:N")]
    led: String,
    #[command(flatten)]
    led_style: LedOptions,
    #[command(flatten)]
    separation: crate::cmd::fleet::SeparationArgs,
    /// The flight's own geofence: the box of the trajectory, the hover point and the column down to
    /// the takeoff spot, grown by this margin, m; a position estimate outside it lands the vehicle
    /// (failsafe `fence`).
    #[arg(long, default_value_t = 0.5, value_name = "M", allow_negative_numbers = true)]
    fence_margin: f64,
    /// The flight controller's ArduPilot parameter file (QGroundControl format), for the pre-flight
    /// check of speeds, accelerations and the setpoint rate [default: the FLS v5.3 file, built in].
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
}

/// `--led`, parsed and opened.
fn led_backend(text: &str) -> Result<Box<dyn fls_offboard::led::Led>> {
    match LedSpec::parse(text).map_err(bad_input)?.open() {
        Ok(led) => Ok(led),
        Err(fls_offboard::OffboardError::Unsupported(message)) => Err(bad_input(message)),
        Err(e) => Err(e.into()),
    }
}

#[cfg(feature = "v4l2")]
fn open_camera_source(config: &CameraConfig, args: &FlyArgs) -> Result<CameraSource> {
    let frames = super::localize::open_v4l2(
        &args.camera_device,
        (args.camera_width, args.camera_height, args.camera_fps),
        "--camera-device",
        "--camera-width/--camera-height/--camera-fps",
        "fls fly: camera",
    )?;
    Ok(CameraSource::spawn(frames, config, fls_offboard::camera_source::CameraSourceConfig::default())?)
}

#[cfg(not(feature = "v4l2"))]
fn open_camera_source(_config: &CameraConfig, _args: &FlyArgs) -> Result<CameraSource> {
    Err(bad_input(fls_offboard::sources::NO_CAMERA_SUPPORT))
}

/// Runs `fls fly`.
pub fn run(args: FlyArgs) -> Result<()> {
    if args.repeat == 0 {
        return Err(bad_input("--repeat 0: fly the trajectory at least once"));
    }
    if args.connect.len() > 1 || args.trajectory.len() > 1 {
        return fleet::run(&args);
    }
    if args.position_source.len() > 1 {
        return Err(bad_input(format!(
            "--position-source given {} times for one vehicle: give it once",
            args.position_source.len()
        )));
    }
    let address = Address::parse(&args.connect[0]).map_err(|e| bad_input(format!("--connect: {e}")))?;
    let trajectory_path = &args.trajectory[0];
    let trajectory = read_checked_trajectory(trajectory_path)?;
    let mission = mission_config(&args)?;
    let what = trajectory_path.display().to_string();
    args.led_style.resolve(&mission.led, &what, &trajectory)?;
    check_feasible(&what, &trajectory, &fls_limits(&args)?, &args.volume.volume())?;
    // A camera source needs a build with the camera (the `v4l2` feature).
    let camera_support = cfg!(feature = "v4l2");
    let source = PositionSpec::parse(&args.position_source[0], args.camera_config.as_deref(), camera_support)
        .map_err(bad_input)?;
    let image = (args.camera_width, args.camera_height);
    source.check_view(&what, &trajectory, args.volume.takeoff_altitude, image).map_err(bad_input)?;
    let led = led_backend(&args.led)?;
    let link = link_plan(&args, &address, &trajectory, !matches!(source, PositionSpec::None))?;
    if args.dry_run {
        let source_text = &args.position_source[0];
        print!(
            "{}",
            fls_offboard::preflight::plan_text(&trajectory, &mission, &args.connect[0], &what, source_text)
        );
        println!("\nLink budget ({}):\n{}", link.summary(), link.table());
        return Ok(());
    }
    let (source, camera) = source.open(|config| open_camera_source(config, &args))?;
    let craft = Craft {
        connect: args.connect[0].clone(),
        address,
        trajectory_name: what,
        trajectory,
        source,
        camera,
        led,
        link,
    };
    fly(&args, &mission, LogFolder::open(args.log.as_deref())?, vec![craft])
}

/// Flies the crafts (one, or several together), saying on stderr what happens, and exits with
/// how the flight ended.
fn fly(args: &FlyArgs, mission: &MissionConfig, log: LogFolder, crafts: Vec<Craft>) -> Result<()> {
    let interrupt = super::stop_on_signals()?;
    let levers = fly_levers(&args.levers)?;
    let sortie = Sortie { mission, levers: &levers, log, interrupt: &interrupt, progress: &show_progress };
    let ending = sortie.fly(crafts)?.naming_source(&args.position_source.join(" "));
    println!("fls fly: {}", crate::exit::of_ending(ending)?);
    Ok(())
}

/// Says on stderr what the flight is doing.
fn show_progress(progress: Progress) {
    eprintln!("fls fly: {progress}");
}

/// A trajectory file, read and checked.
fn read_checked_trajectory(path: &Path) -> Result<Trajectory> {
    let trajectory = fls_lab::files::read_trajectory(path)?;
    trajectory
        .validate(&path.display().to_string())
        .with_context(|| format!("--trajectory {}", path.display()))?;
    Ok(trajectory)
}

/// The vehicle's limits for the pre-flight check, from its parameters (`--params`, or the FLS's own
/// file): what its position controller lets a trajectory ask of it.
fn fls_limits(args: &FlyArgs) -> Result<MotionLimits> {
    let params = fls_lab::files::read_params(args.params.as_deref())?;
    MotionLimits::from_params(&params).map_err(|e| bad_input(format!("--params: {e}")))
}

/// The streams of the link at `address`, chosen to fit it (refused before anything connects).
pub(crate) fn link_plan(
    args: &FlyArgs,
    address: &Address,
    t: &Trajectory,
    positions: bool,
) -> Result<LinkPlan> {
    let needs = LinkNeeds::of_flight(t, &fls_lab::files::read_params(args.params.as_deref())?, positions);
    LinkPlan::choose(address, &needs).map_err(|e| bad_input(format!("--connect {address}: {e}")))
}

/// The mission `fls fly` flies.
fn mission_config(args: &FlyArgs) -> Result<MissionConfig> {
    let tracking = fly_levers(&args.levers)?.tracking();
    let mission = MissionConfig::real_flight(
        args.repeat,
        args.volume.takeoff_altitude,
        args.led_style.plan()?,
        tracking,
    );
    let m = args.fence_margin;
    anyhow::ensure!(
        m.is_finite() && m > 0.0 && m <= 100.0,
        bad_input(format!("--fence-margin {m}: expected metres in (0, 100]"))
    );
    let mission = MissionConfig { fence_margin_m: m, ..mission };
    mission.validate().map_err(|e| bad_input(e.to_string()))?;
    Ok(mission)
}

/// `--levers`, checked: the planner-side ones belong to `fls plan`.
pub(crate) fn fly_levers(list: &str) -> Result<Levers> {
    Levers::parse_flight(list).map_err(|e| bad_input(format!("--levers {e}")))
}
