//! `study collect`: the study's results from whatever tasks are done,
//! whoever ran them, as one CSV, a Markdown table and a plot.

use std::path::Path;

use super::task::{stage, Messages, Stage, MESSAGES, POLARISATION_DIR};
use super::Study;
use crate::error::Result;
use crate::evolution::run_dir::run_dir;
use crate::experiments::compare::{compare, table_cells, table_header, BestEvolved, Row};
use crate::experiments::polarisation::SummaryRow;
use crate::experiments::post_evaluation::{read_post_csv, BEST_EVOLVED, POST_CSV};
use crate::files::write_atomic;
use crate::plots::{Series, SvgChart};

pub const RESULTS_CSV: &str = "results.csv";
pub const RESULTS_MD: &str = "results.md";
pub const RESULTS_SVG: &str = "results.svg";

/// What collect found: the rows, and the tasks that are not done.
pub struct Collected {
    pub rows: Vec<Row>,
    pub missing: Vec<String>,
    pub markdown: String,
}

/// What the done runs of one condition gave.
struct ConditionResults {
    label: String,
    /// Each run's post-evaluated mean F.
    values: Vec<f64>,
    /// Per size of the polarisation analysis: each run's negotiation time
    /// (None: never negotiated).
    negotiation: Vec<(u32, Vec<Option<f64>>)>,
    /// Each run's message entropy, bits.
    entropy: Vec<f64>,
    /// The mean over runs of the post-evaluation curve.
    curve: Option<Series>,
}

/// Builds the results of the done tasks of `study` in `dir` and writes
/// results.csv, results.md and results.svg there.
pub fn collect(
    study: &Study,
    dir: &Path,
    seeds_per_task: Option<usize>,
    success: f64,
) -> Result<Collected> {
    let mut missing = vec![];
    let conditions = (0..study.conditions.len())
        .map(|c| gather(study, dir, seeds_per_task, c, &mut missing))
        .collect::<Result<Vec<_>>>()?;
    // Conditions with no finished run are listed as missing, not compared.
    let present: Vec<&ConditionResults> =
        conditions.iter().filter(|c| !c.values.is_empty()).collect();
    let rows = if present
        .first()
        .is_none_or(|c| !std::ptr::eq(*c, &conditions[0]))
    {
        vec![]
    } else {
        let labels: Vec<String> = present.iter().map(|c| c.label.clone()).collect();
        let values: Vec<Vec<f64>> = present.iter().map(|c| c.values.clone()).collect();
        compare(&labels, &values, success)
    };
    let (csv, mut md) = tables(study, &conditions[0].label, &rows, &present, success);
    if !missing.is_empty() {
        md += "\nNot done yet:\n";
        for m in &missing {
            md += &format!("- {m}\n");
        }
    }
    write_atomic(&dir.join(RESULTS_CSV), &csv)?;
    write_atomic(&dir.join(RESULTS_MD), md.as_bytes())?;
    SvgChart {
        title: &format!("Study {}: post-evaluated best, mean over seeds", study.name),
        x_label: "generation",
        y_label: "mean F",
        y_range: Some((0.0, 1.0)),
        legend_top: false,
        series: conditions.into_iter().filter_map(|c| c.curve).collect(),
    }
    .write_svg(&dir.join(RESULTS_SVG))?;
    Ok(Collected {
        rows,
        missing,
        markdown: md,
    })
}

/// The done runs of condition `c`; the tasks not done go to `missing`.
fn gather(
    study: &Study,
    dir: &Path,
    seeds_per_task: Option<usize>,
    c: usize,
    missing: &mut Vec<String>,
) -> Result<ConditionResults> {
    let condition = &study.conditions[c];
    let mut results = ConditionResults {
        label: condition.label.clone(),
        values: vec![],
        negotiation: study
            .analyses
            .polarisation
            .iter()
            .flat_map(|p| p.robots.iter().map(|&n| (n, vec![])))
            .collect(),
        entropy: vec![],
        curve: None,
    };
    let mut curves: Vec<Vec<(f64, f64)>> = vec![];
    for task in study
        .tasks(seeds_per_task)
        .into_iter()
        .filter(|t| t.condition == c)
    {
        let state = stage(study, dir, &task);
        if state != Stage::Done {
            missing.push(format!(
                "{} seeds {:?}: {}",
                condition.label,
                task.seeds,
                describe(&state)
            ));
            continue;
        }
        let run = study.task_dir(dir, &task);
        for &seed in &task.seeds {
            let seed_dir = run_dir(&run, seed, task.seeds.len());
            let best: BestEvolved = read_json(&seed_dir.join(BEST_EVOLVED))?;
            results.values.push(best.post_mean);
            curves.push(
                read_post_csv(&seed_dir.join(POST_CSV))?
                    .iter()
                    .map(|r| (r.generation as f64, r.mean))
                    .collect(),
            );
            if study.analyses.polarisation.is_some() {
                let path = seed_dir.join(POLARISATION_DIR).join("summary.csv");
                let rows: Vec<SummaryRow> = crate::files::read_csv(&path)?;
                for (slot, row) in results.negotiation.iter_mut().zip(&rows) {
                    slot.1.push(row.negotiation_s);
                }
            }
            if study.analyses.communication.is_some() {
                let m: Messages = read_json(&seed_dir.join(MESSAGES))?;
                results.entropy.push(m.entropy_bits);
            }
        }
    }
    results.curve = mean_curve(&condition.label, &curves);
    Ok(results)
}

