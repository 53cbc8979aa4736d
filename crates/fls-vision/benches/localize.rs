//! Per-frame localization cost on the fixture frames (reference data set, 640×480), frames
//! preloaded (decode excluded): our pipeline with and without the attitude prior, the reference
//! pipeline, and blob detection alone. Run: `cargo bench -p fls-vision --bench localize`.

#![allow(clippy::expect_used, clippy::unwrap_used, missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use fls_vision::source::{list_frames, load_gray};
use fls_vision::{AttitudePrior, BlobDetector, BlobParams, CameraConfig, Localizer, LocalizerParams, Method};
use std::path::Path;

fn fixtures() -> (CameraConfig, Vec<fls_vision::GrayFrame>, Vec<AttitudePrior>) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let cfg = CameraConfig::load(&dir.join("innomaker_gs_camera_config.json")).expect("config");
    let files = list_frames(&[dir.join("frames")]).expect("frames");
    let frames: Vec<_> = files.iter().map(|f| load_gray(f).expect("frame")).collect();
    let gt: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ground_truth.json")).expect("gt"))
            .expect("json");
    let priors = gt["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| {
            let rpy = &f["roll_pitch_yaw_deg"];
            AttitudePrior {
                roll_rad: rpy[0].as_f64().unwrap_or(0.0).to_radians(),
                pitch_rad: rpy[1].as_f64().unwrap_or(0.0).to_radians(),
            }
        })
        .collect();
    (cfg, frames, priors)
}

fn bench(c: &mut Criterion) {
    let (cfg, frames, priors) = fixtures();
    let n = frames.len() as u64;
    let mut g = c.benchmark_group("per_frame");
    g.sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    g.throughput(criterion::Throughput::Elements(n));
    let mut fls = Localizer::new(&cfg, LocalizerParams::default()).expect("localizer");
    g.bench_function("fls_no_prior_14_frames", |b| {
        b.iter(|| {
            for f in &frames {
                std::hint::black_box(fls.process(&f.view(), None));
            }
        })
    });
    g.bench_function("fls_with_prior_14_frames", |b| {
        b.iter(|| {
            for (f, p) in frames.iter().zip(&priors) {
                std::hint::black_box(fls.process(&f.view(), Some(*p)));
            }
        })
    });
    let mut reference =
        Localizer::new(&cfg, LocalizerParams { method: Method::Reference, ..LocalizerParams::default() })
            .expect("localizer");
    g.bench_function("reference_14_frames", |b| {
        b.iter(|| {
            for f in &frames {
                std::hint::black_box(reference.process(&f.view(), None));
            }
        })
    });
    let mut det = BlobDetector::new(BlobParams::default()).expect("detector");
    g.bench_function("blobs_only_14_frames", |b| {
        b.iter(|| {
            for f in &frames {
                std::hint::black_box(det.detect(&f.view()));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
