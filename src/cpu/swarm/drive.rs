//! SPEC §10 for one large group (the swarm mapping under drive): lane l of
//! block b is robot LANES·b + l, threads take runs of blocks. Each step
//! bins the centres into neighbour cells (`model::motion::Cells`, a
//! counting sort), and each robot reads only the robots of its 3 × 3
//! cells: the channel, then (once every proposal is known) the
//! collisions, then K on the new centres. A robot-step costs O(its
//! neighbours). The per-lane arithmetic is src/cpu/drive.rs's, as in lanes
//! over groups, so the same bits (tests/suite/drive.rs).

use rayon::prelude::*;

use super::TASK_BLOCKS;
use crate::cpu::ctrnn::{self, NetworkLanes};
use crate::cpu::drive::{self, Entry, Near, Seen};
use crate::cpu::lanes::{each, F32s, Mask, U32s, LANES};
use crate::cpu::random::{robot_draws, KeyLanes};
use crate::cpu::robot::RobotLanes;
use crate::cpu::GroupTrial;
use crate::model::motion::{self, Cells, Point};
use crate::model::params::MEASURE_FLOCK;
use crate::model::random::{initial_heading, slot};
use crate::model::record::StepRecord;
use crate::model::{Model, Network, TrialKey};

/// What every robot sends and where it stands at the step's start, by
/// index, and (once known) its proposal.
#[derive(Default)]
struct Snapshot {
    centres: Vec<Point>,
    emitting: Vec<bool>,
    slots: Vec<u32>,
    messages: Vec<u32>,
    headings: Vec<f32>,
    proposals: Vec<Point>,
}

pub struct DriveSwarm<'m> {
    model: &'m Model,
    network: NetworkLanes,
    keys: KeyLanes,
    n: usize,
    blocks: Vec<RobotLanes>,
    cells: Cells,
    snapshot: Snapshot,
    /// Each block's lists of the robots near its lanes, built once a step
    /// and read by the channel, the collisions and K.
    lists: Vec<Lists>,
    motor_draws: Vec<U32s>,
    half: Vec<Point>,
    fitness_sum: f32,
}

/// Each lane's robots of the 3 × 3 cells around its centre at the step's
/// start (none for a lane past the last robot), and of those the ones
/// close enough to be heard or to hide a sender (`motion::hearing_reach2`:
/// a third of the 3 × 3 cells' robots, and the channel's cost goes as its
/// square) and the ones close enough to block its move
/// (`motion::blocker_reach2`).
#[derive(Clone, Default)]
struct Lists {
    lanes: [Vec<u32>; LANES],
    longest: usize,
    hearing: [Vec<u32>; LANES],
    longest_hearing: usize,
    blockers: [Vec<u32>; LANES],
    longest_blockers: usize,
}

/// The squared reaches of `Lists`' shorter lists.
struct Reaches {
    hearing2: f32,
    blocker2: f32,
}

impl Lists {
    fn fill(&mut self, cells: &Cells, centres: &[Point], block: usize, reach2: &Reaches) {
        for l in 0..LANES {
            let (list, hearing, blockers) = (
                &mut self.lanes[l],
                &mut self.hearing[l],
                &mut self.blockers[l],
            );
            list.clear();
            hearing.clear();
            blockers.clear();
            if let Some(&at) = centres.get(block * LANES + l) {
                for bucket in cells.around_buckets(at) {
                    list.extend_from_slice(bucket);
                }
                let within = |reach2: f32| {
                    list.iter()
                        .copied()
                        .filter(move |&j| motion::distance2(at, centres[j as usize]) < reach2)
                };
                hearing.extend(within(reach2.hearing2));
                blockers.extend(within(reach2.blocker2));
            }
        }
        let longest = |lists: &[Vec<u32>; LANES]| lists.iter().map(Vec::len).max().unwrap_or(0);
        self.longest = longest(&self.lanes);
        self.longest_hearing = longest(&self.hearing);
        self.longest_blockers = longest(&self.blockers);
    }
}

