//! The Skybrush show export: each golden trajectory becomes a show that passes validation, opens
//! as a ZIP with `show.json` in the specification's structure, and reads back equal; limits and
//! malformed files give errors that name what is wrong.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::io::{Cursor, Read, Write};

use fls_render::skyc::{read_skyc, show_from_trajectory, validate_show, write_skyc, ShowLimits, SkycOptions};
use fls_render::RenderError;

/// The cases whose setpoints stay within the default limits: every letter with an acceleration,
/// and O at constant speed (a closed curve without corners).
const FLYABLE: [&str; 5] = [
    "E_0.4x0.6m_fps30_speed0.75_accel0.1",
    "N_0.4x0.6m_fps30_speed0.75_accel0.1",
    "O_0.4x0.6m_fps30_speed0.25",
    "O_0.4x0.6m_fps30_speed0.75_accel0.1",
    "S_0.4x0.6m_fps30_speed0.75_accel0.1",
];

#[test]
fn constant_speed_through_a_sharp_corner_is_refused() {
    // At a constant 0.25 m/s, E and N turn 90° or more between two setpoints, and S turns
    // sharply from its stroke's end into the return: 7–10 m/s² between two setpoints, above
    // the 5.66 m/s² the FLS reaches at its 30° lean limit. (The paper's flights of S relied on
    // ArduPilot's controller to round that corner.) The export says so, naming the limit, instead
    // of writing a show the drone cannot follow; a raised limit lets it through.
    for name in ["E_0.4x0.6m_fps30_speed0.25", "N_0.4x0.6m_fps30_speed0.25", "S_0.4x0.6m_fps30_speed0.25"] {
        let t = common::trajectory(name);
        let err = show_from_trajectory(&t, &SkycOptions::default()).unwrap_err().to_string();
        assert!(err.contains("acceleration") && err.contains("max_accel_mps2"), "{name}: {err}");
        let limits = ShowLimits { max_accel_mps2: 20.0, ..ShowLimits::default() };
        let relaxed = SkycOptions { limits, ..SkycOptions::default() };
        assert!(show_from_trajectory(&t, &relaxed).is_ok(), "{name} with max_accel_mps2 = 20");
    }
}

fn write(show: &fls_render::skyc::Show, limits: &ShowLimits) -> Vec<u8> {
    let mut buf = Cursor::new(Vec::new());
    write_skyc(show, limits, &mut buf).unwrap();
    buf.into_inner()
}

