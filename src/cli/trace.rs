use super::args::{BackendArgs, GenotypeArgs, ModelArgs, OutputArgs};
use gpu_align::experiments::trace::trace;
use gpu_align::{Error, TrialKey};

#[derive(clap::Args)]
pub struct Args {
    // The file must hold exactly one genotype.
    #[command(flatten)]
    genotypes: GenotypeArgs,
    #[arg(long, default_value_t = 0)]
    trial: u32,
    #[command(flatten)]
    backend: BackendArgs,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let genotypes = args.genotypes.load()?;
    let [genotype] = genotypes.as_slice() else {
        return Err(Error::GenotypeFile {
            path: args.genotypes.genotype.clone(),
            message: format!("holds {} genotypes; trace takes one", genotypes.len()),
        }
        .into());
    };
    let key = TrialKey {
        seed: args.genotypes.seed,
        trial: args.trial,
    };
    let mut evaluator = args.backend.evaluator(model.clone())?;
    let trace = trace(&model, evaluator.as_mut(), genotype, key)?;
    let mut csv = csv::Writer::from_writer(args.output.open()?);
    for row in &trace.rows {
        csv.serialize(row)?;
    }
    csv.flush()?;
    eprintln!(
        "F_e = {:.6} over {} steps, {} robots ({})",
        trace.fitness,
        model.params.steps,
        model.params.robots,
        evaluator.describe()
    );
    Ok(())
}
