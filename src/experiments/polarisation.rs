//! The paper's Figs. 5–7 (SPEC §7–8): polarisation of a genotype's group
//! at every simulated second, mean ± standard error over trials, per group
//! size; the negotiation time and the mean F over the same trials.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::evaluator::{Evaluator, SAMPLE_STEPS};
use crate::experiments::post_evaluation::mean_and_sem;
use crate::files::write_atomic;
use crate::model::flocking::first_ordered;
use crate::model::metrics::{order_parameter, polarisation, tracked};
use crate::model::Group;
use crate::model::{Genotype, Model, TrialKey};
use crate::plots::{Series, SvgChart};

/// The default negotiation threshold, π/4 rad (see `gpu-align polarisation --help`).
pub const DEFAULT_THRESHOLD_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// One group size's results.
#[derive(Clone, Debug)]
pub struct SizeResult {
    pub robots: u32,
    pub trials: u32,
    /// (second, mean P, standard error) at θ(0), θ(5), θ(10), …
    pub series: Vec<(f64, f64, f64)>,
    /// Mean F_e over the trials and its standard error.
    pub fitness: (f64, f64),
    /// The first second from which the mean polarisation stays below the
    /// threshold to the end of the trial; `None` if it never does.
    pub negotiation_s: Option<f64>,
    /// Fraction of robot-steps in which a robot received a signal.
    pub reception_rate: f64,
    /// The order parameter (`metrics::order_parameter`) at θ(T), mean over trials.
    pub final_order: f64,
    /// Under drive, SPEC §10's metrics, means over the trials.
    pub drive: Option<DriveResult>,
    /// Under drive, R, K and C at every heading sample, mean ± s.e. over
    /// the trials.
    pub flock_series: Option<FlockSeries>,
    /// Each trial's first ordered second (`flocking::first_ordered`), in
    /// trial order; `None` where it never was.
    pub ordered_s: Vec<Option<f64>>,
}

/// A drive trial's order over time, mean ± s.e. over trials, at the
/// heading samples' seconds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlockSeries {
    /// R, the order parameter.
    pub order: Vec<(f64, f64, f64)>,
    pub not_alone: Vec<(f64, f64, f64)>,
    pub cluster: Vec<(f64, f64, f64)>,
}

/// What robots that drive did, mean over trials (SPEC §10 "Metrics").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveResult {
    /// K at p(T).
    pub final_not_alone: f64,
    /// C, the largest cluster's share, at p(T).
    pub final_cluster: f64,
    /// Φ over the second half.
    pub travel: f64,
    pub blocked_per_robot_s: f64,
    /// With proximity sensors, (robot, sensor, step) with x_j > 0.5 per
    /// robot-second (SPEC §11; 0 without).
    pub contacts_per_robot_s: f64,
    /// The centroid's mean speed over the second half.
    pub centroid_speed_m_s: f64,
}

/// One row of summary.csv.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SummaryRow {
    pub robots: u32,
    pub trials: u32,
    pub mean_f: f64,
    pub sem_f: f64,
    pub threshold: f64,
    /// Empty when the mean polarisation never settles below the threshold.
    pub negotiation_s: Option<f64>,
    pub final_polarisation: f64,
    pub reception_rate: f64,
}

/// One row of polarisation.csv.
#[derive(Serialize)]
pub struct SeriesRow {
    pub robots: u32,
    pub second: f64,
    pub mean: f64,
    pub sem: f64,
    pub trials: u32,
}

