//! Pictures of plans, drawn by fls-render like the paper's Figures 2–3.

use std::path::Path;

use anyhow::Result;
use fls_mopl::Plan;
use fls_render::plan::{plan_png, plan_svg, PlanFigure};

fn title(plan: &Plan) -> String {
    let s = &plan.settings;
    let motion = if s.accel_mps2 > 0.0 {
        format!("≤ {} m/s, {} m/s²", s.speed_mps, s.accel_mps2)
    } else {
        format!("{} m/s constant", s.speed_mps)
    };
    format!("{} — {} × {} m, {motion}, {} profile", plan.name, s.width_m, s.height_m, s.profile.as_str())
}

fn with_figure<T>(plan: &Plan, f: impl FnOnce(&PlanFigure) -> T) -> T {
    let title = title(plan);
    let control_points = plan.centred_control_points();
    let segments = plan.centred_segments();
    let fig = PlanFigure {
        title: &title,
        control_points: &control_points,
        segments: &segments,
        trajectory: &plan.trajectory,
    };
    f(&fig)
}

/// Writes the plan figure as SVG.
pub fn write_plan_svg(plan: &Plan, path: &Path) -> Result<()> {
    let svg = with_figure(plan, plan_svg);
    Ok(crate::cmd::write_atomic(path, svg.as_bytes())?)
}

/// Writes the plan figure as PNG.
pub fn write_plan_png(plan: &Plan, path: &Path) -> Result<()> {
    let png = with_figure(plan, plan_png)?;
    Ok(crate::cmd::write_atomic(path, &png)?)
}
