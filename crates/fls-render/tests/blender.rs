//! The Blender export in real Blender (Debian's `blender`, 3.4): the script builds the scene, the
//! object `FLS` (several FLSs: `FLS 1` … `FLS K`) sits at every sample at its frame and is lit
//! exactly at the lit samples, and a rendered frame shows light only where the letter is. Needs `blender` on PATH: the test fails
//! (never skips) without it — `apt-get install -y blender`; `scripts/test` installs it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::process::Command;

use fls_render::blender::{blender_script, BlenderOptions, BlenderScene};

fn require_blender() {
    let ok = Command::new("blender").arg("--version").output().map(|o| o.status.success()).unwrap_or(false);
    assert!(
        ok,
        "blender is not installed or does not run: apt-get install -y blender (scripts/test installs it)"
    );
}

#[derive(serde::Deserialize)]
struct CheckResult {
    errors: Vec<String>,
    frames_checked: usize,
    worst_position_error_m: f64,
    wrong_light_count: usize,
    wrong_light_frames: Vec<(String, usize)>,
    fps: f64,
    frame_end: usize,
    lit_paths_px: Vec<Vec<[f64; 2]>>,
    spheres_px: Vec<[f64; 2]>,
}

/// Distance from a pixel to the nearest projected lit polyline.
fn distance_to_paths(x: f64, y: f64, paths: &[Vec<[f64; 2]>]) -> f64 {
    let mut best = f64::INFINITY;
    for path in paths {
        for w in path.windows(2) {
            let (ax, ay, bx, by) = (w[0][0], w[0][1], w[1][0], w[1][1]);
            let (dx, dy) = (bx - ax, by - ay);
            let len2 = dx * dx + dy * dy;
            let s = if len2 > 0.0 { (((x - ax) * dx + (y - ay) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
            best = best.min((x - ax - s * dx).hypot(y - ay - s * dy));
        }
    }
    best
}

fn run_in_blender(scene: &BlenderScene, render_frame: usize, dir: &Path) -> (CheckResult, tiny_skia::Pixmap) {
    require_blender();
    let script = dir.join("scene.py");
    std::fs::write(&script, blender_script(scene, &BlenderOptions::default()).unwrap()).unwrap();
    let expected = dir.join("expected.json");
    let json = serde_json::json!({"drones": scene.drones, "fps": scene.fps, "render_frame": render_frame});
    std::fs::write(&expected, json.to_string()).unwrap();
    let png = dir.join("frame.png");
    let result = dir.join("result.json");
    let check = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blender_check.py");
    let out = Command::new("blender")
        .args(["-b", "--factory-startup", "--python"])
        .arg(&script)
        .arg("--python")
        .arg(&check)
        .arg("--")
        .args([&expected, &png, &result])
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && result.exists(), "blender failed:\n{log}");
    let result: CheckResult = serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    let pixmap =
        tiny_skia::Pixmap::load_png(&png).unwrap_or_else(|e| panic!("no rendered PNG ({e}):\n{log}"));
    (result, pixmap)
}

/// Checks the rendered frame: its lit pixels lie on the projected lit path (or are the light
/// itself), and the path is drawn along its length.
fn check_render(result: &CheckResult, pixmap: &tiny_skia::Pixmap, what: &str) {
    let (w, h) = (pixmap.width(), pixmap.height());
    assert_eq!((w, h), (320, 240));
    let mut lit = 0usize;
    let mut on_letter = 0usize;
    for y in 0..h {
        for x in 0..w {
            let p = pixmap.pixel(x, y).unwrap();
            if p.red().max(p.green()).max(p.blue()) > 40 {
                lit += 1;
                let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
                let near_sphere = result.spheres_px.iter().any(|s| (fx - s[0]).hypot(fy - s[1]) < 8.0);
                if near_sphere || distance_to_paths(fx, fy, &result.lit_paths_px) < 3.0 {
                    on_letter += 1;
                }
            }
        }
    }
    assert!(lit > 200, "{what}: only {lit} lit pixels rendered");
    let share = on_letter as f64 / lit as f64;
    assert!(share >= 0.95, "{what}: {share:.3} of {lit} lit pixels lie on the letter");
    // Coverage: along every projected lit path, a lit pixel within 2 px.
    let mut samples = 0usize;
    let mut covered = 0usize;
    for path in &result.lit_paths_px {
        for q in path.iter().step_by(3) {
            samples += 1;
            let found = (-2i32..=2).flat_map(|dx| (-2i32..=2).map(move |dy| (dx, dy))).any(|(dx, dy)| {
                let (x, y) = ((q[0] as i32 + dx) as u32, (q[1] as i32 + dy) as u32);
                pixmap.pixel(x, y).is_some_and(|p| p.red().max(p.green()) > 40)
            });
            covered += found as usize;
        }
    }
    let coverage = covered as f64 / samples as f64;
    assert!(coverage >= 0.9, "{what}: lit path drawn along {coverage:.3} of its length");
    println!("{what}: {lit} lit pixels, {share:.4} on the letter, path coverage {coverage:.4}");
}

#[test]
fn trajectory_scene_in_blender_keys_every_setpoint_and_light() {
    let t = common::trajectory("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let scene = BlenderScene::from_trajectory(&t, "E");
    assert_eq!(scene.frames(), t.setpoint_count() + 1);
    let dir = tempfile::tempdir().unwrap();
    let (result, pixmap) = run_in_blender(&scene, scene.frames() / 3, dir.path());
    assert!(result.errors.is_empty(), "{:?}", result.errors);
    assert_eq!(result.frames_checked, scene.frames());
    assert_eq!(result.frame_end, scene.frames());
    assert!((result.fps - 30.0).abs() < 1e-9, "scene fps {}", result.fps);
    assert!(result.worst_position_error_m < 1e-5, "position off by {} m", result.worst_position_error_m);
    assert_eq!(result.wrong_light_count, 0, "light wrong at frames {:?}", result.wrong_light_frames);
    check_render(&result, &pixmap, "E trajectory");
}

#[test]
fn flight_scene_in_blender_follows_the_log() {
    let t = common::trajectory("N_0.4x0.6m_fps30_speed0.75_accel0.1");
    let rows = common::synthetic_flight(&t, 1, 0.004);
    let scene = BlenderScene::from_flight(&rows, 25.0, "N flight").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (result, pixmap) = run_in_blender(&scene, scene.frames() * 2 / 3, dir.path());
    assert!(result.errors.is_empty(), "{:?}", result.errors);
    assert!((result.fps - 25.0).abs() < 1e-9);
    assert!(result.worst_position_error_m < 1e-5, "position off by {} m", result.worst_position_error_m);
    assert_eq!(result.wrong_light_count, 0, "light wrong at frames {:?}", result.wrong_light_frames);
    check_render(&result, &pixmap, "N flight");
}

#[test]
fn non_integer_fps_is_kept_exactly() {
    // 29.97 fps: Blender stores fps / fps_base; the script sets both so their ratio is exact.
    let t = common::trajectory("N_0.4x0.6m_fps30_speed0.25");
    let mut scene = BlenderScene::from_trajectory(&t, "N");
    scene.fps = 29.97;
    scene.drones[0].positions.truncate(40);
    scene.drones[0].led.truncate(40);
    let dir = tempfile::tempdir().unwrap();
    let (result, _) = run_in_blender(&scene, 20, dir.path());
    assert!((result.fps - 29.97).abs() < 1e-6, "scene fps {}", result.fps);
}

#[test]
fn several_fls_are_one_light_each_on_one_clock() {
    // Two letters side by side as two FLSs of one scene (a fleet's trajectories share one clock):
    // E, and N half a metre to the right, N ending earlier and holding there, dark.
    let e = common::trajectory("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let mut n = common::trajectory("N_0.4x0.6m_fps30_speed0.75_accel0.1");
    n.start_position.x += 0.5;
    for f in &mut n.fragments {
        for p in &mut f.positions {
            p.x += 0.5;
        }
    }
    let scene = BlenderScene::from_fleet(&[e.clone(), n.clone()], "E and N").unwrap();
    assert_eq!(scene.drones.len(), 2);
    let frames = (e.setpoint_count() + 1).max(n.setpoint_count() + 1);
    assert!(scene.drones.iter().all(|d| d.positions.len() == frames && d.led.len() == frames));
    let dir = tempfile::tempdir().unwrap();
    let (result, pixmap) = run_in_blender(&scene, frames / 2, dir.path());
    assert!(result.errors.is_empty(), "{:?}", result.errors);
    assert_eq!(result.frame_end, frames);
    assert!(result.worst_position_error_m < 1e-5, "position off by {} m", result.worst_position_error_m);
    assert_eq!(result.wrong_light_count, 0, "light wrong at {:?}", result.wrong_light_frames);
    assert_eq!(result.spheres_px.len(), 2);
    check_render(&result, &pixmap, "E and N as two FLSs");
}
