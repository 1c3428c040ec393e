//! `gpu-align study plan|run|slurm|task|collect`: a study file's
//! conditions × seeds, locally or as a Slurm job array.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::args::{BackendArgs, Switch};
use gpu_align::experiments::bench::measure;
use gpu_align::study::collect::{collect, RESULTS_MD};
use gpu_align::study::slurm::{Job, Resources};
use gpu_align::study::task::run_task;
use gpu_align::study::{open_existing, Study, Task};
use gpu_align::{Error, Model};

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: StudyCommand,
}

#[derive(clap::Subcommand)]
enum StudyCommand {
    /// The tasks a study file expands to, their cost in robot-steps and an estimated wall time.
    Plan {
        file: PathBuf,
        #[command(flatten)]
        tasks: TaskArgs,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// Every task here, in turn; run it again to resume.
    Run {
        file: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        tasks: TaskArgs,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// Write (and, unless --dry-run, submit) a Slurm job array and its collection job.
    Slurm {
        file: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        tasks: TaskArgs,
        /// CPUs per array task.
        #[arg(long, default_value_t = 2)]
        cpus: u32,
        /// GPUs per array task (0: none; the tasks then run on the CPU path).
        #[arg(long, default_value_t = 0)]
        gpus: u32,
        /// The GPU tasks' shaders (`gpu-align evolve --help`).
        #[arg(long, value_enum, default_value_t = Switch::On)]
        gpu_exact: Switch,
        /// Time limit per array task, in Slurm's format.
        #[arg(long, default_value = "04:00:00")]
        time: String,
        #[arg(long)]
        partition: Option<String>,
        /// Write the scripts, submit nothing.
        #[arg(long)]
        dry_run: bool,
    },
    /// One task of a study (what each array task of `study slurm` runs).
    Task {
        file: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// The task's index, 0-based, in the order `study plan` lists them.
        #[arg(long)]
        index: usize,
        #[command(flatten)]
        tasks: TaskArgs,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// The results of the finished tasks of a study directory: CSV, Markdown, plot.
    Collect {
        dir: PathBuf,
        /// A run succeeds when its post-evaluated best reaches this.
        #[arg(long, default_value_t = 0.5)]
        success: f64,
    },
}

#[derive(clap::Args)]
struct TaskArgs {
    /// Seeds per task [default: all of a condition's seeds in one task].
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    seeds_per_task: Option<u64>,
}

impl TaskArgs {
    fn get(&self) -> Option<usize> {
        self.seeds_per_task.map(|k| k as usize)
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        StudyCommand::Plan {
            file,
            tasks,
            backend,
        } => plan(&Study::load(&file)?, tasks.get(), &backend),
        StudyCommand::Run {
            file,
            out,
            tasks,
            backend,
        } => run_all(&file, &out, tasks.get(), &backend),
        StudyCommand::Task {
            file,
            out,
            index,
            tasks,
            backend,
        } => {
            let study = Study::load(&file)?;
            study.open_dir(&out, tasks.get())?;
            let all = study.tasks(tasks.get());
            let task = all.get(index).ok_or_else(|| Error::Config {
                key: "index".into(),
                message: format!("the study has tasks 0..{}, got {index}", all.len()),
            })?;
            run_one(
                &study,
                &out,
                task,
                &backend,
                &super::signals::catch("the generation or batch of genotypes in flight"),
            )
        }
        StudyCommand::Slurm {
            file,
            out,
            tasks,
            cpus,
            gpus,
            gpu_exact,
            time,
            partition,
            dry_run,
        } => {
            let resources = Resources {
                cpus,
                gpus,
                time,
                partition,
            };
            submit(&file, &out, tasks.get(), &resources, gpu_exact, dry_run)
        }
        StudyCommand::Collect { dir, success } => {
            let (study, per) = open_existing(&dir)?;
            let collected = collect(&study, &dir, per, success)?;
            print!("{}", collected.markdown);
            eprintln!("wrote {}", dir.join(RESULTS_MD).display());
            Ok(())
        }
    }
}

/// `study run`: every task in turn, then the collection.
fn run_all(
    file: &Path,
    out: &Path,
    per_task: Option<usize>,
    backend: &BackendArgs,
) -> anyhow::Result<()> {
    let study = Study::load(file)?;
    study.open_dir(out, per_task)?;
    let interrupted = super::signals::catch("the generation or batch of genotypes in flight");
    let all = study.tasks(per_task);
    for (i, task) in all.iter().enumerate() {
        eprintln!(
            "task {}/{}: {} seeds {:?}",
            i + 1,
            all.len(),
            study.conditions[task.condition].label,
            task.seeds
        );
        run_one(&study, out, task, backend, &interrupted)?;
    }
    let collected = collect(&study, out, per_task, 0.5)?;
    print!("{}", collected.markdown);
    Ok(())
}

/// `study slurm`: the array and collection scripts, written (checked
/// before the study directory is made: a value that cannot be written
/// safely leaves nothing behind), then submitted unless `dry_run`.
fn submit(
    file: &Path,
    out: &Path,
    per_task: Option<usize>,
    resources: &Resources,
    gpu_exact: Switch,
    dry_run: bool,
) -> anyhow::Result<()> {
    let study = Study::load(file)?;
    let absolute = |p: &Path| std::path::absolute(p).map_err(Error::io(p));
    let (binary, dir) = (
        std::env::current_exe().map_err(Error::io(Path::new("gpu-align")))?,
        absolute(out)?,
    );
    let study_file = dir.join(gpu_align::study::STUDY_FILE);
    let n = study.tasks(per_task).len();
    let job = Job {
        name: &study.name,
        binary: &binary,
        study_file: &study_file,
        dir: &dir,
        tasks: n,
        seeds_per_task: per_task,
        backend: if resources.gpus > 0 { "gpu" } else { "cpu" },
        gpu_exact: gpu_exact == Switch::On,
        resources,
    };
    let scripts = job.scripts()?;
    study.open_dir(out, per_task)?;
    let slurm = dir.join("slurm");
    std::fs::create_dir_all(&slurm).map_err(Error::io(&slurm))?;
    let array = slurm.join("array.sbatch");
    let collector = slurm.join("collect.sbatch");
    gpu_align::files::write_atomic(&array, scripts.array.as_bytes())?;
    gpu_align::files::write_atomic(&collector, scripts.collect.as_bytes())?;
    eprintln!(
        "wrote {} ({n} array tasks) and {}",
        array.display(),
        collector.display()
    );
    if dry_run {
        return Ok(());
    }
    let id = sbatch(&[array.as_os_str()])?;
    let dependency = format!("--dependency=afterok:{id}");
    let collect_id = sbatch(&[std::ffi::OsStr::new(&dependency), collector.as_os_str()])?;
    println!("{id} {collect_id}");
    eprintln!(
        "submitted job array {id} and collection job {collect_id} (after the array succeeds)"
    );
    Ok(())
}

fn run_one(
    study: &Study,
    out: &Path,
    task: &Task,
    backend: &BackendArgs,
    interrupted: &std::sync::atomic::AtomicBool,
) -> anyhow::Result<()> {
    let verbose = std::io::stderr().is_terminal() || std::env::var_os("SLURM_JOB_ID").is_some();
    let log = |line: &str| {
        if verbose {
            eprintln!("{line}");
        }
    };
    Ok(run_task(
        study,
        out,
        task,
        &backend.choice()?,
        interrupted,
        &log,
    )?)
}

/// Submits with `sbatch --parsable`; the job id.
fn sbatch(args: &[&std::ffi::OsStr]) -> anyhow::Result<String> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| Error::Config {
            key: "sbatch".into(),
            message: format!("could not run sbatch ({e}); is Slurm installed here?"),
        })?;
    if !out.status.success() {
        return Err(Error::Config {
            key: "sbatch".into(),
            message: String::from_utf8_lossy(&out.stderr).trim().to_owned(),
        }
        .into());
    }
    let text = String::from_utf8_lossy(&out.stdout);
    Ok(text.trim().split(';').next().unwrap_or_default().to_owned())
}

/// Each task's cost, and a wall-time estimate from a short measurement.
fn plan(study: &Study, seeds_per_task: Option<usize>, backend: &BackendArgs) -> anyhow::Result<()> {
    let mut total = 0.0;
    let mut rows = vec![];
    for (i, task) in study.tasks(seeds_per_task).iter().enumerate() {
        let c = &study.conditions[task.condition].config;
        let per_group = (c.arena.robots * c.arena.steps) as f64;
        let runs = task.seeds.len() as f64;
        let g = c.ga.generations as f64;
        // Every size of `fitness.robots` each generation; a curriculum's
        // last size throughout, an upper bound.
        let robots: u32 = match &c.ga.curriculum {
            Some(_) => c.arena.robots,
            None => c.sizes().iter().sum(),
        };
        let evolve = g
            * (c.ga.population * c.fitness.trials) as f64
            * (robots * c.arena.steps) as f64
            * runs;
        let post_generations = (0..c.ga.generations)
            .filter(|x| x % study.post_every == 0 || x + 1 == c.ga.generations)
            .count() as f64;
        let post = post_generations * study.post_trials as f64 * per_group * runs;
        let analyses = runs
            * (study.analyses.polarisation.as_ref().map_or(0.0, |p| {
                p.robots
                    .iter()
                    .map(|&n| 2.0 * (n * c.arena.steps * p.trials) as f64)
                    .sum()
            }) + study
                .analyses
                .communication
                .as_ref()
                .map_or(0.0, |m| (m.robots * c.arena.steps) as f64));
        let cost = evolve + post + analyses;
        total += cost;
        rows.push((
            i,
            study.conditions[task.condition].label.clone(),
            task.seeds.clone(),
            evolve,
            post,
            analyses,
            cost,
        ));
    }
    // One short measurement of the base condition on the backend at hand.
    let mut config = study.conditions[0].config.clone();
    config.arena.steps = config.arena.steps.min(300);
    let model = Model::new(config)?;
    let mut evaluator = backend.evaluator(model.clone())?;
    let m = measure(&model, evaluator.as_mut(), 640, 1, None)?;
    let rate = m.robot_steps_per_second;
    println!(
        "study {}: {} tasks; {:.1} M robot-steps/s measured on {}",
        study.name,
        rows.len(),
        rate / 1e6,
        m.backend
    );
    let width = rows.iter().map(|r| r.1.len()).max().unwrap_or(0).max(16);
    println!(
        "{:>5}  {:<width$} {:<16} {:>12} {:>12} {:>10} {:>10}",
        "task", "condition", "seeds", "evolve", "post-eval", "analyses", "est. time"
    );
    for (i, label, seeds, evolve, post, analyses, cost) in rows {
        println!(
            "{i:>5}  {label:<width$} {:<16} {:>12.3e} {:>12.3e} {:>10.2e} {:>9.1}s",
            format!("{seeds:?}"),
            evolve,
            post,
            analyses,
            cost / rate
        );
    }
    println!(
        "total {:.3e} robot-steps, about {:.0} s here on one task at a time",
        total,
        total / rate
    );
    if study
        .conditions
        .iter()
        .any(|c| c.config.ga.curriculum.is_some())
    {
        println!("(a curriculum is costed at its last size throughout: an upper bound)");
    }
    Ok(())
}
