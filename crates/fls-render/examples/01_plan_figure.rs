//! Writes the planner figure of the letter S from the golden fixtures (the README's picture):
//!
//! ```text
//! cargo run -p fls-render --example 01_plan_figure -- docs/images/plan_S.png
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "plan_S.png".into());
    let name = std::env::args().nth(2).unwrap_or_else(|| "S_0.4x0.6m_fps30_speed0.25".into());
    let name = name.as_str();
    let letter = &name[..1];
    let trajectory = common::trajectory(name);
    let segments = common::segments(name);
    let control_points = common::control_points(letter);
    let fig = fls_render::PlanFigure {
        title: &format!("{letter} — {name}"),
        control_points: &control_points,
        segments: &segments,
        trajectory: &trajectory,
    };
    let png = fls_render::plan_png(&fig).expect("render the figure");
    std::fs::write(&out, png).expect("write the PNG");
    let svg_out = std::path::Path::new(&out).with_extension("svg");
    std::fs::write(&svg_out, fls_render::plan_svg(&fig)).expect("write the SVG");
    println!("wrote {out} and {}", svg_out.display());
}
