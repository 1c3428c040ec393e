//! A batch of evolutionary runs in a run directory: every generation of
//! every run evaluated in one batch, its results appended to the runs'
//! files, the whole state checkpointed, and an exact resume from there.
//!
//! The run directory (one run: everything in DIR; R runs: DIR/seed-S/ per run):
//! - `config.toml` (the resolved config), `command.txt` (the command line that made it);
//! - `checkpoint.bin`, replaced whole after every generation;
//! - per run: `fitness.csv`, `best-per-generation.jsonl`, `best.json`, `fitness.svg`;
//! - R > 1: `fitness-runs.svg`, every run's best FF together.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::checkpoint::{self, Best, Header, RngState, RunState};
use super::evaluators::Evaluators;
use super::ga::{elite_mean, Population, Summary};
use crate::config::{Advance, Config};
use crate::error::{Error, Result};
use crate::files::{write_atomic, AppendFile, DirLock, LOCK_FILE};
use crate::model::Group;
use crate::model::{Genotype, TrialKey};
use crate::plots::{Chart, Series};

pub const CHECKPOINT: &str = "checkpoint.bin";
pub const CONFIG: &str = "config.toml";
pub const COMMAND: &str = "command.txt";
pub const FITNESS_CSV: &str = "fitness.csv";
pub const BESTS: &str = "best-per-generation.jsonl";
pub const BEST: &str = "best.json";

/// One row of fitness.csv. `seconds`, `ga_seconds` and
/// `robot_steps_per_s` are wall-clock figures; every other column is a
/// pure function of the seed, the config and the backend.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FitnessRow {
    pub generation: u32,
    pub best: f64,
    pub mean: f64,
    pub worst: f64,
    pub sd: f64,
    /// Wall time of the generation's evaluation (the whole batch of runs).
    pub seconds: f64,
    /// Wall time of selection, crossover and mutation of this run.
    pub ga_seconds: f64,
    /// Robot-steps per second of the evaluation (the whole batch).
    pub robot_steps_per_s: f64,
    /// Under a curriculum only: the stage (0 for its first size) and the
    /// group size this generation ran at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robots: Option<u32>,
}

/// One line of best-per-generation.jsonl; its `genes` make it a genotype
/// file that `gpu-align evaluate --genotype` reads.
#[derive(Serialize, Deserialize)]
pub struct BestOfGeneration {
    pub generation: u32,
    pub seed: u32,
    pub fitness: f64,
    pub genes: Vec<f32>,
}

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

struct RunFiles {
    dir: PathBuf,
    seed: u32,
    fitness_csv: AppendFile,
    bests: AppendFile,
    best: Option<Best>,
    /// Under a curriculum: the index of the run's size, and the generations
    /// in a row its best FF has met the threshold at that size.
    stage: u32,
    streak: u32,
}

pub struct Evolution {
    dir: PathBuf,
    config: Config,
    config_toml: String,
    backend: String,
    next_generation: u32,
    populations: Vec<Population>,
    runs: Vec<RunFiles>,
    _lock: DirLock,
}

/// A run directory's config and last checkpoint, read without changing anything.
pub struct Saved {
    /// The checkpoint's config, which config.toml repeats.
    pub config: Config,
    pub config_toml: String,
    /// config.toml still has the generations from before an extension
    /// whose checkpoint was written (`Evolution::extend`); `resume`
    /// rewrites it.
    pub stale_config_toml: bool,
    pub header: Header,
    pub populations: Vec<Population>,
}

