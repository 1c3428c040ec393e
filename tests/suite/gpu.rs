//! The GPU path against the CPU reference: pcg4d bit for bit, each stage on
//! the same random state, and whole trials. These tests need a Vulkan (or
//! Metal, DX12) adapter — lavapipe in CI — and fail without one: a GPU test
//! never passes by skipping.
//!
//! On Vulkan the shaders run as exact SPIR-V (src/gpu/spirv.rs), and every
//! comparison here is bit for bit: each stage's outputs, each trial's
//! fitness, each step's record. Elsewhere (Metal, DX12: wgpu compiles the
//! shaders, and the driver may fuse and reassociate) the tests fall back to
//! the tolerances written beside them. `vulkan_takes_the_exact_path`
//! keeps the fallback from ever applying to lavapipe.

use gpu_align::config::{FitnessPairs, Layout, Medium};
use gpu_align::cpu::channel::{receive_each, Candidate};
use gpu_align::cpu::ctrnn::{update, NetworkLanes};
use gpu_align::cpu::kinematics::turn;
use gpu_align::cpu::lanes::{F32s, Mask, U32s, LANES};
use gpu_align::cpu::random::KeyLanes;
use gpu_align::cpu::{fitness::alignment_term, CpuEvaluator};
use gpu_align::evaluator::groups_on_trials;
use gpu_align::experiments::trace::trace;
use gpu_align::gpu::stages::StageHarness;
use gpu_align::gpu::{GpuContext, GpuEvaluator, GpuOptions, ThreadLayout};
use gpu_align::model::metrics::angular_distance;
use gpu_align::model::random::{pcg4d, unit};
use gpu_align::{Evaluator, Genotype, Model, Network, TrialKey};

use crate::util::{model, random_genotype, random_genotypes, robot, talkative};

pub fn context() -> GpuContext {
    GpuContext::new(true).unwrap_or_else(|e| {
        panic!("{e}. The GPU tests need an adapter: on Debian, apt-get install mesa-vulkan-drivers (lavapipe)")
    })
}

fn harness(m: &Model) -> StageHarness {
    StageHarness::new(context(), m).unwrap()
}

/// A stream of test inputs.
fn word(i: u32, salt: u32) -> u32 {
    pcg4d([i, salt, 0xABCD, 17])[0]
}

#[test]
fn vulkan_takes_the_exact_path() {
    let ctx = context();
    if ctx.adapter.get_info().backend == wgpu::Backend::Vulkan {
        assert!(
            ctx.exact,
            "{}: the shaders must run as exact SPIR-V",
            ctx.describe()
        );
    }
}

/// Bit for bit on the exact path, else within `tolerance`.
fn agrees(exact: bool, gpu: f32, cpu: f32, tolerance: f32) -> bool {
    if exact {
        gpu.to_bits() == cpu.to_bits()
    } else {
        (gpu - cpu).abs() <= tolerance
    }
}

#[test]
fn pcg4d_is_bit_exact() {
    let m = model(Layout::Ring, 4, Medium::Slotted);
    let mut input = vec![];
    let edges = [0u32, 1, 2, 0x7FFF_FFFF, 0x8000_0000, 0xFFFF_FFFE, u32::MAX];
    for &a in &edges {
        for &b in &edges {
            for c in [0u32, 3, 1499, u32::MAX] {
                for d in [0u32, 0xFFFF, (5 << 16) | 3, (31 << 16) | 0xFFFF] {
                    input.extend([a, b, c, d]);
                }
            }
        }
    }
    for i in 0..5000 {
        input.extend([word(i, 0), word(i, 1), i, word(i, 3)]);
    }
    let items = input.len() / 4;
    let out = harness(&m)
        .run(
            "test_pcg4d",
            &[],
            &input,
            input.len(),
            StageHarness::workgroups_for(items),
        )
        .unwrap();
    for (i, (v, o)) in input.chunks(4).zip(out.chunks(4)).enumerate() {
        assert_eq!(
            pcg4d([v[0], v[1], v[2], v[3]]),
            [o[0], o[1], o[2], o[3]],
            "item {i}: {v:x?}"
        );
    }
}

#[test]
fn ctrnn_stage_matches() {
    // 1003 robots (not a multiple of 64), each its own genotype and state.
    let m = model(Layout::Ring, 4, Medium::Slotted);
    let items = 1003;
    let nets: Vec<Network> = (0..items)
        .map(|i| m.decode(&random_genotype(500 + i)).unwrap())
        .collect();
    let mut input = vec![];
    let mut states = vec![];
    for i in 0..items {
        let mut r = robot(0.0);
        let sensors = word(i, 10) & 0xFF;
        let message = word(i, 11) & 7;
        input.extend([i, sensors, message]);
        for k in 0..12 {
            let y = (unit(word(i, 20 + k)) - 0.5) * 20.0;
            input.push(y.to_bits());
            if k < 7 {
                r.inter[k as usize] = F32s::splat(y)
            } else {
                r.output[k as usize - 7] = F32s::splat(y)
            }
        }
        r.sensors = U32s::splat(sensors);
        r.message_in = U32s::splat(message);
        states.push(r);
    }
    let mut harness = harness(&m);
    let exact = harness.exact();
    let out = harness
        .run(
            "test_ctrnn",
            &nets,
            &input,
            15 * items as usize,
            StageHarness::workgroups_for(items as usize),
        )
        .unwrap();
    // Off the exact path the driver may fuse a multiply and an add, so
    // potentials agree to a few ulp of the largest term in their sum
    // (|w·σ| ≤ 6, 18 terms): 2e-5 absolute, and a threshold (o > 0.5) may
    // flip only where o is that close to 0.5.
    let mut flips = 0;
    for i in 0..items as usize {
        let net = NetworkLanes::new(&[&nets[i]; LANES]);
        let mut cpu = states[i];
        update(&m.params, &net, &mut cpu);
        let o = &out[15 * i..15 * (i + 1)];
        for (k, &bits) in o[..7].iter().enumerate() {
            let (g, c) = (f32::from_bits(bits), cpu.inter[k].0[0]);
            assert!(
                agrees(exact, g, c, 2e-5),
                "robot {i} inter {k}: gpu {g} cpu {c}"
            );
        }
        for k in 0..5 {
            let (g, c) = (f32::from_bits(o[7 + k]), cpu.output[k].0[0]);
            assert!(
                agrees(exact, g, c, 2e-5),
                "robot {i} output {k}: gpu {g} cpu {c}"
            );
        }
        assert!(
            agrees(exact, f32::from_bits(o[12]), cpu.command.0[0], 1e-5),
            "robot {i} command"
        );
        if (o[13] != 0) != cpu.emitting.0[0] || o[14] != cpu.message_out.0[0] {
            flips += 1;
        }
    }
    assert!(
        flips <= (!exact) as u32,
        "{flips} of {items} robots decided otherwise on the GPU"
    );
}

