//! SPEC §10 for one large group (the swarm mapping under drive): lane l of
//! block b is robot LANES·b + l, threads take runs of blocks. Each robot
//! keeps a list of the robots near it (`Lists`), built from neighbour
//! cells (`model::motion::Cells`, a counting sort) with a skin and reused
//! until some robot has moved half of it, nearest first; each step reads
//! the channel, then (once every proposal is known) the collisions, then
//! K on the new centres from these lists. A robot-step costs O(its
//! neighbours). The per-lane arithmetic is src/cpu/drive.rs's and the one
//! channel's, as in lanes over groups, so the same bits
//! (tests/suite/drive.rs).

use rayon::prelude::*;

use super::TASK_BLOCKS;
use crate::cpu::channel::{self, Candidate};
use crate::cpu::ctrnn::{self, NetworkLanes};
use crate::cpu::drive::{self, Entry, Near, Nearby, Seen};
use crate::cpu::lanes::{each, with_simd, F32s, Mask, Simd, U32s, LANES};
use crate::cpu::random::{robot_draws, KeyLanes};
use crate::cpu::robot::RobotLanes;
use crate::cpu::GroupTrial;
use crate::model::motion::{self, Cells, Point};
use crate::model::params::{MEASURE_FLOCK, MEASURE_FLOCK_CLUSTER};
use crate::model::random::{initial_heading, slot};
use crate::model::{Model, Network, Params, TrialKey};

/// What every robot sends and where it stands at the step's start, by
/// index, and (once known) its proposal.
struct Snapshot {
    centres: Vec<Point>,
    /// How far robots can have closed in since the lists were built.
    drift: Drift,
    sent: Vec<Sent>,
    proposals: Vec<Point>,
}

/// What a robot sends at a step and from where, in one load: its centre,
/// its heading, and `emitting | slot << 1 | message << 8`.
#[derive(Clone, Copy)]
struct Sent {
    at: Point,
    heading: f32,
    signal: u32,
}

impl Snapshot {
    fn empty() -> Snapshot {
        Snapshot {
            centres: vec![],
            drift: Drift { metres: 0.0 },
            sent: vec![],
            proposals: vec![],
        }
    }
}

impl Sent {
    /// What a lane past its list reads: `Entry::far()`'s values.
    const FAR: Sent = Sent {
        at: Point {
            x: f32::INFINITY,
            y: f32::INFINITY,
        },
        heading: 0.0,
        signal: 0,
    };

    fn new(at: Point, emitting: bool, slot: u32, message: u32, heading: f32) -> Sent {
        Sent {
            at,
            heading,
            signal: u32::from(emitting) | slot << 1 | message << 8,
        }
    }
    fn slot(self) -> u32 {
        Sent::slot_of(self.signal)
    }
    fn slot_of(signal: u32) -> u32 {
        (signal >> 1) & 0x7f
    }
    fn message_of(signal: u32) -> u32 {
        signal >> 8
    }
}

pub struct DriveSwarm<'m> {
    simd: Simd,
    model: &'m Model,
    network: NetworkLanes,
    keys: KeyLanes,
    n: usize,
    blocks: Vec<RobotLanes>,
    cells: Cells,
    /// The centres when the lists were last built.
    built_at: Vec<Point>,
    snapshot: Snapshot,
    /// Each block's lists of the robots near its lanes, built every few steps
    /// and read by the channel, the collisions and K.
    lists: Vec<Lists>,
    motor_draws: Vec<U32s>,
    half: Vec<Point>,
    fitness_sum: f32,
}

/// Each lane's other robots within `motion::list_reach_m` of its centre
/// when the lists were built, nearest first then by (D, robot), D =
/// |c_j − c_i| in f32: row e holds every lane's e-th (`Row`), so that an
/// entry's robots and distances load as vectors. While no robot has moved
/// more than half the skin since, a robot's distance now is at least
/// `Drift::closest(D)`, which keeps the order: the channel stops at the
/// first row past its reach in every lane by it. Of the rows, `longest`
/// can hold robots within `cell_m` (the reach of every stage: a sender
/// and its occluders, a blocker, a neighbour after the move;
/// `Params::new`), `hearing` within `motion::hearing_reach2` and
/// `blockers` within `motion::blocker_reach2`: the prefixes K, the
/// channel and the collisions read.
#[derive(Clone, Default)]
struct Lists {
    rows: Vec<Row>,
    longest: usize,
    hearing: usize,
    blockers: usize,
}

