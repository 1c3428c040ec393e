//! SPEC §1 layouts and §3 "Static geometry": computed once per layout in
//! f64, rounded once to f32, and shared by both backends. Only the earshot
//! pairs are built and kept (SPEC §3 "Earshot"), so the tables take O(N·k)
//! memory and time for k robots in earshot, not O(N²).

use std::collections::HashMap;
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

/// Robots binned in square cells of one side, so that every robot within
/// that side of a point lies in the point's own cell or one of its 8
/// neighbours.
struct PlacementCells {
    side: f64,
    members: HashMap<(i64, i64), Vec<u32>>,
}

impl PlacementCells {
    fn new(side: f64) -> PlacementCells {
        PlacementCells {
            side,
            members: HashMap::new(),
        }
    }

    fn of(&self, p: DVec2) -> (i64, i64) {
        (
            (p.x / self.side).floor() as i64,
            (p.y / self.side).floor() as i64,
        )
    }

    fn insert(&mut self, i: u32, p: DVec2) {
        self.members.entry(self.of(p)).or_default().push(i);
    }

    /// Every robot of the 3 × 3 cells around `p`: a superset of those
    /// within `side` of it.
    fn around(&self, p: DVec2) -> impl Iterator<Item = u32> + '_ {
        let (cx, cy) = self.of(p);
        (cx - 1..=cx + 1)
            .flat_map(move |x| (cy - 1..=cy + 1).map(move |y| (x, y)))
            .filter_map(|c| self.members.get(&c))
            .flatten()
            .copied()
    }
}

/// Attempts at placing one robot of the `disc` layout before giving up.
const DISC_ATTEMPTS: u32 = 10_000;

