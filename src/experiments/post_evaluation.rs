//! SPEC §8 post-evaluation: the best genotype of every generation (or of
//! every K-th) of every run in a run directory, on K fresh trials with the
//! post-evaluation key, in large batches; resumable.
//!
//! Writes, per run: `post.csv` (generation, mean, sem, trials), `post.svg`
//! (beside the training curve) and `best-evolved.json` (the highest
//! post-evaluated mean, ties to the earlier generation). With several runs
//! also, in the run directory: `best-evolved.json` of all runs (ties to the
//! lower seed) and `post-runs.svg`. `post-progress.json` says how far it got.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::error::{Error, Result};
use crate::evaluator::Evaluator;
use crate::evolution::run_dir::{read_fitness_csv, BestOfGeneration, Saved, FITNESS_CSV};
use crate::files::{write_atomic, AppendFile, DirLock};
use crate::model::Group;
use crate::model::{Genotype, TrialKey};
use crate::plots::{Series, SvgChart};

pub const POST_CSV: &str = "post.csv";
pub const PROGRESS: &str = "post-progress.json";
pub const BEST_EVOLVED: &str = "best-evolved.json";
const CSV_HEADER: &str = "generation,mean,sem,trials\n";

/// How far a post-evaluation got: replaced whole after every batch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Progress {
    trials: u32,
    every: u32,
    /// The run's generations when it started (absent in files of older
    /// versions): a run extended since must be post-evaluated again.
    #[serde(default)]
    generations: Option<u32>,
    /// Genotypes done, in the order of `PostEvaluation::items`.
    done: usize,
    /// Bytes of each run's post.csv that count.
    csv_bytes: Vec<u64>,
}

/// One row of post.csv.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PostRow {
    pub generation: u32,
    /// Mean F_e over the trials.
    pub mean: f64,
    /// Standard error of that mean (sample standard deviation / √trials).
    pub sem: f64,
    pub trials: u32,
}

struct Item {
    run: usize,
    generation: u32,
    genotype: Genotype,
    /// The first item of the same run with the same genes (itself if none
    /// came before): results depend only on the genes and the run's keys,
    /// so each distinct genotype of a run is simulated once.
    source: usize,
}

pub struct PostEvaluation {
    dir: PathBuf,
    config: Config,
    trials: u32,
    every: u32,
    seeds: Vec<u32>,
    run_dirs: Vec<PathBuf>,
    items: Vec<Item>,
    /// (mean, sem) of every item done, by item.
    results: Vec<Option<(f64, f64)>>,
    csv: Vec<AppendFile>,
    done: usize,
    _lock: DirLock,
}

/// The generations the run in `dir` had when its post-evaluation started,
/// if one did (and recorded it).
pub fn post_evaluated_generations(dir: &Path) -> Option<u32> {
    let bytes = std::fs::read(dir.join(PROGRESS)).ok()?;
    serde_json::from_slice::<Progress>(&bytes).ok()?.generations
}

fn write_progress(dir: &Path, progress: &Progress) -> Result<()> {
    let json = serde_json::to_vec_pretty(progress).expect("progress always serialises");
    write_atomic(&dir.join(PROGRESS), &json)
}

