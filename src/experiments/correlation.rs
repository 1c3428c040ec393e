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
use crate::plots::{Series, SvgChart};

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

/// The pairs i < j of a layout closer than `max_m`, in bins `[b·bin_m,
/// (b + 1)·bin_m)`, found through square cells of side `max_m` (a robot's
/// partners lie in its own and the 8 neighbouring cells): memory O(N),
/// time O(N · robots within `max_m`) a visit. The pairs are visited anew
/// at each sample rather than kept.
struct PairBins {
    positions: Vec<glam::DVec2>,
    cells: std::collections::HashMap<(i64, i64), Vec<u32>>,
    bin_m: f64,
    max_m: f64,
    /// Pairs of each bin.
    counts: Vec<u64>,
}

impl PairBins {
    fn new(model: &Model, bin_m: f64, max_m: f64) -> PairBins {
        let positions = model.geometry.positions.clone();
        let mut cells: std::collections::HashMap<(i64, i64), Vec<u32>> = Default::default();
        for (i, &p) in positions.iter().enumerate() {
            cells.entry(cell(p, max_m)).or_default().push(i as u32);
        }
        let mut bins = PairBins {
            positions,
            cells,
            bin_m,
            max_m,
            counts: vec![0; (max_m / bin_m).ceil() as usize],
        };
        // Counted in parallel over the robots: integers add in any order.
        let width = bins.counts.len();
        bins.counts = (0..bins.positions.len())
            .into_par_iter()
            .fold(
                || (vec![0u64; width], vec![]),
                |(mut counts, mut partners), i| {
                    bins.each_partner(i, &mut partners, |b, _| counts[b] += 1);
                    (counts, partners)
                },
            )
            .map(|(counts, _)| counts)
            .reduce(
                || vec![0u64; width],
                |a, b| a.iter().zip(&b).map(|(x, y)| x + y).collect(),
            );
        bins
    }

    /// `visit(bin, i, j)` for every pair i < j closer than `max_m`, in the
    /// order i ascending, then j ascending (the order the sums were always
    /// taken in, so that every result file stays bit for bit).
    fn each_pair(&self, partners: &mut Vec<u32>, mut visit: impl FnMut(usize, usize, usize)) {
        for i in 0..self.positions.len() {
            self.each_partner(i, partners, |b, j| visit(b, i, j));
        }
    }

    /// `visit(bin, j)` for every j > i closer than `max_m` to robot i, j ascending.
    fn each_partner(&self, i: usize, partners: &mut Vec<u32>, mut visit: impl FnMut(usize, usize)) {
        let last = self.counts.len() - 1;
        let p = self.positions[i];
        let (cx, cy) = cell(p, self.max_m);
        partners.clear();
        for x in cx - 1..=cx + 1 {
            for y in cy - 1..=cy + 1 {
                if let Some(members) = self.cells.get(&(x, y)) {
                    partners.extend(members.iter().filter(|&&j| j as usize > i));
                }
            }
        }
        partners.sort_unstable();
        for &j in partners.iter() {
            let d = p.distance(self.positions[j as usize]);
            if d < self.max_m {
                visit(((d / self.bin_m) as usize).min(last), j as usize);
            }
        }
    }

    /// Σ cos(θ_i − θ_j) over each bin's pairs, for one sample.
    fn sums(&self, headings: &[f32], partners: &mut Vec<u32>) -> Vec<f64> {
        let (sin, cos): (Vec<f64>, Vec<f64>) =
            headings.iter().map(|&h| (h as f64).sin_cos()).unzip();
        let mut sums = vec![0.0f64; self.counts.len()];
        self.each_pair(partners, |b, i, j| {
            sums[b] += cos[i] * cos[j] + sin[i] * sin[j]
        });
        sums
    }
}

fn cell(p: glam::DVec2, side: f64) -> (i64, i64) {
    ((p.x / side).floor() as i64, (p.y / side).floor() as i64)
}

/// C(d, t) of `genotype` on trials (seed, first_trial + k), k < trials,
/// sampled every `every_steps` steps. It keeps one trial's samples and
/// visits the pairs within `max_m` anew at each (in parallel over the
/// samples); stderr says how many pair visits that is.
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
    // One trial's samples: N headings every `every_steps`; the cells O(N).
    let times = model.steps() as u64 / every_steps as u64 + 1;
    let sample_bytes = (times + 1) * n * 4;
    crate::memory::check(
        sample_bytes + n * 32,
        &format!("{times} samples of their headings ({n} robots)"),
        |limit| {
            format!(
                "samples every {} steps or more fit",
                (model.steps() as u64 * n * 4).div_ceil(limit.max(1))
            )
        },
    )?;
    let pairs = PairBins::new(model, bin_m, max_m);
    let visits = pairs.counts.iter().sum::<u64>() * times * trials as u64;
    eprintln!(
        "correlation: {} pairs within {max_m:.3} m, visited at {times} samples × {trials} trials: {visits:.1e} pair visits{}",
        pairs.counts.iter().sum::<u64>(),
        if visits > 100_000_000_000 {
            " (hours on a few cores: a smaller --max-m visits fewer)"
        } else {
            ""
        }
    );
    let times = times as usize;
    // Sums over trials, per time and bin.
    let mut sums = vec![vec![0.0f64; pairs.counts.len()]; times];
    let mut order = vec![0.0f64; times];
    for k in 0..trials {
        let key = TrialKey {
            seed,
            trial: first_trial + k,
        };
        let samples = evaluator.sample(genotype, key, every_steps)?;
        let by_time: Vec<Vec<f64>> = samples.headings[..times.min(samples.headings.len())]
            .par_iter()
            .map_init(Vec::new, |partners, headings| {
                pairs.sums(headings, partners)
            })
            .collect();
        for (t, by_bin) in by_time.into_iter().enumerate() {
            for (s, c) in sums[t].iter_mut().zip(by_bin) {
                *s += c;
            }
            order[t] += crate::model::metrics::order_parameter(&samples.headings[t]);
        }
    }
    let dt = model.config.arena.dt_s;
    let mut rows = vec![];
    for (t, bins) in sums.iter().enumerate() {
        for (b, &sum) in bins.iter().enumerate() {
            let count = pairs.counts[b];
            if count == 0 {
                continue;
            }
            // Edges to the nanometre: 0.3, not 0.30000000000000004.
            let edge = |x: f64| (x * 1e9).round() / 1e9;
            rows.push(CorrelationRow {
                time_s: edge((t * every_steps as usize) as f64 * dt),
                from_m: edge(b as f64 * bin_m),
                to_m: edge(((b + 1) as f64 * bin_m).min(max_m)),
                pairs: count,
                correlation: sum / (count as f64 * trials as f64),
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
    SvgChart {
        title: &format!("Heading correlation against distance, {title}"),
        x_label: "distance (m)",
        y_label: "mean cos(θi − θj)",
        y_range: Some((-0.2, 1.0)),
        legend_top: true,
        series,
    }
    .write_svg(&paths[1])?;
    SvgChart {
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
