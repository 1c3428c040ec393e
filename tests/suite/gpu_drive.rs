//! SPEC §10 (robots that drive) on the GPU against the CPU path: each
//! helper and per-pair stage on given inputs, then whole trials and their
//! records, bit for bit on the exact path (Vulkan: lavapipe in CI).

use gpu_align::config::{FitnessMeasure, Layout, Medium, Message};
use gpu_align::cpu::kinematics::noisy_command;
use gpu_align::cpu::lanes::{F32s, U32s};
use gpu_align::cpu::CpuEvaluator;
use gpu_align::evaluator::{groups_on_trials, Evaluator};
use gpu_align::gpu::stages::StageHarness;
use gpu_align::gpu::{GpuEvaluator, GpuOptions, ThreadLayout};
use gpu_align::model::metrics::sin_cos;
use gpu_align::model::motion::{self, Offset, Point};
use gpu_align::model::random::{pcg4d, unit};
use gpu_align::{Model, TrialKey};

use crate::drive::drive_config;
use crate::gpu::context;
use crate::util::{random_genotypes, talkative};

#[test]
fn motion_stages_match() {
    let model = Model::new(drive_config(Layout::Ring, 4, FitnessMeasure::Flock)).unwrap();
    let p = &model.params;
    // Centres within a few ranges of each other, third robots near the
    // line of sight, headings over [0, 2π) and commands past ±1.
    let items = 4096u32;
    let mut input = Vec::with_capacity(9 * items as usize);
    for i in 0..items {
        let [a, b, c, d] = pcg4d([i, 77, 5, 1]);
        let [e, f, g, h] = pcg4d([i, 78, 5, 1]);
        let u = |x: u32| unit(x) * 0.8 - 0.4;
        let (rx, ry, sx, sy) = (u(a), u(b), u(c), u(d));
        // Half the third robots close to the segment's middle.
        let (kx, ky) = if i % 2 == 0 {
            ((rx + sx) * 0.5 + u(e) * 0.1, (ry + sy) * 0.5 + u(f) * 0.1)
        } else {
            (u(e), u(f))
        };
        let heading = unit(g) * std::f32::consts::TAU;
        let command = unit(h) * 3.0 - 1.5;
        for x in [rx, ry, sx, sy, kx, ky, heading, command] {
            input.push(x.to_bits());
        }
        input.push(pcg4d([i, 79, 5, 1])[0]);
    }
    let mut harness = StageHarness::new(context(), &model).unwrap();
    let exact = harness.exact();
    let out = harness
        .run(
            "test_motion",
            &[],
            &input,
            11 * items as usize,
            StageHarness::workgroups_for(items as usize),
        )
        .unwrap();
    let (mut hidden, mut blocked) = (0, 0);
    for (i, v) in input.chunks(9).enumerate() {
        let f = |k: usize| f32::from_bits(v[k]);
        let (r, s, k) = (
            Point { x: f(0), y: f(1) },
            Point { x: f(2), y: f(3) },
            Point { x: f(4), y: f(5) },
        );
        let o = Offset::between(r, s);
        let d = o.d2.sqrt();
        let (sn, cs) = sin_cos(f(6));
        let c = noisy_command(p, F32s::splat(f(7)), U32s::splat(v[8])).0[0];
        let (heading, proposal) = motion::drive(p, f(6), r, c, p.step_m);
        let cpu = [
            o.d2.to_bits(),
            d.to_bits(),
            o.bearing().to_bits(),
            motion::loss_probability(p, d).to_bits(),
            o.hidden_by(p, r, k) as u32,
            sn.to_bits(),
            cs.to_bits(),
            heading.to_bits(),
            proposal.x.to_bits(),
            proposal.y.to_bits(),
            motion::blocks(p, proposal, k, s) as u32,
        ];
        hidden += cpu[4];
        blocked += cpu[10];
        let gpu = &out[11 * i..11 * (i + 1)];
        if exact {
            assert_eq!(gpu, cpu, "item {i}");
        } else {
            // Off the exact path a fused multiply-add moves the floats by ulps.
            assert!(
                gpu.iter()
                    .zip(cpu)
                    .all(|(g, c)| (*g as i64 - c as i64).abs() <= 8
                        || (f32::from_bits(*g) - f32::from_bits(c)).abs() < 1e-5),
                "item {i}"
            );
        }
    }
    // The inputs reach both sides of the occlusion and collision tests.
    assert!(hidden > 100 && hidden < items - 100, "{hidden} hidden");
    assert!(blocked > 0, "none blocked");
}

fn fitness(evaluator: &mut dyn Evaluator, keys: &[TrialKey]) -> Vec<u32> {
    let genotypes = vec![talkative(17), random_genotypes(1, 17).remove(0)];
    evaluator
        .evaluate(&genotypes, &groups_on_trials(genotypes.len(), keys))
        .unwrap()
        .iter()
        .map(|f| f.to_bits())
        .collect()
}

