//! Planning speed: all 26 letters with trajectories at 30 fps, the paper's settings.
//!
//! `cargo bench -p fls-mopl --bench plan`; the figures are recorded in docs/benchmarks.md next to
//! the original Python planner's (0.35–0.47 s for the 26 letters, N alone 1.8–3.3 ms).

#![allow(missing_docs)] // criterion_group! generates undocumented items
#![allow(clippy::expect_used)] // a bench that cannot plan a built-in letter has nothing to measure

use criterion::{criterion_group, criterion_main, Criterion};
use fls_mopl::{letters, plan_shape, PlannerSettings, Profile};

fn bench(c: &mut Criterion) {
    let shapes = letters::shapes_for_text("ABCDEFGHIJKLMNOPQRSTUVWXYZ").expect("built-in letters");
    for profile in [Profile::Reference, Profile::Exact] {
        let settings = PlannerSettings { profile, ..Default::default() };
        c.bench_function(&format!("plan_26_letters_{}", profile.as_str()), |b| {
            b.iter(|| {
                for s in &shapes {
                    std::hint::black_box(plan_shape(s, &settings).expect("plan"));
                }
            })
        });
        // Writing their trajectory files (the reference JSON, into memory): what `fls plan A…Z -o
        // DIR` does after planning, before the file system.
        let plans: Vec<_> = shapes.iter().map(|s| plan_shape(s, &settings).expect("plan")).collect();
        c.bench_function(&format!("write_26_letters_{}", profile.as_str()), |b| {
            let mut buf = Vec::new();
            b.iter(|| {
                for p in &plans {
                    buf.clear();
                    p.trajectory.append_reference_json(&mut buf).expect("write");
                    std::hint::black_box(&buf);
                }
            })
        });
        let n = letters::builtin('N').expect("N");
        c.bench_function(&format!("plan_N_{}", profile.as_str()), |b| {
            b.iter(|| std::hint::black_box(plan_shape(&n, &settings).expect("plan")))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
