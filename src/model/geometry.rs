//! SPEC §1 layouts and §3 "Static geometry": computed once per layout in
//! f64, rounded once to f32, and shared by both backends.

use std::f64::consts::{PI, TAU};

use glam::DVec2;
use rayon::prelude::*;

use crate::config::{Arena, Config, Layout};
use crate::error::{Error, Result};

/// Robot centres in metres.
pub fn positions(arena: &Arena) -> Result<Vec<DVec2>> {
    let (layout, spacing_m) = (arena.layout, arena.spacing_m);
    let n = arena.robots as usize;
    Ok(match layout {
        Layout::Ring => {
            let rho = spacing_m / (2.0 * (PI / n as f64).sin());
            (0..n)
                .map(|i| {
                    let a = TAU * i as f64 / n as f64;
                    DVec2::new(rho * a.cos(), rho * a.sin())
                })
                .collect()
        }
        Layout::Grid => {
            let columns = ceil_sqrt(n);
            (0..n)
                .map(|i| {
                    DVec2::new(
                        spacing_m * (i % columns) as f64,
                        spacing_m * (i / columns) as f64,
                    )
                })
                .collect()
        }
        Layout::Line => (0..n)
            .map(|i| DVec2::new(spacing_m * i as f64, 0.0))
            .collect(),
        Layout::Disc => return disc(arena),
    })
}

/// Attempts at placing one robot of the `disc` layout before giving up.
const DISC_ATTEMPTS: u32 = 10_000;

/// SPEC §1 `disc`: robot i at the first proposal of pcg4d([layout_seed,
/// 0xFFFFFFFE, i, a]), a = 0, 1, …, in the disc of radius s·√N, that keeps
/// 2R + 1 cm from every robot placed before it. The robots placed so far
/// are kept in square cells of that size, so a proposal is checked against
/// its own and the 8 neighbouring cells only: the same answer as checking
/// every robot, in O(N).
fn disc(arena: &Arena) -> Result<Vec<DVec2>> {
    let n = arena.robots as usize;
    let rho = arena.spacing_m * (n as f64).sqrt();
    let gap = 2.0 * arena.body_radius_m + 0.01;
    let unit = |x: u32| (x >> 8) as f64 * (-24f64).exp2();
    let cell = |p: DVec2| ((p.x / gap).floor() as i64, (p.y / gap).floor() as i64);
    let mut cells: std::collections::HashMap<(i64, i64), Vec<u32>> = Default::default();
    let mut placed: Vec<DVec2> = Vec::with_capacity(n);
    for i in 0..n as u32 {
        let found = (0..DISC_ATTEMPTS).find_map(|a| {
            let [x, y, _, _] = crate::model::random::pcg4d([arena.layout_seed, 0xFFFF_FFFE, i, a]);
            let (u, v) = (unit(x), unit(y));
            let p = DVec2::new(
                rho * u.sqrt() * (TAU * v).cos(),
                rho * u.sqrt() * (TAU * v).sin(),
            );
            let (cx, cy) = cell(p);
            let clear = (cx - 1..=cx + 1)
                .flat_map(|x| (cy - 1..=cy + 1).map(move |y| (x, y)))
                .filter_map(|c| cells.get(&c))
                .flatten()
                .all(|&k| placed[k as usize].distance(p) >= gap);
            clear.then_some(p)
        });
        let Some(p) = found else {
            return Err(Error::config(
                "arena.layout",
                format!(
                    "disc: robot {i} of {n} found no place {gap} m from the others in {DISC_ATTEMPTS} attempts \
                     (arena.spacing_m {} is too small for arena.body_radius_m {})",
                    arena.spacing_m, arena.body_radius_m
                ),
            ));
        };
        cells.entry(cell(p)).or_default().push(i);
        placed.push(p);
    }
    Ok(placed)
}

/// ⌈√n⌉ in integer arithmetic.
fn ceil_sqrt(n: usize) -> usize {
    let mut c = 0;
    while c * c < n {
        c += 1;
    }
    c
}

/// What a receiver knows of one sender, fixed for the trial.
/// Mirrors `Pair` in shaders/channel.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Pair {
    pub distance_m: f32,
    /// World bearing of the sender seen from the receiver, in (−π, π].
    pub bearing_rad: f32,
    pub loss_probability: f32,
    /// `OCCLUDED` and `EARSHOT` bits.
    pub flags: u32,
}

