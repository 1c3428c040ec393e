//! How far alignment reaches in a swarm, and how fast it spreads (not in
//! the paper): the heading correlation C(d, t), the mean over the pairs
//! i < j whose distance falls in bin d of cos(θ_i(t) − θ_j(t)), averaged
//! over trials. C is 1 where robots that far apart agree and 0 where they
//! are independent; alignment spreading from neighbours outwards shows as
//! C at larger d rising with t. The reach at time t is the largest
//! distance up to which every bin's C is at least 0.5.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::evaluator::Evaluator;
use crate::files::write_csv;
use crate::model::{Genotype, Model, TrialKey};
use crate::plots::{Chart, Series};

/// C at least this is "aligned" for the reach.
pub const REACH_CORRELATION: f64 = 0.5;

/// One row of correlation.csv: a sample time and a distance bin.
#[derive(Clone, Debug, Serialize)]
pub struct CorrelationRow {
    pub time_s: f64,
    /// The bin's lower and upper edge.
    pub from_m: f64,
    pub to_m: f64,
    /// Pairs in the bin (per trial).
    pub pairs: u64,
    pub correlation: f64,
    /// The whole group's order parameter at this time, mean over trials.
    pub order: f64,
}

/// The pairs i < j of each bin `[b·bin_m, (b + 1)·bin_m)` below `max_m`.
fn binned_pairs(model: &Model, bin_m: f64, max_m: f64) -> Vec<Vec<(u32, u32)>> {
    let p = &model.geometry.positions;
    let bins = (max_m / bin_m).ceil() as usize;
    let mut pairs = vec![vec![]; bins];
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = p[i].distance(p[j]);
            if d < max_m {
                pairs[((d / bin_m) as usize).min(bins - 1)].push((i as u32, j as u32));
            }
        }
    }
    pairs
}

/// Bytes `correlation` holds for the pairs of N robots.
pub fn pair_bytes(robots: u64) -> u64 {
    robots * robots.saturating_sub(1) / 2 * 8
}

/// C(d, t) of `genotype` on trials (seed, first_trial + k), k < trials,
/// sampled every `every_steps` steps.
#[allow(clippy::too_many_arguments)]
pub fn correlation(
    model: &Model,
    evaluator: &mut dyn Evaluator,
    genotype: &Genotype,
    seed: u32,
    first_trial: u32,
    trials: u32,
    bin_m: f64,
    max_m: f64,
    every_steps: u32,
) -> Result<Vec<CorrelationRow>> {
    let n = model.params.robots as u64;
    // The pairs, and one trial's samples: N headings every `every_steps`.
    let times = model.steps() as u64 / every_steps as u64 + 1;
    let sample_bytes = (times + 1) * n * 4;
    crate::memory::check(
        pair_bytes(n) + sample_bytes,
        &format!("the pairs of {n} robots and {times} samples of their headings"),
        |limit| {
            if sample_bytes > limit / 2 {
                format!(
                    "samples every {} steps or more fit",
                    (model.steps() as u64 * n * 8).div_ceil(limit.max(1))
                )
            } else {
                format!(
                    "about {} robots fit",
                    ((2 * limit / 8) as f64).sqrt() as u64
                )
            }
        },
    )?;
    let pairs = binned_pairs(model, bin_m, max_m);
    let times = times as usize;
    // Sums over trials, per time and bin.
    let mut sums = vec![vec![0.0f64; pairs.len()]; times];
    let mut order = vec![0.0f64; times];
    for k in 0..trials {
        let key = TrialKey {
            seed,
            trial: first_trial + k,
        };
        let samples = evaluator.sample(genotype, key, every_steps)?;
        for (t, headings) in samples.headings.iter().take(times).enumerate() {
            let (sin, cos): (Vec<f64>, Vec<f64>) =
                headings.iter().map(|&h| (h as f64).sin_cos()).unzip();
            let by_bin: Vec<f64> = pairs
                .par_iter()
                .map(|bin| {
                    bin.iter()
                        .map(|&(i, j)| {
                            let (i, j) = (i as usize, j as usize);
                            cos[i] * cos[j] + sin[i] * sin[j]
                        })
                        .sum()
                })
                .collect();
            for (s, c) in sums[t].iter_mut().zip(by_bin) {
                *s += c;
            }
            order[t] += crate::model::metrics::order_parameter(headings);
        }
    }
    let dt = model.config.arena.dt_s;
    let mut rows = vec![];
    for (t, bins) in sums.iter().enumerate() {
        for (b, &sum) in bins.iter().enumerate() {
            if pairs[b].is_empty() {
                continue;
            }
            // Edges to the nanometre: 0.3, not 0.30000000000000004.
            let edge = |x: f64| (x * 1e9).round() / 1e9;
            rows.push(CorrelationRow {
                time_s: edge((t * every_steps as usize) as f64 * dt),
                from_m: edge(b as f64 * bin_m),
                to_m: edge(((b + 1) as f64 * bin_m).min(max_m)),
                pairs: pairs[b].len() as u64,
                correlation: sum / (pairs[b].len() as f64 * trials as f64),
                order: order[t] / trials as f64,
            });
        }
    }
    Ok(rows)
}