/// Entry e of every lane's list: its robot and D, or (past the lane's
/// list) u32::MAX and ∞.
#[derive(Clone, Copy)]
struct Row {
    index: U32s,
    built: F32s,
}

/// The squared reaches of `Lists`.
struct Reaches {
    built2: f32,
    cell2: f32,
    hearing2: f32,
    blocker2: f32,
}

impl Reaches {
    fn new(params: &Params) -> Reaches {
        Reaches {
            built2: motion::list_reach_m(params).powi(2),
            cell2: params.cell_m * params.cell_m,
            hearing2: motion::hearing_reach2(params),
            blocker2: motion::blocker_reach2(params),
        }
    }
}

/// (D's bits, robot): keys that sort as the pairs (D ≥ 0, index) do.
fn key(d: f32, j: u32) -> u64 {
    u64::from(d.to_bits()) << 32 | u64::from(j)
}

fn key_distance(key: u64) -> f32 {
    f32::from_bits((key >> 32) as u32)
}

/// Slack on the bounds of `Drift`, relative: far above the few ulps of
/// f32 rounding in a distance and in the bound itself.
const DRIFT_SLACK: f32 = 1e-4;

/// How far two robots can have closed in since the lists were built:
/// twice the farthest any one has moved, with slack.
#[derive(Clone, Copy)]
struct Drift {
    metres: f32,
}

impl Drift {
    fn new(farthest_m: f64, cell_m: f32) -> Drift {
        let slack = f64::from(DRIFT_SLACK);
        Drift {
            metres: (2.0 * farthest_m * (1.0 + slack) + slack * 1e-2 * f64::from(cell_m)) as f32,
        }
    }

    /// Lower bounds of d2s now, from the distances D at the build.
    #[inline(always)]
    fn closest2(self, d: F32s) -> F32s {
        let closest = d.map(|d| (d * (1.0 - DRIFT_SLACK) - self.metres).max(0.0));
        closest * closest
    }

    /// The D at or below which a robot can be within `reach2` now.
    fn limit(self, reach2: f32) -> f32 {
        let d =
            (f64::from(reach2).sqrt() + f64::from(self.metres)) / (1.0 - f64::from(DRIFT_SLACK));
        d as f32
    }
}

impl Lists {
    /// Lists every lane's robots of the cells within the lists' reach,
    /// nearest first; `sorted` holds each lane's keys (D's bits, robot)
    /// on the way.
    #[inline(always)]
    fn build(
        &mut self,
        cells: &Cells,
        centres: &[Point],
        block: usize,
        reach: &Reaches,
        sorted: &mut [Vec<u64>; LANES],
    ) {
        for (l, list) in sorted.iter_mut().enumerate() {
            list.clear();
            let me = block * LANES + l;
            let Some(&at) = centres.get(me) else {
                continue;
            };
            // Every robot of the cells is written, and kept where it is
            // within reach and not the lane's own (no stage reads a robot
            // as its own neighbour): no branch on the distance.
            let mut kept = 0;
            for (robots, points) in cells.around_buckets(at) {
                list.resize(kept + robots.len(), 0);
                for (&j, &p) in robots.iter().zip(points) {
                    let d2 = motion::distance2(at, p);
                    list[kept] = key(d2.sqrt(), j);
                    kept += usize::from((d2 < reach.built2) & (j != me as u32));
                }
            }
            list.truncate(kept);
            list.sort_unstable();
        }
        let rows = sorted.iter().map(Vec::len).max().unwrap_or(0);
        self.rows.clear();
        self.rows.extend((0..rows).map(|e| {
            let entry = |l: usize| sorted[l].get(e).copied();
            Row {
                index: U32s(each(|l| entry(l).map_or(u32::MAX, |k| k as u32))),
                built: F32s(each(|l| entry(l).map_or(f32::INFINITY, key_distance))),
            }
        }));
    }

    /// Counts the prefixes after `drift`: every lane's D is in order, so
    /// the rows with some lane within a limit come first.
    fn count(&mut self, reach: &Reaches, drift: Drift) {
        let within = |reach2: f32| {
            let limit = F32s::splat(drift.limit(reach2));
            self.rows.partition_point(|row| row.built.le(limit).any())
        };
        self.longest = within(reach.cell2);
        self.hearing = within(reach.hearing2);
        self.blockers = within(reach.blocker2);
    }
}

