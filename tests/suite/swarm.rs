//! The CPU path's two mappings (src/cpu/mod.rs `Mapping`): lanes over
//! groups and lanes over the robots of one group, threads over blocks of
//! robots. They must give the same bits for every size, layout, medium and
//! fitness option, on any number of threads.

use gpu_align::config::{FitnessMeasure, FitnessPairs, Layout, Medium, Message};
use gpu_align::cpu::lanes::LANES;
use gpu_align::cpu::{CpuEvaluator, Mapping};
use gpu_align::evaluator::{groups_on_trials, Evaluator, Samples};
use gpu_align::model::TrialKey;
use gpu_align::{Config, Model};

use crate::util::{random_genotypes, talkative};

/// The bits of F_e of two genotypes (one that talks) on three trials.
pub fn fitness(model: &Model, mapping: Mapping, threads: usize) -> Vec<u32> {
    let genotypes = vec![talkative(31), random_genotypes(1, 31).remove(0)];
    let keys: Vec<TrialKey> = (0..3).map(|trial| TrialKey { seed: 9, trial }).collect();
    CpuEvaluator::new(model.clone(), Some(threads))
        .unwrap()
        .with_mapping(mapping)
        .evaluate(&genotypes, &groups_on_trials(genotypes.len(), &keys))
        .unwrap()
        .iter()
        .map(|f| f.to_bits())
        .collect()
}

#[test]
fn lanes_over_robots_give_the_bits_of_lanes_over_groups() {
    let options = [
        (FitnessPairs::Max, FitnessMeasure::Spread),
        (FitnessPairs::Earshot, FitnessMeasure::Spread),
        (FitnessPairs::Max, FitnessMeasure::Order),
    ];
    // Past one task of robots (128) and not a multiple of the lanes.
    for (layout, robots) in [
        (Layout::Grid, 64),
        (Layout::Disc, 301),
        (Layout::Line, 9),
        (Layout::Ring, 40),
        (Layout::Grid, 1027),
    ] {
        for medium in [Medium::Ideal, Medium::HalfDuplex, Medium::Slotted] {
            for (pairs, measure) in options {
                let mut config = Config::default();
                config.arena.layout = layout;
                config.arena.robots = robots;
                config.arena.steps = 60;
                config.channel.medium = medium;
                config.fitness.pairs = pairs;
                config.fitness.measure = measure;
                let model = Model::new(config).unwrap();
                let by_groups = fitness(&model, Mapping::Groups, 2);
                assert!(by_groups.iter().any(|&f| f32::from_bits(f) > 0.0));
                for threads in [1, 2] {
                    assert_eq!(
                        fitness(&model, Mapping::Robots, threads),
                        by_groups,
                        "{layout:?} N = {robots}, {medium:?}, {pairs:?} {measure:?}, {threads} threads"
                    );
                }
            }
        }
    }
    // Heading messages (SPEC v5): the sender's heading as it sends reaches
    // each receiver through the published signals, not the headings the
    // robots turn to in the same pass. They change the trials' bits.
    for (layout, robots) in [(Layout::Grid, 64), (Layout::Disc, 301), (Layout::Ring, 40)] {
        let mut config = Config::default();
        config.arena.layout = layout;
        config.arena.robots = robots;
        config.arena.steps = 60;
        config.fitness.measure = FitnessMeasure::Order;
        let network = fitness(&Model::new(config.clone()).unwrap(), Mapping::Groups, 2);
        config.channel.message = Message::Heading;
        config.channel.heading_noise = 30.0;
        let model = Model::new(config).unwrap();
        let by_groups = fitness(&model, Mapping::Groups, 2);
        assert_ne!(
            by_groups, network,
            "{layout:?} N = {robots}: heading messages changed nothing"
        );
        for threads in [1, 2] {
            assert_eq!(
                fitness(&model, Mapping::Robots, threads),
                by_groups,
                "{layout:?} N = {robots}, heading messages, {threads} threads"
            );
        }
    }
    // `mean` is O(N²) per step: a small group.
    let mut config = Config::default();
    config.arena.robots = 50;
    config.arena.layout = Layout::Disc;
    config.fitness.pairs = FitnessPairs::Mean;
    config.arena.steps = 60;
    let model = Model::new(config).unwrap();
    assert_eq!(
        fitness(&model, Mapping::Robots, 2),
        fitness(&model, Mapping::Groups, 1)
    );
}

#[test]
fn small_batches_of_large_groups_run_lanes_over_robots() {
    let mut config = Config::default();
    config.arena.robots = 256;
    let evaluator = CpuEvaluator::new(Model::new(config.clone()).unwrap(), Some(2)).unwrap();
    assert_eq!(evaluator.mapping(1), Mapping::Robots);
    // Fewer groups than the lanes of 2 threads.
    assert_eq!(evaluator.mapping(2 * LANES - 1), Mapping::Robots);
    assert_eq!(evaluator.mapping(2 * LANES), Mapping::Groups);
    config.arena.robots = 255;
    let evaluator = CpuEvaluator::new(Model::new(config).unwrap(), Some(2)).unwrap();
    assert_eq!(evaluator.mapping(1), Mapping::Groups);
}

#[test]
fn large_groups_are_recorded_and_sampled_with_the_bits_of_lanes_over_groups() {
    // From N = 256 on, `record_each` (and `sample`, from it) runs lanes
    // over robots on every thread: every record of every step is that of
    // lanes over groups, for both message kinds and the slotted medium.
    for message in [Message::Network, Message::Heading] {
        let mut config = Config::default();
        config.arena.layout = Layout::Disc;
        config.arena.robots = 300;
        config.arena.steps = 52;
        config.channel.message = message;
        let model = Model::new(config).unwrap();
        let genotype = talkative(77);
        let key = TrialKey { seed: 4, trial: 9 };
        let mut lanes = vec![];
        gpu_align::cpu::record_lanes(&model, &genotype, key, &mut |_, step| {
            lanes.extend_from_slice(step);
            Ok(())
        })
        .unwrap();
        let mut cpu = CpuEvaluator::new(model.clone(), Some(2)).unwrap();
        let records = cpu.record(&genotype, key).unwrap();
        let bits = |r: &[gpu_align::evaluator::StepRecord]| -> Vec<u32> {
            bytemuck::cast_slice(r).to_vec()
        };
        assert!(
            bits(&records) == bits(&lanes),
            "{message:?}: the mappings' records differ"
        );
        assert!(records.iter().any(|r| r.sensors != 0 && r.flags & 1 == 1));
        let sampled = cpu.sample(&genotype, key, 5).unwrap();
        assert_eq!(sampled, Samples::from_records(&model, key, 5, &records));
        // θ(0), θ(5), …, θ(50).
        assert_eq!(sampled.headings.len(), 11);
        assert!(sampled.receptions > 0);
        // Any stride: θ(0), θ(13), θ(26), θ(39), θ(52), and the same θ(T).
        let coarse = cpu.sample(&genotype, key, 13).unwrap();
        assert_eq!(coarse, Samples::from_records(&model, key, 13, &records));
        assert_eq!(coarse.headings.len(), 5);
        assert_eq!(coarse.last, sampled.last);
        assert_eq!(coarse.headings[4], coarse.last);
    }
}
