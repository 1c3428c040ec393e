//! SPEC §7 on whole trials: the initial headings and the polarisation series.

use gpu_align::config::{Layout, Medium};
use gpu_align::cpu::CpuEvaluator;
use gpu_align::experiments::trace::polarisation_series;
use gpu_align::{Evaluator, TrialKey};

use crate::util::{model, random_genotype};

#[test]
fn initial_polarisation_averages_pi() {
    // θ(0) are the trial's own INIT_STEP draws: independent and uniform.
    for n in [3, 4, 6] {
        let mut config = model(Layout::Ring, n, Medium::Slotted).config;
        config.arena.steps = 2;
        let m = gpu_align::Model::new(config).unwrap();
        let genotype = random_genotype(1);
        let mut cpu = CpuEvaluator::new(m.clone(), Some(1)).unwrap();
        let trials = 3000;
        let mean = (0..trials)
            .map(|k| {
                let key = TrialKey::post_evaluation(5, k);
                polarisation_series(&m, key, &cpu.record(&genotype, key).unwrap())[0] as f64
            })
            .sum::<f64>()
            / trials as f64;
        assert!(
            (mean - std::f64::consts::PI).abs() < 0.06,
            "N = {n}: {mean}"
        );
    }
}

#[test]
fn the_series_has_one_value_per_second() {
    let m = model(Layout::Ring, 4, Medium::Slotted);
    let key = TrialKey { seed: 1, trial: 0 };
    let records = CpuEvaluator::new(m.clone(), Some(1))
        .unwrap()
        .record(&random_genotype(2), key)
        .unwrap();
    let series = polarisation_series(&m, key, &records);
    assert_eq!(series.len(), 1500 / 5 + 1);
    // θ(5) is the heading after step index 4.
    let after_five: Vec<f32> = records[4 * 4..5 * 4].iter().map(|r| r.heading).collect();
    assert_eq!(
        series[1],
        gpu_align::model::metrics::polarisation(&after_five)
    );
    assert!(series
        .iter()
        .all(|p| (0.0..=std::f32::consts::TAU + 1e-5).contains(p)));
}
