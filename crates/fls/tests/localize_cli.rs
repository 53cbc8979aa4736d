//! `fls localize` on the dataset frames in fls-vision's fixtures: the JSON-line contract, the
//! shared-memory record, `--method reference`, attitude priors, `--frames`, and bad input (exit 2,
//! naming the argument).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fls-vision/tests/fixtures")
}

/// `fls localize --config <the fixture camera> EXTRA… <frames>`.
fn localize(extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fls"))
        .arg("localize")
        .arg("--config")
        .arg(fixtures().join("innomaker_gs_camera_config.json"))
        .args(extra)
        .arg(fixtures().join("frames"))
        .output()
        .unwrap()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn bad(o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(needle), "{needle} not in {err}");
}

fn lines(p: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(p).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

#[test]
fn output_has_one_line_per_frame_with_the_contract_fields_and_the_record_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.jsonl");
    let shm = dir.path().join("shm");
    let o = localize(&["--json-out", out.to_str().unwrap(), &format!("--shm={}", shm.display())]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("frames=14 valid=6"));
    let rows = lines(&out);
    assert_eq!(rows.len(), 14);
    assert_eq!(rows.iter().filter(|r| r["valid"] == true).count(), 6);
    for r in &rows {
        for k in ["file", "valid", "position_m", "rotation_rpy_rad", "reprojection_px", "status", "blobs"] {
            assert!(r.get(k).is_some(), "{k} missing in {r}");
        }
        if r["valid"] == true {
            assert_eq!(r["position_m"].as_array().unwrap().len(), 3);
        }
    }
    // The last frame written to the record is frame_0123 (a decoy): an invalid record.
    let rec = std::fs::read(&shm).unwrap();
    assert_eq!(rec.len(), 40);
    assert_eq!(rec[0], 0);
}

#[test]
fn the_reference_method_and_an_attitude_prior_run() {
    let dir = tempfile::tempdir().unwrap();
    let prior = dir.path().join("p.jsonl");
    std::fs::write(&prior, "{\"file\": \"frame_0000.png\", \"roll_rad\": 0.0339, \"pitch_rad\": 0.1458}\n")
        .unwrap();
    let out = dir.path().join("b.jsonl");
    ok(&localize(&["--attitude-prior", prior.to_str().unwrap(), "-o", out.to_str().unwrap()]));
    let rows = lines(&out);
    assert_eq!(rows[0]["attitude_prior"], true);
    assert_eq!(rows[1]["attitude_prior"], false);
    ok(&localize(&["--method", "reference", "-o", out.to_str().unwrap()]));
    assert_eq!(lines(&out).iter().filter(|r| r["valid"] == true).count(), 9);
}

#[test]
fn frames_stops_after_n_frames_in_name_order() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("n.jsonl");
    ok(&localize(&["--frames", "3", "-o", out.to_str().unwrap()]));
    let rows = lines(&out);
    let names: Vec<&str> = rows.iter().map(|r| r["file"].as_str().unwrap()).collect();
    assert_eq!(names.len(), 3);
    assert!(names[0].ends_with("frame_0000.png") && names[2].ends_with("frame_0002.png"), "{names:?}");
    bad(&localize(&["--frames", "0"]), "--frames");
}

#[test]
fn device_and_files_exclude_each_other_and_one_is_needed() {
    let o = localize(&["--device", "/dev/video0"]);
    assert_eq!(o.status.code(), Some(2));
    let none = Command::new(env!("CARGO_BIN_EXE_fls"))
        .args(["localize", "--config"])
        .arg(fixtures().join("innomaker_gs_camera_config.json"))
        .output()
        .unwrap();
    assert_eq!(none.status.code(), Some(2));
}

