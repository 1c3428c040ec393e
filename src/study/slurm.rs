//! `study slurm`: the sbatch scripts of a study's job array (one array
//! task per study task) and of the collection that depends on it.

use std::path::Path;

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
    pub resources: &'a Resources,
}

impl Job<'_> {
    /// The array script: one study task per array index.
    pub fn array_script(&self) -> String {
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
        s += &format!("#SBATCH --output={}/slurm/%A_%a.out\n", self.dir.display());
        // A requeued task appends to its log, so every attempt stays readable.
        s += "#SBATCH --open-mode=append\n";
        s += "# One study task per array index; a requeued or restarted task resumes\n";
        s += "# from its checkpoint in the shared study directory.\n";
        s += "set -euo pipefail\n";
        s += &format!(
            "exec {} study task {} --out {} --index \"$SLURM_ARRAY_TASK_ID\"{} --backend {} --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\"\n",
            quote(self.binary),
            quote(self.study_file),
            quote(self.dir),
            self.seeds_per_task
                .map_or(String::new(), |k| format!(" --seeds-per-task {k}")),
            self.backend,
            r.cpus,
        );
        s
    }

    /// The collection script, run once the whole array has succeeded.
    pub fn collect_script(&self) -> String {
        let mut s = String::from("#!/bin/bash\n");
        s += &format!("#SBATCH --job-name=gpu-align-{}-collect\n", self.name);
        s += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n#SBATCH --time=00:10:00\n";
        if let Some(p) = &self.resources.partition {
            s += &format!("#SBATCH --partition={p}\n");
        }
        s += &format!(
            "#SBATCH --output={}/slurm/collect_%j.out\n",
            self.dir.display()
        );
        s += "set -euo pipefail\n";
        s += &format!(
            "exec {} study collect {}\n",
            quote(self.binary),
            quote(self.dir)
        );
        s
    }
}

/// A path as one shell word.
fn quote(path: &Path) -> String {
    let s = path.display().to_string();
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,".contains(c))
    {
        s
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
