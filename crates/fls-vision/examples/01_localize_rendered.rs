//! Renders the reference camera's view of the marker at several heights and tilts, localizes it
//! without and with a roll/pitch prior (0.3° error), and prints the median camera-position error.
//!
//! `cargo run --release -p fls-vision --example 01_localize_rendered`

use fls_vision::render::{render, RenderParams};
use fls_vision::{AttitudePrior, CameraConfig, Localizer, LocalizerParams, Pose};
use nalgebra::{Point3, Rotation3, Vector3};

/// SplitMix64 for reproducible scenes without extra dependencies.
fn next(s: &mut u64) -> f64 {
    *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn sym_err(p: Point3<f64>, t: Point3<f64>) -> f64 {
    (0..4)
        .map(|k| {
            let r =
                Rotation3::from_axis_angle(&Vector3::z_axis(), f64::from(k) * std::f64::consts::FRAC_PI_2);
            (p.coords - r * t.coords).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() -> Result<(), fls_vision::VisionError> {
    let cfg = CameraConfig::from_json_str(
        include_str!("../tests/fixtures/innomaker_gs_camera_config.json"),
        "innomaker_gs_camera_config.json",
    )?;
    let mut loc = Localizer::new(&cfg, LocalizerParams::default())?;
    let mut seed = 1u64;
    println!("| height m | tilt ≤ deg | frames | median mm, no prior | median mm, 0.3° prior |");
    println!("| --- | --- | --- | --- | --- |");
    for height in [0.8, 1.3, 1.8] {
        for tilt_deg in [2.0f64, 10.0] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for i in 0..20u64 {
                let t = tilt_deg.to_radians();
                let (roll, pitch) = ((2.0 * next(&mut seed) - 1.0) * t, (2.0 * next(&mut seed) - 1.0) * t);
                let yaw = (2.0 * next(&mut seed) - 1.0) * std::f64::consts::PI;
                let c = Point3::new(0.3 * next(&mut seed) - 0.15, 0.3 * next(&mut seed) - 0.15, -height);
                let frame = render(
                    &cfg,
                    &Pose::from_camera(c, roll, pitch, yaw),
                    &RenderParams::default(),
                    640,
                    480,
                    i,
                );
                loc.reset();
                if let Some(p) = loc.process(&frame.view(), None).pose {
                    a.push(sym_err(p.camera_position_m(), c) * 1e3);
                }
                // A prior with a 0.3° error (±0.3° uniformly on each axis here).
                let e = 0.3f64.to_radians();
                let prior = AttitudePrior {
                    roll_rad: roll + (2.0 * next(&mut seed) - 1.0) * e,
                    pitch_rad: pitch + (2.0 * next(&mut seed) - 1.0) * e,
                };
                if let Some(p) = loc.process(&frame.view(), Some(prior)).pose {
                    b.push(sym_err(p.camera_position_m(), c) * 1e3);
                }
            }
            let med = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
            };
            println!(
                "| {height} | {tilt_deg} | {} / {} | {:.1} | {:.1} |",
                a.len(),
                b.len(),
                med(&mut a),
                med(&mut b)
            );
        }
    }
    Ok(())
}
