//! The scalability experiment the paper claims but never ran (§1–2): one
//! genotype's polarisation, fitness and negotiation time against N, per
//! layout, with what the channel offers at each size.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::config::Layout;
use crate::error::{Error, Result};
use crate::experiments::polarisation::{FlockSeries, SizeResult};
use crate::files::write_csv;
use crate::model::flocking::hop_diameter;
use crate::model::Model;
use crate::plots::{Series, SvgChart};

/// One row of scaling.csv: a layout and group size.
#[derive(Clone, Debug, Serialize)]
pub struct ScalingRow {
    pub layout: String,
    pub robots: u32,
    pub trials: u32,
    pub mean_f: f64,
    pub sem_f: f64,
    /// Mean polarisation at the last sample.
    pub final_polarisation: f64,
    /// Mean order parameter at θ(T) (`metrics::order_parameter`).
    pub final_order: f64,
    pub threshold: f64,
    /// Empty when the mean polarisation never settles below the threshold.
    pub negotiation_s: Option<f64>,
    /// Fraction of robot-steps in which a robot received a signal.
    pub reception_rate: f64,
    /// Mean number of robots a robot can hear at all: in range without
    /// noise, and in sight.
    pub neighbours_in_range: f64,
    /// The largest distance between two robots, in metres.
    pub diameter_m: f64,
    /// Under drive (SPEC §10, no columns under spin): K and C at the end,
    /// Φ over the second half, blocked moves per robot-second, the
    /// centroid's speed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_not_alone: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_cluster: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub travel: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blocked_per_robot_s: Option<f64>,
    /// With proximity sensors (SPEC §11): contacts per robot-second.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contacts_per_robot_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centroid_speed_m_s: Option<f64>,
    /// Under drive: R, K and C over the second half (the mean of the
    /// trials' mean at the samples from T/2 on).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_order: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_not_alone: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_cluster: Option<f64>,
    /// With `--time-to-order` only (no columns otherwise): the swarm's
    /// diameter in communication hops at p(0) (`flocking::hop_diameter`),
    /// how many trials were ordered (`flocking::first_ordered`), and the
    /// mean of their first ordered seconds (an empty field when none was).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hops: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ordered_trials: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ordered_s: Option<Option<f64>>,
}

impl ScalingRow {
    pub fn new(layout: Layout, model: &Model, result: &SizeResult, threshold: f64) -> ScalingRow {
        let g = &model.geometry;
        let n = g.robots as usize;
        let range = model.params.range_m;
        // In earshot and in range without noise.
        let audible = g.pairs.iter().filter(|p| p.distance_m < range).count();
        let diameter = g.diameter_m();
        let half_s = (model.steps() / 2) as f64 * model.config.arena.dt_s;
        let half = |series: fn(&FlockSeries) -> &Vec<(f64, f64, f64)>| {
            let f = result.flock_series.as_ref()?;
            let late: Vec<f64> = series(f)
                .iter()
                .filter(|p| p.0 >= half_s)
                .map(|p| p.1)
                .collect();
            Some(late.iter().sum::<f64>() / late.len().max(1) as f64)
        };
        ScalingRow {
            layout: format!("{layout:?}").to_lowercase(),
            robots: result.robots,
            trials: result.trials,
            mean_f: result.fitness.0,
            sem_f: result.fitness.1,
            final_polarisation: result.series.last().map_or(f64::NAN, |p| p.1),
            final_order: result.final_order,
            threshold,
            negotiation_s: result.negotiation_s,
            reception_rate: result.reception_rate,
            neighbours_in_range: audible as f64 / n as f64,
            diameter_m: diameter,
            final_not_alone: result.drive.map(|d| d.final_not_alone),
            final_cluster: result.drive.map(|d| d.final_cluster),
            travel: result.drive.map(|d| d.travel),
            blocked_per_robot_s: result.drive.map(|d| d.blocked_per_robot_s),
            contacts_per_robot_s: result
                .drive
                .filter(|_| model.params.proximity_m > 0.0)
                .map(|d| d.contacts_per_robot_s),
            centroid_speed_m_s: result.drive.map(|d| d.centroid_speed_m_s),
            half_order: half(|f| &f.order),
            half_not_alone: half(|f| &f.not_alone),
            half_cluster: half(|f| &f.cluster),
            hops: None,
            ordered_trials: None,
            ordered_s: None,
        }
    }

    /// The row with the time-to-order columns of `result`, for the swarm
    /// of `model`.
    pub fn with_time_to_order(mut self, model: &Model, result: &SizeResult) -> ScalingRow {
        let ordered: Vec<f64> = result.ordered_s.iter().flatten().copied().collect();
        self.hops = Some(hop_diameter(&model.params, &model.start_centres()));
        self.ordered_trials = Some(ordered.len() as u32);
        self.ordered_s =
            Some((!ordered.is_empty()).then(|| ordered.iter().sum::<f64>() / ordered.len() as f64));
        self
    }
}

