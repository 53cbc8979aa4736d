//! Writes the flight pictures of `fls illuminate` for a synthetic flight of a golden trajectory
//! (three passes, 0.15 s lag, a few mm of wobble) into a folder:
//!
//! ```text
//! cargo run -p fls-render --example 02_flight_pictures -- OUT_DIR [NAME]
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/common/mod.rs"]
mod common;

use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let name = std::env::args().nth(2).unwrap_or_else(|| "E_0.4x0.6m_fps30_speed0.75_accel0.1".into());
    std::fs::create_dir_all(&out).unwrap();
    let t = common::trajectory(&name);
    let rows = common::synthetic_flight(&t, 3, 0.006);
    let title = format!("{} — synthetic flight", &name[..1]);
    std::fs::write(
        out.join("flight_over_plan.png"),
        fls_render::flight_over_plan_png(&t, &rows, &title).unwrap(),
    )
    .unwrap();
    let light = fls_render::exposure::flight_light(&rows, Some(1));
    let opts = fls_render::LongExposureOptions::default();
    std::fs::write(out.join("long_exposure.png"), fls_render::long_exposure_png(&light, &opts).unwrap())
        .unwrap();
    let errors: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.phase == fls_core::flight_log::Phase::Trajectory)
        .map(|r| (r.t_s, (r.position() - nalgebra::Point3::new(r.sp_x_m, r.sp_y_m, r.sp_z_m)).norm() * 1e3))
        .collect();
    std::fs::write(
        out.join("error.png"),
        fls_render::error_over_time_png(&errors, "distance to setpoint").unwrap(),
    )
    .unwrap();
    let timed = fls_render::exposure::flight_light_timed(&rows, Some(1));
    let file = std::fs::File::create(out.join("light.gif")).unwrap();
    let start = std::time::Instant::now();
    let anim = fls_render::AnimationOptions::default();
    fls_render::animation::write_gif(&timed, &anim, std::io::BufWriter::new(file)).unwrap();
    println!("wrote {} (GIF in {:.1} s)", out.display(), start.elapsed().as_secs_f64());
}
