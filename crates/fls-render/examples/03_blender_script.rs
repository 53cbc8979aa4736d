//! Writes the Blender script of a golden trajectory:
//!
//! ```text
//! cargo run -p fls-render --example 03_blender_script -- OUT.py [NAME]
//! blender -b --python OUT.py -- --render OUT.png --frame 100
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "scene.py".into());
    let name = std::env::args().nth(2).unwrap_or_else(|| "E_0.4x0.6m_fps30_speed0.75_accel0.1".into());
    let t = common::trajectory(&name);
    let scene = fls_render::blender::BlenderScene::from_trajectory(&t, &name);
    let script =
        fls_render::blender::blender_script(&scene, &fls_render::blender::BlenderOptions::default()).unwrap();
    std::fs::write(&out, script).unwrap();
    println!("wrote {out}");
}
