//! SPEC §11's options on both backends: range on the IR channel, a
//! network of H inter-neurons, the proximity sensors and the speed
//! output, each a whole trial's
//! F_e, records and network potentials bit for bit, CPU path against every GPU layout that
//! takes the model (lavapipe in CI); and each option changes what robots do.

use gpu_align::config::{Config, FitnessMeasure, Layout, Message, Sensing};
use gpu_align::cpu::CpuEvaluator;
use gpu_align::evaluator::{groups_on_trials, Evaluator, Recording, StepRecord};
use gpu_align::gpu::{GpuEvaluator, GpuOptions, ThreadLayout};
use gpu_align::{Genotype, Model, TrialKey};

use crate::drive::drive_config;
use crate::gpu::context;
use crate::util::shaped_genotypes;

fn fitness(evaluator: &mut dyn Evaluator, genotypes: &[Genotype], keys: &[TrialKey]) -> Vec<u32> {
    evaluator
        .evaluate(genotypes, &groups_on_trials(genotypes.len(), keys))
        .unwrap()
        .iter()
        .map(|f| f.to_bits())
        .collect()
}

fn keys() -> Vec<TrialKey> {
    (0..3).map(|trial| TrialKey { seed: 47, trial }).collect()
}

/// One trial's records, the robots' potentials after each step as bits
/// and its F_e's (`record_steps`).
fn recorded(
    evaluator: &mut dyn Evaluator,
    genotype: &Genotype,
) -> (Vec<StepRecord>, Vec<u32>, u32) {
    let (mut records, mut potentials) = (vec![], vec![]);
    let recording = Recording {
        potentials: true,
        fitness: true,
    };
    let fitness = evaluator
        .record_steps(genotype, keys()[1], recording, &mut |_, step| {
            records.extend_from_slice(step.records);
            potentials.extend(step.potentials.iter().map(|y| y.to_bits()));
            Ok(())
        })
        .unwrap();
    (records, potentials, fitness.unwrap().to_bits())
}

/// F_e of the CPU path, after checking that every layout of `layouts`
/// computes the same bits, and one trial's records and potentials with
/// them.
fn agree(config: Config, layouts: &[ThreadLayout], what: &str) -> Vec<u32> {
    let model = Model::new(config).unwrap();
    let genotypes = shaped_genotypes(model.shape, 5);
    let mut cpu = CpuEvaluator::new(model.clone(), Some(2)).unwrap();
    let expected = fitness(&mut cpu, &genotypes, &keys());
    // Genotype 1 on key 1 is group 1·3 + 1 of `expected`.
    let (records, potentials, recorded_fitness) = recorded(&mut cpu, &genotypes[1]);
    assert_eq!(
        recorded_fitness, expected[4],
        "{what}: F_e of the recording"
    );
    let neurons = model.shape.neurons();
    assert_eq!(potentials.len(), records.len() * neurons, "{what}");
    assert!(
        potentials.iter().any(|&y| y != 0),
        "{what}: the networks move"
    );
    assert!(expected.iter().any(|&f| f32::from_bits(f) > 0.0), "{what}");
    for &layout in layouts {
        let options = GpuOptions {
            layout: Some(layout),
            ..Default::default()
        };
        let mut gpu = GpuEvaluator::with_options(context(), model.clone(), options).unwrap();
        assert!(gpu.exact(), "the exact path on lavapipe");
        assert_eq!(
            fitness(&mut gpu, &genotypes, &keys()),
            expected,
            "{what} on {layout:?}"
        );
        let (got, got_potentials, got_fitness) = recorded(&mut gpu, &genotypes[1]);
        assert_eq!(
            got_fitness, expected[4],
            "{what} on {layout:?}: F_e of the recording"
        );
        assert!(got == records, "{what} on {layout:?}: the records differ");
        assert!(
            got_potentials == potentials,
            "{what} on {layout:?}: the potentials differ"
        );
    }
    expected
}

fn spin(layout: Layout, robots: u32) -> Config {
    let mut config = Config::default();
    config.arena.layout = layout;
    config.arena.robots = robots;
    config.arena.steps = 80;
    config.fitness.trials = 3;
    config
}

const SPIN_LAYOUTS: [ThreadLayout; 4] = [
    ThreadLayout::Robots,
    ThreadLayout::Groups,
    ThreadLayout::Workgroup,
    ThreadLayout::Swarm,
];

#[test]
fn range_sensing_under_spin_agrees_and_changes_the_trial() {
    let binary = spin(Layout::Ring, 6);
    let mut range = binary.clone();
    range.channel.sensing = Sensing::Range;
    let with = agree(range.clone(), &SPIN_LAYOUTS, "range, ring of 6");
    let without = agree(binary, &[], "binary, ring of 6");
    assert_ne!(
        with, without,
        "range sensing changes what the networks read"
    );
    range.channel.message = Message::Heading;
    agree(
        range,
        &[ThreadLayout::Groups, ThreadLayout::Swarm],
        "range, heading messages",
    );
}

#[test]
fn networks_of_3_to_16_inter_neurons_agree() {
    for h in [3, 12, 16] {
        let mut config = spin(Layout::Ring, 4);
        config.controller.inter_neurons = h;
        agree(config, &SPIN_LAYOUTS, &format!("H = {h}"));
    }
    let mut config = spin(Layout::Grid, 9);
    config.controller.inter_neurons = 12;
    config.controller.input_tau_s = Some(0.6);
    agree(config, &[ThreadLayout::Groups], "H = 12, integrated inputs");
}

