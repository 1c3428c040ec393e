//! SPEC §7: the fitness term of one step, for LANES groups.
//! Twin: shaders/fitness.wgsl; `model::metrics::heading_spread` is the
//! same reduction for one group.

use super::lanes::F32s;
use super::trial::RobotLanes;
use crate::model::metrics::{alignment, angular_distance};
use crate::model::params::PAIRS_MAX;
use crate::model::Params;

/// 1 − H_t/π on the robots' current headings.
#[inline(always)]
pub fn alignment_term(params: &Params, robots: &[RobotLanes]) -> F32s {
    let n = robots.len();
    let mut spread = F32s::splat(0.0);
    for r in 0..n {
        let mut row = F32s::splat(0.0);
        for c in r + 1..n {
            let d = robots[r].heading.zip(robots[c].heading, angular_distance);
            row = if params.fitness_pairs == PAIRS_MAX {
                row.zip(d, f32::max)
            } else {
                row + d
            };
        }
        spread = if params.fitness_pairs == PAIRS_MAX {
            spread.zip(row, f32::max)
        } else {
            spread + row
        };
    }
    if params.fitness_pairs != PAIRS_MAX {
        spread = spread / (n * (n - 1) / 2) as f32;
    }
    spread.map(alignment)
}
