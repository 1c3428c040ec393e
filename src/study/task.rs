//! One task of a study, from wherever it stopped: evolve the chunk of
//! seeds, post-evaluate it, analyse each run's best evolved genotype.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use super::{Study, Task};
use crate::backend::BackendChoice;
use crate::error::{Error, Result};
use crate::evolution::run_dir::{run_dir, CHECKPOINT};
use crate::evolution::{Evaluators, Evolution};
use crate::experiments::compare::BestEvolved;
use crate::experiments::polarisation::{polarisation_of, write_results};
use crate::experiments::post_evaluation::{
    post_evaluated_generations, PostEvaluation, BEST_EVOLVED,
};
use crate::experiments::trace::trace_each;
use crate::files::write_atomic;
use crate::model::{Model, TrialKey};

pub const DONE: &str = "task-done.json";
pub const MESSAGES: &str = "messages.json";
pub const POLARISATION_DIR: &str = "polarisation";

/// messages.json of a run: what its best evolved genotype's robots said.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Messages {
    pub robots: u32,
    pub emissions: u64,
    pub robot_steps: u64,
    pub distinct: usize,
    pub entropy_bits: f64,
}

/// Where the task is, for progress lines and `study collect`.
#[derive(Clone, Debug, PartialEq)]
pub enum Stage {
    NotStarted,
    Evolving { done: u32, of: u32 },
    PostEvaluating,
    Analysing,
    Done,
}

pub fn stage(study: &Study, dir: &Path, task: &Task) -> Stage {
    let run = study.task_dir(dir, task);
    // The study's generations may have been raised since the task ran.
    let generations = study.conditions[task.condition].config.ga.generations;
    match crate::evolution::run_dir::Saved::read(&run) {
        Err(_) => Stage::NotStarted,
        Ok(saved) if saved.header.next_generation < generations => Stage::Evolving {
            done: saved.header.next_generation,
            of: generations,
        },
        Ok(_) if run.join(DONE).exists() => Stage::Done,
        Ok(_)
            if run_dirs(&run, task)
                .iter()
                .all(|d| d.join(BEST_EVOLVED).exists()) =>
        {
            Stage::Analysing
        }
        Ok(_) => Stage::PostEvaluating,
    }
}

fn run_dirs(run: &Path, task: &Task) -> Vec<PathBuf> {
    task.seeds
        .iter()
        .map(|&s| run_dir(run, s, task.seeds.len()))
        .collect()
}

/// What the stages of one task share.
struct TaskRun<'a> {
    study: &'a Study,
    task: &'a Task,
    condition: &'a super::Condition,
    /// The task's run directory.
    run: PathBuf,
    backend: &'a BackendChoice,
    interrupted: &'a AtomicBool,
    log: &'a dyn Fn(&str),
}

/// Runs (or finishes) one task. `interrupted` is checked between
/// generations and batches; `log` gets one line per step of the task.
pub fn run_task(
    study: &Study,
    dir: &Path,
    task: &Task,
    backend: &BackendChoice,
    interrupted: &AtomicBool,
    log: &dyn Fn(&str),
) -> Result<()> {
    if matches!(stage(study, dir, task), Stage::Done) {
        return Ok(());
    }
    let t = TaskRun {
        study,
        task,
        condition: &study.conditions[task.condition],
        run: study.task_dir(dir, task),
        backend,
        interrupted,
        log,
    };
    t.evolve()?;
    t.post_evaluate()?;
    t.analyse()?;
    write_atomic(&t.run.join(DONE), b"{}\n")
}