/// results.csv and results.md: a row per condition compared with the
/// first (`rows`, one per condition of `present`), with the negotiation
/// times and message entropy the analyses measured.
fn tables(
    study: &Study,
    first: &str,
    rows: &[Row],
    present: &[&ConditionResults],
    success: f64,
) -> (Vec<u8>, String) {
    let mut csv = csv::Writer::from_writer(vec![]);
    let sizes: Vec<u32> = study
        .analyses
        .polarisation
        .iter()
        .flat_map(|p| p.robots.clone())
        .collect();
    let communication = study.analyses.communication.is_some();
    let mut header: Vec<String> = [
        "condition",
        "runs",
        "mean",
        "sd",
        "median",
        "q1",
        "q3",
        "successes",
        "difference",
        "ci_low",
        "ci_high",
        "u",
        "p",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for n in &sizes {
        header.push(format!("negotiation_s_n{n}"));
        header.push(format!("negotiated_n{n}"));
    }
    if communication {
        header.push("message_entropy_bits".into());
    }
    csv.write_record(&header).expect("writing to a Vec");
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    let (header, rule) = table_header(first, success);
    let mut md = format!(
        "# Study {}\n\nPost-evaluated best of each run ({} trials).\n\n{header}",
        crate::escape::markdown_cell(&study.name),
        study.post_trials
    );
    for n in &sizes {
        md += &format!(" negotiation N = {n} |");
    }
    if communication {
        md += " message entropy |";
    }
    md += "\n";
    md += &rule;
    md += &"---|".repeat(sizes.len() + communication as usize);
    md += "\n";
    for (row, condition) in rows.iter().zip(present) {
        let mut record = vec![
            row.condition.clone(),
            row.n.to_string(),
            row.mean.to_string(),
            row.sd.to_string(),
            row.median.to_string(),
            row.q1.to_string(),
            row.q3.to_string(),
            row.successes.to_string(),
            opt(row.difference),
            opt(row.ci_low),
            opt(row.ci_high),
            opt(row.u),
            opt(row.p),
        ];
        md += &table_cells(row);
        for (_, times) in &condition.negotiation {
            let done: Vec<f64> = times.iter().flatten().copied().collect();
            let mean = (!done.is_empty()).then(|| done.iter().sum::<f64>() / done.len() as f64);
            record.push(opt(mean));
            record.push(done.len().to_string());
            md += &format!(
                " {} ({}/{}) |",
                mean.map_or("never".into(), |m| format!("{m:.0} s")),
                done.len(),
                times.len()
            );
        }
        if communication {
            let e = &condition.entropy;
            let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
            record.push(mean.to_string());
            md += &format!(" {mean:.3} bits |");
        }
        csv.write_record(&record).expect("writing to a Vec");
        md += "\n";
    }
    (csv.into_inner().expect("writing to a Vec"), md)
}

fn describe(stage: &Stage) -> String {
    match stage {
        Stage::NotStarted => "not started".into(),
        Stage::Evolving { done, of } => format!("evolving ({done} of {of} generations)"),
        Stage::PostEvaluating => "post-evaluating".into(),
        Stage::Analysing => "analysing".into(),
        Stage::Done => "done".into(),
    }
}

/// The mean over seeds at each generation they all have.
fn mean_curve(label: &str, curves: &[Vec<(f64, f64)>]) -> Option<Series> {
    (!curves.is_empty()).then(|| Series::line(label, crate::stats::mean_curve(curves)))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).map_err(crate::error::Error::io(path))?;
    serde_json::from_slice(&bytes).map_err(|e| crate::error::Error::RunDir {
        path: path.to_owned(),
        message: e.to_string(),
    })
}