impl PostEvaluation {
    /// Opens the post-evaluation of the finished run directory `dir`: a new
    /// one, or the one under way with the same `trials` and `every`.
    /// `force` starts over, replacing what an earlier one wrote.
    pub fn open(dir: &Path, trials: u32, every: u32, force: bool) -> Result<PostEvaluation> {
        if trials == 0 || every == 0 {
            return Err(Error::config("trials/every", "must be at least 1"));
        }
        // Only a run directory gets a lock file; read it again under the lock.
        Saved::read(dir)?;
        let lock = DirLock::acquire(dir)?;
        let saved = Saved::read(dir)?;
        let generations = saved.config.ga.generations;
        if saved.header.next_generation < generations {
            return Err(Error::RunDir {
                path: dir.to_owned(),
                message: format!(
                    "has evolved {} of {generations} generations; finish it with `gpu-align evolve --resume` first",
                    saved.header.next_generation
                ),
            });
        }
        let seeds: Vec<u32> = saved.header.runs.iter().map(|r| r.seed).collect();
        let bests = saved.bests(dir)?;
        let run_dirs: Vec<PathBuf> = bests.iter().map(|(d, _)| d.clone()).collect();
        let items = items(&bests, generations, every)?;
        let progress = if force {
            None
        } else {
            read_progress(dir, trials, every, generations, run_dirs.len(), items.len())?
        };
        let csv = match &progress {
            Some(p) if p.done > 0 => run_dirs
                .iter()
                .zip(&p.csv_bytes)
                .map(|(run, &bytes)| AppendFile::resume(&run.join(POST_CSV), bytes))
                .collect::<Result<Vec<_>>>()?,
            // Started, nothing counted yet: its post.csv files may be missing or half made.
            Some(_) => start_csv(&run_dirs)?,
            None => {
                clear_outputs(dir, &run_dirs, force)?;
                // A start writes its progress (nothing done) before its
                // post.csv files, so a crash between the two is resumed, not refused.
                write_progress(
                    dir,
                    &Progress {
                        trials,
                        every,
                        generations: Some(generations),
                        done: 0,
                        csv_bytes: vec![CSV_HEADER.len() as u64; run_dirs.len()],
                    },
                )?;
                start_csv(&run_dirs)?
            }
        };
        let done = progress.map_or(0, |p| p.done);
        let results = results_so_far(&run_dirs, &items, done)?;
        let post = PostEvaluation {
            dir: dir.to_owned(),
            config: saved.config,
            trials,
            every,
            seeds,
            run_dirs,
            items,
            results,
            csv,
            done,
            _lock: lock,
        };
        post.save_progress()?;
        Ok(post)
    }

    /// Genotypes to post-evaluate, and how many are done.
    pub fn size(&self) -> (usize, usize) {
        (self.done, self.items.len())
    }

    /// Of the genotypes to post-evaluate, how many are distinct within
    /// their run: those simulated.
    pub fn distinct(&self) -> usize {
        self.items
            .iter()
            .enumerate()
            .filter(|(i, item)| item.source == *i)
            .count()
    }

    pub fn is_finished(&self) -> bool {
        self.done == self.items.len()
    }

    /// The config the runs were evolved with, which post-evaluation simulates.
    pub fn config(&self) -> &Config {
        &self.config
    }

    pub fn trials(&self) -> u32 {
        self.trials
    }

    /// Post-evaluates the next `genotypes` genotypes in one batch and records them.
    /// `genotypes` counts every item, the repeats of a genotype included
    /// (they are copied, not simulated).
    pub fn step(&mut self, evaluator: &mut dyn Evaluator, genotypes: usize) -> Result<()> {
        let end = (self.done + genotypes.max(1)).min(self.items.len());
        let range = self.done..end;
        // Only the first of each genotype in a run is simulated.
        let new: Vec<usize> = range
            .clone()
            .filter(|&i| self.items[i].source == i)
            .collect();
        let list: Vec<Genotype> = new
            .iter()
            .map(|&i| self.items[i].genotype.clone())
            .collect();
        let groups: Vec<Group> = new
            .iter()
            .enumerate()
            .flat_map(|(g, &i)| {
                let seed = self.seeds[self.items[i].run];
                (0..self.trials).map(move |k| Group {
                    genotype: g as u32,
                    key: TrialKey::post_evaluation(seed, k),
                })
            })
            .collect();
        let fitness = evaluator.evaluate(&list, &groups)?;
        for (&i, f) in new.iter().zip(fitness.chunks(self.trials as usize)) {
            self.results[i] = Some(mean_and_sem(f));
        }
        let mut lines: Vec<Vec<u8>> = vec![vec![]; self.run_dirs.len()];
        for i in range {
            let item = &self.items[i];
            let (mean, sem) = self.results[item.source].expect("a source comes first");
            self.results[i] = Some((mean, sem));
            let row = PostRow {
                generation: item.generation,
                mean,
                sem,
                trials: self.trials,
            };
            let mut csv = csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(vec![]);
            csv.serialize(row).expect("a row always serialises");
            let run = item.run;
            lines[run].extend(csv.into_inner().expect("writing to a Vec"));
        }
        for (file, bytes) in self.csv.iter_mut().zip(&lines) {
            if !bytes.is_empty() {
                file.append(bytes)?;
            }
        }
        self.done = end;
        self.save_progress()
    }

    fn save_progress(&self) -> Result<()> {
        let progress = Progress {
            trials: self.trials,
            every: self.every,
            generations: Some(self.config.ga.generations),
            done: self.done,
            csv_bytes: self.csv.iter().map(|c| c.bytes()).collect(),
        };
        write_progress(&self.dir, &progress)
    }

