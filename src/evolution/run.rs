//! A batch of evolutionary runs in a run directory (`run_dir`): every
//! generation of every run evaluated in one batch, its results appended
//! to the runs' files, the whole state checkpointed, and an exact resume
//! from there.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::checkpoint::{self, Header, RngState, RunState};
use super::curriculum::Position;
use super::evaluators::Evaluators;
use super::ga::{Population, Summary};
use super::run_dir::{
    check_new_dir, plot_fitness, remove_partial_files, unstarted_files, FitnessRow, RunFiles,
    Saved, CHECKPOINT, COMMAND, CONFIG, START,
};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::files::{write_atomic, DirLock};
use crate::model::{Genotype, Group, TrialKey};

/// What one generation did, for progress lines.
#[derive(Clone, Debug)]
pub struct Report {
    pub generation: u32,
    pub generations: u32,
    /// Per run: this generation's summary, and the best FF of any generation so far.
    pub runs: Vec<(Summary, f64)>,
    /// The runs a curriculum moved on after this generation: seed and new size.
    pub moved: Vec<(u32, u32)>,
    pub eval_seconds: f64,
    /// Selection, crossover, mutation, files and checkpoint.
    pub host_seconds: f64,
    pub robot_steps_per_s: f64,
}

pub struct Evolution {
    dir: PathBuf,
    config: Config,
    config_toml: String,
    backend: String,
    next_generation: u32,
    populations: Vec<Population>,
    runs: Vec<Run>,
    _lock: DirLock,
}

/// One run of the batch: its files, and where it stands in a curriculum.
struct Run {
    files: RunFiles,
    position: Position,
}

/// One generation's evaluation: `fitness[r][j]`, run r's F_e at its size
/// j, genotype-major; and what it cost.
struct Evaluated {
    fitness: Vec<Vec<Vec<f32>>>,
    seconds: f64,
    robot_steps: f64,
}