#[test]
fn kinematics_stage_matches() {
    let m = model(Layout::Ring, 4, Medium::Slotted);
    let items = 2001u32;
    let mut input = vec![];
    for i in 0..items {
        let heading = std::f32::consts::TAU * unit(word(i, 30));
        let command = 2.0 * unit(word(i, 31)) - 1.0;
        input.extend([heading.to_bits(), command.to_bits(), word(i, 32)]);
    }
    let mut harness = harness(&m);
    let exact = harness.exact();
    let out = harness
        .run(
            "test_kinematics",
            &[],
            &input,
            items as usize,
            StageHarness::workgroups_for(items as usize),
        )
        .unwrap();
    for (i, v) in input.chunks(3).enumerate() {
        let (heading, command) = (
            F32s::splat(f32::from_bits(v[0])),
            F32s::splat(f32::from_bits(v[1])),
        );
        let cpu = turn(&m.params, heading, command, U32s::splat(v[2])).0[0];
        let gpu = f32::from_bits(out[i]);
        // Off the exact path, a fused multiply-add in θ + ω·dt: a few ulp
        // of 2π, across the wrap too.
        assert!(
            if exact {
                gpu.to_bits() == cpu.to_bits()
            } else {
                angular_distance(cpu, gpu) <= 2e-6
            },
            "item {i}: gpu {gpu} cpu {cpu}"
        );
        assert!((0.0..std::f32::consts::TAU).contains(&gpu));
    }
}

#[test]
fn channel_stage_matches() {
    // The three media, and the slotted one with message content ablated;
    // the narrow layouts' widest group, 32 robots on a grid, whose senders
    // fill every bit of the masks; and heading messages (SPEC v5), with
    // and without compass noise.
    use gpu_align::config::Message::{Heading, Network};
    for (layout, n, medium, received, message, noise) in [
        (Layout::Ring, 6, Medium::Ideal, None, Network, 0.0),
        (Layout::Ring, 6, Medium::HalfDuplex, None, Network, 0.0),
        (Layout::Ring, 6, Medium::Slotted, None, Network, 0.0),
        (Layout::Ring, 6, Medium::Slotted, Some(0b011), Network, 0.0),
        (Layout::Grid, 32, Medium::Ideal, None, Network, 0.0),
        (Layout::Ring, 6, Medium::Slotted, None, Heading, 0.0),
        (Layout::Grid, 32, Medium::Ideal, None, Heading, 60.0),
    ] {
        let n: u32 = n;
        let mut config = model(layout, n, medium).config;
        config.channel.received_message = received;
        config.channel.message = message;
        config.channel.heading_noise = noise;
        let m = Model::new(config).unwrap();
        let groups = 400u32;
        let mut input = vec![];
        let mut cpu = vec![];
        for g in 0..groups {
            let (seed, trial, t) = (word(g, 40), word(g, 41), word(g, 42) % 1500);
            input.extend([seed, trial, t]);
            let mut robots = vec![];
            let mut slots = vec![];
            for r in 0..n {
                let w = word(g * 64 + r, 43);
                let emitting = w & 1 == 1;
                let (message, slot, message_in) = ((w >> 1) & 7, (w >> 4) & 7, (w >> 7) & 7);
                let heading = std::f32::consts::TAU * unit(word(g * 64 + r, 44));
                input.extend([
                    emitting as u32,
                    message,
                    slot,
                    heading.to_bits(),
                    message_in,
                ]);
                let mut rl = robot(heading);
                rl.emitting = Mask::splat(emitting);
                rl.message_out = U32s::splat(message);
                rl.message_in = U32s::splat(message_in);
                robots.push(rl);
                slots.push(U32s::splat(slot));
            }
            let keys = KeyLanes {
                seed: U32s::splat(seed),
                trial: U32s::splat(trial),
            };
            let mut scratch = vec![Candidate::default(); n as usize];
            receive_each(
                &m.params,
                &m.geometry,
                &keys,
                t,
                &slots,
                &mut robots,
                &mut scratch,
            );
            cpu.extend(
                robots
                    .iter()
                    .map(|r| (r.sensors.0[0], r.message_in.0[0], r.senders.0[0])),
            );
        }
        let mut harness = harness(&m);
        let exact = harness.exact();
        let out = harness
            .run(
                "test_channel",
                &[],
                &input,
                (3 * n * groups) as usize,
                groups,
            )
            .unwrap();
        // Exact but for the sensor choice: φ = (b − θ) + n_b may be rounded
        // differently (a fused multiply-add in n_b), which matters only within
        // an ulp of a boundary between sensors.
        let differ = cpu
            .iter()
            .enumerate()
            .filter(|&(i, &(s, msg, from))| {
                out[3 * i] != s || out[3 * i + 1] != msg || out[3 * i + 2] != from
            })
            .count();
        let heard = cpu.iter().filter(|(s, _, _)| *s != 0).count();
        assert!(
            heard > cpu.len() / 3,
            "{layout:?} N = {n} {medium:?}: too few receptions ({heard}) to exercise the channel"
        );
        assert!(
            differ <= (!exact) as usize,
            "{layout:?} N = {n} {medium:?}: {differ} of {} receivers differ",
            cpu.len()
        );
        if n == 32 {
            let from_31 = cpu.iter().filter(|(_, _, from)| from >> 31 != 0).count();
            assert!(from_31 > 0, "no receiver heard robot 31");
        }
        if message == Heading {
            // Every sector latched somewhere: the messages are headings.
            let mut codes = [0; 8];
            for &(s, msg, _) in &cpu {
                codes[msg as usize] += (s != 0) as u32;
            }
            assert!(
                codes.iter().all(|&c| c > 0),
                "{layout:?} N = {n}: {codes:?}"
            );
        }
    }
}

