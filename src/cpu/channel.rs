//! SPEC §3 "Per step": which emitted signals each receiver picks up, on
//! which sensor, and the message it latches. Twin: shaders/channel.wgsl.

use std::f32::consts::{FRAC_PI_8, PI, TAU};

use super::lanes::{each, F32s, Mask, U32s};
use super::random::{pair_draw, KeyLanes};
use super::robot::RobotLanes;
use crate::model::params::{AS_SENT, MEDIUM_IDEAL, MEDIUM_SLOTTED, MESSAGE_HEADING};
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
/// bearing φ, scanning S1..S8 and keeping the first minimum.
#[inline(always)]
pub fn nearest_sensor(phi: f32, bearings: &[f32; 8]) -> u32 {
    let mut best = 0;
    let mut best_d = crate::model::metrics::angular_distance(phi, bearings[0]);
    for (i, &b) in bearings.iter().enumerate().skip(1) {
        let d = crate::model::metrics::angular_distance(phi, b);
        if d < best_d {
            best = i as u32;
            best_d = d;
        }
    }
    best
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
/// within ±22.5° and counting counter-clockwise, as its Gray code.
#[inline(always)]
pub fn heading_message(sender: f32, receiver: f32, noise: f32) -> u32 {
    let mut delta = ((sender - receiver) + noise) + FRAC_PI_8;
    while delta < 0.0 {
        delta += TAU;
    }
    while delta >= TAU {
        delta -= TAU;
    }
    let k = ((delta * FOUR_OVER_PI).floor() as u32).min(7);
    k ^ (k >> 1)
}

/// `heading_message` lane by lane: each loop runs as selects while some
/// lane still needs it, so every lane takes the scalar function's steps.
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
}

impl Default for Candidate {
    fn default() -> Self {
        Candidate {
            mask: Mask::splat(false),
            bearing_draw: U32s::splat(0),
            loss_draw: U32s::splat(0),
            heading_draw: U32s::splat(0),
        }
    }
}

/// What a received signal's message reads as, before the ablation of
/// `received_message`: the sender's bits `sent`, or with `HEADING`
/// (`message = heading`, chosen once a trial: `receive` and
/// `receive_block` are compiled for each) the sector of its heading
/// `sender()` relative to `receiver`.
#[inline(always)]
pub(in crate::cpu) fn carried<const HEADING: bool>(
    params: &Params,
    c: &Candidate,
    sent: U32s,
    sender: impl FnOnce() -> F32s,
    receiver: F32s,
) -> U32s {
    if !HEADING {
        return sent;
    }
    let noise = c.heading_draw.map_f32(|w| compass_noise(params, w));
    heading_messages(sender(), receiver, noise)
}

/// Sets every robot's `sensors`, `senders` and latched `message_in` for step `t` from
/// who emits (`emitting`, `message_out`) and in which slot.
/// `scratch` holds one `Candidate` per robot. `HEADING`: whether
/// `params.message` is MESSAGE_HEADING (`receive_any` picks it).
#[inline(always)]
pub fn receive<const HEADING: bool>(
    params: &Params,
    geometry: &Geometry,
    keys: &KeyLanes,
    t: u32,
    slots: &[U32s],
    robots: &mut [RobotLanes],
    scratch: &mut [Candidate],
) {
    let n = robots.len();
    let range = F32s::splat(params.range_m);
    for r in 0..n {
        // Pass 1: candidates (emitting, in range with distance noise, in sight),
        // and per lane which slots hold one candidate or more than one.
        // Only r's earshot can hold a candidate (SPEC §3), so only it is
        // visited: scratch[k] is the k-th sender of r's earshot.
        let (earshot, pairs) = (geometry.earshot(r), geometry.earshot_pairs(r));
        let mut seen = U32s::splat(0);
        let mut collided = U32s::splat(0);
        for (k, &s) in earshot.iter().enumerate() {
            let s = s as usize;
            scratch[k].mask = Mask::splat(false);
            if !robots[s].emitting.any() {
                continue;
            }
            let pair = pairs[k];
            let [x, y, z, w] = pair_draw(keys, t, r as u32, s as u32);
            let noise = y.map_f32(|y| (2.0 * unit(y) - 1.0) * params.distance_noise_m);
            let mask = robots[s].emitting & (F32s::splat(pair.distance_m) + noise).lt(range);
            let bit = slots[s].map(|k| 1 << k);
            collided = collided | mask.select_u32(seen & bit, U32s::splat(0));
            seen = seen | mask.select_u32(bit, U32s::splat(0));
            scratch[k] = Candidate {
                mask,
                bearing_draw: x,
                loss_draw: z,
                heading_draw: if HEADING { w } else { U32s::splat(0) },
            };
        }

        // Pass 2: in r's distance ranking, so the first received sets the message.
        let me = robots[r];
        let mut heard = Heard::new(me.message_in);
        for (k, &s) in earshot.iter().enumerate() {
            let s = s as usize;
            let c = scratch[k];
            if !c.mask.any() {
                continue;
            }
            let pair = pairs[k];
            let blocked = drowned(params, me.emitting, slots[s], slots[r], collided);
            let kept = c
                .loss_draw
                .map_f32(unit)
                .ge(F32s::splat(pair.loss_probability));
            let received = c.mask & !blocked & kept;
            if !received.any() {
                continue;
            }
            let phi = relative_bearing(params, &c, F32s::splat(pair.bearing_rad), me.heading);
            let sender_bit = U32s::splat(if s < 32 { 1 << s } else { 0 });
            let sender = robots[s].heading;
            let sent = carried::<HEADING>(params, &c, robots[s].message_out, || sender, me.heading);
            heard.add(params, received, phi, sender_bit, sent);
        }
        heard.write(&mut robots[r]);
    }
}

/// `receive` for the message kind of `params`, chosen once a call.
#[inline(always)]
pub fn receive_any(
    params: &Params,
    geometry: &Geometry,
    keys: &KeyLanes,
    t: u32,
    slots: &[U32s],
    robots: &mut [RobotLanes],
    scratch: &mut [Candidate],
) {
    if params.message == MESSAGE_HEADING {
        receive::<true>(params, geometry, keys, t, slots, robots, scratch)
    } else {
        receive::<false>(params, geometry, keys, t, slots, robots, scratch)
    }
}

/// Pass 2's running result for one receiver in each lane.
pub(in crate::cpu) struct Heard {
    sensors: U32s,
    senders: U32s,
    message: U32s,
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
    pub(in crate::cpu) fn write(self, me: &mut RobotLanes) {
        me.sensors = self.sensors;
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