#[test]
fn bad_inputs_exit_2_and_name_the_argument() {
    let dir = tempfile::tempdir().unwrap();
    let bad_cfg = dir.path().join("c.json");
    std::fs::write(&bad_cfg, r#"{"camera_matrix": [[1,0,0],[0,1,0],[0,0,1]], "dist_coeffs": [0,0,0]}"#)
        .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_fls"))
        .args(["localize", "--config"])
        .arg(&bad_cfg)
        .arg(fixtures().join("frames"))
        .output()
        .unwrap();
    bad(&o, "dist_coeffs");

    let prior = dir.path().join("p.jsonl");
    std::fs::write(&prior, "{\"file\": \"x.png\", \"roll_rad\": \"a\", \"pitch_rad\": 0}\n").unwrap();
    let o = localize(&["--attitude-prior", prior.to_str().unwrap()]);
    bad(&o, "--attitude-prior");
    bad(&o, "roll_rad");
    bad(&o, "line 1");
    bad(
        &localize(&["--attitude-prior", dir.path().join("none.jsonl").to_str().unwrap()]),
        "--attitude-prior",
    );

    let o = Command::new(env!("CARGO_BIN_EXE_fls"))
        .args(["localize", "--config"])
        .arg(fixtures().join("innomaker_gs_camera_config.json"))
        .arg(dir.path().join("missing"))
        .output()
        .unwrap();
    bad(&o, "FILES|DIR");
    bad(&localize(&["--max-reprojection-px=-1"]), "--max-reprojection-px");
}

/// A few frames of the shipped 3 × 1 m marker map, rendered by fls-vision's camera renderer from
/// known poses: `fls localize --map` lists the markers it used and lands near the truth; a bad
/// map is refused naming the field.
#[test]
fn a_marker_map_is_localized_and_each_line_names_its_markers() {
    use fls_vision::render::{render, RenderParams};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let map_path = root.join("docs/examples/marker-map-3x1.json");
    let map = fls_vision::MarkerMap::load(&map_path).unwrap();
    let mut scene =
        fls_vision::CameraConfig::load(&fixtures().join("innomaker_gs_camera_config.json")).unwrap();
    scene.marker_points_m = map.points().copied().collect();
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    let truths: Vec<[f64; 3]> =
        vec![[0.0, 0.05, -1.2], [0.35, -0.1, -1.4], [-0.9, 0.2, -1.1], [0.2, 0.55, -1.3]];
    for (i, c) in truths.iter().enumerate() {
        let pose =
            fls_vision::Pose::from_camera(nalgebra::Point3::new(c[0], c[1], c[2]), 0.0, 0.0, 0.3 * i as f64);
        let f = render(&scene, &pose, &RenderParams::default(), 640, 480, i as u64);
        image::GrayImage::from_raw(640, 480, f.data).unwrap().save(frames.join(format!("f{i}.png"))).unwrap();
    }
    let out = dir.path().join("out.jsonl");
    let o = Command::new(env!("CARGO_BIN_EXE_fls"))
        .args(["localize", "--config"])
        .arg(fixtures().join("innomaker_gs_camera_config.json"))
        .arg("--map")
        .arg(&map_path)
        .arg(&frames)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    ok(&o);
    let rows = lines(&out);
    assert_eq!(rows.len(), truths.len());
    for (r, c) in rows.iter().zip(&truths) {
        assert_eq!(r["valid"], true, "{r}");
        let used = r["markers"].as_array().unwrap();
        assert!(!used.is_empty() && used.iter().all(|m| m.as_str().unwrap().starts_with(['R', 'P'])), "{r}");
        let p: Vec<f64> = r["position_m"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let err = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt();
        assert!(err < 0.02, "{err} m off: {r}");
    }
    let bad_map = dir.path().join("bad.json");
    std::fs::write(
        &bad_map,
        r#"{"format": "fls-marker-map", "version": 1, "markers": [{"id": "a", "points_m": [[0, 0, 0]]}]}"#,
    )
    .unwrap();
    bad(&localize(&["--map", bad_map.to_str().unwrap()]), "markers[0].points_m");
    bad(&localize(&["--map", "/nonexistent/map.json"]), "--map");
    bad(&localize(&["--map", map_path.to_str().unwrap(), "--method", "reference"]), "fls method");
}
