//! The one interface both backends implement: fitness for a batch of groups.

use crate::error::Result;
use crate::model::{Genotype, TrialKey};

/// One group: N clones of `genotypes[genotype]` on trial `key`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Group {
    pub genotype: u32,
    pub key: TrialKey,
}

pub trait Evaluator {
    /// What runs the model, for logs and benches ("cpu, 2 threads").
    fn describe(&self) -> String;

    /// F_e of every group, in the order given. The result of a group
    /// depends only on its genotype and key, never on the batch around it.
    fn evaluate(&mut self, genotypes: &[Genotype], groups: &[Group]) -> Result<Vec<f32>>;
}

/// Every genotype on every key, genotype-major: group `g * keys.len() + e`
/// is genotype g on `keys[e]`.
pub fn groups_on_trials(genotypes: usize, keys: &[TrialKey]) -> Vec<Group> {
    (0..genotypes as u32)
        .flat_map(|genotype| keys.iter().map(move |&key| Group { genotype, key }))
        .collect()
}
