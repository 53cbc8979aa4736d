//! Inputs that `scripts/fuzz` found (docs/notes/fuzzing.md), kept as regression tests: each must
//! get an error, quickly, instead of what it did before.

use std::time::{Duration, Instant};

use fls_mopl::{plan_shape, PlanError, PlannerSettings};

fn fixture(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fuzz").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn a_stroke_kilometres_long_is_refused_before_it_is_sampled() {
    // Found by the `strokes` target (a timeout, then a slow unit): a 3-point stroke in metres
    // reaching 6.7 km out (within MAX_COORDINATE) took 16 s to plan in a release build (534 000
    // samples at tens of µs each), a 5-point one 4.6 km long 6.6 s; fuzzing stopped at 10 s.
    for name in ["strokes_6.7km_stroke.json", "strokes_4.6km_spline.json"] {
        let shape = fls_mopl::letters::parse_strokes(&fixture(name), name, name).unwrap();
        let started = Instant::now();
        let err = plan_shape(&shape, &PlannerSettings::default()).unwrap_err();
        assert!(matches!(err, PlanError::TooLong { .. }), "{name}: {err}");
        assert!(err.to_string().contains("setpoints"), "{err}");
        assert!(started.elapsed() < Duration::from_secs(1), "{name}: {:?}", started.elapsed());
    }
}

#[test]
fn the_longest_plan_allowed_still_plans() {
    // The bound is far above any letter: a 60 m straight stroke at the defaults plans.
    let text = r#"{"frame": "metres", "strokes": [[[0, 0, 0], [60, 0, 0]]]}"#;
    let shape = fls_mopl::letters::parse_strokes(text, "line", "line.json").unwrap();
    assert!(plan_shape(&shape, &PlannerSettings::default()).is_ok());
}