/// The exponent z of t ∝ D^z for one layout's rows: the least-squares
/// slope of ln(ordered_s) against ln(hops) over the sizes at which every
/// trial was ordered (and D ≥ 1), with how many sizes that was; `None`
/// with fewer than two such sizes or none with distinct D.
pub fn order_exponent(rows: &[ScalingRow], layout: &str) -> Option<(f64, usize)> {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.layout == layout && r.ordered_trials == Some(r.trials))
        .filter_map(|r| {
            let (hops, seconds) = (r.hops?, r.ordered_s??);
            (hops >= 1 && seconds > 0.0).then(|| ((hops as f64).ln(), seconds.ln()))
        })
        .collect();
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (points.len() >= 2 && sxx > 0.0).then(|| (sxy / sxx, points.len()))
}

/// The files `write_results` writes into `dir`.
pub fn output_paths(dir: &Path) -> Vec<PathBuf> {
    [
        "scaling.csv",
        "scaling-polarisation.svg",
        "scaling-order.svg",
        "scaling-fitness.svg",
        "scaling-negotiation.svg",
    ]
    .iter()
    .map(|f| dir.join(f))
    .collect()
}

/// Writes scaling.csv and four plots against log₂ N, a line per layout:
/// the final polarisation, the final order parameter, mean F, and the
/// negotiation time (sizes that never settle are left out of that one).
pub fn write_results(dir: &Path, rows: &[ScalingRow]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let paths = output_paths(dir);
    write_csv(&paths[0], rows)?;

    let mut layouts: Vec<&str> = rows.iter().map(|r| r.layout.as_str()).collect();
    layouts.dedup();
    let by_layout = |value: &dyn Fn(&ScalingRow) -> Option<f64>| -> Vec<Series> {
        layouts
            .iter()
            .map(|&layout| {
                Series::line(
                    layout,
                    rows.iter()
                        .filter(|r| r.layout == layout)
                        .filter_map(|r| Some(((r.robots as f64).log2(), value(r)?)))
                        .collect(),
                )
            })
            .collect()
    };
    let trials = rows.first().map_or(0, |r| r.trials);
    let charts = [
        (
            "final polarisation (rad)",
            "Final polarisation against group size",
            false,
            by_layout(&|r| Some(r.final_polarisation)),
        ),
        (
            "final order parameter",
            "Order parameter |mean heading vector| at the end, against group size",
            true,
            by_layout(&|r| Some(r.final_order)),
        ),
        (
            "mean F",
            "Mean fitness F against group size",
            true,
            by_layout(&|r| Some(r.mean_f)),
        ),
        (
            "negotiation time (s)",
            "Negotiation time against group size (sizes that settle)",
            false,
            by_layout(&|r| r.negotiation_s),
        ),
    ];
    for ((y_label, title, legend_top, series), path) in charts.into_iter().zip(&paths[1..]) {
        SvgChart {
            title: &format!("{title}, {trials} trials each"),
            x_label: "log2 N",
            y_label,
            y_range: None,
            legend_top,
            series,
        }
        .write_svg(path)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(layout: &str, hops: u32, ordered: u32, seconds: Option<f64>) -> ScalingRow {
        ScalingRow {
            layout: layout.into(),
            robots: hops * hops,
            trials: 2,
            mean_f: 0.0,
            sem_f: 0.0,
            final_polarisation: 0.0,
            final_order: 0.0,
            threshold: 0.0,
            negotiation_s: None,
            reception_rate: 0.0,
            neighbours_in_range: 0.0,
            diameter_m: 0.0,
            final_not_alone: None,
            final_cluster: None,
            travel: None,
            blocked_per_robot_s: None,
            contacts_per_robot_s: None,
            centroid_speed_m_s: None,
            half_order: None,
            half_not_alone: None,
            half_cluster: None,
            hops: Some(hops),
            ordered_trials: Some(ordered),
            ordered_s: Some(seconds),
        }
    }

    #[test]
    fn the_exponent_is_the_slope_over_sizes_where_every_trial_ordered() {
        // t = 3 D²: z = 2; the size where one trial of two ordered is left out.
        let rows = [
            row("grid", 2, 2, Some(12.0)),
            row("grid", 4, 2, Some(48.0)),
            row("grid", 8, 1, Some(1.0)),
            row("grid", 16, 2, Some(768.0)),
            row("disc", 4, 2, Some(10.0)),
            row("disc", 8, 0, None),
        ];
        let (z, sizes) = order_exponent(&rows, "grid").unwrap();
        assert!((z - 2.0).abs() < 1e-12, "{z}");
        assert_eq!(sizes, 3);
        assert_eq!(order_exponent(&rows, "disc"), None);
    }
}
