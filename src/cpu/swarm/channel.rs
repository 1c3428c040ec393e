//! SPEC §3 for the swarm mapping: each block of LANES receivers walks its
//! earshots side by side. The arithmetic per lane and its order are
//! `cpu::channel::receive`'s, so the same bits.

use crate::cpu::channel::{carried, drowned, relative_bearing, Candidate, Heard};
use crate::cpu::lanes::{each, F32s, Mask, U32s, LANES};
use crate::cpu::random::{pair_draws, KeyLanes};
use crate::cpu::robot::RobotLanes;
use crate::model::geometry::Pair;
use crate::model::random::unit;
use crate::model::{Geometry, Params};

/// The earshots of each block of LANES receivers side by side, for the
/// swarm mapping (src/cpu/swarm/mod.rs): entry k of block b holds the k-th
/// sender of each lane's receiver, nearest first, and what the receiver
/// knows of it. A block runs as many entries as its longest earshot, so
/// the robots take their places in the blocks by earshot size, largest
/// first (ties by index): a block's lanes then have earshots of one size,
/// save where the size changes. Past a receiver's own earshot (and for
/// lanes past the last robot) the sender is robot N, which never emits.
pub struct BlockEarshot {
    /// The robot in each lane of each block, N past the last robot: the
    /// robot at place p is `robots[p / LANES].0[p % LANES]`.
    pub robots: Vec<U32s>,
    /// Block b's entries are `starts[b]..starts[b + 1]`.
    starts: Vec<usize>,
    senders: Vec<U32s>,
    /// The senders' places, where their signals are; robot N's is the
    /// place after the last block's.
    places: Vec<U32s>,
    distance: Vec<F32s>,
    bearing: Vec<F32s>,
    loss: Vec<F32s>,
    /// The most entries of any block: the scratch `receive_block` needs.
    pub longest: usize,
}

impl BlockEarshot {
    pub fn new(geometry: &Geometry) -> BlockEarshot {
        let n = geometry.robots as usize;
        let mut by_size: Vec<u32> = (0..n as u32).collect();
        let curve = z_order(&geometry.positions);
        by_size.sort_by_key(|&r| {
            let r = r as usize;
            (std::cmp::Reverse(geometry.earshot(r).len()), curve[r])
        });
        let silent = n.div_ceil(LANES) * LANES;
        let mut place = vec![silent as u32; n + 1];
        for (p, &r) in by_size.iter().enumerate() {
            place[r as usize] = p as u32;
        }
        let mut table = BlockEarshot {
            robots: vec![],
            starts: vec![0],
            senders: vec![],
            places: vec![],
            distance: vec![],
            bearing: vec![],
            loss: vec![],
            longest: 0,
        };
        for first in (0..n).step_by(LANES) {
            let robots = U32s(each(|l| {
                by_size.get(first + l).copied().unwrap_or(n as u32)
            }));
            let lanes: [(&[u32], &[Pair]); LANES] = each(|l| match robots.0[l] as usize {
                r if r < n => (geometry.earshot(r), geometry.earshot_pairs(r)),
                _ => (&[][..], &[][..]),
            });
            let longest = lanes.iter().map(|(e, _)| e.len()).max().unwrap_or(0);
            for k in 0..longest {
                let pair = |l: usize| lanes[l].1.get(k).copied().unwrap_or_default();
                let senders = U32s(each(|l| lanes[l].0.get(k).copied().unwrap_or(n as u32)));
                table.places.push(senders.map(|s| place[s as usize]));
                table.senders.push(senders);
                table.distance.push(F32s(each(|l| pair(l).distance_m)));
                table.bearing.push(F32s(each(|l| pair(l).bearing_rad)));
                table.loss.push(F32s(each(|l| pair(l).loss_probability)));
            }
            table.robots.push(robots);
            table.starts.push(table.senders.len());
            table.longest = table.longest.max(longest);
        }
        table
    }

    /// `by_place`, a value for each of places 0..N, in robot order.
    pub fn by_robot(&self, by_place: &[f32]) -> Vec<f32> {
        let mut by_robot = vec![0.0; by_place.len()];
        let robots = self.robots.iter().flat_map(|b| b.0);
        for (r, &x) in robots.zip(by_place) {
            by_robot[r as usize] = x;
        }
        by_robot
    }
}