/// A block's lists (or its blockers) as `Near` entries, the robots
/// standing at `centres`: the step's start, or (for K) the centres after it.
struct CellLanes<'a> {
    lanes: &'a [Vec<u32>; LANES],
    longest: usize,
    snapshot: &'a Snapshot,
    centres: &'a [Point],
}

impl<'a> CellLanes<'a> {
    fn lists(lists: &'a Lists, snapshot: &'a Snapshot, centres: &'a [Point]) -> Self {
        CellLanes {
            lanes: &lists.lanes,
            longest: lists.longest,
            snapshot,
            centres,
        }
    }

    fn hearing(lists: &'a Lists, snapshot: &'a Snapshot) -> Self {
        CellLanes {
            lanes: &lists.hearing,
            longest: lists.longest_hearing,
            snapshot,
            centres: &snapshot.centres,
        }
    }

    fn blockers(lists: &'a Lists, snapshot: &'a Snapshot) -> Self {
        CellLanes {
            lanes: &lists.blockers,
            longest: lists.longest_blockers,
            snapshot,
            centres: &snapshot.centres,
        }
    }
}

impl Near for CellLanes<'_> {
    fn entries(&self) -> usize {
        self.longest
    }

    #[inline(always)]
    fn entry(&self, e: usize) -> Entry {
        let mut entry = Entry::far();
        let s = self.snapshot;
        for l in 0..LANES {
            let Some(&j) = self.lanes[l].get(e) else {
                continue;
            };
            let j_ = j as usize;
            entry.index.0[l] = j;
            entry.x.0[l] = self.centres[j_].x;
            entry.y.0[l] = self.centres[j_].y;
            entry.emitting.0[l] = s.emitting[j_];
            entry.slot.0[l] = s.slots[j_];
            entry.message.0[l] = s.messages[j_];
            entry.heading.0[l] = s.headings[j_];
            if let Some(p) = s.proposals.get(j_) {
                entry.proposal_x.0[l] = p.x;
                entry.proposal_y.0[l] = p.y;
            }
        }
        entry
    }
}

/// A block's entries gathered once, for a stage that visits them many
/// times (the channel's occlusion test walks the list per candidate).
struct Gathered<'a>(&'a [Entry]);

impl Near for Gathered<'_> {
    fn entries(&self) -> usize {
        self.0.len()
    }

    #[inline(always)]
    fn entry(&self, e: usize) -> Entry {
        self.0[e]
    }
}

