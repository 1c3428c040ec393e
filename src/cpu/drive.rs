//! SPEC §10 on the CPU: the per-step geometry, the channel on it, the
//! kinematics, the collisions and K, for LANES robots at once. Lane l of a
//! call is one receiver (or mover) with its own list of the robots near
//! it, `Near`: in lanes over groups (src/cpu/trial.rs) every robot of lane
//! l's group in index order; in the swarm mapping (src/cpu/swarm/drive.rs)
//! each lane's robots of the neighbour cells. The results do not depend on
//! the order of a list (every reduction is an OR, a count, or the nearest
//! by (d2, index)), so the two give the same bits; the arithmetic per pair
//! is `model::motion`'s, as in shaders/motion.wgsl.

use std::marker::PhantomData;

use super::channel::{wrap_pi, Sender, Senders};
use super::kinematics::noisy_command;
use super::lanes::{each, F32s, Mask, U32s, LANES};
use super::random::{prox_draws, KeyLanes};
use super::robot::RobotLanes;
use crate::model::motion::{self, Offset, Point};
use crate::model::Params;

/// What a lane's neighbour list holds at entry e. A lane whose list is
/// shorter than the longest sees `far()` there: silent and infinitely far
/// (it is nobody's candidate, occluder, blocker or neighbour).
#[derive(Clone, Copy, Debug)]
pub struct Entry {
    /// The robot's index, or u32::MAX.
    pub index: U32s,
    /// A lower bound of its d2 from the lane's robot at the step's start,
    /// never smaller than an earlier entry's (read where `Near::NEAREST_FIRST`).
    pub closest2: F32s,
    pub x: F32s,
    pub y: F32s,
    pub emitting: Mask,
    pub slot: U32s,
    pub message: U32s,
    pub heading: F32s,
    /// Its proposed centre (collisions only).
    pub proposal_x: F32s,
    pub proposal_y: F32s,
}

impl Entry {
    /// Lane-by-lane entries of nobody.
    pub fn far() -> Entry {
        Entry {
            index: U32s::splat(u32::MAX),
            closest2: F32s::splat(f32::INFINITY),
            x: F32s::splat(f32::INFINITY),
            y: F32s::splat(f32::INFINITY),
            emitting: Mask::splat(false),
            slot: U32s::splat(0),
            message: U32s::splat(0),
            heading: F32s::splat(0.0),
            proposal_x: F32s::splat(f32::INFINITY),
            proposal_y: F32s::splat(f32::INFINITY),
        }
    }

    fn at(&self, l: usize) -> Point {
        Point {
            x: self.x.0[l],
            y: self.y.0[l],
        }
    }
}

/// The robots near each of LANES lanes, in entries side by side.
pub trait Near {
    /// Whether each lane's entries come nearest first, by `closest2`
    /// (entries past its list `far()`): the channel then stops a search at
    /// the first entry past its reach in every lane.
    const NEAREST_FIRST: bool = false;
    fn entries(&self) -> usize;
    fn entry(&self, e: usize) -> Entry;
}

/// An entry as each lane's receiver sees it at the step, read from `Near`
/// once: as a sender, and as an occluder of the others.
#[derive(Clone, Copy, Default)]
pub struct Seen {
    pub index: U32s,
    pub closest2: F32s,
    pub emitting: Mask,
    pub slot: U32s,
    pub message: U32s,
    pub heading: F32s,
    pub dx: F32s,
    pub dy: F32s,
    pub d2: F32s,
    /// √d2, where pass 1 found a lane close.
    pub d: F32s,
}

fn centre(robot: &RobotLanes, l: usize) -> Point {
    Point {
        x: robot.x.0[l],
        y: robot.y.0[l],
    }
}

/// How far past a candidate's d2 an occluder's d2 can be: a robot hiding
/// s from r stands within √(d² + R²) of r (its projection below d, its
/// distance from the segment below R), and the f32 rounding of p, q and
/// d2 is some ulps of that, far below this slack.
const OCCLUDER_SLACK: f32 = 1.001;

/// The channel's senders under drive (SPEC §10 "Geometry, per step"):
/// each lane's robots of `Near` as its receiver sees them at the step's
/// start, the offsets computed once into `seen`.
pub struct Nearby<'a, N> {
    params: &'a Params,
    seen: &'a mut [Seen],
    near: PhantomData<N>,
}

