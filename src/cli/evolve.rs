//! `gpu-align evolve`: R evolutionary runs in one batch per generation,
//! with progress, a checkpoint after every generation and `--resume`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use super::args::{BackendArgs, ModelArgs};
use gpu_align::config::Setting;
use gpu_align::evolution::{Evaluators, Evolution, Report};
use gpu_align::{Config, Error};

/// Flags that would change a run, which `--resume` takes from the run
/// directory instead: the GA's, N, --config and every model flag of
/// `config::FLAGS` (by clap id, so that clap's refusal names it; a test
/// walks `ModelArgs` and fails on a model flag missing here).
/// `--generations` may come with `--resume`: it extends the run.
fn run_flags() -> Vec<&'static str> {
    let run = [
        "groups",
        "start",
        "population",
        "trials",
        "seed",
        "runs",
        "out",
        "robots",
        "config",
    ];
    run.into_iter()
        .chain(gpu_align::config::FLAGS.iter().map(|f| f.flag))
        .collect()
}

#[derive(clap::Args)]
pub struct Args {
    /// Groups per generation and run, G = population × trials; sets the population to G / trials.
    #[arg(long, conflicts_with = "population", value_parser = clap::value_parser!(u32).range(1..))]
    groups: Option<u32>,
    /// Genotypes per generation [default: the config's ga.population, 80].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    population: Option<u32>,
    /// Generations to evolve [default: the config's ga.generations, 1000]; with
    /// --resume, the run's new total (at least the generations done).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    generations: Option<u32>,
    /// Trials per genotype E [default: the config's fitness.trials, 8].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    trials: Option<u32>,
    /// Generation 0 from the genotypes of this JSON file and mutated copies
    /// of them instead of random genes (config `ga.start`).
    #[arg(long, value_name = "FILE")]
    start: Option<PathBuf>,
    /// Seed of the first run; run r has seed S + r.
    #[arg(long, default_value_t = 1)]
    seed: u32,
    /// Independent runs, evaluated together in one batch per generation.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    runs: u32,
    /// The run directory [default: runs/DATE-seedS]; it must not exist or be empty.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue the run in DIR from its last checkpoint, with its own config.
    #[arg(long, value_name = "DIR", conflicts_with_all = run_flags())]
    resume: Option<PathBuf>,
    /// No progress bar or log lines.
    #[arg(long, short)]
    quiet: bool,
    /// When the output is not a terminal: one log line every K generations
    /// [default: 1 up to 100 generations, else generations / 100].
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..))]
    log_every: Option<u32>,
    /// Rewrite DIR/report.html (`gpu-align report DIR`) every K generations
    /// and at the end, atomically: keep it open and reload it.
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..))]
    report: Option<u32>,
    #[command(flatten)]
    backend: BackendArgs,
    #[command(flatten)]
    model: ModelArgs,
}

impl Args {
    fn config(&self) -> gpu_align::Result<Config> {
        // The file (or the defaults) read once: N and --groups look at it.
        let file = self.model.arena.base_over(Config::default(), None)?;
        if self.model.robots.is_some()
            && (file.ga.curriculum.is_some() || !file.fitness.robots.is_empty())
        {
            return Err(gpu_align::Error::Config {
                key: "robots".into(),
                message: "the config evolves at several sizes (ga.curriculum or fitness.robots); set arena.robots there instead".into(),
            });
        }
        let mut settings = vec![];
        if let Some(trials) = self.trials {
            settings.push(Setting::flag("trials", "fitness.trials", i64::from(trials)));
        }
        if let Some(generations) = self.generations {
            settings.push(Setting::flag(
                "generations",
                "ga.generations",
                i64::from(generations),
            ));
        }
        if let Some(start) = &self.start {
            settings.push(Setting::flag(
                "start",
                "ga.start",
                start.display().to_string(),
            ));
        }
        if let Some(population) = self.population {
            settings.push(Setting::flag(
                "population",
                "ga.population",
                i64::from(population),
            ));
        }
        if let Some(groups) = self.groups {
            // G = population × trials, with the trials of the flag or the file.
            let trials = self.trials.unwrap_or(file.fitness.trials);
            if trials == 0 || groups % trials != 0 {
                return Err(gpu_align::Error::Config {
                    key: "groups".into(),
                    message: format!(
                        "must be a multiple of the trials per genotype ({trials}), got {groups}"
                    ),
                });
            }
            settings.push(Setting::flag(
                "groups",
                "ga.population",
                i64::from(groups / trials),
            ));
        }
        let base = match self.model.robots {
            Some(n) => file.with_robots(n),
            None => file,
        };
        let mut all = self.model.arena.settings();
        all.extend(settings);
        base.resolve(&all)
    }

