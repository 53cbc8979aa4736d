//! Property tests (proptest, fixed case counts): the encoders round-trip, and a long exposure of
//! any random lit/dark polyline lights only pixels near its lit steps.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fls_render::exposure::long_exposure;
use fls_render::frames::BakedAnimation;
use fls_render::skyc::{decode_light_program, encode_light_program, LightSpan};
use fls_render::LongExposureOptions;
use nalgebra::Point3;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn light_programs_decode_to_what_was_encoded_on_the_20_ms_clock(
        spans in proptest::collection::vec((0.0f64..30.0, any::<[u8; 3]>()), 1..20)
    ) {
        let mut t = 0.0;
        let spans: Vec<LightSpan> = spans.into_iter().map(|(d, color)| {
            let s = LightSpan { start_s: t, end_s: t + d, color };
            t += d;
            s
        }).collect();
        let bytes = encode_light_program(&spans);
        let decoded = decode_light_program(&bytes, "p").unwrap();
        // Encoding the decoded spans gives the same bytes: decoding loses nothing but the rounding.
        prop_assert_eq!(encode_light_program(&decoded), bytes);
        // Every boundary moved by at most half a tick (10 ms).
        let end = decoded.last().map_or(0.0, |s| s.end_s);
        prop_assert!((end - (t * 50.0).round() / 50.0).abs() < 1e-9);
        for s in &decoded {
            prop_assert!(s.end_s > s.start_s);
        }
    }

    #[test]
    fn baked_frames_round_trip(points in proptest::collection::vec((-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0, any::<bool>()), 2..60)) {
        let mut anim = BakedAnimation::default();
        for (k, (x, y, z, on)) in points.iter().enumerate() {
            let led = if *on { [1.0, 0.5, 0.0] } else { [0.0; 3] };
            anim.frames.insert(k as u32 + 1, fls_render::frames::BakedFrame { pos: [*x, *y, *z], led });
        }
        let back = BakedAnimation::from_json(&anim.to_json(), "p").unwrap();
        prop_assert_eq!(back.frames.len(), anim.frames.len());
        for (a, b) in anim.frames.values().zip(back.frames.values()) {
            for i in 0..3 {
                prop_assert!((a.pos[i] - b.pos[i]).abs() < 1e-12);
            }
            prop_assert_eq!(a.led_on(), b.led_on());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    #[test]
    fn long_exposure_lights_only_near_lit_steps(
        points in proptest::collection::vec((-0.3f64..0.3, 0.0f64..0.6, any::<bool>()), 2..40)
    ) {
        prop_assume!(points.iter().skip(1).any(|p| p.2));
        let light: Vec<(Point3<f64>, bool)> = points.iter().map(|(x, z, on)| (Point3::new(*x, 0.0, *z), *on)).collect();
        let opts = LongExposureOptions { width_px: 120, height_px: 160, margin_px: 12.0, core_width_px: 2.0, glow_width_px: 8.0, ..LongExposureOptions::default() };
        let exposure = long_exposure(&light, &opts).unwrap();
        // Distance (px) from a pixel centre to the nearest lit step.
        let mut steps: Vec<((f64, f64), (f64, f64))> = light.windows(2).filter(|w| w[1].1).map(|w| (exposure.map.px(&w[0].0), exposure.map.px(&w[1].0))).collect();
        // A lit first sample has no step into it: it is drawn as a dot.
        if light[0].1 {
            let p = exposure.map.px(&light[0].0);
            steps.push((p, p));
        }
        let dist = |x: f64, y: f64| steps.iter().map(|(a, b)| {
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len2 = dx * dx + dy * dy;
            let s = if len2 > 0.0 { (((x - a.0) * dx + (y - a.1) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
            (x - a.0 - s * dx).hypot(y - a.1 - s * dy)
        }).fold(f64::INFINITY, f64::min);
        for y in 0..160u32 {
            for x in 0..120u32 {
                let p = exposure.pixmap.pixel(x, y).unwrap();
                if p.red().max(p.green()).max(p.blue()) > 0 {
                    let d = dist(x as f64 + 0.5, y as f64 + 0.5);
                    prop_assert!(d <= opts.glow_width_px / 2.0 + 1.5, "lit pixel ({x}, {y}) is {d:.1} px from the lit path");
                }
            }
        }
    }
}