fn drive(layout: Layout, robots: u32, steps: u32) -> Config {
    let mut config = drive_config(layout, robots, FitnessMeasure::Flock);
    config.arena.steps = steps;
    config.fitness.trials = 3;
    config
}

#[test]
fn range_and_the_speed_output_under_drive_agree() {
    let mut config = drive(Layout::Ring, 6, 100);
    config.channel.sensing = Sensing::Range;
    agree(
        config.clone(),
        &[ThreadLayout::Groups, ThreadLayout::Swarm],
        "range, drive",
    );
    let plain = agree(drive(Layout::Ring, 6, 100), &[], "drive");
    config.controller.speed_output = true;
    config.controller.inter_neurons = 12;
    let fast = agree(
        config.clone(),
        &[ThreadLayout::Groups, ThreadLayout::Swarm],
        "range, H = 12, speed output",
    );
    assert_ne!(fast, plain);
    config.channel.message = Message::Heading;
    agree(
        config,
        &[ThreadLayout::Groups],
        "range, H = 12, speed output, heading messages",
    );
}

/// Every option of SPEC §11 on: range, proximity (P = 3 cm), H = 12 and
/// the speed output.
fn every_option(layout: Layout, robots: u32, steps: u32, message: Message) -> Config {
    let mut config = drive(layout, robots, steps);
    config.channel.sensing = Sensing::Range;
    config.channel.message = message;
    config.sensors.proximity_m = 0.03;
    config.controller.speed_output = true;
    config.controller.inter_neurons = 12;
    config
}

#[test]
fn proximity_agrees_and_changes_the_trial() {
    let mut config = drive(Layout::Disc, 9, 100);
    let without = agree(config.clone(), &[], "disc of 9");
    config.sensors.proximity_m = 0.03;
    let layouts = [ThreadLayout::Groups, ThreadLayout::Swarm];
    let with = agree(config, &layouts, "proximity, disc of 9");
    assert_ne!(
        with, without,
        "proximity inputs change what the networks do"
    );
    for message in [Message::Network, Message::Heading] {
        let config = every_option(Layout::Ring, 6, 100, message);
        agree(
            config,
            &layouts,
            &format!("ring of 6, every option, {message:?}"),
        );
    }
}

#[test]
fn the_options_together_agree_on_swarms() {
    for (layout, robots, steps, message) in [
        (Layout::Disc, 64, 100, Message::Network),
        (Layout::Disc, 64, 100, Message::Heading),
        (Layout::Grid, 1024, 40, Message::Heading),
        (Layout::Grid, 1024, 40, Message::Network),
    ] {
        let config = every_option(layout, robots, steps, message);
        let what = format!("{layout:?} of {robots}, every option, {message:?}");
        agree(config, &[ThreadLayout::Swarm], &what);
    }
}

/// A genotype of another shape, or of the right length but another
/// recorded shape, is refused by the evaluator with both shapes named.
#[test]
fn a_genotype_of_another_shape_is_refused() {
    let mut config = spin(Layout::Ring, 4);
    config.controller.inter_neurons = 12;
    let model = Model::new(config).unwrap();
    let paper = Model::new(spin(Layout::Ring, 4)).unwrap();
    let mut cpu = CpuEvaluator::new(model, Some(1)).unwrap();
    let e = cpu
        .evaluate(
            &shaped_genotypes(paper.shape, 1),
            &groups_on_trials(2, &keys()),
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("L = 182") && e.contains("(11, 12, 5)"), "{e}");
}

/// `gpu-align lift`: a v6 network lifted into the proximity shape weighs
/// its new inputs 0, and the proximity draws are their own, so its trials
/// are the v6 network's bit for bit; the command refuses a shape it
/// cannot lift into, naming both, and writes nothing.
#[test]
fn a_lifted_network_flocks_as_it_did() {
    use crate::util::{fresh, gpu_align, succeeds};
    let dir = fresh("options", "lift");
    std::fs::create_dir_all(&dir).unwrap();
    let plain = drive(Layout::Grid, 9, 300);
    let mut seeing = plain.clone();
    seeing.sensors.proximity_m = 0.03;
    let config = dir.join("proximity.toml");
    std::fs::write(
        &config,
        "[arena]\nmotion = \"drive\"\nforward_speed = 0.5\n\n[sensors]\nproximity_m = 0.03\n",
    )
    .unwrap();
    let lifted = dir.join("lifted.json");
    let genotype = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/talking.json");
    succeeds(&[
        "lift",
        "--genotype",
        genotype,
        "--config",
        config.to_str().unwrap(),
        "-o",
        lifted.to_str().unwrap(),
    ]);
    let original = Genotype::load_all(std::path::Path::new(genotype)).unwrap();
    let lifted_genotypes = Genotype::load_all(&lifted).unwrap();
    let score = |config: Config, genotypes: &[Genotype]| {
        let mut cpu = CpuEvaluator::new(Model::new(config).unwrap(), Some(1)).unwrap();
        fitness(&mut cpu, genotypes, &keys())
    };
    let before = score(plain, &original);
    assert!(before.iter().any(|&f| f != 0), "{before:?}");
    assert_eq!(score(seeing, &lifted_genotypes), before);
    // Into another H: refused, naming both shapes; nothing written.
    let other = dir.join("h12.toml");
    std::fs::write(&other, "[controller]\ninter_neurons = 12\n").unwrap();
    let refused = dir.join("refused.json");
    let out = gpu_align(&[
        "lift",
        "--genotype",
        genotype,
        "--config",
        other.to_str().unwrap(),
        "-o",
        refused.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("(11, 7, 5)") && stderr.contains("(11, 12, 5)"),
        "{stderr}"
    );
    assert!(!refused.exists());
}
