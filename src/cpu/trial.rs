//! SPEC §5: one trial of LANES groups (same N and layout, each lane its own
//! genotype and trial key), stepped in lockstep. Twin: shaders/trial.wgsl.

use std::ops::Range;

use super::channel::{self, Candidate};
use super::ctrnn::{self, NetworkLanes};
use super::drive;
use super::fitness::alignment_term;
use super::kinematics::turn;
use super::lanes::{with_simd, F32s, Mask, Simd, U32s, LANES};
use super::random::{robot_draw, KeyLanes};
use super::robot::RobotLanes;
use crate::model::genotype::Shape;
use crate::model::motion::{self, Point};
use crate::model::params::{
    MEASURE_FLOCK, MEASURE_FLOCK_CLUSTER, MESSAGE_HEADING, MOTION_DRIVE, SENSING_RANGE,
};
use crate::model::random::{initial_heading, slot};
use crate::model::{Geometry, Model, Network, Params, TrialKey};

pub struct TrialLanes<'m> {
    params: &'m Params,
    steps: u32,
    geometry: &'m Geometry,
    network: NetworkLanes,
    keys: KeyLanes,
    robots: Vec<RobotLanes>,
    slots: Vec<U32s>,
    motor_draws: Vec<U32s>,
    candidates: Vec<Candidate>,
    fitness_sum: F32s,
    /// Under drive: each robot as a receiver sees the others, the proposals, and the centres
    /// at T/2 (for Φ).
    seen: Vec<drive::Seen>,
    proposals: Vec<(F32s, F32s)>,
    half: Option<[Vec<Point>; LANES]>,
}

impl<'m> TrialLanes<'m> {
    pub fn new(model: &'m Model, networks: &[&Network; LANES], keys: &[TrialKey; LANES]) -> Self {
        let (params, geometry) = (&model.params, &model.geometry);
        let n = params.robots as usize;
        let robots = (0..n)
            .map(|i| {
                let heading = F32s(keys.map(|k| initial_heading(k, i as u32)));
                let at = geometry.positions[i];
                RobotLanes::at_start(heading, F32s::splat(at.x as f32), F32s::splat(at.y as f32))
            })
            .collect();
        TrialLanes {
            params,
            steps: model.steps(),
            geometry,
            network: NetworkLanes::new(networks),
            keys: KeyLanes {
                seed: U32s(keys.map(|k| k.seed)),
                trial: U32s(keys.map(|k| k.trial)),
            },
            robots,
            slots: vec![U32s::splat(0); n],
            motor_draws: vec![U32s::splat(0); n],
            candidates: vec![Candidate::default(); n],
            fitness_sum: F32s::splat(0.0),
            seen: vec![drive::Seen::default(); n],
            proposals: vec![(F32s::splat(0.0), F32s::splat(0.0)); n],
            half: None,
        }
    }

    pub fn robots(&self) -> &[RobotLanes] {
        &self.robots
    }

    /// Step `t` of SPEC §5; the headings afterwards are θ(t + 1).
    pub fn step(&mut self, t: u32) {
        self.run(Simd::Portable, t..t + 1);
    }

    /// Steps `steps` of SPEC §5 (under drive §10's) on `simd`, in a loop
    /// compiled for this trial's motion, message kind, sensing kind and
    /// network shape, all chosen here once: each variant's loop is a
    /// function of its own that holds only its own code (issue 47: one
    /// loop holding every variant was 6–8 % slower on the paper's model).
    pub fn run(&mut self, simd: Simd, steps: Range<u32>) {
        const P: Shape = Shape::PAPER;
        const X: Shape = Shape::PROXIMITY;
        const L: Shape = Shape::LARGEST;
        let drive = self.params.motion == MOTION_DRIVE;
        // The loop for message kind `$h`, sensing kind `$r`, and the
        // network's arrays under spin (`$spin`) and drive (`$drive`).
        macro_rules! run {
            ($h:literal, $r:literal, $spin:ident, $drive:ident) => {
                if drive {
                    steps_on::<$h, $r, { $drive.inputs }, { $drive.inters }, { $drive.outputs }, true>(
                        simd, self, steps,
                    )
                } else {
                    steps_on::<$h, $r, { $spin.inputs }, { $spin.inters }, { $spin.outputs }, false>(
                        simd, self, steps,
                    )
                }
            };
        }
        // Proximity is drive's (SPEC §11): under spin its shape runs in
        // the largest arrays, as every other shape does.
        macro_rules! shapes {
            ($h:literal, $r:literal) => {
                match self.network.shape {
                    P => run!($h, $r, P, P),
                    X => run!($h, $r, L, X),
                    _ => run!($h, $r, L, L),
                }
            };
        }
        let range = self.params.sensing == SENSING_RANGE;
        match (self.params.message == MESSAGE_HEADING, range) {
            (false, false) => shapes!(false, false),
            (true, false) => shapes!(true, false),
            (false, true) => shapes!(false, true),
            (true, true) => shapes!(true, true),
        }
    }