/// A prefix of a block's rows as `Near` entries, `read(entry, lane,
/// robot)` filling in what a stage needs of each lane's robot.
struct CellLanes<'a, R> {
    rows: &'a [Row],
    drift: Drift,
    read: R,
}

impl<R: Fn(&mut Entry, usize, usize)> Near for CellLanes<'_, R> {
    const NEAREST_FIRST: bool = true;
    fn entries(&self) -> usize {
        self.rows.len()
    }

    #[inline(always)]
    fn entry(&self, e: usize) -> Entry {
        let row = self.rows[e];
        let mut entry = Entry::far();
        entry.index = row.index;
        entry.closest2 = self.drift.closest2(row.built);
        for (l, &j) in row.index.0.iter().enumerate() {
            if j != u32::MAX {
                (self.read)(&mut entry, l, j as usize);
            }
        }
        entry
    }
}

/// The senders of a block's hearing prefix, as they send at the step's
/// start: each entry built in registers from its lanes' `Sent`s (past a
/// lane's list, `Sent::FAR`), where `CellLanes` writes it lane by lane.
struct SenderRows<'a> {
    rows: &'a [Row],
    drift: Drift,
    sent: &'a [Sent],
}

impl Near for SenderRows<'_> {
    const NEAREST_FIRST: bool = true;
    fn entries(&self) -> usize {
        self.rows.len()
    }

    #[inline(always)]
    fn entry(&self, e: usize) -> Entry {
        let row = self.rows[e];
        let mut sent = [&Sent::FAR; LANES];
        for (sent, &j) in sent.iter_mut().zip(&row.index.0) {
            *sent = self.sent.get(j as usize).unwrap_or(&Sent::FAR);
        }
        let signal = U32s(each(|l| sent[l].signal));
        Entry {
            index: row.index,
            closest2: self.drift.closest2(row.built),
            x: F32s(each(|l| sent[l].at.x)),
            y: F32s(each(|l| sent[l].at.y)),
            emitting: signal.bit(0),
            slot: signal.map(Sent::slot_of),
            message: signal.map(Sent::message_of),
            heading: F32s(each(|l| sent[l].heading)),
            ..Entry::far()
        }
    }
}

fn senders<'a>(lists: &'a Lists, s: &'a Snapshot) -> SenderRows<'a> {
    SenderRows {
        rows: &lists.rows[..lists.hearing],
        drift: s.drift,
        sent: &s.sent,
    }
}

/// The robots of a block's lists, standing at `centres`: the step's start
/// (proximity), or the centres after it (K).
fn standing<'a>(
    lists: &'a Lists,
    drift: Drift,
    centres: &'a [Point],
) -> CellLanes<'a, impl Fn(&mut Entry, usize, usize) + 'a> {
    CellLanes {
        rows: &lists.rows[..lists.longest],
        drift,
        read: |entry: &mut Entry, l: usize, j: usize| {
            (entry.x.0[l], entry.y.0[l]) = (centres[j].x, centres[j].y);
        },
    }
}

/// The robots of a block's blocker prefix, at the step's start and at
/// their proposals.
fn blockers<'a>(
    lists: &'a Lists,
    s: &'a Snapshot,
) -> CellLanes<'a, impl Fn(&mut Entry, usize, usize) + 'a> {
    CellLanes {
        rows: &lists.rows[..lists.blockers],
        drift: s.drift,
        read: |entry: &mut Entry, l: usize, j: usize| {
            let (at, proposal) = (s.centres[j], s.proposals[j]);
            (entry.x.0[l], entry.y.0[l]) = (at.x, at.y);
            (entry.proposal_x.0[l], entry.proposal_y.0[l]) = (proposal.x, proposal.y);
        },
    }
}

