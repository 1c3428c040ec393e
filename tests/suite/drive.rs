//! SPEC §10 (robots that drive) on the CPU path: the two mappings give the
//! same bits, the records carry the moves, and a drive at speed 0 is spin
//! but for the per-step geometry.

use gpu_align::config::{FitnessMeasure, Layout, Medium, Message, Motion};
use gpu_align::cpu::{CpuEvaluator, Mapping};
use gpu_align::evaluator::{groups_on_trials, Evaluator, StepRecord, BLOCKED};
use gpu_align::model::motion::{distance2, Point};
use gpu_align::model::TrialKey;
use gpu_align::{Config, Model};

use crate::swarm::fitness;
use crate::util::{random_genotypes, talkative};

pub fn drive_config(layout: Layout, robots: u32, measure: FitnessMeasure) -> Config {
    let mut config = Config::default();
    config.arena.layout = layout;
    config.arena.robots = robots;
    config.arena.steps = 60;
    config.arena.motion = Motion::Drive;
    config.arena.forward_speed = 0.5;
    config.fitness.measure = measure;
    config
}

#[test]
fn the_cells_give_the_bits_of_every_pair() {
    for (layout, robots) in [
        (Layout::Ring, 6),
        (Layout::Grid, 40),
        (Layout::Disc, 64),
        (Layout::Grid, 9),
    ] {
        for measure in [
            FitnessMeasure::Flock,
            FitnessMeasure::FlockCluster,
            FitnessMeasure::Order,
            FitnessMeasure::Spread,
        ] {
            for (medium, message) in [
                (Medium::Slotted, Message::Network),
                (Medium::Ideal, Message::Heading),
                (Medium::HalfDuplex, Message::Network),
            ] {
                let mut config = drive_config(layout, robots, measure);
                config.channel.medium = medium;
                config.channel.message = message;
                let model = Model::new(config).unwrap();
                let by_groups = fitness(&model, Mapping::Groups, 2);
                assert!(
                    by_groups.iter().any(|&f| f32::from_bits(f) > 0.0),
                    "{layout:?} {robots} {measure:?}"
                );
                for threads in [1, 2] {
                    assert_eq!(
                        fitness(&model, Mapping::Robots, threads),
                        by_groups,
                        "{layout:?} N = {robots}, {measure:?}, {medium:?}, {message:?}, {threads} threads"
                    );
                }
            }
        }
    }
}

fn records(model: &Model, mapping: Mapping) -> Vec<StepRecord> {
    let mut all = vec![];
    CpuEvaluator::new(model.clone(), Some(2))
        .unwrap()
        .with_mapping(mapping)
        .record_each(
            &talkative(5),
            TrialKey { seed: 3, trial: 1 },
            &mut |_, step| {
                all.extend_from_slice(step);
                Ok(())
            },
        )
        .unwrap();
    all
}

#[test]
fn robots_drive_apart_never_overlap_and_record_their_moves() {
    let mut config = drive_config(Layout::Grid, 64, FitnessMeasure::Flock);
    config.arena.steps = 200;
    config.arena.spacing_m = 0.075;
    let model = Model::new(config).unwrap();
    let by_robots = records(&model, Mapping::Robots);
    assert_eq!(by_robots, records(&model, Mapping::Groups));
    let n = 64;
    let v = model.params.step_m;
    let mut start = model.start_centres();
    let mut blocked = 0;
    for step in by_robots.chunks(n) {
        let now: Vec<Point> = step.iter().map(StepRecord::centre).collect();
        for (i, r) in step.iter().enumerate() {
            let moved = distance2(start[i], now[i]).sqrt();
            if r.flags & BLOCKED != 0 {
                blocked += 1;
                assert_eq!(now[i], start[i], "a blocked robot keeps its centre");
            } else {
                assert!(
                    (moved - v).abs() < 1e-5,
                    "an unblocked robot moves V: {moved}"
                );
            }
            for j in 0..i {
                assert!(
                    distance2(now[i], now[j]) >= model.params.contact2_m2,
                    "robots {i} and {j} overlap"
                );
            }
        }
        start = now;
    }
    // At 7.5 cm, robots 0.5 cm apart from contact that head apart or
    // together: some moves are blocked, most are not.
    assert!(
        blocked > 0 && blocked < by_robots.len() / 2,
        "{blocked} of {} moves blocked",
        by_robots.len()
    );
}

