//! Conditions compared across seeds: each run directory is a condition,
//! each of its runs one value (its post-evaluated best), and every
//! condition is tested against the first (the base).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::error::{Error, Result};
use crate::escape::markdown_cell;
use crate::evolution::run_dir::{run_dir, Saved};
use crate::experiments::post_evaluation::BEST_EVOLVED;
use crate::model::Genotype;
use crate::stats::{bootstrap_mean_difference, mann_whitney, Describe, MannWhitney};

/// One run's best evolved genotype, as post-evaluate wrote it.
#[derive(Clone, Debug, Deserialize)]
pub struct BestEvolved {
    pub genes: Vec<f32>,
    pub seed: u32,
    pub generation: u32,
    pub post_mean: f64,
    pub post_sem: f64,
    pub post_trials: u32,
}

impl BestEvolved {
    pub fn genotype(&self) -> Result<Genotype> {
        Genotype::new(self.genes.clone())
    }
}

pub struct Condition {
    pub label: String,
    pub dir: PathBuf,
    /// The config the runs evolved under.
    pub config: Config,
    pub runs: Vec<BestEvolved>,
}

impl Condition {
    /// The runs of a post-evaluated run directory.
    pub fn load(dir: &Path) -> Result<Condition> {
        let saved = Saved::read(dir)?;
        let count = saved.header.runs.len();
        let runs = saved
            .header
            .runs
            .iter()
            .map(|r| {
                let path = run_dir(dir, r.seed, count).join(BEST_EVOLVED);
                let text = std::fs::read_to_string(&path).map_err(|e| match e.kind() {
                    std::io::ErrorKind::NotFound => Error::RunDir {
                        path: path.clone(),
                        message:
                            "is missing: run `gpu-align post-evaluate` on the run directory first"
                                .into(),
                    },
                    _ => Error::io(&path)(e),
                })?;
                serde_json::from_str(&text).map_err(|e| Error::RunDir {
                    path: path.clone(),
                    message: e.to_string(),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let label = dir.file_name().map_or_else(
            || dir.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        Ok(Condition {
            label,
            dir: dir.to_owned(),
            config: saved.config,
            runs,
        })
    }
}

/// One row of the comparison table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub condition: String,
    pub n: usize,
    pub mean: f64,
    pub sd: f64,
    pub median: f64,
    pub q1: f64,
    pub q3: f64,
    /// Runs whose value reaches the success threshold.
    pub successes: usize,
    /// Against the base (absent for the base itself): mean − base mean,
    /// its 95% bootstrap interval, and the two-sided Mann–Whitney U test.
    pub difference: Option<f64>,
    pub ci_low: Option<f64>,
    pub ci_high: Option<f64>,
    pub u: Option<f64>,
    pub p: Option<f64>,
}

/// Rows for `values` (one list per condition, the first is the base).
pub fn compare(labels: &[String], values: &[Vec<f64>], success: f64) -> Vec<Row> {
    let base = &values[0];
    labels
        .iter()
        .zip(values)
        .enumerate()
        .map(|(i, (label, v))| {
            let d = Describe::of(v);
            let against = (i > 0).then(|| {
                let (lo, hi) = bootstrap_mean_difference(v, base, 0.95, 10_000, 1);
                let MannWhitney { u, p, .. } = mann_whitney(v, base);
                (d.mean - Describe::of(base).mean, lo, hi, u, p)
            });
            Row {
                condition: label.clone(),
                n: d.n,
                mean: d.mean,
                sd: d.sd,
                median: d.median,
                q1: d.q1,
                q3: d.q3,
                successes: v.iter().filter(|&&x| x >= success).count(),
                difference: against.map(|a| a.0),
                ci_low: against.map(|a| a.1),
                ci_high: against.map(|a| a.2),
                u: against.map(|a| a.3),
                p: against.map(|a| a.4),
            }
        })
        .collect()
}

/// The rows as a Markdown table.
pub fn markdown(rows: &[Row], success: f64) -> String {
    let (header, rule) = table_header(&rows[0].condition, success);
    let mut out = format!("{header}\n{rule}\n");
    for r in rows {
        out += &table_cells(r);
        out += "\n";
    }
    out
}

/// The header and rule lines of the table, each ending in `|`, so more
/// columns can follow.
pub fn table_header(base: &str, success: f64) -> (String, String) {
    (
        format!(
            "| condition | runs | mean | sd | median | IQR | success (≥ {success}) | Δ mean vs {} [95% CI] | Mann–Whitney U, p |",
            markdown_cell(base)
        ),
        "|---|---|---|---|---|---|---|---|---|".into(),
    )
}

/// One row's cells, ending in `|`.
pub fn table_cells(r: &Row) -> String {
    let (vs, test) = match (r.difference, r.ci_low, r.ci_high, r.u, r.p) {
        (Some(diff), Some(lo), Some(hi), Some(u), Some(p)) => (
            format!("{diff:+.4} [{lo:+.4}, {hi:+.4}]"),
            format!("U = {u}, p = {p:.3}"),
        ),
        _ => ("(base)".into(), "".into()),
    };
    format!(
        "| {} | {} | {:.4} | {:.4} | {:.4} | {:.4}–{:.4} | {}/{} | {vs} | {test} |",
        markdown_cell(&r.condition),
        r.n,
        r.mean,
        r.sd,
        r.median,
        r.q1,
        r.q3,
        r.successes,
        r.n
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run directory's name reaches the table and the CSV as text, never
    /// as their syntax.
    #[test]
    fn hostile_labels_stay_inside_their_cell() {
        let labels = ["base|x\n| 1 |".to_string(), "a,\"b\"\nc".to_string()];
        let rows = compare(&labels, &[vec![0.5, 0.6], vec![0.7, 0.8]], 0.5);
        let md = markdown(&rows, 0.5);
        assert_eq!(md.lines().count(), 4, "{md}");
        for line in md.lines() {
            let unescaped = line.replace("\\|", "");
            assert_eq!(unescaped.matches('|').count(), 10, "{line}");
        }
        let mut csv = csv::Writer::from_writer(vec![]);
        for row in &rows {
            csv.serialize(row).unwrap();
        }
        let bytes = csv.into_inner().unwrap();
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        let back: Vec<String> = reader
            .records()
            .map(|r| r.unwrap()[0].to_string())
            .collect();
        assert_eq!(back, labels);
    }
}
