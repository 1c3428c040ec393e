//! `gpu-align post-evaluate RUN_DIR`: SPEC §8's post-evaluation of a finished
//! run directory, in batches, resumable.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use super::args::BackendArgs;
use gpu_align::experiments::post_evaluation::PostEvaluation;
use gpu_align::{Error, Model};

#[derive(clap::Args)]
pub struct Args {
    /// A run directory of `gpu-align evolve` whose generations are all done.
    run_dir: PathBuf,
    /// Fresh trials per genotype, with the post-evaluation key (seed ^ 0x9E3779B9, k).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    trials: u32,
    /// Post-evaluate every K-th generation (and the last) [default: every one, as in the paper].
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    every: u32,
    /// Groups per batch (rounded to whole genotypes).
    #[arg(long, default_value_t = 65536, value_parser = clap::value_parser!(u32).range(1..))]
    batch_groups: u32,
    /// Start over, replacing an earlier post-evaluation's files.
    #[arg(long)]
    force: bool,
    #[arg(long, short)]
    quiet: bool,
    #[command(flatten)]
    backend: BackendArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let interrupted = super::signals::catch("the batch of genotypes in flight");
    let mut post = PostEvaluation::open(&args.run_dir, args.trials, args.every, args.force)?;
    let config = post.config().clone();
    let per_batch = (args.batch_groups / args.trials).max(1) as usize;
    let start = Instant::now();
    if !post.is_finished() {
        let mut evaluator = args.backend.evaluator(Model::new(config.clone())?)?;
        let (done, total) = post.size();
        let bar = (!args.quiet).then(|| {
            eprintln!(
                "post-evaluating {} genotypes ({} distinct within their run, each simulated once; {done} done) × {} trials on {}",
                total,
                post.distinct(),
                args.trials,
                evaluator.describe()
            );
            if std::io::stderr().is_terminal() {
                ProgressBar::new(total as u64).with_style(
                    ProgressStyle::with_template("[{bar:30}] {pos}/{len} genotypes  ETA {eta}")
                        .expect("a valid template")
                        .progress_chars("=> "),
                )
            } else {
                ProgressBar::hidden()
            }
        });
        let robot_steps = args.trials as f64 * (config.arena.robots * config.arena.steps) as f64;
        while !post.is_finished() {
            if interrupted.load(Ordering::SeqCst) {
                return Err(Error::Interrupted(format!(
                    "interrupted after {} of {total} genotypes, saved; run the same command again to go on",
                    post.size().0
                ))
                .into());
            }
            let before = post.size().0;
            let batch_start = Instant::now();
            post.step(evaluator.as_mut(), per_batch)?;
            let (done, _) = post.size();
            if let Some(bar) = &bar {
                bar.set_position(done as u64);
                if bar.is_hidden() {
                    let seconds = batch_start.elapsed().as_secs_f64();
                    eprintln!(
                        "{done}/{total} genotypes  {:.1} M robot-steps/s",
                        (done - before) as f64 * robot_steps / seconds / 1e6
                    );
                }
            }
        }
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
    }
    let (seed, best) = post.finish()?;
    if !args.quiet {
        eprintln!(
            "post-evaluated in {:.1} s; best evolved: seed {seed}, generation {}, mean F {:.4} ± {:.4} over {} trials; see {}",
            start.elapsed().as_secs_f64(),
            best.generation,
            best.mean,
            best.sem,
            best.trials,
            args.run_dir.join("best-evolved.json").display()
        );
    }
    Ok(())
}
