//! `--profile reference` against the original planner's golden outputs (tests/fixtures, copied from
//! shared/reference/mopl): same fragments, states and setpoint counts; every position and velocity
//! within 1e-4; the reference `duration` and animation data likewise; segment counts of all 26
//! letters.

use std::path::{Path, PathBuf};

use fls_core::trajectory::Animation;
use fls_core::Trajectory;
use fls_mopl::{letters, plan_shape, reference_name, PlannerSettings, Profile};

const TOL: f64 = 1e-4;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn cases() -> Vec<(char, PlannerSettings)> {
    let mut out = Vec::new();
    for letter in ['N', 'E', 'S', 'O'] {
        for (speed, accel) in [(0.75, 0.1), (0.25, 0.0)] {
            out.push((
                letter,
                PlannerSettings {
                    fps: 30.0,
                    speed_mps: speed,
                    accel_mps2: accel,
                    profile: Profile::Reference,
                    ..Default::default()
                },
            ));
        }
    }
    out
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn reference_profile_matches_every_golden_trajectory() {
    for (letter, settings) in cases() {
        let name = reference_name(&letter.to_string(), &settings);
        let want = Trajectory::read_reference_file(&fixtures().join(format!("trajectory_data/{name}.json")))
            .unwrap();
        let got = plan_shape(&letters::builtin(letter).unwrap(), &settings).unwrap().trajectory;
        assert_eq!(got.fps, want.fps, "{name}");
        assert!(
            max_diff(got.start_position.coords.as_slice(), want.start_position.coords.as_slice()) <= TOL,
            "{name}"
        );
        assert_eq!(got.fragments.len(), want.fragments.len(), "{name}: fragment count");
        let mut worst: f64 = 0.0;
        for (i, (g, w)) in got.fragments.iter().zip(&want.fragments).enumerate() {
            assert_eq!(g.state, w.state, "{name} fragment {i}");
            assert_eq!(g.positions.len(), w.positions.len(), "{name} fragment {i}: setpoints");
            for (p, q) in g.positions.iter().zip(&w.positions) {
                worst = worst.max((p - q).abs().max());
            }
            for (p, q) in g.velocities.iter().zip(&w.velocities) {
                worst = worst.max((p - q).abs().max());
            }
        }
        assert!(worst <= TOL, "{name}: max difference {worst}");
        assert!((got.reference_duration_s - want.reference_duration_s).abs() <= TOL, "{name}: duration");
    }
}

#[test]
fn animation_data_matches_golden() {
    for (letter, settings) in cases() {
        let name = reference_name(&letter.to_string(), &settings);
        let file = std::fs::File::open(fixtures().join(format!("animation_data/{name}.json"))).unwrap();
        let want = Animation::read_json(file, &name).unwrap();
        let got = plan_shape(&letters::builtin(letter).unwrap(), &settings).unwrap().animation();
        assert_eq!(got.segments.len(), want.segments.len());
        for ((gs, gp), (ws, wp)) in got.segments.iter().zip(&want.segments) {
            assert_eq!(gs, ws);
            assert_eq!(gp.len(), wp.len(), "{name}");
            for (p, q) in gp.iter().zip(wp) {
                assert!((p - q).abs().max() <= TOL, "{name}: {p} vs {q}");
            }
        }
        assert!((got.duration_s - want.duration_s).abs() <= TOL);
    }
}

#[test]
fn golden_files_round_trip_through_our_writer_without_loss() {
    for entry in std::fs::read_dir(fixtures().join("trajectory_data")).unwrap() {
        let path = entry.unwrap().path();
        let t = Trajectory::read_reference_file(&path).unwrap();
        let mut buf = Vec::new();
        t.write_reference_json(&mut buf).unwrap();
        let back = Trajectory::read_reference_json(buf.as_slice(), "round trip").unwrap();
        assert_eq!(back, t, "{}", path.display());
    }
}

#[test]
fn segment_counts_of_all_26_letters_match_the_original() {
    let text = std::fs::read_to_string(fixtures().join("segment_counts.json")).unwrap();
    let want: serde_json::Value = serde_json::from_str(&text).unwrap();
    for c in letters::builtin_letters() {
        let plan = plan_shape(&letters::builtin(c).unwrap(), &PlannerSettings::default()).unwrap();
        let counts = serde_json::to_value(plan.path.counts()).unwrap();
        assert_eq!(counts, want["counts"][c.to_string()], "{c}");
    }
}

#[test]
fn planned_trajectories_survive_write_and_read_exactly() {
    for profile in [Profile::Exact, Profile::Reference] {
        for accel in [0.0, 0.1] {
            let settings = PlannerSettings { profile, accel_mps2: accel, ..Default::default() };
            for c in letters::builtin_letters() {
                let t = plan_shape(&letters::builtin(c).unwrap(), &settings).unwrap().trajectory;
                let mut buf = Vec::new();
                t.write_reference_json(&mut buf).unwrap();
                assert_eq!(Trajectory::read_reference_json(buf.as_slice(), "json").unwrap(), t, "{c} json");
                let mut csv = Vec::new();
                t.write_csv(&mut csv).unwrap();
                // The CSV keeps every setpoint and its state exactly; it has no fragment column (the
                // contract's header), so consecutive fragments of one state read back as one.
                let back = Trajectory::read_csv(csv.as_slice(), "csv").unwrap();
                let flat = |t: &Trajectory| {
                    t.setpoints().map(|s| (s.position, s.velocity, s.state)).collect::<Vec<_>>()
                };
                assert_eq!(flat(&back), flat(&t), "{c} csv");
                assert_eq!(back.start_position, t.start_position);
            }
        }
    }
}