#[test]
fn golden_trajectories_export_validate_and_round_trip() {
    for name in FLYABLE {
        let t = common::trajectory(name);
        let opts = SkycOptions {
            title: name.into(),
            sources: vec![format!("{name}.json")],
            ..SkycOptions::default()
        };
        let (show, stats) = show_from_trajectory(&t, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let bytes = write(&show, &opts.limits);
        // A ZIP whose show.json has the specification's shape.
        let mut zip = zip::ZipArchive::new(Cursor::new(bytes.clone())).unwrap();
        let mut text = String::new();
        zip.by_name("show.json").unwrap().read_to_string(&mut text).unwrap();
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(json["version"], 1);
        assert_eq!(json["environment"]["type"], "indoor");
        let drone = &json["swarm"]["drones"][0];
        assert_eq!(drone["type"], "generic");
        let traj = &drone["settings"]["trajectory"];
        assert_eq!(traj["version"], 1);
        let points = traj["points"].as_array().unwrap();
        assert!(points
            .iter()
            .all(|p| p.as_array().unwrap().len() == 3 && p[1].as_array().unwrap().len() == 3));
        assert_eq!(points[0][2], serde_json::json!([]));
        assert_eq!(drone["settings"]["lights"]["version"], 1);
        assert!(drone["settings"]["lights"]["data"].is_string());
        // Round trip through our reader.
        let back = read_skyc(Cursor::new(bytes), name).unwrap();
        assert_eq!(back.title, show.title, "{name}: title");
        assert_eq!(back.environment, show.environment, "{name}: environment");
        // serde_json's default float parser may be one ULP off the written shortest form, so
        // numbers round-trip to within 1e-12 (m, s), not bit for bit.
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + x.abs());
        assert_eq!(back.cues.len(), show.cues.len());
        assert!(back.cues.iter().zip(&show.cues).all(|(a, b)| close(a.0, b.0) && a.1 == b.1), "{name}: cues");
        assert_eq!(back.validation, show.validation, "{name}: validation");
        assert_eq!(back.sources, show.sources, "{name}: sources");
        assert_eq!(back.drones.len(), 1);
        let (b, d) = (&back.drones[0], &show.drones[0]);
        assert_eq!((&b.name, b.home, b.land_at), (&d.name, d.home, d.land_at), "{name}: drone settings");
        assert_eq!(b.points.len(), d.points.len(), "{name}: point count");
        let first_diff = b
            .points
            .iter()
            .zip(&d.points)
            .position(|((t1, p1), (t2, p2))| !(close(*t1, *t2) && (0..3).all(|k| close(p1[k], p2[k]))));
        assert_eq!(first_diff, None, "{name}: points differ");
        assert_eq!(b.lights, d.lights, "{name}: lights");
        // The lit time is the trajectory's lit time per pass (light clock: 20 ms).
        let lit_s: f64 =
            show.drones[0].lights.iter().filter(|l| l.color != [0, 0, 0]).map(|l| l.end_s - l.start_s).sum();
        let n_lit_fragments = t.fragments.iter().filter(|f| f.state.is_lit()).count() as f64;
        assert!(
            (lit_s - 3.0 * t.lit_duration_s()).abs() <= 3.0 * n_lit_fragments * 0.02 + 1e-9,
            "{name}: lit {lit_s} s"
        );
        // Validation figures of a letter of the paper stay inside the defaults.
        println!("{name}: {stats:?}");
        assert!(stats.max_speed_xy_mps <= 1.0 && stats.max_accel_mps2 <= 5.66, "{name}: {stats:?}");
        // 1.0 m + the 0.6 m letter, plus the few centimetres of easing out of the last step.
        assert!(stats.max_altitude_m <= 1.65, "{name}: {stats:?}");
        // The splines of S and O dip a few millimetres below their bottom control points.
        assert!(stats.min_lit_altitude_m >= 1.0 - 0.02, "{name}: {stats:?}");
        // Takeoff from the ground, landing on it.
        let d = &show.drones[0];
        assert_eq!(d.points[0].1[2], 0.0);
        assert!(d.points.last().unwrap().1[2].abs() < 1e-12);
    }
}

