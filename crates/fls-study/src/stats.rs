//! The study's hypothesis tests, as plain functions on numbers.
//!
//! Each test reproduces what `scipy.stats` computes (the project's oracle, checked in
//! `tests/scipy_oracle.rs` to 1e-6 absolute on statistics and p-values):
//!
//! - [`chi_square_independence`] is `scipy.stats.chi2_contingency` (with Yates' continuity correction
//!   only when asked for *and* the table has one degree of freedom, as scipy does);
//! - [`one_way_anova`] is `scipy.stats.f_oneway`;
//! - [`tukey_hsd`] is `scipy.stats.tukey_hsd` (Tukey–Kramer for unequal group sizes), whose p-values
//!   need the studentized range distribution, which `statrs` lacks: [`studentized_range_cdf`] is
//!   written here, by adaptive Gauss–Kronrod quadrature of its defining double integral, and tested
//!   against the exact two-group case and published critical values.
//!
//! Degenerate inputs (a zero expected frequency, fewer than two groups, no within-group variance) give
//! `None` rather than NaN.

use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor};
use statrs::function::erf::erfc;
use statrs::function::gamma::ln_gamma;

/// The result of a chi-square test of independence on a contingency table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChiSquare {
    /// The chi-square statistic (Yates-corrected when the correction was applied).
    pub statistic: f64,
    /// Degrees of freedom, (rows − 1)(columns − 1).
    pub dof: usize,
    /// The number of observations (sum of the table).
    pub n: f64,
    /// The p-value, P(χ²_dof ≥ statistic).
    pub p: f64,
    /// Whether Yates' correction was applied.
    pub yates: bool,
}

/// Chi-square test of independence of the rows and columns of `table` (counts, rows of equal length).
///
/// With `yates` and one degree of freedom, each observed count moves towards its expected count by
/// min(0.5, |expected − observed|) first (Yates' continuity correction, scipy's rule). Returns `None`
/// when the table is empty, ragged, has a negative count, or has a zero expected frequency (a row or
/// column that sums to zero), where scipy raises an error.
pub fn chi_square_independence(table: &[Vec<f64>], yates: bool) -> Option<ChiSquare> {
    let rows = table.len();
    let cols = table.first()?.len();
    if rows == 0 || cols == 0 || table.iter().any(|r| r.len() != cols) {
        return None;
    }
    if table.iter().flatten().any(|&x| x.is_nan() || x < 0.0 || x.is_infinite()) {
        return None;
    }
    let row_sums: Vec<f64> = table.iter().map(|r| r.iter().sum()).collect();
    let col_sums: Vec<f64> = (0..cols).map(|j| table.iter().map(|r| r[j]).sum()).collect();
    let n: f64 = row_sums.iter().sum();
    if row_sums.iter().chain(col_sums.iter()).any(|&s| s <= 0.0) {
        return None;
    }
    let dof = (rows - 1) * (cols - 1);
    if dof == 0 {
        // scipy: a table with one row or one column is trivially independent.
        return Some(ChiSquare { statistic: 0.0, dof, n, p: 1.0, yates: false });
    }
    let apply_yates = yates && dof == 1;
    let mut statistic = 0.0;
    for (i, row) in table.iter().enumerate() {
        for (j, &observed) in row.iter().enumerate() {
            let expected = row_sums[i] * col_sums[j] / n;
            let mut o = observed;
            if apply_yates {
                let diff = expected - observed;
                o += diff.signum() * diff.abs().min(0.5);
            }
            statistic += (o - expected).powi(2) / expected;
        }
    }
    let p = ChiSquared::new(dof as f64).ok()?.sf(statistic);
    Some(ChiSquare { statistic, dof, n, p, yates: apply_yates })
}

/// The result of a one-way analysis of variance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anova {
    /// The F statistic, MS_between / MS_within.
    pub f: f64,
    /// Degrees of freedom between groups, k − 1.
    pub df_between: usize,
    /// Degrees of freedom within groups, N − k.
    pub df_within: usize,
    /// The p-value, P(F(df_between, df_within) ≥ f).
    pub p: f64,
}

