//! A study: conditions (config overrides with a label) × seeds, each
//! evolved, post-evaluated and analysed, then collected into one table.
//!
//! The unit of work is a *task*: one condition's chunk of seeds, evolved
//! together as one run directory `DIR/<label>/seeds-<…>/`. `study run`
//! does every task in turn; a Slurm job array does one task per array
//! index. Either way a task resumes from what is on disk, so a killed or
//! requeued one ends as if it had never stopped.

pub mod collect;
pub mod slurm;
pub mod task;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::error::{Error, Result};
use crate::files::write_atomic;

/// What a study's name and its condition labels may be: they name folders
/// and Slurm jobs and head table rows, so nothing there may need quoting.
const SAFE_NAME: &str = "letters, digits, '-', '_' or '.', not starting with '.' or '-'";

pub fn is_safe_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        && !s.starts_with(['.', '-'])
}

/// The study file, as written (TOML).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    name: String,
    /// The config every condition starts from: the sections of config.toml.
    #[serde(default)]
    base: toml::Table,
    seeds: Vec<u32>,
    /// Sets `ga.generations` of every condition.
    generations: Option<u32>,
    #[serde(default = "default_post_trials")]
    post_trials: u32,
    #[serde(default = "one")]
    post_every: u32,
    conditions: Vec<ConditionFile>,
    #[serde(default)]
    analyses: Analyses,
}

fn default_post_trials() -> u32 {
    1000
}

