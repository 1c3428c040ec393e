//! The earshot tables (src/model/geometry.rs) against the dense
//! construction they replaced: every ordered pair, occlusion tested against
//! every third robot, every receiver's full ranking. The earshot of the
//! dense tables is the pairs closer than 27.5 cm + 1 µm and in sight, in
//! ranking order (SPEC §3); the sparse build must give the same lists and
//! the same f32 values, and so the same trials.

use glam::DVec2;
use gpu_align::config::{Layout, Medium};
use gpu_align::cpu::CpuEvaluator;
use gpu_align::evaluator::{groups_on_trials, Evaluator};
use gpu_align::model::geometry::{blocks, positions, Pair, EARSHOT};
use gpu_align::model::{Geometry, TrialKey};
use gpu_align::{Config, Model};

use crate::util::random_genotypes;

/// SPEC §3 "Static geometry" over all N² pairs, then the earshot kept:
/// (senders, pairs) per receiver.
fn dense_earshot(config: &Config) -> Vec<(Vec<u32>, Vec<Pair>)> {
    let (a, c) = (&config.arena, &config.channel);
    let p: Vec<DVec2> = positions(a).unwrap();
    let n = p.len();
    let earshot_m = c.range_m + c.distance_noise_m + 1e-6;
    let loss = |d: f64| {
        let x = ((d - c.loss_near_m) / (c.loss_far_m - c.loss_near_m)).clamp(0.0, 1.0);
        c.loss_near + (c.loss_far - c.loss_near) * x
    };
    (0..n)
        .map(|r| {
            let mut ranking: Vec<usize> = (0..n).filter(|&s| s != r).collect();
            ranking.sort_by(|&x, &y| {
                let (dx, dy) = (p[r].distance(p[x]), p[r].distance(p[y]));
                if (dx - dy).abs() < 1e-9 {
                    x.cmp(&y)
                } else {
                    dx.total_cmp(&dy)
                }
            });
            let occluded = |s: usize| {
                (0..n)
                    .filter(|&k| k != r && k != s)
                    .any(|k| blocks(&p, r, s, k, a.body_radius_m))
            };
            ranking
                .into_iter()
                .filter(|&s| p[r].distance(p[s]) < earshot_m && !occluded(s))
                .map(|s| {
                    let d = p[r].distance(p[s]);
                    let v = p[s] - p[r];
                    let pair = Pair {
                        distance_m: d as f32,
                        bearing_rad: v.y.atan2(v.x) as f32,
                        loss_probability: loss(d) as f32,
                        flags: EARSHOT,
                    };
                    (s as u32, pair)
                })
                .unzip()
        })
        .collect()
}

fn config(layout: Layout, robots: u32, spacing_m: f64, radius_m: f64) -> Config {
    let mut config = Config::default();
    config.arena.layout = layout;
    config.arena.robots = robots;
    config.arena.spacing_m = spacing_m;
    config.arena.body_radius_m = radius_m;
    config
}

/// The same lists and the same bits of every pair.
fn assert_same(config: &Config, sparse: &Geometry) {
    let dense = dense_earshot(config);
    let a = &config.arena;
    for (r, (senders, pairs)) in dense.iter().enumerate() {
        let what = format!(
            "{:?} N = {}, spacing {}, radius {}: receiver {r}",
            a.layout, a.robots, a.spacing_m, a.body_radius_m
        );
        assert_eq!(sparse.earshot(r), &senders[..], "{what}");
        let bits = |q: &[Pair]| -> Vec<[u32; 4]> {
            q.iter()
                .map(|p| {
                    [
                        p.distance_m.to_bits(),
                        p.bearing_rad.to_bits(),
                        p.loss_probability.to_bits(),
                        p.flags,
                    ]
                })
                .collect()
        };
        assert_eq!(bits(sparse.earshot_pairs(r)), bits(pairs), "{what}");
    }
}

#[test]
fn the_earshot_tables_are_the_dense_tables_earshot() {
    for layout in [Layout::Ring, Layout::Grid, Layout::Line, Layout::Disc] {
        for robots in [2, 3, 5, 9, 16, 33, 64, 100, 150, 200] {
            // The default; crowded; robots that overlap; wide bodies.
            for (spacing, radius) in [(0.10, 0.035), (0.07, 0.035), (0.03, 0.035), (0.10, 0.0501)] {
                if layout == Layout::Disc && spacing < 0.07 {
                    continue; // a disc keeps 2R + 1 cm between robots
                }
                let config = config(layout, robots, spacing, radius);
                assert_same(&config, &Geometry::new(&config).unwrap());
            }
        }
    }
}

#[test]
fn trials_on_the_dense_tables_are_the_trials_on_the_earshot_tables() {
    let genotypes = random_genotypes(3, 16);
    let keys: Vec<TrialKey> = (0..8).map(|k| TrialKey { seed: 5, trial: k }).collect();
    let groups = groups_on_trials(genotypes.len(), &keys);
    for (layout, robots) in [
        (Layout::Ring, 12),
        (Layout::Grid, 50),
        (Layout::Line, 20),
        (Layout::Disc, 200),
    ] {
        for medium in [Medium::Ideal, Medium::HalfDuplex, Medium::Slotted] {
            let mut config = config(layout, robots, 0.10, 0.035);
            config.channel.medium = medium;
            config.arena.steps = 100;
            let model = Model::new(config.clone()).unwrap();
            // The same model on tables built from the dense lists.
            let mut dense = model.clone();
            let lists = dense_earshot(&config);
            dense.geometry.starts = std::iter::once(0)
                .chain(lists.iter().scan(0, |end, (s, _)| {
                    *end += s.len() as u32;
                    Some(*end)
                }))
                .collect();
            dense.geometry.senders = lists.iter().flat_map(|(s, _)| s.clone()).collect();
            dense.geometry.pairs = lists.iter().flat_map(|(_, p)| p.clone()).collect();
            let f = |m: Model| -> Vec<u32> {
                CpuEvaluator::new(m, Some(1))
                    .unwrap()
                    .evaluate(&genotypes, &groups)
                    .unwrap()
                    .iter()
                    .map(|f| f.to_bits())
                    .collect()
            };
            let fitness = f(model);
            assert!(fitness.iter().any(|&b| f32::from_bits(b) > 0.0));
            assert_eq!(fitness, f(dense), "{layout:?} N = {robots}, {medium:?}");
        }
    }
}
