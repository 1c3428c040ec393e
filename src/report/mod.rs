//! `gpu-align report`: one self-contained HTML page for a run directory
//! (one run or `--runs R`, post-evaluated or not), a study, or a
//! `scaling` sweep, with a trial player.
//!
//! The page is data plus code: what the directory holds becomes a list of
//! sections (charts, tables, notes, the player) serialised as JSON into
//! the page, and `report.js` draws them with the vendored uPlot. Reading
//! is tolerant: a run still going, a half-written last CSV row, a file
//! not yet written are noted on the page, never an error.

pub mod page;
pub mod player;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::config::Config;
use crate::evolution::run_dir::{BEST, CONFIG, FITNESS_CSV};
use crate::files::write_atomic;
use crate::model::Genotype;
use crate::study::STUDY_FILE;
use crate::{Error, Result};

pub use player::Player;

/// What a page shows, in order.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub title: String,
    /// "run", "study", "scaling" or "unknown".
    pub kind: String,
    pub sections: Vec<Section>,
    /// Where the trial player goes among the sections (before a run's
    /// per-seed polarisation, say).
    #[serde(skip)]
    pub player_at: usize,
}

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Section {
    Heading {
        text: String,
    },
    /// Key–value lines (command, backend, progress) and a config to unfold.
    Meta {
        items: Vec<(String, String)>,
        config: Option<String>,
    },
    Note {
        text: String,
    },
    Chart(Chart),
    Table(Table),
    Player(Box<Player>),
}

