//! `gpu-align bench`: robot-steps per second (groups × N × steps) of a
//! backend on generations of random genotypes, timed end to end (upload,
//! all steps, readback), as the GA would see it.

use std::time::Instant;

use serde::Serialize;

use crate::error::Result;
use crate::evaluator::{groups_on_trials, Evaluator};
use crate::model::random::{pcg4d, unit};
use crate::model::{Genotype, Model, TrialKey};

/// `count` genotypes with genes uniform in [0, 1), a pure function of `seed`.
pub fn random_genotypes(count: usize, seed: u32, genes: usize) -> Vec<Genotype> {
    (0..count as u32)
        .map(|g| {
            let genes = (0..genes as u32)
                .map(|i| unit(pcg4d([seed, g, i, 0xB3AC])[0]))
                .collect();
            Genotype::new(genes).expect("unit() is in [0, 1)")
        })
        .collect()
}

#[derive(Clone, Debug, Serialize)]
pub struct Measurement {
    /// `Evaluator::backend`: "cpu", "gpu" (exact shaders) or "gpu-fused".
    pub backend: &'static str,
    /// What ran it: the CPU's threads and SIMD, or the GPU adapter, its
    /// thread layout and whether the kernel was checked.
    pub adapter: String,
    pub groups: usize,
    pub robots: u32,
    pub steps: u32,
    /// `arena.motion`: "spin" or "drive" (SPEC §10).
    pub motion: &'static str,
    /// What the groups ran: "random" genotypes, or copies of the one in
    /// this file (`bench --genotype`), set by the caller.
    pub genotypes: String,
    /// Wall time of each timed repeat, in seconds.
    pub seconds: Vec<f64>,
    pub median_seconds: f64,
    /// The fastest and slowest repeat.
    pub min_seconds: f64,
    pub max_seconds: f64,
    pub robot_steps_per_second: f64,
    /// The GPU thread layout the row asked for (None: the adapter's default
    /// or the CPU), set by the caller.
    pub layout: Option<&'static str>,
    /// This row's robot-steps/s over the CPU row of the same groups and N
    /// in the same run (GPU rows, where the run measured the CPU).
    pub gpu_over_cpu: Option<f64>,
    /// A gpu-fused row's robot-steps/s over the exact GPU row of the same
    /// groups, N and layout in the same run: what exactness costs.
    pub fused_over_exact: Option<f64>,
    /// A drive row's robot-steps/s over the spin row of the same backend,
    /// adapter, groups and N in the same run.
    pub drive_over_spin: Option<f64>,
    /// Seconds to build the model (its static tables), set by the caller.
    pub tables_seconds: f64,
    /// The process's peak resident memory after the row (Linux: VmHWM).
    pub peak_memory_bytes: Option<u64>,
}

/// A GPU row's robot-steps/s over that of the CPU row of the same groups
/// and N among `rows` (None for a CPU row, or where none was measured).
pub fn gpu_over_cpu(rows: &[Measurement], m: &Measurement) -> Option<f64> {
    if m.backend == "cpu" {
        return None;
    }
    rows.iter()
        .find(|c| {
            c.backend == "cpu"
                && c.groups == m.groups
                && c.robots == m.robots
                && c.motion == m.motion
        })
        .map(|c| m.robot_steps_per_second / c.robot_steps_per_second)
}

/// A gpu-fused row's robot-steps/s over that of the exact GPU row of the
/// same groups, N and layout among `rows` (None for other rows, or where
/// none was measured).
pub fn fused_over_exact(rows: &[Measurement], m: &Measurement) -> Option<f64> {
    if m.backend != "gpu-fused" {
        return None;
    }
    rows.iter()
        .find(|e| {
            e.backend == "gpu"
                && e.groups == m.groups
                && e.robots == m.robots
                && e.layout == m.layout
                && e.motion == m.motion
        })
        .map(|e| m.robot_steps_per_second / e.robot_steps_per_second)
}

/// A drive row's robot-steps/s over that of the spin row with the same
/// backend, adapter, groups and N among `rows` (None for a spin row, or
/// where none was measured).
pub fn drive_over_spin(rows: &[Measurement], m: &Measurement) -> Option<f64> {
    if m.motion != "drive" {
        return None;
    }
    rows.iter()
        .find(|s| {
            s.motion == "spin"
                && s.backend == m.backend
                && s.adapter == m.adapter
                && s.groups == m.groups
                && s.robots == m.robots
        })
        .map(|s| m.robot_steps_per_second / s.robot_steps_per_second)
}

/// One untimed warm-up (pipelines, buffers), then `repeats` timed
/// evaluations of `groups` groups: E trials of ⌈groups / E⌉ genotypes,
/// random or copies of `genotype`.
pub fn measure(
    model: &Model,
    evaluator: &mut dyn Evaluator,
    groups: usize,
    repeats: usize,
    genotype: Option<&Genotype>,
) -> Result<Measurement> {
    let trials = model.config.fitness.trials;
    let count = groups.div_ceil(trials as usize);
    // A generation of random genotypes, or of copies of one (a real
    // controller: an evolved flock stays together, where random ones scatter).
    let genotypes = match genotype {
        Some(g) => vec![g.clone(); count],
        None => random_genotypes(count, 1, model.shape.genes()),
    };
    let keys: Vec<TrialKey> = (0..trials)
        .map(|e| TrialKey::evolution(1, 0, trials, e))
        .collect();
    let mut batch = groups_on_trials(genotypes.len(), &keys);
    batch.truncate(groups);
    evaluator.evaluate(&genotypes, &batch)?;
    let mut seconds = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        evaluator.evaluate(&genotypes, &batch)?;
        seconds.push(start.elapsed().as_secs_f64());
    }
    let mut sorted = seconds.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let (robots, steps) = (model.params.robots, model.steps());
    Ok(Measurement {
        backend: evaluator.backend(),
        adapter: evaluator.describe(),
        groups,
        robots,
        steps,
        motion: if model.drives() { "drive" } else { "spin" },
        genotypes: "random".into(),
        median_seconds: median,
        min_seconds: sorted[0],
        max_seconds: sorted[sorted.len() - 1],
        seconds,
        robot_steps_per_second: groups as f64 * robots as f64 * steps as f64 / median,
        layout: None,
        gpu_over_cpu: None,
        fused_over_exact: None,
        drive_over_spin: None,
        tables_seconds: 0.0,
        peak_memory_bytes: crate::memory::peak(),
    })
}