/// Runs `genotype` on trials (seed, first_trial + k), k < trials, on
/// `evaluator` (whose model sets N): the polarisation series of every trial
/// from its records, the headings read as a tracker of `tracking_deg`
/// degrees would (SPEC §7; 0: exactly), and F_e of the same trials.
#[allow(clippy::too_many_arguments)]
pub fn polarisation_of(
    model: &Model,
    evaluator: &mut dyn Evaluator,
    genotype: &Genotype,
    seed: u32,
    first_trial: u32,
    trials: u32,
    threshold: f64,
    tracking_deg: f64,
) -> Result<SizeResult> {
    let keys: Vec<TrialKey> = (0..trials)
        .map(|k| TrialKey {
            seed,
            trial: first_trial + k,
        })
        .collect();
    let seconds_per_sample = SAMPLE_STEPS as f64 * model.config.arena.dt_s;
    let mut series: Vec<Vec<f32>> = vec![];
    let (mut orders, mut not_alone, mut clusters) = (vec![], vec![], vec![]);
    let mut ordered_s = vec![];
    let (mut heard, mut robot_steps, mut order) = (0u64, 0u64, 0.0);
    let mut drive = model.drives().then(DriveResult::default);
    for &key in &keys {
        let samples = evaluator.sample(genotype, key, SAMPLE_STEPS)?;
        heard += samples.receptions;
        robot_steps += samples.robot_steps;
        order += order_parameter(&samples.last) / trials as f64;
        if let (Some(sum), Some(travel)) = (&mut drive, &samples.travel) {
            let share = 1.0 / trials as f64;
            sum.final_not_alone += *travel.not_alone.last().expect("p(T)") as f64 * share;
            sum.final_cluster += *travel.cluster.last().expect("p(T)") as f64 * share;
            sum.travel += travel.travel() as f64 * share;
            sum.blocked_per_robot_s += travel.blocked_per_robot_s(model.steps()) * share;
            sum.contacts_per_robot_s += travel.contacts_per_robot_s(model.steps()) * share;
            sum.centroid_speed_m_s += travel.centroid_speed_m_s() * share;
        }
        let trial_order: Vec<f64> = samples
            .headings
            .iter()
            .map(|h| order_parameter(h))
            .collect();
        ordered_s.push(
            first_ordered(&trial_order, samples.travel.as_ref(), seconds_per_sample)
                .map(|i| i as f64 * seconds_per_sample),
        );
        if let Some(travel) = &samples.travel {
            // K and C are also sampled at p(T) when T is not a multiple of
            // the stride: the series keeps the heading samples' instants.
            let at = trial_order.len();
            orders.push(trial_order.iter().map(|&r| r as f32).collect());
            not_alone.push(travel.not_alone[..at].to_vec());
            clusters.push(travel.cluster[..at].to_vec());
        }
        series.push(
            samples
                .headings
                .iter()
                .map(|h| polarisation(&tracked_all(h, tracking_deg)))
                .collect(),
        );
    }
    let groups: Vec<Group> = keys.iter().map(|&key| Group { genotype: 0, key }).collect();
    let fitness = evaluator.evaluate(std::slice::from_ref(genotype), &groups)?;
    let points = mean_series(&series, seconds_per_sample);
    let flock_series = drive.is_some().then(|| FlockSeries {
        order: mean_series(&orders, seconds_per_sample),
        not_alone: mean_series(&not_alone, seconds_per_sample),
        cluster: mean_series(&clusters, seconds_per_sample),
    });
    Ok(SizeResult {
        robots: model.params.robots,
        trials,
        negotiation_s: negotiation_time(&points, threshold),
        series: points,
        fitness: mean_and_sem(&fitness),
        reception_rate: heard as f64 / robot_steps as f64,
        final_order: order,
        drive,
        flock_series,
        ordered_s,
    })
}

/// Every heading of a sample as a tracker of `accuracy_deg` reads it (the
/// sample itself at 0, uncopied).
pub fn tracked_all(headings: &[f32], accuracy_deg: f64) -> Cow<'_, [f32]> {
    if accuracy_deg == 0.0 {
        return Cow::Borrowed(headings);
    }
    headings.iter().map(|&h| tracked(h, accuracy_deg)).collect()
}

/// (second, mean, standard error) of the trials' series, sample by sample.
pub fn mean_series(series: &[Vec<f32>], seconds_per_sample: f64) -> Vec<(f64, f64, f64)> {
    (0..series[0].len())
        .map(|i| {
            let at: Vec<f32> = series.iter().map(|s| s[i]).collect();
            let (mean, sem) = mean_and_sem(&at);
            (i as f64 * seconds_per_sample, mean, sem)
        })
        .collect()
}

