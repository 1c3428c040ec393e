//! SPEC §3 "Per step": which emitted signals each receiver picks up, on
//! which sensor, and the message it latches. Twin: shaders/channel.wgsl.

use std::f32::consts::{FRAC_PI_8, PI, TAU};

use super::lanes::{each, F32s, Mask, U32s, LANES};
use super::random::{pair_draws, KeyLanes};
use super::robot::RobotLanes;
use crate::model::geometry::Pair;
use crate::model::motion::range_level;
use crate::model::params::{AS_SENT, MEDIUM_IDEAL, MEDIUM_SLOTTED, MESSAGE_HEADING, SENSING_RANGE};
use crate::model::random::unit;
use crate::model::{Geometry, Params};

/// Reduces angles above −(2k + 1)π and at most 3π into (−π, π]: 2π is
/// added while an angle is at most −π (k times at most), then subtracted
/// once above π. Lane by lane, with selects.
#[inline(always)]
pub fn wrap_pi(mut phi: F32s) -> F32s {
    let (pi, minus_pi, tau) = (F32s::splat(PI), F32s::splat(-PI), F32s::splat(TAU));
    loop {
        let low = phi.le(minus_pi);
        if !low.any() {
            break;
        }
        phi = low.select(phi + tau, phi);
    }
    phi.gt(pi).select(phi - tau, phi)
}

/// SPEC §2: the sensor with the smallest angular distance to relative
/// bearing φ, scanning S1..S8 and keeping the first minimum. One lane of
/// `nearest_sensors`, which the channel runs.
pub fn nearest_sensor(phi: f32, bearings: &[f32; 8]) -> u32 {
    nearest_sensors(F32s::splat(phi), bearings).0[0]
}

/// `nearest_sensor` lane by lane, in selects that vectorise.
#[inline(always)]
fn nearest_sensors(phi: F32s, bearings: &[f32; 8]) -> U32s {
    let arc = |b: f32| phi.map(|p| crate::model::metrics::angular_distance(p, b));
    let mut best = U32s::splat(0);
    let mut best_d = arc(bearings[0]);
    for (i, &b) in bearings.iter().enumerate().skip(1) {
        let d = arc(b);
        let closer = d.lt(best_d);
        best = closer.select_u32(U32s::splat(i as u32), best);
        best_d = closer.select(d, best_d);
    }
    best
}

/// 4/π as an f32 constant (SPEC §3 "Heading messages").
pub const FOUR_OVER_PI: f32 = (4.0 / std::f64::consts::PI) as f32;

/// SPEC §3 "Heading messages": the message inputs a signal of a sender
/// heading `sender` gives a receiver heading `receiver`, with compass
/// noise `noise` (n_h, radians): the sector of the relative heading, 0
/// within ±22.5° and counting counter-clockwise, as its Gray code. One
/// lane of `heading_messages`, which the channel runs.
pub fn heading_message(sender: f32, receiver: f32, noise: f32) -> u32 {
    heading_messages(
        F32s::splat(sender),
        F32s::splat(receiver),
        F32s::splat(noise),
    )
    .0[0]
}

/// `heading_message` lane by lane: ((s − r) + n_h) + π/8, 2π added while
/// below 0 and subtracted while at 2π or above (selects, looping while
/// some lane still needs one), then the sector ⌊δ·4/π⌋ (at most 7) as
/// its Gray code.
#[inline(always)]
fn heading_messages(sender: F32s, receiver: F32s, noise: F32s) -> U32s {
    let mut delta = ((sender - receiver) + noise) + F32s::splat(FRAC_PI_8);
    let tau = F32s::splat(TAU);
    while delta.lt(F32s::splat(0.0)).any() {
        delta = delta.lt(F32s::splat(0.0)).select(delta + tau, delta);
    }
    while delta.ge(tau).any() {
        delta = delta.ge(tau).select(delta - tau, delta);
    }
    U32s(each(|l| {
        let k = ((delta.0[l] * FOUR_OVER_PI).floor() as u32).min(7);
        k ^ (k >> 1)
    }))
}

/// n_h of SPEC §3 from `pair_draw(key, t, r, s).w`.
#[inline(always)]
pub fn compass_noise(params: &Params, w: u32) -> f32 {
    (2.0 * unit(w) - 1.0) * params.heading_noise_rad
}

