//! Motion profiles: where along a segment the setpoints fall, every τ.
//!
//! Two implementations stand behind `--profile`:
//! - [`exact_distances`]: the analytic trapezoid (or constant speed) with its duration rounded up
//!   to a whole number of τ and its peak speed lowered to fit, sampled exactly at k·τ, ending exactly
//!   at the segment's length;
//! - [`reference_distances`]: the original planner's step-by-step rule (reference/mopl/ALGORITHM.md),
//!   including its quirks, so its trajectories can be regenerated.

/// The original's tolerance on distances.
const EPS: f64 = 1e-6;

/// The original planner's motion rule (accel > 0): distances along a segment of length `length_m`,
/// one per τ = `dt_s`, from rest to rest. Reproduces every step of the original, including its
/// use of the formula's peak speed for the deceleration and the final jump to `length_m`.
pub fn reference_distances(length_m: f64, speed_mps: f64, accel_mps2: f64, dt_s: f64) -> Vec<f64> {
    let (l, a, dt) = (length_m, accel_mps2, dt_s);
    let mut v_max = speed_mps;
    let mut s_acc = v_max * v_max / (2.0 * a);
    if 2.0 * s_acc >= l {
        v_max = (a * l).sqrt();
        s_acc = l / 2.0;
    }
    let s_dec = s_acc;
    let mut out = vec![0.0];
    let (mut d, mut v) = (0.0_f64, 0.0_f64);
    while d < s_acc - EPS {
        v += a * dt;
        d += v * dt;
        out.push(d.min(l));
    }
    let s_cruise = l - s_acc - s_dec;
    if s_cruise > EPS {
        let steps = ((s_cruise / v_max) / dt).ceil() as usize;
        for _ in 0..steps {
            d += v_max * dt;
            if d >= l - EPS {
                out.push(l);
                break;
            }
            out.push(d);
        }
    }
    v = v_max;
    while d < l - EPS {
        v = (v - a * dt).max(0.0);
        if v < EPS {
            break;
        }
        d += v * dt;
        out.push(d.min(l));
    }
    if out.last().is_some_and(|&last| last < l - EPS) {
        out.push(l);
    }
    out
}

/// The number of samples of the original's constant-speed rule: max(2, ⌊(fps / speed) · L⌋).
pub fn reference_constant_count(length_m: f64, speed_mps: f64, fps: f64) -> usize {
    let n = ((fps / speed_mps) * length_m).floor();
    if n.is_finite() && n > 2.0 {
        n as usize
    } else {
        2
    }
}

/// numpy's `linspace(0, 1, n)`: `i · (1 / (n − 1))`, the last value exactly 1.
pub fn linspace01(n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![0.0];
    }
    let step = 1.0 / (n - 1) as f64;
    let mut v: Vec<f64> = (0..n).map(|i| i as f64 * step).collect();
    if let Some(last) = v.last_mut() {
        *last = 1.0;
    }
    v
}