fn one() -> u32 {
    1
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConditionFile {
    label: String,
    /// Dotted config keys and their values: `"channel.medium" = "ideal"`.
    #[serde(default)]
    overrides: toml::Table,
}

/// What is analysed with each run's best evolved genotype.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Analyses {
    pub polarisation: Option<PolarisationAnalysis>,
    pub communication: Option<CommunicationAnalysis>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolarisationAnalysis {
    pub robots: Vec<u32>,
    pub trials: u32,
    pub seed: u32,
    /// Radians [default: π/4, as `gpu-align polarisation`].
    pub threshold: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommunicationAnalysis {
    pub robots: u32,
    pub seed: u32,
    #[serde(default)]
    pub trial: u32,
}

/// A checked study: every condition's config valid, labels unique, seeds given.
#[derive(Clone, Debug)]
pub struct Study {
    pub name: String,
    /// The file's text, kept in the study directory to tell studies apart.
    pub text: String,
    pub seeds: Vec<u32>,
    pub post_trials: u32,
    pub post_every: u32,
    pub conditions: Vec<Condition>,
    pub analyses: Analyses,
}

#[derive(Clone, Debug)]
pub struct Condition {
    pub label: String,
    pub config: Config,
}

/// One task: a condition's chunk of seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    pub condition: usize,
    pub seeds: Vec<u32>,
}

pub const STUDY_FILE: &str = "study.toml";
const LAYOUT_FILE: &str = "layout.json";

#[derive(Serialize, Deserialize, PartialEq)]
struct Layout {
    seeds_per_task: usize,
}

impl Study {
    pub fn load(path: &Path) -> Result<Study> {
        let text = std::fs::read_to_string(path).map_err(Error::io(path))?;
        Study::parse(&text).map_err(|e| match e {
            Error::ConfigFile { message, .. } => Error::ConfigFile {
                path: path.to_owned(),
                message,
            },
            other => other,
        })
    }

    pub fn parse(text: &str) -> Result<Study> {
        let bad = |message: String| Error::ConfigFile {
            path: "<study>".into(),
            message,
        };
        let file: StudyFile =
            toml::from_str(text).map_err(|e| bad(crate::config::one_line(text, &e)))?;
        // The name reaches the Slurm scripts' #SBATCH lines and the reports.
        if !is_safe_name(&file.name) {
            return Err(bad(format!(
                "`name` {:?} must be {SAFE_NAME} (it names the Slurm job)",
                file.name
            )));
        }
        if file.seeds.is_empty() {
            return Err(bad(
                "`seeds` is empty: a study needs at least one seed".into()
            ));
        }
        let mut seen = std::collections::BTreeSet::new();
        if let Some(s) = file.seeds.iter().find(|s| !seen.insert(**s)) {
            return Err(bad(format!("seed {s} is listed twice")));
        }
        if file.conditions.is_empty() {
            return Err(bad("no [[conditions]]".into()));
        }
        if file.post_trials == 0 || file.post_every == 0 {
            return Err(bad(
                "`post_trials` and `post_every` must be at least 1".into()
            ));
        }
        let base: Config = toml::Value::Table(file.base.clone())
            .try_into()
            .map_err(|e: toml::de::Error| bad(format!("[base]: {}", e.message().trim())))?;
        let mut conditions = vec![];
        for c in &file.conditions {
            if !is_safe_name(&c.label) {
                return Err(bad(format!(
                    "condition label {:?} must be {SAFE_NAME} (it names a folder)",
                    c.label
                )));
            }
            if conditions.iter().any(|d: &Condition| d.label == c.label) {
                return Err(bad(format!("condition label {:?} is used twice", c.label)));
            }
            let mut config = base
                .with_overrides(&c.overrides)
                .map_err(|m| bad(format!("condition {:?}: {m}", c.label)))?;
            if let Some(g) = file.generations {
                config.ga.generations = g;
            }
            config
                .validate()
                .map_err(|e| bad(format!("condition {:?}: {e}", c.label)))?;
            conditions.push(Condition {
                label: c.label.clone(),
                config,
            });
        }
        if let Some(p) = &file.analyses.polarisation {
            if p.robots.is_empty() || p.trials == 0 {
                return Err(bad(
                    "[analyses.polarisation] needs robots and at least one trial".into(),
                ));
            }
            for c in &conditions {
                for &n in &p.robots {
                    c.config
                        .with_robots(n)
                        .validate()
                        .map_err(|e| bad(format!("[analyses.polarisation]: {e}")))?;
                }
            }
            if p.threshold.is_some_and(|t| !(t.is_finite() && t > 0.0)) {
                return Err(bad(
                    "[analyses.polarisation] threshold must be positive".into()
                ));
            }
        }
        if let Some(c) = &file.analyses.communication {
            conditions[0]
                .config
                .with_robots(c.robots)
                .validate()
                .map_err(|e| bad(format!("[analyses.communication]: {e}")))?;
        }
        Ok(Study {
            name: file.name,
            text: text.to_owned(),
            seeds: file.seeds,
            post_trials: file.post_trials,
            post_every: file.post_every,
            conditions,
            analyses: file.analyses,
        })
    }

    /// The tasks, condition by condition, with `seeds_per_task` seeds each
    /// (`None`: all of a condition's seeds in one task).
    pub fn tasks(&self, seeds_per_task: Option<usize>) -> Vec<Task> {
        let chunk = seeds_per_task.unwrap_or(self.seeds.len()).max(1);
        (0..self.conditions.len())
            .flat_map(|condition| {
                self.seeds.chunks(chunk).map(move |seeds| Task {
                    condition,
                    seeds: seeds.to_vec(),
                })
            })
            .collect()
    }

    /// The run directory of a task.
    pub fn task_dir(&self, dir: &Path, task: &Task) -> PathBuf {
        let seeds = &task.seeds;
        let contiguous = seeds.windows(2).all(|w| w[1] == w[0].wrapping_add(1));
        let name = if contiguous {
            format!("seeds-{}-{}", seeds[0], seeds[seeds.len() - 1])
        } else {
            let list: Vec<String> = seeds.iter().map(u32::to_string).collect();
            format!("seeds-{}", list.join("_"))
        };
        dir.join(&self.conditions[task.condition].label).join(name)
    }

    /// This study is `old` with more generations (or as many), or more
    /// conditions after old's, and nothing else changed.
    fn raises(&self, old: &Study) -> bool {
        let same_conditions = self.conditions.len() >= old.conditions.len()
            && self.conditions.iter().zip(&old.conditions).all(|(c, o)| {
                let mut config = c.config.clone();
                config.ga.generations = o.config.ga.generations;
                c.label == o.label
                    && config == o.config
                    && c.config.ga.generations >= o.config.ga.generations
            });
        same_conditions
            && (
                self.name.as_str(),
                &self.seeds,
                self.post_trials,
                self.post_every,
                &self.analyses,
            ) == (
                old.name.as_str(),
                &old.seeds,
                old.post_trials,
                old.post_every,
                &old.analyses,
            )
    }

    /// Makes `dir` this study's directory, or checks that it already is,
    /// with the same split of seeds into tasks.
    pub fn open_dir(&self, dir: &Path, seeds_per_task: Option<usize>) -> Result<()> {
        let layout = Layout {
            seeds_per_task: seeds_per_task.unwrap_or(self.seeds.len()),
        };
        let study_path = dir.join(STUDY_FILE);
        match std::fs::read_to_string(&study_path) {
            Ok(text) if text == self.text => {}
            // The same study with more generations or conditions: its runs go on.
            Ok(text) if Study::parse(&text).is_ok_and(|old| self.raises(&old)) => {
                write_atomic(&study_path, self.text.as_bytes())?;
            }
            Ok(_) => {
                return Err(Error::RunDir {
                    path: dir.to_owned(),
                    message: format!(
                        "holds another study ({STUDY_FILE} differs from the file given)"
                    ),
                })
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                if std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_some()) {
                    return Err(Error::RunDir {
                        path: dir.to_owned(),
                        message: format!(
                            "is not empty and holds no {STUDY_FILE}: choose another --out"
                        ),
                    });
                }
                std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
                write_atomic(
                    &dir.join(LAYOUT_FILE),
                    &serde_json::to_vec(&layout).expect("serialises"),
                )?;
                write_atomic(&study_path, self.text.as_bytes())?;
            }
            Err(e) => return Err(Error::io(&study_path)(e)),
        }
        let layout_path = dir.join(LAYOUT_FILE);
        let saved: Layout = std::fs::read(&layout_path)
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
            .ok_or_else(|| Error::RunDir {
                path: layout_path.clone(),
                message: "is missing or corrupt".into(),
            })?;
        if saved != layout {
            return Err(Error::RunDir {
                path: dir.to_owned(),
                message: format!(
                    "was started with {} seeds per task; pass --seeds-per-task {} to go on",
                    saved.seeds_per_task, saved.seeds_per_task
                ),
            });
        }
        Ok(())
    }
}