#[test]
fn fitness_stage_matches() {
    use gpu_align::config::FitnessMeasure::{Order, Spread};
    use gpu_align::config::FitnessPairs::{Earshot, Max, Mean};
    // The ring of 16 has pairs out of earshot (beyond 27.5 cm, or behind a
    // neighbour); the disc of 16 is SPEC §1's swarm.
    for (layout, n, pairs, measure) in [
        (Layout::Ring, 2, Max, Spread),
        (Layout::Ring, 4, Max, Spread),
        (Layout::Ring, 6, Mean, Spread),
        (Layout::Ring, 16, Max, Spread),
        (Layout::Ring, 16, Earshot, Spread),
        (Layout::Disc, 16, Earshot, Spread),
        (Layout::Ring, 6, Max, Order),
        (Layout::Disc, 16, Max, Order),
    ] {
        let mut config = model(layout, n, Medium::Slotted).config;
        config.fitness.pairs = pairs;
        config.fitness.measure = measure;
        let m = Model::new(config).unwrap();
        let groups = 300u32;
        let headings: Vec<f32> = (0..groups * n)
            .map(|i| std::f32::consts::TAU * unit(word(i, 50 + n)))
            .collect();
        let input: Vec<u32> = headings.iter().map(|h| h.to_bits()).collect();
        let mut harness = harness(&m);
        let exact = harness.exact();
        let out = harness
            .run("test_fitness", &[], &input, groups as usize, groups)
            .unwrap();
        for g in 0..groups as usize {
            let robots: Vec<_> = headings[g * n as usize..(g + 1) * n as usize]
                .iter()
                .map(|&h| robot(h))
                .collect();
            let cpu = alignment_term(&m.params, &m.geometry, &robots).0[0];
            let gpu = f32::from_bits(out[g]);
            // Same operations in the same order; off the exact path the
            // division (and the order's sqrt) may round differently.
            assert!(
                agrees(exact, gpu, cpu, 1e-6),
                "{layout:?} N = {n} {pairs:?} {measure:?} group {g}: gpu {gpu} cpu {cpu}"
            );
            let headings = &headings[g * n as usize..(g + 1) * n as usize];
            assert_eq!(
                cpu.to_bits(),
                m.heading_term(headings).to_bits(),
                "one group's twin"
            );
        }
    }
}

#[test]
fn a_batch_split_into_passes_gives_the_same_fitness() {
    let mut config = model(Layout::Ring, 4, Medium::Slotted).config;
    config.arena.steps = 100;
    let m = Model::new(config).unwrap();
    let genotypes: Vec<Genotype> = (0..25).map(|i| talkative(600 + i)).collect();
    let keys: Vec<TrialKey> = (0..4).map(|e| TrialKey { seed: 2, trial: e }).collect();
    let groups = groups_on_trials(genotypes.len(), &keys);
    let mut gpu = GpuEvaluator::new(context(), m).unwrap();
    let whole = gpu.evaluate(&genotypes, &groups).unwrap();
    gpu.limit_groups_per_pass(33);
    assert_eq!(gpu.evaluate(&genotypes, &groups).unwrap(), whole);
}

/// A random genotype whose output 20 is driven hard, so its robots emit
/// often and what they hear changes what they do.
/// The thread layouts of the GPU kernel for N ≤ 32: every whole-trial test
/// runs each. The workgroup layout, made for larger groups, runs in
/// `whole_trials_agree_with_the_cpu` and `large_groups_agree_with_the_cpu`
/// (a workgroup of 2 robots per group is too slow on lavapipe for the rest).
const LAYOUTS: [ThreadLayout; 2] = [ThreadLayout::Robots, ThreadLayout::Groups];

fn gpu(m: &Model, layout: ThreadLayout) -> GpuEvaluator {
    let options = GpuOptions {
        layout: Some(layout),
        checked: false,
        ..Default::default()
    };
    GpuEvaluator::with_options(context(), m.clone(), options).unwrap()
}

/// How closely a GPU layout's fitness follows the CPU's on the same groups.
#[derive(Debug)]
struct Agreement {
    layout: ThreadLayout,
    /// The GPU path ran exact SPIR-V.
    exact: bool,
    /// Trials with the CPU's bits, of `trials`.
    identical: usize,
    trials: usize,
    /// Fraction of trials within 1e-4.
    close: f64,
    largest: f32,
    /// Difference of the means over all trials.
    mean: f64,
}

impl Agreement {
    /// Every trial bit for bit on the exact path; elsewhere at least
    /// `min_close` of them within 1e-4.
    fn holds(&self, min_close: f64) -> bool {
        if self.exact {
            self.identical == self.trials
        } else {
            self.close >= min_close
        }
    }
}

