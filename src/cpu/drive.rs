//! SPEC §10 on the CPU: the per-step geometry, the channel on it, the
//! kinematics, the collisions and K, for LANES robots at once. Lane l of a
//! call is one receiver (or mover) with its own list of the robots near
//! it, `Near`: in lanes over groups (src/cpu/trial.rs) every robot of lane
//! l's group in index order; in the swarm mapping (src/cpu/swarm/drive.rs)
//! each lane's robots of the neighbour cells. The results do not depend on
//! the order of a list (every reduction is an OR, a count, or the nearest
//! by (d2, index)), so the two give the same bits; the arithmetic per pair
//! is `model::motion`'s, as in shaders/motion.wgsl.

use super::channel::{carried, drowned, wrap_pi, Candidate, Heard};
use super::kinematics::noisy_command;
use super::lanes::{each, Bits, F32s, Mask, U32s, LANES};
use super::random::{pair_draws, KeyLanes};
use super::robot::RobotLanes;
use crate::model::motion::{self, Offset, Point};
use crate::model::params::MESSAGE_HEADING;
use crate::model::random::unit;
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

/// An entry as each lane's receiver sees it, read from `Near` once, then
/// (where it is a candidate of pass 1) what pass 2 reads of it.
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
    pub d: F32s,
    pub candidate: Candidate,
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

/// Sets `me`'s `sensors`, `senders` and latched `message_in` for step `t`
/// (SPEC §10 "Geometry, per step", then SPEC §3): `receivers` are the
/// lanes' robots, `near` what each lane's list holds, `my_slot` each
/// lane's own slot. `scratch` holds a `Seen` per entry.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn receive<const HEADING: bool, N: Near>(
    params: &Params,
    keys: &KeyLanes,
    t: u32,
    receivers: U32s,
    my_slot: U32s,
    me: &mut RobotLanes,
    near: &N,
    scratch: &mut [Seen],
) {
    let range = F32s::splat(params.range_m);
    let hear2 = F32s::splat(params.hear2_m2);
    let entries = near.entries();
    let scratch = &mut scratch[..entries];
    // Every entry's offset from each lane's receiver, once: as a sender
    // and as an occluder of the others.
    for (e, seen) in scratch.iter_mut().enumerate() {
        let s = near.entry(e);
        let offsets: [Offset; LANES] = each(|l| Offset::between(centre(me, l), s.at(l)));
        *seen = Seen {
            index: s.index,
            closest2: s.closest2,
            emitting: s.emitting,
            slot: s.slot,
            message: s.message,
            heading: s.heading,
            dx: F32s(each(|l| offsets[l].dx)),
            dy: F32s(each(|l| offsets[l].dy)),
            d2: F32s(each(|l| offsets[l].d2)),
            ..Seen::default()
        };
    }
    // Pass 1: candidates (emitting, in range with distance noise, in
    // sight), and per lane which slots hold one or more than one.
    let mut seen = U32s::splat(0);
    let mut collided = U32s::splat(0);
    for e in 0..entries {
        let Seen {
            index,
            closest2,
            emitting,
            slot,
            dx,
            dy,
            d2,
            ..
        } = scratch[e];
        if N::NEAREST_FIRST && closest2.ge(hear2).all() {
            break;
        }
        let emitting = emitting & !index.eq(receivers);
        let close = emitting & d2.lt(hear2);
        if !close.any() {
            continue;
        }
        let d = d2.map(f32::sqrt);
        let [x, y, z, w] = pair_draws(keys, t, receivers, index);
        let noise = y.map_f32(|y| (2.0 * unit(y) - 1.0) * params.distance_noise_m);
        let mut mask = close & (d + noise).lt(range);
        // Occlusion, only where s is still a candidate: `Offset::hidden_by`
        // lane by lane, the same operations in the same order.
        let shadow = d2 * params.body_radius2_m2;
        let reach2 = (d2 + params.body_radius2_m2) * OCCLUDER_SLACK;
        let (zero, me_, s_) = (F32s::splat(0.0), receivers, index);
        let mut live = Bits::from_mask(mask);
        for other in scratch.iter() {
            if !live.any() || N::NEAREST_FIRST && !(Bits::le(other.closest2, reach2) & live).any() {
                break;
            }
            let third = Bits::ne(other.index, me_) & Bits::ne(other.index, s_);
            let (ex, ey) = (other.dx, other.dy);
            let p = ex * dx + ey * dy;
            let q = ex * dy - ey * dx;
            let hidden = third & Bits::lt(zero, p) & Bits::lt(p, d2) & Bits::lt(q * q, shadow);
            live = live.and_not(hidden);
        }
        mask = live.to_mask();
        let bit = slot.map(|k| 1 << k);
        collided = collided | mask.select_u32(seen & bit, U32s::splat(0));
        seen = seen | mask.select_u32(bit, U32s::splat(0));
        scratch[e].d = d;
        scratch[e].candidate = Candidate {
            mask,
            bearing_draw: x,
            loss_draw: z,
            heading_draw: if HEADING { w } else { U32s::splat(0) },
        };
    }

    // Pass 2: the nearest received (smallest d2, then lower index) sets the message.
    let mut heard = Heard::new(me.message_in);
    for kept in scratch.iter() {
        let c = &kept.candidate;
        if !c.mask.any() {
            continue;
        }
        let s = kept;
        let blocked = drowned(params, me.emitting, s.slot, my_slot, collided);
        let loss = kept.d.map(|d| motion::loss_probability(params, d));
        let received = c.mask & !blocked & c.loss_draw.map_f32(unit).ge(loss);
        if !received.any() {
            continue;
        }
        let bearing = kept.dy.zip(kept.dx, motion::atan2);
        let noise = c
            .bearing_draw
            .map_f32(|x| (2.0 * unit(x) - 1.0) * params.bearing_noise_rad);
        let phi = wrap_pi((bearing - me.heading) + noise);
        let sender_bit = s.index.map(|s| if s < 32 { 1 << s } else { 0 });
        let sent = carried::<HEADING>(params, c, s.message, || s.heading, me.heading);
        heard.add_nearest(params, received, phi, sender_bit, sent, kept.d2, s.index);
    }
    heard.write(me);
}

/// `receive` for the message kind of `params`, chosen once a call.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn receive_any<N: Near>(
    params: &Params,
    keys: &KeyLanes,
    t: u32,
    receivers: U32s,
    my_slot: U32s,
    me: &mut RobotLanes,
    near: &N,
    scratch: &mut [Seen],
) {
    if params.message == MESSAGE_HEADING {
        receive::<true, N>(params, keys, t, receivers, my_slot, me, near, scratch)
    } else {
        receive::<false, N>(params, keys, t, receivers, my_slot, me, near, scratch)
    }
}

/// SPEC §10 "Kinematics": `robot`'s heading after the step, and its
/// proposed centre, from its command and motor draws `x`.
#[inline(always)]
pub fn propose(params: &Params, robot: &mut RobotLanes, x: U32s) -> (F32s, F32s) {
    let (mut px, mut py) = (F32s::splat(0.0), F32s::splat(0.0));
    let c = noisy_command(params, robot.command, x);
    for l in 0..LANES {
        let (heading, p) = motion::drive(params, robot.heading.0[l], centre(robot, l), c.0[l]);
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
                other.0[l] && motion::blocks(params, mine, j.at(l), theirs)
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
                other.0[l] && motion::distance2(me, j.at(l)) < params.range2_m2
            }));
    }
    found
}
