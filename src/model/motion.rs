//! SPEC §10: robots that drive. The per-step geometry, the kinematics,
//! the collisions and the measures K and Φ, each an f32 function written
//! operation by operation (no fused multiply-add, no platform call) so that
//! both CPU mappings and the shaders (shaders/motion.wgsl) compute the
//! same bits. The neighbour cells (`Cells`) let a robot-step visit only
//! the robots near it.

use std::f32::consts::TAU;

use super::metrics::sin_cos;
use super::Params;

/// SPEC §10 `atan2(y, x)` ∈ [−π, π]: Cephes' atanf on the ratio of the
/// smaller to the larger magnitude, one division a call.
#[inline(always)]
pub fn atan2(y: f32, x: f32) -> f32 {
    let (ax, ay) = (x.abs(), y.abs());
    if ax == 0.0 && ay == 0.0 {
        return 0.0;
    }
    let swap = ay > ax;
    let (n, m) = if swap { (ax, ay) } else { (ay, ax) };
    let (b, t) = if n > 0.414_213_57 * m {
        (std::f32::consts::FRAC_PI_4, (n - m) / (n + m))
    } else {
        (0.0, n / m)
    };
    let w = t * t;
    let mut a = b
        + ((((8.053_744_6e-2 * w - 1.387_768_5e-1) * w + 1.997_771_1e-1) * w - 3.333_295e-1)
            * w
            * t
            + t);
    if swap {
        a = std::f32::consts::FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = std::f32::consts::PI - a;
    }
    if y < 0.0 {
        a = -a;
    }
    a
}

/// A position in the plane, f32 state under drive.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Point {
    pub x: f32,
    pub y: f32,
}

/// Sender `s` as receiver `r` sees it at one step (SPEC §10 "Geometry, per
/// step"): the offset and its square length.
#[derive(Clone, Copy, Debug, Default)]
pub struct Offset {
    pub dx: f32,
    pub dy: f32,
    pub d2: f32,
}

impl Offset {
    #[inline(always)]
    pub fn between(r: Point, s: Point) -> Offset {
        let (dx, dy) = (s.x - r.x, s.y - r.y);
        Offset {
            dx,
            dy,
            d2: dx * dx + dy * dy,
        }
    }

    /// Third robot `k` hides s from r: its centre closer than R to the
    /// segment, its projection strictly inside.
    #[inline(always)]
    pub fn hidden_by(&self, params: &Params, r: Point, k: Point) -> bool {
        let (ex, ey) = (k.x - r.x, k.y - r.y);
        let p = ex * self.dx + ey * self.dy;
        let q = ex * self.dy - ey * self.dx;
        0.0 < p && p < self.d2 && q * q < params.body_radius2_m2 * self.d2
    }

    /// The world bearing b_rs.
    #[inline(always)]
    pub fn bearing(&self) -> f32 {
        atan2(self.dy, self.dx)
    }
}

/// p_loss at distance `d` (SPEC §10).
#[inline(always)]
pub fn loss_probability(params: &Params, d: f32) -> f32 {
    params.loss_near
        + params.loss_span * ((d - params.loss_near_m) * params.loss_slope).clamp(0.0, 1.0)
}

/// Adds 2π below 0, then subtracts it at 2π and above (SPEC §5 step 4).
#[inline(always)]
pub fn wrap_tau(theta: f32) -> f32 {
    let theta = if theta < 0.0 { theta + TAU } else { theta };
    if theta >= TAU {
        theta - TAU
    } else {
        theta
    }
}

/// SPEC §11 "Proximity sensors": the gap between two bodies whose centres
/// are `o` apart, d − 2R; a body is seen where it is under P + σ_p
/// (`Params::proximity_reach_m`).
#[inline(always)]
pub fn body_gap(params: &Params, o: &Offset) -> f32 {
    o.d2.sqrt() - params.contact_m
}

/// SPEC §11: whether proximity sensor `j`'s aperture holds bearing `phi`.
#[inline(always)]
pub fn in_aperture(params: &Params, phi: f32, j: usize) -> bool {
    super::metrics::angular_distance(phi, params.sensor_bearing_rad[j])
        < params.proximity_aperture_rad
}