/// Up to 9 robots: lavapipe unrolls drive_groups' nested loops over the
/// group (N³ at most), and its compile time grows steeply with N (about
/// 40 s at N = 12, minutes at 32 on the 2-core VM).
#[test]
fn whole_drive_trials_agree_with_the_cpu() {
    let keys: Vec<TrialKey> = (0..6).map(|trial| TrialKey { seed: 21, trial }).collect();
    for (layout, n, measure, medium, message) in [
        (
            Layout::Ring,
            6,
            FitnessMeasure::Flock,
            Medium::Slotted,
            Message::Network,
        ),
        (
            Layout::Ring,
            6,
            FitnessMeasure::FlockCluster,
            Medium::Ideal,
            Message::Heading,
        ),
        (
            Layout::Ring,
            4,
            FitnessMeasure::Order,
            Medium::Ideal,
            Message::Heading,
        ),
        (
            Layout::Disc,
            9,
            FitnessMeasure::Flock,
            Medium::HalfDuplex,
            Message::Heading,
        ),
        (
            Layout::Grid,
            8,
            FitnessMeasure::Spread,
            Medium::Slotted,
            Message::Network,
        ),
    ] {
        let mut config = drive_config(layout, n, measure);
        config.arena.steps = 120;
        config.channel.medium = medium;
        config.channel.message = message;
        let what = format!("{layout:?} N = {n} {measure:?}");
        // Named: on lavapipe the default past N = 8 is the swarm layout.
        let groups = Some(ThreadLayout::Groups);
        trials_agree(config, groups, ThreadLayout::Groups, &keys, &what);
    }
}

/// F_e of two genotypes on `keys`, the CPU path against the GPU on
/// `layout` (None: the program's pick, which must be `expected`).
fn trials_agree(
    config: gpu_align::Config,
    layout: Option<ThreadLayout>,
    expected: ThreadLayout,
    keys: &[TrialKey],
    what: &str,
) {
    let model = Model::new(config).unwrap();
    let cpu = fitness(
        &mut CpuEvaluator::new(model.clone(), Some(2)).unwrap(),
        keys,
    );
    let options = GpuOptions {
        layout,
        ..Default::default()
    };
    let mut gpu = GpuEvaluator::with_options(context(), model, options).unwrap();
    assert_eq!(gpu.thread_layout(), expected);
    let got = fitness(&mut gpu, keys);
    if gpu.exact() {
        assert_eq!(got, cpu, "{what}");
    }
    assert!(cpu.iter().any(|&f| f32::from_bits(f) > 0.0), "{what}");
}

/// The swarm layout under drive: the cells binned on the device, from
/// N = 6 (forced) to the grid of 1024 the program picks it for.
#[test]
fn whole_swarm_drive_trials_agree_with_the_cpu() {
    let keys: Vec<TrialKey> = (0..3).map(|trial| TrialKey { seed: 8, trial }).collect();
    for (layout, n, measure, medium, message, steps) in [
        (
            Layout::Ring,
            6,
            FitnessMeasure::Flock,
            Medium::Slotted,
            Message::Network,
            120,
        ),
        (
            Layout::Disc,
            64,
            FitnessMeasure::Flock,
            Medium::HalfDuplex,
            Message::Heading,
            120,
        ),
        (
            Layout::Ring,
            6,
            FitnessMeasure::FlockCluster,
            Medium::Ideal,
            Message::Heading,
            120,
        ),
        (
            Layout::Disc,
            64,
            FitnessMeasure::FlockCluster,
            Medium::Slotted,
            Message::Network,
            240,
        ),
        (
            Layout::Grid,
            40,
            FitnessMeasure::Spread,
            Medium::Slotted,
            Message::Network,
            80,
        ),
        (
            Layout::Grid,
            1024,
            FitnessMeasure::Order,
            Medium::Slotted,
            Message::Heading,
            60,
        ),
        (
            Layout::Grid,
            1024,
            FitnessMeasure::FlockCluster,
            Medium::Slotted,
            Message::Heading,
            40,
        ),
    ] {
        let mut config = drive_config(layout, n, measure);
        config.arena.steps = steps;
        config.channel.medium = medium;
        config.channel.message = message;
        let forced = (n <= 32).then_some(ThreadLayout::Swarm);
        let what = format!("{layout:?} N = {n} {measure:?}");
        trials_agree(config, forced, ThreadLayout::Swarm, &keys, &what);
    }
}

/// SPEC §10 at the largest N: a disc of 65534 driving, a few steps.
#[test]
fn a_swarm_of_65534_drives_alike_on_both_backends() {
    let mut config = drive_config(Layout::Disc, 65534, FitnessMeasure::Flock);
    config.arena.steps = 10;
    config.channel.message = Message::Heading;
    let model = Model::new(config).unwrap();
    let genotypes = vec![talkative(3)];
    let groups = groups_on_trials(1, &[TrialKey { seed: 1, trial: 0 }]);
    let cpu = CpuEvaluator::new(model.clone(), Some(2))
        .unwrap()
        .evaluate(&genotypes, &groups)
        .unwrap();
    let mut gpu = GpuEvaluator::new(context(), model).unwrap();
    assert_eq!(gpu.thread_layout(), ThreadLayout::Swarm);
    let got = gpu.evaluate(&genotypes, &groups).unwrap();
    if gpu.exact() {
        assert_eq!(got[0].to_bits(), cpu[0].to_bits());
    }
    assert!(cpu[0] > 0.0);
}

