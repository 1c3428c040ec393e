//! The run directory of `gpu-align evolve`: its files' names and rows,
//! what a new run may go in, each run's appended files, and the saved
//! state read back without changing anything. Everything else that reads
//! a run directory (post-evaluation, the report, studies) reads it here.
//!
//! One run: everything in DIR; R runs: DIR/seed-S/ per run.
//! - `config.toml` (the resolved config), `command.txt` (the command line that made it);
//! - `checkpoint.bin`, replaced whole after every generation;
//! - per run: `fitness.csv`, `best-per-generation.jsonl`, `best.json`, `fitness.svg`;
//! - R > 1: `fitness-runs.svg`, every run's best FF together.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::checkpoint::{self, Best, Header, RunState};
use super::ga::{Population, Summary};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::files::{write_atomic, AppendFile, LOCK_FILE};
use crate::model::Genotype;
use crate::plots::{Series, SvgChart};

pub const CHECKPOINT: &str = "checkpoint.bin";
pub const CONFIG: &str = "config.toml";
pub const COMMAND: &str = "command.txt";
/// The genotypes generation 0 started from (`ga.start`), when given.
pub const START: &str = "start.json";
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

/// One run's appended files and its best genotype so far.
pub struct RunFiles {
    pub dir: PathBuf,
    pub seed: u32,
    fitness_csv: AppendFile,
    bests: AppendFile,
    pub best: Option<Best>,
}

impl RunFiles {
    /// Run `seed` of `runs` in `dir`, its files new.
    pub fn create(dir: &Path, seed: u32, runs: usize, config: &Config) -> Result<RunFiles> {
        let run = run_dir(dir, seed, runs);
        std::fs::create_dir_all(&run).map_err(Error::io(&run))?;
        Ok(RunFiles {
            seed,
            fitness_csv: AppendFile::create(&run.join(FITNESS_CSV), csv_header(config).as_bytes())?,
            bests: AppendFile::create(&run.join(BESTS), b"")?,
            best: None,
            dir: run,
        })
    }

    /// The run a checkpoint saved, its files cut back to what it counted.
    pub fn resume(dir: &Path, state: &RunState, runs: usize) -> Result<RunFiles> {
        let run = run_dir(dir, state.seed, runs);
        Ok(RunFiles {
            seed: state.seed,
            fitness_csv: AppendFile::resume(&run.join(FITNESS_CSV), state.fitness_csv_bytes)?,
            bests: AppendFile::resume(&run.join(BESTS), state.bests_bytes)?,
            best: state.best.clone(),
            dir: run,
        })
    }

    /// The bytes of fitness.csv and best-per-generation.jsonl so far.
    pub fn bytes(&self) -> (u64, u64) {
        (self.fitness_csv.bytes(), self.bests.bytes())
    }

    /// A generation's row and best genotype, appended and synced; best.json
    /// replaced where it beat the best so far.
    pub fn record(&mut self, row: &FitnessRow, summary: &Summary, best: &Genotype) -> Result<()> {
        let mut csv = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(vec![]);
        csv.serialize(row).map_err(|e| Error::Io {
            path: self.dir.join(FITNESS_CSV),
            error: std::io::Error::other(e),
        })?;
        let mut line = serde_json::to_vec(&BestOfGeneration {
            generation: row.generation,
            seed: self.seed,
            fitness: summary.best,
            genes: best.genes().to_vec(),
        })
        .expect("a best genotype always serialises");
        line.push(b'\n');
        self.bests.append(&line)?;
        self.fitness_csv
            .append(&csv.into_inner().expect("writing to a Vec"))?;
        if self.best.as_ref().is_none_or(|b| summary.best > b.fitness) {
            let new = Best::new(row.generation, summary.best, best);
            write_best(&self.dir.join(BEST), &new, self.seed)?;
            self.best = Some(new);
        }
        Ok(())
    }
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
                    message: if unstarted_files(dir).ok().flatten().is_some() {
                        format!(
                            "has no {CHECKPOINT}: its run was stopped while starting, before it saved a generation; \
                             start it again with the command in its {COMMAND} (`--out` takes the folder back)"
                        )
                    } else {
                        format!("has no {CHECKPOINT}: it is not a run directory of `gpu-align evolve`, or its run never started")
                    },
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

/// What a run directory says of its progress, for a reader such as the
/// report: read from its checkpoint, changing nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// The backend kinds that evaluated it ("cpu", "gpu then cpu").
    pub backend: String,
    pub generations_done: u32,
    pub seeds: Vec<u32>,
}

