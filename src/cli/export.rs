//! `gpu-align export`: a genotype's network as a C99 controller for the
//! e-puck (src/export.rs).

use std::path::PathBuf;

use super::args::refuse_existing;
use gpu_align::export::{flops_per_step, HEADER, README, SOURCE};
use gpu_align::{Config, Genotype};

#[derive(clap::Args)]
pub struct Args {
    /// The genotype file (one genotype: a best.json, best-evolved.json, …).
    #[arg(long, value_name = "FILE")]
    genotype: PathBuf,
    /// The config the genotype was evolved with [default: config.toml beside
    /// the genotype file where there is one, else the defaults].
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// The directory to write the controller into (made if missing).
    #[arg(long, short, value_name = "DIR")]
    out: PathBuf,
    /// Replace the controller's files if DIR already has them.
    #[arg(long)]
    force: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let genotypes = Genotype::load_all(&args.genotype)?;
    let [genotype] = genotypes.as_slice() else {
        return Err(gpu_align::Error::GenotypeFile {
            path: args.genotype.clone(),
            message: format!("holds {} genotypes; export takes one", genotypes.len()),
        }
        .into());
    };
    let beside = args.genotype.with_file_name("config.toml");
    let (config, from) = match &args.config {
        Some(path) => (Config::load(path)?, path.display().to_string()),
        None if beside.is_file() => (Config::load(&beside)?, beside.display().to_string()),
        None => (Config::default(), "the defaults".to_owned()),
    };
    let files: Vec<PathBuf> = [HEADER, SOURCE, README]
        .iter()
        .map(|f| args.out.join(f))
        .collect();
    refuse_existing(&files, args.force)?;
    let origin = format!("{} (config: {from})", args.genotype.display());
    gpu_align::export::write(&args.out, genotype, &config, &origin)?;
    let (flops, divisions) = flops_per_step(&config);
    eprintln!(
        "wrote {} and {} into {} (config: {from}; {flops} float operations a step, {divisions} divisions)",
        HEADER,
        SOURCE,
        args.out.display()
    );
    Ok(())
}
