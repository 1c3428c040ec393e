//! SPEC §5 for one large group on every core and lane (the swarm mapping):
//! lane l of block b is robot LANES·b + l, and threads take runs of blocks.
//! A step runs in two phases, so that no robot reads what another writes
//! in the same phase: (A) each robot draws its slot and publishes what it
//! sends; (B) each robot receives from the published signals, updates its
//! network and turns. The fitness term then reads every heading. Per robot
//! the arithmetic is that of `TrialLanes` (lanes over groups) in the same
//! order, so the two mappings give the same bits (tests/suite/swarm.rs).

use rayon::prelude::*;

use super::channel::{receive_block, Candidate, Signal};
use super::ctrnn::{self, NetworkLanes};
use super::kinematics::turn;
use super::lanes::{each, F32s, Mask, U32s, LANES};
use super::random::{robot_draws, KeyLanes};
use super::trial::RobotLanes;
use crate::model::genotype::{INTER_NEURONS, OUTPUT_NEURONS};
use crate::model::random::{initial_heading, slot};
use crate::model::{Model, Network, TrialKey};

/// Blocks of LANES robots per parallel task: enough work to outweigh a
/// task's cost at every N the mapping is used for.
const TASK_BLOCKS: usize = 16;

pub struct SwarmTrial<'m> {
    model: &'m Model,
    network: NetworkLanes,
    keys: KeyLanes,
    blocks: Vec<RobotLanes>,
    /// Phase A's output: what each robot sends at this step, and its motor draw.
    signals: Vec<Signal>,
    motor_draws: Vec<u32>,
    headings: Vec<f32>,
    /// The most senders any robot's earshot holds: pass 1's scratch.
    longest_earshot: usize,
    fitness_sum: f32,
}

impl<'m> SwarmTrial<'m> {
    pub fn new(model: &'m Model, network: &Network, key: TrialKey) -> Self {
        let n = model.params.robots as usize;
        let blocks = (0..n.div_ceil(LANES))
            .map(|b| RobotLanes {
                heading: F32s(each(|l| initial_heading(key, (b * LANES + l) as u32))),
                inter: [F32s::splat(0.0); INTER_NEURONS],
                output: [F32s::splat(0.0); OUTPUT_NEURONS],
                emitting: Mask::splat(false),
                message_out: U32s::splat(0),
                message_in: U32s::splat(0),
                sensors: U32s::splat(0),
                senders: U32s::splat(0),
                command: F32s::splat(0.0),
            })
            .collect();
        SwarmTrial {
            model,
            network: NetworkLanes::new(&[network; LANES]),
            keys: KeyLanes {
                seed: U32s::splat(key.seed),
                trial: U32s::splat(key.trial),
            },
            blocks,
            signals: vec![Signal::default(); n],
            motor_draws: vec![0; n],
            headings: vec![0.0; n],
            longest_earshot: (0..n)
                .map(|r| model.geometry.earshot(r).len())
                .max()
                .unwrap_or(0),
            fitness_sum: 0.0,
        }
    }

    /// Step `t` of SPEC §5; the headings afterwards are θ(t + 1).
    pub fn step(&mut self, t: u32) {
        let model = self.model;
        let keys = &self.keys;
        let task = TASK_BLOCKS * LANES;
        // A. Who emits was set by the last step's outputs; each robot draws its slot.
        self.signals
            .par_chunks_mut(task)
            .zip(self.motor_draws.par_chunks_mut(task))
            .zip(self.blocks.par_chunks(TASK_BLOCKS))
            .enumerate()
            .for_each(|(k, ((signals, motor_draws), blocks))| {
                fast(|| {
                    for (b, block) in blocks.iter().enumerate() {
                        let first = (k * TASK_BLOCKS + b) * LANES;
                        let i = U32s(each(|l| (first + l) as u32));
                        let [x, y, _, _] = robot_draws(keys, t, i);
                        for l in 0..LANES {
                            let Some(signal) = signals.get_mut(b * LANES + l) else {
                                break;
                            };
                            *signal = Signal {
                                emitting: block.emitting.0[l],
                                message: block.message_out.0[l],
                                slot: slot(y.0[l]),
                            };
                            motor_draws[b * LANES + l] = x.0[l];
                        }
                    }
                })
            });
        // B. Each robot hears the published signals, then the network, then the wheels.
        let (signals, motor_draws, network) = (&self.signals, &self.motor_draws, &self.network);
        let longest_earshot = self.longest_earshot;
        self.blocks
            .par_chunks_mut(TASK_BLOCKS)
            .zip(self.headings.par_chunks_mut(task))
            .enumerate()
            .for_each(|(k, (blocks, headings))| {
                fast(|| {
                    let mut scratch = vec![Candidate::default(); longest_earshot];
                    for (b, block) in blocks.iter_mut().enumerate() {
                        let first = (k * TASK_BLOCKS + b) * LANES;
                        receive_block(model, keys, t, first, signals, block, &mut scratch);
                        ctrnn::update(network, block);
                        for l in 0..LANES {
                            let Some(heading) = headings.get_mut(b * LANES + l) else {
                                break;
                            };
                            block.heading.0[l] = turn(
                                &model.params,
                                block.heading.0[l],
                                block.command.0[l],
                                motor_draws[first + l],
                            );
                            *heading = block.heading.0[l];
                        }
                    }
                })
            });
        // The fitness reads the second half of the trial.
        if t >= model.steps() / 2 {
            self.fitness_sum += model.fitness_term(&self.headings);
        }
    }

    /// F_e: the mean of the step terms over the second half.
    pub fn fitness(&self) -> f32 {
        self.fitness_sum / (self.model.steps() / 2) as f32
    }
}

/// A whole trial of one group on the current thread pool; its F_e.
pub fn run_swarm(model: &Model, network: &Network, key: TrialKey) -> f32 {
    let mut trial = SwarmTrial::new(model, network, key);
    for t in 0..model.steps() {
        trial.step(t);
    }
    trial.fitness()
}

/// Runs `f` compiled for AVX2 where the CPU has it, as `run_trial` does:
/// no FMA is enabled, so the results are the portable build's bit for bit.
#[inline(always)]
fn fast<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { avx2(f) };
    }
    f()
}