/// A third robot blocks the line of sight.
pub const OCCLUDED: u32 = 1;
/// SPEC §3: the sender can ever be a candidate (in sight, and closer than
/// the range plus the largest distance noise, and 1 µm).
pub const EARSHOT: u32 = 2;

/// Margin on the earshot distance, so that f32 rounding in the per-step
/// range test can never reach a pair left out (SPEC §3).
const EARSHOT_MARGIN_M: f64 = 1e-6;

impl Pair {
    pub fn occluded(&self) -> bool {
        self.flags & OCCLUDED != 0
    }

    pub fn in_earshot(&self) -> bool {
        self.flags & EARSHOT != 0
    }
}

/// The static tables of one layout: `pairs[r * N + s]` (the diagonal is
/// unused), and per receiver its senders nearest first, `ranking[r * (N-1) + k]`.
#[derive(Clone, Debug)]
pub struct Geometry {
    pub robots: u32,
    pub positions: Vec<DVec2>,
    pub pairs: Vec<Pair>,
    pub ranking: Vec<u32>,
    /// Per receiver, its earshot (SPEC §3) nearest first: receiver r's at
    /// `earshot[earshot_starts[r]..earshot_starts[r + 1]]`. No other sender
    /// can ever be a candidate, so the CPU path's channel visits only these.
    pub earshot: Vec<u32>,
    pub earshot_starts: Vec<u32>,
}

impl Geometry {
    pub fn new(config: &Config) -> Result<Geometry> {
        let a = &config.arena;
        let c = &config.channel;
        let n = a.robots as usize;
        let p = positions(a)?;
        let earshot_m = c.range_m + c.distance_noise_m + EARSHOT_MARGIN_M;
        let distance = |r: usize, s: usize| p[r].distance(p[s]);
        let loss = |d: f64| {
            let x = ((d - c.loss_near_m) / (c.loss_far_m - c.loss_near_m)).clamp(0.0, 1.0);
            c.loss_near + (c.loss_far - c.loss_near) * x
        };

        // Rows are independent: one receiver per task.
        let mut ranking = vec![0u32; n * (n - 1)];
        ranking
            .par_chunks_mut(n - 1)
            .enumerate()
            .for_each(|(r, row)| {
                let mut senders: Vec<usize> = (0..n).filter(|&s| s != r).collect();
                // Stable insertion by distance; within 1e-9 m the lower index stays first.
                senders.sort_by(|&a, &b| {
                    let (da, db) = (distance(r, a), distance(r, b));
                    if (da - db).abs() < 1e-9 {
                        a.cmp(&b)
                    } else {
                        da.total_cmp(&db)
                    }
                });
                for (place, s) in row.iter_mut().zip(senders) {
                    *place = s as u32;
                }
            });

        let mut pairs = vec![Pair::default(); n * n];
        pairs.par_chunks_mut(n).enumerate().for_each(|(r, row)| {
            let shadows = Shadows::new(
                &p,
                r,
                &ranking[r * (n - 1)..(r + 1) * (n - 1)],
                a.body_radius_m,
            );
            for s in (0..n).filter(|&s| s != r) {
                let d = distance(r, s);
                let v = p[s] - p[r];
                let occluded = shadows.occluded(&p, s);
                row[s] = Pair {
                    distance_m: d as f32,
                    bearing_rad: v.y.atan2(v.x) as f32,
                    loss_probability: loss(d) as f32,
                    flags: if occluded {
                        OCCLUDED
                    } else if d < earshot_m {
                        EARSHOT
                    } else {
                        0
                    },
                };
            }
        });

        let mut earshot = vec![];
        let mut earshot_starts = vec![0u32];
        for r in 0..n {
            let row = &ranking[r * (n - 1)..(r + 1) * (n - 1)];
            earshot.extend(
                row.iter()
                    .filter(|&&s| pairs[r * n + s as usize].in_earshot()),
            );
            earshot_starts.push(earshot.len() as u32);
        }
        Ok(Geometry {
            robots: a.robots,
            positions: p,
            pairs,
            ranking,
            earshot,
            earshot_starts,
        })
    }

    /// Receiver r's earshot, nearest first (its ranking, the senders out of
    /// earshot left out).
    pub fn earshot(&self, r: usize) -> &[u32] {
        &self.earshot[self.earshot_starts[r] as usize..self.earshot_starts[r + 1] as usize]
    }