/// The progress of the run directory `dir`, or why it has none.
pub fn progress(dir: &Path) -> Result<Progress> {
    let saved = Saved::read(dir)?;
    Ok(Progress {
        backend: saved.header.backend,
        generations_done: saved.header.next_generation,
        seeds: saved.header.runs.iter().map(|r| r.seed).collect(),
    })
}

/// A new run may go in `dir` if it does not exist, is empty, or holds
/// only what a run stopped while starting wrote before its first
/// checkpoint (`Evolution::create` clears that and starts again: no
/// generation was saved, so nothing is lost).
pub fn check_new_dir(dir: &Path) -> Result<()> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(Error::io(dir)(e)),
    };
    let mut used = false;
    for entry in entries {
        used |= entry.map_or(true, |e| e.file_name() != LOCK_FILE);
    }
    if !used || unstarted_files(dir)?.is_some() {
        return Ok(());
    }
    let message = if dir.join(CHECKPOINT).exists() {
        "is not empty: resume it with `gpu-align evolve --resume DIR`, or pass another --out"
    } else {
        "is not empty and holds no run of `gpu-align evolve`: pass another --out"
    };
    Err(Error::RunDir {
        path: dir.to_owned(),
        message: message.into(),
    })
}

/// The files of a run in `dir` that was stopped while starting, before
/// its first checkpoint: None unless `dir` holds a config.toml (whole or
/// half-written, the first file `Evolution::create` writes), no
/// checkpoint, and nothing but what `Evolution::create` writes.
pub fn unstarted_files(dir: &Path) -> Result<Option<Vec<PathBuf>>> {
    let config_written = [CONFIG, "config.toml.partial"]
        .iter()
        .any(|name| dir.join(name).exists());
    if dir.join(CHECKPOINT).exists() || !config_written {
        return Ok(None);
    }
    let run_file =
        |name: &str| [FITNESS_CSV, BESTS, BEST].contains(&name) || name.ends_with(".partial");
    let mut files = vec![];
    for entry in std::fs::read_dir(dir).map_err(Error::io(dir))? {
        let entry = entry.map_err(Error::io(dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path();
        if name == LOCK_FILE {
            continue;
        }
        if path.is_dir() && name.starts_with("seed-") {
            for inner in std::fs::read_dir(&path).map_err(Error::io(&path))? {
                let inner = inner.map_err(Error::io(&path))?;
                if !run_file(&inner.file_name().to_string_lossy()) {
                    return Ok(None);
                }
                files.push(inner.path());
            }
            files.push(path);
        } else if [CONFIG, COMMAND, START].contains(&name.as_str()) || run_file(&name) {
            files.push(path);
        } else {
            return Ok(None);
        }
    }
    Ok(Some(files))
}

/// Drops what a write cut short by a crash left beside its file (the
/// resumed run writes it again), in `dir` and its run subfolders.
pub fn remove_partial_files(dir: &Path) -> Result<()> {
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

/// Draws the fitness plots from the fitness.csv of each run in `dir`,
/// `runs` their seeds: fitness.svg per run, and fitness-runs.svg for
/// more than one.
pub fn plot_fitness(dir: &Path, seeds: &[u32]) -> Result<()> {
    let mut bests = vec![];
    for &seed in seeds {
        let run_path = run_dir(dir, seed, seeds.len());
        let rows = read_fitness_csv(&run_path.join(FITNESS_CSV))?;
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
            Some(n) => format!("Fitness, seed {} (curriculum from N = {n})", seed),
            None => format!("Fitness, seed {}", seed),
        };
        SvgChart {
            title: &title,
            x_label: "generation",
            y_label: "FF",
            y_range: Some((0.0, 1.0)),
            legend_top: false,
            series,
        }
        .write_svg(&run_path.join("fitness.svg"))?;
        let label = match (first, rows.last().and_then(|r| r.robots)) {
            (Some(a), Some(b)) if a != b => format!("seed {}: N = {a} to {b}", seed),
            (Some(a), _) => format!("seed {}: N = {a}", seed),
            _ => format!("seed {}", seed),
        };
        bests.push(line(&label, |r| r.best));
    }
    if seeds.len() > 1 {
        SvgChart {
            title: "Best fitness of each run",
            x_label: "generation",
            y_label: "best FF",
            y_range: Some((0.0, 1.0)),
            legend_top: false,
            series: bests,
        }
        .write_svg(&dir.join("fitness-runs.svg"))?;
    }
    Ok(())
}