    /// Each robot's motor draw and slot of step `t` (`robot_draw`'s x and y).
    #[inline(always)]
    fn draw(&mut self, t: u32) {
        for (i, (x, slot_of)) in self.motor_draws.iter_mut().zip(&mut self.slots).enumerate() {
            let [motor, y, _, _] = robot_draw(&self.keys, t, i as u32);
            *x = motor;
            *slot_of = y.map(slot);
        }
    }

    /// Step `t` under spin, for message kind `HEADING`, sensing kind
    /// `RANGE` and the network in arrays of `I`, `H` and `O` neurons
    /// (`ctrnn::step`'s).
    #[inline(always)]
    fn step_spin<
        const HEADING: bool,
        const RANGE: bool,
        const I: usize,
        const H: usize,
        const O: usize,
    >(
        &mut self,
        t: u32,
    ) {
        // 1. Who emits was set by the last step's outputs; each emitter draws its slot.
        self.draw(t);
        // 2. The channel sets each robot's sensor bits and message.
        channel::receive_each_as::<HEADING, RANGE>(
            self.params,
            self.geometry,
            &self.keys,
            t,
            &self.slots,
            &mut self.robots,
            &mut self.candidates,
        );
        // 3–4. The network, then the wheels.
        for (robot, x) in self.robots.iter_mut().zip(&self.motor_draws) {
            ctrnn::step::<I, H, O, RANGE>(self.params, &self.network, robot);
            robot.heading = turn(self.params, robot.heading, robot.command, *x);
        }
        // 5. The fitness reads the second half of the trial.
        if t >= self.steps / 2 {
            self.fitness_sum =
                self.fitness_sum + alignment_term(self.params, self.geometry, &self.robots);
        }
    }

    /// Step `t` under drive (SPEC §10): the channel on the centres of
    /// the step's start, the network, the proposals, the collisions, then
    /// the term on θ(t + 1) and p(t + 1); the constants `step_spin`'s.
    #[inline(always)]
    fn step_drive<
        const HEADING: bool,
        const RANGE: bool,
        const I: usize,
        const H: usize,
        const O: usize,
    >(
        &mut self,
        t: u32,
    ) {
        let n = self.robots.len();
        self.draw(t);
        for r in 0..n {
            let near = GroupLanes {
                robots: &self.robots,
                slots: &self.slots,
                proposals: &self.proposals,
            };
            let at = channel::Receivers {
                keys: &self.keys,
                t,
                robots: U32s::splat(r as u32),
                slots: self.slots[r],
                me: &self.robots[r],
            };
            let mut nearby = drive::Nearby::new(self.params, at.me, &near, &mut self.seen);
            let heard = channel::receive::<HEADING, RANGE, _>(
                self.params,
                &at,
                &mut nearby,
                &mut self.candidates,
            );
            if self.params.proximity_m > 0.0 {
                let seen = drive::proximity(self.params, &self.keys, t, at.robots, at.me, &near);
                self.robots[r].proximity = seen;
            }
            heard.write_as::<RANGE>(&mut self.robots[r]);
        }
        for (robot, (x, proposal)) in self
            .robots
            .iter_mut()
            .zip(self.motor_draws.iter().zip(&mut self.proposals))
        {
            ctrnn::step::<I, H, O, RANGE>(self.params, &self.network, robot);
            *proposal = drive::propose(self.params, robot, *x);
        }
        let near = GroupLanes {
            robots: &self.robots,
            slots: &self.slots,
            proposals: &self.proposals,
        };
        let blocked: Vec<Mask> = (0..n)
            .map(|i| {
                let (px, py) = self.proposals[i];
                drive::blocked(self.params, U32s::splat(i as u32), px, py, &near)
            })
            .collect();
        for (i, robot) in self.robots.iter_mut().enumerate() {
            let (px, py) = self.proposals[i];
            drive::settle(robot, px, py, blocked[i]);
        }
        if t + 1 == self.steps / 2 {
            self.half = Some(self.centres());
        }
        if t >= self.steps / 2 {
            let term = match self.params.fitness_measure {
                MEASURE_FLOCK => Some(self.not_alone()),
                MEASURE_FLOCK_CLUSTER => {
                    motion::cluster_step(self.steps, t).then(|| self.largest_cluster())
                }
                _ => Some(alignment_term(self.params, self.geometry, &self.robots)),
            };
            if let Some(term) = term {
                self.fitness_sum = self.fitness_sum + term;
            }
        }
    }

