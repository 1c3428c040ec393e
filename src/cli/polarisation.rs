//! `gpu-align polarisation`: the paper's Figs. 5–7 for a genotype, per group size.

use std::path::PathBuf;

use super::args::{refuse_existing, ArenaArgs, BackendArgs, CurveArgs, GenotypeArgs};
use gpu_align::experiments::polarisation::{output_paths, polarisation_of, write_results};
use gpu_align::Model;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    genotypes: GenotypeArgs,
    /// Group sizes N (`3,4,6` or `3 4 6`).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = [3, 4, 6])]
    robots: Vec<u32>,
    #[command(flatten)]
    curve: CurveArgs,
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
    let threshold = args.curve.threshold()?;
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
            args.curve.first_trial,
            args.curve.trials,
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
