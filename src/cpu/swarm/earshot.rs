//! SPEC §3 for the swarm mapping: each block of LANES receivers walks its
//! earshots side by side, through the one channel (`cpu::channel::receive`),
//! so the same bits as lanes over groups.

use crate::cpu::channel::{Sender, Senders};
use crate::cpu::lanes::{each, F32s, U32s, LANES};
use crate::model::geometry::Pair;
use crate::model::Geometry;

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
    /// The most entries of any block: the scratch a block's channel needs.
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

/// The channel's senders of block `block` in the swarm mapping: the lanes
/// are its receivers, and each walks its own earshot (in its ranking), the
/// k-th sender of each at once, from what each place sends.
pub struct BlockSenders<'a> {
    pub earshot: &'a BlockEarshot,
    pub block: usize,
    pub sent: Broadcast<'a>,
}

impl BlockSenders<'_> {
    fn entry(&self, e: usize) -> usize {
        self.earshot.starts[self.block] + e
    }

    /// The packed signals of entry e's senders.
    #[inline(always)]
    fn signal(&self, e: usize) -> U32s {
        let places = self.earshot.places[self.entry(e)];
        U32s(each(|l| self.sent.signals[places.0[l] as usize]))
    }

    /// The receivers' own slots.
    pub fn my_slot(&self) -> U32s {
        U32s(each(|l| self.sent.signals[self.block * LANES + l] >> 4))
    }
}

impl Senders for BlockSenders<'_> {
    const RANKED: bool = true;

    fn entries(&self) -> usize {
        self.earshot.starts[self.block + 1] - self.earshot.starts[self.block]
    }

    #[inline(always)]
    fn sender(&mut self, e: usize, _: U32s) -> Option<Sender> {
        let signal = self.signal(e);
        let emitting = signal.bit(0);
        let k = self.entry(e);
        emitting.any().then(|| Sender {
            index: self.earshot.senders[k],
            close: emitting,
            d: self.earshot.distance[k],
            slot: signal.map(|x| x >> 4),
            message: signal.map(|x| (x >> 1) & 7),
        })
    }

    #[inline(always)]
    fn loss(&self, e: usize) -> F32s {
        self.earshot.loss[self.entry(e)]
    }

    #[inline(always)]
    fn bearing(&self, e: usize) -> F32s {
        self.earshot.bearing[self.entry(e)]
    }

    #[inline(always)]
    fn heading(&self, e: usize) -> F32s {
        let places = self.earshot.places[self.entry(e)];
        F32s(each(|l| self.sent.headings[places.0[l] as usize]))
    }
}
