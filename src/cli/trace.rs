use super::args::{BackendArgs, GenotypeArgs, ModelArgs, OutputArgs};
use gpu_align::experiments::trace::{trace, trace_chart, MessageSummary};
use gpu_align::TrialKey;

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
    let mut evaluator = args.backend.evaluator(model.clone())?;
    let trace = trace(&model, evaluator.as_mut(), genotype, key)?;
    let mut csv = csv::Writer::from_writer(args.output.open()?);
    for row in &trace.rows {
        csv.serialize(row)?;
    }
    csv.flush()?;
    if let Some(plot) = &args.plot {
        trace_chart(&model, &trace, plot)?;
    }
    eprintln!(
        "F_e = {:.6} over {} steps, {} robots ({})",
        trace.fitness,
        model.steps(),
        model.params.robots,
        evaluator.describe()
    );
    eprintln!("messages: {}", MessageSummary::of(&trace).line());
    Ok(())
}
