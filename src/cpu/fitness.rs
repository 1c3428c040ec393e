//! SPEC §7: the fitness term of one step, for LANES groups.
//! Twin: shaders/fitness.wgsl; `model::metrics::heading_spread` and
//! `model::metrics::order` are the same reductions for one group.

use super::lanes::{F32s, LANES};
use super::trial::RobotLanes;
use crate::model::metrics::{alignment, angular_distance, order_of, sin_cos};
use crate::model::params::{MEASURE_ORDER, PAIRS_EARSHOT, PAIRS_MEAN};
use crate::model::{Geometry, Params};

/// The step's term on the robots' current headings: 1 − H_t/π, or R.
#[inline(always)]
pub fn alignment_term(params: &Params, geometry: &Geometry, robots: &[RobotLanes]) -> F32s {
    let n = robots.len();
    if params.fitness_measure == MEASURE_ORDER {
        let (mut x, mut y) = (F32s::splat(0.0), F32s::splat(0.0));
        for robot in robots {
            for l in 0..LANES {
                let (s, c) = sin_cos(robot.heading.0[l]);
                x.0[l] += c;
                y.0[l] += s;
            }
        }
        return x.zip(y, |x, y| order_of(x, y, n));
    }
    let max = params.fitness_pairs != PAIRS_MEAN;
    let mut spread = F32s::splat(0.0);
    for r in 0..n {
        let mut row = F32s::splat(0.0);
        for c in r + 1..n {
            if params.fitness_pairs == PAIRS_EARSHOT && !geometry.pair(r, c).in_earshot() {
                continue;
            }
            let d = robots[r].heading.zip(robots[c].heading, angular_distance);
            row = if max { row.zip(d, f32::max) } else { row + d };
        }
        spread = if max {
            spread.zip(row, f32::max)
        } else {
            spread + row
        };
    }
    if !max {
        spread = spread / (n * (n - 1) / 2) as f32;
    }
    spread.map(alignment)
}