/// Per-sender results of the first pass, reused by the second.
#[derive(Clone, Copy)]
pub struct Candidate {
    pub mask: Mask,
    pub bearing_draw: U32s,
    pub loss_draw: U32s,
    /// pair_draw's .w, the compass noise of a heading message.
    pub heading_draw: U32s,
    /// Under range sensing, d' = d + n_d as pass 1 tested it (SPEC §11).
    pub heard_at: F32s,
    /// The sender, its slot and its message bits.
    pub sender: U32s,
    pub slot: U32s,
    pub message: U32s,
}

impl Default for Candidate {
    fn default() -> Self {
        Candidate {
            mask: Mask::splat(false),
            bearing_draw: U32s::splat(0),
            loss_draw: U32s::splat(0),
            heading_draw: U32s::splat(0),
            heard_at: F32s::splat(0.0),
            sender: U32s::splat(0),
            slot: U32s::splat(0),
            message: U32s::splat(0),
        }
    }
}

/// What a receiver knows of the sender at one entry before the draws.
#[derive(Clone, Copy)]
pub struct Sender {
    pub index: U32s,
    /// Emitting, and (under drive) within the hearing cutoff, not the
    /// receiver itself.
    pub close: Mask,
    /// The distance the range test adds the noise to.
    pub d: F32s,
    pub slot: U32s,
    pub message: U32s,
}

/// The senders of LANES receivers, entry by entry side by side: the one
/// channel of SPEC §3 reads them, whatever the mapping and the motion.
/// Under spin an entry is a sender of each lane's earshot, with its
/// geometry from tables built once (`Earshot`, `swarm::BlockSenders`);
/// under drive one of each lane's robots near it, with the geometry of
/// the step (`drive::Nearby`).
pub trait Senders {
    /// Whether the entries come in each lane's ranking (SPEC §3, spin):
    /// the first received sets the message. Otherwise the nearest
    /// received by (d2, index) does (SPEC §10).
    const RANKED: bool;
    fn entries(&self) -> usize;
    /// Whether no lane can hear the sender of entry e or any later one.
    fn past_reach(&self, _e: usize) -> bool {
        false
    }
    /// Entry e's sender, or None where no lane's is close.
    fn sender(&mut self, e: usize, receivers: U32s) -> Option<Sender>;
    /// Of the candidates `mask` of entry e, those no third robot hides.
    fn in_sight(&self, _e: usize, _receivers: U32s, _sender: U32s, mask: Mask) -> Mask {
        mask
    }
    /// The loss probability of entry e's signal.
    fn loss(&self, e: usize) -> F32s;
    /// The world bearing of entry e's sender, read where one lane received it.
    fn bearing(&self, e: usize) -> F32s;
    /// Its squared distance, read only where not `RANKED`.
    fn d2(&self, _e: usize) -> F32s {
        unreachable!("a ranked source's first received sets the message")
    }
    /// The sender's heading (for heading messages).
    fn heading(&self, e: usize) -> F32s;
}

/// What a received signal's message reads as, before the ablation of
/// `received_message`: the sender's bits `sent`, or with `HEADING`
/// (`message = heading`, chosen once a call: `receive` is compiled for
/// each) the sector of its heading `sender()` relative to `receiver`.
#[inline(always)]
fn carried<const HEADING: bool>(
    params: &Params,
    c: &Candidate,
    sender: impl FnOnce() -> F32s,
    receiver: F32s,
) -> U32s {
    if !HEADING {
        return c.message;
    }
    let noise = c.heading_draw.map_f32(|w| compass_noise(params, w));
    heading_messages(sender(), receiver, noise)
}

/// The LANES receivers of one call at step `t`: their robots, their own
/// slots, and their state.
pub(in crate::cpu) struct Receivers<'a> {
    pub keys: &'a KeyLanes,
    pub t: u32,
    pub robots: U32s,
    pub slots: U32s,
    pub me: &'a RobotLanes,
}

