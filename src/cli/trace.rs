use super::args::{BackendArgs, GenotypeArgs, ModelArgs, OutputArgs};
use gpu_align::experiments::trace::{check_rows, most_csv_bytes, trace_chart, trace_each, Trace};
use gpu_align::{Error, TrialKey};

#[derive(clap::Args)]
pub struct Args {
    // The file must hold exactly one genotype.
    #[command(flatten)]
    genotypes: GenotypeArgs,
    #[arg(long, default_value_t = 0)]
    trial: u32,
    /// Also draw the trial like the paper's Fig. 8 (sensors, emission, H_t/π per robot) as SVG.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<std::path::PathBuf>,
    #[command(flatten)]
    backend: BackendArgs,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let genotype = &args.genotypes.load_one()?;
    let key = TrialKey {
        seed: args.genotypes.seed,
        trial: args.trial,
    };
    if let Some(plot) = &args.plot {
        super::args::refuse_existing(std::slice::from_ref(plot), args.output.force)?;
    }
    if args.plot.is_some() {
        // Before any file is made.
        check_rows(&model)?;
    }
    // Refused before anything runs where the disk cannot hold it.
    let output = args
        .output
        .open(Some(most_csv_bytes(&model)), "the trace")?;
    let mut evaluator = args.backend.evaluator(model.clone())?;
    let mut csv = csv::Writer::from_writer(output);
    // Each row goes to the CSV as it is made; only the plot keeps them.
    let mut kept = vec![];
    let summary = trace_each(&model, evaluator.as_mut(), genotype, key, &mut |row| {
        csv.serialize(&row).map_err(|e| Error::Io {
            path: args.output.name(),
            error: std::io::Error::other(e),
        })?;
        if args.plot.is_some() {
            kept.push(row);
        }
        Ok(())
    })?;
    if let Some(plot) = &args.plot {
        let trace = Trace {
            rows: kept,
            fitness: summary.fitness,
        };
        trace_chart(&model, &trace, plot)?;
    }
    csv.into_inner()
        .map_err(|e| Error::io(&args.output.name())(e.into_error()))?
        .finish()?;
    eprintln!(
        "F_e = {:.6} over {} steps, {} robots ({})",
        summary.fitness,
        model.steps(),
        model.params.robots,
        evaluator.describe()
    );
    eprintln!("messages: {}", summary.messages.line());
    Ok(())
}