/// One-way ANOVA of `groups` (each a sample). Returns `None` with fewer than two groups, an empty
/// group, no within-group degrees of freedom, or zero within-group variance (where scipy returns
/// NaN or infinity with a warning).
pub fn one_way_anova(groups: &[Vec<f64>]) -> Option<Anova> {
    let k = groups.len();
    if k < 2 || groups.iter().any(|g| g.is_empty()) {
        return None;
    }
    let n: usize = groups.iter().map(Vec::len).sum();
    if n <= k {
        return None;
    }
    let grand_mean = groups.iter().flatten().sum::<f64>() / n as f64;
    let mut ss_between = 0.0;
    let mut ss_within = 0.0;
    for g in groups {
        let m = mean(g);
        ss_between += g.len() as f64 * (m - grand_mean).powi(2);
        ss_within += g.iter().map(|x| (x - m).powi(2)).sum::<f64>();
    }
    if ss_within <= 0.0 {
        return None;
    }
    let (df_between, df_within) = (k - 1, n - k);
    let f = (ss_between / df_between as f64) / (ss_within / df_within as f64);
    let p = FisherSnedecor::new(df_between as f64, df_within as f64).ok()?.sf(f);
    Some(Anova { f, df_between, df_within, p })
}

/// One pairwise comparison of Tukey's honestly significant difference test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TukeyPair {
    /// Index of the first group.
    pub a: usize,
    /// Index of the second group.
    pub b: usize,
    /// mean(a) − mean(b), in the samples' unit.
    pub mean_diff: f64,
    /// The studentized range statistic q = |mean_diff| / sqrt(MSE/2 · (1/n_a + 1/n_b)).
    pub q: f64,
    /// The p-value, P(Q(k, N − k) ≥ q).
    pub p: f64,
}

/// Tukey's HSD (Tukey–Kramer) on `groups`: every pair `a < b`. Returns `None` in the cases where
/// [`one_way_anova`] does.
pub fn tukey_hsd(groups: &[Vec<f64>]) -> Option<Vec<TukeyPair>> {
    let k = groups.len();
    if k < 2 || groups.iter().any(|g| g.is_empty()) {
        return None;
    }
    let n: usize = groups.iter().map(Vec::len).sum();
    if n <= k {
        return None;
    }
    let means: Vec<f64> = groups.iter().map(|g| mean(g)).collect();
    let ss_within: f64 =
        groups.iter().zip(&means).map(|(g, m)| g.iter().map(|x| (x - m).powi(2)).sum::<f64>()).sum();
    if ss_within <= 0.0 {
        return None;
    }
    let df = (n - k) as f64;
    let mse = ss_within / df;
    let mut pairs = Vec::new();
    for a in 0..k {
        for b in a + 1..k {
            let mean_diff = means[a] - means[b];
            let se = (mse / 2.0 * (1.0 / groups[a].len() as f64 + 1.0 / groups[b].len() as f64)).sqrt();
            let q = mean_diff.abs() / se;
            let p = studentized_range_sf(q, k, df);
            pairs.push(TukeyPair { a, b, mean_diff, q, p });
        }
    }
    Some(pairs)
}

/// The arithmetic mean (NaN for an empty slice; callers check).
pub fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Above this many degrees of freedom the studentized range is computed with s = 1 (ν = ∞); the
/// difference is below 1e-9 there.
const DF_INFINITE: f64 = 1e7;

/// P(Q ≤ q) for the studentized range of `k` standard normal samples divided by an independent
/// s = sqrt(χ²_ν / ν), ν = `df` (use `f64::INFINITY` for the normal range).
///
/// Computed from its definition,
/// `P(Q ≤ q) = ∫₀^∞ f_s(s) · k ∫ φ(z) [Φ(z) − Φ(z − q s)]^(k−1) dz ds`,
/// with adaptive Gauss–Kronrod (7/15) quadrature in both variables to an absolute tolerance of
/// about 1e-10. Valid for k ≥ 2, ν > 0; returns NaN otherwise.
pub fn studentized_range_cdf(q: f64, k: usize, df: f64) -> f64 {
    if k < 2 || df.is_nan() || df <= 0.0 || q.is_nan() {
        return f64::NAN;
    }
    if q <= 0.0 {
        return 0.0;
    }
    if q.is_infinite() {
        return 1.0;
    }
    if df >= DF_INFINITE {
        return normal_range_cdf(q, k);
    }
    let v = df;
    // ln f_s(s) for s = sqrt(X/ν), X ~ χ²_ν.
    let ln_norm = (v / 2.0) * (v / 2.0).ln() - ln_gamma(v / 2.0) + std::f64::consts::LN_2;
    let density = |s: f64| -> f64 {
        if s <= 0.0 {
            return 0.0;
        }
        (ln_norm + (v - 1.0) * s.ln() - v * s * s / 2.0).exp()
    };
    // Beyond s_max the density's mass is below 1e-16: X = ν s² has a χ²_ν tail there.
    let s_max = ((v + 14.0 * (2.0 * v).sqrt() + 80.0) / v).sqrt();
    let s_mode = ((v - 1.0).max(0.0) / v).sqrt();
    let spread = 1.0 / (2.0 * v).sqrt();
    let mut breaks = vec![0.0];
    for i in -8..=8 {
        let b = s_mode + f64::from(i) * spread;
        if b > 0.0 && b < s_max {
            breaks.push(b);
        }
    }
    breaks.push(s_max);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let integrand = |s: f64| -> f64 {
        let d = density(s);
        if d < 1e-300 {
            0.0
        } else {
            d * normal_range_cdf(q * s, k)
        }
    };
    let total: f64 = breaks.windows(2).map(|w| integrate(&integrand, w[0], w[1], 1e-11, 0)).sum();
    total.clamp(0.0, 1.0)
}

