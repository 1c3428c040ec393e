//! SPEC §7: angular distance, the fitness term H_t and polarisation.
//! Twin of the group reduction: shaders/fitness.wgsl.

use std::f32::consts::{PI, TAU};

use rayon::prelude::*;

use crate::config::FitnessPairs;

/// d(a, b) ∈ [0, π] for headings in [0, 2π): the shorter arc.
#[inline(always)]
pub fn angular_distance(a: f32, b: f32) -> f32 {
    let d = (a - b).abs();
    if d > PI {
        TAU - d
    } else {
        d
    }
}

/// H_t over the pairs r < c, or under `earshot` over those in each
/// other's earshot (`earshot(r)`: receiver r's). `mean` sums each r's row
/// in ascending c, then the rows in ascending r (the order the shader
/// reduces in), then divides; the largest does not depend on the order it
/// is taken in, so `earshot` walks the lists, O(N·k).
pub fn heading_spread<'a>(
    headings: &[f32],
    pairs: FitnessPairs,
    earshot: impl Fn(usize) -> &'a [u32] + Sync,
) -> f32 {
    let n = headings.len();
    let distance = |r: usize, c: usize| angular_distance(headings[r], headings[c]);
    match pairs {
        FitnessPairs::Earshot => (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .map(|r| {
                earshot(r)
                    .iter()
                    .filter(|&&c| c as usize > r)
                    .map(|&c| distance(r, c as usize))
                    .fold(0.0, f32::max)
            })
            .reduce(|| 0.0, f32::max),
        FitnessPairs::Max if n > SORTED_FROM => widest_pair(headings),
        FitnessPairs::Max => (0..n)
            .map(|r| (r + 1..n).map(|c| distance(r, c)).fold(0.0, f32::max))
            .fold(0.0, f32::max),
        FitnessPairs::Mean => {
            (0..n)
                .map(|r| {
                    (r + 1..n)
                        .map(|c| distance(r, c))
                        .fold(0.0, |acc, d| acc + d)
                })
                .fold(0.0, |acc, d| acc + d)
                / (n * (n - 1) / 2) as f32
        }
    }
}

/// (sin x, cos x) for x in [0, 2π) in f32 (Cephes' sinf and cosf: the
/// octant from x·4/π, Cody–Waite reduction, their polynomials), straight
/// arithmetic with no library call, so that the shader's twin
/// (`sin_cos_twin` in shaders/fitness.wgsl) computes the same bits.
#[inline(always)]
pub fn sin_cos(x: f32) -> (f32, f32) {
    let mut j = (x * 1.273_239_5) as u32;
    j += j & 1;
    let y = j as f32;
    let z = ((x - y * 0.785_156_25) - y * 2.418_756_5e-4) - y * 3.774_895e-8;
    let zz = z * z;
    let s = ((-1.951_529_6e-4 * zz + 8.332_161e-3) * zz - 1.666_665_5e-1) * zz * z + z;
    let c =
        ((2.443_315_7e-5 * zz - 1.388_731_6e-3) * zz + 4.166_664_6e-2) * zz * zz - 0.5 * zz + 1.0;
    // The octant pair q = (j mod 8) / 2 picks (s, c), (c, −s), (−s, −c)
    // or (−c, s): a swap for odd q, then signs, as selects (negation is
    // exact, so the bits of a match on q), which vectorise across lanes.
    let q = (j >> 1) & 3;
    let (a, b) = if q & 1 != 0 { (c, s) } else { (s, c) };
    let sin = if q & 2 != 0 { -a } else { a };
    let cos = if (q ^ (q >> 1)) & 1 != 0 { -b } else { b };
    (sin, cos)
}

/// SPEC §7's order parameter R in f32, as the fitness measures it: the
/// sums of cos and sin in index order, then their length over N. Twin:
/// `order_term` in shaders/fitness.wgsl.
pub fn order(headings: &[f32]) -> f32 {
    let (mut x, mut y) = (0.0f32, 0.0f32);
    for &h in headings {
        let (s, c) = sin_cos(h);
        x += c;
        y += s;
    }
    order_of(x, y, headings.len())
}

/// R from the sums of cos θ and sin θ of N headings.
#[inline(always)]
pub fn order_of(sum_cos: f32, sum_sin: f32, n: usize) -> f32 {
    (sum_cos * sum_cos + sum_sin * sum_sin).sqrt() / n as f32
}

/// One term of the fitness sum: 1 − H_t/π, 1 when aligned.
#[inline(always)]
pub fn alignment(spread: f32) -> f32 {
    1.0 - spread / PI
}

/// From this many headings on, the metrics search the sorted headings
/// (O(N log N)) instead of every pair (O(N²)); the results are the same
/// bits (`tests::sorted_metrics_equal_every_pair`).
pub const SORTED_FROM: usize = 32;

/// H_t under `max` from the sorted headings. Going round the circle from
/// θ_i, d(θ_i, ·) rises to the antipode θ_i + π and falls after it (the f32
/// rounding of each step is monotone too), so the farthest heading from
/// θ_i is one of those beside the antipode's place: four are tried. The
/// headings are taken in sorted order, where the antipode's place only
/// rises within each half circle: one sweep per half, O(N) after the sort
/// (by radix for large N), in parallel runs. The maximum of the same
/// distances as over every pair, so the same bits. A NaN heading is left
/// out (every pair with one is, by `f32::max`); the others are in [0, 2π).
pub fn widest_pair(headings: &[f32]) -> f32 {
    let n = headings.len();
    if n < 2 {
        return 0.0;
    }
    // A pair at π (see the sweep) among the first PI_SAMPLE headings ends
    // it too, for a fraction of the sort.
    if n >= 2 * PI_SAMPLE && widest_pair(&headings[..PI_SAMPLE]) == PI {
        return PI;
    }
    // The sorted headings with the last two before and the first two after
    // them, so that the four beside a place never wrap: sorted[k mod n]
    // for k in at − 2 ..= at + 1 is ring[at ..= at + 3]; then ADVANCE − 2
    // slots, so that the ADVANCE after any place can be read.
    let mut ring = Vec::with_capacity(n + 2 + ADVANCE);
    ring.extend([0.0; 2]);
    ring.extend_from_slice(headings);
    radsort::sort(&mut ring[2..]);
    if ring[2].is_nan() || ring[n + 1].is_nan() {
        // The radix sort put the NaNs at the ends.
        let numbers: Vec<f32> = headings.iter().copied().filter(|h| !h.is_nan()).collect();
        return widest_pair(&numbers);
    }
    ring.extend([ring[2], ring[3]]);
    ring.extend([0.0; ADVANCE - 2]);
    (ring[0], ring[1]) = (ring[n], ring[n + 1]);
    let sorted = &ring[2..n + 2];
    let antipode = |h: f32| if h < PI { h + PI } else { h - PI };
    // A run of the sorted headings, from the antipode place of its first.
    let sweep = |run: &[f32]| {
        // One running maximum per place beside the antipode, so that the
        // four are independent (the maximum of a set is one value in any
        // order); `d > widest` skips a NaN as f32::max does.
        let mut widest = [0.0f32; 4];
        let mut upper_half = run[0] >= PI;
        let mut at = sorted.partition_point(|&x| x < antipode(run[0]));
        for &h in run {
            if h >= PI && !upper_half {
                upper_half = true;
                at = 0;
            }
            // The place moves on by how many of the next ADVANCE headings
            // lie below the antipode (sorted, so the first ones), counted
            // without a branch where scattered headings move it by 0, 1 or
            // 2 at random; clustered ones seldom move it at all.
            let a = antipode(h);
            if at < n && ring[at + 2] < a {
                loop {
                    let next: &[f32; ADVANCE] =
                        ring[at + 2..][..ADVANCE].try_into().expect("padded");
                    let below: usize = (0..ADVANCE)
                        .map(|i| usize::from((next[i] < a) & (at + i < n)))
                        .sum();
                    at += below;
                    if below < ADVANCE {
                        break;
                    }
                }
            }
            let beside: &[f32; 4] = ring[at..at + 4].try_into().expect("at ≤ n");
            for (w, &c) in widest.iter_mut().zip(beside) {
                let d = angular_distance(h, c);
                if d > *w {
                    *w = d;
                }
            }
            // No pair is farther than π (nor in f32: τ = 2π exactly, so
            // τ − d rounds to π at most), so a pair at π ends the search:
            // many large groups of scattered headings hold one.
            if widest.contains(&PI) {
                return PI;
            }
        }
        widest.into_iter().fold(0.0, f32::max)
    };
    if n < SWEEP_RUN {
        return sweep(sorted);
    }
    sorted
        .par_chunks(SWEEP_RUN)
        .map(sweep)
        .reduce(|| 0.0, f32::max)
}

/// How far a place in `widest_pair` looks ahead at once.
const ADVANCE: usize = 4;

/// The headings `widest_pair` searches first for a pair at π in a large
/// group: 16384 uniform f32 headings hold 4.3 such pairs on average, and
/// 20 draws of them all held one (8192: 1.35, 12 of 20).
const PI_SAMPLE: usize = 16384;

/// Sorted headings per parallel task of `widest_pair`.
const SWEEP_RUN: usize = 8192;

/// SPEC §7, tracking accuracy (version 5): `heading` (radians) as a tracker
/// of accuracy `accuracy_deg` reads it: rounded to the nearest multiple of
/// that many degrees in f64 (ties away from zero, 360° ≡ 0°), then to f32
/// radians. An accuracy of 0 reads the heading exactly.
pub fn tracked(heading: f32, accuracy_deg: f64) -> f32 {
    if accuracy_deg == 0.0 {
        return heading;
    }
    let degrees = heading as f64 * 180.0 / std::f64::consts::PI;
    let read = (degrees / accuracy_deg).round() * accuracy_deg;
    let read = if read >= 360.0 { read - 360.0 } else { read };
    (read * std::f64::consts::PI / 180.0) as f32
}

/// P = Σ_i min_{c≠i} d(θ_i, θ_c): 0 aligned, 2π evenly spread, π on average at random.
/// The nearest heading to θ_i is one of its two neighbours in the sorted
/// headings, so large groups look only there; the sum runs over i in
/// index order either way.
pub fn polarisation(headings: &[f32]) -> f32 {
    let n = headings.len();
    if n > SORTED_FROM {
        // The headings by value (ties by index), and each one's place there.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| headings[a].total_cmp(&headings[b]).then(a.cmp(&b)));
        let mut place = vec![0; n];
        for (k, &i) in order.iter().enumerate() {
            place[i] = k;
        }
        return (0..n)
            .map(|i| {
                let (before, after) = (order[(place[i] + n - 1) % n], order[(place[i] + 1) % n]);
                angular_distance(headings[i], headings[before])
                    .min(angular_distance(headings[i], headings[after]))
            })
            .sum();
    }
    (0..n)
        .map(|i| {
            (0..n)
                .filter(|&c| c != i)
                .map(|c| angular_distance(headings[i], headings[c]))
                .fold(f32::INFINITY, f32::min)
        })
        .sum()
}

/// The order parameter |Σ_i (cos θ_i, sin θ_i)| / N of Vicsek et al.: 1 when
/// all are aligned, about √(π/4N) for independent uniform headings. Not in the
/// paper; unlike P, two opposed clusters score 0 rather than aligned.
pub fn order_parameter(headings: &[f32]) -> f64 {
    let (x, y) = headings.iter().fold((0.0, 0.0), |(x, y), &h| {
        (x + (h as f64).cos(), y + (h as f64).sin())
    });
    x.hypot(y) / headings.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::random::{pcg4d, unit};

    fn spread_evenly(n: usize) -> Vec<f32> {
        (0..n).map(|i| TAU * i as f32 / n as f32).collect()
    }

    #[test]
    fn a_tracker_reads_to_the_nearest_multiple_of_its_accuracy() {
        let rad = |deg: f64| (deg * std::f64::consts::PI / 180.0) as f32;
        let deg = |r: f32| r as f64 * 180.0 / std::f64::consts::PI;
        for (heading, read) in [
            (0.0, 0.0),
            (4.9, 0.0),
            (5.01, 10.0),
            (14.99, 10.0),
            (15.01, 20.0),
            (354.9, 350.0),
            (355.01, 0.0),
            (359.99, 0.0),
        ] {
            let got = deg(tracked(rad(heading), 10.0));
            assert!(
                (got - read).abs() < 1e-4,
                "{heading}° read as {got}°, not {read}°"
            );
        }
        // Exactly the simulator's heading at accuracy 0.
        assert_eq!(tracked(1.234_567, 0.0), 1.234_567);
        // (An exact tie cannot arise from an f32 heading: 5° in f32 radians
        // is 4.99999…° in f64, and reads 0°.)
        assert_eq!(deg(tracked(rad(5.0), 10.0)), 0.0);
    }

    #[test]
    fn sin_cos_is_within_two_ulp_of_a_tenth_of_a_micro() {
        let n = 1_000_000;
        for i in 0..n {
            let x = std::f32::consts::TAU * i as f32 / n as f32;
            let (s, c) = sin_cos(x);
            let (es, ec) = (x as f64).sin_cos();
            assert!(
                (s as f64 - es).abs() < 2e-7 && (c as f64 - ec).abs() < 2e-7,
                "x = {x}: {s} {c}"
            );
        }
    }

    #[test]
    fn the_order_is_one_aligned_and_zero_evenly_spread() {
        assert!((order(&[1.25f32; 7]) - 1.0).abs() < 1e-6);
        assert!(order(&spread_evenly(8)) < 1e-6);
        let h = [0.3f32, 2.0, 4.5, 5.9];
        assert!((order(&h) as f64 - order_parameter(&h)).abs() < 1e-6);
    }

    #[test]
    fn sorted_metrics_equal_every_pair() {
        let every_pair_spread = |h: &[f32]| {
            let mut w = 0.0f32;
            for r in 0..h.len() {
                for c in r + 1..h.len() {
                    w = w.max(angular_distance(h[r], h[c]));
                }
            }
            w
        };
        let every_pair_p = |h: &[f32]| -> f32 {
            (0..h.len())
                .map(|i| {
                    (0..h.len())
                        .filter(|&c| c != i)
                        .map(|c| angular_distance(h[i], h[c]))
                        .fold(f32::INFINITY, f32::min)
                })
                .sum()
        };
        // The last cases span several parallel runs of the sweep.
        for case in 0..408u32 {
            let n = if case < 400 {
                33 + (case % 7) as usize * 61
            } else {
                SWEEP_RUN + SWEEP_RUN / 2 + 3
            };
            let mut h: Vec<f32> = (0..n as u32)
                .map(|i| {
                    let u = unit(pcg4d([case, i, 77, 1])[0]);
                    match case % 4 {
                        // Uniform, clustered near the wrap, with repeats, and near-antipodes.
                        0 => TAU * u,
                        1 => (TAU - 1e-3 + 2e-3 * u).rem_euclid(TAU).min(TAU - 1e-7),
                        2 => TAU * (u * 8.0).floor() / 8.0,
                        _ => {
                            if i % 2 == 0 {
                                PI * u * 1e-3
                            } else {
                                PI + PI * u * 1e-3
                            }
                        }
                    }
                })
                .collect();
            if case % 8 == 4 {
                // A pair at π, which ends the sweep.
                (h[1], h[n / 2]) = (0.0, PI);
            }
            assert_eq!(
                heading_spread(&h, FitnessPairs::Max, |_| &[]).to_bits(),
                every_pair_spread(&h).to_bits(),
                "case {case}, N = {n}"
            );
            assert_eq!(
                polarisation(&h).to_bits(),
                every_pair_p(&h).to_bits(),
                "case {case}"
            );
            // Every pair with a NaN heading is left out.
            h.iter_mut().step_by(17).for_each(|x| *x = f32::NAN);
            assert_eq!(
                heading_spread(&h, FitnessPairs::Max, |_| &[]).to_bits(),
                every_pair_spread(&h).to_bits(),
                "case {case} with NaN, N = {n}"
            );
        }
    }

    #[test]
    fn large_groups_search_their_first_headings_for_a_pair_at_pi() {
        let every_pair_spread = |h: &[f32]| {
            let mut w = 0.0f32;
            for r in 0..h.len() {
                for c in r + 1..h.len() {
                    w = w.max(angular_distance(h[r], h[c]));
                }
            }
            w
        };
        let n = 2 * PI_SAMPLE + 5;
        for (case, first_spread) in [(0u32, TAU), (1, 1.0), (2, 1e-3)] {
            // The first PI_SAMPLE over `first_spread` (no pair at π below 1),
            // the rest over the circle.
            let h: Vec<f32> = (0..n as u32)
                .map(|i| {
                    let u = unit(pcg4d([case, i, 78, 1])[0]);
                    let spread = if (i as usize) < PI_SAMPLE {
                        first_spread
                    } else {
                        TAU
                    };
                    (spread * u).min(TAU - 1e-7)
                })
                .collect();
            assert_eq!(
                widest_pair(&h).to_bits(),
                every_pair_spread(&h).to_bits(),
                "case {case}"
            );
        }
    }

    #[test]
    fn aligned_headings() {
        let h = vec![1.25f32; 5];
        assert_eq!(polarisation(&h), 0.0);
        for pairs in [FitnessPairs::Max, FitnessPairs::Mean] {
            assert_eq!(alignment(heading_spread(&h, pairs, |_| &[])), 1.0);
        }
    }

    #[test]
    fn evenly_spread_headings() {
        for n in [2, 3, 4, 6, 8] {
            let h = spread_evenly(n);
            assert!((polarisation(&h) - TAU).abs() < 1e-5, "N = {n}");
        }
        // Two opposite robots: the worst pair, fitness 0.
        assert!(alignment(heading_spread(&[0.0, PI], FitnessPairs::Max, |_| &[])).abs() < 1e-7);
    }

    #[test]
    fn angular_distance_takes_the_shorter_arc() {
        assert!((angular_distance(0.1, TAU - 0.1) - 0.2).abs() < 1e-6);
        assert_eq!(angular_distance(1.0, 1.0), 0.0);
        assert!((angular_distance(0.0, PI) - PI).abs() < 1e-7);
    }

    #[test]
    fn mean_polarisation_of_random_headings_is_pi() {
        for n in [3, 4, 6] {
            let trials = 20_000;
            let mean = (0..trials)
                .map(|k| {
                    let h: Vec<f32> = (0..n).map(|i| TAU * unit(pcg4d([7, k, i, 0])[0])).collect();
                    polarisation(&h) as f64
                })
                .sum::<f64>()
                / trials as f64;
            assert!(
                (mean - std::f64::consts::PI).abs() < 0.03,
                "N = {n}: {mean}"
            );
        }
    }

    #[test]
    fn random_headings_score_the_spec_baselines() {
        // SPEC §7: E[1 − H/π] for independent uniform headings.
        for (n, pairs, expected) in [
            (2, FitnessPairs::Max, 0.5),
            (3, FitnessPairs::Max, 0.278),
            (4, FitnessPairs::Max, 0.167),
            (6, FitnessPairs::Max, 0.072),
            (4, FitnessPairs::Mean, 0.5),
        ] {
            let trials = 50_000;
            let mean = (0..trials)
                .map(|k| {
                    let h: Vec<f32> = (0..n).map(|i| TAU * unit(pcg4d([9, k, i, 1])[1])).collect();
                    alignment(heading_spread(&h, pairs, |_| &[])) as f64
                })
                .sum::<f64>()
                / trials as f64;
            assert!((mean - expected).abs() < 0.006, "N = {n} {pairs:?}: {mean}");
        }
    }

    #[test]
    fn order_is_one_aligned_and_zero_opposed() {
        assert!((order_parameter(&[1.0, 1.0, 1.0]) - 1.0).abs() < 1e-12);
        let opposed = [0.0, std::f32::consts::PI, 0.0, std::f32::consts::PI];
        assert!(order_parameter(&opposed) < 1e-6);
        assert!(
            polarisation(&opposed) < 1e-6,
            "P calls two opposed clusters aligned"
        );
    }
}