impl<'a, N: Near> Nearby<'a, N> {
    #[inline(always)]
    pub fn new(params: &'a Params, me: &RobotLanes, near: &N, seen: &'a mut [Seen]) -> Self {
        let seen = &mut seen[..near.entries()];
        for (e, seen) in seen.iter_mut().enumerate() {
            let s = near.entry(e);
            let offsets: [Offset; LANES] = each(|l| Offset::between(centre(me, l), s.at(l)));
            seen.index = s.index;
            seen.closest2 = s.closest2;
            seen.emitting = s.emitting;
            seen.slot = s.slot;
            seen.message = s.message;
            seen.heading = s.heading;
            seen.dx = F32s(each(|l| offsets[l].dx));
            seen.dy = F32s(each(|l| offsets[l].dy));
            seen.d2 = F32s(each(|l| offsets[l].d2));
        }
        Nearby {
            params,
            seen,
            near: PhantomData,
        }
    }
}

impl<N: Near> Senders for Nearby<'_, N> {
    const RANKED: bool = false;

    fn entries(&self) -> usize {
        self.seen.len()
    }

    #[inline(always)]
    fn past_reach(&self, e: usize) -> bool {
        N::NEAREST_FIRST
            && self.seen[e]
                .closest2
                .ge(F32s::splat(self.params.hear2_m2))
                .all()
    }

    #[inline(always)]
    fn sender(&mut self, e: usize, receivers: U32s) -> Option<Sender> {
        let s = &mut self.seen[e];
        let emitting = s.emitting & !s.index.eq(receivers);
        let close = emitting & s.d2.lt(F32s::splat(self.params.hear2_m2));
        if !close.any() {
            return None;
        }
        s.d = s.d2.map(f32::sqrt);
        Some(Sender {
            index: s.index,
            close,
            d: s.d,
            slot: s.slot,
            message: s.message,
        })
    }

    /// `Offset::hidden_by` lane by lane, the same operations in the same
    /// order, over the robots that can stand between (nearest first: up to
    /// the first past √(d² + R²) in every lane).
    #[inline(always)]
    fn in_sight(&self, e: usize, receivers: U32s, sender: U32s, mask: Mask) -> Mask {
        let Seen { dx, dy, d2, .. } = self.seen[e];
        let r2 = self.params.body_radius2_m2;
        let shadow = d2 * r2;
        let reach2 = (d2 + r2) * OCCLUDER_SLACK;
        let zero = F32s::splat(0.0);
        let mut live = mask;
        for other in self.seen.iter() {
            // Nearest first, the test of the lanes still live that an
            // entry can stand between is also the test that any is.
            let searched = if N::NEAREST_FIRST {
                live & other.closest2.le(reach2)
            } else {
                live
            };
            if !searched.any() {
                break;
            }
            let third = !other.index.eq(receivers) & !other.index.eq(sender);
            let (ex, ey) = (other.dx, other.dy);
            let p = ex * dx + ey * dy;
            let q = ex * dy - ey * dx;
            let hidden = third & zero.lt(p) & p.lt(d2) & (q * q).lt(shadow);
            live = live & !hidden;
        }
        live
    }

    #[inline(always)]
    fn loss(&self, e: usize) -> F32s {
        self.seen[e]
            .d
            .map(|d| motion::loss_probability(self.params, d))
    }

    #[inline(always)]
    fn bearing(&self, e: usize) -> F32s {
        let s = &self.seen[e];
        s.dy.zip(s.dx, motion::atan2)
    }

    #[inline(always)]
    fn d2(&self, e: usize) -> F32s {
        self.seen[e].d2
    }

    #[inline(always)]
    fn heading(&self, e: usize) -> F32s {
        self.seen[e].heading
    }
}

/// SPEC §10 "Kinematics": `robot`'s heading after the step, and its
/// proposed centre, from its command and motor draws `x`.
#[inline(always)]
pub fn propose(params: &Params, robot: &mut RobotLanes, x: U32s) -> (F32s, F32s) {
    let (mut px, mut py) = (F32s::splat(0.0), F32s::splat(0.0));
    let c = noisy_command(params, robot.command, x);
    for l in 0..LANES {
        let v = motion::forward_step(params, robot.speed.0[l]);
        let (heading, p) = motion::drive(params, robot.heading.0[l], centre(robot, l), c.0[l], v);
        robot.heading.0[l] = heading;
        (px.0[l], py.0[l]) = (p.x, p.y);
    }
    (px, py)
}

