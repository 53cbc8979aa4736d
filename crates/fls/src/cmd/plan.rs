//! `fls plan`: letters, strokes or a drawing → writing path → trajectory files and pictures.

use std::path::PathBuf;

use anyhow::Result;
use fls_lab::planning::{write_plans, PlanFormat, TABLE_HEADER};
use fls_lab::PlanRequest;
use fls_mopl::Profile;

/// Sampling profile (see `--profile`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProfileArg {
    /// The analytic profile sampled exactly at multiples of τ.
    Exact,
    /// The original planner's discretisation, to regenerate the paper's trajectories.
    Reference,
}

/// Output file format (see `--format`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// The reference trajectory JSON the original offboard controller flies (fps, duration,
    /// start_position, segments of position/velocity), plus our versioned settings.
    Reference,
    /// The reference animation JSON (each segment's whole smoothed path, first sample included).
    Animation,
    /// One CSV row per setpoint: t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,state.
    Csv,
}

// The planner options shared by `fls plan` and `fls illuminate`.
#[derive(clap::Args, Clone, Debug)]
pub struct PlannerOptions {
    /// Setpoints per second (τ = 1/fps, s).
    #[arg(long, default_value_t = 30.0, value_name = "HZ", allow_negative_numbers = true)]
    pub fps: f64,
    /// Maximum speed along the path, m/s [default: 0.75; `fls illuminate` without it uses the
    /// paper's per-letter choice: 0.25 for S and O, 0.75 for the rest].
    #[arg(long, value_name = "M_PER_S", allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Acceleration and deceleration, m/s²; 0 means constant speed [default: 0.1; `fls illuminate`
    /// without it uses the paper's per-letter choice: 0 (constant speed) for S and O, 0.1 for the rest].
    #[arg(long, value_name = "M_PER_S2", allow_negative_numbers = true)]
    pub accel: Option<f64>,
    /// Letter width, m.
    #[arg(long, default_value_t = 0.4, value_name = "M", allow_negative_numbers = true)]
    pub width: f64,
    /// Letter height, m.
    #[arg(long, default_value_t = 0.6, value_name = "M", allow_negative_numbers = true)]
    pub height: f64,
    /// How setpoints are sampled: `exact` keeps the speed and acceleration limits and ends every fragment
    /// exactly at its segment's end; `reference` reproduces the original planner [default: exact; for
    /// letters in `fls illuminate`, reference in either pipeline (the paper's timing and illumination)]
    #[arg(long, value_enum, value_name = "PROFILE")]
    pub profile: Option<ProfileArg>,
    /// Plan a strokes file's shape, named by TEXT: JSON, a list of strokes or {"strokes": [...], "frame":
    /// "design"|"metres"}, each a list of [x, y, z] control points; `design` (default): the letters' 0.8 × 2
    /// box scaled to --width × --height, centred; `metres`: the letter frame (x right, y depth, z up).
    #[arg(long, value_name = "FILE")]
    pub strokes: Option<PathBuf>,
    /// Plan TEXT as one drawing: the paper's A–Z, other printable ASCII from a Hershey font (§2a).
    #[arg(long, value_name = "TEXT")]
    pub text: Option<String>,
    /// Hershey font file (JHF) for --text [default: futural, Hershey Simplex Roman, built in].
    #[arg(long, value_name = "FILE")]
    pub font: Option<PathBuf>,
    /// Extra space after each glyph of --text, m.
    #[arg(long, default_value_t = 0.0, value_name = "M", allow_negative_numbers = true)]
    pub spacing: f64,
    /// Plan an SVG drawing, named by its file stem: its paths and shapes (transforms applied), each subpath
    /// lit, curves kept, scaled into --width × --height keeping its aspect (x centred, z up from 0).
    #[arg(long, value_name = "FILE.svg", conflicts_with = "strokes")]
    pub drawing: Option<PathBuf>,
    /// For a constant-speed letter (--accel 0): a return move tangent to the last and first strokes,
    /// so no corner is turned at full speed (a lever of the fls pipeline; with --accel > 0 the
    /// profile stops at every segment end and the return stays straight).
    #[arg(long)]
    pub smooth_return: bool,
    /// Write each setpoint's acceleration (`fls fly`'s feed-forward) for the reference profile too.
    #[arg(long)]
    pub feed_forward: bool,
    /// With the reference profile at constant speed: the original's number of setpoints per
    /// stroke (its timing), spread evenly along the stroke instead of evenly in the spline's
    /// parameter, so the speed is constant as planned (the fls pipeline's lever `even`).
    #[arg(long)]
    pub even_spacing: bool,
}

