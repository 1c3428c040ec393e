//! `gpu-align polarisation`: the paper's Figs. 5–7 for a genotype, per
//! group size; or for headings tracked on physical robots, beside the
//! simulated ones.

use std::path::PathBuf;

use super::args::{load_one, refuse_existing, ArenaArgs, CurveArgs, ExperimentArgs};
use gpu_align::experiments::polarisation::{
    output_paths, polarisation_of, write_comparison, write_results, SizeResult, SummaryRow,
};
use gpu_align::{Error, Genotype, Model};

#[derive(clap::Args)]
pub struct Args {
    /// JSON genotype file (one genotype) to simulate; with --tracking, the
    /// simulated curve beside the robots'.
    #[arg(long, value_name = "FILE", required_unless_present = "tracking")]
    genotype: Option<PathBuf>,
    /// The seed of the trial keys (seed, trial).
    #[arg(long, default_value_t = 1)]
    seed: u32,
    /// Group sizes N (`3,4,6` or `3 4 6`); with --tracking, the file's.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = [3, 4, 6], conflicts_with = "tracking")]
    robots: Vec<u32>,
    /// Headings tracked on physical robots, a CSV file with the columns
    /// trial, second, robot and heading_deg (README: "Real robots"): their
    /// polarisation, written as for simulated robots. With --genotype the
    /// same sizes are simulated too (DIR/simulated/) and both drawn in
    /// DIR/tracked-vs-simulated.svg.
    #[arg(long, value_name = "FILE.csv")]
    tracking: Option<PathBuf>,
    /// Read every heading as a tracker of this accuracy in degrees would
    /// before computing P (SPEC §7; the paper's tracker read to 10°): the
    /// simulated headings, and the tracked ones too. 0: exactly.
    #[arg(long, value_name = "DEGREES", default_value_t = 0.0)]
    tracking_deg: f64,
    #[command(flatten)]
    curve: CurveArgs,
    #[command(flatten)]
    run: ExperimentArgs,
    #[command(flatten)]
    arena: ArenaArgs,
}

/// The trials of a genotype at sizes `robots`.
fn simulate(
    args: &Args,
    genotype: &Genotype,
    robots: &[u32],
    threshold: f64,
) -> gpu_align::Result<Vec<SizeResult>> {
    // Every size's config first: a bad N fails before anything runs.
    let configs = robots
        .iter()
        .map(|&n| args.arena.config_with(Some(n)))
        .collect::<gpu_align::Result<Vec<_>>>()?;
    let mut results = vec![];
    for config in configs {
        let model = Model::new(config)?;
        let mut evaluator = args.run.backend.evaluator(model.clone())?;
        results.push(polarisation_of(
            &model,
            evaluator.as_mut(),
            genotype,
            args.seed,
            args.curve.first_trial,
            args.curve.trials,
            threshold,
            args.tracking_deg,
        )?);
    }
    Ok(results)
}

/// Whether the simulated robots drive (SPEC §10).
fn drives(args: &Args) -> gpu_align::Result<bool> {
    let config = args.arena.config_with(args.robots.first().copied())?;
    Ok(config.arena.motion == gpu_align::config::Motion::Drive)
}

fn print(what: &str, summary: &[SummaryRow], threshold: f64) {
    println!(
        "{what}\nrobots  trials  mean F ± s.e.      negotiation (P < {threshold:.3})  final P"
    );
    for r in summary {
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
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let out = args.run.out("polarisation");
    let threshold = args.curve.threshold()?;
    if !(args.tracking_deg.is_finite() && (0.0..=180.0).contains(&args.tracking_deg)) {
        return Err(Error::Config {
            key: "tracking-deg".into(),
            message: format!(
                "must be a number of degrees in [0, 180], got {}",
                args.tracking_deg
            ),
        }
        .into());
    }
    let genotype = args.genotype.as_deref().map(load_one).transpose()?;
    let Some(tracking) = &args.tracking else {
        let genotype = genotype.expect("clap requires --genotype without --tracking");
        refuse_existing(
            &output_paths(&out, &args.robots, drives(&args)?),
            args.run.force,
        )?;
        let results = simulate(&args, &genotype, &args.robots, threshold)?;
        print(
            "simulated",
            &write_results(&out, &results, threshold)?,
            threshold,
        );
        eprintln!("wrote {}", out.display());
        return Ok(());
    };
    // Robots' headings: the file is read whole (and refused with its line
    // and column) before anything is written.
    let tracked = gpu_align::experiments::tracking::read(tracking, args.tracking_deg, threshold)?;
    let robots: Vec<u32> = tracked.iter().map(|r| r.robots).collect();
    let simulated_dir = out.join("simulated");
    let comparison = out.join("tracked-vs-simulated.svg");
    let mut paths = output_paths(&out, &robots, false);
    if genotype.is_some() {
        paths.extend(output_paths(&simulated_dir, &robots, drives(&args)?));
        paths.push(comparison.clone());
    }
    refuse_existing(&paths, args.run.force)?;
    print(
        &format!("tracked ({})", tracking.display()),
        &write_results(&out, &tracked, threshold)?,
        threshold,
    );
    if let Some(genotype) = &genotype {
        let simulated = simulate(&args, genotype, &robots, threshold)?;
        print(
            "simulated",
            &write_results(&simulated_dir, &simulated, threshold)?,
            threshold,
        );
        write_comparison(&comparison, &tracked, &simulated)?;
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}