    fn seeds(&self) -> gpu_align::Result<Vec<u32>> {
        (0..self.runs)
            .map(|r| {
                self.seed
                    .checked_add(r)
                    .ok_or_else(|| gpu_align::Error::Config {
                        key: "seed".into(),
                        message: format!("{} + {} runs passes u32::MAX", self.seed, self.runs),
                    })
            })
            .collect()
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let interrupted = super::signals::catch("the generation in flight");
    let command = gpu_align::escape::command_line(std::env::args());
    let backend = args.backend.choice()?;
    let evolution = match &args.resume {
        Some(dir) => {
            let mut evolution = Evolution::resume(dir)?;
            let total = args
                .generations
                .unwrap_or(evolution.config().ga.generations);
            if total > evolution.generations_done() {
                // The evaluator first: a backend the run cannot continue on
                // is refused before anything (an extension) is written.
                let mut evaluators = Evaluators::new(evolution.config(), &backend)?;
                evolution.check_backend(evaluators.target().backend())?;
                if let Some(generations) = args.generations {
                    evolution.extend(generations, &command)?;
                }
                return evolve(&mut evolution, &mut evaluators, &args, &interrupted);
            }
            if let Some(generations) = args.generations {
                evolution.extend(generations, &command)?;
            }
            evolution
        }
        None => {
            let config = args.config()?;
            let seeds = args.seeds()?;
            let dir = args.out.clone().unwrap_or_else(|| default_dir(args.seed));
            gpu_align::evolution::run_dir::check_new_dir(&dir)?;
            // The models and the evaluator first: a size the layout or the
            // memory refuses, or a GPU that cannot take the model, fails
            // before any file is made.
            let mut evaluators = Evaluators::new(&config, &backend)?;
            let kind = evaluators.target().backend();
            let mut evolution = Evolution::create(&dir, config, &seeds, kind, &command)?;
            return evolve(&mut evolution, &mut evaluators, &args, &interrupted);
        }
    };
    // A run with all its generations done: its plots (and page) redrawn.
    evolution.plot()?;
    if args.report.is_some() {
        let mut evaluator = args
            .backend
            .evaluator(gpu_align::Model::new(evolution.config().clone())?)?;
        super::report::write_for_run(evolution.dir(), evaluator.as_mut())?;
    }
    if !args.quiet {
        eprintln!(
            "{}: all {} generations are done; plots (and --report's page) redrawn",
            evolution.dir().display(),
            evolution.config().ga.generations
        );
    }
    Ok(())
}

fn evolve(
    evolution: &mut Evolution,
    evaluators: &mut Evaluators,
    args: &Args,
    interrupted: &AtomicBool,
) -> anyhow::Result<()> {
    let generations = evolution.config().ga.generations;
    let describe = evaluators.target().describe();
    let mut progress = Progress::new(args, evolution, describe.clone());
    let start = Instant::now();
    let (mut eval_seconds, mut host_seconds) = (0.0, 0.0);
    while !evolution.is_finished() {
        if interrupted.load(Ordering::SeqCst) {
            progress.finish();
            return Err(Error::Interrupted(format!(
                "interrupted: stopped after generation {} of {generations}, saved; resume with `gpu-align evolve --resume {}`",
                evolution.generations_done(),
                evolution.dir().display()
            ))
            .into());
        }
        let report = evolution.step(evaluators)?;
        eval_seconds += report.eval_seconds;
        host_seconds += report.host_seconds;
        progress.update(&report);
        if let Some(every) = args.report {
            if evolution.generations_done().is_multiple_of(every) && !evolution.is_finished() {
                super::report::write_for_run(evolution.dir(), evaluators.target())?;
            }
        }
    }
    evolution.plot()?;
    if args.report.is_some() {
        super::report::write_for_run(evolution.dir(), evaluators.target())?;
    }
    progress.finish();
    if !args.quiet {
        let best = evolution
            .bests()
            .map(|(seed, f)| match f {
                Some(f) => format!("{f:.4} (seed {seed})"),
                None => format!("- (seed {seed})"),
            })
            .collect::<Vec<_>>()
            .join(", ");
        eprintln!(
            "evolved {} run(s) × {generations} generations in {:.1} s: evaluation {eval_seconds:.1} s ({}), host (GA, files, checkpoints) {host_seconds:.2} s = {:.1}% of evaluation; best FF {}; results in {}",
            evolution.seeds().len(),
            start.elapsed().as_secs_f64(),
            describe,
            100.0 * host_seconds / eval_seconds.max(1e-9),
            best,
            evolution.dir().display()
        );
    }
    Ok(())
}

fn default_dir(seed: u32) -> PathBuf {
    let now = humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string();
    // 2026-12-13T19:40:36Z → 20261213-194036
    let stamp: String = now
        .chars()
        .filter(|c| c.is_ascii_digit() || *c == 'T')
        .map(|c| if c == 'T' { '-' } else { c })
        .collect();
    Path::new("runs").join(format!("{stamp}-seed{seed}"))
}

/// A progress bar on a terminal, a plain line every K generations otherwise.
enum Progress {
    Quiet,
    Bar(ProgressBar),
    Lines { every: u32 },
}

impl Progress {
    fn new(args: &Args, evolution: &Evolution, backend: String) -> Progress {
        let generations = evolution.config().ga.generations;
        if args.quiet {
            return Progress::Quiet;
        }
        eprintln!(
            "evolving {} run(s) (seeds {:?}) × {} generations of {} groups each, on {backend}, into {}",
            evolution.seeds().len(),
            evolution.seeds(),
            generations,
            evolution.groups_per_generation() / evolution.seeds().len() as u64,
            evolution.dir().display()
        );
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(generations as u64).with_style(
                ProgressStyle::with_template(
                    "{prefix} [{bar:30}] {pos}/{len} generations  {msg}  ETA {eta}",
                )
                .expect("a valid template")
                .progress_chars("=> "),
            );
            bar.set_position(evolution.generations_done() as u64);
            Progress::Bar(bar)
        } else {
            let every = args.log_every.unwrap_or(if generations <= 100 {
                1
            } else {
                generations / 100
            });
            Progress::Lines { every }
        }
    }