/// Series over one shared x; `None` where a series has no value.
#[derive(Clone, Debug, Serialize)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Ticks at integers (generations, robots).
    pub x_integer: bool,
    /// A log2 x axis (group sizes).
    pub x_log2: bool,
    pub x: Vec<f64>,
    pub series: Vec<Series>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Series {
    pub label: String,
    pub values: Vec<Option<f64>>,
    /// Drawn dashed (a mean beside a best).
    pub dashed: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct Table {
    pub title: String,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

/// Where the player's trial comes from, when not from the directory.
#[derive(Clone, Debug, Default)]
pub struct PlayerChoice {
    /// A genotype file instead of the directory's best.
    pub genotype: Option<PathBuf>,
    /// A config instead of the directory's (scaling keeps none).
    pub config: Option<Config>,
    /// Robots and layout for the trial instead of the config's.
    pub robots: Option<u32>,
    pub layout: Option<crate::config::Layout>,
    pub seed: u32,
    pub trial: u32,
    /// No player at all.
    pub none: bool,
}

/// The player's trial: a genotype and the model to play it in.
pub struct Trial {
    pub label: String,
    pub genotype: Genotype,
    pub config: Config,
}

/// Reads `dir` into a report; the player's trial, if one can be made, is
/// returned for the caller to simulate (`with_player`).
pub fn read(dir: &Path, choice: &PlayerChoice) -> Result<(Report, Option<Trial>)> {
    if !dir.is_dir() {
        return Err(Error::RunDir {
            path: dir.to_owned(),
            message: "is not a directory".into(),
        });
    }
    let title = dir
        .canonicalize()
        .ok()
        .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| dir.display().to_string());
    let mut sections = vec![];
    let mut candidates = vec![];
    let mut player_at = None;
    let kind = if dir.join(STUDY_FILE).is_file() {
        read_study(dir, &mut sections, &mut candidates);
        "study"
    } else if dir.join("scaling.csv").is_file() {
        read_scaling(dir, &mut sections);
        "scaling"
    } else if !run_dirs(dir).is_empty() || dir.join(CONFIG).is_file() {
        read_run(dir, &mut sections, &mut candidates, &mut player_at);
        "run"
    } else {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .map_err(Error::io(dir))?
            .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
            .collect();
        names.sort();
        sections.push(Section::Note {
            text: format!(
                "{} holds no run (config.toml and fitness.csv, or seed-*/fitness.csv), study (study.toml) or scaling sweep (scaling.csv). It holds: {}.",
                dir.display(),
                if names.is_empty() { "nothing".into() } else { names.join(", ") }
            ),
        });
        "unknown"
    };
    let mut player_at = player_at.unwrap_or(sections.len());
    let trial = if choice.none {
        None
    } else {
        let before = sections.len();
        let trial = choose_trial(choice, candidates, &mut sections)?;
        // A note on why there is no player stands where the player would.
        if sections.len() > before {
            let note = sections.remove(before);
            sections.insert(player_at, note);
            player_at += 1;
        }
        trial
    };
    Ok((
        Report {
            title,
            kind: kind.into(),
            sections,
            player_at,
        },
        trial,
    ))
}

/// A genotype the directory offers for the player: post-evaluated ones
/// first, then by score (post-evaluated mean, or training FF).
struct OfferedGenotype {
    label: String,
    path: PathBuf,
    post_evaluated: bool,
    score: f64,
    config: PathBuf,
}

fn choose_trial(
    choice: &PlayerChoice,
    mut candidates: Vec<OfferedGenotype>,
    sections: &mut Vec<Section>,
) -> Result<Option<Trial>> {
    candidates.sort_by(|a, b| {
        (b.post_evaluated.cmp(&a.post_evaluated)).then(b.score.total_cmp(&a.score))
    });
    let (label, genotype, config) = match (&choice.genotype, candidates.first()) {
        (Some(path), first) => {
            let mut genotypes = Genotype::load_all(path)?;
            let config = match (&choice.config, first) {
                (Some(c), _) => c.clone(),
                (None, Some(c)) => Config::load(&c.config)?,
                (None, None) => Config::default(),
            };
            (path.display().to_string(), genotypes.remove(0), config)
        }
        (None, Some(c)) => {
            let genotype = match Genotype::load_all(&c.path) {
                Ok(mut g) => g.remove(0),
                Err(e) => {
                    sections.push(Section::Note {
                        text: format!("no trial player: {e}"),
                    });
                    return Ok(None);
                }
            };
            let config = match &choice.config {
                Some(config) => config.clone(),
                None => Config::load(&c.config)?,
            };
            (c.label.clone(), genotype, config)
        }
        (None, None) => {
            sections.push(Section::Note {
                text: "no trial player: the directory holds no genotype yet (pass --genotype FILE)"
                    .into(),
            });
            return Ok(None);
        }
    };
    let mut config = match choice.robots {
        Some(n) => config.with_robots(n),
        None => config,
    };
    if let Some(layout) = choice.layout {
        config.arena.layout = layout;
    }
    config.validate()?;
    Ok(Some(Trial {
        label,
        genotype,
        config,
    }))
}

/// The run folders of a run directory: itself, or its seed-S folders.
fn run_dirs(dir: &Path) -> Vec<(Option<u32>, PathBuf)> {
    if dir.join(FITNESS_CSV).is_file() {
        return vec![(None, dir.to_owned())];
    }
    let mut runs: Vec<(Option<u32>, PathBuf)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(|e| {
            let e = e.ok()?;
            let seed = e
                .file_name()
                .to_str()?
                .strip_prefix("seed-")?
                .parse()
                .ok()?;
            e.path().is_dir().then(|| (Some(seed), e.path()))
        })
        .collect();
    runs.sort();
    runs
}

/// A CSV file as text cells; a row of the wrong width (a half-written
/// last line) is dropped.
fn read_table(path: &Path) -> Option<Table> {
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_path(path)
        .ok()?;
    let columns: Vec<String> = reader.headers().ok()?.iter().map(str::to_owned).collect();
    let rows = reader
        .records()
        .filter_map(|r| r.ok())
        .filter(|r| r.len() == columns.len())
        .map(|r| r.iter().map(str::to_owned).collect())
        .collect();
    Some(Table {
        title: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        columns,
        rows,
    })
}

impl Table {
    fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// (x, y) of two numeric columns, rows where both parse.
    fn points(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        let (Some(i), Some(j)) = (self.column(x), self.column(y)) else {
            return vec![];
        };
        self.rows
            .iter()
            .filter_map(|r| Some((r[i].parse().ok()?, r[j].parse().ok()?)))
            .collect()
    }
}

/// A named list of (x, y) points, drawn dashed or not.
type Line = (String, Vec<(f64, f64)>, bool);

/// A chart of named point lists over the union of their x; lists with no
/// point are left out.
fn chart(title: &str, x_label: &str, y_label: &str, lines: Vec<Line>) -> Chart {
    let lines: Vec<_> = lines.into_iter().filter(|l| !l.1.is_empty()).collect();
    let mut xs: Vec<f64> = lines
        .iter()
        .flat_map(|(_, p, _)| p.iter().map(|q| q.0))
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let series = lines
        .into_iter()
        .map(|(label, points, dashed)| {
            let at: BTreeMap<u64, f64> = points
                .iter()
                .map(|&(x, y)| (x.to_bits(), significant(y)))
                .collect();
            Series {
                label,
                values: xs.iter().map(|x| at.get(&x.to_bits()).copied()).collect(),
                dashed,
            }
        })
        .collect();
    Chart {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        x_integer: xs.iter().all(|x| x.fract() == 0.0),
        x_log2: false,
        x: xs,
        series,
    }
}

/// `y` to 6 significant digits, which a chart cannot show finer and which
/// writes in half the characters.
fn significant(y: f64) -> f64 {
    format!("{y:.5e}").parse().unwrap_or(y)
}

/// The chart, or a note saying it has nothing to draw.
fn push_chart(sections: &mut Vec<Section>, chart: Chart) {
    if chart.series.is_empty() {
        sections.push(Section::Note {
            text: format!(
                "{}: nothing to draw yet (no value in any series)",
                chart.title
            ),
        });
    } else {
        sections.push(Section::Chart(chart));
    }
}

fn read_text(path: &Path) -> Option<String> {
    std::fs::read_to_string(path).ok()
}

fn read_run(
    dir: &Path,
    sections: &mut Vec<Section>,
    candidates: &mut Vec<OfferedGenotype>,
    player_at: &mut Option<usize>,
) {
    run_meta(dir, sections);

    let runs = run_dirs(dir);
    if runs.is_empty() {
        sections.push(Section::Note {
            text: "no fitness.csv yet: the run has not finished its first generation".into(),
        });
        return;
    }
    let mut training = vec![];
    let mut post = vec![];
    let mut missing_post = vec![];
    for (seed, run) in &runs {
        if let Some(t) = read_table(&run.join(FITNESS_CSV)) {
            training.push((
                format!("{} best", run_name(*seed)),
                t.points("generation", "best"),
                false,
            ));
            training.push((
                format!("{} mean", run_name(*seed)),
                t.points("generation", "mean"),
                true,
            ));
        }
        match read_table(&run.join(crate::experiments::post_evaluation::POST_CSV)) {
            Some(t) => post.push((run_name(*seed), t.points("generation", "mean"), false)),
            None => missing_post.push(run_name(*seed)),
        }
    }
    candidates.extend(offered_genotypes(dir, &runs));
    push_chart(
        sections,
        chart(
            "Training: best and mean FF per generation",
            "generation",
            "FF",
            training,
        ),
    );
    if post.is_empty() {
        sections.push(Section::Note {
            text: format!(
                "not post-evaluated yet (no post.csv): gpu-align post-evaluate {}",
                dir.display()
            ),
        });
    } else {
        push_chart(
            sections,
            chart(
                "Post-evaluation: each generation's best on fresh trials (mean F)",
                "generation",
                "mean F",
                post,
            ),
        );
        if !missing_post.is_empty() {
            sections.push(Section::Note {
                text: format!("not post-evaluated: {}", missing_post.join(", ")),
            });
        }
    }
    *player_at = Some(sections.len());
    for (seed, run) in std::iter::once(&(None, dir.to_owned())).chain(&runs) {
        let polarisation = run.join("polarisation");
        if polarisation.join("polarisation.csv").is_file() {
            read_polarisation(&polarisation, &run_name(*seed), sections);
        }
    }
}

/// The run's command, backend and generations done (or why no
/// checkpoint was read), and its config.
fn run_meta(dir: &Path, sections: &mut Vec<Section>) {
    let mut items = vec![];
    if let Some(command) = read_text(&dir.join(crate::evolution::run_dir::COMMAND)) {
        items.push(("command".into(), command.trim().to_owned()));
    }
    let config = read_text(&dir.join(CONFIG));
    let planned = config
        .as_deref()
        .and_then(|c| Config::from_toml(c).ok())
        .map(|c| c.ga.generations);
    match crate::evolution::run_dir::progress(dir) {
        Ok(progress) => {
            items.push(("backend".into(), progress.backend));
            items.push((
                "generations done".into(),
                match planned {
                    Some(p) => format!("{} of {p}", progress.generations_done),
                    None => progress.generations_done.to_string(),
                },
            ));
        }
        Err(e) => sections.push(Section::Note {
            text: format!("no checkpoint read: {e}"),
        }),
    }
    sections.push(Section::Meta { items, config });
}

/// "seed 3", or "run" for a run of one seed.
fn run_name(seed: Option<u32>) -> String {
    seed.map_or("run".to_owned(), |s| format!("seed {s}"))
}

/// The genotypes a run directory offers the player: each seed's best.json
/// (training FF), and each best-evolved.json (post-evaluated).
fn offered_genotypes(dir: &Path, runs: &[(Option<u32>, PathBuf)]) -> Vec<OfferedGenotype> {
    let config = dir.join(CONFIG);
    let bests = runs
        .iter()
        .filter_map(|(seed, run)| best_json(run, &run_name(*seed), &config));
    let top = (None, dir.to_owned());
    let evolved = std::iter::once(&top)
        .chain(runs)
        .filter_map(|(seed, run)| best_evolved(run, &run_name(*seed), &config));
    bests.chain(evolved).collect()
}

/// A run's best.json, offered under `label` with its training FF.
fn best_json(run: &Path, label: &str, config: &Path) -> Option<OfferedGenotype> {
    let best = read_best(&run.join(BEST))?;
    Some(OfferedGenotype {
        label: format!("{label} best.json (training FF {best:.4})"),
        path: run.join(BEST),
        post_evaluated: false,
        score: best,
        config: config.to_owned(),
    })
}

/// A run's best-evolved.json, offered under `label` with its post-evaluated mean.
fn best_evolved(run: &Path, label: &str, config: &Path) -> Option<OfferedGenotype> {
    let evolved = run.join(crate::experiments::post_evaluation::BEST_EVOLVED);
    let mean = read_post_mean(&evolved)?;
    Some(OfferedGenotype {
        label: format!("{label} best-evolved.json (post-evaluated {mean:.4})"),
        path: evolved,
        post_evaluated: true,
        score: mean,
        config: config.to_owned(),
    })
}

fn read_best(path: &Path) -> Option<f64> {
    let value: serde_json::Value = serde_json::from_str(&read_text(path)?).ok()?;
    value.get("fitness")?.as_f64()
}

fn read_post_mean(path: &Path) -> Option<f64> {
    let value: serde_json::Value = serde_json::from_str(&read_text(path)?).ok()?;
    value.get("post_mean")?.as_f64()
}

/// `gpu-align polarisation`'s output: P over time per N, and its summary.
fn read_polarisation(dir: &Path, label: &str, sections: &mut Vec<Section>) {
    if let Some(t) = read_table(&dir.join("polarisation.csv")) {
        let (Some(r), Some(s), Some(m)) =
            (t.column("robots"), t.column("second"), t.column("mean"))
        else {
            return;
        };
        let mut by_n: BTreeMap<u32, Vec<(f64, f64)>> = BTreeMap::new();
        for row in &t.rows {
            if let (Ok(n), Ok(x), Ok(y)) = (row[r].parse(), row[s].parse(), row[m].parse()) {
                by_n.entry(n).or_default().push((x, y));
            }
        }
        let lines = by_n
            .into_iter()
            .map(|(n, p)| (format!("N = {n}"), p, false))
            .collect();
        push_chart(
            sections,
            chart(
                &format!("Polarisation P over time ({label}, mean over trials)"),
                "second",
                "P (rad)",
                lines,
            ),
        );
    }
    if let Some(mut t) = read_table(&dir.join("summary.csv")) {
        t.title = format!("Polarisation summary ({label})");
        sections.push(Section::Table(t));
    }
}

fn read_study(dir: &Path, sections: &mut Vec<Section>, candidates: &mut Vec<OfferedGenotype>) {
    let study = read_text(&dir.join(STUDY_FILE));
    sections.push(Section::Meta {
        items: vec![("study directory".into(), dir.display().to_string())],
        config: study,
    });
    match read_table(&dir.join(crate::study::collect::RESULTS_CSV)) {
        Some(mut t) => {
            t.title = "Results per condition (gpu-align study collect)".into();
            sections.push(Section::Table(t));
        }
        None => sections.push(Section::Note {
            text: format!(
                "not collected yet (no results.csv): gpu-align study collect {}",
                dir.display()
            ),
        }),
    }
    // Conditions in the study file's order; each task folder holds seed-S runs.
    let labels: Vec<String> = read_text(&dir.join(STUDY_FILE))
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("conditions")?.as_array().cloned())
        .unwrap_or_default()
        .iter()
        .filter_map(|c| c.get("label")?.as_str().map(str::to_owned))
        .collect();
    let (mut training, mut post, mut pending) = (vec![], vec![], vec![]);
    for label in &labels {
        let (best_curves, post_curves) = condition_curves(dir, label, candidates);
        if best_curves.is_empty() {
            pending.push(label.clone());
        }
        let runs = best_curves.len();
        training.push((
            format!("{label} ({runs} runs)"),
            crate::stats::mean_curve(&best_curves),
            false,
        ));
        if !post_curves.is_empty() {
            let runs = post_curves.len();
            post.push((
                format!("{label} ({runs} runs)"),
                crate::stats::mean_curve(&post_curves),
                false,
            ));
        }
    }
    push_chart(
        sections,
        chart(
            "Training best FF per generation, mean over seeds",
            "generation",
            "FF",
            training,
        ),
    );
    if !post.is_empty() {
        push_chart(
            sections,
            chart(
                "Post-evaluated best per generation, mean over seeds",
                "generation",
                "mean F",
                post,
            ),
        );
    }
    if !pending.is_empty() {
        sections.push(Section::Note {
            text: format!("not started yet: {}", pending.join(", ")),
        });
    }
}