impl<'m> DriveSwarm<'m> {
    pub fn new(simd: Simd, model: &'m Model, network: &Network, key: TrialKey) -> Self {
        let n = model.params.robots as usize;
        let centres = model.start_centres();
        let blocks = (0..n.div_ceil(LANES))
            .map(|b| {
                // Lanes past the last robot stand far away and never emit.
                let at = |l: usize| centres.get(b * LANES + l).copied();
                RobotLanes::at_start(
                    F32s(each(|l| initial_heading(key, (b * LANES + l) as u32))),
                    F32s(each(|l| at(l).map_or(f32::INFINITY, |p| p.x))),
                    F32s(each(|l| at(l).map_or(f32::INFINITY, |p| p.y))),
                )
            })
            .collect();
        DriveSwarm {
            simd,
            model,
            network: NetworkLanes::new(&[network; LANES]),
            keys: KeyLanes {
                seed: U32s::splat(key.seed),
                trial: U32s::splat(key.trial),
            },
            n,
            blocks,
            cells: Cells::sized(n as u32, motion::list_reach_m(&model.params)),
            built_at: vec![],
            snapshot: Snapshot::empty(),
            lists: vec![Lists::default(); n.div_ceil(LANES)],
            motor_draws: vec![],
            half: vec![],
            fitness_sum: 0.0,
        }
    }

    /// The centres, in robot order.
    pub fn centres(&self) -> Vec<Point> {
        let point = |b: &RobotLanes| {
            each::<Point, LANES>(|l| Point {
                x: b.x.0[l],
                y: b.y.0[l],
            })
        };
        self.blocks.iter().flat_map(point).take(self.n).collect()
    }

    fn headings(&self) -> Vec<f32> {
        self.blocks
            .iter()
            .flat_map(|b| b.heading.0)
            .take(self.n)
            .collect()
    }

    /// How far robots at `centres` can have closed in since the lists
    /// were built, or None where the lists must be built afresh: at the
    /// start, and once a robot has moved 0.4995 of the skin from where it
    /// stood then (below that, two robots closed in by under the skin and
    /// the lists still hold every robot within `cell_m`; the 0.1 % spare
    /// is far above f32's rounding).
    fn drift_since_built(&self, centres: &[Point]) -> Option<Drift> {
        let params = &self.model.params;
        if self.built_at.is_empty() {
            return None;
        }
        let moved2 = |(a, b): (&Point, &Point)| {
            (f64::from(a.x) - f64::from(b.x)).powi(2) + (f64::from(a.y) - f64::from(b.y)).powi(2)
        };
        let farthest = centres
            .iter()
            .zip(&self.built_at)
            .map(moved2)
            .fold(0.0, f64::max)
            .sqrt();
        (farthest < 0.4995 * f64::from(motion::list_skin_m(params)))
            .then(|| Drift::new(farthest, params.cell_m))
    }

    /// Step `t` (SPEC §10), robots only.
    fn move_robots(&mut self, t: u32) {
        let (simd, params, n) = (self.simd, &self.model.params, self.n);
        // What every robot sends and where it stands, before anyone moves.
        let centres = self.centres();
        let drift = self.drift_since_built(&centres);
        let rebuild = drift.is_none();
        if rebuild {
            self.cells.fill(&centres);
            self.built_at.clone_from(&centres);
        }
        let mut s = std::mem::replace(&mut self.snapshot, Snapshot::empty());
        s.sent.clear();
        s.proposals.clear();
        self.motor_draws.clear();
        for (b, block) in self.blocks.iter().enumerate() {
            let [x, y, _, _] = robot_draws(&self.keys, t, robots(b));
            self.motor_draws.push(x);
            s.sent.extend((0..LANES).map(|l| {
                let (message, heading) = (block.message_out.0[l], block.heading.0[l]);
                let at = Point {
                    x: block.x.0[l],
                    y: block.y.0[l],
                };
                Sent::new(at, block.emitting.0[l], slot(y.0[l]), message, heading)
            }));
        }
        s.centres = centres;
        s.drift = drift.unwrap_or(Drift::new(0.0, params.cell_m));
        let (cells, reach) = (rebuild.then_some(&self.cells), Reaches::new(params));
        self.lists
            .par_chunks_mut(TASK_BLOCKS)
            .enumerate()
            .for_each(|(k, lists)| {
                fill(
                    simd,
                    cells,
                    &s.centres,
                    k * TASK_BLOCKS,
                    lists,
                    &reach,
                    s.drift,
                )
            });
        // Channel, network, proposals.
        let step = Step {
            params,
            keys: &self.keys,
            network: &self.network,
            snapshot: &s,
            t,
        };
        let proposals: Vec<(F32s, F32s)> = self
            .blocks
            .par_chunks_mut(TASK_BLOCKS)
            .zip(self.motor_draws.par_chunks(TASK_BLOCKS))
            .zip(self.lists.par_chunks(TASK_BLOCKS))
            .enumerate()
            .flat_map_iter(|(k, ((blocks, draws), lists))| {
                think(simd, &step, k * TASK_BLOCKS, blocks, draws, lists)
            })
            .collect();
        s.proposals = proposals
            .iter()
            .flat_map(|(x, y)| {
                each::<Point, LANES>(|l| Point {
                    x: x.0[l],
                    y: y.0[l],
                })
            })
            .take(n)
            .collect();
        // Collisions against the centres and proposals of the step's start,
        // of the robots close enough to block.
        let snapshot = &s;
        self.blocks
            .par_chunks_mut(TASK_BLOCKS)
            .zip(proposals.par_chunks(TASK_BLOCKS))
            .zip(self.lists.par_chunks(TASK_BLOCKS))
            .enumerate()
            .for_each(|(k, ((blocks, proposals), lists))| {
                let first = k * TASK_BLOCKS;
                settle(simd, params, snapshot, first, blocks, proposals, lists)
            });
        self.snapshot = s;
    }

