//! `gpu-align polarisation`: the paper's Figs. 5–7 for a genotype, per group size.

use std::path::PathBuf;

use super::args::{refuse_existing, ArenaArgs, BackendArgs, GenotypeArgs};
use gpu_align::experiments::polarisation::{output_paths, polarisation_of, write_results};
use gpu_align::{Error, Model};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    genotypes: GenotypeArgs,
    /// Group sizes N (`3,4,6` or `3 4 6`).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = [3, 4, 6])]
    robots: Vec<u32>,
    /// Trials per size: keys (seed, first-trial + k).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..))]
    trials: u32,
    #[arg(long, default_value_t = 0)]
    first_trial: u32,
    /// The group has negotiated a heading once the mean polarisation stays
    /// below this (radians) [default: π/4, a quarter of E[P] for independent
    /// random headings (π for every N), and above the ≈0.5 rad at which
    /// motor noise keeps an aligned group of an evolved controller].
    #[arg(long)]
    threshold: Option<f64>,
    /// Where the CSV files and plots go.
    #[arg(long, value_name = "DIR", default_value = "polarisation")]
    out: PathBuf,
    /// Replace files of an earlier run in DIR.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    backend: BackendArgs,
    #[command(flatten)]
    arena: ArenaArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let genotype = args.genotypes.load_one()?;
    let threshold = args
        .threshold
        .unwrap_or(gpu_align::experiments::polarisation::DEFAULT_THRESHOLD_RAD);
    if !(threshold.is_finite() && threshold > 0.0) {
        return Err(Error::Config {
            key: "threshold".into(),
            message: format!("must be a positive number of radians, got {threshold}"),
        }
        .into());
    }
    let paths = output_paths(&args.out, &args.robots);
    refuse_existing(&paths, args.force)?;
    // Every size's config first: a bad N fails before anything runs.
    let configs = args
        .robots
        .iter()
        .map(|&n| args.arena.config_with(Some(n)))
        .collect::<gpu_align::Result<Vec<_>>>()?;

    let mut results = vec![];
    for config in configs {
        let model = Model::new(config)?;
        let mut evaluator = args.backend.evaluator(model.clone())?;
        results.push(polarisation_of(
            &model,
            evaluator.as_mut(),
            &genotype,
            args.genotypes.seed,
            args.first_trial,
            args.trials,
            threshold,
        )?);
    }

    let summary = write_results(&args.out, &results, threshold)?;
    println!("robots  trials  mean F ± s.e.      negotiation (P < {threshold:.3})  final P");
    for r in &summary {
        println!(
            "{:>6}  {:>6}  {:.4} ± {:.4}    {:>24}  {:.3}",
            r.robots,
            r.trials,
            r.mean_f,
            r.sem_f,
            r.negotiation_s
                .map_or("never".to_owned(), |s| format!("{s:.0} s")),
            r.final_polarisation
        );
    }
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
