//! SPEC §8: the generational GA of one evolutionary run, on the host.
//!
//! Every random choice comes from one ChaCha8 stream seeded from the run
//! seed, drawn in a fixed order, so a run is a pure function of its seed,
//! its config and the fitness values it is given:
//! - initial population: genotype by genotype, gene by gene, `random::<f32>()`;
//! - per child, in order: a `random::<f64>()` against the crossover
//!   probability; then parent A (and, for a crossover, parent B, then the
//!   cut c in 1..182) by roulette; then per gene a `random::<f64>()` against
//!   the mutation probability and, for a mutated gene, a standard normal.
//!
//! A roulette draw is one `random::<f64>()` (see [`roulette`]).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::config::Ga;
use crate::model::Genotype;
use crate::model::Shape;

/// One run's population and the state of its random stream.
#[derive(Clone, Debug)]
pub struct Population {
    pub genotypes: Vec<Genotype>,
    pub rng: ChaCha8Rng,
}

impl Population {
    /// Generation 0: `genes` genes each (L, SPEC §11) uniform in [0, 1),
    /// from the stream seeded by `seed`.
    pub fn random(seed: u32, size: usize, shape: Shape) -> Population {
        let mut rng = ChaCha8Rng::seed_from_u64(seed as u64);
        let genotypes = (0..size)
            .map(|_| {
                let genes = (0..shape.genes()).map(|_| rng.random::<f32>()).collect();
                Genotype::shaped(shape, genes).expect("random::<f32>() is in [0, 1)")
            })
            .collect();
        Population { genotypes, rng }
    }

    /// Generation 0 from `start` (not empty) instead of random genes:
    /// genotype k is start[k] for k below its length, and after them a copy
    /// of start[k mod its length] whose genes are each mutated as `breed`
    /// mutates a child's (a `random::<f64>()` against the mutation
    /// probability, then a standard normal), from the stream seeded by
    /// `seed`; a longer `start` is cut to `size`.
    pub fn started(seed: u32, size: usize, start: &[Genotype], ga: &Ga) -> Population {
        assert!(!start.is_empty());
        let mut rng = ChaCha8Rng::seed_from_u64(seed as u64);
        let genotypes = (0..size)
            .map(|k| {
                let parent = &start[k % start.len()];
                if k < start.len() {
                    return parent.clone();
                }
                let mut genes = parent.genes().to_vec();
                mutate(&mut genes, ga, &mut rng);
                parent.child(genes).expect("genes are clamped to [0, 1]")
            })
            .collect();
        Population { genotypes, rng }
    }

    /// The next generation from this one's fitness FF (one per genotype):
    /// the elite in rank order, then the children in the order they were made.
    pub fn breed(&mut self, fitness: &[f64], ga: &Ga) -> Vec<Genotype> {
        assert_eq!(fitness.len(), self.genotypes.len());
        let elite = ga.elite as usize;
        let ranking = rank(fitness);
        let wheel = Wheel::new(fitness);
        let mut next: Vec<Genotype> = ranking[..elite]
            .iter()
            .map(|&i| self.genotypes[i].clone())
            .collect();
        while next.len() < self.genotypes.len() {
            let rng = &mut self.rng;
            let mut genes = if rng.random::<f64>() < ga.crossover_probability {
                let a = wheel.spin(rng);
                let b = wheel.spin(rng);
                // SPEC §11: the cut lies in 1..L.
                let cut = rng.random_range(1..self.genotypes[a].genes().len());
                let mut child = self.genotypes[a].genes()[..cut].to_vec();
                child.extend_from_slice(&self.genotypes[b].genes()[cut..]);
                child
            } else {
                self.genotypes[wheel.spin(rng)].genes().to_vec()
            };
            mutate(&mut genes, ga, rng);
            let child = self.genotypes[0].child(genes);
            next.push(child.expect("genes are clamped to [0, 1]"));
        }
        next
    }
}

/// SPEC §8's mutation: per gene a `random::<f64>()` against the mutation
/// probability and, for a mutated gene, a Gaussian offset, clamped to [0, 1].
fn mutate(genes: &mut [f32], ga: &Ga, rng: &mut ChaCha8Rng) {
    for gene in genes {
        if rng.random::<f64>() < ga.mutation_probability {
            let offset: f64 = rng.sample(StandardNormal);
            *gene = (*gene as f64 + ga.mutation_sigma * offset).clamp(0.0, 1.0) as f32;
        }
    }
}