/// (generation, value) points of one run.
type Curve = Vec<(f64, f64)>;

/// A condition's training-best and post-evaluation curves, one per run
/// of its task folders (seed-S runs), and the genotypes its runs offer.
fn condition_curves(
    dir: &Path,
    label: &str,
    candidates: &mut Vec<OfferedGenotype>,
) -> (Vec<Curve>, Vec<Curve>) {
    let (mut best_curves, mut post_curves) = (vec![], vec![]);
    let tasks = std::fs::read_dir(dir.join(label)).into_iter().flatten();
    let mut task_dirs: Vec<PathBuf> = tasks.filter_map(|e| Some(e.ok()?.path())).collect();
    task_dirs.sort();
    for task in task_dirs.iter().filter(|p| p.is_dir()) {
        for (seed, run) in run_dirs(task) {
            let name = format!(
                "{label}{}",
                seed.map_or(String::new(), |s| format!(" seed {s}"))
            );
            if let Some(t) = read_table(&run.join(FITNESS_CSV)) {
                best_curves.push(t.points("generation", "best"));
            }
            if let Some(t) = read_table(&run.join(crate::experiments::post_evaluation::POST_CSV)) {
                post_curves.push(t.points("generation", "mean"));
            }
            let config = task.join(CONFIG);
            candidates.extend(best_json(&run, &name, &config));
            candidates.extend(best_evolved(&run, &name, &config));
        }
    }
    (best_curves, post_curves)
}

