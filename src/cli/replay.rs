//! `gpu-align replay`: one trial of a genotype as an animated SVG, or as
//! the report's trial player (an `.html` output).

use std::path::PathBuf;

use super::args::{BackendArgs, GenotypeArgs, ModelArgs};
use gpu_align::experiments::replay::{replay_svg, Replay};
use gpu_align::experiments::trace::trace;
use gpu_align::files::write_atomic;
use gpu_align::report::{self, player::player};
use gpu_align::{Error, TrialKey};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    genotypes: GenotypeArgs,
    #[arg(long, default_value_t = 0)]
    trial: u32,
    /// Steps per frame (1: every control step).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    every: u32,
    /// Simulated seconds per second of playback.
    #[arg(long, default_value_t = 10.0)]
    speed: f64,
    /// The file to write: an animated SVG, or with `.html` the trial player
    /// of `gpu-align report` (play, pause, scrub, pick a robot).
    #[arg(long, short, value_name = "FILE.svg|FILE.html")]
    output: PathBuf,
    /// Replace the file if it exists.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    backend: BackendArgs,
    #[command(flatten)]
    model: ModelArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.speed.is_finite() && args.speed > 0.0) {
        return Err(Error::Config {
            key: "speed".into(),
            message: format!("must be positive, got {}", args.speed),
        }
        .into());
    }
    let model = args.model.model()?;
    let genotype = args.genotypes.load_one()?;
    super::args::refuse_existing(std::slice::from_ref(&args.output), args.force)?;
    let key = TrialKey {
        seed: args.genotypes.seed,
        trial: args.trial,
    };
    let mut evaluator = args.backend.evaluator(model.clone())?;
    if args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("html"))
    {
        let title = args.genotypes.genotype.display().to_string();
        let page = report::Report {
            title: format!("{title}, trial {}", args.trial),
            kind: "trial".into(),
            sections: vec![report::Section::Player(Box::new(player(
                &title,
                &model,
                evaluator.as_mut(),
                &genotype,
                key,
            )?))],
            player_at: 1,
        };
        let bytes = report::write(&page, &args.output, true)?;
        eprintln!(
            "wrote {} ({:.1} MB); open it in a browser",
            args.output.display(),
            bytes as f64 / 1e6
        );
        return Ok(());
    }
    let trace = trace(&model, evaluator.as_mut(), &genotype, key)?;
    let svg = replay_svg(
        &model,
        key,
        &trace,
        &Replay {
            every: args.every,
            speed: args.speed,
        },
    );
    write_atomic(&args.output, svg.as_bytes())?;
    eprintln!(
        "wrote {} ({} frames, F_e = {:.4}); open it in a browser",
        args.output.display(),
        model.steps() / args.every + 1,
        trace.fitness
    );
    Ok(())
}