impl PlannerOptions {
    /// The request these flags make (fls-lab plans it).
    pub fn request(&self) -> PlanRequest {
        PlanRequest {
            fps: self.fps,
            speed_mps: self.speed,
            accel_mps2: self.accel,
            width_m: self.width,
            height_m: self.height,
            profile: self.profile.map(|p| match p {
                ProfileArg::Exact => Profile::Exact,
                ProfileArg::Reference => Profile::Reference,
            }),
            strokes: self.strokes.clone(),
            text: self.text.clone(),
            font: self.font.clone(),
            spacing_m: self.spacing,
            drawing: self.drawing.clone(),
            smooth_return: self.smooth_return,
            feed_forward: self.feed_forward,
            even_spacing: self.even_spacing,
        }
    }
}

// Arguments of `fls plan`.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  fls plan N --profile reference -o N.json\n  fls plan NOSE -o plans/ --svg plans/\n  fls plan --text \"HELLO 42\" -o hello.json\n  fls plan --drawing logo.svg -o logo.json"
)]
pub struct PlanArgs {
    /// Letters to plan (A–Z, case-insensitive), or the shape's name with --strokes.
    #[arg(value_name = "LETTERS", conflicts_with = "drawing")]
    letters: Option<String>,
    #[command(flatten)]
    planner: PlannerOptions,
    /// File format of -o.
    #[arg(long, value_enum, default_value_t = FormatArg::Reference)]
    format: FormatArg,
    /// Where to write: a file for one letter; a folder (created) for several, with <L>.json or <L>.csv
    /// inside. Without -o nothing is written and a summary is printed.
    #[arg(short = 'o', long = "output", value_name = "PATH")]
    output: Option<PathBuf>,
    /// Draw the writing path and trajectory as SVG (a file, or a folder for several letters).
    #[arg(long, value_name = "PATH")]
    svg: Option<PathBuf>,
    /// Draw the writing path and trajectory as PNG (a file, or a folder for several letters).
    #[arg(long, value_name = "PATH")]
    png: Option<PathBuf>,
    #[command(flatten)]
    fleet: super::fleet::FleetArgs,
}

/// Runs `fls plan`.
pub fn run(args: PlanArgs) -> Result<()> {
    let request = args.planner.request();
    let shapes = request.shapes(args.letters.as_deref().unwrap_or_default())?;
    for w in request.warnings(&shapes) {
        eprintln!("warning: {w}");
    }
    let plans = request.plan(&shapes, false)?;
    let format = match args.format {
        FormatArg::Reference => PlanFormat::Reference,
        FormatArg::Animation => PlanFormat::Animation,
        FormatArg::Csv => PlanFormat::Csv,
    };
    if args.fleet.fls.0 != Some(1) {
        let (k, rules, out) = (args.fleet.fls, args.fleet.separation.rules(), args.output.as_deref());
        for row in fls_lab::planning::fleets(&request, &shapes, &plans, k, &rules, out, format)? {
            println!("{row}");
        }
        return Ok(());
    }
    println!("{TABLE_HEADER}");
    let outputs = [(&args.output, format), (&args.svg, PlanFormat::Svg), (&args.png, PlanFormat::Png)];
    let outputs: Vec<_> = outputs.iter().filter_map(|(out, f)| out.as_deref().map(|o| (o, *f))).collect();
    for row in write_plans(&plans, &outputs)? {
        println!("{row}");
    }
    Ok(())
}
