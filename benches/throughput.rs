//! Robot-steps per second (groups × robots × steps) of the CPU path and of
//! both GPU thread layouts, at the sizes of a default generation (640
//! groups) and of `--groups 8192`, N = 4: the cases of `gpu-align bench`.
//! Trials are shortened to 300 steps (1/5 of T) so a sample stays short;
//! the per-step cost does not depend on T.
//!
//! `cargo bench --bench throughput`; `GPU_ALIGN_BENCH_GROUPS=640,8192,65536`
//! changes the sizes, `GPU_ALIGN_BENCH_NO_CPU=1` leaves the CPU out. The
//! GPU runs are skipped, with a line saying so, where no adapter is found.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gpu_align::cpu::CpuEvaluator;
use gpu_align::evaluator::groups_on_trials;
use gpu_align::experiments::bench::random_genotypes;
use gpu_align::gpu::{GpuContext, GpuEvaluator, GpuOptions, ThreadLayout};
use gpu_align::{Config, Evaluator, Model, TrialKey};

const STEPS: u32 = 300;
const TRIALS: u32 = 8;

fn sizes() -> Vec<usize> {
    std::env::var("GPU_ALIGN_BENCH_GROUPS")
        .ok()
        .map(|s| {
            s.split(',')
                .map(|x| x.trim().parse().expect("group counts"))
                .collect()
        })
        .unwrap_or(vec![640, 8192])
}

fn model() -> Model {
    let mut config = Config::default();
    config.arena.steps = STEPS;
    Model::new(config).unwrap()
}

fn throughput(c: &mut Criterion) {
    let mut bench = c.benchmark_group("robot_steps");
    bench.sample_size(10);
    let model = model();
    let mut cpu = CpuEvaluator::new(model.clone(), None).unwrap();
    // The GPU side runs on whatever adapter wgpu picks (WGPU_ADAPTER_NAME, WGPU_BACKEND).
    let mut gpus: Vec<(&str, GpuEvaluator)> = vec![];
    for (name, layout) in [
        ("gpu-robots", ThreadLayout::Robots),
        ("gpu-groups", ThreadLayout::Groups),
    ] {
        match GpuContext::new(true) {
            Ok(ctx) => {
                eprintln!("{name}: {}", ctx.describe());
                let options = GpuOptions {
                    layout: Some(layout),
                    checked: false,
                    ..Default::default()
                };
                gpus.push((
                    name,
                    GpuEvaluator::with_options(ctx, model.clone(), options).unwrap(),
                ));
            }
            Err(e) => eprintln!("no GPU benchmark: {e}"),
        }
    }
    eprintln!("cpu: {}", cpu.describe());
    for groups in sizes() {
        let genotypes = random_genotypes(
            groups / TRIALS as usize,
            1,
            gpu_align::model::genotype::GENES,
        );
        let keys: Vec<TrialKey> = (0..TRIALS)
            .map(|e| TrialKey::evolution(1, 0, TRIALS, e))
            .collect();
        let batch = groups_on_trials(genotypes.len(), &keys);
        let robot_steps = batch.len() as u64 * model.params.robots as u64 * STEPS as u64;
        bench.throughput(Throughput::Elements(robot_steps));
        if std::env::var_os("GPU_ALIGN_BENCH_NO_CPU").is_none() {
            bench.bench_with_input(BenchmarkId::new("cpu", groups), &batch, |b, batch| {
                b.iter(|| cpu.evaluate(&genotypes, batch).unwrap())
            });
        }
        for (name, gpu) in gpus.iter_mut() {
            bench.bench_with_input(BenchmarkId::new(*name, groups), &batch, |b, batch| {
                b.iter(|| gpu.evaluate(&genotypes, batch).unwrap())
            });
        }
    }
    bench.finish();
}

criterion_group!(benches, throughput);
criterion_main!(benches);
