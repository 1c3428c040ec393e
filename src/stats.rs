//! Statistics for comparing conditions across seeds: summaries, the
//! Mann–Whitney U test and a bootstrap interval for a difference of means.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Mean, standard deviation (n − 1), median and quartiles of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Describe {
    pub n: usize,
    pub mean: f64,
    pub sd: f64,
    pub median: f64,
    pub q1: f64,
    pub q3: f64,
}

impl Describe {
    pub fn of(x: &[f64]) -> Describe {
        let n = x.len();
        let mean = x.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 {
            (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let mut sorted = x.to_vec();
        sorted.sort_by(f64::total_cmp);
        Describe {
            n,
            mean,
            sd,
            median: quantile(&sorted, 0.5),
            q1: quantile(&sorted, 0.25),
            q3: quantile(&sorted, 0.75),
        }
    }
}

/// The q-quantile of sorted data, linear between order statistics (type 7, as R and NumPy).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The two-sided Mann–Whitney U test of samples `a` and `b`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MannWhitney {
    /// U of `a`: the number of pairs (a_i, b_j) with a_i > b_j, ties counting ½.
    pub u: f64,
    pub p: f64,
    /// Whether `p` is exact (no ties, both samples of at most 25) or from
    /// the normal approximation with tie and continuity corrections.
    pub exact: bool,
}

pub fn mann_whitney(a: &[f64], b: &[f64]) -> MannWhitney {
    let (n, m) = (a.len(), b.len());
    let mut all: Vec<(f64, bool)> = a
        .iter()
        .map(|&x| (x, true))
        .chain(b.iter().map(|&x| (x, false)))
        .collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0));
    // Midranks, and the tie correction Σ(t³ − t).
    let mut rank_a = 0.0;
    let mut ties = 0.0;
    let mut i = 0;
    while i < all.len() {
        let mut j = i;
        while j + 1 < all.len() && all[j + 1].0 == all[i].0 {
            j += 1;
        }
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        let midrank = (i + j) as f64 / 2.0 + 1.0;
        rank_a += all[i..=j].iter().filter(|x| x.1).count() as f64 * midrank;
        i = j + 1;
    }
    let u = rank_a - (n * (n + 1)) as f64 / 2.0;
    if n == 0 || m == 0 {
        return MannWhitney {
            u,
            p: 1.0,
            exact: true,
        };
    }
    let total = (n * m) as f64;
    if ties == 0.0 && n <= 25 && m <= 25 {
        // P(U ≤ u) and P(U ≥ u) from the exact null distribution.
        let counts = u_distribution(n, m);
        let all: f64 = counts.iter().sum();
        let k = u.round() as usize;
        let low: f64 = counts[..=k].iter().sum::<f64>() / all;
        let high: f64 = counts[k..].iter().sum::<f64>() / all;
        return MannWhitney {
            u,
            p: (2.0 * low.min(high)).min(1.0),
            exact: true,
        };
    }
    let nm = (n + m) as f64;
    let var = total / 12.0 * ((nm + 1.0) - ties / (nm * (nm - 1.0)));
    let z = ((u - total / 2.0).abs() - 0.5).max(0.0) / var.sqrt();
    MannWhitney {
        u,
        p: if var > 0.0 {
            (2.0 * normal_sf(z)).min(1.0)
        } else {
            1.0
        },
        exact: false,
    }
}

/// How many of the C(n+m, n) orderings give each U = 0..=n·m.
fn u_distribution(n: usize, m: usize) -> Vec<f64> {
    // f[i][j][u]: orderings of i a's and j b's with U = u; built by the last element.
    let mut f = vec![vec![vec![0.0; n * m + 1]; m + 1]; n + 1];
    for i in 0..=n {
        for j in 0..=m {
            if i == 0 || j == 0 {
                f[i][j][0] = 1.0;
                continue;
            }
            for u in 0..=i * j {
                // Last is an a: it beats all j b's. Last is a b: it adds nothing.
                let with_a = if u >= j { f[i - 1][j][u - j] } else { 0.0 };
                f[i][j][u] = with_a + f[i][j - 1][u];
            }
        }
    }
    f[n][m].clone()
}