/// SPEC §11: the reading x_j of a sensor whose nearest body is `gap`
/// away (infinite: none), its draw word `u`.
#[inline(always)]
pub fn proximity_reading(params: &Params, gap: f32, u: u32) -> f32 {
    let n = (2.0 * super::random::unit(u) - 1.0) * params.proximity_noise_m;
    let x = proximity_level(params, gap + n);
    // (A select, so that lanes of it vectorise; x is 0 there anyway.)
    if gap == f32::INFINITY {
        0.0
    } else {
        x
    }
}

/// SPEC §11: the proximity input x = min(max(1 − g'/P, 0), 1) of a sensor
/// that senses its nearest body at gap g' (the simulator's g_j + n_j; on
/// a robot, the gap its calibrated reading gives).
#[inline(always)]
pub fn proximity_level(params: &Params, sensed_gap: f32) -> f32 {
    // As SPEC §11, shaders/motion.wgsl and the C export spell it.
    #[allow(clippy::manual_clamp)]
    (1.0 - sensed_gap / params.proximity_m).max(0.0).min(1.0)
}

/// SPEC §11 "Range on the IR channel": the sensor input q = 1 −
/// 0.5·min(max(d'·k, 0), 1) of a signal whose sender sounded d' away.
#[inline(always)]
pub fn range_level(params: &Params, heard_at: f32) -> f32 {
    // As SPEC §11, shaders/channel.wgsl and the C export spell it.
    #[allow(clippy::manual_clamp)]
    let t = (heard_at * params.range_scale).max(0.0).min(1.0);
    1.0 - 0.5 * t
}

/// SPEC §11 "The speed output": o_s as the forward step reads it, 0 below
/// 2⁻²⁴ so that no subnormal reaches a position.
#[inline(always)]
pub fn speed_share(o_s: f32) -> f32 {
    if o_s < f32::powi(2.0, -24) {
        0.0
    } else {
        o_s
    }
}

/// The forward step V_t of a robot whose speed output reads `speed`
/// (`speed_share`): V · o_s under `controller.speed_output`, else V.
#[inline(always)]
pub fn forward_step(params: &Params, speed: f32) -> f32 {
    if params.speed_output != 0 {
        params.step_m * speed
    } else {
        params.step_m
    }
}

/// SPEC §10 "Kinematics": the heading after the step and the proposed
/// centre, from the noisy command c' (`cpu::kinematics::noisy_command`)
/// and the forward step `v` (`forward_step`).
#[inline(always)]
pub fn drive(params: &Params, heading: f32, at: Point, c: f32, v: f32) -> (f32, Point) {
    let a = params.steer_share * c;
    let turn = (((2.0 * a) * params.max_wheel_speed_m_s) / params.axle_m) * params.dt_s;
    let (sn, cs) = sin_cos(wrap_tau(heading + 0.5 * turn));
    let proposal = Point {
        x: at.x + v * cs,
        y: at.y + v * sn,
    };
    (wrap_tau(heading + turn), proposal)
}

/// Squared distance of two centres, each square one product.
#[inline(always)]
pub fn distance2(a: Point, b: Point) -> f32 {
    let (u, v) = (a.x - b.x, a.y - b.y);
    u * u + v * v
}

/// SPEC §10 "Collisions": robot i's proposal `mine` is blocked by robot j
/// at `other` proposing `theirs`.
#[inline(always)]
pub fn blocks(params: &Params, mine: Point, other: Point, theirs: Point) -> bool {
    // `|`, not `||`: both tests, no branch, so that lanes vectorise.
    (distance2(mine, other) < params.contact2_m2) | (distance2(mine, theirs) < params.contact2_m2)
}

/// The squared distance within which a robot can be heard or hide a
/// sender (SPEC §10: a candidate within range + distance noise, an
/// occluder of it within that plus R; 1 mm wider against f32 rounding).
pub fn hearing_reach2(params: &Params) -> f32 {
    let reach = (params.hear2_m2 as f64).sqrt()
        + (params.body_radius2_m2 as f64).sqrt()
        + super::params::CUTOFF_MARGIN_M;
    (reach * reach) as f32
}

/// The squared distance within which a robot can block another's move
/// (SPEC §10 "Collisions": 2R + 2V, 1 mm wider against f32 rounding).
pub fn blocker_reach2(params: &Params) -> f32 {
    let reach = (params.contact2_m2 as f64).sqrt()
        + 2.0 * params.step_m as f64
        + super::params::CUTOFF_MARGIN_M;
    (reach * reach) as f32
}

