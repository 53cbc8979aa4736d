//! Δ_Traj on a flight-sized problem: 10⁴ flown samples against 10³ trajectory points (points and
//! polyline forms). Results: docs/benchmarks.md.
#![allow(clippy::unwrap_used, clippy::expect_used)]
// criterion_group! defines an undocumented `pub fn`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use fls_metric::{compare, DeltaOptions, TargetShape, TrajectoryTarget};
use nalgebra::Point3;

fn letter_like(n: usize, wobble: f64) -> Vec<Point3<f64>> {
    // A closed curve 0.4 × 0.6 m in the x–z plane (flat, y = 0 for the plan), like a letter O.
    (0..n)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / n as f64;
            let r = 1.0 + wobble * (7.0 * a).sin();
            Point3::new(0.2 * r * a.cos(), wobble * (3.0 * a).cos(), 0.3 + 0.3 * r * a.sin())
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let target = TrajectoryTarget::from_points(letter_like(1_000, 0.0));
    let flown = letter_like(10_000, 0.01);
    let mut g = c.benchmark_group("delta_traj_10k_x_1k");
    g.bench_function("points", |b| b.iter(|| compare(&flown, &target, &DeltaOptions::default()).unwrap()));
    let poly = DeltaOptions { shape: TargetShape::Polyline, ..Default::default() };
    g.bench_function("polyline", |b| b.iter(|| compare(&flown, &target, &poly).unwrap()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