/// Genotype indices by fitness, best first; equal fitness keeps the lower index first.
pub fn rank(fitness: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]));
    order
}

/// Fitness-proportional selection over the whole population.
struct Wheel {
    /// Running sums of fitness, in index order; empty when every fitness is 0.
    cumulative: Vec<f64>,
    size: usize,
}

impl Wheel {
    fn new(fitness: &[f64]) -> Wheel {
        let mut sum = 0.0;
        let cumulative: Vec<f64> = fitness
            .iter()
            .map(|&f| {
                sum += f.max(0.0);
                sum
            })
            .collect();
        Wheel {
            cumulative: if sum > 0.0 { cumulative } else { vec![] },
            size: fitness.len(),
        }
    }

    /// One spin: u uniform in [0, 1); the first genotype whose running sum
    /// exceeds u · total (so a genotype of fitness 0 is never picked unless
    /// all are 0, and then the pick is uniform: ⌊u · size⌋).
    fn spin(&self, rng: &mut ChaCha8Rng) -> usize {
        let u = rng.random::<f64>();
        match self.cumulative.last() {
            None => ((u * self.size as f64) as usize).min(self.size - 1),
            Some(&total) => {
                let target = u * total;
                self.cumulative
                    .partition_point(|&c| c <= target)
                    .min(self.size - 1)
            }
        }
    }
}

/// What a generation's fitness says, for the CSV and the progress line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    pub best: f64,
    pub mean: f64,
    pub worst: f64,
    /// Population standard deviation (divides by the population size).
    pub sd: f64,
    /// Index of the best genotype: the first in the ranking.
    pub best_index: usize,
}

/// The mean of the `elite` best of `fitness` (all of them if fewer).
pub fn elite_mean(fitness: &[f64], elite: usize) -> f64 {
    let top = &rank(fitness)[..elite.clamp(1, fitness.len())];
    top.iter().map(|&i| fitness[i]).sum::<f64>() / top.len() as f64
}

