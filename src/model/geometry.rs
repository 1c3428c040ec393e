//! SPEC §1 layouts and §3 "Static geometry": computed once per layout in
//! f64, rounded once to f32, and shared by both backends.

use glam::DVec2;

use crate::config::{Config, Layout};

/// Robot centres in metres.
pub fn positions(layout: Layout, robots: u32, spacing_m: f64) -> Vec<DVec2> {
    let n = robots as usize;
    match layout {
        Layout::Ring => {
            let rho = spacing_m / (2.0 * (std::f64::consts::PI / n as f64).sin());
            (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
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
    }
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
    /// 1 if a third robot blocks the line of sight, else 0.
    pub occluded: u32,
}

/// The static tables of one layout: `pairs[r * N + s]` (the diagonal is
/// unused), and per receiver its senders nearest first, `ranking[r * (N-1) + k]`.
#[derive(Clone, Debug)]
pub struct Geometry {
    pub robots: u32,
    pub positions: Vec<DVec2>,
    pub pairs: Vec<Pair>,
    pub ranking: Vec<u32>,
}

impl Geometry {
    pub fn new(config: &Config) -> Geometry {
        let a = &config.arena;
        let c = &config.channel;
        let n = a.robots as usize;
        let p = positions(a.layout, a.robots, a.spacing_m);
        let distance = |r: usize, s: usize| p[r].distance(p[s]);
        let loss = |d: f64| {
            let x = ((d - c.loss_near_m) / (c.loss_far_m - c.loss_near_m)).clamp(0.0, 1.0);
            c.loss_near + (c.loss_far - c.loss_near) * x
        };

        let mut pairs = vec![Pair::default(); n * n];
        for r in 0..n {
            for s in (0..n).filter(|&s| s != r) {
                let d = distance(r, s);
                let v = p[s] - p[r];
                pairs[r * n + s] = Pair {
                    distance_m: d as f32,
                    bearing_rad: v.y.atan2(v.x) as f32,
                    loss_probability: loss(d) as f32,
                    occluded: occluded(&p, r, s, a.body_radius_m) as u32,
                };
            }
        }

        let mut ranking = Vec::with_capacity(n * (n - 1));
        for r in 0..n {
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
            ranking.extend(senders.iter().map(|&s| s as u32));
        }

        Geometry {
            robots: a.robots,
            positions: p,
            pairs,
            ranking,
        }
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

/// Some third robot's centre lies within `radius` of the segment r–s, its
/// projection strictly inside the segment.
fn occluded(p: &[DVec2], r: usize, s: usize, radius: f64) -> bool {
    let seg = p[s] - p[r];
    let len2 = seg.length_squared();
    (0..p.len()).filter(|&k| k != r && k != s).any(|k| {
        let along = (p[k] - p[r]).dot(seg) / len2;
        let foot = p[r] + seg * along;
        along > 0.0 && along < 1.0 && p[k].distance(foot) < radius
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry(layout: Layout, robots: u32) -> Geometry {
        let mut config = Config::default();
        config.arena.layout = layout;
        config.arena.robots = robots;
        Geometry::new(&config)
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
        assert_eq!(g.pair(0, 2).occluded, 1);
        assert_eq!(g.pair(2, 0).occluded, 1);
        assert_eq!(g.pair(0, 1).occluded, 0);
        assert_eq!(g.pair(1, 2).occluded, 0);
        assert_eq!(g.pair(1, 0).occluded, 0);
        // Bearings: east and west.
        assert_eq!(g.pair(0, 1).bearing_rad, 0.0);
        assert_eq!(g.pair(1, 0).bearing_rad, std::f32::consts::PI);
    }

    #[test]
    fn ring_occludes_from_nine() {
        assert!(geometry(Layout::Ring, 8)
            .pairs
            .iter()
            .all(|p| p.occluded == 0));
        let g = geometry(Layout::Ring, 9);
        assert_eq!(g.pair(0, 2).occluded, 1);
        assert_eq!(g.pair(0, 1).occluded, 0);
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
            let g = Geometry::new(&config);
            assert!(
                (g.pair(0, 1).loss_probability - p).abs() < 1e-7,
                "{spacing} m"
            );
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