/// P(Q ≥ q), `1 − studentized_range_cdf(q, k, df)`; what `scipy.stats.studentized_range.sf` gives.
pub fn studentized_range_sf(q: f64, k: usize, df: f64) -> f64 {
    (1.0 - studentized_range_cdf(q, k, df)).clamp(0.0, 1.0)
}

/// P(range of k standard normals ≤ w) = k ∫ φ(z) [Φ(z) − Φ(z − w)]^(k−1) dz.
fn normal_range_cdf(w: f64, k: usize) -> f64 {
    if w <= 0.0 {
        return 0.0;
    }
    let km1 = (k - 1) as i32;
    let integrand = |z: f64| -> f64 {
        let phi = (-z * z / 2.0).exp() / (2.0 * std::f64::consts::PI).sqrt();
        phi * normal_interval(z - w, z).powi(km1)
    };
    // φ(z) < 1e-17 beyond |z| = 8.7; the bracket is at most 1.
    let lo = -8.7;
    let hi = 8.7;
    let pieces = 12;
    let step = (hi - lo) / f64::from(pieces);
    let mut total = 0.0;
    for i in 0..pieces {
        let a = lo + step * f64::from(i);
        total += integrate(&integrand, a, a + step, 1e-12, 0);
    }
    (k as f64 * total).clamp(0.0, 1.0)
}

/// P(a < Z ≤ b) for a standard normal Z, computed from the tail nearer the interval so that it keeps
/// its precision far from zero.
fn normal_interval(a: f64, b: f64) -> f64 {
    let sqrt2 = std::f64::consts::SQRT_2;
    if a + b > 0.0 {
        // Upper tails: Q(a) − Q(b).
        0.5 * (erfc(a / sqrt2) - erfc(b / sqrt2))
    } else {
        // Lower tails: Φ(b) − Φ(a).
        0.5 * (erfc(-b / sqrt2) - erfc(-a / sqrt2))
    }
}

// Gauss–Kronrod 7/15 nodes and weights on [-1, 1], as published with QUADPACK (more digits than an
// f64 holds; kept verbatim so they can be checked against the source).
#[allow(clippy::excessive_precision)]
const XGK: [f64; 8] = [
    0.991_455_371_120_812_639_206_854_697_526_329,
    0.949_107_912_342_758_524_526_189_684_047_851,
    0.864_864_423_359_769_072_789_712_788_640_926,
    0.741_531_185_599_394_439_863_864_773_280_788,
    0.586_087_235_467_691_130_294_144_845_693_013,
    0.405_845_151_377_397_166_906_606_412_076_961,
    0.207_784_955_007_898_467_600_689_403_773_245,
    0.0,
];
#[allow(clippy::excessive_precision)]
const WGK: [f64; 8] = [
    0.022_935_322_010_529_224_963_732_008_058_970,
    0.063_092_092_629_978_553_290_700_663_189_204,
    0.104_790_010_322_250_183_839_876_322_541_518,
    0.140_653_259_715_525_918_745_189_590_510_238,
    0.169_004_726_639_267_902_826_583_426_598_550,
    0.190_350_578_064_785_409_913_256_402_421_014,
    0.204_432_940_075_298_892_414_161_999_234_649,
    0.209_482_141_084_727_828_012_999_174_891_714,
];
#[allow(clippy::excessive_precision)]
const WG: [f64; 4] = [
    0.129_484_966_168_869_693_270_611_432_679_082,
    0.279_705_391_489_276_667_901_467_771_423_780,
    0.381_830_050_505_118_944_950_369_775_488_975,
    0.417_959_183_673_469_387_755_102_040_816_327,
];