impl Summary {
    pub fn of(fitness: &[f64]) -> Summary {
        let n = fitness.len() as f64;
        let mean = fitness.iter().sum::<f64>() / n;
        let var = fitness.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / n;
        let best_index = rank(fitness)[0];
        Summary {
            best: fitness[best_index],
            mean,
            worst: fitness.iter().copied().fold(f64::INFINITY, f64::min),
            sd: var.sqrt(),
            best_index,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::genotype::GENES;

    #[test]
    fn the_elite_mean_is_the_mean_of_the_best() {
        let ff = [0.5, 0.9, 0.1, 0.7, 0.3];
        assert_eq!(elite_mean(&ff, 2), 0.8);
        assert_eq!(elite_mean(&ff, 1), 0.9);
        assert_eq!(elite_mean(&ff, 9), 0.5);
    }

    #[test]
    fn rank_breaks_ties_by_lower_index() {
        assert_eq!(rank(&[0.5, 0.7, 0.5, 0.7, 0.1]), vec![1, 3, 0, 2, 4]);
    }

    #[test]
    fn wheel_is_proportional_and_skips_zero_fitness() {
        let wheel = Wheel::new(&[0.0, 1.0, 0.0, 3.0]);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut counts = [0usize; 4];
        for _ in 0..40_000 {
            counts[wheel.spin(&mut rng)] += 1;
        }
        assert_eq!((counts[0], counts[2]), (0, 0));
        let share = counts[3] as f64 / 40_000.0;
        assert!((share - 0.75).abs() < 0.01, "{counts:?}");
    }

    #[test]
    fn wheel_is_uniform_when_every_fitness_is_zero() {
        let wheel = Wheel::new(&[0.0; 5]);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut counts = [0usize; 5];
        for _ in 0..50_000 {
            counts[wheel.spin(&mut rng)] += 1;
        }
        for c in counts {
            assert!((c as f64 / 10_000.0 - 1.0).abs() < 0.05, "{counts:?}");
        }
    }

    #[test]
    fn elite_is_copied_in_rank_order_and_children_stay_in_range() {
        let ga = Ga {
            population: 10,
            elite: 3,
            ..Ga::default()
        };
        let mut population = Population::random(1, 10, Shape::PAPER);
        let fitness: Vec<f64> = (0..10).map(|i| [0.2, 0.9, 0.4, 0.9, 0.0][i % 5]).collect();
        let old = population.genotypes.clone();
        let next = population.breed(&fitness, &ga);
        assert_eq!(next.len(), 10);
        // Ranking: 1, 3, 6, 8 (0.9), so the elite is 1, 3, 6.
        assert_eq!(
            &next[..3],
            &[old[1].clone(), old[3].clone(), old[6].clone()]
        );
        assert!(next[3..]
            .iter()
            .all(|g| g.genes().iter().all(|x| (0.0..=1.0).contains(x))));
    }

    #[test]
    fn without_crossover_or_mutation_children_are_copies_of_fit_parents() {
        let ga = Ga {
            population: 8,
            elite: 1,
            crossover_probability: 0.0,
            mutation_probability: 0.0,
            ..Ga::default()
        };
        let mut population = Population::random(2, 8, Shape::PAPER);
        let mut fitness = vec![0.0; 8];
        fitness[5] = 0.4;
        fitness[6] = 0.6;
        let old = population.genotypes.clone();
        for child in &population.breed(&fitness, &ga)[1..] {
            assert!(child == &old[5] || child == &old[6]);
        }
    }

    #[test]
    fn crossover_joins_a_prefix_of_one_parent_to_the_suffix_of_another() {
        let ga = Ga {
            population: 6,
            elite: 1,
            crossover_probability: 1.0,
            mutation_probability: 0.0,
            ..Ga::default()
        };
        let mut population = Population::random(4, 6, Shape::PAPER);
        let old = population.genotypes.clone();
        let next = population.breed(&[0.1, 0.2, 0.3, 0.4, 0.5, 0.6], &ga);
        for child in &next[1..] {
            let genes = child.genes();
            let explained = (1..GENES).any(|cut| {
                let a = old.iter().any(|p| p.genes()[..cut] == genes[..cut]);
                let b = old.iter().any(|p| p.genes()[cut..] == genes[cut..]);
                a && b
            });
            assert!(explained);
        }
    }

    #[test]
    fn mutation_moves_about_the_expected_share_of_genes() {
        let ga = Ga {
            population: 201,
            elite: 1,
            crossover_probability: 0.0,
            ..Ga::default()
        };
        let mut population = Population::random(5, 201, Shape::PAPER);
        // Only genotype 0 can be picked, so every child is a mutant of it.
        let mut fitness = vec![0.0; 201];
        fitness[0] = 1.0;
        let parent = population.genotypes[0].clone();
        let next = population.breed(&fitness, &ga);
        let changed: usize = next[1..]
            .iter()
            .map(|c| {
                c.genes()
                    .iter()
                    .zip(parent.genes())
                    .filter(|(a, b)| a != b)
                    .count()
            })
            .sum();
        let share = changed as f64 / (200 * GENES) as f64;
        assert!((share - 0.15).abs() < 0.01, "{share}");
    }

    #[test]
    fn a_started_population_is_the_start_then_mutated_copies_in_turn() {
        let ga = Ga {
            mutation_probability: 0.5,
            ..Ga::default()
        };
        let start = Population::random(7, 2, Shape::PAPER).genotypes;
        let population = Population::started(3, 7, &start, &ga);
        assert_eq!(population.genotypes.len(), 7);
        assert_eq!(&population.genotypes[..2], &start[..]);
        for (k, g) in population.genotypes.iter().enumerate().skip(2) {
            let parent = start[k % 2].genes();
            let changed = g.genes().iter().zip(parent).filter(|(a, b)| a != b).count();
            // About half the genes mutated, each by a Gaussian of σ 0.1.
            assert!((40..=140).contains(&changed), "{k}: {changed}");
            let far = g
                .genes()
                .iter()
                .zip(parent)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
            assert!(far < 0.7, "{k}: {far}");
        }
        assert_eq!(
            Population::started(3, 7, &start, &ga).genotypes,
            population.genotypes
        );
        // A start longer than the population is cut to it.
        assert_eq!(Population::started(3, 1, &start, &ga).genotypes, start[..1]);
    }

    #[test]
    fn same_seed_same_population() {
        assert_eq!(
            Population::random(9, 4, Shape::PAPER).genotypes,
            Population::random(9, 4, Shape::PAPER).genotypes
        );
        assert_ne!(
            Population::random(9, 4, Shape::PAPER).genotypes,
            Population::random(10, 4, Shape::PAPER).genotypes
        );
    }
}