    /// C of each lane on the current centres.
    fn largest_cluster(&self) -> F32s {
        let centres = self.centres();
        F32s(std::array::from_fn(|l| {
            motion::largest_cluster(self.params, &centres[l])
        }))
    }

    /// K of each lane on the current centres.
    fn not_alone(&self) -> F32s {
        let near = GroupLanes {
            robots: &self.robots,
            slots: &self.slots,
            proposals: &self.proposals,
        };
        let n = self.robots.len();
        let mut count = [0usize; LANES];
        for (i, r) in self.robots.iter().enumerate() {
            let found = drive::not_alone(self.params, U32s::splat(i as u32), r.x, r.y, &near);
            for (c, f) in count.iter_mut().zip(found.0) {
                *c += f as usize;
            }
        }
        F32s(count.map(|c| motion::share_not_alone(n, c)))
    }

    /// Each lane's centres, in robot order.
    pub fn centres(&self) -> [Vec<Point>; LANES] {
        std::array::from_fn(|l| {
            self.robots
                .iter()
                .map(|r| Point {
                    x: r.x.0[l],
                    y: r.y.0[l],
                })
                .collect()
        })
    }

    /// F_e of each lane: the mean of the step terms over the second half;
    /// under `measure = flock` and `flock-cluster`, times Φ.
    pub fn fitness(&self) -> F32s {
        let terms = motion::fitness_terms(self.params, self.steps);
        if self.params.travels() {
            let (half, end) = (self.half.as_ref().expect("the trial ran"), self.centres());
            return F32s(std::array::from_fn(|l| {
                let travel = motion::travel(self.params, self.steps, &half[l], &end[l]);
                motion::flock(travel, self.fitness_sum.0[l], terms)
            }));
        }
        self.fitness_sum / terms as f32
    }
}

/// Lanes over groups under drive: every robot of lane l's group is near
/// each of its robots (SPEC §10 allows every pair for small N).
struct GroupLanes<'a> {
    robots: &'a [RobotLanes],
    slots: &'a [U32s],
    proposals: &'a [(F32s, F32s)],
}

impl drive::Near for GroupLanes<'_> {
    fn entries(&self) -> usize {
        self.robots.len()
    }

    #[inline(always)]
    fn entry(&self, e: usize) -> drive::Entry {
        let r = &self.robots[e];
        let (proposal_x, proposal_y) = self.proposals[e];
        drive::Entry {
            index: U32s::splat(e as u32),
            closest2: F32s::splat(0.0),
            x: r.x,
            y: r.y,
            emitting: r.emitting,
            slot: self.slots[e],
            message: r.message_out,
            heading: r.heading,
            proposal_x,
            proposal_y,
        }
    }
}

with_simd!(
    /// `TrialLanes::steps` of one variant on `simd`, each variant's loop
    /// a function of its own.
    fn steps_on<
        const HEADING: bool,
        const RANGE: bool,
        const I: usize,
        const H: usize,
        const O: usize,
        const DRIVE: bool
    > = steps_inline(trial: &mut TrialLanes, steps: Range<u32>)
);

/// The steps of one variant (`TrialLanes::run`'s), `DRIVE` its motion.
#[inline(always)]
fn steps_inline<
    const HEADING: bool,
    const RANGE: bool,
    const I: usize,
    const H: usize,
    const O: usize,
    const DRIVE: bool,
>(
    trial: &mut TrialLanes,
    steps: Range<u32>,
) {
    for t in steps {
        if DRIVE {
            trial.step_drive::<HEADING, RANGE, I, H, O>(t);
        } else {
            trial.step_spin::<HEADING, RANGE, I, H, O>(t);
        }
    }
}
