//! `gpu-align export`: a genotype's network as a C99 controller for the
//! e-puck (src/export/).

use std::path::PathBuf;

use super::args::{load_one, refuse_existing};
use gpu_align::export::{flops_per_step, HEADER, README, SOURCE};
use gpu_align::Config;

#[derive(clap::Args)]
pub struct Args {
    /// The genotype file (one genotype: a best.json, best-evolved.json, …).
    #[arg(long, value_name = "FILE")]
    genotype: PathBuf,
    /// The config the genotype was evolved with [default: the config.toml
    /// beside the genotype file, or in the folder above it (a run of
    /// `--runs R`), where there is one; else the defaults].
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
    let genotype = load_one(&args.genotype)?;
    let folder = args.genotype.parent().unwrap_or(std::path::Path::new("."));
    let beside = [folder.join("config.toml"), folder.join("../config.toml")]
        .into_iter()
        .find(|p| p.is_file());
    let (config, from) = match (&args.config, beside) {
        (Some(path), _) => (Config::load(path)?, path.display().to_string()),
        (None, Some(path)) => (Config::load(&path)?, path.display().to_string()),
        (None, None) => (Config::default(), "the defaults".to_owned()),
    };
    let files: Vec<PathBuf> = [HEADER, SOURCE, README]
        .iter()
        .map(|f| args.out.join(f))
        .collect();
    refuse_existing(&files, args.force)?;
    let origin = format!("{} (config: {from})", args.genotype.display());
    gpu_align::export::write(&args.out, &genotype, &config, &origin)?;
    let (flops, divisions) = flops_per_step(&config);
    eprintln!(
        "wrote {} and {} into {} (config: {from}; {flops} float operations a step, {divisions} divisions)",
        HEADER,
        SOURCE,
        args.out.display()
    );
    Ok(())
}
