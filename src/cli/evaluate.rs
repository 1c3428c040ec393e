use std::io::Write;

use serde::Serialize;

use super::args::{BackendArgs, GenotypeArgs, ModelArgs, OutputArgs};
use gpu_align::evaluator::{check_batch, groups_on_trials};
use gpu_align::TrialKey;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    genotypes: GenotypeArgs,
    /// The first trial K; trials K..K+N−1 run.
    #[arg(long, default_value_t = 0)]
    first_trial: u32,
    /// How many trials N [default: the config's fitness.trials].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    trials: Option<u32>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    backend: BackendArgs,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    output: OutputArgs,
}

#[derive(Serialize)]
struct Evaluation {
    genotype: usize,
    /// (trial, F_e) for every trial.
    trials: Vec<TrialFitness>,
    mean: f64,
}

#[derive(Serialize)]
struct TrialFitness {
    trial: u32,
    fitness: f32,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let genotypes = args.genotypes.load()?;
    let trials = args.trials.unwrap_or(model.config.fitness.trials);
    check_batch(genotypes.len() as u64 * trials as u64)?;
    let keys: Vec<TrialKey> = (0..trials)
        .map(|e| TrialKey {
            seed: args.genotypes.seed,
            trial: args.first_trial + e,
        })
        .collect();
    let groups = groups_on_trials(genotypes.len(), &keys);
    let mut out = args.output.open(None, "the fitness table")?;
    let mut evaluator = args.backend.evaluator(model)?;
    let fitness = evaluator.evaluate(&genotypes, &groups)?;

    let evaluations: Vec<Evaluation> = fitness
        .chunks(keys.len())
        .enumerate()
        .map(|(genotype, f)| Evaluation {
            genotype,
            trials: keys
                .iter()
                .zip(f)
                .map(|(k, &fitness)| TrialFitness {
                    trial: k.trial,
                    fitness,
                })
                .collect(),
            mean: f.iter().map(|&x| x as f64).sum::<f64>() / f.len() as f64,
        })
        .collect();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &evaluations)?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "# {}; seed {}",
            evaluator.describe(),
            args.genotypes.seed
        )?;
        for e in &evaluations {
            for t in &e.trials {
                writeln!(
                    out,
                    "genotype {:>3}  trial {:>6}  F_e {:.6}",
                    e.genotype, t.trial, t.fitness
                )?;
            }
            writeln!(
                out,
                "genotype {:>3}  mean over {} trials  {:.6}",
                e.genotype,
                e.trials.len(),
                e.mean
            )?;
        }
    }
    out.finish()?;
    Ok(())
}