fn read_scaling(dir: &Path, sections: &mut Vec<Section>) {
    let Some(mut table) = read_table(&dir.join("scaling.csv")) else {
        return;
    };
    let Some(layout) = table.column("layout") else {
        return;
    };
    let mut layouts: Vec<String> = table.rows.iter().map(|r| r[layout].clone()).collect();
    layouts.dedup();
    for (column, title, y_label) in [
        (
            "final_order",
            "Order parameter R at the end of the trial",
            "R",
        ),
        (
            "final_polarisation",
            "Polarisation P at the end of the trial",
            "P (rad)",
        ),
        ("mean_f", "Mean F_e", "F"),
        ("negotiation_s", "Negotiation time", "seconds"),
    ] {
        if table.column(column).is_none() {
            continue;
        }
        let lines = layouts
            .iter()
            .map(|l| {
                let rows = Table {
                    rows: table
                        .rows
                        .iter()
                        .filter(|r| &r[layout] == l)
                        .cloned()
                        .collect(),
                    ..table.clone()
                };
                (l.clone(), rows.points("robots", column), false)
            })
            .collect();
        let mut c = chart(title, "robots N", y_label, lines);
        c.x_log2 = true;
        push_chart(sections, c);
    }
    table.title = "scaling.csv".into();
    sections.push(Section::Table(table));
}