/// The reach at each sample time: the upper edge of the last bin of the
/// unbroken run of bins from the nearest with C ≥ 0.5 (0 if the nearest is below).
pub fn reach(rows: &[CorrelationRow]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = vec![];
    let mut broken = false;
    for row in rows {
        if out.last().is_none_or(|&(t, _)| t != row.time_s) {
            out.push((row.time_s, 0.0));
            broken = false;
        }
        if !broken && row.correlation >= REACH_CORRELATION {
            out.last_mut().expect("pushed above").1 = row.to_m;
        } else {
            broken = true;
        }
    }
    out
}

/// The files `write_results` writes into `dir`.
pub fn output_paths(dir: &Path) -> Vec<PathBuf> {
    ["correlation.csv", "correlation.svg", "reach.svg"]
        .iter()
        .map(|f| dir.join(f))
        .collect()
}

/// correlation.csv; C against distance at a few times (correlation.svg);
/// the reach against time (reach.svg).
pub fn write_results(dir: &Path, rows: &[CorrelationRow], title: &str) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let paths = output_paths(dir);
    write_csv(&paths[0], rows)?;
    let mut times: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
    times.dedup();
    // The start, then about every fifth of the trial.
    let shown: Vec<f64> = (0..=5)
        .filter_map(|k| times.get(k * (times.len() - 1) / 5).copied())
        .collect();
    let series = shown
        .iter()
        .map(|&t| {
            Series::line(
                format!("t = {t:.0} s"),
                rows.iter()
                    .filter(|r| r.time_s == t)
                    .map(|r| ((r.from_m + r.to_m) / 2.0, r.correlation))
                    .collect(),
            )
        })
        .collect();
    Chart {
        title: &format!("Heading correlation against distance, {title}"),
        x_label: "distance (m)",
        y_label: "mean cos(θi − θj)",
        y_range: Some((-0.2, 1.0)),
        legend_top: true,
        series,
    }
    .write_svg(&paths[1])?;
    Chart {
        title: &format!("Reach of alignment (C ≥ {REACH_CORRELATION}) against time, {title}"),
        x_label: "time (s)",
        y_label: "reach (m)",
        y_range: None,
        legend_top: false,
        series: vec![Series::line("reach", reach(rows))],
    }
    .write_svg(&paths[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(time_s: f64, to_m: f64, correlation: f64) -> CorrelationRow {
        CorrelationRow {
            time_s,
            from_m: to_m - 0.1,
            to_m,
            pairs: 1,
            correlation,
            order: 0.0,
        }
    }

    #[test]
    fn the_reach_ends_at_the_first_bin_below_a_half() {
        let rows = [
            row(0.0, 0.1, 0.2),
            row(0.0, 0.2, 0.9),
            row(10.0, 0.1, 0.9),
            row(10.0, 0.2, 0.6),
            row(10.0, 0.3, 0.4),
            row(10.0, 0.4, 0.8),
            row(20.0, 0.1, 0.5),
        ];
        assert_eq!(reach(&rows), [(0.0, 0.0), (10.0, 0.2), (20.0, 0.1)]);
    }
}