/// ∫ₐᵇ f by adaptive Gauss–Kronrod 7/15, bisecting until the Gauss–Kronrod difference is below `tol`.
fn integrate(f: &impl Fn(f64) -> f64, a: f64, b: f64, tol: f64, depth: u32) -> f64 {
    let centre = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let fc = f(centre);
    let mut kronrod = fc * WGK[7];
    let mut gauss = fc * WG[3];
    for j in 0..7 {
        let dx = half * XGK[j];
        let pair = f(centre - dx) + f(centre + dx);
        kronrod += WGK[j] * pair;
        if j % 2 == 1 {
            gauss += WG[j / 2] * pair;
        }
    }
    let (kronrod, gauss) = (kronrod * half, gauss * half);
    if (kronrod - gauss).abs() <= tol || depth >= 30 {
        kronrod
    } else {
        integrate(f, a, centre, tol / 2.0, depth + 1) + integrate(f, centre, b, tol / 2.0, depth + 1)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use statrs::distribution::StudentsT;

    #[test]
    fn paper_chi_square_from_the_papers_counts() {
        // §4.2: S 4/20, E 6/20, O 9/20, N 13/20 detected; the paper reports χ²(3, 80) = 9.58, p = 0.023.
        let table = vec![vec![4.0, 16.0], vec![6.0, 14.0], vec![9.0, 11.0], vec![13.0, 7.0]];
        let r = chi_square_independence(&table, false).unwrap();
        assert_abs_diff_eq!(r.statistic, 9.583_333_333_333_334, epsilon = 1e-9);
        assert_eq!(r.dof, 3);
        assert_abs_diff_eq!(r.p, 0.022_461_160_9, epsilon = 1e-9);
        // N vs S with Yates: the paper's p = 0.011.
        let ns = chi_square_independence(&[vec![13.0, 7.0], vec![4.0, 16.0]], true).unwrap();
        assert!(ns.yates);
        assert_abs_diff_eq!(ns.p, 0.010_504_258_4, epsilon = 1e-9);
    }

    #[test]
    fn zero_margin_has_no_chi_square() {
        assert!(chi_square_independence(&[vec![0.0, 5.0], vec![0.0, 7.0]], true).is_none());
    }

    #[test]
    fn two_group_studentized_range_is_a_t_distribution() {
        // For k = 2, Q = |t|·√2 exactly, so P(Q ≤ q) = P(|t_ν| ≤ q/√2).
        for &df in &[1.0, 3.0, 10.0, 28.0, 200.0] {
            let t = StudentsT::new(0.0, 1.0, df).unwrap();
            for &q in &[0.1, 0.7, 1.5, 2.8, 4.0, 7.5] {
                let exact = 2.0 * t.cdf(q / std::f64::consts::SQRT_2) - 1.0;
                assert_abs_diff_eq!(studentized_range_cdf(q, 2, df), exact, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn studentized_range_matches_published_critical_values() {
        // Upper 5% points q(0.05; k, ν) from Harter (1960), as printed in standard tables
        // (e.g. Montgomery, Design and Analysis of Experiments, Table VII), three decimals.
        let table = [
            (3, 10.0, 3.877),
            (4, 10.0, 4.327),
            (4, 20.0, 3.958),
            (5, 30.0, 4.102),
            (3, 60.0, 3.399),
            (4, 24.0, 3.901),
            (10, 20.0, 5.008),
            (3, f64::INFINITY, 3.314),
        ];
        for (k, df, q) in table {
            let p = studentized_range_sf(q, k, df);
            assert!((p - 0.05).abs() < 3e-4, "k={k} df={df} q={q}: sf={p}");
        }
        // Upper 1% points.
        for (k, df, q) in [(3, 10.0, 5.270), (4, 20.0, 5.018), (5, 60.0, 4.82)] {
            let p = studentized_range_sf(q, k, df);
            assert!((p - 0.01).abs() < 1e-4, "k={k} df={df} q={q}: sf={p}");
        }
    }

    #[test]
    fn anova_of_known_groups() {
        // A textbook case computed by hand: means 2, 4, 6, each group variance 1 (n = 3 each).
        let groups = vec![vec![1.0, 2.0, 3.0], vec![3.0, 4.0, 5.0], vec![5.0, 6.0, 7.0]];
        let a = one_way_anova(&groups).unwrap();
        assert_eq!((a.df_between, a.df_within), (2, 6));
        assert_abs_diff_eq!(a.f, 12.0, epsilon = 1e-12);
        let tk = tukey_hsd(&groups).unwrap();
        assert_eq!(tk.len(), 3);
        assert_abs_diff_eq!(tk[0].mean_diff, -2.0, epsilon = 1e-12);
    }
}
