//! Property tests of the numerical building blocks (proptest, default 256 cases each).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fls_sim::battery::{cell_ocv_v, soc_from_cell_ocv, Battery, BatterySpec};
use fls_sim::control::{shape_pos_vel_accel, sqrt_controller, ShaperLimits};
use proptest::prelude::*;

proptest! {
    /// The square-root controller never asks for more than the error can absorb in one step, keeps
    /// the error's sign, and is linear inside its linear band.
    #[test]
    fn sqrt_controller_is_bounded_and_signed(
        error in -5.0f64..5.0, p in 0.0f64..20.0, lim in 0.0f64..20.0, dt in 0.0001f64..0.1
    ) {
        let out = sqrt_controller(error, p, lim, dt);
        prop_assert!(out.abs() <= error.abs() / dt + 1e-12);
        prop_assert!(out * error >= 0.0);
        if lim > 0.0 && p > 0.0 && error.abs() <= lim / (p * p) {
            prop_assert!((out - (error * p).clamp(-error.abs() / dt, error.abs() / dt)).abs() < 1e-12);
        }
    }

    /// State of charge ↔ resting voltage round-trips, and the voltage rises with the charge.
    #[test]
    fn ocv_table_is_monotonic_and_invertible(a in 0.0f64..1.0, b in 0.0f64..1.0) {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        prop_assert!(cell_ocv_v(lo) <= cell_ocv_v(hi));
        prop_assert!((soc_from_cell_ocv(cell_ocv_v(a)) - a).abs() < 1e-9);
    }

    /// Under load the terminal voltage is below the resting voltage, and more load sags more.
    #[test]
    fn sag_grows_with_load(v0 in 6.6f64..8.4, p1 in 0.0f64..100.0, p2 in 0.0f64..100.0) {
        let b = Battery::from_open_circuit_v(BatterySpec::default(), v0);
        let (lo, hi) = if p1 < p2 { (p1, p2) } else { (p2, p1) };
        let (mut b1, mut b2) = (b, b);
        let v_lo = b1.draw(lo, 0.0);
        let v_hi = b2.draw(hi, 0.0);
        prop_assert!(v_hi <= v_lo + 1e-12);
        prop_assert!(v_lo <= b.open_circuit_v() + 1e-12);
    }

    /// The vertical shaper reaches any step within its limits and never exceeds its acceleration
    /// limit.
    #[test]
    fn shaper_reaches_steps_within_limits(step in -2.0f64..2.0) {
        let lim = ShaperLimits { vel_min: -1.5, vel_max: 2.5, accel_min: -1.0, accel_max: 1.0, jerk_max: 5.0 };
        let (mut p, mut v, mut a) = (0.0f64, 0.0f64, 0.0f64);
        let dt = 0.0025;
        for _ in 0..8000 {
            p += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
            shape_pos_vel_accel(step, 0.0, 0.0, p, v, &mut a, &lim, dt);
            prop_assert!(a.abs() <= 1.0 + 1e-9);
            prop_assert!((-1.5 - 1e-6..=2.5 + 1e-6).contains(&v));
        }
        prop_assert!((p - step).abs() < 2e-3, "{} vs {}", p, step);
    }
}