    /// Whether any two robots are in each other's earshot.
    pub fn has_earshot(&self) -> bool {
        !self.earshot.is_empty()
    }

    /// The bytes of the tables `new` builds for N robots: the pairs, the
    /// rankings and the positions.
    pub fn table_bytes(robots: u32) -> u64 {
        let n = robots as u64;
        n * n * size_of::<Pair>() as u64 + n * n.saturating_sub(1) * 4 + n * 16
    }

    pub fn pair(&self, r: usize, s: usize) -> &Pair {
        &self.pairs[r * self.robots as usize + s]
    }

    /// Receiver r's senders, nearest first.
    pub fn ranking(&self, r: usize) -> &[u32] {
        let k = self.robots as usize - 1;
        &self.ranking[r * k..(r + 1) * k]
    }
}

/// Robot k blocks the line of sight r–s: its centre lies within `radius`
/// of the segment, its projection strictly inside it.
fn blocks(p: &[DVec2], r: usize, s: usize, k: usize, radius: f64) -> bool {
    let seg = p[s] - p[r];
    let along = (p[k] - p[r]).dot(seg) / seg.length_squared();
    let foot = p[r] + seg * along;
    along > 0.0 && along < 1.0 && p[k].distance(foot) < radius
}

/// Which robots may block receiver r's view in each direction: an angular
/// sweep instead of testing every third robot against every sender.
///
/// Robot k at distance d_k can block a sender only within asin(radius/d_k)
/// of k's bearing, and only if d_k² < d_s² + radius². The directions are cut
/// into N bins; each bin lists, nearest first, the robots whose shadow
/// (widened by a margin far above f64 rounding) reaches it. `occluded` then
/// applies the exact test `blocks` to the listed robots only, so the answer
/// is the same as testing all N − 2 of them.
struct Shadows {
    r: usize,
    radius: f64,
    /// Each robot's distance from r (0 for r itself).
    distance: Vec<f64>,
    bins: usize,
    /// Bin b's robots are `members[starts[b]..starts[b + 1]]`.
    starts: Vec<usize>,
    members: Vec<u32>,
}

/// Angular margin on every shadow, in radians.
const SHADOW_MARGIN_RAD: f64 = 1e-7;

impl Shadows {
    /// `nearest_first`: the other robots by distance from r.
    fn new(p: &[DVec2], r: usize, nearest_first: &[u32], radius: f64) -> Shadows {
        let bins = p.len();
        let bin_of = |angle: f64| ((angle + PI) / TAU * bins as f64).floor() as i64;
        let distance: Vec<f64> = p.iter().map(|q| q.distance(p[r])).collect();
        // Each robot's bins, as a range that may wrap; all bins when its shadow is that wide.
        let spans: Vec<(i64, i64)> = nearest_first
            .iter()
            .map(|&k| {
                let v = p[k as usize] - p[r];
                let theta = v.y.atan2(v.x);
                let ratio = radius / distance[k as usize];
                if ratio > 0.999 {
                    return (0, bins as i64 - 1);
                }
                let half = ratio.asin() + SHADOW_MARGIN_RAD;
                let (lo, hi) = (bin_of(theta - half), bin_of(theta + half));
                if hi - lo + 1 >= bins as i64 {
                    (0, bins as i64 - 1)
                } else {
                    (lo, hi)
                }
            })
            .collect();
        let mut starts = vec![0usize; bins + 1];
        for &(lo, hi) in &spans {
            for b in lo..=hi {
                starts[b.rem_euclid(bins as i64) as usize + 1] += 1;
            }
        }
        for b in 0..bins {
            starts[b + 1] += starts[b];
        }
        let mut fill = starts.clone();
        let mut members = vec![0u32; starts[bins]];
        for (&k, &(lo, hi)) in nearest_first.iter().zip(&spans) {
            for b in lo..=hi {
                let b = b.rem_euclid(bins as i64) as usize;
                members[fill[b]] = k;
                fill[b] += 1;
            }
        }
        Shadows {
            r,
            radius,
            distance,
            bins,
            starts,
            members,
        }
    }