/// The files `write_results` writes into `dir` for sizes `robots`:
/// polarisation.csv, summary.csv, polarisation.svg, then polarisation-nN.svg
/// per size; robots that drive add flocking.csv and flocking.svg.
pub fn output_paths(dir: &Path, robots: &[u32], drives: bool) -> Vec<PathBuf> {
    let flocking: &[&str] = if drives {
        &["flocking.csv", "flocking.svg"]
    } else {
        &[]
    };
    ["polarisation.csv", "summary.csv", "polarisation.svg"]
        .iter()
        .map(|f| dir.join(f))
        .chain(
            robots
                .iter()
                .map(|n| dir.join(format!("polarisation-n{n}.svg"))),
        )
        .chain(flocking.iter().map(|f| dir.join(f)))
        .collect()
}

/// One row of flocking.csv: R, K and C of a size at one second, mean and
/// standard error over the trials.
#[derive(Serialize)]
pub struct FlockRow {
    pub robots: u32,
    pub second: f64,
    pub order: f64,
    pub order_sem: f64,
    pub not_alone: f64,
    pub not_alone_sem: f64,
    pub cluster: f64,
    pub cluster_sem: f64,
    pub trials: u32,
}

/// flocking.csv and flocking.svg (R and C against time, a pair of lines
/// per size) from the sizes that drove.
fn write_flocking(csv_path: &Path, svg_path: &Path, results: &[SizeResult]) -> Result<()> {
    let mut rows = vec![];
    let mut series = vec![];
    for r in results {
        let Some(f) = &r.flock_series else { continue };
        for ((o, k), c) in f.order.iter().zip(&f.not_alone).zip(&f.cluster) {
            rows.push(FlockRow {
                robots: r.robots,
                second: o.0,
                order: o.1,
                order_sem: o.2,
                not_alone: k.1,
                not_alone_sem: k.2,
                cluster: c.1,
                cluster_sem: c.2,
                trials: r.trials,
            });
        }
        let mean = |s: &[(f64, f64, f64)]| s.iter().map(|&(t, m, _)| (t, m)).collect();
        series.push(Series::line(format!("R, N = {}", r.robots), mean(&f.order)));
        series.push(Series::line(
            format!("C, N = {}", r.robots),
            mean(&f.cluster),
        ));
    }
    crate::files::write_csv(csv_path, &rows)?;
    let trials = results.first().map_or(0, |r| r.trials);
    SvgChart {
        title: &format!("Order R and largest cluster C, mean over {trials} trials"),
        x_label: "time (s)",
        y_label: "R, C",
        y_range: Some((0.0, 1.0)),
        legend_top: false,
        series,
    }
    .write_svg(svg_path)
}

/// Writes the series and summary as CSV and the plots (one per size and
/// all sizes together); returns the summary rows.
pub fn write_results(
    dir: &Path,
    results: &[SizeResult],
    threshold: f64,
) -> Result<Vec<SummaryRow>> {
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let robots: Vec<u32> = results.iter().map(|r| r.robots).collect();
    let drives = results.iter().any(|r| r.flock_series.is_some());
    let paths = output_paths(dir, &robots, drives);
    let mut series_csv = csv::Writer::from_writer(vec![]);
    let mut summary_csv = csv::Writer::from_writer(vec![]);
    let mut summary = vec![];
    for r in results {
        for &(second, mean, sem) in &r.series {
            series_csv
                .serialize(SeriesRow {
                    robots: r.robots,
                    second,
                    mean,
                    sem,
                    trials: r.trials,
                })
                .expect("a row always serialises");
        }
        let row = SummaryRow {
            robots: r.robots,
            trials: r.trials,
            mean_f: r.fitness.0,
            sem_f: r.fitness.1,
            threshold,
            negotiation_s: r.negotiation_s,
            final_polarisation: r.series.last().map_or(f64::NAN, |p| p.1),
            reception_rate: r.reception_rate,
        };
        summary_csv
            .serialize(&row)
            .expect("a row always serialises");
        summary.push(row);
    }
    let bytes = |w: csv::Writer<Vec<u8>>| w.into_inner().expect("writing to a Vec");
    write_atomic(&paths[0], &bytes(series_csv))?;
    write_atomic(&paths[1], &bytes(summary_csv))?;
    let line = |r: &SizeResult| curve(r, format!("N = {}", r.robots));
    let y_max = top(results);
    for (r, path) in results.iter().zip(&paths[3..]) {
        SvgChart {
            title: &format!(
                "Polarisation, {} robots, mean ± s.e. over {} trials",
                r.robots, r.trials
            ),
            x_label: "time (s)",
            y_label: "polarisation (rad)",
            y_range: Some((0.0, y_max)),
            legend_top: true,
            series: vec![line(r)],
        }
        .write_svg(path)?;
    }
    let trials = results.first().map_or(0, |r| r.trials);
    SvgChart {
        title: &format!("Polarisation, mean ± s.e. over {trials} trials"),
        x_label: "time (s)",
        y_label: "polarisation (rad)",
        y_range: Some((0.0, y_max)),
        legend_top: true,
        series: results.iter().map(line).collect(),
    }
    .write_svg(&paths[2])?;
    if drives {
        let n = paths.len();
        write_flocking(&paths[n - 2], &paths[n - 1], results)?;
    }
    Ok(summary)
}