#[test]
fn lit_spans_cover_exactly_the_lit_setpoints() {
    let t = common::trajectory("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let opts = SkycOptions { repeat: 1, ..SkycOptions::default() };
    let (show, _) = show_from_trajectory(&t, &opts).unwrap();
    let drone = &show.drones[0];
    let lit_at =
        |time: f64| drone.lights.iter().any(|l| l.color != [0, 0, 0] && time > l.start_s && time <= l.end_s);
    // Each trajectory setpoint appears once, lifted by the takeoff altitude; find the first.
    let first = t.fragments[0].positions[0];
    let k0 = drone
        .points
        .iter()
        .position(|(_, p)| (p[0] - first.x).abs() < 1e-12 && (p[2] - 1.0 - first.z).abs() < 1e-12)
        .unwrap();
    let mut wrong = 0;
    let mut n = 0;
    for (sp, (time, _)) in t.setpoints().zip(&drone.points[k0..]) {
        // Away from span edges (the 20 ms clock), the light matches the setpoint's state.
        let near_edge =
            drone.lights.iter().any(|l| (l.start_s - time).abs() < 0.05 || (l.end_s - time).abs() < 0.05);
        if !near_edge {
            n += 1;
            wrong += (lit_at(*time) != sp.state.is_lit()) as usize;
        }
    }
    assert!(n > 600);
    assert_eq!(wrong, 0);
}

#[test]
fn limits_are_checked_with_named_errors() {
    let t = common::trajectory("N_0.4x0.6m_fps30_speed0.75_accel0.1");
    let cases: [(ShowLimits, &str); 4] = [
        (ShowLimits { max_speed_xy_mps: 0.1, ..ShowLimits::default() }, "max_speed_xy_mps"),
        (ShowLimits { max_altitude_m: 1.2, ..ShowLimits::default() }, "max_altitude_m"),
        (ShowLimits { max_accel_mps2: 0.01, ..ShowLimits::default() }, "max_accel_mps2"),
        (ShowLimits { max_speed_z_mps: 0.05, ..ShowLimits::default() }, "max_speed_z_mps"),
    ];
    for (limits, field) in cases {
        let opts = SkycOptions { limits, ..SkycOptions::default() };
        let err = show_from_trajectory(&t, &opts).unwrap_err();
        assert!(matches!(err, RenderError::Validation(_)), "{err}");
        assert!(err.is_bad_input());
        assert!(err.to_string().contains(field) && err.to_string().contains("t = "), "{err}");
    }
    let low = SkycOptions { takeoff_altitude_m: 0.1, ..SkycOptions::default() };
    assert!(show_from_trajectory(&t, &low).unwrap_err().to_string().contains("min_flight_altitude_m"));
    let bad = SkycOptions { repeat: 0, ..SkycOptions::default() };
    assert!(show_from_trajectory(&t, &bad).unwrap_err().to_string().contains("repeat"));
    // Writing validates too.
    let (show, _) = show_from_trajectory(&t, &SkycOptions::default()).unwrap();
    let strict = ShowLimits { max_altitude_m: 1.0, ..ShowLimits::default() };
    assert!(write_skyc(&show, &strict, Cursor::new(Vec::new())).is_err());
    assert!(validate_show(&show, &ShowLimits::default()).is_ok());
}

fn zip_of(members: &[(&str, &str)]) -> Vec<u8> {
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    for (name, text) in members {
        zip.start_file(*name, zip::write::SimpleFileOptions::default()).unwrap();
        zip.write_all(text.as_bytes()).unwrap();
    }
    zip.finish().unwrap().into_inner()
}

#[test]
fn reader_follows_refs_and_names_what_is_malformed() {
    // The layout other tools write: the trajectory in its own member, referenced from show.json.
    let show = r#"{"version": 1, "environment": {"type": "indoor"}, "swarm": {"drones": [{"type": "generic",
        "settings": {"name": "d0", "trajectory": {"$ref": "./drones/drone_0/trajectory.json#"}}}]}}"#;
    let traj = r#"{"version": 1, "points": [[0, [0, 0, 0], []], [2, [0, 0, 1], []]], "takeoffTime": 0}"#;
    let parsed = read_skyc(
        Cursor::new(zip_of(&[("show.json", show), ("drones/drone_0/trajectory.json", traj)])),
        "x.skyc",
    )
    .unwrap();
    assert_eq!(parsed.drones[0].points, vec![(0.0, [0.0, 0.0, 0.0]), (2.0, [0.0, 0.0, 1.0])]);
    assert_eq!(parsed.drones[0].home, [0.0, 0.0, 0.0]);

    let err = |bytes: Vec<u8>| read_skyc(Cursor::new(bytes), "x.skyc").unwrap_err().to_string();
    assert!(err(b"not a zip".to_vec()).contains("not a ZIP"));
    assert!(err(zip_of(&[("other.json", "{}")])).contains("show.json"));
    assert!(err(zip_of(&[("show.json", r#"{"version": 2, "swarm": {"drones": []}}"#)]))
        .contains("version must be 1"));
    assert!(err(zip_of(&[("show.json", r#"{"version": 1, "swarm": {"drones": []}}"#)])).contains("empty"));
    assert!(err(zip_of(&[("show.json", r#"{"version": 1, "swarm": {"drones": [{"settings": {}}]}}"#)]))
        .contains("trajectory is missing"));
    let bezier = r#"{"version": 1, "swarm": {"drones": [{"settings": {"trajectory": {"version": 1,
        "points": [[0, [0, 0, 0], []], [1, [1, 0, 1], [[0.5, 0, 0.5]]]]}}}]}}"#;
    assert!(err(zip_of(&[("show.json", bezier)])).contains("control points"));
    let bad_point = r#"{"version": 1, "swarm": {"drones": [{"settings": {"trajectory": {"version": 1, "points": [[0, [0, 0]]]}}}]}}"#;
    assert!(err(zip_of(&[("show.json", bad_point)])).contains("points[0][1]"));
}

#[test]
fn refs_that_multiply_are_refused_quickly() {
    // A hang found reviewing the reader for its fuzz target (issue 31; random bytes do not make a
    // ZIP whose CRCs hold): every `$ref` re-read its member, so a member holding 64 refs to itself,
    // nested to the reader's depth of 8, asked for 64^8 reads from a 1 kB archive. The reads of all
    // members together are now bounded.
    let refs = vec![r#"{"$ref": "x.json"}"#; 64].join(",");
    let x = format!("[{refs}]");
    let show = r#"{"version": 1, "swarm": {"drones": []}, "meta": {"$ref": "x.json"}}"#;
    let started = std::time::Instant::now();
    let err = read_skyc(Cursor::new(zip_of(&[("show.json", show), ("x.json", &x)])), "x.skyc").unwrap_err();
    assert!(err.to_string().contains("$refs"), "{err}");
    assert!(started.elapsed() < std::time::Duration::from_secs(10), "took {:?}", started.elapsed());
}

#[test]
fn every_drone_of_a_show_is_validated_and_named() {
    use fls_render::skyc::{validate_show, Show, ShowDrone};
    let drone = |name: &str, speed: f64| ShowDrone {
        name: name.into(),
        home: [0.0, 0.0, 0.0],
        land_at: [0.0, 0.0, 0.0],
        points: vec![
            (0.0, [0.0, 0.0, 0.0]),
            (1.0, [0.0, 0.0, 1.0]),
            (2.0, [speed, 0.0, 1.0]),
            (3.0, [speed, 0.0, 0.0]),
        ],
        lights: Vec::new(),
    };
    let show = Show {
        title: None,
        environment: "indoor".into(),
        cues: Vec::new(),
        validation: None,
        sources: Vec::new(),
        drones: vec![drone("E 1", 0.5), drone("E 2", 3.0)],
        cameras: Vec::new(),
    };
    let limits = ShowLimits { max_accel_mps2: 100.0, ..ShowLimits::default() };
    let err = validate_show(&show, &limits).unwrap_err().to_string();
    assert!(err.contains("\"E 2\"") && err.contains("horizontal speed"), "{err}");
    let ok = Show { drones: vec![drone("E 1", 0.5), drone("E 2", 0.9)], ..show };
    let stats = validate_show(&ok, &limits).unwrap();
    assert!((stats.max_speed_xy_mps - 0.9).abs() < 1e-9, "{stats:?}");
}

#[test]
fn sizes_match_what_skybrush_servers_encoder_made_of_our_show() {
    // `fls export skyc` of `fls plan E` (defaults), whose .skyb skybrush-server's own encoder
    // built: 12,559 bytes of trajectory, 58 of lights, 12,633 in all (fixtures/README.md).
    let file = std::fs::File::open(common::fixtures().join("E_skybrush_sizes.skyc")).unwrap();
    let show = read_skyc(file, "E_skybrush_sizes.skyc").unwrap();
    let sizes = fls_render::skyc::encoded_sizes(&show.drones[0]);
    assert_eq!(
        (sizes.scale, sizes.trajectory_block_bytes, sizes.light_block_bytes, sizes.skyb_bytes),
        (1, 12_559, 58, 12_633),
        "{sizes:?}"
    );
    assert_eq!(sizes.crazyflie_trajectory_bytes, 12_565);
}

#[test]
fn a_show_faces_the_letter_and_records_studios_validation_keys() {
    let t = common::trajectory("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let opts = SkycOptions::default();
    let (show, _) = show_from_trajectory(&t, &opts).unwrap();
    let bytes = write(&show, &opts.limits);
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes.clone())).unwrap();
    let mut text = String::new();
    zip.by_name("show.json").unwrap().read_to_string(&mut text).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let v = &json["settings"]["validation"];
    assert_eq!(v["maxAccelerationXY"], 5.66);
    assert_eq!(v["maxAccelerationZ"], 5.66);
    assert_eq!(v["minNavAltitude"], 0.3);
    let cam = &json["environment"]["cameras"][0];
    assert_eq!(cam["type"], "perspective");
    assert_eq!(cam["default"], true);
    // In front of the letter (−y), level with its middle, looking along +y: the quaternion turns
    // the −z view axis to +y and keeps +x to the right.
    let p: Vec<f64> = cam["position"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!(p[1] <= -2.0 && (p[2] - 1.3).abs() < 0.05 && p[0].abs() < 0.05, "{p:?}");
    let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        cam["orientation"][0].as_f64().unwrap(),
        cam["orientation"][1].as_f64().unwrap(),
        cam["orientation"][2].as_f64().unwrap(),
        cam["orientation"][3].as_f64().unwrap(),
    ));
    let view = q * nalgebra::Vector3::new(0.0, 0.0, -1.0);
    let up = q * nalgebra::Vector3::new(0.0, 1.0, 0.0);
    let right = q * nalgebra::Vector3::new(1.0, 0.0, 0.0);
    assert!((view - nalgebra::Vector3::y()).norm() < 1e-9, "looks along {view}");
    assert!((up - nalgebra::Vector3::z()).norm() < 1e-9 && (right - nalgebra::Vector3::x()).norm() < 1e-9);
    let back = read_skyc(Cursor::new(bytes), "E").unwrap();
    assert_eq!(back.cameras, show.cameras);
    assert_eq!(back.validation, show.validation);
}

/// Where a piecewise-linear keyframe path puts the drone at time `t`.
fn at(points: &[(f64, [f64; 3])], t: f64) -> [f64; 3] {
    let k = points.partition_point(|(u, _)| *u < t).clamp(1, points.len() - 1);
    let ((t0, a), (t1, b)) = (points[k - 1], points[k]);
    let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * s)
}

#[test]
fn a_crazyflie_show_must_fit_4_kib_and_simplifying_fits_it_within_the_tolerance() {
    let t = common::trajectory("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let limits = ShowLimits { crazyflie: true, ..ShowLimits::default() };
    let full = SkycOptions { limits: limits.clone(), ..SkycOptions::default() };
    let err = show_from_trajectory(&t, &full).unwrap_err().to_string();
    assert!(
        err.contains("Crazyflie's trajectory memory") && err.contains("4096") && err.contains("--simplify"),
        "{err}"
    );
    let every = show_from_trajectory(&t, &SkycOptions::default()).unwrap().0;
    let small = SkycOptions { simplify_tolerance_m: 0.002, ..full };
    let (show, stats) = show_from_trajectory(&t, &small).unwrap();
    assert!(stats.max_crazyflie_trajectory_bytes <= 4096, "{stats:?}");
    let (kept, all) = (&show.drones[0].points, &every.drones[0].points);
    assert!(kept.len() * 4 < all.len(), "{} of {} keyframes kept", kept.len(), all.len());
    // Every keyframe of the full show is within 2 mm of the simplified path at its time, and the
    // kept ones are the full show's own (same whole-millisecond times).
    let worst = all
        .iter()
        .map(|(t, p)| {
            let q = at(kept, *t);
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0f64, f64::max);
    assert!(worst <= 0.002 + 1e-12, "worst {worst} m");
    assert!(kept.iter().all(|k| all.contains(k)));
    assert_eq!(show.drones[0].lights, every.drones[0].lights, "the light program does not change");
}

#[test]
fn a_show_too_big_for_one_block_is_refused() {
    let t = common::trajectory("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let err = show_from_trajectory(&t, &SkycOptions { repeat: 20, ..SkycOptions::default() })
        .unwrap_err()
        .to_string();
    assert!(err.contains("binary show format") && err.contains("65535"), "{err}");
}