/// Simulates the player's trial (on `evaluator`, built by the caller for
/// the trial's model) and adds it to the report.
pub fn with_player(
    report: &mut Report,
    trial: &Trial,
    evaluator: &mut dyn crate::Evaluator,
    seed: u32,
    index: u32,
) -> Result<()> {
    let model = crate::Model::new(trial.config.clone())?;
    let key = crate::TrialKey { seed, trial: index };
    let p = player::player(&trial.label, &model, evaluator, &trial.genotype, key)?;
    let at = report.player_at.min(report.sections.len());
    report.sections.insert(at, Section::Player(Box::new(p)));
    Ok(())
}

/// Writes the page atomically. An existing file is replaced only if it is
/// a gpu-align report or `force` says so.
pub fn write(report: &Report, path: &Path, force: bool) -> Result<usize> {
    if !force {
        if let Ok(existing) = std::fs::read(path) {
            if !page::is_report(&existing) {
                return Err(Error::Io {
                    path: path.to_owned(),
                    error: std::io::Error::new(
                        std::io::ErrorKind::AlreadyExists,
                        "exists and is not a gpu-align report (pass --force to replace it)",
                    ),
                });
            }
        }
    }
    let html = page::render(report);
    write_atomic(path, html.as_bytes())?;
    Ok(html.len())
}
