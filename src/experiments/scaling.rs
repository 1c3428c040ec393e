//! The scalability experiment the paper claims but never ran (§1–2): one
//! genotype's polarisation, fitness and negotiation time against N, per
//! layout, with what the channel offers at each size.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::config::Layout;
use crate::error::{Error, Result};
use crate::experiments::polarisation::SizeResult;
use crate::files::write_csv;
use crate::model::Model;
use crate::plots::{Chart, Series};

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
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centroid_speed_m_s: Option<f64>,
}

impl ScalingRow {
    pub fn new(layout: Layout, model: &Model, result: &SizeResult, threshold: f64) -> ScalingRow {
        let g = &model.geometry;
        let n = g.robots as usize;
        let range = model.params.range_m;
        // In earshot and in range without noise.
        let audible = g.pairs.iter().filter(|p| p.distance_m < range).count();
        let diameter = g.diameter_m();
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
            centroid_speed_m_s: result.drive.map(|d| d.centroid_speed_m_s),
        }
    }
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
        Chart {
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
