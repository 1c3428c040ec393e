//! `gpu-align compare BASE OTHER…`: post-evaluated conditions side by
//! side, each tested against the base across its seeds.

use std::path::PathBuf;

use super::args::{BackendArgs, ModelArgs};
use gpu_align::experiments::compare::{compare, markdown, Condition};
use gpu_align::files::write_csv;
use gpu_align::model::Group;
use gpu_align::{Error, TrialKey};

#[derive(clap::Args)]
pub struct Args {
    /// Post-evaluated run directories; the first is the base.
    #[arg(required = true, num_args = 1..)]
    run_dirs: Vec<PathBuf>,
    /// A run succeeds when its value reaches this [default: 0.5, i.e. the
    /// worst pair of headings under 90° apart on average, with `max` pairs].
    #[arg(long, default_value_t = 0.5)]
    success: f64,
    /// Instead of each run's own post-evaluation, evaluate its best evolved
    /// genotype anew on this many post-evaluation trials of its seed, under
    /// the base run's config (or --config) with the model flags on top.
    #[arg(long, value_name = "TRIALS", value_parser = clap::value_parser!(u32).range(1..))]
    reevaluate: Option<u32>,
    /// Also write the rows as CSV.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    backend: BackendArgs,
    #[command(flatten)]
    model: ModelArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(csv) = &args.csv {
        super::args::refuse_existing(std::slice::from_ref(csv), args.force)?;
    }
    let conditions = args
        .run_dirs
        .iter()
        .map(|d| Condition::load(d))
        .collect::<gpu_align::Result<Vec<_>>>()?;
    let mut labels: Vec<String> = conditions.iter().map(|c| c.label.clone()).collect();
    for i in 0..labels.len() {
        if labels[..i].contains(&labels[i]) {
            labels[i] = conditions[i].dir.display().to_string();
        }
    }
    let values: Vec<Vec<f64>> = match args.reevaluate {
        None => conditions
            .iter()
            .map(|c| c.runs.iter().map(|r| r.post_mean).collect())
            .collect(),
        Some(trials) => {
            let model = reevaluation_model(&args, &conditions)?;
            let mut evaluator = args.backend.evaluator(model)?;
            let mut all = vec![];
            for c in &conditions {
                let genotypes = c
                    .runs
                    .iter()
                    .map(|r| r.genotype())
                    .collect::<gpu_align::Result<Vec<_>>>()?;
                let groups: Vec<Group> = c
                    .runs
                    .iter()
                    .enumerate()
                    .flat_map(|(g, r)| {
                        (0..trials).map(move |k| Group {
                            genotype: g as u32,
                            key: TrialKey::post_evaluation(r.seed, k),
                        })
                    })
                    .collect();
                let f = evaluator.evaluate(&genotypes, &groups)?;
                all.push(
                    f.chunks(trials as usize)
                        .map(|t| t.iter().map(|&x| x as f64).sum::<f64>() / trials as f64)
                        .collect(),
                );
            }
            all
        }
    };
    if values.iter().any(|v| v.is_empty()) {
        return Err(Error::Config {
            key: "run_dirs".into(),
            message: "a condition has no runs".into(),
        }
        .into());
    }
    let rows = compare(&labels, &values, args.success);
    print!("{}", markdown(&rows, args.success));
    if let Some(path) = &args.csv {
        write_csv(path, &rows)?;
    }
    Ok(())
}

/// The model `--reevaluate` runs: the base condition's config (or
/// --config), at its own N unless --robots, with the model flags on top.
/// A condition that evolved under another motion, fitness or N is named.
fn reevaluation_model(
    args: &Args,
    conditions: &[Condition],
) -> gpu_align::Result<gpu_align::Model> {
    let base = conditions[0].config.clone();
    let robots = args.model.robots.or(Some(base.arena.robots));
    let config = args.model.arena.config_over(base, robots, &[])?;
    let what = |c: &gpu_align::Config| {
        format!(
            "motion {}, fitness.measure {}, N = {}",
            c.arena.motion.name(),
            gpu_align::config::value_name(&c.fitness.measure),
            c.arena.robots
        )
    };
    eprintln!("re-evaluating under {}", what(&config));
    for c in conditions {
        if what(&c.config) != what(&config) {
            eprintln!(
                "gpu-align: note: {} evolved under {}, and is re-evaluated under the model above",
                c.label,
                what(&c.config)
            );
        }
    }
    gpu_align::Model::new(config)
}
