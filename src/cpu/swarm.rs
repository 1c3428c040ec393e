//! SPEC §5 for one large group on every core and lane (the swarm mapping):
//! lane l of block b is robot LANES·b + l, and threads take runs of blocks.
//! A step runs in two phases, so that no robot reads what another writes
//! in the same phase: (A) each robot draws its slot and publishes what it
//! sends; (B) each robot receives from the published signals, updates its
//! network and turns. The fitness term then reads every heading. Per robot
//! the arithmetic is that of `TrialLanes` (lanes over groups) in the same
//! order, so the two mappings give the same bits (tests/suite/swarm.rs).

use rayon::prelude::*;

use super::channel::{receive_block, signal, BlockEarshot, Candidate};
use super::ctrnn::{self, NetworkLanes};
use super::kinematics::turn;
use super::lanes::{each, with_simd, F32s, Simd, U32s, LANES};
use super::random::{robot_draws, KeyLanes};
use super::trial::RobotLanes;
use crate::model::random::{initial_heading, slot};
use crate::model::{Model, Network, TrialKey};

/// Blocks of LANES robots per parallel task: enough work to outweigh a
/// task's cost at every N the mapping is used for.
const TASK_BLOCKS: usize = 16;

/// What phase B of a step reads.
struct Shared<'a> {
    model: &'a Model,
    earshot: &'a BlockEarshot,
    network: &'a NetworkLanes,
    keys: &'a KeyLanes,
    t: u32,
    /// Each robot's packed `signal` at this step, then robot N's (silent).
    signals: &'a [u32],
    motor_draws: &'a [u32],
}

pub struct SwarmTrial<'m> {
    simd: Simd,
    model: &'m Model,
    earshot: BlockEarshot,
    network: NetworkLanes,
    keys: KeyLanes,
    blocks: Vec<RobotLanes>,
    signals: Vec<u32>,
    motor_draws: Vec<u32>,
    headings: Vec<f32>,
    /// θ(t + 1) of the last step, while its fitness term is still to be
    /// added: each term is computed during the next step (it reads only
    /// a copy of the headings), so the whole-group metric of one step
    /// and the robots of the next share the cores.
    pending: Option<Vec<f32>>,
    fitness_sum: f32,
}

impl<'m> SwarmTrial<'m> {
    pub fn new(simd: Simd, model: &'m Model, network: &Network, key: TrialKey) -> Self {
        let n = model.params.robots as usize;
        let blocks = (0..n.div_ceil(LANES))
            .map(|b| {
                RobotLanes::at_start(F32s(each(|l| initial_heading(key, (b * LANES + l) as u32))))
            })
            .collect();
        SwarmTrial {
            simd,
            model,
            earshot: BlockEarshot::new(&model.geometry),
            network: NetworkLanes::new(&[network; LANES]),
            keys: KeyLanes {
                seed: U32s::splat(key.seed),
                trial: U32s::splat(key.trial),
            },
            blocks,
            signals: vec![0; n + 1],
            motor_draws: vec![0; n],
            headings: (0..n as u32).map(|i| initial_heading(key, i)).collect(),
            pending: None,
            fitness_sum: 0.0,
        }
    }

    /// Step `t` of SPEC §5; the headings afterwards are θ(t + 1).
    pub fn step(&mut self, t: u32) {
        let (model, pending) = (self.model, self.pending.take());
        let (term, ()) = rayon::join(
            || pending.map(|headings| model.fitness_term(&headings)),
            || self.robots_step(t),
        );
        // The terms are added in step order, as if each came at once.
        if let Some(term) = term {
            self.fitness_sum += term;
        }
        // The fitness reads the second half of the trial.
        if t >= self.model.steps() / 2 {
            self.pending = Some(self.headings.clone());
        }
    }