/// Runs the CPU and each of `layouts` on the same groups: for each set of
/// genotypes, one agreement per layout (one GPU pipeline per layout for
/// all the sets; building one is most of a small test's time).
fn compare_layouts(
    m: &Model,
    layouts: &[ThreadLayout],
    sets: &[&[Genotype]],
    keys: &[TrialKey],
) -> Vec<Vec<Agreement>> {
    let mut cpu = CpuEvaluator::new(m.clone(), None).unwrap();
    let mut gpus: Vec<_> = layouts.iter().map(|&l| (l, gpu(m, l))).collect();
    sets.iter()
        .map(|genotypes| {
            let groups = groups_on_trials(genotypes.len(), keys);
            let cpu = cpu.evaluate(genotypes, &groups).unwrap();
            let mean_cpu = cpu.iter().map(|&x| x as f64).sum::<f64>() / cpu.len() as f64;
            gpus.iter_mut()
                .map(|(layout, evaluator)| {
                    let gpu = evaluator.evaluate(genotypes, &groups).unwrap();
                    assert_eq!(gpu.len(), groups.len());
                    let diff: Vec<f32> = cpu.iter().zip(&gpu).map(|(c, g)| (c - g).abs()).collect();
                    let close =
                        diff.iter().filter(|&&d| d <= 1e-4).count() as f64 / diff.len() as f64;
                    let mean_gpu = gpu.iter().map(|&x| x as f64).sum::<f64>() / gpu.len() as f64;
                    Agreement {
                        layout: *layout,
                        exact: evaluator.exact(),
                        identical: cpu
                            .iter()
                            .zip(&gpu)
                            .filter(|(c, g)| c.to_bits() == g.to_bits())
                            .count(),
                        trials: gpu.len(),
                        close,
                        largest: diff.iter().cloned().fold(0.0, f32::max),
                        mean: (mean_cpu - mean_gpu).abs(),
                    }
                })
                .collect()
        })
        .collect()
}

/// Fraction of robot-steps with a reception, over a few traced trials.
fn reception_rate(m: &Model, genotypes: &[Genotype], keys: &[TrialKey]) -> f64 {
    let (mut heard, mut total) = (0, 0);
    let mut cpu = CpuEvaluator::new(m.clone(), None).unwrap();
    for g in genotypes.iter().take(5) {
        let t = trace(m, &mut cpu, g, keys[0]).unwrap();
        heard += t
            .rows
            .iter()
            .filter(|r| r.s1 + r.s2 + r.s3 + r.s4 + r.s5 + r.s6 + r.s7 + r.s8 > 0)
            .count();
        total += t.rows.len();
    }
    heard as f64 / total as f64
}

#[test]
fn whole_trials_agree_with_the_cpu() {
    // 1001 groups per case: 143 genotypes × 7 trials, not a multiple of any workgroup's group count.
    let keys: Vec<TrialKey> = (0..7).map(|e| TrialKey::evolution(2024, 1, 7, e)).collect();
    let random = random_genotypes(143, 77);
    let talking: Vec<Genotype> = (0..143).map(|i| talkative(9000 + i)).collect();
    // Each pair of the three factors once (a Latin square of 9 models
    // rather than all 27, a kernel each): every layout at every N and on
    // every medium, every medium at every N. N sets loop bounds and the
    // geometry; the layouts and the media meet in the channel, and each of
    // their pairings is here.
    let media = [Medium::Ideal, Medium::HalfDuplex, Medium::Slotted];
    let layouts = [LAYOUTS[0], LAYOUTS[1], ThreadLayout::Workgroup];
    for (i, n) in [2, 4, 6].into_iter().enumerate() {
        for (j, medium) in media.into_iter().enumerate() {
            let layout = layouts[(i + j) % 3];
            let m = model(Layout::Ring, n, medium);
            let rate = reception_rate(&m, &talking, &keys);
            eprintln!(
                "N = {n} {medium:?}: talking robots receive on {:.1}% of robot-steps",
                100.0 * rate
            );
            assert!(
                rate > 0.2,
                "N = {n} {medium:?}: the talking genotypes hear on only {rate:.3} of robot-steps"
            );
            let agreements = compare_layouts(&m, &[layout], &[&random, &talking], &keys);
            for ((kind, min_close), by_layout) in [("random", 0.95), ("talking", 0.85)]
                .into_iter()
                .zip(agreements)
            {
                for a in by_layout {
                    let case = format!("N = {n} {medium:?} {kind}, {:?}", a.layout);
                    eprintln!(
                        "{case}: {} of {} trials identical, {:.1}% within 1e-4, largest {:.2e}, means differ by {:.2e}",
                        a.identical, a.trials, 100.0 * a.close, a.largest, a.mean
                    );
                    assert!(a.holds(min_close), "{case}: {a:?}");
                    assert!(
                        a.largest <= 0.35,
                        "{case}: a trial differs by {}",
                        a.largest
                    );
                    assert!(a.mean <= 2e-3, "{case}: the means differ by {}", a.mean);
                }
            }
        }
    }
}