/// P(Z > z) for a standard normal, from erfc (Numerical Recipes' erfcc, |error| < 1.2e-7).
fn normal_sf(z: f64) -> f64 {
    let x = z / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * x.abs());
    let tau = t
        * (-x * x - 1.26551223
            + t * (1.00002368
                + t * (0.37409196
                    + t * (0.09678418
                        + t * (-0.18628806
                            + t * (0.27886807
                                + t * (-1.13520398
                                    + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
            .exp();
    let erfc = if x >= 0.0 { tau } else { 2.0 - tau };
    erfc / 2.0
}

/// A percentile bootstrap interval for mean(a) − mean(b): `resamples`
/// resamples of each, from a ChaCha8 stream seeded with `seed`.
pub fn bootstrap_mean_difference(
    a: &[f64],
    b: &[f64],
    level: f64,
    resamples: usize,
    seed: u64,
) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mean_of_resample = |x: &[f64], rng: &mut ChaCha8Rng| {
        (0..x.len())
            .map(|_| x[rng.random_range(0..x.len())])
            .sum::<f64>()
            / x.len() as f64
    };
    let mut diffs: Vec<f64> = (0..resamples)
        .map(|_| mean_of_resample(a, &mut rng) - mean_of_resample(b, &mut rng))
        .collect();
    diffs.sort_by(f64::total_cmp);
    let tail = (1.0 - level) / 2.0;
    (quantile(&diffs, tail), quantile(&diffs, 1.0 - tail))
}

/// The mean of several curves of (x, y) at each index they all reach,
/// with the first curve's x (seeds' curves of one condition; a run still
/// going is shorter).
pub fn mean_curve(curves: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let shortest = curves.iter().map(Vec::len).min().unwrap_or(0);
    (0..shortest)
        .map(|i| {
            let y = curves.iter().map(|c| c[i].1).sum::<f64>() / curves.len() as f64;
            (curves[0][i].0, y)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_mann_whitney_matches_tables() {
        // Completely separated samples of 3 and 3: U = 9, p = 2/20.
        let r = mann_whitney(&[4.0, 5.0, 6.0], &[1.0, 2.0, 3.0]);
        assert_eq!(r.u, 9.0);
        assert!(r.exact && (r.p - 0.1).abs() < 1e-12, "{r:?}");
        // 10 vs 10 fully separated: p = 2 / C(20, 10).
        let a: Vec<f64> = (10..20).map(f64::from).collect();
        let b: Vec<f64> = (0..10).map(f64::from).collect();
        let r = mann_whitney(&b, &a);
        assert_eq!(r.u, 0.0);
        assert!((r.p - 2.0 / 184_756.0).abs() < 1e-15);
        // 2 vs 2: U takes 0, 1, 2, 2, 3, 4 over the 6 orderings.
        let r = mann_whitney(&[1.0, 3.0], &[2.0, 4.0]);
        assert_eq!(r.u, 1.0);
        assert!((r.p - 2.0 * 2.0 / 6.0).abs() < 1e-12, "{r:?}");
        let r = mann_whitney(&[1.0, 4.0], &[2.0, 3.0]);
        assert_eq!(r.u, 2.0);
        assert!((r.p - 1.0).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn tied_samples_use_the_corrected_normal_approximation() {
        // By hand: midranks of a are 1, 3, 3, 5.5, 7, so U = 19.5 − 15 = 4.5;
        // Σ(t³ − t) = 24 + 6 + 6, σ² = 25/12 · (11 − 36/90) = 22.083;
        // z = (|4.5 − 12.5| − 0.5) / σ = 1.5960, p = 2 · (1 − Φ(z)) = 0.1105.
        let r = mann_whitney(&[1.0, 2.0, 2.0, 3.0, 4.0], &[2.0, 3.0, 5.0, 6.0, 6.0]);
        assert_eq!(r.u, 4.5);
        assert!(!r.exact);
        assert!((r.p - 0.1105).abs() < 2e-4, "{r:?}");
    }

    #[test]
    fn quartiles_follow_type_7() {
        let d = Describe::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!((d.q1, d.median, d.q3), (1.75, 2.5, 3.25));
        assert!((d.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn bootstrap_interval_holds_the_difference() {
        let a = [0.8, 0.82, 0.79, 0.81, 0.83];
        let b = [0.7, 0.72, 0.69, 0.71, 0.74];
        let (lo, hi) = bootstrap_mean_difference(&a, &b, 0.95, 5000, 1);
        assert!(
            lo > 0.07 && hi < 0.13 && lo < 0.102 && 0.102 < hi,
            "{lo} {hi}"
        );
        assert_eq!((lo, hi), bootstrap_mean_difference(&a, &b, 0.95, 5000, 1));
    }
}