/// Travel Φ of SPEC §10 from the centres at T/2 and at T, in robot order.
pub fn travel(params: &Params, steps: u32, half: &[Point], end: &[Point]) -> f32 {
    let moves = half.iter().zip(end).map(|(h, e)| (e.x - h.x, e.y - h.y));
    travel_of_moves(params, steps, moves)
}

/// Φ from each robot's move over the second half, (x(T) − x(T/2),
/// y(T) − y(T/2)) in robot order: the GPU's swarm layout leaves them.
pub fn travel_of_moves(
    params: &Params,
    steps: u32,
    moves: impl ExactSizeIterator<Item = (f32, f32)>,
) -> f32 {
    if params.step_m == 0.0 {
        return 0.0;
    }
    let robots = moves.len();
    let (mut dx, mut dy) = (0.0f32, 0.0f32);
    for (x, y) in moves {
        dx += x;
        dy += y;
    }
    let most = (robots as f32 * params.step_m) * (steps / 2) as f32;
    ((dx * dx + dy * dy).sqrt() / most).min(1.0)
}

/// F_e under `measure = flock` and `flock-cluster`: Φ times the mean of
/// the terms (`term_sum`, the sum of K(t + 1) for t in T/2..T, or of C on
/// the `fitness_terms` samples, in ascending t).
pub fn flock(travel: f32, term_sum: f32, terms: u32) -> f32 {
    travel * (term_sum / terms as f32)
}

/// K of one group: the share of robots with another within range_m.
#[inline(always)]
pub fn share_not_alone(robots: usize, not_alone: usize) -> f32 {
    not_alone as f32 / robots as f32
}

/// K of one group on `centres` (robot order), through the neighbour cells.
pub fn not_alone(params: &Params, centres: &[Point]) -> f32 {
    let mut cells = Cells::new(params);
    cells.fill(centres);
    let count = centres
        .iter()
        .enumerate()
        .filter(|&(i, &p)| {
            cells
                .around(p)
                .any(|j| j as usize != i && distance2(p, centres[j as usize]) < params.range2_m2)
        })
        .count();
    share_not_alone(centres.len(), count)
}