/// SPEC §10 "Collisions": whether each lane's proposal (`px`, `py`) is
/// blocked by a robot of its list, at its centre or its proposal.
#[inline(always)]
pub fn blocked(params: &Params, movers: U32s, px: F32s, py: F32s, near: &impl Near) -> Mask {
    let mut blocked = Mask::splat(false);
    for e in 0..near.entries() {
        let j = near.entry(e);
        let other = !j.index.eq(movers);
        blocked = blocked
            | Mask(each(|l| {
                let mine = Point {
                    x: px.0[l],
                    y: py.0[l],
                };
                let theirs = Point {
                    x: j.proposal_x.0[l],
                    y: j.proposal_y.0[l],
                };
                other.0[l] & motion::blocks(params, mine, j.at(l), theirs)
            }));
    }
    blocked
}

/// Moves `robot` to its proposal where it is not blocked.
#[inline(always)]
pub fn settle(robot: &mut RobotLanes, px: F32s, py: F32s, blocked: Mask) {
    robot.x = blocked.select(robot.x, px);
    robot.y = blocked.select(robot.y, py);
    robot.blocked = blocked;
}

/// SPEC §11: each lane's proximity readings x_1..x_8 at step `t`, from the
/// robots of its list (every other, silent or hidden alike) at the step's
/// start, and its heading then (`me`, before the turn).
#[inline(always)]
pub fn proximity<N: Near>(
    params: &Params,
    keys: &KeyLanes,
    t: u32,
    robots: U32s,
    me: &RobotLanes,
    near: &N,
) -> [F32s; 8] {
    // g_j, each sensor's nearest gap, lane by lane: every step below is a
    // lane-wise select or operation, so that it vectorises.
    let mut gaps = [F32s::splat(f32::INFINITY); 8];
    let reach = F32s::splat(params.proximity_reach_m);
    for e in 0..near.entries() {
        let j = near.entry(e);
        if N::NEAREST_FIRST && j.closest2.ge(F32s::splat(params.see2_m2)).all() {
            break;
        }
        let o: [Offset; LANES] = each(|l| Offset::between(centre(me, l), j.at(l)));
        let gap = F32s(each(|l| motion::body_gap(params, &o[l])));
        let seen = gap.lt(reach) & !j.index.eq(robots);
        if !seen.any() {
            continue;
        }
        // φ_k = atan2(dy, dx) − θ_r, reduced into (−π, π] as SPEC §3 reduces φ.
        let phi = wrap_pi(F32s(each(|l| motion::atan2(o[l].dy, o[l].dx))) - me.heading);
        for (s, g) in gaps.iter_mut().enumerate() {
            *g = F32s(each(|l| {
                // (`&`, not `&&`: no branch.) Gaps are never NaN, so this is min.
                let lower =
                    seen.0[l] & motion::in_aperture(params, phi.0[l], s) & (gap.0[l] < g.0[l]);
                if lower {
                    gap.0[l]
                } else {
                    g.0[l]
                }
            }));
        }
    }
    let mut readings = [F32s::splat(0.0); 8];
    for h in 0..2 {
        let draws = prox_draws(keys, t, robots, h as u32);
        for (k, u) in draws.iter().enumerate() {
            let sensor = 4 * h + k;
            readings[sensor] = F32s(each(|l| {
                motion::proximity_reading(params, gaps[sensor].0[l], u.0[l])
            }));
        }
    }
    readings
}

/// Whether each lane's robot has another of its list within range_m (K).
#[inline(always)]
pub fn not_alone(params: &Params, robots: U32s, x: F32s, y: F32s, near: &impl Near) -> Mask {
    let mut found = Mask::splat(false);
    for e in 0..near.entries() {
        if found.all() {
            break;
        }
        let j = near.entry(e);
        let other = !j.index.eq(robots);
        found = found
            | Mask(each(|l| {
                let me = Point {
                    x: x.0[l],
                    y: y.0[l],
                };
                other.0[l] & (motion::distance2(me, j.at(l)) < params.range2_m2)
            }));
    }
    found
}