/// What `at`'s receivers hear (SPEC §3 "Per step"; under drive on SPEC
/// §10's geometry), for `Heard::write` to set their `sensors`, `senders`
/// and latched `message_in`; `senders` is what each can hear. `scratch`
/// holds a `Candidate` per entry. `HEADING`: whether `params.message` is
/// MESSAGE_HEADING; `RANGE`: whether `params.sensing` is SENSING_RANGE
/// (`receive_any` picks both).
#[inline(always)]
pub(in crate::cpu) fn receive<const HEADING: bool, const RANGE: bool, S: Senders>(
    params: &Params,
    at: &Receivers,
    senders: &mut S,
    scratch: &mut [Candidate],
) -> Heard {
    let Receivers {
        keys,
        t,
        robots: receivers,
        slots: my_slot,
        me,
    } = *at;
    let range = F32s::splat(params.range_m);
    let scratch = &mut scratch[..senders.entries()];
    // Pass 1: candidates (emitting, in range with distance noise, in
    // sight), and per lane which slots hold one or more than one.
    let mut seen = U32s::splat(0);
    let mut collided = U32s::splat(0);
    for e in 0..scratch.len() {
        scratch[e].mask = Mask::splat(false);
        if senders.past_reach(e) {
            scratch[e + 1..]
                .iter_mut()
                .for_each(|c| c.mask = Mask::splat(false));
            break;
        }
        let Some(s) = senders.sender(e, receivers) else {
            continue;
        };
        let [x, y, z, w] = pair_draws(keys, t, receivers, s.index);
        let noise = y.map_f32(|y| (2.0 * unit(y) - 1.0) * params.distance_noise_m);
        let heard_at = s.d + noise;
        let mask = s.close & heard_at.lt(range);
        let mask = senders.in_sight(e, receivers, s.index, mask);
        let bit = s.slot.map(|k| 1 << k);
        collided = collided | mask.select_u32(seen & bit, U32s::splat(0));
        seen = seen | mask.select_u32(bit, U32s::splat(0));
        scratch[e] = Candidate {
            mask,
            bearing_draw: x,
            loss_draw: z,
            heading_draw: if HEADING { w } else { U32s::splat(0) },
            heard_at: if RANGE { heard_at } else { F32s::splat(0.0) },
            sender: s.index,
            slot: s.slot,
            message: s.message,
        };
    }

    // Pass 2: the first received in each lane's ranking, or the nearest
    // received, sets the message.
    let mut heard = Heard::new(me.message_in);
    for (e, c) in scratch.iter().enumerate() {
        if !c.mask.any() {
            continue;
        }
        let blocked = drowned(params, me.emitting, c.slot, my_slot, collided);
        let kept = c.loss_draw.map_f32(unit).ge(senders.loss(e));
        let received = c.mask & !blocked & kept;
        if !received.any() {
            continue;
        }
        let phi = relative_bearing(params, c, senders.bearing(e), me.heading);
        let sender_bit = c.sender.map(|s| if s < 32 { 1 << s } else { 0 });
        let sent = carried::<HEADING>(params, c, || senders.heading(e), me.heading);
        if RANGE {
            heard.sound(params, received, phi, c.heard_at);
        }
        if S::RANKED {
            heard.add(params, received, phi, sender_bit, sent);
        } else {
            let d2 = senders.d2(e);
            heard.add_nearest(params, received, phi, sender_bit, sent, d2, c.sender);
        }
    }
    heard
}

/// `receive` for the message kind of `params`, chosen once a call.
#[inline(always)]
pub(in crate::cpu) fn receive_any<S: Senders>(
    params: &Params,
    at: &Receivers,
    senders: &mut S,
    scratch: &mut [Candidate],
) -> Heard {
    let range = params.sensing == SENSING_RANGE;
    match (params.message == MESSAGE_HEADING, range) {
        (false, false) => receive::<false, false, S>(params, at, senders, scratch),
        (true, false) => receive::<true, false, S>(params, at, senders, scratch),
        (false, true) => receive::<false, true, S>(params, at, senders, scratch),
        (true, true) => receive::<true, true, S>(params, at, senders, scratch),
    }
}

/// Lanes over groups under spin: robot r of every lane's group hears its
/// earshot (`Geometry::earshot`, in r's ranking), each sender's state
/// lane by lane, the geometry the same in every lane.
struct Earshot<'a> {
    earshot: &'a [u32],
    pairs: &'a [Pair],
    robots: &'a [RobotLanes],
    slots: &'a [U32s],
}

impl Senders for Earshot<'_> {
    const RANKED: bool = true;

    fn entries(&self) -> usize {
        self.earshot.len()
    }

    #[inline(always)]
    fn sender(&mut self, e: usize, _: U32s) -> Option<Sender> {
        let s = self.earshot[e] as usize;
        let robot = &self.robots[s];
        robot.emitting.any().then(|| Sender {
            index: U32s::splat(s as u32),
            close: robot.emitting,
            d: F32s::splat(self.pairs[e].distance_m),
            slot: self.slots[s],
            message: robot.message_out,
        })
    }

    #[inline(always)]
    fn loss(&self, e: usize) -> F32s {
        F32s::splat(self.pairs[e].loss_probability)
    }

    #[inline(always)]
    fn bearing(&self, e: usize) -> F32s {
        F32s::splat(self.pairs[e].bearing_rad)
    }

    #[inline(always)]
    fn heading(&self, e: usize) -> F32s {
        self.robots[self.earshot[e] as usize].heading
    }
}