/// C: the share of robots in the largest connected component of the graph
/// "centres within range_m" (the Rg2 test of K), by union–find over the
/// neighbour cells.
pub fn largest_cluster(params: &Params, centres: &[Point]) -> f32 {
    let n = centres.len();
    if n == 0 {
        return 0.0;
    }
    let mut cells = Cells::new(params);
    cells.fill(centres);
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            let up = parent[parent[i as usize] as usize];
            parent[i as usize] = up;
            i = up;
        }
        i
    }
    for (i, &p) in centres.iter().enumerate() {
        for j in cells.around(p) {
            if (j as usize) > i && distance2(p, centres[j as usize]) < params.range2_m2 {
                let (a, b) = (root(&mut parent, i as u32), root(&mut parent, j));
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut sizes = vec![0u32; n];
    for i in 0..n as u32 {
        sizes[root(&mut parent, i) as usize] += 1;
    }
    *sizes.iter().max().expect("n > 0") as f32 / n as f32
}

/// How often `fitness.measure = flock-cluster` takes C: on every fifth
/// step's centres, p(5), p(10), …, as the analysis samples C (SPEC §10).
pub const CLUSTER_EVERY: u32 = 5;

/// Whether step t's term enters F_e under flock-cluster: t in the second
/// half and p(t + 1) one of C's samples.
#[inline(always)]
pub fn cluster_step(steps: u32, t: u32) -> bool {
    t >= steps / 2 && (t + 1).is_multiple_of(CLUSTER_EVERY)
}

/// The samples of C in the second half: the multiples of
/// `CLUSTER_EVERY` in (T/2, T].
pub fn cluster_samples(steps: u32) -> u32 {
    steps / CLUSTER_EVERY - (steps / 2) / CLUSTER_EVERY
}

/// How many terms F_e's sum holds: the samples of C under flock-cluster,
/// T/2 under every other measure.
pub fn fitness_terms(params: &Params, steps: u32) -> u32 {
    if params.fitness_measure == super::params::MEASURE_FLOCK_CLUSTER {
        cluster_samples(steps)
    } else {
        steps / 2
    }
}

/// The neighbour cells of one group at one step: a hashed grid of squares
/// of side `Params::cell_m`, its buckets filled by a counting sort in robot
/// order, so that a bucket lists its robots by index whatever the order of
/// filling. Every robot within `cell_m` of a point lies in one of the
/// point's 3 × 3 cells; `around` visits their buckets once each.
#[derive(Clone, Debug, Default)]
pub struct Cells {
    cell_m: f32,
    mask: u32,
    /// Bucket b's robots are `members[starts[b]..starts[b + 1]]`, and
    /// their centres `points[…]` beside them.
    starts: Vec<u32>,
    members: Vec<u32>,
    points: Vec<Point>,
}

/// The skin of the swarm mapping's neighbour lists under drive: a list
/// holds the robots within `cell_m` + skin of a robot when it is built and
/// serves every step until some robot has moved half the skin from where it
/// stood then (a Verlet list). About 16 steps' travel, between 5 % and
/// 25 % of `cell_m`.
pub fn list_skin_m(params: &Params) -> f32 {
    (16.0 * params.step_m).clamp(0.05 * params.cell_m, 0.25 * params.cell_m)
}

/// The cell size and reach of those lists.
pub fn list_reach_m(params: &Params) -> f32 {
    params.cell_m + list_skin_m(params)
}

/// The most robots the 3 × 3 cells of `list_reach_m` around a point can
/// list: discs of radius R that never overlap fill at most the hexagonal
/// packing's share π/√12 of the cells' area, and the buckets that other
/// cells share add about one a bucket.
pub fn most_around(params: &Params) -> u64 {
    let area = 9.0 * (list_reach_m(params) as f64).powi(2);
    let packed = area / (12f64.sqrt() * params.body_radius2_m2 as f64);
    (packed.ceil() as u64 + 9).min(params.robots as u64)
}

/// The bytes a group's per-step state under drive can take at its densest
/// (the swarm mapping's: every robot's list of the robots around it, 8
/// bytes an entry (robot and distance); its snapshot (centre, what it
/// sends and from where, proposal: 32), its centre when the lists were
/// built and at T/2 (16), its place in the cells (12); each bucket's
/// start, twice while binning), so that a size that cannot fit is refused
/// up front.
pub fn step_state_bytes(params: &Params) -> u64 {
    let n = params.robots as u64;
    n * (8 * most_around(params) + 60) + 8 * buckets(params.robots) as u64
}

/// The buckets of a group of `robots`: the power of two at or above N
/// (at least 2).
pub fn buckets(robots: u32) -> u32 {
    robots.next_power_of_two().max(2)
}

/// The cell of a coordinate: ⌊x / cell_m⌋.
#[inline(always)]
fn cell_of(x: f32, cell_m: f32) -> i32 {
    (x / cell_m).floor() as i32
}

/// The bucket of cell (cx, cy) of `mask + 1` buckets.
#[inline(always)]
fn bucket_of(cx: i32, cy: i32, mask: u32) -> u32 {
    ((cx as u32).wrapping_mul(0x9E37_79B1) ^ (cy as u32).wrapping_mul(0x85EB_CA77)) & mask
}

impl Cells {
    /// Cells of `params.cell_m`.
    pub fn new(params: &Params) -> Cells {
        Cells::sized(params.robots, params.cell_m)
    }

    /// Cells of `cell_m` for `robots`.
    pub fn sized(robots: u32, cell_m: f32) -> Cells {
        let b = buckets(robots);
        Cells {
            cell_m,
            mask: b - 1,
            starts: vec![0; b as usize + 1],
            members: vec![0; robots as usize],
            points: vec![Point::default(); robots as usize],
        }
    }

    fn bucket(&self, p: Point) -> u32 {
        bucket_of(
            cell_of(p.x, self.cell_m),
            cell_of(p.y, self.cell_m),
            self.mask,
        )
    }

    /// Bins `positions` (robot order) afresh.
    pub fn fill(&mut self, positions: &[Point]) {
        self.starts.iter_mut().for_each(|s| *s = 0);
        for &p in positions {
            let b = self.bucket(p) as usize;
            self.starts[b + 1] += 1;
        }
        for b in 1..self.starts.len() {
            self.starts[b] += self.starts[b - 1];
        }
        let mut next = self.starts.clone();
        for (i, &p) in positions.iter().enumerate() {
            let b = self.bucket(p) as usize;
            self.members[next[b] as usize] = i as u32;
            self.points[next[b] as usize] = p;
            next[b] += 1;
        }
    }

    /// The distinct buckets of the 3 × 3 cells around `p`.
    fn buckets_around(&self, p: Point) -> ([u32; 9], usize) {
        let (cx, cy) = (cell_of(p.x, self.cell_m), cell_of(p.y, self.cell_m));
        let mut found = [0u32; 9];
        let mut count = 0;
        for dy in -1..=1 {
            for dx in -1..=1 {
                let b = bucket_of(cx.wrapping_add(dx), cy.wrapping_add(dy), self.mask);
                if !found[..count].contains(&b) {
                    found[count] = b;
                    count += 1;
                }
            }
        }
        (found, count)
    }

    /// Every robot of the 3 × 3 cells around `p` (and of any cell sharing
    /// their buckets), each once: a superset of those within `cell_m`.
    pub fn around(&self, p: Point) -> impl Iterator<Item = u32> + '_ {
        self.around_buckets(p)
            .flat_map(|(robots, _)| robots)
            .copied()
    }

    /// `around`, a bucket's robots at a time, with their centres.
    pub fn around_buckets(&self, p: Point) -> impl Iterator<Item = (&[u32], &[Point])> + '_ {
        let (found, count) = self.buckets_around(p);
        (0..count).map(move |k| {
            let b = found[k] as usize;
            let members = self.starts[b] as usize..self.starts[b + 1] as usize;
            (&self.members[members.clone()], &self.points[members])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::random::unit;
    use super::*;

    fn bits(x: u32) -> f32 {
        f32::from_bits(x)
    }

    #[test]
    fn sin_cos_meets_the_specs_vectors() {
        for (x, s, c) in [
            (0x3a83126f, 0x3a83126e, 0x3f7ffff8),
            (0x3f800000, 0x3f576aa4, 0x3f0a5140),
            (0x40200000, 0x3f193579, 0xbf4d17bf),
            (0x40490fdb, 0xb3bbbd2e, 0xbf800000),
            (0x40b00000, 0xbf349e4a, 0x3f356b62),
            (0x40c90fda, 0xb4a22169, 0x3f800000),
        ] {
            let (sn, cs) = sin_cos(bits(x));
            assert_eq!((sn.to_bits(), cs.to_bits()), (s, c), "x = {x:08x}");
        }
    }

    #[test]
    fn atan2_meets_the_specs_vectors() {
        for (y, x, a) in [
            (0x3dcccccd, 0x3e800000, 0x3ec2d1bb),
            (0x3e4ccccd, 0xbd4ccccd, 0x3fe86b51),
            (0xbcf5c28f, 0xbe4ccccd, 0xc03f8871),
            (0xbe800000, 0x3c23d70a, 0xbfc3f1d5),
            (0x00000000, 0xbdcccccd, 0x40490fdb),
            (0xb3d6bf95, 0xbdcccccd, 0xc0490fd7),
        ] {
            assert_eq!(atan2(bits(y), bits(x)).to_bits(), a, "({y:08x}, {x:08x})");
        }
        assert_eq!(atan2(0.0, 0.0), 0.0);
    }

    #[test]
    fn atan2_is_within_3_ulp_of_the_library() {
        let mut v = 12345u32;
        let mut draw = || {
            v = super::super::random::pcg4d([v, 1, 2, 3])[0];
            (unit(v) * 2.0 - 1.0) * 0.5
        };
        for _ in 0..100_000 {
            let (y, x) = (draw(), draw());
            let ours = atan2(y, x);
            let exact = (y as f64).atan2(x as f64) as f32;
            let ulps = (ours.to_bits() as i64 - exact.to_bits() as i64).abs();
            assert!(ulps <= 3, "atan2({y}, {x}) = {ours}, library {exact}");
        }
    }

    #[test]
    fn cells_list_every_robot_near_a_point_once() {
        let config = crate::config::Config::default();
        let params = Params::new(&config);
        let mut v = 7u32;
        let mut draw = || {
            v = super::super::random::pcg4d([v, 9, 9, 9])[0];
            unit(v) * 3.0 - 1.5
        };
        let positions: Vec<Point> = (0..200)
            .map(|_| Point {
                x: draw(),
                y: draw(),
            })
            .collect();
        let mut cells = Cells::new(&Params {
            robots: 200,
            ..params
        });
        cells.fill(&positions);
        for &p in &positions {
            let mut seen: Vec<u32> = cells.around(p).collect();
            let near: Vec<u32> = (0..200u32)
                .filter(|&j| distance2(p, positions[j as usize]) < params.cell_m * params.cell_m)
                .collect();
            assert!(near.iter().all(|j| seen.contains(j)));
            let all = seen.len();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), all, "a robot listed twice");
        }
    }
}