/// A size's mean polarisation with its ± s.e. band.
fn curve(r: &SizeResult, label: String) -> Series {
    Series {
        label,
        points: r.series.iter().map(|&(t, m, _)| (t, m)).collect(),
        band: r
            .series
            .iter()
            .map(|&(t, m, s)| (t, m - s, m + s))
            .collect(),
    }
}

/// The top of a polarisation chart: π, or the highest mean + s.e. above it.
fn top(results: &[SizeResult]) -> f64 {
    results
        .iter()
        .flat_map(|r| r.series.iter().map(|p| p.1 + p.2))
        .fold(std::f64::consts::PI, f64::max)
}

/// Tracked and simulated polarisation together, each size's two curves
/// (mean ± s.e.) on one chart.
pub fn write_comparison(
    path: &Path,
    tracked: &[SizeResult],
    simulated: &[SizeResult],
) -> Result<()> {
    let line = |r: &SizeResult, what: &str| {
        curve(r, format!("N = {}, {what} ({} trials)", r.robots, r.trials))
    };
    let series = tracked
        .iter()
        .zip(simulated)
        .flat_map(|(t, s)| [line(t, "robots"), line(s, "simulated")])
        .collect();
    let y_max = top(tracked).max(top(simulated));
    SvgChart {
        title: "Polarisation of tracked robots and of simulated ones, mean ± s.e.",
        x_label: "time (s)",
        y_label: "polarisation (rad)",
        y_range: Some((0.0, y_max)),
        legend_top: true,
        series,
    }
    .write_svg(path)
}

/// The first sample time after which every mean stays below `threshold`.
pub fn negotiation_time(series: &[(f64, f64, f64)], threshold: f64) -> Option<f64> {
    let settled_from = series
        .iter()
        .rposition(|&(_, mean, _)| mean >= threshold)
        .map_or(0, |i| i + 1);
    series.get(settled_from).map(|&(t, _, _)| t)
}

#[cfg(test)]
mod tests {
    use super::negotiation_time;

    #[test]
    fn negotiation_time_is_when_it_settles_for_good() {
        let s = |means: &[f64]| -> Vec<(f64, f64, f64)> {
            means
                .iter()
                .enumerate()
                .map(|(i, &m)| (i as f64, m, 0.0))
                .collect()
        };
        assert_eq!(negotiation_time(&s(&[3.0, 1.0, 0.2, 0.1]), 0.5), Some(2.0));
        // Dipping below and coming back up does not count.
        assert_eq!(
            negotiation_time(&s(&[3.0, 0.1, 0.9, 0.2, 0.1]), 0.5),
            Some(3.0)
        );
        assert_eq!(negotiation_time(&s(&[0.1, 0.1]), 0.5), Some(0.0));
        assert_eq!(negotiation_time(&s(&[3.0, 0.1, 0.9]), 0.5), None);
    }
}
