//! SPEC §7: the fitness term of one step, for LANES groups.
//! Twin: shaders/fitness.wgsl; `model::metrics::heading_spread` and
//! `model::metrics::order` are the same reductions for one group.

use super::lanes::{F32s, LANES};
use super::robot::RobotLanes;
use crate::model::metrics::{
    alignment, angular_distance, order_of, sin_cos, widest_pair, SORTED_FROM,
};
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
    if params.fitness_pairs == PAIRS_EARSHOT {
        // The largest over each robot's earshot: O(N·k), and a maximum
        // does not depend on the order it is taken in.
        let mut spread = F32s::splat(0.0);
        for r in 0..n {
            for &c in geometry.earshot(r).iter().filter(|&&c| c as usize > r) {
                let d = robots[r]
                    .heading
                    .zip(robots[c as usize].heading, angular_distance);
                spread = spread.zip(d, f32::max);
            }
        }
        return spread.map(alignment);
    }
    let max = params.fitness_pairs != PAIRS_MEAN;
    if max && n > SORTED_FROM {
        // From the sorted headings of each lane, O(N log N).
        let lane = |l: usize| {
            let headings: Vec<f32> = robots.iter().map(|r| r.heading.0[l]).collect();
            widest_pair(&headings)
        };
        return F32s(std::array::from_fn(lane)).map(alignment);
    }
    let mut spread = F32s::splat(0.0);
    for r in 0..n {
        let mut row = F32s::splat(0.0);
        for c in r + 1..n {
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