#[test]
fn drive_records_agree_with_the_cpu() {
    let mut config = drive_config(Layout::Grid, 9, FitnessMeasure::Flock);
    config.arena.steps = 200;
    config.arena.spacing_m = 0.075;
    let model = Model::new(config).unwrap();
    let key = TrialKey { seed: 2, trial: 3 };
    let record = |e: &mut dyn Evaluator| e.record(&talkative(5), key).unwrap();
    let cpu = record(&mut CpuEvaluator::new(model.clone(), Some(2)).unwrap());
    for layout in [ThreadLayout::Groups, ThreadLayout::Swarm] {
        let options = GpuOptions {
            layout: Some(layout),
            ..Default::default()
        };
        let mut gpu = GpuEvaluator::with_options(context(), model.clone(), options).unwrap();
        if gpu.exact() {
            assert!(record(&mut gpu) == cpu, "{layout:?}");
        }
    }
    assert!(cpu
        .iter()
        .any(|r| r.flags & gpu_align::evaluator::BLOCKED != 0));
}

/// A jammed disc of 64 (robots 7.5 cm apart) on the swarm layout: blocked
/// moves in the records, cells that change every step.
#[test]
fn swarm_drive_records_agree_with_the_cpu() {
    let mut config = drive_config(Layout::Disc, 64, FitnessMeasure::Flock);
    config.arena.steps = 150;
    config.arena.spacing_m = 0.075;
    let model = Model::new(config).unwrap();
    let key = TrialKey { seed: 4, trial: 1 };
    let record = |e: &mut dyn Evaluator| e.record(&talkative(9), key).unwrap();
    let cpu = record(&mut CpuEvaluator::new(model.clone(), Some(2)).unwrap());
    let mut gpu = GpuEvaluator::new(context(), model).unwrap();
    assert_eq!(gpu.thread_layout(), ThreadLayout::Swarm);
    if gpu.exact() {
        assert!(record(&mut gpu) == cpu);
    }
    let blocked = cpu
        .iter()
        .filter(|r| r.flags & gpu_align::evaluator::BLOCKED != 0)
        .count();
    assert!(blocked > 0, "none blocked");
}

#[test]
fn layouts_that_cannot_drive_refuse_it() {
    let model = Model::new(drive_config(Layout::Ring, 6, FitnessMeasure::Flock)).unwrap();
    for layout in [ThreadLayout::Robots, ThreadLayout::Workgroup] {
        let options = GpuOptions {
            layout: Some(layout),
            ..Default::default()
        };
        let Err(e) = GpuEvaluator::with_options(context(), model.clone(), options) else {
            panic!("{layout:?} took drive");
        };
        assert!(
            e.to_string().contains("does not run arena.motion = drive"),
            "{e}"
        );
    }
}

/// Under drive a CPU adapter takes the groups layout only while compiling
/// its kernel pays (`CPU_DRIVE_GROUPS_ROBOTS`), a real GPU up to 32
/// robots; a group too large for the groups layout is pointed to the
/// swarm layout, the one that drives it.
#[test]
fn drive_picks_and_points_to_layouts_that_drive() {
    use gpu_align::gpu::{CPU_DRIVE_GROUPS_ROBOTS, MAX_NARROW_ROBOTS};
    let ctx = context();
    let cpu_like = ctx.adapter.get_info().device_type == wgpu::DeviceType::Cpu;
    let most = if cpu_like {
        CPU_DRIVE_GROUPS_ROBOTS
    } else {
        MAX_NARROW_ROBOTS
    };
    assert_eq!(
        ThreadLayout::for_adapter(&ctx, most, true),
        ThreadLayout::Groups
    );
    assert_eq!(
        ThreadLayout::for_adapter(&ctx, most + 1, true),
        ThreadLayout::Swarm
    );
    // Spin keeps its own choice on a CPU adapter: per group up to 32.
    if cpu_like {
        assert_eq!(
            ThreadLayout::for_adapter(&ctx, 32, false),
            ThreadLayout::Groups
        );
    }
    let model = Model::new(drive_config(Layout::Disc, 40, FitnessMeasure::Flock)).unwrap();
    let options = GpuOptions {
        layout: Some(ThreadLayout::Groups),
        ..Default::default()
    };
    let Err(e) = GpuEvaluator::with_options(ctx, model, options) else {
        panic!("the groups layout took 40 robots");
    };
    assert!(e.to_string().contains("use --gpu-layout swarm"), "{e}");
}