/// The analytic profile sampled at k·τ for k = 0..=N: N = ⌈T/τ⌉ for the fastest profile's duration
/// T, and the peak speed lowered so that the profile (same acceleration) lasts exactly N·τ. With
/// `accel_mps2 == 0` the speed is constant, L / (N·τ) ≤ `speed_mps`. The first distance is 0 and the
/// last is exactly `length_m`.
pub fn exact_distances(length_m: f64, speed_mps: f64, accel_mps2: f64, tau_s: f64) -> Vec<f64> {
    let l = length_m;
    if l <= 0.0 {
        return vec![0.0];
    }
    let a = accel_mps2;
    let fastest_s = if a == 0.0 {
        l / speed_mps
    } else if l >= speed_mps * speed_mps / a {
        l / speed_mps + speed_mps / a
    } else {
        2.0 * (l / a).sqrt()
    };
    let n = ((fastest_s / tau_s).ceil() as usize).max(1);
    let total_s = n as f64 * tau_s;
    let mut out = Vec::with_capacity(n + 1);
    if a == 0.0 {
        out.extend((0..n).map(|k| l * k as f64 / n as f64));
    } else {
        // Peak speed v of a trapezoid with acceleration a lasting `total_s`: L = v·(T − v/a), the
        // smaller root of v²/a − T·v + L = 0.
        let disc = (a * a * total_s * total_s - 4.0 * a * l).max(0.0);
        let v = ((a * total_s - disc.sqrt()) / 2.0).min(speed_mps);
        let t_acc = v / a;
        for k in 0..n {
            let t = k as f64 * tau_s;
            let s = if t < t_acc {
                0.5 * a * t * t
            } else if t <= total_s - t_acc {
                v * (t - 0.5 * t_acc)
            } else {
                let r = total_s - t;
                l - 0.5 * a * r * r
            };
            out.push(s.clamp(0.0, l));
        }
    }
    out.push(l);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_n_stroke_counts() {
        // N's vertical stroke at the paper's settings: 148 samples (reference/mopl/summary).
        assert_eq!(reference_distances(0.6, 0.75, 0.1, 1.0 / 30.0).len(), 148);
        assert_eq!(reference_distances(0.7211102550927979, 0.75, 0.1, 1.0 / 30.0).len(), 154);
    }

    #[test]
    fn exact_profile_limits() {
        let tau = 1.0 / 30.0;
        for &(l, v, a) in
            &[(0.6, 0.75, 0.1), (0.6, 0.5, 0.25), (2.0, 0.5, 1.0), (0.01, 0.5, 0.25), (0.6, 0.25, 0.0)]
        {
            let d = exact_distances(l, v, a, tau);
            assert_eq!(d[0], 0.0);
            assert_eq!(*d.last().unwrap(), l);
            let speeds: Vec<f64> = d.windows(2).map(|w| (w[1] - w[0]) / tau).collect();
            assert!(speeds.iter().all(|&s| s <= v + 1e-9 && s >= -1e-12), "{l} {v} {a}: {speeds:?}");
            if a > 0.0 {
                let first = *speeds.first().unwrap();
                assert!(first <= a * tau + 1e-9);
                for w in speeds.windows(2) {
                    assert!((w[1] - w[0]).abs() <= a * tau + 1e-9, "{l} {v} {a}: {w:?}");
                }
            }
        }
    }

    #[test]
    fn linspace_matches_numpy_ends() {
        assert_eq!(linspace01(2), vec![0.0, 1.0]);
        assert_eq!(linspace01(5), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
    }
}

/// The slowest the curve-limited profile goes, m/s, so that a cusp (infinite curvature) is crawled
/// through instead of stopping for ever.
pub const MIN_CURVE_SPEED_MPS: f64 = 1e-3;

/// The exact profile along a curved segment: the time-optimal speed profile with
/// |dv/dt| ≤ `accel_mps2`, v ≤ `speed_mps` and, on the curve, the centripetal acceleration v²κ ≤
/// `accel_mps2` too (a real FLS cannot turn tighter; the original ignored this and its S and O swing
/// outward). Found on a grid of `cells` equal cells of the arc length by a forward and a backward
/// pass (v² piecewise linear in s, i.e. constant acceleration per cell), then slowed uniformly in
/// time so that it lasts a whole number N of τ, and sampled at k·τ, k = 0..=N. Slowing in time
/// scales speeds by σ ≤ 1 and accelerations by σ², so both limits still hold.
///
/// `curvature_at(s)` gives κ (1/m) at arc length s.
pub fn exact_distances_curved(
    length_m: f64,
    speed_mps: f64,
    accel_mps2: f64,
    tau_s: f64,
    cells: usize,
    curvature_at: impl Fn(f64) -> f64,
) -> Vec<f64> {
    let (l, a) = (length_m, accel_mps2);
    if l <= 0.0 || a <= 0.0 || cells == 0 {
        return exact_distances(l, speed_mps, a, tau_s);
    }
    let ds = l / cells as f64;
    let limit: Vec<f64> = (0..=cells)
        .map(|i| {
            let k = curvature_at(i as f64 * ds);
            let v = if k > 0.0 { (a / k).sqrt() } else { f64::INFINITY };
            v.min(speed_mps).max(MIN_CURVE_SPEED_MPS.min(speed_mps))
        })
        .collect();
    let mut v = limit.clone();
    v[0] = 0.0;
    v[cells] = 0.0;
    for i in 0..cells {
        v[i + 1] = v[i + 1].min((v[i] * v[i] + 2.0 * a * ds).sqrt());
    }
    for i in (0..cells).rev() {
        v[i] = v[i].min((v[i + 1] * v[i + 1] + 2.0 * a * ds).sqrt());
    }
    // Time at each node: constant acceleration per cell, dt = 2·ds / (v_i + v_{i+1}).
    let mut t = vec![0.0; cells + 1];
    for i in 0..cells {
        t[i + 1] = t[i] + 2.0 * ds / (v[i] + v[i + 1]);
    }
    let total_s = t[cells];
    let n = ((total_s / tau_s).ceil() as usize).max(1);
    let sigma = total_s / (n as f64 * tau_s);
    let mut out = Vec::with_capacity(n + 1);
    let mut cell = 0;
    for k in 0..n {
        let tk = k as f64 * tau_s * sigma;
        while cell + 1 < cells && t[cell + 1] <= tk {
            cell += 1;
        }
        let dt = tk - t[cell];
        let acc = (v[cell + 1] * v[cell + 1] - v[cell] * v[cell]) / (2.0 * ds);
        let s = cell as f64 * ds + v[cell] * dt + 0.5 * acc * dt * dt;
        out.push(s.clamp(0.0, l));
    }
    out.push(l);
    out
}

#[cfg(test)]
mod curved_tests {
    use super::*;

    #[test]
    fn straight_curved_profile_keeps_limits() {
        let tau = 1.0 / 30.0;
        let d = exact_distances_curved(0.8, 0.5, 0.25, tau, 800, |_| 0.0);
        assert_eq!(*d.last().unwrap(), 0.8);
        let speeds: Vec<f64> = d.windows(2).map(|w| (w[1] - w[0]) / tau).collect();
        assert!(speeds.iter().all(|&s| s <= 0.5 + 1e-9));
        assert!(speeds.windows(2).all(|w| (w[1] - w[0]).abs() <= 0.25 * tau + 1e-9));
    }

    #[test]
    fn tight_curve_slows_down() {
        let tau = 1.0 / 30.0;
        // κ = 100 1/m (1 cm radius) in the middle third: v ≤ √(0.25/100) = 0.05 m/s there.
        let d = exact_distances_curved(0.9, 0.5, 0.25, tau, 900, |s| {
            if (0.3..0.6).contains(&s) {
                100.0
            } else {
                0.0
            }
        });
        for w in d.windows(2) {
            let mid = 0.5 * (w[0] + w[1]);
            if (0.32..0.58).contains(&mid) {
                assert!((w[1] - w[0]) / tau <= 0.05 + 1e-6);
            }
        }
    }
}