    /// Some third robot blocks the line of sight from r to s.
    fn occluded(&self, p: &[DVec2], s: usize) -> bool {
        let v = p[s] - p[self.r];
        let theta = v.y.atan2(v.x);
        let b = (((theta + PI) / TAU * self.bins as f64).floor() as i64)
            .rem_euclid(self.bins as i64) as usize;
        // Past the ranking's 1e-9 m tie window, so that stopping at the first
        // robot beyond reach cannot skip a nearer one listed after it.
        let reach = (v.length_squared() + self.radius * self.radius).sqrt() * (1.0 + 1e-9) + 1e-8;
        self.members[self.starts[b]..self.starts[b + 1]]
            .iter()
            .map(|&k| k as usize)
            .take_while(|&k| self.distance[k] < reach)
            .any(|k| k != s && blocks(p, self.r, s, k, self.radius))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry(layout: Layout, robots: u32) -> Geometry {
        let mut config = Config::default();
        config.arena.layout = layout;
        config.arena.robots = robots;
        Geometry::new(&config).unwrap()
    }

    fn disc(robots: u32, seed: u32) -> Config {
        let mut config = Config::default();
        config.arena.layout = Layout::Disc;
        config.arena.robots = robots;
        config.arena.layout_seed = seed;
        config
    }

    #[test]
    fn the_disc_keeps_its_robots_apart_inside_its_radius() {
        for (n, seed) in [(2, 1), (50, 1), (1000, 7)] {
            let a = disc(n, seed).arena;
            let p = positions(&a).unwrap();
            let rho = a.spacing_m * (n as f64).sqrt();
            let gap = 2.0 * a.body_radius_m + 0.01;
            assert!(p.iter().all(|q| q.length() <= rho));
            for i in 0..p.len() {
                for k in 0..i {
                    assert!(p[i].distance(p[k]) >= gap, "N = {n}: {k} and {i}");
                }
            }
            // A pure function of the config.
            assert_eq!(p, positions(&a).unwrap());
        }
        let other = positions(&disc(50, 2).arena).unwrap();
        assert_ne!(positions(&disc(50, 1).arena).unwrap(), other);
        // Robot 0 takes the first proposal of its draw (SPEC §1).
        let [x, y, _, _] = crate::model::random::pcg4d([1, 0xFFFF_FFFE, 0, 0]);
        let (u, v) = ((x >> 8) as f64 / 16777216.0, (y >> 8) as f64 / 16777216.0);
        let rho = 0.1 * 50f64.sqrt();
        let first = DVec2::new(
            rho * u.sqrt() * (TAU * v).cos(),
            rho * u.sqrt() * (TAU * v).sin(),
        );
        assert_eq!(positions(&disc(50, 1).arena).unwrap()[0], first);
    }

    #[test]
    fn a_disc_too_dense_to_place_is_an_error() {
        let mut config = disc(100, 1);
        config.arena.spacing_m = 0.01;
        let e = Geometry::new(&config).unwrap_err().to_string();
        assert!(
            e.contains("arena.layout") && e.contains("10000 attempts"),
            "{e}"
        );
    }

    #[test]
    fn earshot_is_in_sight_and_within_range_plus_noise() {
        for (layout, n) in [(Layout::Ring, 12), (Layout::Grid, 16), (Layout::Disc, 60)] {
            let mut config = Config::default();
            config.arena.layout = layout;
            config.arena.robots = n;
            let g = Geometry::new(&config).unwrap();
            let reach = config.channel.range_m + config.channel.distance_noise_m + 1e-6;
            for r in 0..n as usize {
                for s in (0..n as usize).filter(|&s| s != r) {
                    let d = g.positions[r].distance(g.positions[s]);
                    let pair = g.pair(r, s);
                    assert_eq!(
                        pair.in_earshot(),
                        d < reach && !pair.occluded(),
                        "{layout:?} {r} {s}"
                    );
                    assert_eq!(pair.in_earshot(), g.pair(s, r).in_earshot(), "symmetric");
                }
            }
            assert!(g.has_earshot());
        }
    }

    #[test]
    fn ring_neighbours_are_one_spacing_apart() {
        for n in 2..=12 {
            let g = geometry(Layout::Ring, n);
            for i in 0..n as usize {
                let j = (i + 1) % n as usize;
                assert!((g.positions[i].distance(g.positions[j]) - 0.1).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn a_line_of_three_occludes_its_ends() {
        let g = geometry(Layout::Line, 3);
        assert_eq!(g.pair(0, 2).occluded(), true);
        assert_eq!(g.pair(2, 0).occluded(), true);
        assert_eq!(g.pair(0, 1).occluded(), false);
        assert_eq!(g.pair(1, 2).occluded(), false);
        assert_eq!(g.pair(1, 0).occluded(), false);
        // Bearings: east and west.
        assert_eq!(g.pair(0, 1).bearing_rad, 0.0);
        assert_eq!(g.pair(1, 0).bearing_rad, std::f32::consts::PI);
    }

    #[test]
    fn ring_occludes_from_nine() {
        assert!(geometry(Layout::Ring, 8)
            .pairs
            .iter()
            .all(|p| !p.occluded()));
        let g = geometry(Layout::Ring, 9);
        assert_eq!(g.pair(0, 2).occluded(), true);
        assert_eq!(g.pair(0, 1).occluded(), false);
    }

    #[test]
    fn loss_is_one_percent_at_1cm_and_half_at_25cm() {
        let mut config = Config::default();
        config.arena.layout = Layout::Line;
        config.arena.robots = 2;
        for (spacing, p) in [
            (0.01, 0.01),
            (0.25, 0.5),
            (0.005, 0.01),
            (0.30, 0.5),
            (0.13, 0.255),
        ] {
            config.arena.spacing_m = spacing;
            let g = Geometry::new(&config).unwrap();
            assert!(
                (g.pair(0, 1).loss_probability - p).abs() < 1e-7,
                "{spacing} m"
            );
        }
    }

    /// The definition: every third robot tested against every pair.
    fn occluded_by_any(p: &[DVec2], r: usize, s: usize, radius: f64) -> bool {
        (0..p.len())
            .filter(|&k| k != r && k != s)
            .any(|k| blocks(p, r, s, k, radius))
    }

    #[test]
    fn the_sweep_finds_the_occlusions_of_testing_every_third_robot() {
        for layout in [Layout::Ring, Layout::Grid, Layout::Line] {
            for robots in [2, 3, 5, 9, 16, 33, 64, 100, 150] {
                for (spacing, radius) in
                    [(0.10, 0.035), (0.07, 0.035), (0.03, 0.035), (0.10, 0.0501)]
                {
                    let mut config = Config::default();
                    config.arena.layout = layout;
                    config.arena.robots = robots;
                    config.arena.spacing_m = spacing;
                    config.arena.body_radius_m = radius;
                    let g = Geometry::new(&config).unwrap();
                    let n = robots as usize;
                    for r in 0..n {
                        for s in (0..n).filter(|&s| s != r) {
                            assert_eq!(
                                g.pair(r, s).occluded(),
                                occluded_by_any(&g.positions, r, s, radius),
                                "{layout:?} N = {robots}, spacing {spacing}, radius {radius}: {r} → {s}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_sweep_is_exact_on_clustered_random_robots() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for trial in 0..40 {
            let n = rng.random_range(3..120);
            let scale = [0.05, 0.3, 2.0][trial % 3];
            let p: Vec<DVec2> = (0..n)
                .map(|_| {
                    DVec2::new(
                        rng.random_range(-scale..scale),
                        rng.random_range(-scale..scale),
                    )
                })
                .collect();
            let radius = 0.035;
            for r in 0..n {
                let mut nearest: Vec<u32> = (0..n as u32).filter(|&s| s as usize != r).collect();
                nearest.sort_by(|&a, &b| {
                    p[a as usize]
                        .distance(p[r])
                        .total_cmp(&p[b as usize].distance(p[r]))
                });
                let shadows = Shadows::new(&p, r, &nearest, radius);
                for s in (0..n).filter(|&s| s != r) {
                    assert_eq!(
                        shadows.occluded(&p, s),
                        occluded_by_any(&p, r, s, radius),
                        "trial {trial}, N = {n}: {r} → {s}"
                    );
                }
            }
        }
    }

    #[test]
    fn ranking_is_nearest_first_ties_to_lower_index() {
        let g = geometry(Layout::Ring, 4);
        // Robot 0's neighbours 1 and 3 are equally near, 2 is across.
        assert_eq!(g.ranking(0), &[1, 3, 2]);
        assert_eq!(g.ranking(2), &[1, 3, 0]);
        let g = geometry(Layout::Grid, 5);
        // 3 columns: robot 4 sits at (1, 1); 1 and 3 are one spacing away.
        assert_eq!(g.ranking(4), &[1, 3, 0, 2]);
    }
}
