//! SPEC §5 for one large group on every core and lane (the swarm mapping):
//! lane l of block b holds the robot at place LANES·b + l (robots take
//! places by earshot size, `BlockEarshot`), and threads take runs of blocks.
//! What each robot sends at step t is published before any robot hears
//! it: each robot receives from the signals of step t, updates its network
//! and turns, then publishes its signal of step t + 1 in a second buffer,
//! so that no robot reads what another writes in the same pass. The
//! fitness term then reads every heading. Per robot the arithmetic is that
//! of `TrialLanes` (lanes over groups) in the same order, so the two
//! mappings give the same bits (tests/suite/swarm.rs).

pub mod drive;
mod earshot;

use rayon::prelude::*;

use super::channel::{self, Candidate};
use super::ctrnn::{self, NetworkLanes};
use super::kinematics::turn;
use super::lanes::{each, with_simd, Simd, U32s, LANES};
use super::random::{robot_draws, KeyLanes};
use super::robot::RobotLanes;
use super::GroupTrial;
use crate::model::random::{initial_heading, slot};
use crate::model::{Model, Network, TrialKey};
use earshot::{signal, BlockEarshot, BlockSenders, Broadcast};

/// Blocks of LANES robots per parallel task: enough work to outweigh a
/// task's cost at every N the mapping is used for.
pub(crate) const TASK_BLOCKS: usize = 16;

/// What a trial reads and never changes.
struct Fixed<'m> {
    simd: Simd,
    model: &'m Model,
    earshot: BlockEarshot,
    network: NetworkLanes,
    keys: KeyLanes,
}

/// The robots by place, and what they send.
struct Robots {
    blocks: Vec<RobotLanes>,
    /// Each place's packed `signal` at even steps and at odd steps, then
    /// robot N's (silent).
    signals: [Vec<u32>; 2],
    /// Each place's heading as it sends at even steps and at odd steps
    /// (for heading messages), then robot N's.
    sent_headings: [Vec<f32>; 2],
    /// Each place's motor draw at the coming step.
    motor_draws: Vec<u32>,
    /// The headings of places 0..N.
    headings: Vec<f32>,
}

pub struct SwarmTrial<'m> {
    fixed: Fixed<'m>,
    robots: Robots,
    /// θ(t + 1) of the last step by place, while its fitness term is still
    /// to be added: each term is computed during the next step (it reads
    /// only a copy of the headings), so the whole-group metric of one step
    /// and the robots of the next share the cores.
    pending: Option<Vec<f32>>,
    fitness_sum: f32,
}

impl<'m> SwarmTrial<'m> {
    pub fn new(simd: Simd, model: &'m Model, network: &Network, key: TrialKey) -> Self {
        let n = model.params.robots as usize;
        let earshot = BlockEarshot::new(&model.geometry);
        let blocks: Vec<RobotLanes> = earshot
            .robots
            .iter()
            .map(|robots| {
                let at = |r: u32, f: fn(glam::DVec2) -> f64| {
                    model
                        .geometry
                        .positions
                        .get(r as usize)
                        .map_or(0.0, |&p| f(p) as f32)
                };
                RobotLanes::at_start(
                    robots.map_f32(|r| initial_heading(key, r)),
                    robots.map_f32(|r| at(r, |p| p.x)),
                    robots.map_f32(|r| at(r, |p| p.y)),
                )
            })
            .collect();
        let places = blocks.len() * LANES;
        let headings = blocks.iter().flat_map(|b| b.heading.0).take(n).collect();
        let (mut signals, mut motor_draws) = (vec![0; places + 1], vec![0; places]);
        let mut sent_headings = vec![0.0; places + 1];
        let keys = KeyLanes {
            seed: U32s::splat(key.seed),
            trial: U32s::splat(key.trial),
        };
        // Step 0's signals (all silent) and draws.
        let out = Published {
            headings: &mut [],
            signals: &mut signals,
            sent_headings: &mut sent_headings,
            motor_draws: &mut motor_draws,
        };
        emit(simd, &keys, 0, &blocks, &earshot.robots, out);
        SwarmTrial {
            fixed: Fixed {
                simd,
                model,
                earshot,
                network: NetworkLanes::new(&[network; LANES]),
                keys,
            },
            robots: Robots {
                blocks,
                signals: [signals, vec![0; places + 1]],
                sent_headings: [sent_headings, vec![0.0; places + 1]],
                motor_draws,
                headings,
            },
            pending: None,
            fitness_sum: 0.0,
        }
    }
}