#[test]
fn any_batch_size_and_group_size() {
    // One group, and group counts that leave workgroups part-empty. (The
    // ring and the default medium, as the other tests at these N: the
    // kernels compiled for them serve here too.) Not N = 32: its `groups`
    // kernel takes lavapipe over a minute to compile cold, its loops over
    // 32 × 32 pairs unrolled into one invocation, and all that differs at
    // 32 is the width of the sender masks, which `channel_stage_matches`
    // fills.
    // N = 16 on the `robots` layout alone, whose kernel the checked and
    // cut-short tests compile too: the `groups` kernel of N = 16 runs the
    // same group indexing as at N = 3 and 4, and takes lavapipe 20 s to
    // compile cold.
    let both = &LAYOUTS[..];
    let robots = &[ThreadLayout::Robots][..];
    for (n, groups, layouts) in [(4, 1, both), (3, 5, both), (16, 37, robots)] {
        let mut config = model(Layout::Ring, n, Medium::Slotted).config;
        config.arena.steps = 60;
        let m = Model::new(config).unwrap();
        let genotypes: Vec<Genotype> = (0..groups).map(|i| talkative(300 + i)).collect();
        let keys = [TrialKey { seed: 5, trial: 1 }];
        for a in compare_layouts(&m, layouts, &[&genotypes], &keys).remove(0) {
            assert!(a.holds(0.8), "N = {n}, {groups} groups: {a:?}");
        }
    }
    // 65536 groups in one pass, short trials.
    for (n, layouts) in [(4, both), (16, robots)] {
        let mut config = model(Layout::Ring, n, Medium::Slotted).config;
        config.arena.steps = 6;
        let m = Model::new(config).unwrap();
        let genotypes: Vec<Genotype> = (0..256).map(|i| talkative(400 + i)).collect();
        let keys: Vec<TrialKey> = (0..256).map(|e| TrialKey { seed: 8, trial: e }).collect();
        for a in compare_layouts(&m, layouts, &[&genotypes], &keys).remove(0) {
            assert!(a.holds(0.99), "N = {n}, 65536 groups: {a:?}");
        }
    }
    // More robots than a layout takes is a clear error.
    let m = model(Layout::Ring, 33, Medium::Slotted);
    for layout in [ThreadLayout::Robots, ThreadLayout::Groups] {
        let options = GpuOptions {
            layout: Some(layout),
            checked: false,
            ..Default::default()
        };
        let err = GpuEvaluator::with_options(context(), m.clone(), options)
            .err()
            .expect("N = 33 must not fit the narrow layouts");
        assert!(err.to_string().contains("--gpu-layout workgroup"), "{err}");
    }
    let ctx = context();
    let most = ctx.max_robots();
    assert!(
        most >= 256,
        "the adapter takes only {most} robots per group"
    );
    let options = GpuOptions {
        layout: Some(ThreadLayout::Workgroup),
        ..Default::default()
    };
    let past = model(Layout::Ring, most + 1, Medium::Slotted);
    let err = GpuEvaluator::with_options(ctx, past, options)
        .err()
        .expect("past the adapter's workgroup must not fit the workgroup layout");
    assert!(
        err.to_string().contains(&format!(
            "at most {most} on this adapter (use --gpu-layout swarm)"
        )),
        "{err}"
    );
}

#[test]
fn large_groups_agree_with_the_cpu() {
    // The workgroup layout at N = 64 and 256 against the CPU path. H_t is
    // the mean over pairs here: under the default maximum, F of 64 or more
    // robots is ~1e-5 whatever they do and could not tell a wrong channel.
    for (layout, n) in [(Layout::Ring, 64), (Layout::Grid, 64), (Layout::Grid, 256)] {
        let mut config = model(layout, n, Medium::Slotted).config;
        config.arena.steps = 200;
        config.fitness.pairs = FitnessPairs::Mean;
        let m = Model::new(config).unwrap();
        let genotypes: Vec<Genotype> = (0..12).map(|i| talkative(500 + i)).collect();
        let keys: Vec<TrialKey> = (0..2).map(|e| TrialKey { seed: 6, trial: e }).collect();
        let rate = reception_rate(&m, &genotypes, &keys);
        assert!(
            rate > 0.2,
            "{layout:?} N = {n}: robots hear on only {rate:.3} of robot-steps"
        );
        let groups = groups_on_trials(genotypes.len(), &keys);
        let cpu = CpuEvaluator::new(m.clone(), None)
            .unwrap()
            .evaluate(&genotypes, &groups)
            .unwrap();
        let mut evaluator = gpu(&m, ThreadLayout::Workgroup);
        let gpu = evaluator.evaluate(&genotypes, &groups).unwrap();
        let count = |same: &dyn Fn(f32, f32) -> bool| {
            cpu.iter().zip(&gpu).filter(|(c, g)| same(**c, **g)).count()
        };
        let identical = count(&|c, g| c.to_bits() == g.to_bits());
        let close = count(&|c, g| (c - g).abs() <= 1e-4);
        eprintln!("{layout:?} N = {n}: {identical} of {} trials identical, {close} within 1e-4, receptions on {:.1}% of robot-steps", cpu.len(), 100.0 * rate);
        let holds = if evaluator.exact() {
            identical == cpu.len()
        } else {
            close * 10 >= cpu.len() * 8
        };
        assert!(
            holds,
            "{layout:?} N = {n}: {identical} identical, {close} of {} within 1e-4: {cpu:?} vs {gpu:?}",
            cpu.len()
        );
    }
    // Step by step at N = 64: who hears what, and the messages latched.
    let mut config = model(Layout::Ring, 64, Medium::Slotted).config;
    config.arena.steps = 100;
    let m = Model::new(config).unwrap();
    let mut cpu = CpuEvaluator::new(m.clone(), Some(1)).unwrap();
    let mut gpu = gpu(&m, ThreadLayout::Workgroup);
    let mut same = 0;
    for k in 0..4 {
        let (g, key) = (talkative(600 + k), TrialKey { seed: 2, trial: k });
        let (c, d) = (cpu.record(&g, key).unwrap(), gpu.record(&g, key).unwrap());
        assert_eq!(c.len(), d.len());
        same += if gpu.exact() {
            bits(&c) == bits(&d)
        } else {
            c.iter()
                .zip(&d)
                .all(|(a, b)| (a.flags, a.sensors, a.senders) == (b.flags, b.sensors, b.senders))
        } as u32;
    }
    let least = if gpu.exact() { 4 } else { 3 };
    assert!(
        same >= least,
        "only {same} of 4 traces at N = 64 agree (exact: {})",
        gpu.exact()
    );
}