impl Saved {
    pub fn read(dir: &Path) -> Result<Saved> {
        let path = dir.join(CHECKPOINT);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(Error::RunDir {
                    path: dir.to_owned(),
                    message: format!("has no {CHECKPOINT}: it is not a run directory of `gpu-align evolve`, or its run never started"),
                })
            }
            Err(e) => return Err(Error::io(&path)(e)),
        };
        let (header, populations) = checkpoint::decode(&path, &bytes)?;
        if header.runs.is_empty() {
            return Err(Error::Checkpoint {
                path,
                message: "holds no runs".into(),
            });
        }
        let config_path = dir.join(CONFIG);
        let on_disk = std::fs::read_to_string(&config_path).map_err(Error::io(&config_path))?;
        let config = Config::from_toml(&header.config).map_err(|e| Error::Checkpoint {
            path: path.clone(),
            message: format!("holds a config that does not parse: {e}"),
        })?;
        // An extension writes the checkpoint, then config.toml: a crash
        // between leaves config.toml with fewer generations, all else equal.
        let stale_config_toml = on_disk != header.config
            && Config::from_toml(&on_disk).is_ok_and(|mut c| {
                let fewer = c.ga.generations < config.ga.generations;
                c.ga.generations = config.ga.generations;
                fewer && c == config
            });
        if on_disk != header.config && !stale_config_toml {
            return Err(Error::RunDir {
                path: config_path,
                message: "differs from the config the checkpoint was made with; restore it to resume \
                          (to evolve more generations: `gpu-align evolve --resume DIR --generations N`)"
                    .into(),
            });
        }
        let config_toml = header.config.clone();
        if header.population != config.ga.population {
            return Err(Error::Checkpoint {
                path,
                message: format!(
                    "holds populations of {}, config.toml says {}",
                    header.population, config.ga.population
                ),
            });
        }
        Ok(Saved {
            config,
            config_toml,
            stale_config_toml,
            header,
            populations,
        })
    }

    /// Each run's directory and its best genotype of every generation done.
    pub fn bests(&self, dir: &Path) -> Result<Vec<(PathBuf, Vec<BestOfGeneration>)>> {
        let runs = self.header.runs.len();
        self.header
            .runs
            .iter()
            .map(|state| {
                let run = run_dir(dir, state.seed, runs);
                let path = run.join(BESTS);
                let bytes = std::fs::read(&path).map_err(Error::io(&path))?;
                let counted =
                    bytes
                        .get(..state.bests_bytes as usize)
                        .ok_or_else(|| Error::RunDir {
                            path: path.clone(),
                            message: format!(
                                "is shorter than the {} bytes its checkpoint counted",
                                state.bests_bytes
                            ),
                        })?;
                let bests = counted
                    .split(|&b| b == b'\n')
                    .filter(|l| !l.is_empty())
                    .enumerate()
                    .map(|(i, line)| {
                        serde_json::from_slice::<BestOfGeneration>(line).map_err(|e| {
                            Error::RunDir {
                                path: path.clone(),
                                message: format!("line {}: {e}", i + 1),
                            }
                        })
                    })
                    .collect::<Result<Vec<_>>>()?;
                Ok((run, bests))
            })
            .collect()
    }
}

/// Where run `seed` of a batch of `runs` writes its files.
pub fn run_dir(dir: &Path, seed: u32, runs: usize) -> PathBuf {
    if runs == 1 {
        dir.to_owned()
    } else {
        dir.join(format!("seed-{seed}"))
    }
}

const CSV_HEADER: &str = "generation,best,mean,worst,sd,seconds,ga_seconds,robot_steps_per_s";