    fn update(&mut self, report: &Report) {
        let best = report
            .runs
            .iter()
            .map(|r| r.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let this = report
            .runs
            .iter()
            .map(|r| r.0.best)
            .fold(f64::NEG_INFINITY, f64::max);
        let mean = report.runs.iter().map(|r| r.0.mean).sum::<f64>() / report.runs.len() as f64;
        let share = 100.0 * report.host_seconds / report.eval_seconds.max(1e-9);
        for &(seed, robots) in &report.moved {
            let line = format!(
                "generation {}: seed {seed} met the curriculum's threshold; N = {robots} from the next generation",
                report.generation + 1
            );
            match self {
                Progress::Quiet => {}
                Progress::Bar(bar) => bar.println(line),
                Progress::Lines { .. } => eprintln!("{line}"),
            }
        }
        match self {
            Progress::Quiet => {}
            Progress::Bar(bar) => {
                bar.set_position(report.generation as u64 + 1);
                bar.set_message(format!(
                    "best FF {best:.4}  {:.1} M robot-steps/s  host {share:.1}%",
                    report.robot_steps_per_s / 1e6
                ));
            }
            Progress::Lines { every } => {
                let done = report.generation + 1;
                if done.is_multiple_of(*every) || done == report.generations {
                    eprintln!(
                        "generation {done}/{}  best {this:.4}  mean {mean:.4}  best so far {best:.4}  |  eval {:.3} s, {:.1} M robot-steps/s, host {:.4} s ({share:.1}%)",
                        report.generations,
                        report.eval_seconds,
                        report.robot_steps_per_s / 1e6,
                        report.host_seconds
                    );
                }
            }
        }
    }

    fn finish(&self) {
        if let Progress::Bar(bar) = self {
            bar.finish();
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::{Args as _, CommandFactory};

    /// Every flag of the model is refused beside `--resume`, which takes
    /// the model from the run directory: walked from the model's own
    /// argument structs, so the next flag added is covered too.
    #[test]
    fn resume_refuses_every_model_flag() {
        let model = super::ModelArgs::augment_args(clap::Command::new("model"));
        let flags: Vec<&clap::Arg> = model.get_arguments().collect();
        assert!(flags.len() >= 7, "{} model flags", flags.len());
        let cli = super::super::Cli::command();
        for flag in flags {
            let long = flag.get_long().expect("model flags are long");
            let value = flag
                .get_possible_values()
                .first()
                .map_or("1".to_owned(), |v| v.get_name().to_owned());
            let argv = [
                "gpu-align",
                "evolve",
                "--resume",
                "runs/x",
                &format!("--{long}"),
                &value,
            ];
            let err = cli
                .clone()
                .try_get_matches_from(argv)
                .expect_err(&format!("--resume with --{long} is refused"));
            assert_eq!(
                err.kind(),
                clap::error::ErrorKind::ArgumentConflict,
                "--{long}: {err}"
            );
            let first = err
                .to_string()
                .lines()
                .next()
                .unwrap_or_default()
                .to_owned();
            assert!(
                first.contains(&format!("--{long}")),
                "one line naming --{long}: {err}"
            );
        }
    }
}