/// A trace's records as words, to compare bit for bit.
fn bits(records: &[gpu_align::evaluator::StepRecord]) -> &[u32] {
    bytemuck::cast_slice(records)
}

#[test]
fn gpu_traces_follow_the_cpu_trace() {
    // On the exact path every record of every step has the CPU's bits.
    // Elsewhere the records agree until an ulp tips a threshold; most
    // trials of talking robots stay identical in their discrete parts for
    // the first 200 steps, and headings agree to 1e-4 while they do.
    let m = model(Layout::Ring, 4, Medium::Slotted);
    let mut cpu = CpuEvaluator::new(m.clone(), Some(1)).unwrap();
    let mut gpu = GpuEvaluator::new(context(), m.clone()).unwrap();
    let (mut same, mut heard) = (0, 0);
    let trials = 20;
    for k in 0..trials {
        let g = talkative(70 + k);
        let key = TrialKey { seed: 3, trial: k };
        let (c, d) = (cpu.record(&g, key).unwrap(), gpu.record(&g, key).unwrap());
        assert_eq!(c.len(), d.len());
        if gpu.exact() {
            assert!(bits(&c) == bits(&d), "trial {k}: the records differ");
        }
        let early = 200 * 4;
        heard += c[..early].iter().filter(|r| r.sensors != 0).count();
        let discrete = c[..early]
            .iter()
            .zip(&d[..early])
            .all(|(a, b)| a.flags == b.flags && a.sensors == b.sensors);
        if discrete {
            same += 1;
            for (a, b) in c[..early].iter().zip(&d[..early]) {
                assert!(
                    angular_distance(a.heading, b.heading) < 1e-4,
                    "trial {k}: {a:?} vs {b:?}"
                );
                assert!(
                    (a.command - b.command).abs() < 1e-4,
                    "trial {k}: {a:?} vs {b:?}"
                );
            }
        }
    }
    assert!(
        heard > 200,
        "the traced robots must talk ({heard} receptions)"
    );
    assert!(
        same >= 15,
        "only {same} of {trials} GPU traces follow the CPU's for 200 steps"
    );
}

#[test]
fn a_trace_streamed_in_segments_is_the_whole_trace() {
    // The device holds one segment of a trace's records at a time; with a
    // segment of one chunk (dispatches of 7 steps, so segments end inside
    // the trial's halves), every step still arrives once, in order, with
    // the bits of the whole trace and, on the exact path, the CPU's.
    for (layout, robots) in [(Layout::Ring, 4), (Layout::Disc, 64)] {
        let m = model(layout, robots, Medium::Slotted);
        let options = gpu_align::gpu::GpuOptions {
            steps_per_dispatch: Some(7),
            ..Default::default()
        };
        let mut whole = GpuEvaluator::with_options(context(), m.clone(), options).unwrap();
        let mut streamed = GpuEvaluator::with_options(context(), m.clone(), options).unwrap();
        streamed.limit_record_segment(1);
        let g = talkative(5);
        let key = TrialKey { seed: 2, trial: 1 };
        let records = whole.record(&g, key).unwrap();
        let mut seen = vec![];
        let mut steps = vec![];
        streamed
            .record_each(&g, key, &mut |t, step| {
                steps.push(t);
                seen.extend_from_slice(step);
                Ok(())
            })
            .unwrap();
        assert_eq!(steps, (0..m.steps()).collect::<Vec<_>>(), "N = {robots}");
        assert!(
            bits(&seen) == bits(&records),
            "N = {robots}: the streamed records differ"
        );
        if whole.exact() {
            let mut cpu = CpuEvaluator::new(m.clone(), Some(1)).unwrap();
            assert!(
                bits(&cpu.record(&g, key).unwrap()) == bits(&records),
                "N = {robots}: GPU and CPU records differ"
            );
            // With the potentials a dispatch runs one step, and a segment
            // of one chunk is one step's records and robot states; the
            // trial's F_e comes through the segments too.
            let with_potentials = |e: &mut dyn Evaluator| {
                let (mut records, mut potentials) = (vec![], vec![]);
                let recording = gpu_align::evaluator::Recording {
                    potentials: true,
                    fitness: true,
                };
                let fitness = e
                    .record_steps(&g, key, recording, &mut |_, step| {
                        records.extend_from_slice(step.records);
                        potentials.extend(step.potentials.iter().map(|y| y.to_bits()));
                        Ok(())
                    })
                    .unwrap();
                (
                    bits(&records).to_vec(),
                    potentials,
                    fitness.unwrap().to_bits(),
                )
            };
            let expected = with_potentials(&mut cpu);
            assert_eq!(expected.0, bits(&records), "N = {robots}");
            assert!(
                with_potentials(&mut streamed) == expected,
                "N = {robots}: the streamed potentials differ from the CPU's"
            );
        }
    }
}