/// SPEC §1 `disc`: robot i at the first proposal of pcg4d([layout_seed,
/// 0xFFFFFFFE, i, a]), a = 0, 1, …, in the disc of radius s·√N, that keeps
/// 2R + 1 cm from every robot placed before it. A proposal is checked
/// against the robots of its own and the 8 neighbouring cells only: the
/// same answer as checking every robot, in O(N).
fn disc(arena: &Arena) -> Result<Vec<DVec2>> {
    let n = arena.robots as usize;
    let rho = arena.spacing_m * (n as f64).sqrt();
    let gap = 2.0 * arena.body_radius_m + 0.01;
    let unit = |x: u32| (x >> 8) as f64 * (-24f64).exp2();
    let mut cells = PlacementCells::new(gap);
    let mut placed: Vec<DVec2> = Vec::with_capacity(n);
    for i in 0..n as u32 {
        let found = (0..DISC_ATTEMPTS).find_map(|a| {
            let [x, y, _, _] = crate::model::random::pcg4d([arena.layout_seed, 0xFFFF_FFFE, i, a]);
            let (u, v) = (unit(x), unit(y));
            let p = DVec2::new(
                rho * u.sqrt() * (TAU * v).cos(),
                rho * u.sqrt() * (TAU * v).sin(),
            );
            let clear = cells
                .around(p)
                .all(|k| placed[k as usize].distance(p) >= gap);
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
        cells.insert(i, p);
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

/// What a receiver knows of one sender of its earshot, fixed for the trial.
/// Mirrors `Pair` in shaders/channel.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Pair {
    pub distance_m: f32,
    /// World bearing of the sender seen from the receiver, in (−π, π].
    pub bearing_rad: f32,
    pub loss_probability: f32,
    /// `EARSHOT` in the GPU kernels' N × N tables (`Geometry::dense`),
    /// where every pair outside earshot is all zero.
    pub flags: u32,
}

/// The pair is in earshot: the sender can ever be a candidate.
pub const EARSHOT: u32 = 1;

/// Margin on the earshot distance, so that f32 rounding in the per-step
/// range test can never reach a pair left out (SPEC §3).
const EARSHOT_MARGIN_M: f64 = 1e-6;

/// Margin on the distance within which a third robot may block an earshot
/// pair, far above f64 rounding.
const BLOCKER_MARGIN_M: f64 = 1e-6;

/// The static tables of one layout: per receiver its earshot (SPEC §3),
/// the senders that can ever be candidates, nearest first (ties within
/// 1e-9 m to the lower index, as SPEC §3 ranks all senders). Receiver r's
/// senders are `senders[starts[r]..starts[r + 1]]` and what it knows of
/// each is at the same places of `pairs`. No other sender contributes to
/// any step, so both backends visit only these.
#[derive(Clone, Debug)]
pub struct Geometry {
    pub robots: u32,
    pub positions: Vec<DVec2>,
    pub senders: Vec<u32>,
    pub pairs: Vec<Pair>,
    pub starts: Vec<u32>,
}

impl Geometry {
    /// Builds the earshot of every robot from the robots of its 3 × 3
    /// cells: O(N·k). A robot that blocks the line of sight of a pair d
    /// apart lies within √(d² + R²) < d + R of the receiver, so testing
    /// the robots within earshot + R gives the same occlusions as testing
    /// all N − 2.
    pub fn new(config: &Config) -> Result<Geometry> {
        let a = &config.arena;
        let c = &config.channel;
        let n = a.robots as usize;
        let p = positions(a)?;
        let earshot_m = c.range_m + c.distance_noise_m + EARSHOT_MARGIN_M;
        let reach_m = earshot_m + a.body_radius_m + BLOCKER_MARGIN_M;
        let mut cells = PlacementCells::new(reach_m);
        for (i, &q) in p.iter().enumerate() {
            cells.insert(i as u32, q);
        }
        let neighbourhoods: u64 = (0..n)
            .into_par_iter()
            .map(|r| cells.around(p[r]).count() as u64)
            .sum();
        let bytes = Self::table_bytes(n as u64, neighbourhoods);
        crate::memory::check(bytes, &format!("N = {n} (its earshot tables)"), |limit| {
            format!(
                "the largest N that fits at this density is about {}",
                limit * n as u64 / bytes
            )
        })?;

        let loss = |d: f64| {
            let x = ((d - c.loss_near_m) / (c.loss_far_m - c.loss_near_m)).clamp(0.0, 1.0);
            c.loss_near + (c.loss_far - c.loss_near) * x
        };
        let rows: Vec<Vec<(u32, Pair)>> = (0..n)
            .into_par_iter()
            .map(|r| {
                let mut near: Vec<u32> = cells
                    .around(p[r])
                    .filter(|&k| k as usize != r && p[k as usize].distance(p[r]) < reach_m)
                    .collect();
                near.sort_unstable();
                let mut row: Vec<(u32, f64)> = near
                    .iter()
                    .map(|&s| (s, p[r].distance(p[s as usize])))
                    .filter(|&(s, d)| {
                        d < earshot_m
                            && !near.iter().any(|&k| {
                                k != s && blocks(&p, r, s as usize, k as usize, a.body_radius_m)
                            })
                    })
                    .collect();
                // Stable, from index order; within 1e-9 m the lower index stays first.
                row.sort_by(|&(a, da), &(b, db)| {
                    if (da - db).abs() < 1e-9 {
                        a.cmp(&b)
                    } else {
                        da.total_cmp(&db)
                    }
                });
                row.into_iter()
                    .map(|(s, d)| {
                        let v = p[s as usize] - p[r];
                        let pair = Pair {
                            distance_m: d as f32,
                            bearing_rad: v.y.atan2(v.x) as f32,
                            loss_probability: loss(d) as f32,
                            flags: EARSHOT,
                        };
                        (s, pair)
                    })
                    .collect()
            })
            .collect();

        let mut geometry = Geometry {
            robots: a.robots,
            positions: p,
            senders: Vec::with_capacity(rows.iter().map(Vec::len).sum()),
            pairs: Vec::with_capacity(rows.iter().map(Vec::len).sum()),
            starts: vec![0],
        };
        for row in rows {
            for (s, pair) in row {
                geometry.senders.push(s);
                geometry.pairs.push(pair);
            }
            geometry.starts.push(geometry.senders.len() as u32);
        }
        Ok(geometry)
    }

    /// Bytes of the tables of N robots with `entries` earshot pairs, or
    /// an upper bound on them: positions, starts, senders and pairs.
    pub fn table_bytes(robots: u64, entries: u64) -> u64 {
        robots * (16 + 4) + entries * (4 + size_of::<Pair>() as u64)
    }

    /// Receiver r's earshot, nearest first.
    pub fn earshot(&self, r: usize) -> &[u32] {
        &self.senders[self.starts[r] as usize..self.starts[r + 1] as usize]
    }

    /// What receiver r knows of each sender of `earshot(r)`, in its order.
    pub fn earshot_pairs(&self, r: usize) -> &[Pair] {
        &self.pairs[self.starts[r] as usize..self.starts[r + 1] as usize]
    }

    /// Whether any two robots are in each other's earshot.
    pub fn has_earshot(&self) -> bool {
        !self.senders.is_empty()
    }

    /// The N × N tables of the GPU kernels that read senders in index
    /// order (narrow.wgsl, wide.wgsl), receiver r and sender s at r·N + s:
    /// the pair (all zero outside earshot), and where s stands in r's
    /// earshot (0 = nearest; N outside it).
    pub fn dense(&self) -> (Vec<Pair>, Vec<u32>) {
        let n = self.robots as usize;
        let mut pairs = vec![Pair::default(); n * n];
        let mut places = vec![n as u32; n * n];
        for r in 0..n {
            for (k, (&s, &pair)) in self
                .earshot(r)
                .iter()
                .zip(self.earshot_pairs(r))
                .enumerate()
            {
                pairs[r * n + s as usize] = pair;
                places[r * n + s as usize] = k as u32;
            }
        }
        (pairs, places)
    }

    /// The largest distance between two robots, in metres: the widest pair
    /// of the convex hull's vertices (rotating calipers), O(N log N).
    pub fn diameter_m(&self) -> f64 {
        let hull = convex_hull(&self.positions);
        let m = hull.len();
        if m < 3 {
            return hull
                .first()
                .zip(hull.last())
                .map_or(0.0, |(a, b)| a.distance(*b));
        }
        let mut best = 0f64;
        let mut j = 1;
        for i in 0..m {
            let next = (i + 1) % m;
            let edge = hull[next] - hull[i];
            while edge.perp_dot(hull[(j + 1) % m] - hull[j]) > 0.0 {
                j = (j + 1) % m;
            }
            best = best
                .max(hull[i].distance(hull[j]))
                .max(hull[next].distance(hull[j]));
        }
        best
    }
}

/// The convex hull's vertices counter-clockwise, collinear points left out
/// (Andrew's monotone chain).
fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    sorted.dedup();
    if sorted.len() < 3 {
        return sorted;
    }
    let turn = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * sorted.len());
    for pass in [
        &sorted[..],
        &sorted.iter().rev().copied().collect::<Vec<_>>()[..],
    ] {
        let floor = hull.len();
        for &q in pass {
            while hull.len() >= floor + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// Robot k blocks the line of sight r–s: its centre lies within `radius`
/// of the segment, its projection strictly inside it.
pub fn blocks(p: &[DVec2], r: usize, s: usize, k: usize, radius: f64) -> bool {
    let seg = p[s] - p[r];
    let along = (p[k] - p[r]).dot(seg) / seg.length_squared();
    let foot = p[r] + seg * along;
    along > 0.0 && along < 1.0 && p[k].distance(foot) < radius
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
    fn earshot_is_symmetric() {
        for (layout, n) in [(Layout::Ring, 12), (Layout::Grid, 16), (Layout::Disc, 60)] {
            let g = geometry(layout, n);
            for r in 0..n as usize {
                for &s in g.earshot(r) {
                    assert!(
                        g.earshot(s as usize).contains(&(r as u32)),
                        "{layout:?} {r} {s}"
                    );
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
        assert_eq!(g.earshot(0), &[1]);
        assert_eq!(g.earshot(1), &[0, 2]);
        assert_eq!(g.earshot(2), &[1]);
        // Bearings: east and west.
        assert_eq!(g.earshot_pairs(0)[0].bearing_rad, 0.0);
        assert_eq!(g.earshot_pairs(1)[0].bearing_rad, std::f32::consts::PI);
    }

    #[test]
    fn ring_occludes_from_nine() {
        assert_eq!(geometry(Layout::Ring, 8).earshot(0).len(), 7);
        let g = geometry(Layout::Ring, 9);
        assert!(!g.earshot(0).contains(&2));
        assert!(g.earshot(0).contains(&1));
    }

    #[test]
    fn loss_is_one_percent_at_1cm_and_half_at_25cm() {
        let mut config = Config::default();
        config.arena.layout = Layout::Line;
        config.arena.robots = 2;
        for (spacing, p) in [(0.01, 0.01), (0.25, 0.5), (0.005, 0.01), (0.13, 0.255)] {
            config.arena.spacing_m = spacing;
            let g = Geometry::new(&config).unwrap();
            assert!(
                (g.earshot_pairs(0)[0].loss_probability - p).abs() < 1e-7,
                "{spacing} m"
            );
        }
        // Past range and noise, never heard.
        config.arena.spacing_m = 0.30;
        assert!(!Geometry::new(&config).unwrap().has_earshot());
    }

    #[test]
    fn earshot_is_nearest_first_ties_to_lower_index() {
        let g = geometry(Layout::Ring, 4);
        // Robot 0's neighbours 1 and 3 are equally near, 2 is across.
        assert_eq!(g.earshot(0), &[1, 3, 2]);
        assert_eq!(g.earshot(2), &[1, 3, 0]);
        let g = geometry(Layout::Grid, 5);
        // 3 columns: robot 4 sits at (1, 1); 1 and 3 are one spacing away.
        assert_eq!(g.earshot(4), &[1, 3, 0, 2]);
    }

    #[test]
    fn the_dense_tables_hold_the_earshot_and_zero_elsewhere() {
        let g = geometry(Layout::Grid, 16);
        let (pairs, places) = g.dense();
        for r in 0..16 {
            for s in 0..16 {
                match g.earshot(r).iter().position(|&x| x as usize == s) {
                    Some(k) => {
                        assert_eq!(pairs[r * 16 + s], g.earshot_pairs(r)[k]);
                        assert_eq!(places[r * 16 + s], k as u32);
                    }
                    None => {
                        assert_eq!(pairs[r * 16 + s], Pair::default());
                        assert_eq!(places[r * 16 + s], 16);
                    }
                }
            }
        }
    }

    #[test]
    fn the_diameter_is_the_widest_pair() {
        for (layout, n) in [
            (Layout::Ring, 2),
            (Layout::Ring, 7),
            (Layout::Grid, 10),
            (Layout::Line, 5),
            (Layout::Disc, 300),
        ] {
            let g = geometry(layout, n);
            let p = &g.positions;
            let widest = (0..p.len())
                .flat_map(|i| (0..i).map(move |k| p[i].distance(p[k])))
                .fold(0.0, f64::max);
            assert_eq!(g.diameter_m(), widest, "{layout:?} N = {n}");
        }
    }
}