/// Every robot of lanes over groups hears the signals of step `t`, from
/// who emits (`emitting`, `message_out`) and in which slot. `scratch`
/// holds a `Candidate` per robot.
pub fn receive_each(
    params: &Params,
    geometry: &Geometry,
    keys: &KeyLanes,
    t: u32,
    slots: &[U32s],
    robots: &mut [RobotLanes],
    scratch: &mut [Candidate],
) {
    let range = params.sensing == SENSING_RANGE;
    let each = match (params.message == MESSAGE_HEADING, range) {
        (false, false) => receive_each_as::<false, false>,
        (true, false) => receive_each_as::<true, false>,
        (false, true) => receive_each_as::<false, true>,
        (true, true) => receive_each_as::<true, true>,
    };
    each(params, geometry, keys, t, slots, robots, scratch);
}

/// `receive_each` for the message kind `HEADING` and the sensing kind
/// `RANGE` (`receive`'s), which the caller chose once for its steps.
#[inline(always)]
pub(in crate::cpu) fn receive_each_as<const HEADING: bool, const RANGE: bool>(
    params: &Params,
    geometry: &Geometry,
    keys: &KeyLanes,
    t: u32,
    slots: &[U32s],
    robots: &mut [RobotLanes],
    scratch: &mut [Candidate],
) {
    for r in 0..robots.len() {
        let mut earshot = Earshot {
            earshot: geometry.earshot(r),
            pairs: geometry.earshot_pairs(r),
            robots,
            slots,
        };
        let at = Receivers {
            keys,
            t,
            robots: U32s::splat(r as u32),
            slots: slots[r],
            me: &robots[r],
        };
        let heard = receive::<HEADING, RANGE, _>(params, &at, &mut earshot, scratch);
        heard.write_as::<RANGE>(&mut robots[r]);
    }
}

/// Pass 2's running result for one receiver in each lane.
pub(in crate::cpu) struct Heard {
    sensors: U32s,
    senders: U32s,
    message: U32s,
    /// Under range sensing, I_S1..I_S8 (SPEC §11).
    strength: [F32s; 8],
    got: Mask,
    /// Under drive: the d2 and index of the sender whose message is held.
    nearest_d2: F32s,
    nearest: U32s,
}

impl Heard {
    #[inline(always)]
    pub(in crate::cpu) fn new(message_in: U32s) -> Heard {
        Heard {
            sensors: U32s::splat(0),
            senders: U32s::splat(0),
            message: message_in,
            strength: [F32s::splat(0.0); 8],
            got: Mask::splat(false),
            nearest_d2: F32s::splat(f32::INFINITY),
            nearest: U32s::splat(u32::MAX),
        }
    }

    /// A candidate `received` in some lanes, at relative bearing `phi`: its
    /// sensor bit, its sender bit, and its message `sent` (or the ablation's
    /// fixed one) where none was received before in this pass.
    #[inline(always)]
    pub(in crate::cpu) fn add(
        &mut self,
        params: &Params,
        received: Mask,
        phi: F32s,
        sender_bit: U32s,
        sent: U32s,
    ) {
        self.light(params, received, phi, sender_bit);
        self.hold(params, received & !self.got, sent);
        self.got = self.got | received;
    }

