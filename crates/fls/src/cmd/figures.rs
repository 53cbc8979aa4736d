//! Pictures of plans (drawn by fls-render).

use std::path::Path;

use anyhow::Result;
use fls_mopl::Plan;

/// Writes the plan figure as SVG.
pub fn write_plan_svg(plan: &Plan, path: &Path) -> Result<()> {
    let _ = (plan, path);
    anyhow::bail!("SVG figures are not available in this build yet")
}

/// Writes the plan figure as PNG.
pub fn write_plan_png(plan: &Plan, path: &Path) -> Result<()> {
    let _ = (plan, path);
    anyhow::bail!("PNG figures are not available in this build yet")
}