impl GroupTrial for SwarmTrial<'_> {
    /// Step `t` of SPEC §5; the headings afterwards are θ(t + 1).
    fn step(&mut self, t: u32) {
        let (fixed, robots, pending) = (&self.fixed, &mut self.robots, self.pending.take());
        let (term, ()) = rayon::join(
            || pending.map(|headings| fixed.term(&headings)),
            || robots.step(fixed, t),
        );
        // The terms are added in step order, as if each came at once.
        if let Some(term) = term {
            self.fitness_sum += term;
        }
        // The fitness reads the second half of the trial.
        if t >= fixed.model.steps() / 2 {
            self.pending = Some(self.robots.headings.clone());
        }
    }

    fn step_robots(&mut self, t: u32) {
        self.robots.step(&self.fixed, t);
    }

    /// By place (the earshot's order of the blocks' lanes).
    fn sending(&self) -> Vec<u32> {
        let sent = |b: &RobotLanes| each::<u32, LANES>(|l| b.sending(l));
        self.robots.blocks.iter().flat_map(sent).collect()
    }

    fn robots(&self) -> usize {
        self.robots.headings.len()
    }

    /// In robot order, as `TrialLanes` records them, from the blocks'
    /// lanes by place.
    fn each_robot(&self, f: &mut dyn FnMut(usize, usize, &RobotLanes, usize)) {
        let n = self.robots();
        let blocks = self.robots.blocks.iter().zip(&self.fixed.earshot.robots);
        for (b, (block, robots)) in blocks.enumerate() {
            for (l, &r) in robots.0.iter().enumerate() {
                if (r as usize) < n {
                    f(r as usize, b * LANES + l, block, l);
                }
            }
        }
    }

    /// F_e: the mean of the step terms over the second half.
    fn fitness(&self) -> f32 {
        let fixed = &self.fixed;
        let sum = match &self.pending {
            Some(headings) => self.fitness_sum + fixed.term(headings),
            None => self.fitness_sum,
        };
        sum / (fixed.model.steps() / 2) as f32
    }
}

impl Fixed<'_> {
    /// The fitness term of headings by place.
    fn term(&self, headings: &[f32]) -> f32 {
        if self.model.term_reads_a_set() {
            return self.model.heading_term(headings);
        }
        self.model.heading_term(&self.earshot.by_robot(headings))
    }
}

impl Robots {
    /// Step `t`: each block hears, thinks, turns and publishes.
    fn step(&mut self, fixed: &Fixed, t: u32) {
        let task = TASK_BLOCKS * LANES;
        let [even, odd] = &mut self.signals;
        let [even_headings, odd_headings] = &mut self.sent_headings;
        let (heard, next, heard_headings, next_headings) = if t.is_multiple_of(2) {
            (even, odd, even_headings, odd_headings)
        } else {
            (odd, even, odd_headings, even_headings)
        };
        let shared = Shared {
            fixed,
            t,
            sent: Broadcast {
                signals: heard,
                headings: heard_headings,
            },
        };
        let places = self.motor_draws.len();
        self.blocks
            .par_chunks_mut(TASK_BLOCKS)
            .zip(self.headings.par_chunks_mut(task))
            .zip(next[..places].par_chunks_mut(task))
            .zip(next_headings[..places].par_chunks_mut(task))
            .zip(self.motor_draws.par_chunks_mut(task))
            .enumerate()
            .for_each(|(k, ((((blocks, headings), next), sent), motor_draws))| {
                let out = Published {
                    headings,
                    signals: next,
                    sent_headings: sent,
                    motor_draws,
                };
                act(fixed.simd, &shared, k * TASK_BLOCKS, blocks, out)
            });
    }
}