/// SPEC §10: under drive at f = 0 nobody moves and every heading turns as
/// under spin; the results then differ only through the per-step f32
/// geometry. On the ring, whose neighbours are equidistant to the last
/// ulp in f64 but not in f32, the first-ranked sender can differ; on a
/// line it cannot, and the network messages of a talkative genotype give
/// every trial the bits of spin there.
#[test]
fn drive_at_speed_zero_stands_still_and_turns_as_spin() {
    let genotypes = vec![talkative(31), random_genotypes(1, 31).remove(0)];
    let keys: Vec<TrialKey> = (0..8).map(|trial| TrialKey { seed: 4, trial }).collect();
    let groups = groups_on_trials(genotypes.len(), &keys);
    let run = |config: &Config| {
        CpuEvaluator::new(Model::new(config.clone()).unwrap(), Some(2))
            .unwrap()
            .evaluate(&genotypes, &groups)
            .unwrap()
    };
    for (layout, robots) in [(Layout::Line, 5), (Layout::Ring, 4), (Layout::Grid, 9)] {
        let mut spin = Config::default();
        spin.arena.layout = layout;
        spin.arena.robots = robots;
        spin.arena.steps = 300;
        let mut still = spin.clone();
        still.arena.motion = Motion::Drive;
        still.arena.forward_speed = 0.0;
        let (a, b) = (run(&spin), run(&still));
        let same = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.to_bits() == y.to_bits())
            .count();
        eprintln!(
            "{layout:?} N = {robots}: {same} of {} trials the bits of spin",
            a.len()
        );
        if layout == Layout::Line {
            assert_eq!(same, a.len());
        }
        let model = Model::new(still).unwrap();
        let recorded = records(&model, Mapping::Groups);
        let start = model.start_centres();
        assert!(recorded
            .iter()
            .enumerate()
            .all(|(k, r)| r.centre() == start[k % robots as usize] && r.flags & BLOCKED == 0));
    }
}

/// `flock-cluster` is Φ times the mean of C over every fifth step of the
/// second half, C as the analysis computes it on the records' centres,
/// on both mappings; and on a disc where groups part it scores what K
/// does not see.
#[test]
fn flock_cluster_is_travel_times_the_mean_cluster_of_the_records() {
    use gpu_align::model::motion::{self, cluster_samples, largest_cluster};
    let mut config = drive_config(Layout::Disc, 64, FitnessMeasure::FlockCluster);
    config.arena.steps = 240;
    let model = Model::new(config.clone()).unwrap();
    config.fitness.measure = FitnessMeasure::Flock;
    let by_k = Model::new(config).unwrap();
    let (p, steps, n) = (&model.params, model.steps(), model.params.robots as usize);
    let mut genotypes = random_genotypes(3, 44);
    genotypes.push(talkative(44));
    let keys: Vec<TrialKey> = (0..2).map(|trial| TrialKey { seed: 6, trial }).collect();
    let groups = groups_on_trials(genotypes.len(), &keys);
    let score = |model: &Model, mapping| {
        CpuEvaluator::new(model.clone(), Some(2))
            .unwrap()
            .with_mapping(mapping)
            .evaluate(&genotypes, &groups)
            .unwrap()
    };
    let by_robots = score(&model, Mapping::Robots);
    assert_eq!(
        by_robots.iter().map(|f| f.to_bits()).collect::<Vec<_>>(),
        score(&model, Mapping::Groups)
            .iter()
            .map(|f| f.to_bits())
            .collect::<Vec<_>>()
    );
    let mut cpu = CpuEvaluator::new(model.clone(), Some(2)).unwrap();
    let mut shed = 0;
    for (group, fitness) in groups.iter().zip(&by_robots) {
        let records = cpu
            .record(&genotypes[group.genotype as usize], group.key)
            .unwrap();
        let centres = |t: u32| -> Vec<Point> {
            let at = t as usize * n;
            records[at..at + n].iter().map(StepRecord::centre).collect()
        };
        let mut c_sum = 0.0f32;
        for t in steps / 2..steps {
            if (t + 1) % 5 == 0 {
                let c = largest_cluster(p, &centres(t));
                shed += (c < 1.0) as usize;
                c_sum += c;
            }
        }
        let travel = motion::travel(p, steps, &centres(steps / 2 - 1), &centres(steps - 1));
        let expected = motion::flock(travel, c_sum, cluster_samples(steps));
        assert_eq!(fitness.to_bits(), expected.to_bits(), "{group:?}");
    }
    // Not vacuous: some sample saw a group part, and K's measure differs.
    assert!(shed > 0, "no sample saw a group part");
    assert_ne!(score(&by_k, Mapping::Robots), by_robots);
}