    /// Writes best-evolved.json and the plots from the finished post.csv
    /// files; returns the best of all runs: (seed, row).
    pub fn finish(&self) -> Result<(u32, PostRow)> {
        assert!(self.is_finished());
        let mut overall: Option<(u32, PostRow, &Genotype)> = None;
        let mut curves = vec![];
        for (run, dir) in self.run_dirs.iter().enumerate() {
            let rows = read_post_csv(&dir.join(POST_CSV))?;
            let seed = self.seeds[run];
            // Highest mean; `>` keeps the earlier generation on ties.
            let best = rows
                .iter()
                .fold(None::<&PostRow>, |b, r| match b {
                    Some(b) if b.mean >= r.mean => Some(b),
                    _ => Some(r),
                })
                .ok_or_else(|| Error::RunDir {
                    path: dir.join(POST_CSV),
                    message: "has no rows".into(),
                })?;
            let genotype = &self
                .items
                .iter()
                .find(|i| i.run == run && i.generation == best.generation)
                .expect("every row comes from an item")
                .genotype;
            write_best_evolved(&dir.join(BEST_EVOLVED), genotype, seed, best)?;
            if overall.is_none_or(|(_, o, _)| best.mean > o.mean) {
                overall = Some((seed, *best, genotype));
            }
            let training = read_fitness_csv(&dir.join(FITNESS_CSV))?;
            let post = Series::line(
                format!("post-evaluated best ({} trials)", self.trials),
                rows.iter().map(|r| (r.generation as f64, r.mean)).collect(),
            );
            SvgChart {
                title: &format!("Best of each generation, seed {seed}"),
                x_label: "generation",
                y_label: "fitness",
                y_range: Some((0.0, 1.0)),
                legend_top: false,
                series: vec![
                    Series::line(
                        "training FF (best of the generation)",
                        training
                            .iter()
                            .map(|r| (r.generation as f64, r.best))
                            .collect(),
                    ),
                    post,
                ],
            }
            .write_svg(&dir.join("post.svg"))?;
            curves.push(Series::line(
                format!("seed {seed}"),
                rows.iter().map(|r| (r.generation as f64, r.mean)).collect(),
            ));
        }
        let (seed, row, genotype) = overall.expect("at least one run");
        if self.run_dirs.len() > 1 {
            write_best_evolved(&self.dir.join(BEST_EVOLVED), genotype, seed, &row)?;
            SvgChart {
                title: &format!(
                    "Post-evaluated best of each generation ({} trials)",
                    self.trials
                ),
                x_label: "generation",
                y_label: "mean F",
                y_range: Some((0.0, 1.0)),
                legend_top: false,
                series: curves,
            }
            .write_svg(&self.dir.join("post-runs.svg"))?;
        }
        Ok((seed, row))
    }
}

/// Every `every`-th generation's best of each run, and the last
/// generation's, generation-major so that every batch holds every run's
/// generations; a genotype met before in its run is evaluated once
/// (`Item::source`).
fn items(
    bests: &[(PathBuf, Vec<BestOfGeneration>)],
    generations: u32,
    every: u32,
) -> Result<Vec<Item>> {
    let mut items = vec![];
    for g in (0..generations).filter(|g| g % every == 0 || g + 1 == generations) {
        for (run, (path, list)) in bests.iter().enumerate() {
            let best = list
                .get(g as usize)
                .filter(|b| b.generation == g)
                .ok_or_else(|| Error::RunDir {
                    path: path.join(crate::evolution::run_dir::BESTS),
                    message: format!("has no best genotype of generation {g}"),
                })?;
            items.push(Item {
                run,
                generation: g,
                genotype: Genotype::new(best.genes.clone())?,
                source: items.len(),
            });
        }
    }
    let mut first = std::collections::HashMap::new();
    for (i, item) in items.iter_mut().enumerate() {
        let bits: Vec<u32> = item.genotype.genes().iter().map(|g| g.to_bits()).collect();
        item.source = *first.entry((item.run, bits)).or_insert(i);
    }
    Ok(items)
}