impl TaskRun<'_> {
    fn stop(&self) -> Result<()> {
        if self.interrupted.load(Ordering::SeqCst) {
            Err(Error::Interrupted(format!(
                "interrupted in {}, saved; run the same command again to go on",
                self.run.display()
            )))
        } else {
            Ok(())
        }
    }

    /// Stage 1, evolution. A folder without a checkpoint holds nothing a
    /// run needs (the checkpoint is the last thing a new run writes): start over.
    fn evolve(&self) -> Result<()> {
        let (run, condition, task) = (&self.run, self.condition, self.task);
        let generations = condition.config.ga.generations;
        if run.exists() && !run.join(CHECKPOINT).exists() {
            std::fs::remove_dir_all(run).map_err(Error::io(run))?;
        }
        let mut evaluators = None;
        let mut evolution = if run.join(CHECKPOINT).exists() {
            let mut evolution = Evolution::resume(run)?;
            // A study whose generations were raised: the run goes on.
            if evolution.config().ga.generations < generations {
                std::fs::remove_file(run.join(DONE)).or_else(|e| match e.kind() {
                    std::io::ErrorKind::NotFound => Ok(()),
                    _ => Err(Error::io(&run.join(DONE))(e)),
                })?;
                evolution.extend(
                    generations,
                    &format!(
                        "gpu-align study task ({}, seeds {:?}), extended",
                        condition.label, task.seeds
                    ),
                )?;
            }
            evolution
        } else {
            let command = format!(
                "gpu-align study task ({}, seeds {:?})",
                condition.label, task.seeds
            );
            let mut e = Evaluators::new(&condition.config, self.backend)?;
            let created = Evolution::create(
                run,
                condition.config.clone(),
                &task.seeds,
                e.target().backend(),
                &command,
            )?;
            evaluators = Some(e);
            created
        };
        if !evolution.is_finished() {
            (self.log)(&format!(
                "{}: evolving seeds {:?} from generation {} of {}",
                condition.label,
                task.seeds,
                evolution.generations_done(),
                generations
            ));
            let mut evaluators = match evaluators.take() {
                Some(e) => e,
                None => Evaluators::new(&condition.config, self.backend)?,
            };
            while !evolution.is_finished() {
                self.stop()?;
                evolution.step(&mut evaluators)?;
            }
        }
        evolution.plot()
    }

    /// Stage 2, post-evaluation, again from the start for a run extended since.
    fn post_evaluate(&self) -> Result<()> {
        let (study, condition) = (self.study, self.condition);
        let generations = condition.config.ga.generations;
        let stale = post_evaluated_generations(&self.run).is_some_and(|g| g != generations);
        let mut post = PostEvaluation::open(&self.run, study.post_trials, study.post_every, stale)?;
        if !post.is_finished() {
            (self.log)(&format!(
                "{}: post-evaluating seeds {:?}",
                condition.label, self.task.seeds
            ));
            let model = Model::new(condition.config.with_robots(condition.config.arena.robots))?;
            let mut evaluator = self.backend.evaluator(model)?;
            let per_batch = (65536 / study.post_trials).max(1) as usize;
            while !post.is_finished() {
                self.stop()?;
                post.step(evaluator.as_mut(), per_batch)?;
            }
        }
        post.finish().map(drop)
    }

    /// Stage 3, the analyses of each run's best evolved genotype.
    fn analyse(&self) -> Result<()> {
        let (study, condition) = (self.study, self.condition);
        (self.log)(&format!(
            "{}: analysing seeds {:?}",
            condition.label, self.task.seeds
        ));
        for run_dir in run_dirs(&self.run, self.task) {
            self.stop()?;
            let best_path = run_dir.join(BEST_EVOLVED);
            let best: BestEvolved =
                serde_json::from_slice(&std::fs::read(&best_path).map_err(Error::io(&best_path))?)
                    .map_err(|e| Error::RunDir {
                        path: best_path.clone(),
                        message: e.to_string(),
                    })?;
            let genotype = best.genotype()?;
            if let Some(p) = &study.analyses.polarisation {
                let threshold = p.threshold.unwrap_or(std::f64::consts::FRAC_PI_4);
                let mut results = vec![];
                for &n in &p.robots {
                    let model = Model::new(condition.config.with_robots(n))?;
                    let mut evaluator = self.backend.evaluator(model.clone())?;
                    results.push(polarisation_of(
                        &model,
                        evaluator.as_mut(),
                        &genotype,
                        p.seed,
                        0,
                        p.trials,
                        threshold,
                        0.0,
                    )?);
                }
                write_results(&run_dir.join(POLARISATION_DIR), &results, threshold)?;
            }
            if let Some(c) = &study.analyses.communication {
                let model = Model::new(condition.config.with_robots(c.robots))?;
                let mut evaluator = self.backend.evaluator(model.clone())?;
                let key = TrialKey {
                    seed: c.seed,
                    trial: c.trial,
                };
                let summary =
                    trace_each(&model, evaluator.as_mut(), &genotype, key, &mut |_| Ok(()))?;
                let m = summary.messages;
                let messages = Messages {
                    robots: c.robots,
                    emissions: m.emissions,
                    robot_steps: m.robot_steps,
                    distinct: m.distinct(),
                    entropy_bits: m.entropy_bits(),
                };
                write_atomic(
                    &run_dir.join(MESSAGES),
                    &serde_json::to_vec_pretty(&messages).expect("serialises"),
                )?;
            }
        }
        Ok(())
    }
}
