//! SPEC §6 draws for LANES groups at once: lane l draws with its own key.
//! Each lane is exactly `model::random::pcg4d`; shaders/random.wgsl is the twin.

use super::lanes::U32s;
use crate::model::random::{pair_counter, pcg4d, robot_counter};

/// The trial keys of the groups in the lanes.
#[derive(Clone, Copy, Debug)]
pub struct KeyLanes {
    pub seed: U32s,
    pub trial: U32s,
}

#[inline(always)]
fn draw(keys: &KeyLanes, t: u32, counter: U32s) -> [U32s; 4] {
    let mut out = [U32s::splat(0); 4];
    for l in 0..super::lanes::LANES {
        let v = pcg4d([keys.seed.0[l], keys.trial.0[l], t, counter.0[l]]);
        for (o, x) in out.iter_mut().zip(v) {
            o.0[l] = x;
        }
    }
    out
}

/// `.x` motor noise, `.y` emission slot.
#[inline(always)]
pub fn robot_draw(keys: &KeyLanes, t: u32, i: u32) -> [U32s; 4] {
    draw(keys, t, U32s::splat(robot_counter(i)))
}

/// `.x` bearing noise, `.y` distance noise, `.z` loss.
#[inline(always)]
pub fn pair_draw(keys: &KeyLanes, t: u32, r: u32, s: u32) -> [U32s; 4] {
    draw(keys, t, U32s::splat(pair_counter(r, s)))
}

/// SPEC §11's proximity draw h of each lane's robot `robots`.
#[inline(always)]
pub fn prox_draws(keys: &KeyLanes, t: u32, robots: U32s, h: u32) -> [U32s; 4] {
    use crate::model::random::{prox_counter, PROXIMITY_STEP};
    draw(keys, t ^ PROXIMITY_STEP, robots.map(|r| prox_counter(r, h)))
}

/// The same draws with a robot per lane (src/cpu/swarm/mod.rs).
#[inline(always)]
pub fn robot_draws(keys: &KeyLanes, t: u32, i: U32s) -> [U32s; 4] {
    draw(keys, t, i.map(robot_counter))
}

/// The same draws with a receiver and a sender per lane (src/cpu/swarm/mod.rs).
#[inline(always)]
pub fn pair_draws(keys: &KeyLanes, t: u32, r: U32s, s: U32s) -> [U32s; 4] {
    draw(
        keys,
        t,
        U32s(super::lanes::each(|l| pair_counter(r.0[l], s.0[l]))),
    )
}
