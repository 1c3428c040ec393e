//! `gpu-align polarisation`: the paper's Figs. 5–7 for a genotype, per group size.

use std::path::PathBuf;

use super::args::{ArenaArgs, BackendArgs, GenotypeArgs};
use gpu_align::experiments::polarisation::{polarisation_of, SeriesRow, SummaryRow};
use gpu_align::files::write_atomic;
use gpu_align::plots::{Chart, Series};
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
    let genotype = super::trace::one_genotype(&args.genotypes)?;
    let threshold = args.threshold.unwrap_or(std::f64::consts::FRAC_PI_4);
    if !(threshold.is_finite() && threshold > 0.0) {
        return Err(Error::Config {
            key: "threshold".into(),
            message: format!("must be a positive number of radians, got {threshold}"),
        }
        .into());
    }
    let mut paths: Vec<PathBuf> = ["polarisation.csv", "summary.csv", "polarisation.svg"]
        .iter()
        .map(|f| args.out.join(f))
        .collect();
    paths.extend(
        args.robots
            .iter()
            .map(|n| args.out.join(format!("polarisation-n{n}.svg"))),
    );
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

    std::fs::create_dir_all(&args.out).map_err(Error::io(&args.out))?;
    let mut series_csv = csv::Writer::from_writer(vec![]);
    let mut summary_csv = csv::Writer::from_writer(vec![]);
    println!("robots  trials  mean F ± s.e.      negotiation (P < {threshold:.3})  final P");
    for r in &results {
        for &(second, mean, sem) in &r.series {
            series_csv.serialize(SeriesRow {
                robots: r.robots,
                second,
                mean,
                sem,
                trials: r.trials,
            })?;
        }
        let final_polarisation = r.series.last().map_or(f64::NAN, |p| p.1);
        summary_csv.serialize(SummaryRow {
            robots: r.robots,
            trials: r.trials,
            mean_f: r.fitness.0,
            sem_f: r.fitness.1,
            threshold,
            negotiation_s: r.negotiation_s,
            final_polarisation,
        })?;
        println!(
            "{:>6}  {:>6}  {:.4} ± {:.4}    {:>24}  {:.3}",
            r.robots,
            r.trials,
            r.fitness.0,
            r.fitness.1,
            r.negotiation_s
                .map_or("never".to_owned(), |s| format!("{s:.0} s")),
            final_polarisation
        );
    }
    write_atomic(&paths[0], &series_csv.into_inner()?)?;
    write_atomic(&paths[1], &summary_csv.into_inner()?)?;
    let line = |r: &gpu_align::experiments::polarisation::SizeResult| Series {
        label: format!("N = {}", r.robots),
        points: r.series.iter().map(|&(t, m, _)| (t, m)).collect(),
        band: r
            .series
            .iter()
            .map(|&(t, m, s)| (t, m - s, m + s))
            .collect(),
    };
    let y_max = results
        .iter()
        .flat_map(|r| r.series.iter().map(|p| p.1 + p.2))
        .fold(std::f64::consts::PI, f64::max);
    for (r, path) in results.iter().zip(&paths[3..]) {
        Chart {
            title: &format!(
                "Polarisation, {} robots, mean ± s.e. over {} trials",
                r.robots, r.trials
            ),
            x_label: "time (s)",
            y_label: "polarisation (rad)",
            y_range: Some((0.0, y_max)),
            series: vec![line(r)],
        }
        .write_svg(path)?;
    }
    Chart {
        title: &format!("Polarisation, mean ± s.e. over {} trials", args.trials),
        x_label: "time (s)",
        y_label: "polarisation (rad)",
        y_range: Some((0.0, y_max)),
        series: results.iter().map(line).collect(),
    }
    .write_svg(&paths[2])?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

/// An error naming the first of `paths` that exists, unless `force`.
pub fn refuse_existing(paths: &[PathBuf], force: bool) -> gpu_align::Result<()> {
    match paths.iter().find(|p| p.exists()) {
        Some(p) if !force => Err(Error::Io {
            path: p.clone(),
            error: std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "already exists (pass --force to replace it)",
            ),
        }),
        _ => Ok(()),
    }
}
