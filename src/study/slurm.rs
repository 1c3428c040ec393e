//! `study slurm`: the sbatch scripts of a study's job array (one array
//! task per study task) and of the collection that depends on it.
//!
//! Every value from outside (the study's name, the resource flags, the
//! paths) is checked or quoted for where it lands, since a study file
//! travels between people and the scripts run on a cluster:
//! - `#SBATCH` lines are read by sbatch, not by the shell: a value there is
//!   one double-quoted sbatch argument (sbatch groups `"…"` and takes a
//!   backslash as an escape), and a path there may hold no control
//!   character, `"` or `\`, and has its `%` doubled (sbatch's filename
//!   patterns). The name, partition and time are checked against Slurm's
//!   own forms instead (the name as `Study` checks it).
//! - shell lines hold each path as one single-quoted word.
//!
//! A value that cannot be written safely is an error naming it, before
//! anything is written; so every `#SBATCH` line comes before the first
//! command, as sbatch requires.

use std::path::Path;

use crate::error::{Error, Result};

/// What the scripts ask Slurm for.
#[derive(Clone, Debug)]
pub struct Resources {
    pub cpus: u32,
    pub gpus: u32,
    pub time: String,
    pub partition: Option<String>,
}

/// A study's array job and its collection job. The paths must be
/// absolute paths on the shared file system.
pub struct Job<'a> {
    pub name: &'a str,
    pub binary: &'a Path,
    pub study_file: &'a Path,
    pub dir: &'a Path,
    pub tasks: usize,
    pub seeds_per_task: Option<usize>,
    /// Passed to every task as --backend.
    pub backend: &'a str,
    /// Whether a GPU task runs the exact shaders (`--gpu-exact`).
    pub gpu_exact: bool,
    pub resources: &'a Resources,
}

/// The two scripts of a job, checked and rendered.
pub struct Scripts {
    pub array: String,
    pub collect: String,
}

impl Job<'_> {
    /// Both scripts, or an error naming the first value that cannot be
    /// written into them safely.
    pub fn scripts(&self) -> Result<Scripts> {
        check_name("name", self.name)?;
        check_time(&self.resources.time)?;
        if let Some(p) = &self.resources.partition {
            check_partition(p)?;
        }
        Ok(Scripts {
            array: self.array_script()?,
            collect: self.collect_script()?,
        })
    }

    /// The array script: one study task per array index.
    fn array_script(&self) -> Result<String> {
        let r = self.resources;
        let mut s = String::from("#!/bin/bash\n");
        s += &format!("#SBATCH --job-name=gpu-align-{}\n", self.name);
        s += &format!("#SBATCH --array=0-{}\n", self.tasks.saturating_sub(1));
        s += "#SBATCH --requeue\n";
        s += "#SBATCH --ntasks=1\n";
        s += &format!("#SBATCH --cpus-per-task={}\n", r.cpus);
        if r.gpus > 0 {
            s += &format!("#SBATCH --gpus={}\n", r.gpus);
        }
        s += &format!("#SBATCH --time={}\n", r.time);
        if let Some(p) = &r.partition {
            s += &format!("#SBATCH --partition={p}\n");
        }
        s += &format!(
            "#SBATCH --output={}\n",
            sbatch_path("--out", &self.dir.join("slurm").join("%A_%a.out"))?
        );
        // A requeued task appends to its log, so every attempt stays readable.
        s += "#SBATCH --open-mode=append\n";
        s += "# One study task per array index; a requeued or restarted task resumes\n";
        s += "# from its checkpoint in the shared study directory.\n";
        s += "set -euo pipefail\n";
        s += &format!(
            "exec {} study task {} --out {} --index \"$SLURM_ARRAY_TASK_ID\"{} --backend {}{} --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\"\n",
            shell_word("binary", self.binary)?,
            shell_word("study file", self.study_file)?,
            shell_word("--out", self.dir)?,
            self.seeds_per_task
                .map_or(String::new(), |k| format!(" --seeds-per-task {k}")),
            self.backend,
            if self.gpu_exact { "" } else { " --gpu-exact off" },
            r.cpus,
        );
        Ok(s)
    }

    /// The collection script, run once the whole array has succeeded.
    fn collect_script(&self) -> Result<String> {
        let mut s = String::from("#!/bin/bash\n");
        s += &format!("#SBATCH --job-name=gpu-align-{}-collect\n", self.name);
        s += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n#SBATCH --time=00:10:00\n";
        if let Some(p) = &self.resources.partition {
            s += &format!("#SBATCH --partition={p}\n");
        }
        s += &format!(
            "#SBATCH --output={}\n",
            sbatch_path("--out", &self.dir.join("slurm").join("collect_%j.out"))?
        );
        s += "set -euo pipefail\n";
        s += &format!(
            "exec {} study collect {}\n",
            shell_word("binary", self.binary)?,
            shell_word("--out", self.dir)?
        );
        Ok(s)
    }
}

/// A job name (the study's), as a study checks it.
fn check_name(key: &str, name: &str) -> Result<()> {
    if super::is_safe_name(name) {
        Ok(())
    } else {
        Err(Error::config(
            key,
            format!("{name:?} cannot name a Slurm job"),
        ))
    }
}

/// Slurm's time formats (`minutes`, `HH:MM:SS`, `days-HH:MM`, …) use only
/// digits, `:` and `-`.
fn check_time(time: &str) -> Result<()> {
    let ok = time.starts_with(|c: char| c.is_ascii_digit())
        && time.chars().all(|c| c.is_ascii_digit() || ":-".contains(c));
    if ok {
        Ok(())
    } else {
        Err(Error::config(
            "--time",
            format!("{time:?} is not a Slurm time (minutes, HH:MM:SS or D-HH:MM:SS)"),
        ))
    }
}

/// A partition, or a comma-separated list of them.
fn check_partition(partition: &str) -> Result<()> {
    let ok = !partition.is_empty()
        && partition
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.,".contains(c))
        && !partition.starts_with('-');
    if ok {
        Ok(())
    } else {
        Err(Error::config(
            "--partition",
            format!("{partition:?} must be letters, digits, '-', '_', '.' or ',', not starting with '-'"),
        ))
    }
}

/// A path with no control character (a newline would end the line it is
/// written on, whatever the quoting).
fn printable<'p>(key: &str, path: &'p Path) -> Result<std::borrow::Cow<'p, str>> {
    let s = path.to_string_lossy();
    if let Some(c) = s.chars().find(|c| c.is_control()) {
        return Err(Error::config(
            key,
            format!("{s:?} holds the control character {c:?}; a generated script cannot"),
        ));
    }
    Ok(s)
}

/// A path as one shell word, single-quoted unless it needs no quotes.
pub fn shell_word(key: &str, path: &Path) -> Result<String> {
    Ok(crate::escape::shell_word(&printable(key, path)?))
}

/// A path as one sbatch argument on an `#SBATCH` line.
fn sbatch_path(key: &str, path: &Path) -> Result<String> {
    let s = printable(key, path)?;
    if let Some(c) = s.chars().find(|c| "\"\\".contains(*c)) {
        return Err(Error::config(
            key,
            format!("{s:?} holds {c:?}, which an #SBATCH line cannot quote"),
        ));
    }
    // `%A_%a` are sbatch's patterns; a `%` of the directory itself is `%%`.
    let (dir, file) = (path.parent().unwrap_or(Path::new("")), path.file_name());
    let dir = dir.to_string_lossy().replace('%', "%%");
    let file = file.map(|f| f.to_string_lossy()).unwrap_or_default();
    Ok(format!("\"{dir}/{file}\""))
}