/// What every robot of a step reads.
struct Shared<'a> {
    fixed: &'a Fixed<'a>,
    t: u32,
    /// What each place sends at step t, then robot N (silent).
    sent: Broadcast<'a>,
}

/// What a run of blocks writes at a step: its robots' headings after it
/// (the last run's end at robot N), and their signals, the headings they send
/// and motor draws for the next step (`motor_draws` holds this step's until then).
struct Published<'a> {
    headings: &'a mut [f32],
    signals: &'a mut [u32],
    sent_headings: &'a mut [f32],
    motor_draws: &'a mut [u32],
}

impl Published<'_> {
    /// The signals, sent headings and motor draws of step `t` for one
    /// block, whose lanes hold `robots`, in its LANES places from `place`.
    #[inline(always)]
    fn publish(&mut self, keys: &KeyLanes, t: u32, block: &RobotLanes, robots: U32s, place: usize) {
        let [x, y, _, _] = robot_draws(keys, t, robots);
        let sent = U32s(each(|l| {
            signal(block.emitting.0[l], block.message_out.0[l], slot(y.0[l]))
        }));
        self.signals[place..][..LANES].copy_from_slice(&sent.0);
        self.sent_headings[place..][..LANES].copy_from_slice(&block.heading.0);
        self.motor_draws[place..][..LANES].copy_from_slice(&x.0);
    }
}

/// `publish` for every block.
#[inline(always)]
fn emit_inline(
    keys: &KeyLanes,
    t: u32,
    blocks: &[RobotLanes],
    robots: &[U32s],
    mut out: Published,
) {
    for (b, (block, &robots)) in blocks.iter().zip(robots).enumerate() {
        out.publish(keys, t, block, robots, b * LANES);
    }
}

/// Step `shared.t` for the blocks from `first_block` on.
#[inline(always)]
fn act_inline(shared: &Shared, first_block: usize, blocks: &mut [RobotLanes], mut out: Published) {
    let (fixed, params, t) = (shared.fixed, &shared.fixed.model.params, shared.t);
    let mut scratch = vec![Candidate::default(); fixed.earshot.longest];
    for (b, block) in blocks.iter_mut().enumerate() {
        let places = b * LANES..(b + 1) * LANES;
        let block_index = first_block + b;
        let mut senders = BlockSenders {
            earshot: &fixed.earshot,
            block: block_index,
            sent: shared.sent,
        };
        let at = channel::Receivers {
            keys: &fixed.keys,
            t,
            robots: fixed.earshot.robots[block_index],
            slots: senders.my_slot(),
            me: block,
        };
        let heard = channel::receive_any(params, &at, &mut senders, &mut scratch);
        heard.write(params, block);
        ctrnn::update(params, &fixed.network, block);
        // A last block short of LANES robots runs its empty lanes too
        // (nobody hears them, and their headings are not kept).
        let x = U32s(each(|l| out.motor_draws[places.start + l]));
        block.heading = turn(params, block.heading, block.command, x);
        let robots = LANES.min(out.headings.len() - places.start);
        out.headings[places.start..][..robots].copy_from_slice(&block.heading.0[..robots]);
        let robots = fixed.earshot.robots[block_index];
        out.publish(&fixed.keys, t + 1, block, robots, places.start);
    }
}

with_simd!(fn emit = emit_inline(
    keys: &KeyLanes,
    t: u32,
    blocks: &[RobotLanes],
    robots: &[U32s],
    out: Published
));
with_simd!(fn act = act_inline(
    shared: &Shared,
    first_block: usize,
    blocks: &mut [RobotLanes],
    out: Published
));