impl<'m> DriveSwarm<'m> {
    pub fn new(model: &'m Model, network: &Network, key: TrialKey) -> Self {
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
            model,
            network: NetworkLanes::new(&[network; LANES]),
            keys: KeyLanes {
                seed: U32s::splat(key.seed),
                trial: U32s::splat(key.trial),
            },
            n,
            blocks,
            cells: Cells::new(&model.params),
            snapshot: Snapshot::default(),
            lists: vec![Lists::default(); n.div_ceil(LANES)],
            motor_draws: vec![],
            half: vec![],
            fitness_sum: 0.0,
        }
    }

    fn robots(b: usize) -> U32s {
        U32s(each(|l| (b * LANES + l) as u32))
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

    /// Step `t` (SPEC §10), robots only.
    fn move_robots(&mut self, t: u32) {
        let params = &self.model.params;
        let n = self.n;
        // What every robot sends and where it stands, before anyone moves.
        let centres = self.centres();
        self.cells.fill(&centres);
        let mut s = std::mem::take(&mut self.snapshot);
        s.emitting.clear();
        s.slots.clear();
        s.messages.clear();
        s.headings.clear();
        s.proposals.clear();
        self.motor_draws.clear();
        for (b, block) in self.blocks.iter().enumerate() {
            let [x, y, _, _] = robot_draws(&self.keys, t, Self::robots(b));
            self.motor_draws.push(x);
            s.emitting.extend(block.emitting.0);
            s.slots.extend(y.0.map(slot));
            s.messages.extend(block.message_out.0);
            s.headings.extend(block.heading.0);
        }
        s.centres = centres;
        let cells = &self.cells;
        let reach2 = Reaches {
            hearing2: motion::hearing_reach2(params),
            blocker2: motion::blocker_reach2(params),
        };
        self.lists
            .par_iter_mut()
            .enumerate()
            .for_each(|(b, lists)| lists.fill(cells, &s.centres, b, &reach2));
        let (keys, net, lists) = (&self.keys, &self.network, &self.lists);
        // Channel, network, proposals.
        let snapshot = &s;
        let proposals: Vec<(F32s, F32s)> = self
            .blocks
            .par_chunks_mut(TASK_BLOCKS)
            .zip(self.motor_draws.par_chunks(TASK_BLOCKS))
            .zip(lists.par_chunks(TASK_BLOCKS))
            .enumerate()
            .flat_map_iter(|(k, ((blocks, draws), lists))| {
                let longest = lists.iter().map(|l| l.longest_hearing).max().unwrap_or(0);
                let mut scratch = vec![Seen::default(); longest];
                let mut gathered = Vec::with_capacity(longest);
                let mut out = Vec::with_capacity(blocks.len());
                for (i, ((block, &x), lists)) in blocks.iter_mut().zip(draws).zip(lists).enumerate()
                {
                    let b = k * TASK_BLOCKS + i;
                    let cells = CellLanes::hearing(lists, snapshot);
                    gathered.clear();
                    gathered.extend((0..cells.entries()).map(|e| cells.entry(e)));
                    let near = Gathered(&gathered);
                    let my_slot = U32s(each(|l| snapshot.slots[b * LANES + l]));
                    drive::receive_any(
                        params,
                        keys,
                        t,
                        Self::robots(b),
                        my_slot,
                        block,
                        &near,
                        &mut scratch,
                    );
                    ctrnn::update(params, net, block);
                    out.push(drive::propose(params, block, x));
                }
                out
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
            .par_iter_mut()
            .zip(proposals.par_iter())
            .zip(lists.par_iter())
            .enumerate()
            .for_each(|(b, ((block, &(px, py)), lists))| {
                let near = CellLanes::blockers(lists, snapshot);
                let blocked = drive::blocked(params, Self::robots(b), px, py, &near);
                let real = Mask(each(|l| b * LANES + l < n));
                drive::settle(block, px, py, blocked & real);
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
            .par_iter()
            .zip(self.lists.par_iter())
            .enumerate()
            .map(|(b, (block, lists))| {
                let near = CellLanes::lists(lists, snapshot, &centres);
                let found = drive::not_alone(params, Self::robots(b), block.x, block.y, &near);
                (0..LANES)
                    .filter(|&l| found.0[l] && b * LANES + l < n)
                    .count()
            })
            .sum();
        motion::share_not_alone(n, count)
    }
}

impl GroupTrial for DriveSwarm<'_> {
    fn sending(&self) -> Vec<u32> {
        let sent = |b: &RobotLanes| each::<u32, LANES>(|l| b.sending(l));
        self.blocks.iter().flat_map(sent).take(self.n).collect()
    }

    fn records(&self, sent: &[u32]) -> Vec<StepRecord> {
        (0..self.n)
            .map(|i| self.blocks[i / LANES].record(i % LANES, sent[i]))
            .collect()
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
            self.fitness_sum += if self.model.params.fitness_measure == MEASURE_FLOCK {
                self.not_alone()
            } else {
                self.model.fitness_term(&self.headings(), &[])
            };
        }
    }

    fn fitness(&self) -> f32 {
        self.model
            .fitness_of(self.fitness_sum, &self.half, &self.centres())
    }
}
