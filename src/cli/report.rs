//! `gpu-align report`: one self-contained HTML page for a run directory, a
//! study or a scaling sweep, with a trial player (src/report).

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::args::BackendArgs;
use gpu_align::config::Layout;
use gpu_align::report::{self, PlayerChoice};
use gpu_align::{Config, Evaluator, Model};

#[derive(clap::Args)]
pub struct Args {
    /// A run directory (one run or --runs R), a study directory or a scaling output.
    dir: PathBuf,
    /// The page to write [default: DIR/report.html]. An existing file is
    /// replaced only if it is a gpu-align report.
    #[arg(long, short, value_name = "FILE.html")]
    output: Option<PathBuf>,
    /// Replace the output even if it is not a gpu-align report.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    player: PlayerArgs,
    #[command(flatten)]
    backend: BackendArgs,
}

/// The player's trial, as `report` and `evolve --report` take it.
#[derive(clap::Args, Debug)]
pub struct PlayerArgs {
    /// The player's genotype [default: the directory's best: post-evaluated
    /// best-evolved.json, else the best best.json].
    #[arg(long, value_name = "FILE")]
    genotype: Option<PathBuf>,
    /// A config for the player's trial [default: the run's config.toml].
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Robots in the player's trial [default: the config's].
    #[arg(long)]
    robots: Option<u32>,
    /// The player's layout [default: the config's].
    #[arg(long, value_enum)]
    layout: Option<Layout>,
    /// Seed and trial index of the player's trial.
    #[arg(long, default_value_t = 1)]
    seed: u32,
    #[arg(long, default_value_t = 0)]
    trial: u32,
    /// No trial player.
    #[arg(long)]
    no_player: bool,
}

impl PlayerArgs {
    fn choice(&self) -> gpu_align::Result<PlayerChoice> {
        Ok(PlayerChoice {
            genotype: self.genotype.clone(),
            config: self.config.as_deref().map(Config::load).transpose()?,
            robots: self.robots,
            layout: self.layout,
            seed: self.seed,
            trial: self.trial,
            none: self.no_player,
        })
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| args.dir.join("report.html"));
    let start = Instant::now();
    let choice = args.player.choice()?;
    let bytes = write(&args.dir, &out, args.force, &choice, &mut |model| {
        args.backend.evaluator(model)
    })?;
    eprintln!(
        "wrote {} ({:.1} MB in {:.1} s); open it in a browser",
        out.display(),
        bytes as f64 / 1e6,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Reads `dir`, simulates the player's trial on an evaluator from
/// `evaluator`, and writes the page; its size in bytes.
pub fn write(
    dir: &Path,
    out: &Path,
    force: bool,
    choice: &PlayerChoice,
    evaluator: &mut dyn FnMut(Model) -> gpu_align::Result<Box<dyn Evaluator>>,
) -> gpu_align::Result<usize> {
    let (mut page, trial) = report::read(dir, choice)?;
    if let Some(trial) = trial {
        let mut e = evaluator(Model::new(trial.config.clone())?)?;
        report::with_player(&mut page, &trial, e.as_mut(), choice.seed, choice.trial)?;
    }
    report::write(&page, out, force)
}

/// `evolve --report K`'s page, DIR/report.html: the run's best on trial
/// (1, 0), played by the run's own evaluator.
pub fn write_for_run(dir: &Path, run_evaluator: &mut dyn Evaluator) -> gpu_align::Result<usize> {
    let choice = PlayerChoice {
        seed: 1,
        ..Default::default()
    };
    let (mut page, trial) = report::read(dir, &choice)?;
    if let Some(trial) = trial {
        report::with_player(&mut page, &trial, run_evaluator, choice.seed, choice.trial)?;
    }
    report::write(&page, &dir.join("report.html"), false)
}
