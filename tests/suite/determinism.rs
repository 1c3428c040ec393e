//! SPEC §6: a group's F_e depends on its genotype and key alone — not on
//! the thread count, the batch around it, its lane, or the SIMD build.

use gpu_align::config::{Layout, Medium};
use gpu_align::cpu::lanes::{Simd, LANES};
use gpu_align::cpu::{run_trial, CpuEvaluator};
use gpu_align::evaluator::groups_on_trials;
use gpu_align::experiments::trace::trace;
use gpu_align::{Evaluator, Group, TrialKey};

use crate::util::{model, random_genotypes};

fn keys(count: u32) -> Vec<TrialKey> {
    (0..count)
        .map(|e| TrialKey::evolution(42, 3, count, e))
        .collect()
}

#[test]
fn threads_batch_order_and_lanes_do_not_change_fitness() {
    let m = model(Layout::Ring, 4, Medium::Slotted);
    let genotypes = random_genotypes(13, 5);
    let groups = groups_on_trials(genotypes.len(), &keys(3)); // 39 groups: not a multiple of LANES
    let one = CpuEvaluator::new(m.clone(), Some(1))
        .unwrap()
        .evaluate(&genotypes, &groups)
        .unwrap();
    let many = CpuEvaluator::new(m.clone(), Some(4))
        .unwrap()
        .evaluate(&genotypes, &groups)
        .unwrap();
    assert_eq!(one, many);

    let mut reversed: Vec<Group> = groups.clone();
    reversed.reverse();
    let back = CpuEvaluator::new(m.clone(), Some(2))
        .unwrap()
        .evaluate(&genotypes, &reversed)
        .unwrap();
    let back: Vec<f32> = back.into_iter().rev().collect();
    assert_eq!(one, back);

    // Alone, in every lane of its own block.
    for (g, &f) in groups.iter().zip(&one).step_by(7) {
        let alone = CpuEvaluator::new(m.clone(), Some(1))
            .unwrap()
            .evaluate(&genotypes, &[*g])
            .unwrap();
        assert_eq!(alone, vec![f]);
    }
}

#[test]
fn every_vector_level_equals_the_portable_build() {
    // Portable, AVX2 and AVX-512, those this CPU has (this machine and CI's
    // have all three); on the three media, where each lane's branches differ.
    let levels: Vec<Simd> = Simd::ALL
        .into_iter()
        .filter(|&s| s <= Simd::detected())
        .collect();
    eprintln!("comparing {levels:?} with the portable build");
    for medium in [Medium::Ideal, Medium::HalfDuplex, Medium::Slotted] {
        let m = model(Layout::Ring, 6, medium);
        let genotypes = random_genotypes(LANES as u32, 8);
        let nets: Vec<_> = genotypes.iter().map(|g| m.decode(g).unwrap()).collect();
        let refs = std::array::from_fn(|l| &nets[l]);
        let keys = std::array::from_fn(|l| TrialKey {
            seed: 9,
            trial: l as u32,
        });
        let portable = run_trial(Simd::Portable, &m, &refs, &keys);
        for &simd in &levels {
            let f = run_trial(simd, &m, &refs, &keys);
            assert_eq!(
                f.0.map(f32::to_bits),
                portable.0.map(f32::to_bits),
                "{simd:?} {medium:?}"
            );
        }
    }
}

#[test]
fn the_trace_is_the_trial_the_evaluator_scores() {
    let m = model(Layout::Ring, 3, Medium::Slotted);
    let genotypes = random_genotypes(6, 11);
    let key = TrialKey { seed: 7, trial: 12 };
    let groups: Vec<Group> = (0..6).map(|g| Group { genotype: g, key }).collect();
    let mut cpu = CpuEvaluator::new(m.clone(), Some(2)).unwrap();
    let fitness = cpu.evaluate(&genotypes, &groups).unwrap();
    for (g, f) in genotypes.iter().zip(fitness) {
        let t = trace(&m, &mut cpu, g, key).unwrap();
        assert_eq!(t.fitness, f);
        assert_eq!(t.rows.len(), 3 * 1500);
        let again = trace(
            &m,
            &mut CpuEvaluator::new(m.clone(), Some(1)).unwrap(),
            g,
            key,
        )
        .unwrap();
        assert_eq!(t.rows, again.rows);
    }
}