/// The study a study directory holds, and its seeds per task.
pub fn open_existing(dir: &Path) -> Result<(Study, Option<usize>)> {
    let path = dir.join(STUDY_FILE);
    if !path.exists() {
        return Err(Error::RunDir {
            path: dir.to_owned(),
            message: format!("holds no {STUDY_FILE}: it is not a study directory"),
        });
    }
    let study = Study::load(&path)?;
    let layout_path = dir.join(LAYOUT_FILE);
    let layout: Layout = std::fs::read(&layout_path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .ok_or_else(|| Error::RunDir {
            path: layout_path,
            message: "is missing or corrupt".into(),
        })?;
    let per = (layout.seeds_per_task != study.seeds.len()).then_some(layout.seeds_per_task);
    Ok((study, per))
}

#[cfg(test)]
mod tests {
    use super::*;

    const STUDY: &str = r#"
name = "media"
seeds = [1, 2, 3]
generations = 5
post_trials = 20

[base.arena]
steps = 60

[[conditions]]
label = "slotted"

[[conditions]]
label = "ideal"
overrides = { "channel.medium" = "ideal", "ga.population" = 12 }
"#;

    #[test]
    fn conditions_are_the_base_with_their_overrides() {
        let s = Study::parse(STUDY).unwrap();
        assert_eq!(s.conditions[0].config.arena.steps, 60);
        assert_eq!(s.conditions[0].config.ga.generations, 5);
        assert_eq!(
            s.conditions[1].config.channel.medium,
            crate::config::Medium::Ideal
        );
        assert_eq!(s.conditions[1].config.ga.population, 12);
        assert_eq!(s.tasks(None).len(), 2);
        let tasks = s.tasks(Some(2));
        assert_eq!(tasks.len(), 4);
        assert_eq!(
            tasks[1],
            Task {
                condition: 0,
                seeds: vec![3]
            }
        );
        assert!(s
            .task_dir(Path::new("d"), &tasks[0])
            .ends_with("slotted/seeds-1-2"));
    }

    #[test]
    fn bad_studies_say_what_is_wrong() {
        let says = |text: &str| Study::parse(text).unwrap_err().to_string();
        assert!(says(&STUDY.replace("seeds = [1, 2, 3]", "seeds = []")).contains("seeds"));
        assert!(
            says(&STUDY.replace("label = \"ideal\"", "label = \"slotted\"")).contains("used twice")
        );
        assert!(says(&STUDY.replace("channel.medium", "channel.mediums"))
            .contains("names no config key"));
        assert!(says(&STUDY.replace("\"ideal\", \"ga", "\"foggy\", \"ga")).contains("foggy"));
        assert!(
            says(&STUDY.replace("ga.population\" = 12", "ga.population\" = 3"))
                .contains("ga.population")
        );
        assert!(says(&STUDY.replace("post_trials", "post_trails")).contains("post_trails"));
        assert!(says("name = ").contains("line 1"));
        assert!(says(&STUDY.replace("label = \"ideal\"", "label = \"../x\"")).contains("folder"));
        assert!(
            !says(&STUDY.replace("post_trials = 20", "post_trials = 20\nseeds = [4]"))
                .contains('\n')
        );
    }
}