#[test]
fn checked_and_unchecked_kernels_agree_bit_for_bit() {
    // wgpu's runtime checks change no arithmetic: with every index in range
    // both builds give the same bits. Whole default-length trials, so a
    // dispatch that ran past llvmpipe's loop limit would show here too.
    // One N per layout: the checks are the same code at every N, and each
    // checked kernel is a compile of its own (at N = 16 the checked
    // `groups` kernel, its loops bounded and not unrolled, takes lavapipe
    // half a minute cold).
    let every = vec![LAYOUTS[0], LAYOUTS[1], ThreadLayout::Workgroup];
    let cases: Vec<(u32, Vec<ThreadLayout>)> = vec![
        (6, every),
        (16, vec![ThreadLayout::Robots]),
        (64, vec![ThreadLayout::Workgroup]),
    ];
    for (n, layouts) in cases {
        let m = model(Layout::Ring, n, Medium::Slotted);
        let genotypes: Vec<Genotype> = (0..5).map(|i| talkative(800 + i)).collect();
        let keys: Vec<TrialKey> = (0..3).map(|e| TrialKey { seed: 4, trial: e }).collect();
        let groups = groups_on_trials(genotypes.len(), &keys);
        for layout in layouts {
            let run = |checked| {
                let options = GpuOptions {
                    layout: Some(layout),
                    checked,
                    ..Default::default()
                };
                GpuEvaluator::with_options(context(), m.clone(), options)
                    .unwrap()
                    .evaluate(&genotypes, &groups)
                    .unwrap()
            };
            assert_eq!(run(true), run(false), "N = {n}, {layout:?}");
        }
    }
}

#[test]
fn a_dispatch_cut_short_is_an_error_not_a_fitness() {
    // Whole 1500-step trials in one dispatch: far past llvmpipe's 65535
    // loop turns per invocation in every layout, so there its loops end
    // early, and the step counts read back with the fitness must say so.
    // A driver without that limit runs them whole and gives the fitness of
    // the usual dispatch sizes.
    let genotypes: Vec<Genotype> = (0..4).map(|i| talkative(900 + i)).collect();
    let keys: Vec<TrialKey> = (0..2).map(|e| TrialKey { seed: 9, trial: e }).collect();
    let groups = groups_on_trials(genotypes.len(), &keys);
    for (layout, n) in [
        (ThreadLayout::Groups, 6),
        (ThreadLayout::Robots, 16),
        (ThreadLayout::Workgroup, 64),
    ] {
        let m = model(Layout::Ring, n, Medium::Slotted);
        let run = |steps_per_dispatch| {
            let options = GpuOptions {
                layout: Some(layout),
                steps_per_dispatch,
                ..Default::default()
            };
            GpuEvaluator::with_options(context(), m.clone(), options)
                .unwrap()
                .evaluate(&genotypes, &groups)
        };
        let usual = run(None).expect("the usual dispatches run whole");
        let whole = run(Some(1500));
        if context().describe().contains("llvmpipe") {
            let err = whole.expect_err("llvmpipe cannot run 1500 steps in one dispatch");
            let message = err.to_string();
            eprintln!("{layout:?}, N = {n}: {message}");
            assert!(
                message.contains("of its 1500 steps")
                    && message.contains("llvmpipe")
                    && message.contains("dispatches of 1500 steps"),
                "{layout:?}: {message}"
            );
        } else {
            assert_eq!(whole.unwrap(), usual, "{layout:?}");
        }
    }
}

#[test]
fn batches_past_the_adapters_limits_split_or_are_refused() {
    // More groups than one pass's buffers hold: split into passes.
    let mut config = model(Layout::Ring, 4, Medium::Slotted).config;
    config.arena.steps = 2;
    let m = Model::new(config).unwrap();
    let mut gpu = GpuEvaluator::new(context(), m.clone()).unwrap();
    let per_pass = gpu.max_groups_per_pass() as usize;
    let genotypes: Vec<Genotype> = (0..16).map(|i| talkative(1000 + i)).collect();
    let trials = (2 * per_pass + 1).div_ceil(genotypes.len());
    let keys: Vec<TrialKey> = (0..trials as u32)
        .map(|e| TrialKey { seed: 10, trial: e })
        .collect();
    let groups = groups_on_trials(genotypes.len(), &keys);
    assert!(groups.len() > 2 * per_pass);
    let on_gpu = gpu.evaluate(&genotypes, &groups).unwrap();
    let on_cpu = CpuEvaluator::new(m.clone(), None)
        .unwrap()
        .evaluate(&genotypes, &groups)
        .unwrap();
    let close = on_gpu
        .iter()
        .zip(&on_cpu)
        .filter(|(g, c)| (*g - *c).abs() <= 1e-4)
        .count();
    assert!(
        close * 100 >= groups.len() * 99,
        "{close} of {} groups agree",
        groups.len()
    );
    // More genotypes than one binding holds: a clear error, no panic.
    let limits = gpu.context().limits();
    let binding = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let many = (binding / size_of::<gpu_align::Network>() as u64 + 1) as usize;
    let genotypes = vec![talkative(5); many];
    let groups: Vec<_> = (0..many as u32)
        .map(|g| gpu_align::Group {
            genotype: g,
            key: TrialKey { seed: 1, trial: 0 },
        })
        .collect();
    let err = gpu.evaluate(&genotypes, &groups).unwrap_err();
    assert!(
        err.to_string().contains("evaluate fewer at a time"),
        "{err}"
    );
}

#[test]
fn a_lost_device_is_an_error_not_a_hang_or_a_panic() {
    let mut config = model(Layout::Ring, 4, Medium::Slotted).config;
    config.arena.steps = 20;
    let m = Model::new(config).unwrap();
    let mut gpu = GpuEvaluator::new(context(), m).unwrap();
    let genotypes = [talkative(3)];
    let groups = groups_on_trials(1, &[TrialKey { seed: 1, trial: 0 }]);
    gpu.evaluate(&genotypes, &groups).unwrap();
    gpu.context().device.destroy();
    let err = gpu.evaluate(&genotypes, &groups).unwrap_err();
    eprintln!("after destroy(): {err}");
    assert!(err.to_string().starts_with("GPU: "), "{err}");
}

