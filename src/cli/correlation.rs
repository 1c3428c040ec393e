//! `gpu-align correlation`: how far alignment reaches in one swarm and how
//! fast it spreads, the heading correlation against distance and time.

use super::args::{refuse_existing, ExperimentArgs, GenotypeArgs, ModelArgs};
use gpu_align::evaluator::SAMPLE_STEPS;
use gpu_align::experiments::correlation::{correlation, output_paths, reach, write_results};
use gpu_align::Error;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    genotypes: GenotypeArgs,
    /// Trials: keys (seed, first-trial + k).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..))]
    trials: u32,
    #[arg(long, default_value_t = 0)]
    first_trial: u32,
    /// Width of a distance bin, metres.
    #[arg(long, default_value_t = 0.1)]
    bin_m: f64,
    /// Pairs this far apart or farther are left out [default: the group's diameter].
    #[arg(long)]
    max_m: Option<f64>,
    /// Seconds between two samples (a multiple of SAMPLE_STEPS · dt, 1 s by default).
    #[arg(long, default_value_t = 10.0)]
    every_s: f64,
    #[command(flatten)]
    run: ExperimentArgs,
    #[command(flatten)]
    model: ModelArgs,
}

fn bad(key: &str, message: String) -> anyhow::Error {
    Error::Config {
        key: key.into(),
        message,
    }
    .into()
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let out = args.run.out("correlation");
    let genotype = args.genotypes.load_one()?;
    let model = args.model.model()?;
    let dt = model.config.arena.dt_s;
    let sample_s = SAMPLE_STEPS as f64 * dt;
    let every = (args.every_s / sample_s).round();
    if !(every >= 1.0 && (every * sample_s - args.every_s).abs() < 1e-9) {
        return Err(bad(
            "every-s",
            format!(
                "must be a positive multiple of {sample_s} s, got {}",
                args.every_s
            ),
        ));
    }
    if !(args.bin_m.is_finite() && args.bin_m > 0.0) {
        return Err(bad(
            "bin-m",
            format!("must be a positive distance, got {}", args.bin_m),
        ));
    }
    let diameter = model.geometry.diameter_m() * (1.0 + 1e-9) + 1e-9;
    let max_m = args.max_m.unwrap_or(diameter);
    if !(max_m.is_finite() && max_m > 0.0) {
        return Err(bad(
            "max-m",
            format!("must be a positive distance, got {max_m}"),
        ));
    }
    refuse_existing(&output_paths(&out), args.run.force)?;
    let mut evaluator = args.run.backend.evaluator(model.clone())?;
    let rows = correlation(
        &model,
        evaluator.as_mut(),
        &genotype,
        args.genotypes.seed,
        args.first_trial,
        args.trials,
        args.bin_m,
        max_m,
        every as u32 * SAMPLE_STEPS,
    )?;
    let title = format!(
        "N = {} on {:?}, {} trials",
        model.params.robots, model.config.arena.layout, args.trials
    )
    .to_lowercase();
    write_results(&out, &rows, &title)?;
    println!("time (s)  order  reach (m)");
    let mut order: Vec<(f64, f64)> = rows.iter().map(|r| (r.time_s, r.order)).collect();
    order.dedup();
    for ((t, reach), (_, order)) in reach(&rows).into_iter().zip(order) {
        println!("{t:>8.0}  {order:.3}  {reach:>9.2}");
    }
    eprintln!("results in {}", out.display());
    Ok(())
}
