//! The curriculum's rule (config `ga.curriculum`): a run evolves at one
//! group size at a time and moves to the next once a generation's best FF
//! (or its elite's mean) has met the threshold for the given generations
//! in a row.

use super::ga::{elite_mean, Summary};
use crate::config::{Advance, Config, Curriculum};

/// Where a run stands in its curriculum: the index of its size, and the
/// generations in a row that have met the threshold at that size.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Position {
    pub stage: u32,
    pub streak: u32,
}

impl Position {
    /// The group sizes the run's next generation is evaluated at: its
    /// stage's size, or every size of `fitness.robots` without a curriculum.
    pub fn sizes(&self, config: &Config) -> Vec<u32> {
        match &config.ga.curriculum {
            Some(c) => vec![c.robots[self.stage as usize]],
            None => config.sizes(),
        }
    }

    /// After a generation whose FF per genotype was `ff`: the next size,
    /// where the run moves on to it. FF at a larger size is another
    /// measure, so the caller starts its best so far again.
    pub fn after_generation(
        &mut self,
        curriculum: &Curriculum,
        elite: u32,
        summary: &Summary,
        ff: &[f64],
    ) -> Option<u32> {
        if self.stage as usize + 1 >= curriculum.robots.len() {
            return None;
        }
        let reached = match curriculum.advance_on {
            Advance::Best => summary.best,
            Advance::Elite => elite_mean(ff, elite as usize),
        };
        self.streak = if reached >= curriculum.threshold {
            self.streak + 1
        } else {
            0
        };
        if self.streak < curriculum.generations {
            return None;
        }
        self.stage += 1;
        self.streak = 0;
        Some(curriculum.robots[self.stage as usize])
    }
}