/// The progress an earlier post-evaluation of `dir` saved, if any, after
/// checking it was made with these options for these runs.
fn read_progress(
    dir: &Path,
    trials: u32,
    every: u32,
    generations: u32,
    runs: usize,
    items: usize,
) -> Result<Option<Progress>> {
    let path = dir.join(PROGRESS);
    let bytes = match std::fs::read(&path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::io(&path)(e)),
    };
    let p: Progress = serde_json::from_slice(&bytes).map_err(|e| Error::RunDir {
        path: path.clone(),
        message: format!("is corrupt ({e}); pass --force to start the post-evaluation over"),
    })?;
    if p.generations.is_some_and(|g| g != generations) {
        return Err(Error::RunDir {
            path: dir.to_owned(),
            message: format!(
                "was post-evaluated with {} generations and now has {generations}; pass --force to post-evaluate it again",
                p.generations.unwrap_or_default()
            ),
        });
    }
    if (p.trials, p.every) != (trials, every) {
        return Err(Error::RunDir {
            path: dir.to_owned(),
            message: format!(
                "was post-evaluated with --trials {} --every {}; pass those to go on, or --force to start over",
                p.trials, p.every
            ),
        });
    }
    if p.csv_bytes.len() != runs || p.done > items {
        return Err(Error::RunDir {
            path,
            message: "does not match the runs; pass --force to start over".into(),
        });
    }
    Ok(Some(p))
}

/// Before a new post-evaluation: what an earlier one wrote, refused
/// unless `force`, which removes it.
fn clear_outputs(dir: &Path, run_dirs: &[PathBuf], force: bool) -> Result<()> {
    let mut all: Vec<PathBuf> = run_dirs
        .iter()
        .flat_map(|run| {
            [
                run.join(POST_CSV),
                run.join(BEST_EVOLVED),
                run.join("post.svg"),
            ]
        })
        .collect();
    all.extend([dir.join(BEST_EVOLVED), dir.join("post-runs.svg")]);
    for path in &all {
        if path.exists() {
            if !force {
                return Err(Error::RunDir {
                    path: path.clone(),
                    message: "already exists (pass --force to replace it)".into(),
                });
            }
            std::fs::remove_file(path).map_err(Error::io(path))?;
        }
    }
    Ok(())
}

/// Each run's post.csv, new: its header only.
fn start_csv(run_dirs: &[PathBuf]) -> Result<Vec<AppendFile>> {
    run_dirs
        .iter()
        .map(|run| {
            let path = run.join(POST_CSV);
            if path.exists() {
                std::fs::remove_file(&path).map_err(Error::io(&path))?;
            }
            AppendFile::create(&path, CSV_HEADER.as_bytes())
        })
        .collect()
}

/// The results of the first `done` items, from the rows of post.csv that count.
fn results_so_far(
    run_dirs: &[PathBuf],
    items: &[Item],
    done: usize,
) -> Result<Vec<Option<(f64, f64)>>> {
    let mut results = vec![None; items.len()];
    if done == 0 {
        return Ok(results);
    }
    let mut rows = std::collections::HashMap::new();
    for (run, dir) in run_dirs.iter().enumerate() {
        for row in read_post_csv(&dir.join(POST_CSV))? {
            rows.insert((run, row.generation), (row.mean, row.sem));
        }
    }
    for (item, result) in items[..done].iter().zip(&mut results) {
        *result = Some(
            rows.get(&(item.run, item.generation))
                .copied()
                .ok_or_else(|| Error::RunDir {
                    path: run_dirs[item.run].join(POST_CSV),
                    message: format!(
                        "has no row of generation {}; pass --force to start over",
                        item.generation
                    ),
                })?,
        );
    }
    Ok(results)
}

/// Mean of the F_e (summed in f64) and its standard error.
pub fn mean_and_sem(f: &[f32]) -> (f64, f64) {
    let n = f.len() as f64;
    let mean = f.iter().map(|&x| x as f64).sum::<f64>() / n;
    if f.len() < 2 {
        return (mean, 0.0);
    }
    let var = f.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn write_best_evolved(path: &Path, genotype: &Genotype, seed: u32, row: &PostRow) -> Result<()> {
    #[derive(Serialize)]
    struct BestEvolved<'a> {
        genes: &'a [f32],
        seed: u32,
        generation: u32,
        post_mean: f64,
        post_sem: f64,
        post_trials: u32,
    }
    let mut json = serde_json::to_vec_pretty(&BestEvolved {
        genes: genotype.genes(),
        seed,
        generation: row.generation,
        post_mean: row.mean,
        post_sem: row.sem,
        post_trials: row.trials,
    })
    .expect("a genotype always serialises");
    json.push(b'\n');
    write_atomic(path, &json)
}

pub fn read_post_csv(path: &Path) -> Result<Vec<PostRow>> {
    crate::files::read_csv(path)
}