#[test]
fn the_disc_layout_and_the_model_options_agree_with_the_cpu() {
    // SPEC v4: the `disc` layout, H_t over the pairs in earshot, and the
    // order parameter, in every layout that takes the N. Bit for bit on the
    // exact path, like every whole-trial test. The second case also turns
    // on the paper's unknowns that are config values (SPEC §9.2, 9.5, 9.8:
    // emission read from the potentials, input neurons with a time
    // constant, multiplicative motor noise), each of which changes the
    // trial's bits, in the same kernel (one compile fewer for a cold run).
    use gpu_align::config::FitnessMeasure::{Order, Spread};
    use gpu_align::config::FitnessPairs::{Earshot, Max};
    use gpu_align::config::{Emission, MotorNoise};
    let every = [
        LAYOUTS[0],
        LAYOUTS[1],
        ThreadLayout::Workgroup,
        ThreadLayout::Swarm,
    ];
    // The last two cases carry heading messages (SPEC v5) with compass
    // noise.
    let cases: [(u32, _, _, bool, &[ThreadLayout]); 6] = [
        (6, Earshot, Spread, false, &every),
        (6, Max, Order, true, &every[1..]),
        (64, Earshot, Spread, false, &every[2..]),
        (64, Max, Order, false, &every[2..]),
        (6, Max, Order, false, &every),
        (64, Max, Order, false, &every[2..]),
    ];
    for (i, (n, pairs, measure, unknowns, layouts)) in cases.into_iter().enumerate() {
        let mut config = model(Layout::Disc, n, Medium::Slotted).config;
        config.arena.steps = 200;
        config.fitness.pairs = pairs;
        config.fitness.measure = measure;
        if unknowns {
            config.controller.emission = Emission::Potential;
            config.controller.input_tau_s = Some(1.0);
            config.controller.motor_noise_kind = MotorNoise::Multiplicative;
        }
        if i >= 4 {
            config.channel.message = gpu_align::config::Message::Heading;
            config.channel.heading_noise = 20.0;
        }
        let m = Model::new(config).unwrap();
        let genotypes: Vec<Genotype> = (0..12).map(|i| talkative(1200 + i)).collect();
        let keys: Vec<TrialKey> = (0..3).map(|e| TrialKey { seed: 13, trial: e }).collect();
        let rate = reception_rate(&m, &genotypes, &keys);
        assert!(
            rate > 0.2,
            "disc N = {n}: robots hear on only {rate:.3} of robot-steps"
        );
        for a in compare_layouts(&m, layouts, &[&genotypes], &keys).remove(0) {
            eprintln!("disc N = {n} {pairs:?} {measure:?}: {a:?}");
            assert!(a.holds(0.8), "disc N = {n} {pairs:?} {measure:?}: {a:?}");
        }
    }
}

#[test]
fn the_swarm_layout_agrees_with_the_cpu_past_a_workgroup() {
    // One invocation per robot over many workgroups, a dispatch per phase:
    // chosen past the adapter's workgroup, and any N when named. R follows
    // every heading of a large group (H_t under max is ~π whatever they do).
    use gpu_align::config::FitnessMeasure::Order;
    let ctx = context();
    let cpu_like = ctx.adapter.get_info().device_type == wgpu::DeviceType::Cpu;
    let at_64 = if cpu_like {
        ThreadLayout::Swarm
    } else {
        ThreadLayout::Workgroup
    };
    assert_eq!(ThreadLayout::for_adapter(&ctx, 64, false), at_64);
    let past = ctx.max_robots() + 1;
    assert_eq!(
        ThreadLayout::for_adapter(&ctx, past, false),
        ThreadLayout::Swarm
    );
    // Heading messages reach each receiver as their senders sent them,
    // through the signals buffer, not the headings being turned.
    use gpu_align::config::Message::{Heading, Network};
    for (layout, n, message) in [
        (Layout::Grid, 64, Network),
        (Layout::Disc, 64, Network),
        (Layout::Grid, 1024, Network),
        (Layout::Disc, 1024, Network),
        (Layout::Grid, 4096, Network),
        (Layout::Disc, 4096, Network),
        (Layout::Disc, 1024, Heading),
    ] {
        let mut config = model(layout, n, Medium::Slotted).config;
        config.arena.steps = 60;
        config.fitness.measure = Order;
        config.channel.message = message;
        config.channel.heading_noise = 10.0;
        let m = Model::new(config).unwrap();
        let genotypes: Vec<Genotype> = (0..3).map(|i| talkative(1300 + i)).collect();
        let keys: Vec<TrialKey> = (0..2).map(|e| TrialKey { seed: 17, trial: e }).collect();
        let a = compare_layouts(&m, &[ThreadLayout::Swarm], &[&genotypes], &keys).remove(0);
        eprintln!("{layout:?} N = {n} {message:?}: {:?}", a[0]);
        assert!(
            a[0].holds(0.8),
            "{layout:?} N = {n} {message:?}: {:?}",
            a[0]
        );
    }
    // Step by step at N = 100: who hears what, and the messages latched.
    let m = model(Layout::Disc, 100, Medium::Slotted);
    let mut config = m.config.clone();
    config.arena.steps = 80;
    let m = Model::new(config).unwrap();
    let (g, key) = (talkative(1400), TrialKey { seed: 2, trial: 5 });
    let mut swarm = gpu(&m, ThreadLayout::Swarm);
    let d = swarm.record(&g, key).unwrap();
    let c = CpuEvaluator::new(m, Some(1))
        .unwrap()
        .record(&g, key)
        .unwrap();
    assert!(c.iter().filter(|r| r.sensors != 0).count() > 100);
    if swarm.exact() {
        assert!(bits(&c) == bits(&d), "the swarm layout's records differ");
    } else {
        let same = c
            .iter()
            .zip(&d)
            .take(20 * 100)
            .filter(|(a, b)| a.sensors == b.sensors)
            .count();
        assert!(same > 1900, "{same} of the first 2000 records hear alike");
    }
}