/// fitness.csv's header line: a curriculum adds the stage and size columns.
fn csv_header(config: &Config) -> String {
    let stages = if config.ga.curriculum.is_some() {
        ",stage,robots"
    } else {
        ""
    };
    format!("{CSV_HEADER}{stages}\n")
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
        let per_genotype = 2 * crate::model::genotype::GENES as u64 * 4
            + config.fitness.trials as u64 * crate::evaluator::BYTES_PER_GROUP;
        crate::memory::check(
            genotypes.saturating_mul(per_genotype),
            &format!("{} runs of {} genotypes", seeds.len(), config.ga.population),
            |limit| format!("at most {} genotypes in all fit", limit / per_genotype),
        )?;
        check_new_dir(dir)?;
        std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
        let lock = DirLock::acquire(dir)?;
        let config_toml = config.to_toml();
        write_atomic(&dir.join(CONFIG), config_toml.as_bytes())?;
        write_atomic(&dir.join(COMMAND), format!("{command}\n").as_bytes())?;
        let population = config.ga.population as usize;
        let header = csv_header(&config);
        let mut runs = Vec::with_capacity(seeds.len());
        for &seed in seeds {
            let run = run_dir(dir, seed, seeds.len());
            std::fs::create_dir_all(&run).map_err(Error::io(&run))?;
            runs.push(RunFiles {
                seed,
                fitness_csv: AppendFile::create(&run.join(FITNESS_CSV), header.as_bytes())?,
                bests: AppendFile::create(&run.join(BESTS), b"")?,
                best: None,
                stage: 0,
                streak: 0,
                dir: run,
            });
        }
        let evolution = Evolution {
            dir: dir.to_owned(),
            populations: seeds
                .iter()
                .map(|&s| Population::random(s, population))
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
            .into_iter()
            .map(|state| {
                let run = run_dir(dir, state.seed, count);
                Ok(RunFiles {
                    seed: state.seed,
                    fitness_csv: AppendFile::resume(
                        &run.join(FITNESS_CSV),
                        state.fitness_csv_bytes,
                    )?,
                    bests: AppendFile::resume(&run.join(BESTS), state.bests_bytes)?,
                    best: state.best,
                    stage: state.stage,
                    streak: state.streak,
                    dir: run,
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
        self.runs.iter().map(|r| r.seed).collect()
    }

    /// Each run's seed and the FF of its best genotype so far.
    pub fn bests(&self) -> impl Iterator<Item = (u32, Option<f64>)> + '_ {
        self.runs
            .iter()
            .map(|r| (r.seed, r.best.as_ref().map(|b| b.fitness)))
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
            .map(|run| self.sizes_of(run).len() as u64 * per_size)
            .sum()
    }

    /// The group sizes a run's next generation is evaluated at.
    fn sizes_of(&self, run: &RunFiles) -> Vec<u32> {
        match &self.config.ga.curriculum {
            Some(c) => vec![c.robots[run.stage as usize]],
            None => self.config.sizes(),
        }
    }

    /// Evaluates the next generation of every run in batches (one per group
    /// size), records it, breeds the following one and checkpoints.
    pub fn step(&mut self, evaluators: &mut Evaluators) -> Result<Report> {
        let generation = self.next_generation;
        let trials = self.config.fitness.trials;
        let population = self.config.ga.population as usize;
        let genotypes: Vec<Genotype> = self
            .populations
            .iter()
            .flat_map(|p| p.genotypes.iter().cloned())
            .collect();
        // Each run's sizes; the trials of size j are j·E + e of E·S per
        // generation (S sizes), so one size gives the keys of the paper's GA.
        let sizes: Vec<Vec<u32>> = self.runs.iter().map(|run| self.sizes_of(run)).collect();
        let mut batches: std::collections::BTreeMap<u32, Vec<(usize, usize)>> = Default::default();
        for (r, run_sizes) in sizes.iter().enumerate() {
            for (j, &n) in run_sizes.iter().enumerate() {
                batches.entry(n).or_default().push((r, j));
            }
        }
        // fitness[r][j]: run r's F_e at its size j, genotype-major.
        let mut fitness: Vec<Vec<Vec<f32>>> = sizes.iter().map(|s| vec![vec![]; s.len()]).collect();
        let (mut eval_seconds, mut robot_steps) = (0.0, 0.0);
        for (&robots, segments) in &batches {
            // Run-major, then genotype-major: genotype i of run r on its trials.
            let groups: Vec<Group> = segments
                .iter()
                .flat_map(|&(r, j)| {
                    let (seed, per_generation) =
                        (self.runs[r].seed, trials * sizes[r].len() as u32);
                    (0..population as u32).flat_map(move |i| {
                        (0..trials).map(move |e| Group {
                            genotype: r as u32 * population as u32 + i,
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
            eval_seconds += start.elapsed().as_secs_f64();
            robot_steps += groups.len() as f64 * robots as f64 * self.config.arena.steps as f64;
            for (&(r, j), f) in segments
                .iter()
                .zip(result.chunks(population * trials as usize))
            {
                fitness[r][j] = f.to_vec();
            }
            let backend = evaluator.backend();
            if !self.backend.ends_with(backend) {
                self.backend = format!("{} then {backend}", self.backend);
            }
        }
        let host_start = Instant::now();
        let robot_steps_per_s = robot_steps / eval_seconds;

        let mut reports = Vec::with_capacity(self.runs.len());
        let mut moved = vec![];
        for (r, (run, pop)) in self.runs.iter_mut().zip(&mut self.populations).enumerate() {
            // FF: the mean of F_e over the genotype's E trials, summed in
            // f64; over several sizes, the mean of the sizes' FF.
            let per_size: Vec<Vec<f64>> = fitness[r]
                .iter()
                .map(|f| {
                    f.chunks(trials as usize)
                        .map(|f| f.iter().map(|&x| x as f64).sum::<f64>() / trials as f64)
                        .collect()
                })
                .collect();
            let ff: Vec<f64> = if per_size.len() == 1 {
                per_size.into_iter().next().expect("one size")
            } else {
                (0..population)
                    .map(|i| per_size.iter().map(|s| s[i]).sum::<f64>() / per_size.len() as f64)
                    .collect()
            };
            let summary = Summary::of(&ff);
            let best_genotype = pop.genotypes[summary.best_index].clone();
            let ga_start = Instant::now();
            let next = pop.breed(&ff, &self.config.ga);
            let ga_seconds = ga_start.elapsed().as_secs_f64();

            let curriculum = self.config.ga.curriculum.as_ref();
            let row = FitnessRow {
                generation,
                best: summary.best,
                mean: summary.mean,
                worst: summary.worst,
                sd: summary.sd,
                seconds: eval_seconds,
                ga_seconds,
                robot_steps_per_s,
                stage: curriculum.map(|_| run.stage),
                robots: curriculum.map(|_| sizes[r][0]),
            };
            let mut csv = csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(vec![]);
            csv.serialize(&row).map_err(|e| Error::Io {
                path: run.dir.join(FITNESS_CSV),
                error: std::io::Error::other(e),
            })?;
            let mut line = serde_json::to_vec(&BestOfGeneration {
                generation,
                seed: run.seed,
                fitness: summary.best,
                genes: best_genotype.genes().to_vec(),
            })
            .expect("a best genotype always serialises");
            line.push(b'\n');
            run.bests.append(&line)?;
            run.fitness_csv
                .append(&csv.into_inner().expect("writing to a Vec"))?;
            if run.best.as_ref().is_none_or(|b| summary.best > b.fitness) {
                let best = Best::new(generation, summary.best, &best_genotype);
                write_best(&run.dir.join(BEST), &best, run.seed)?;
                run.best = Some(best);
            }
            pop.genotypes = next;
            reports.push((
                summary,
                run.best.as_ref().map_or(summary.best, |b| b.fitness),
            ));
            // The curriculum's rule: the next size once the best FF has met
            // the threshold for its generations in a row. FF at a larger
            // size is another measure, so the best so far starts again.
            if let Some(c) = curriculum.filter(|c| run.stage as usize + 1 < c.robots.len()) {
                let reached = match c.advance_on {
                    Advance::Best => summary.best,
                    Advance::Elite => elite_mean(&ff, self.config.ga.elite as usize),
                };
                run.streak = if reached >= c.threshold {
                    run.streak + 1
                } else {
                    0
                };
                if run.streak >= c.generations {
                    run.stage += 1;
                    run.streak = 0;
                    run.best = None;
                    moved.push((run.seed, c.robots[run.stage as usize]));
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
            eval_seconds,
            host_seconds: host_start.elapsed().as_secs_f64(),
            robot_steps_per_s,
        })
    }

    fn checkpoint(&self) -> Result<()> {
        let header = Header {
            written_by: env!("CARGO_PKG_VERSION").into(),
            config: self.config_toml.clone(),
            backend: self.backend.clone(),
            next_generation: self.next_generation,
            population: self.config.ga.population,
            runs: self
                .runs
                .iter()
                .zip(&self.populations)
                .map(|(run, pop)| RunState {
                    seed: run.seed,
                    rng: RngState::of(&pop.rng),
                    best: run.best.clone(),
                    fitness_csv_bytes: run.fitness_csv.bytes(),
                    bests_bytes: run.bests.bytes(),
                    stage: run.stage,
                    streak: run.streak,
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
        let mut bests = vec![];
        for run in &self.runs {
            let rows = read_fitness_csv(&run.dir.join(FITNESS_CSV))?;
            let line = |label: &str, f: fn(&FitnessRow) -> f64| {
                Series::line(
                    label,
                    rows.iter().map(|r| (r.generation as f64, f(r))).collect(),
                )
            };
            // A curriculum's stage changes: a vertical line where each size starts.
            let starts: Vec<(u32, u32)> = rows
                .windows(2)
                .filter_map(|w| match (w[0].robots, w[1].robots) {
                    (Some(a), Some(b)) if a != b => Some((w[1].generation, b)),
                    _ => None,
                })
                .collect();
            let mut series = vec![line("best", |r| r.best), line("mean", |r| r.mean)];
            series.extend(starts.iter().map(|&(g, n)| {
                Series::line(
                    format!("N = {n} from generation {g}"),
                    vec![(g as f64, 0.0), (g as f64, 1.0)],
                )
            }));
            let first = rows.first().and_then(|r| r.robots);
            let title = match first {
                Some(n) => format!("Fitness, seed {} (curriculum from N = {n})", run.seed),
                None => format!("Fitness, seed {}", run.seed),
            };
            Chart {
                title: &title,
                x_label: "generation",
                y_label: "FF",
                y_range: Some((0.0, 1.0)),
                legend_top: false,
                series,
            }
            .write_svg(&run.dir.join("fitness.svg"))?;
            let label = match (first, rows.last().and_then(|r| r.robots)) {
                (Some(a), Some(b)) if a != b => format!("seed {}: N = {a} to {b}", run.seed),
                (Some(a), _) => format!("seed {}: N = {a}", run.seed),
                _ => format!("seed {}", run.seed),
            };
            bests.push(line(&label, |r| r.best));
        }
        if self.runs.len() > 1 {
            Chart {
                title: "Best fitness of each run",
                x_label: "generation",
                y_label: "best FF",
                y_range: Some((0.0, 1.0)),
                legend_top: false,
                series: bests,
            }
            .write_svg(&self.dir.join("fitness-runs.svg"))?;
        }
        Ok(())
    }
}

/// A new run may go in `dir` if it does not exist or is empty.
pub fn check_new_dir(dir: &Path) -> Result<()> {
    let used = |mut entries: std::fs::ReadDir| {
        entries.any(|e| e.map_or(true, |e| e.file_name() != LOCK_FILE))
    };
    match std::fs::read_dir(dir).map(used) {
        Ok(false) => Ok(()),
        Ok(true) => Err(Error::RunDir {
            path: dir.to_owned(),
            message: "is not empty: resume it with `gpu-align evolve --resume DIR`, or pass another --out".into(),
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(dir)(e)),
    }
}

/// Drops what a write cut short by a crash left beside its file (the
/// resumed run writes it again), in `dir` and its run subfolders.
fn remove_partial_files(dir: &Path) -> Result<()> {
    let mut dirs = vec![dir.to_owned()];
    while let Some(d) = dirs.pop() {
        for entry in std::fs::read_dir(&d).map_err(Error::io(&d))? {
            let path = entry.map_err(Error::io(&d))?.path();
            if path.is_dir() && d == dir {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "partial") {
                std::fs::remove_file(&path).map_err(Error::io(&path))?;
            }
        }
    }
    Ok(())
}

fn write_best(path: &Path, best: &Best, seed: u32) -> Result<()> {
    #[derive(Serialize)]
    struct BestFile {
        genes: Vec<f32>,
        fitness: f64,
        generation: u32,
        seed: u32,
    }
    let file = BestFile {
        genes: best.gene_bits.iter().map(|&b| f32::from_bits(b)).collect(),
        fitness: best.fitness,
        generation: best.generation,
        seed,
    };
    let mut json = serde_json::to_vec_pretty(&file).expect("a best genotype always serialises");
    json.push(b'\n');
    write_atomic(path, &json)
}

pub fn read_fitness_csv(path: &Path) -> Result<Vec<FitnessRow>> {
    crate::files::read_csv(path)
}
