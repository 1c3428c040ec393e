//! `gpu-align lift`: genotypes of a smaller network as networks of the
//! config's shape that behave as they did (SPEC §11;
//! `Genotype::lifted`), to seed a run with `ga.start`. Not under the
//! speed output: its new neuron, with no weights, fires at σ(b) of the
//! network's one output bias, so the lifted robot drives at that share
//! of the speed (docs/FLOCKING.md, the N = 64 stage).

use std::path::PathBuf;

use super::args::refuse_existing;
use gpu_align::files::write_atomic;
use gpu_align::model::genotype::Shape;
use gpu_align::{Config, Genotype};

#[derive(clap::Args)]
pub struct Args {
    /// The genotype file: one genotype or a JSON list (a best.json, a
    /// ga.start file, …), of the paper's shape where it records none.
    #[arg(long, value_name = "FILE")]
    genotype: PathBuf,
    /// The config whose network the genotypes become (its shape: inputs
    /// with proximity, outputs with the speed output).
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    /// The genotype file to write (a JSON list where FILE held several).
    #[arg(long, short, value_name = "FILE")]
    out: PathBuf,
    /// Replace OUT if it exists.
    #[arg(long)]
    force: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let genotypes = Genotype::load_all(&args.genotype)?;
    let config = Config::load(&args.config)?;
    let to = Shape::of(&config);
    // The gene whose weight is 0: the weight is lo + (hi − lo)·x.
    let [lo, hi] = config.controller.weight_range;
    let zero = (-lo / (hi - lo)) as f32;
    if !(0.0..=1.0).contains(&zero) {
        anyhow::bail!(
            "controller.weight_range = [{lo}, {hi}] holds no weight 0, which a lifted network's new connections need"
        );
    }
    let lifted = genotypes
        .iter()
        .map(|g| g.lifted(to, zero))
        .collect::<gpu_align::Result<Vec<Genotype>>>()?;
    refuse_existing(std::slice::from_ref(&args.out), args.force)?;
    let text = match lifted.as_slice() {
        [one] => one.to_json(),
        many => serde_json::to_string(many)?,
    };
    write_atomic(&args.out, text.as_bytes())?;
    eprintln!(
        "wrote {} genotype(s) of {} to {}",
        lifted.len(),
        to.describe(),
        args.out.display()
    );
    Ok(())
}
