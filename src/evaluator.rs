//! The one interface both backends implement: fitness for a batch of groups.

use crate::error::Result;
use crate::model::{Genotype, TrialKey};

/// One robot after one step, as either backend records it for a trace.
/// Mirrors `StepRecord` in shaders/trial.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct StepRecord {
    /// θ(t + 1).
    pub heading: f32,
    /// The right-wheel command of step t, before motor noise.
    pub command: f32,
    /// Sensor bits of step t (bit i is S_{i+1}).
    pub sensors: u32,
    /// Bit 0: emitted at step t; bits 1–3 the message it would send;
    /// bits 4–6 the latched message input after step t.
    pub flags: u32,
    /// The senders it received from at step t: bit s for robot s (s < 32).
    pub senders: u32,
}

/// One group: N clones of `genotypes[genotype]` on trial `key`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Group {
    pub genotype: u32,
    pub key: TrialKey,
}

pub trait Evaluator {
    /// What runs the model, for logs and benches ("cpu, 2 threads").
    fn describe(&self) -> String;

    /// Which backend this is: "cpu" or "gpu". Results are reproducible per
    /// backend (SPEC §6), so run directories record it.
    fn backend(&self) -> &'static str;

    /// F_e of every group, in the order given. The result of a group
    /// depends only on its genotype and key, never on the batch around it.
    fn evaluate(&mut self, genotypes: &[Genotype], groups: &[Group]) -> Result<Vec<f32>>;

    /// One trial step by step: `steps × N` records, step-major.
    fn record(&mut self, genotype: &Genotype, key: TrialKey) -> Result<Vec<StepRecord>>;
}

/// A fitness outside [0, 1] (or NaN) is a broken evaluator, never a result.
pub fn check_fitness(fitness: &[f32], evaluator: &dyn Evaluator) -> Result<()> {
    match fitness.iter().position(|f| !(0.0..=1.0).contains(f)) {
        None => Ok(()),
        Some(i) => Err(crate::error::Error::BadFitness(format!(
            "{} returned F_e = {} for group {i}, outside [0, 1]",
            evaluator.describe(),
            fitness[i]
        ))),
    }
}

/// Every genotype on every key, genotype-major: group `g * keys.len() + e`
/// is genotype g on `keys[e]`.
pub fn groups_on_trials(genotypes: usize, keys: &[TrialKey]) -> Vec<Group> {
    (0..genotypes as u32)
        .flat_map(|genotype| keys.iter().map(move |&key| Group { genotype, key }))
        .collect()
}