/// Each robot's place on a Z-order curve through the layout (cells of 1
/// cm, bits of x and y interleaved): robots close on the curve are close
/// in the arena, so a block of them shares senders.
fn z_order(positions: &[glam::DVec2]) -> Vec<u64> {
    let low = positions
        .iter()
        .fold(glam::DVec2::MAX, |low, &p| low.min(p));
    let spread = |v: u32| (0..32).fold(0u64, |z, i| z | u64::from(v >> i & 1) << (2 * i));
    positions
        .iter()
        .map(|&p| {
            let cell = ((p - low) / 0.01).as_uvec2();
            spread(cell.x) | spread(cell.y) << 1
        })
        .collect()
}

/// What a robot sends at this step, packed for the swarm mapping:
/// bit 0 emits, bits 1–3 the message, bits 4–6 the slot.
#[inline(always)]
pub fn signal(emitting: bool, message: u32, slot: u32) -> u32 {
    u32::from(emitting) | message << 1 | slot << 4
}

/// What every place sends at a step in the swarm mapping, then robot N
/// (silent): its packed `signal`, and its heading (for heading messages).
#[derive(Clone, Copy)]
pub struct Broadcast<'a> {
    pub signals: &'a [u32],
    pub headings: &'a [f32],
}

/// `receive` for the swarm mapping: the lanes are the receivers of block
/// `block` of `earshot`, and `sent` what each place sends. The lanes walk their own earshots side by
/// side, the k-th sender of each at once; per lane the arithmetic and its
/// order are `receive`'s, so the same bits. `scratch` holds a candidate
/// and its senders' signals for each entry of a block.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn receive_block<const HEADING: bool>(
    params: &Params,
    earshot: &BlockEarshot,
    keys: &KeyLanes,
    t: u32,
    block: usize,
    sent: Broadcast,
    me: &mut RobotLanes,
    scratch: &mut [(Candidate, U32s)],
) {
    let range = F32s::splat(params.range_m);
    let entries = earshot.starts[block]..earshot.starts[block + 1];
    let receivers = earshot.robots[block];
    let mine = U32s(each(|l| sent.signals[block * LANES + l]));
    let my_slot = mine.map(|x| x >> 4);
    let signal_of = |e: usize| U32s(each(|l| sent.signals[earshot.places[e].0[l] as usize]));

    // Pass 1: candidates, and per lane which slots hold one or more than one.
    let mut seen = U32s::splat(0);
    let mut collided = U32s::splat(0);
    for (e, candidate) in entries.clone().zip(scratch.iter_mut()) {
        let s = earshot.senders[e];
        let signal = signal_of(e);
        let emitting = signal.bit(0);
        candidate.0.mask = Mask::splat(false);
        if !emitting.any() {
            continue;
        }
        let [x, y, z, w] = pair_draws(keys, t, receivers, s);
        let noise = y.map_f32(|y| (2.0 * unit(y) - 1.0) * params.distance_noise_m);
        let mask = emitting & (earshot.distance[e] + noise).lt(range);
        let bit = signal.map(|x| 1 << (x >> 4));
        collided = collided | mask.select_u32(seen & bit, U32s::splat(0));
        seen = seen | mask.select_u32(bit, U32s::splat(0));
        *candidate = (
            Candidate {
                mask,
                bearing_draw: x,
                loss_draw: z,
                heading_draw: if HEADING { w } else { U32s::splat(0) },
            },
            signal,
        );
    }

    // Pass 2: in each receiver's ranking, so the first received sets the message.
    let mut heard = Heard::new(me.message_in);
    for (e, (c, signal)) in entries.zip(scratch.iter()) {
        if !c.mask.any() {
            continue;
        }
        let s = earshot.senders[e];
        let blocked = drowned(
            params,
            me.emitting,
            signal.map(|x| x >> 4),
            my_slot,
            collided,
        );
        let kept = c.loss_draw.map_f32(unit).ge(earshot.loss[e]);
        let received = c.mask & !blocked & kept;
        if !received.any() {
            continue;
        }
        let phi = relative_bearing(params, c, earshot.bearing[e], me.heading);
        let sender_bit = s.map(|s| if s < 32 { 1 << s } else { 0 });
        let heading = || F32s(each(|l| sent.headings[earshot.places[e].0[l] as usize]));
        let bits = carried::<HEADING>(params, c, signal.map(|x| (x >> 1) & 7), heading, me.heading);
        heard.add(params, received, phi, sender_bit, bits);
    }
    heard.write(me);
}