    /// Phases A and B of step `t`.
    fn robots_step(&mut self, t: u32) {
        let n = self.headings.len();
        let task = TASK_BLOCKS * LANES;
        // A. Who emits was set by the last step's outputs; each robot draws its slot.
        let (simd, keys) = (self.simd, &self.keys);
        self.signals[..n]
            .par_chunks_mut(task)
            .zip(self.motor_draws.par_chunks_mut(task))
            .zip(self.blocks.par_chunks(TASK_BLOCKS))
            .enumerate()
            .for_each(|(k, ((signals, motor_draws), blocks))| {
                emit(simd, keys, t, k * TASK_BLOCKS, blocks, signals, motor_draws)
            });
        // B. Each robot hears the published signals, then the network, then the wheels.
        let shared = Shared {
            model: self.model,
            earshot: &self.earshot,
            network: &self.network,
            keys,
            t,
            signals: &self.signals,
            motor_draws: &self.motor_draws,
        };
        self.blocks
            .par_chunks_mut(TASK_BLOCKS)
            .zip(self.headings.par_chunks_mut(task))
            .enumerate()
            .for_each(|(k, (blocks, headings))| {
                act(simd, &shared, k * TASK_BLOCKS, blocks, headings)
            });
    }

    /// θ(t) before step t, θ(T) at the end.
    pub fn headings(&self) -> &[f32] {
        &self.headings
    }

    /// The robots that heard a signal at the last step.
    pub fn receptions(&self) -> u64 {
        let n = self.headings.len();
        let heard = |(b, block): (usize, &RobotLanes)| {
            (0..LANES)
                .filter(|&l| b * LANES + l < n && block.sensors.0[l] != 0)
                .count() as u64
        };
        self.blocks.iter().enumerate().map(heard).sum()
    }

    /// F_e: the mean of the step terms over the second half.
    pub fn fitness(&self) -> f32 {
        let sum = match &self.pending {
            Some(headings) => self.fitness_sum + self.model.fitness_term(headings),
            None => self.fitness_sum,
        };
        sum / (self.model.steps() / 2) as f32
    }
}

/// Phase A for the blocks from `first_block` on: each robot's packed
/// signal and motor draw (`signals` and `motor_draws` start at the block's
/// first robot and end at the last robot).
#[inline(always)]
fn emit_inline(
    keys: &KeyLanes,
    t: u32,
    first_block: usize,
    blocks: &[RobotLanes],
    signals: &mut [u32],
    motor_draws: &mut [u32],
) {
    for (b, block) in blocks.iter().enumerate() {
        let first = (first_block + b) * LANES;
        let [x, y, _, _] = robot_draws(keys, t, U32s(each(|l| (first + l) as u32)));
        for l in 0..LANES.min(signals.len() - b * LANES) {
            signals[b * LANES + l] =
                signal(block.emitting.0[l], block.message_out.0[l], slot(y.0[l]));
            motor_draws[b * LANES + l] = x.0[l];
        }
    }
}

/// Phase B for the blocks from `first_block` on; `headings` starts at the
/// blocks' first robot and ends at the last robot.
#[inline(always)]
fn act_inline(
    shared: &Shared,
    first_block: usize,
    blocks: &mut [RobotLanes],
    headings: &mut [f32],
) {
    let params = &shared.model.params;
    let mut scratch = vec![Candidate::default(); shared.earshot.longest];
    for (b, block) in blocks.iter_mut().enumerate() {
        let first = (first_block + b) * LANES;
        receive_block(
            params,
            shared.earshot,
            shared.keys,
            shared.t,
            first_block + b,
            shared.signals,
            block,
            &mut scratch,
        );
        ctrnn::update(params, shared.network, block);
        // A last block short of LANES robots turns its empty lanes too
        // (they never emit and nobody reads them), with draw 0.
        let x = U32s(each(|l| {
            shared.motor_draws.get(first + l).copied().unwrap_or(0)
        }));
        block.heading = turn(params, block.heading, block.command, x);
        let robots = LANES.min(headings.len() - b * LANES);
        headings[b * LANES..][..robots].copy_from_slice(&block.heading.0[..robots]);
    }
}

with_simd!(fn emit = emit_inline(
    keys: &KeyLanes,
    t: u32,
    first_block: usize,
    blocks: &[RobotLanes],
    signals: &mut [u32],
    motor_draws: &mut [u32]
));
with_simd!(fn act = act_inline(
    shared: &Shared,
    first_block: usize,
    blocks: &mut [RobotLanes],
    headings: &mut [f32]
));

/// A whole trial of one group on the current thread pool; its F_e.
pub fn run_swarm(simd: Simd, model: &Model, network: &Network, key: TrialKey) -> f32 {
    let mut trial = SwarmTrial::new(simd, model, network, key);
    for t in 0..model.steps() {
        trial.step(t);
    }
    trial.fitness()
}