    /// `add` under drive (SPEC §10), for senders visited in any order:
    /// the message is that of the received sender with the smallest `d2`,
    /// ties to the lower index `s`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(in crate::cpu) fn add_nearest(
        &mut self,
        params: &Params,
        received: Mask,
        phi: F32s,
        sender_bit: U32s,
        sent: U32s,
        d2: F32s,
        s: U32s,
    ) {
        let closer = received
            & Mask(each(|l| {
                let (d, best) = (d2.0[l], self.nearest_d2.0[l]);
                (d < best) | ((d == best) & (s.0[l] < self.nearest.0[l]))
            }));
        self.light(params, received, phi, sender_bit);
        self.hold(params, closer, sent);
        self.nearest_d2 = closer.select(d2, self.nearest_d2);
        self.nearest = closer.select_u32(s, self.nearest);
    }

    /// A received signal's sensor bit and sender bit.
    #[inline(always)]
    fn light(&mut self, params: &Params, received: Mask, phi: F32s, sender_bit: U32s) {
        let sensor = nearest_sensors(phi, &params.sensor_bearing_rad);
        let none = U32s::splat(0);
        self.sensors = self.sensors | received.select_u32(sensor.map(|k| 1 << k), none);
        self.senders = self.senders | received.select_u32(sender_bit, none);
    }

    /// SPEC §11: a signal `received` at relative bearing `phi` from d' =
    /// `heard_at` raises its sensor's I_S to q = 1 − 0.5·min(max(d'·k, 0), 1).
    #[inline(always)]
    fn sound(&mut self, params: &Params, received: Mask, phi: F32s, heard_at: F32s) {
        let sensor = nearest_sensors(phi, &params.sensor_bearing_rad);
        for l in 0..LANES {
            if received.0[l] {
                let q = range_level(params, heard_at.0[l]);
                let level = &mut self.strength[sensor.0[l] as usize].0[l];
                *level = level.max(q);
            }
        }
    }

    /// Holds message `sent` (or the ablation's fixed one) where `take`.
    #[inline(always)]
    fn hold(&mut self, params: &Params, take: Mask, sent: U32s) {
        let sent = if params.received_message == AS_SENT {
            sent
        } else {
            U32s::splat(params.received_message)
        };
        self.message = take.select_u32(sent, self.message);
    }

    #[inline(always)]
    pub(in crate::cpu) fn write(self, params: &Params, me: &mut RobotLanes) {
        if params.sensing == SENSING_RANGE {
            self.write_as::<true>(me)
        } else {
            self.write_as::<false>(me)
        }
    }

    /// `write` where the caller knows the sensing kind (`RANGE`), so that
    /// under binary sensing nothing of I_S is kept.
    #[inline(always)]
    pub(in crate::cpu) fn write_as<const RANGE: bool>(self, me: &mut RobotLanes) {
        me.sensors = self.sensors;
        if RANGE {
            me.strength = self.strength;
        }
        me.senders = self.senders;
        me.message_in = self.message;
    }
}

/// The medium drops a candidate sent in `slot`: the receiver emits in its
/// own slot (half-duplex), or another candidate shares it (slotted).
#[inline(always)]
pub(in crate::cpu) fn drowned(
    params: &Params,
    emitting: Mask,
    slot: U32s,
    my_slot: U32s,
    collided: U32s,
) -> Mask {
    let mut blocked = Mask::splat(false);
    if params.medium != MEDIUM_IDEAL {
        blocked = emitting & slot.eq(my_slot);
    }
    if params.medium == MEDIUM_SLOTTED {
        blocked = blocked | U32s(each(|l| collided.0[l] >> slot.0[l])).bit(0);
    }
    blocked
}

/// The noisy bearing of a candidate relative to the receiver's heading.
#[inline(always)]
pub(in crate::cpu) fn relative_bearing(
    params: &Params,
    c: &Candidate,
    bearing: F32s,
    heading: F32s,
) -> F32s {
    let noise = c
        .bearing_draw
        .map_f32(|x| (2.0 * unit(x) - 1.0) * params.bearing_noise_rad);
    wrap_pi((bearing - heading) + noise)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::lanes::LANES;

    #[test]
    fn wrap_pi_is_the_loop_one_angle_at_a_time() {
        // The scalar reduction of SPEC §3 (add 2π while at most −π, then
        // subtract it once above π), against the lanes' selects: on angles
        // around every multiple of π from −5π to 3π, the boundaries to the
        // last ulp, and NaN.
        fn one(mut phi: f32) -> f32 {
            while phi <= -PI {
                phi += TAU;
            }
            if phi > PI {
                phi -= TAU;
            }
            phi
        }
        let mut angles = vec![f32::NAN, 0.0, -0.0];
        for k in -5..=3 {
            let at = k as f32 * PI;
            if k != 0 {
                let ulp = |d: i32| f32::from_bits(at.to_bits().wrapping_add_signed(d));
                angles.extend([at, ulp(1), ulp(-1)]);
            }
            angles.extend((1..40).map(|i| at + 0.05 * i as f32 - 1.0));
        }
        angles.retain(|a| !(*a < -5.0 * PI || *a > 3.0 * PI));
        for chunk in angles.chunks(LANES) {
            let phi = F32s(each(|l| chunk.get(l).copied().unwrap_or(0.0)));
            let wrapped = wrap_pi(phi);
            for (l, &a) in chunk.iter().enumerate() {
                assert_eq!(wrapped.0[l].to_bits(), one(a).to_bits(), "{a}");
            }
        }
    }
}
