//! An experiment through the library: refused requests never fly or write, and a short run writes
//! every file with the settings it flew.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fls_lab::{Ending, Experiment, FleetRequest, PlanRequest};
use fls_offboard::preflight::FlightVolume;
use fls_offboard::tracking::Levers;
use fls_offboard::{Localization, Pipeline};

fn experiment(letters: &str) -> Experiment {
    Experiment {
        letters: letters.into(),
        repeat: 1,
        seed: 1,
        localization: Some(Localization::Truth),
        marker_side_m: 0.04,
        map: None,
        attitude_error_deg: 0.3,
        pipeline: Pipeline::Fls,
        levers: Levers::DEFAULT.into(),
        planner: PlanRequest::default(),
        initial_battery_v: None,
        localization_blackout: None,
        disturbances: true,
        params: fls_core::params::Params::fls_default(),
        volume: FlightVolume { takeoff_altitude_m: 1.0, max_altitude_m: 2.5, max_lateral_m: 1.5 },
        attribute: false,
        led: Default::default(),
        led_source: "--led-color/--led-brightness".into(),
        fleet: FleetRequest::default(),
    }
}

#[test]
fn impossible_requests_are_refused_as_bad_input_naming_the_setting() {
    let cases: Vec<(Experiment, &str)> = vec![
        (Experiment { repeat: 0, ..experiment("N") }, "--repeat 0"),
        (
            Experiment {
                localization: Some(Localization::Camera),
                fleet: FleetRequest { fls: 2, ..FleetRequest::default() },
                ..experiment("N")
            },
            "--localization camera with --fls 2",
        ),
        (
            Experiment {
                attribute: true,
                fleet: FleetRequest { fls: 2, ..FleetRequest::default() },
                ..experiment("N")
            },
            "--attribute with --fls 2",
        ),
        (Experiment { pipeline: Pipeline::Paper, levers: "ff".into(), ..experiment("N") }, "--levers ff"),
        (Experiment { levers: "warp".into(), ..experiment("N") }, "--levers"),
        (Experiment { letters: "N#".into(), ..experiment("N") }, "#"),
        (
            Experiment {
                volume: FlightVolume { takeoff_altitude_m: 1.0, max_altitude_m: 1.2, max_lateral_m: 1.5 },
                ..experiment("N")
            },
            "N",
        ),
    ];
    for (e, needle) in cases {
        let err = e.prepare().err().unwrap_or_else(|| panic!("{needle}: accepted"));
        assert!(err.is_bad_input(), "{needle}: {err}");
        assert!(err.to_string().contains(needle), "{needle}: {err}");
    }
}

#[test]
fn the_fls_pipeline_keeps_the_papers_timing_and_per_letter_speeds() {
    let prepared = experiment("NO").prepare().unwrap();
    let [n, o] = prepared.plans() else { panic!("two plans") };
    assert_eq!((n.settings.speed_mps, n.settings.accel_mps2), (0.75, 0.1));
    assert_eq!((o.settings.speed_mps, o.settings.accel_mps2), (0.25, 0.0));
    assert_eq!(n.settings.profile, fls_mopl::Profile::Reference);
    assert!(prepared.progress_ticks() > 10 * 20);
}

#[test]
fn a_drawing_is_one_plan_named_by_its_file_with_the_exact_profile() {
    // The exact profile's speed limit from curvature, since a drawing has no paper timing to keep.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("wave.svg");
    let wave = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 50">
        <path d="M 0 25 C 25 -25, 25 75, 50 25 S 75 -25, 100 25" stroke="black" fill="none"/></svg>"#;
    std::fs::write(&file, wave).unwrap();
    let planner = PlanRequest { drawing: Some(file), ..PlanRequest::default() };
    let prepared = Experiment { planner, ..experiment("NOSE") }.prepare().unwrap();
    let [plan] = prepared.plans() else { panic!("one plan") };
    assert_eq!(plan.name, "wave");
    assert_eq!(plan.settings.profile, fls_mopl::Profile::Exact);
    assert_eq!(plan.path.counts().lit, 1, "one smooth stroke");
}

#[test]
fn a_run_writes_each_letters_files_and_the_runs_summary() {
    let dir = tempfile::tempdir().unwrap();
    let prepared = experiment("L").prepare().unwrap();
    let outcome = prepared.run(dir.path(), &indicatif::ProgressBar::hidden()).unwrap();
    assert!(matches!(outcome.ending(), Ending::Flown(_)), "{:?}", outcome.ending());
    for f in ["trajectory.json", "flight.csv", "vicon.json", "summary.json"] {
        assert!(dir.path().join("L").join(f).is_file(), "{f}");
    }
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    assert_eq!(run["format"], "fls-illuminate-run");
    assert_eq!(run["pipeline"], "fls");
    assert_eq!(run["letters"][0]["letter"], "L");
    let delta = run["letters"][0]["delta_traj_mm"].as_f64().unwrap();
    assert!(delta > 0.0 && delta < 50.0, "Δ_Traj {delta} mm");
    assert_eq!(outcome.table.len(), 1);
    assert!(outcome.markdown.contains("| L |"), "{}", outcome.markdown);
    assert_eq!(std::fs::read_to_string(dir.path().join("table.md")).unwrap(), outcome.markdown);
}

#[test]
fn the_battery_checks_flight_time_estimate_agrees_with_the_simulator() {
    // One pass of the paper's pipeline, two with the fls pipeline's rehearsal, a text with two
    // FLSs: the estimate the battery check takes is within 2 s of the simulated flight.
    let text = PlanRequest { text: Some("ab".into()), ..PlanRequest::default() };
    let cases = [
        Experiment { pipeline: Pipeline::Paper, ..experiment("N") },
        Experiment { repeat: 2, ..experiment("N") },
        Experiment {
            letters: String::new(),
            planner: text,
            fleet: FleetRequest { fls: 2, ..FleetRequest::default() },
            ..experiment("")
        },
    ];
    for e in cases {
        let prepared = e.prepare().unwrap();
        let estimate = prepared.estimated_flight_s(0).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let outcome = prepared.run(dir.path(), &indicatif::ProgressBar::hidden()).unwrap();
        let summary: serde_json::Value = serde_json::from_str(&outcome.json).unwrap();
        let letter =
            if summary["fleets"][0].is_object() { &summary["fleets"][0] } else { &summary["letters"][0] };
        let flown = letter["flight_s"].as_f64();
        let flown = flown.unwrap_or_else(|| panic!("no flight_s in {letter}"));
        eprintln!("{:?}: estimated {estimate:.1} s, flown {flown:.1} s", e.letters);
        assert!(
            (estimate - flown).abs() < 2.0,
            "{}: estimated {estimate:.1} s, flown {flown:.1} s",
            e.letters
        );
    }
}
