//! Plans a letter and prints its writing path and trajectory as a table.
//!
//! `cargo run -p fls-mopl --example 01_plan_letter -- S` (default N); `--reference` for the original
//! planner's sampling.

use fls_mopl::{letters, plan_shape, PlannerSettings, Profile};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut letter = 'N';
    let mut settings = PlannerSettings::default();
    for arg in std::env::args().skip(1) {
        match arg.as_str() {
            "--reference" => settings.profile = Profile::Reference,
            other => letter = other.chars().next().unwrap_or('N'),
        }
    }
    let plan = plan_shape(&letters::builtin(letter)?, &settings)?;
    println!(
        "{} at {} fps, ≤ {} m/s, {} m/s², {} profile",
        plan.name,
        settings.fps,
        settings.speed_mps,
        settings.accel_mps2,
        settings.profile.as_str()
    );
    println!("segment  state   control points  length_m  setpoints  duration_s");
    for (i, (seg, frag)) in plan.path.segments.iter().zip(&plan.trajectory.fragments).enumerate() {
        println!(
            "{i:>7}  {:<6}  {:>14}  {:>8.3}  {:>9}  {:>10.2}",
            seg.state.as_str(),
            seg.control_points.len(),
            seg.curve.length(),
            frag.positions.len(),
            frag.positions.len() as f64 / settings.fps
        );
    }
    let t = &plan.trajectory;
    println!(
        "total: {} setpoints, {:.2} s ({:.2} s lit)",
        t.setpoint_count(),
        t.duration_s(),
        t.lit_duration_s()
    );
    Ok(())
}
