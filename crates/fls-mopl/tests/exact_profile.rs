//! Property tests of `--profile exact` over random strokes and settings: the speed never exceeds
//! `speed` (+1e-9), the speed along the path never changes by more than `accel·τ` (+1e-9) between
//! setpoints in trapezoid mode, every fragment starts and ends exactly at its segment's ends, and
//! every setpoint lies on the writing path.

use fls_core::SegmentState;
use fls_mopl::letters::{Shape, StrokeFrame};
use fls_mopl::path::Curve;
use fls_mopl::{letters, plan_shape, PlannerSettings, Profile};
use nalgebra::Point3;
use proptest::prelude::*;

fn stroke_strategy() -> impl Strategy<Value = Vec<Point3<f64>>> {
    // 2–7 control points in a 1 m box, consecutive ones at least 2 cm apart.
    prop::collection::vec((0.0..1.0f64, 0.0..1.0f64), 2..7)
        .prop_map(|v| v.into_iter().map(|(x, z)| Point3::new(x, 0.0, z)).collect::<Vec<_>>())
        .prop_filter("distinct consecutive points", |s| s.windows(2).all(|w| (w[1] - w[0]).norm() > 0.02))
}

fn settings_strategy() -> impl Strategy<Value = PlannerSettings> {
    (10.0..120.0f64, 0.05..1.5f64, prop_oneof![Just(0.0), 0.02..2.0f64]).prop_map(|(fps, speed, accel)| {
        PlannerSettings {
            fps,
            speed_mps: speed,
            accel_mps2: accel,
            profile: Profile::Exact,
            ..Default::default()
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    #[test]
    fn exact_profile_keeps_limits_and_hits_ends(
        strokes in prop::collection::vec(stroke_strategy(), 1..4),
        settings in settings_strategy(),
    ) {
        let shape = Shape { name: "P".into(), strokes, frame: StrokeFrame::Metres };
        let plan = plan_shape(&shape, &settings).unwrap();
        let tau = settings.tau_s();
        let distances = plan.distances_m.clone().unwrap();
        for (seg_index, (seg, samples)) in plan.path.segments.iter().zip(&plan.samples).enumerate() {
            // Ends exactly at the segment's control points.
            prop_assert_eq!(samples[0], seg.control_points[0]);
            prop_assert_eq!(*samples.last().unwrap(), *seg.control_points.last().unwrap());
            // On the path: sample k is the curve's point at distance d_k, the distances run from 0
            // to the curve's length without going back, and along them the speed and the speed
            // change keep their limits (this is the profile itself; chords are checked below).
            let d = &distances[seg_index];
            prop_assert_eq!(d.len(), samples.len());
            prop_assert_eq!(d[0], 0.0);
            prop_assert_eq!(*d.last().unwrap(), seg.curve.length());
            for (k, p) in samples.iter().enumerate().skip(1).take(samples.len().saturating_sub(2)) {
                prop_assert!((seg.curve.point_at_length(d[k]) - p).norm() < 1e-12);
            }
            let along: Vec<f64> = std::iter::once(0.0)
                .chain(d.windows(2).map(|w| (w[1] - w[0]) / tau))
                .chain(std::iter::once(0.0))
                .collect();
            for v in &along {
                prop_assert!(*v >= -1e-12 && *v <= settings.speed_mps + 1e-9, "speed {v}");
            }
            if settings.accel_mps2 > 0.0 {
                for w in along.windows(2) {
                    prop_assert!((w[1] - w[0]).abs() <= settings.accel_mps2 * tau + 1e-9, "{:?}", w);
                }
            }
            // Chord speeds never exceed the limit (chords are never longer than arcs).
            for w in samples.windows(2) {
                prop_assert!((w[1] - w[0]).norm() / tau <= settings.speed_mps + 1e-9);
            }
            if settings.accel_mps2 > 0.0 {
                if let Curve::Line { .. } = seg.curve {
                    // On a straight segment chord = arc, so speed changes are the profile's own.
                    let speeds: Vec<f64> = std::iter::once(0.0)
                        .chain(samples.windows(2).map(|w| (w[1] - w[0]).norm() / tau))
                        .chain(std::iter::once(0.0))
                        .collect();
                    for w in speeds.windows(2) {
                        prop_assert!((w[1] - w[0]).abs() <= settings.accel_mps2 * tau + 1e-9, "{:?}", w);
                    }
                }
            }
        }
    }

    #[test]
    fn exact_profile_distances_keep_accel_on_curves(
        length in 0.05..3.0f64, speed in 0.05..1.5f64, accel in 0.02..2.0f64, fps in 10.0..120.0f64,
        kappa in 0.0..200.0f64,
    ) {
        let tau = 1.0 / fps;
        let d = fls_mopl::profile::exact_distances_curved(length, speed, accel, tau, 1000, |s| {
            if s > length / 3.0 && s < 2.0 * length / 3.0 { kappa } else { 0.0 }
        });
        prop_assert_eq!(d[0], 0.0);
        prop_assert_eq!(*d.last().unwrap(), length);
        let speeds: Vec<f64> = std::iter::once(0.0)
            .chain(d.windows(2).map(|w| (w[1] - w[0]) / tau))
            .chain(std::iter::once(0.0))
            .collect();
        for s in &speeds { prop_assert!(*s <= speed + 1e-9 && *s >= -1e-12); }
        for w in speeds.windows(2) { prop_assert!((w[1] - w[0]).abs() <= accel * tau + 1e-9, "{:?}", w); }
    }
}

#[test]
fn every_builtin_letter_hits_its_stroke_ends_exactly() {
    let settings = PlannerSettings { fps: 30.0, speed_mps: 0.5, accel_mps2: 0.25, ..Default::default() };
    for c in letters::builtin_letters() {
        let plan = plan_shape(&letters::builtin(c).unwrap(), &settings).unwrap();
        let pts = plan.trajectory.all_points();
        for stroke in plan.centred_control_points() {
            for end in [stroke[0], *stroke.last().unwrap()] {
                assert!(pts.contains(&end), "{c}: stroke end {end} is not a setpoint");
            }
        }
        // Lit fragments are exactly the lit segments.
        let lit = plan.trajectory.fragments.iter().filter(|f| f.state == SegmentState::Lit).count();
        assert_eq!(lit, plan.path.counts().lit);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Arc-length inversion: the curve's length from its start to the point at distance s is s.
    #[test]
    fn point_at_length_inverts_arc_length(stroke in stroke_strategy(), frac in 0.0..1.0f64) {
        prop_assume!(stroke.len() >= 3);
        let curve = Curve::through(&stroke, 0).unwrap();
        let Curve::Spline(c) = &curve else { unreachable!() };
        let s = frac * c.length();
        let u = c.u_at_length(s);
        let along = fls_mopl::spline::adaptive_simpson(&|x| c.speed(x), 0.0, u, 1e-13);
        prop_assert!((along - s).abs() < 1e-9, "{along} vs {s}");
    }
}