impl Evolution {
    /// Starts runs of `seeds` in `dir`, which must not exist or be empty.
    /// `backend` is the kind (`Evaluator::backend`) that will evaluate them.
    pub fn create(
        dir: &Path,
        config: Config,
        seeds: &[u32],
        backend: &str,
        command: &str,
    ) -> Result<Evolution> {
        config.validate()?;
        if seeds.is_empty() {
            return Err(Error::config("runs", "must be at least 1"));
        }
        // Two generations of genes per run, and each generation's groups.
        let genotypes = seeds.len() as u64 * config.ga.population as u64;
        let shape = crate::model::Shape::of(&config);
        let per_genotype = 2 * shape.genes() as u64 * 4
            + config.fitness.trials as u64 * crate::evaluator::BYTES_PER_GROUP;
        crate::memory::check(
            genotypes.saturating_mul(per_genotype),
            &format!("{} runs of {} genotypes", seeds.len(), config.ga.population),
            |limit| format!("at most {} genotypes in all fit", limit / per_genotype),
        )?;
        // ga.start's genotypes are read before anything is written.
        let start = match &config.ga.start {
            Some(path) => {
                let start = Genotype::load_all(path)?;
                for g in &start {
                    g.check(shape).map_err(|e| Error::GenotypeFile {
                        path: path.clone(),
                        message: format!(
                            "ga.start: {}",
                            e.to_string().trim_start_matches("genotype: ")
                        ),
                    })?;
                }
                start
            }
            None => vec![],
        };
        check_new_dir(dir)?;
        std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
        let lock = DirLock::acquire(dir)?;
        // A run stopped while starting: its files go, and it starts again.
        if let Some(files) = unstarted_files(dir)? {
            for path in files {
                if path.is_dir() {
                    std::fs::remove_dir(&path).map_err(Error::io(&path))?;
                } else {
                    std::fs::remove_file(&path).map_err(Error::io(&path))?;
                }
            }
        }
        // config.toml first: a folder with it and no checkpoint is a run
        // stopped while starting (`run_dir::unstarted_files`).
        let config_toml = config.to_toml();
        write_atomic(&dir.join(CONFIG), config_toml.as_bytes())?;
        write_atomic(&dir.join(COMMAND), format!("{command}\n").as_bytes())?;
        if !start.is_empty() {
            let list = serde_json::to_string(&start).expect("genotypes always serialise");
            write_atomic(&dir.join(START), format!("{list}\n").as_bytes())?;
        }
        let population = config.ga.population as usize;
        let runs = seeds
            .iter()
            .map(|&seed| {
                Ok(Run {
                    files: RunFiles::create(dir, seed, seeds.len(), &config)?,
                    position: Position::default(),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let evolution = Evolution {
            dir: dir.to_owned(),
            populations: seeds
                .iter()
                .map(|&s| {
                    if start.is_empty() {
                        Population::random(s, population, shape)
                    } else {
                        Population::started(s, population, &start, &config.ga)
                    }
                })
                .collect(),
            config,
            config_toml,
            backend: backend.to_owned(),
            next_generation: 0,
            runs,
            _lock: lock,
        };
        evolution.checkpoint()?;
        Ok(evolution)
    }

    /// Opens `dir` at its last checkpoint and cuts its files back to it.
    pub fn resume(dir: &Path) -> Result<Evolution> {
        // Only a run directory gets a lock file; read it again under the lock.
        Saved::read(dir)?;
        let lock = DirLock::acquire(dir)?;
        let Saved {
            config,
            config_toml,
            stale_config_toml,
            header,
            populations,
        } = Saved::read(dir)?;
        if stale_config_toml {
            write_atomic(&dir.join(CONFIG), config_toml.as_bytes())?;
        }
        let count = header.runs.len();
        remove_partial_files(dir)?;
        let runs = header
            .runs
            .iter()
            .map(|state| {
                Ok(Run {
                    files: RunFiles::resume(dir, state, count)?,
                    position: Position {
                        stage: state.stage,
                        streak: state.streak,
                    },
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Evolution {
            dir: dir.to_owned(),
            config,
            config_toml,
            backend: header.backend,
            next_generation: header.next_generation,
            populations,
            runs,
            _lock: lock,
        })
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn seeds(&self) -> Vec<u32> {
        self.runs.iter().map(|r| r.files.seed).collect()
    }

    /// Each run's seed and the FF of its best genotype so far.
    pub fn bests(&self) -> impl Iterator<Item = (u32, Option<f64>)> + '_ {
        self.runs
            .iter()
            .map(|r| (r.files.seed, r.files.best.as_ref().map(|b| b.fitness)))
    }

    /// The backend kind that evaluated the generations so far.
    pub fn backend(&self) -> &str {
        &self.backend
    }

    /// An error where `backend` would mix exact arithmetic (the CPU path,
    /// or the GPU's exact shaders) with the driver's own (`gpu-fused`) in
    /// one run: its files would then be reproducible by no single backend.
    /// Moving between exact backends is fine: they give the same bits.
    pub fn check_backend(&self, backend: &str) -> Result<()> {
        let last = self.backend.rsplit(" then ").next().unwrap_or_default();
        let fused = |kind: &str| kind == "gpu-fused";
        if self.generations_done() == 0 || fused(last) == fused(backend) {
            return Ok(());
        }
        let (ran, how) = if fused(last) {
            (
                "with fused multiply-adds (gpu-fused)",
                "--backend gpu --gpu-exact off",
            )
        } else {
            ("with exact arithmetic", "--gpu-exact on (or --backend cpu)")
        };
        Err(Error::RunDir {
            path: self.dir.clone(),
            message: format!(
                "its generations so far ran {ran} on {}, and this evaluator is {backend}: a run does not mix the two; resume it with {how}",
                self.backend
            ),
        })
    }

    /// Generations done so far.
    /// Sets the generations to evolve to `generations` (more, for a run
    /// whose curve still rises): the run then goes on exactly as a run
    /// started with that many. Fewer than are done is an error. The
    /// checkpoint is written first, then config.toml, and command.txt
    /// gains `command`.
    pub fn extend(&mut self, generations: u32, command: &str) -> Result<()> {
        let done = self.next_generation;
        if generations < done {
            return Err(Error::RunDir {
                path: self.dir.clone(),
                message: format!(
                    "has {done} generations done: --generations {generations} cannot undo them (give at least {done})"
                ),
            });
        }
        if generations == self.config.ga.generations {
            return Ok(());
        }
        let mut config = self.config.clone();
        config.ga.generations = generations;
        config.validate()?;
        self.config_toml = config.to_toml();
        self.config = config;
        self.checkpoint()?;
        write_atomic(&self.dir.join(CONFIG), self.config_toml.as_bytes())?;
        let path = self.dir.join(COMMAND);
        let mut commands = std::fs::read_to_string(&path).unwrap_or_default();
        commands += &format!("{command}\n");
        write_atomic(&path, commands.as_bytes())
    }

    pub fn generations_done(&self) -> u32 {
        self.next_generation
    }

    pub fn is_finished(&self) -> bool {
        self.next_generation >= self.config.ga.generations
    }

    /// Groups the next generation simulates, over all runs.
    pub fn groups_per_generation(&self) -> u64 {
        let per_size = self.config.ga.population as u64 * self.config.fitness.trials as u64;
        self.runs
            .iter()
            .map(|run| run.position.sizes(&self.config).len() as u64 * per_size)
            .sum()
    }

    /// Evaluates the next generation of every run in batches (one per group
    /// size), records it, breeds the following one and checkpoints.
    pub fn step(&mut self, evaluators: &mut Evaluators) -> Result<Report> {
        let generation = self.next_generation;
        let sizes: Vec<Vec<u32>> = self
            .runs
            .iter()
            .map(|run| run.position.sizes(&self.config))
            .collect();
        let evaluated = self.evaluate(evaluators, &sizes)?;
        let host_start = Instant::now();
        let robot_steps_per_s = evaluated.robot_steps / evaluated.seconds;
        let (trials, population) = (self.config.fitness.trials, self.config.ga.population);
        let mut reports = Vec::with_capacity(self.runs.len());
        let mut moved = vec![];
        for (r, (run, pop)) in self.runs.iter_mut().zip(&mut self.populations).enumerate() {
            let ff = fitness_of_genotypes(&evaluated.fitness[r], trials, population);
            let summary = Summary::of(&ff);
            let best_genotype = pop.genotypes[summary.best_index].clone();
            let ga_start = Instant::now();
            pop.genotypes = pop.breed(&ff, &self.config.ga);
            let curriculum = self.config.ga.curriculum.as_ref();
            let row = FitnessRow {
                generation,
                best: summary.best,
                mean: summary.mean,
                worst: summary.worst,
                sd: summary.sd,
                seconds: evaluated.seconds,
                ga_seconds: ga_start.elapsed().as_secs_f64(),
                robot_steps_per_s,
                stage: curriculum.map(|_| run.position.stage),
                robots: curriculum.map(|_| sizes[r][0]),
            };
            run.files.record(&row, &summary, &best_genotype)?;
            reports.push((
                summary,
                run.files.best.as_ref().map_or(summary.best, |b| b.fitness),
            ));
            if let Some(c) = curriculum {
                if let Some(robots) =
                    run.position
                        .after_generation(c, self.config.ga.elite, &summary, &ff)
                {
                    run.files.best = None;
                    moved.push((run.files.seed, robots));
                }
            }
        }
        self.next_generation += 1;
        self.checkpoint()?;
        Ok(Report {
            generation,
            generations: self.config.ga.generations,
            runs: reports,
            moved,
            eval_seconds: evaluated.seconds,
            host_seconds: host_start.elapsed().as_secs_f64(),
            robot_steps_per_s,
        })
    }

    /// F_e of every run's genotypes at each of its `sizes`, one batch per
    /// group size. The trials of size j are j·E + e of E·S per generation
    /// (S sizes), so one size gives the keys of the paper's GA.
    fn evaluate(&mut self, evaluators: &mut Evaluators, sizes: &[Vec<u32>]) -> Result<Evaluated> {
        let generation = self.next_generation;
        let trials = self.config.fitness.trials;
        let population = self.config.ga.population;
        let genotypes: Vec<Genotype> = self
            .populations
            .iter()
            .flat_map(|p| p.genotypes.iter().cloned())
            .collect();
        let mut batches: BTreeMap<u32, Vec<(usize, usize)>> = BTreeMap::new();
        for (r, run_sizes) in sizes.iter().enumerate() {
            for (j, &n) in run_sizes.iter().enumerate() {
                batches.entry(n).or_default().push((r, j));
            }
        }
        let mut evaluated = Evaluated {
            fitness: sizes.iter().map(|s| vec![vec![]; s.len()]).collect(),
            seconds: 0.0,
            robot_steps: 0.0,
        };
        for (&robots, segments) in &batches {
            // Run-major, then genotype-major: genotype i of run r on its trials.
            let groups: Vec<Group> = segments
                .iter()
                .flat_map(|&(r, j)| {
                    let seed = self.runs[r].files.seed;
                    let per_generation = trials * sizes[r].len() as u32;
                    (0..population).flat_map(move |i| {
                        (0..trials).map(move |e| Group {
                            genotype: r as u32 * population + i,
                            key: TrialKey::evolution(
                                seed,
                                generation,
                                per_generation,
                                j as u32 * trials + e,
                            ),
                        })
                    })
                })
                .collect();
            let evaluator = evaluators.get(robots)?;
            self.check_backend(evaluator.backend())?;
            let start = Instant::now();
            let result = evaluator.evaluate(&genotypes, &groups)?;
            evaluated.seconds += start.elapsed().as_secs_f64();
            evaluated.robot_steps +=
                groups.len() as f64 * robots as f64 * self.config.arena.steps as f64;
            for (&(r, j), f) in segments
                .iter()
                .zip(result.chunks((population * trials) as usize))
            {
                evaluated.fitness[r][j] = f.to_vec();
            }
            let backend = evaluator.backend();
            if !self.backend.ends_with(backend) {
                self.backend = format!("{} then {backend}", self.backend);
            }
        }
        Ok(evaluated)
    }

    fn checkpoint(&self) -> Result<()> {
        let header = Header {
            written_by: env!("CARGO_PKG_VERSION").into(),
            config: self.config_toml.clone(),
            backend: self.backend.clone(),
            next_generation: self.next_generation,
            population: self.config.ga.population,
            shape: crate::model::Shape::of(&self.config),
            runs: self
                .runs
                .iter()
                .zip(&self.populations)
                .map(|(run, pop)| {
                    let (fitness_csv_bytes, bests_bytes) = run.files.bytes();
                    RunState {
                        seed: run.files.seed,
                        rng: RngState::of(&pop.rng),
                        best: run.files.best.clone(),
                        fitness_csv_bytes,
                        bests_bytes,
                        stage: run.position.stage,
                        streak: run.position.streak,
                    }
                })
                .collect(),
        };
        write_atomic(
            &self.dir.join(CHECKPOINT),
            &checkpoint::encode(&header, &self.populations),
        )
    }

    /// Draws the fitness plots from the runs' fitness.csv files.
    pub fn plot(&self) -> Result<()> {
        plot_fitness(&self.dir, &self.seeds())
    }
}

/// FF of each genotype: the mean of F_e over its E trials, summed in f64;
/// over several sizes (`fitness`, one list per size, genotype-major), the
/// mean of the sizes' FF.
fn fitness_of_genotypes(fitness: &[Vec<f32>], trials: u32, population: u32) -> Vec<f64> {
    let per_size: Vec<Vec<f64>> = fitness
        .iter()
        .map(|f| {
            f.chunks(trials as usize)
                .map(|f| f.iter().map(|&x| x as f64).sum::<f64>() / trials as f64)
                .collect()
        })
        .collect();
    if per_size.len() == 1 {
        return per_size.into_iter().next().expect("one size");
    }
    (0..population as usize)
        .map(|i| per_size.iter().map(|s| s[i]).sum::<f64>() / per_size.len() as f64)
        .collect()
}