    /// K on the current centres, through the lists of the step's start
    /// (a robot within range after the step was within range + 2V before).
    fn not_alone(&self) -> f32 {
        let centres = self.centres();
        let (params, n, snapshot) = (&self.model.params, self.n, &self.snapshot);
        let count: usize = self
            .blocks
            .par_chunks(TASK_BLOCKS)
            .zip(self.lists.par_chunks(TASK_BLOCKS))
            .enumerate()
            .map(|(k, (blocks, lists))| {
                let near = Neighbours {
                    snapshot,
                    centres: &centres,
                };
                not_alone(self.simd, params, &near, n, k * TASK_BLOCKS, blocks, lists)
            })
            .sum();
        motion::share_not_alone(n, count)
    }
}

/// What every block reads at a step.
struct Step<'a> {
    params: &'a Params,
    keys: &'a KeyLanes,
    network: &'a NetworkLanes,
    snapshot: &'a Snapshot,
    t: u32,
}

/// The robots of K's lists, at the centres after the step.
struct Neighbours<'a> {
    snapshot: &'a Snapshot,
    centres: &'a [Point],
}

fn robots(b: usize) -> U32s {
    U32s(each(|l| (b * LANES + l) as u32))
}

/// Each block's lists, the blocks from `first_block` on: built afresh
/// from `cells` where given, and their prefixes counted after `drift`.
#[inline(always)]
fn fill_inline(
    cells: Option<&Cells>,
    centres: &[Point],
    first_block: usize,
    lists: &mut [Lists],
    reach: &Reaches,
    drift: Drift,
) {
    let mut sorted: [Vec<u64>; LANES] = Default::default();
    for (b, lists) in lists.iter_mut().enumerate() {
        if let Some(cells) = cells {
            lists.build(cells, centres, first_block + b, reach, &mut sorted);
        }
        lists.count(reach, drift);
    }
}

/// The channel, the network and the proposals of the blocks from
/// `first_block` on, their motor draws `draws`.
#[inline(always)]
fn think_inline(
    step: &Step,
    first_block: usize,
    blocks: &mut [RobotLanes],
    draws: &[U32s],
    lists: &[Lists],
) -> Vec<(F32s, F32s)> {
    let (params, snapshot) = (step.params, step.snapshot);
    let longest = lists.iter().map(|l| l.hearing).max().unwrap_or(0);
    let mut seen = vec![Seen::default(); longest];
    let mut scratch = vec![Candidate::default(); longest];
    let mut out = Vec::with_capacity(blocks.len());
    for (i, ((block, &x), lists)) in blocks.iter_mut().zip(draws).zip(lists).enumerate() {
        let b = first_block + i;
        let near = senders(lists, snapshot);
        let my_slot = U32s(each(|l| {
            snapshot.sent.get(b * LANES + l).map_or(0, |s| s.slot())
        }));
        let mut nearby = Nearby::new(params, block, &near, &mut seen);
        let at = channel::Receivers {
            keys: step.keys,
            t: step.t,
            robots: robots(b),
            slots: my_slot,
            me: block,
        };
        let heard = channel::receive_any(params, &at, &mut nearby, &mut scratch);
        if params.proximity_m > 0.0 {
            let all = standing(lists, snapshot.drift, &snapshot.centres);
            block.proximity = drive::proximity(params, step.keys, step.t, robots(b), block, &all);
        }
        heard.write(params, block);
        ctrnn::update(params, step.network, block);
        out.push(drive::propose(params, block, x));
    }
    out
}

/// Settles the blocks from `first_block` on at their `proposals` or
/// where they stood.
#[inline(always)]
fn settle_inline(
    params: &Params,
    snapshot: &Snapshot,
    first_block: usize,
    blocks: &mut [RobotLanes],
    proposals: &[(F32s, F32s)],
    lists: &[Lists],
) {
    for (i, ((block, &(px, py)), lists)) in blocks.iter_mut().zip(proposals).zip(lists).enumerate()
    {
        let b = first_block + i;
        let near = blockers(lists, snapshot);
        let blocked = drive::blocked(params, robots(b), px, py, &near);
        let real = Mask(each(|l| b * LANES + l < snapshot.centres.len()));
        drive::settle(block, px, py, blocked & real);
    }
}

/// How many robots of the blocks from `first_block` on have a neighbour.
#[inline(always)]
fn not_alone_inline(
    params: &Params,
    near: &Neighbours,
    n: usize,
    first_block: usize,
    blocks: &[RobotLanes],
    lists: &[Lists],
) -> usize {
    let mut count = 0;
    for (i, (block, lists)) in blocks.iter().zip(lists).enumerate() {
        let b = first_block + i;
        let cells = standing(lists, near.snapshot.drift, near.centres);
        let found = drive::not_alone(params, robots(b), block.x, block.y, &cells);
        count += (0..LANES)
            .filter(|&l| found.0[l] && b * LANES + l < n)
            .count();
    }
    count
}

with_simd!(fn fill = fill_inline(
    cells: Option<&Cells>,
    centres: &[Point],
    first_block: usize,
    lists: &mut [Lists],
    reach: &Reaches,
    drift: Drift
));
with_simd!(fn think = think_inline(
    step: &Step,
    first_block: usize,
    blocks: &mut [RobotLanes],
    draws: &[U32s],
    lists: &[Lists]
) -> Vec<(F32s, F32s)>);
with_simd!(fn settle = settle_inline(
    params: &Params,
    snapshot: &Snapshot,
    first_block: usize,
    blocks: &mut [RobotLanes],
    proposals: &[(F32s, F32s)],
    lists: &[Lists]
));
with_simd!(fn not_alone = not_alone_inline(
    params: &Params,
    near: &Neighbours,
    n: usize,
    first_block: usize,
    blocks: &[RobotLanes],
    lists: &[Lists]
) -> usize);

impl GroupTrial for DriveSwarm<'_> {
    fn sending(&self) -> Vec<u32> {
        let sent = |b: &RobotLanes| each::<u32, LANES>(|l| b.sending(l));
        self.blocks.iter().flat_map(sent).take(self.n).collect()
    }

    fn robots(&self) -> usize {
        self.n
    }

    fn each_robot(&self, f: &mut dyn FnMut(usize, usize, &RobotLanes, usize)) {
        for r in 0..self.n {
            f(r, r, &self.blocks[r / LANES], r % LANES);
        }
    }

    fn step_robots(&mut self, t: u32) {
        self.move_robots(t);
    }

    fn step(&mut self, t: u32) {
        self.move_robots(t);
        let steps = self.model.steps();
        if t + 1 == steps / 2 {
            self.half = self.centres();
        }
        if t >= steps / 2 {
            let params = &self.model.params;
            let term = match params.fitness_measure {
                MEASURE_FLOCK => Some(self.not_alone()),
                MEASURE_FLOCK_CLUSTER => motion::cluster_step(steps, t)
                    .then(|| motion::largest_cluster(params, &self.centres())),
                _ => Some(self.model.heading_term(&self.headings())),
            };
            if let Some(term) = term {
                self.fitness_sum += term;
            }
        }
    }

    fn fitness(&self) -> f32 {
        self.model
            .fitness_of(self.fitness_sum, &self.half, &self.centres())
    }
}
