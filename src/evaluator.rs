//! The one interface both backends implement: fitness for a batch of groups.

use crate::error::Result;
use crate::model::flocking::Travel;
use crate::model::{Genotype, Group, Model, TrialKey};

pub use crate::model::record::{StepRecord, BLOCKED};

pub trait Evaluator: Send {
    /// What runs the model, for logs and benches ("cpu, 2 threads").
    fn describe(&self) -> String;

    /// Which backend this is: "cpu", "gpu" (the exact shaders) or
    /// "gpu-fused" (the driver's own compilation, `--gpu-exact off` or a
    /// platform without the exact path). Run directories record it.
    fn backend(&self) -> &'static str;

    /// Whether its results are the CPU path's, bit for bit: the CPU path
    /// itself, and the GPU path on its exact shaders (docs/EXACTNESS.md).
    fn exact(&self) -> bool;

    /// F_e of every group, in the order given. The result of a group
    /// depends only on its genotype and key, never on the batch around it.
    /// Every F_e is in [0, 1] (`check_fitness`), or this is an error.
    fn evaluate(&mut self, genotypes: &[Genotype], groups: &[Group]) -> Result<Vec<f32>>;

    /// One trial step by step: `each(t, records)` gets step t's N records
    /// as they are made, in step order. What it keeps is its own: a trace
    /// of any length costs the backend one segment of steps.
    fn record_each(
        &mut self,
        genotype: &Genotype,
        key: TrialKey,
        each: &mut RecordSink,
    ) -> Result<()> {
        let recording = Recording::default();
        self.record_steps(genotype, key, recording, &mut |t, step| {
            each(t, step.records)
        })
        .map(drop)
    }

    /// `record_each`, and what `recording` asks for besides: each robot's
    /// network after every step (`RecordedStep::potentials`), what a
    /// player shows of a robot's neurons, computed by the backend that ran
    /// the trial; and the trial's F_e, returned, bit for bit what
    /// `evaluate` gives for it (`None` unless asked for).
    fn record_steps(
        &mut self,
        genotype: &Genotype,
        key: TrialKey,
        recording: Recording,
        each: &mut StepSink,
    ) -> Result<Option<f32>>;

    /// One trial step by step, kept whole: `steps × N` records, step-major
    /// (`check_records` counts them first).
    fn record(&mut self, genotype: &Genotype, key: TrialKey) -> Result<Vec<StepRecord>> {
        let model = self.model();
        check_records(model)?;
        let mut records = Vec::with_capacity((model.steps() * model.params.robots) as usize);
        self.record_each(genotype, key, &mut |_, step| {
            records.extend_from_slice(step);
            Ok(())
        })?;
        Ok(records)
    }

    /// One trial's headings every `every` steps (`Samples`), by default
    /// from `record_each`; `check_samples` counts what they hold.
    fn sample(&mut self, genotype: &Genotype, key: TrialKey, every: u32) -> Result<Samples> {
        check_samples(self.model(), every)?;
        let mut samples = Samples::start(self.model(), key, every);
        self.record_each(genotype, key, &mut |t, step| {
            samples.add(t, step);
            Ok(())
        })?;
        Ok(samples)
    }

    /// The model it runs.
    fn model(&self) -> &crate::model::Model;
}

/// Where a recorded trial's steps go: step t's records, in step order.
pub type RecordSink<'a> = dyn FnMut(u32, &[StepRecord]) -> Result<()> + 'a;

/// What `record_steps` computes besides the records.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Recording {
    /// Each robot's potentials after each step.
    pub potentials: bool,
    /// The trial's F_e.
    pub fitness: bool,
}

/// Where `record_steps` hands each step, in step order.
pub type StepSink<'a> = dyn FnMut(u32, RecordedStep<'_>) -> Result<()> + 'a;

/// One step of a recorded trial as the evaluator hands it on.
#[derive(Clone, Copy, Debug)]
pub struct RecordedStep<'a> {
    /// The N robots' records, in robot order.
    pub records: &'a [StepRecord],
    /// Where asked for, each robot's potentials after the step, robot-major:
    /// the I inputs' (0 unless they integrate, `controller.input_tau_s`),
    /// the H inters', the O outputs' (SPEC §4, §11); empty otherwise.
    pub potentials: &'a [f32],
}

/// Steps between two samples of a trial's headings for the polarisation
/// experiments.
pub const SAMPLE_STEPS: u32 = 5;

/// What an experiment reads of one trial, without keeping every step of
/// every robot: the headings θ(0), θ(k), θ(2k), … (jk ≤ T) for a stride
/// of k steps, and θ(T), and the robot-steps that heard a signal; under
/// drive what the robots' positions say (SPEC §10 "Metrics").
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    pub every: u32,
    pub headings: Vec<Vec<f32>>,
    pub last: Vec<f32>,
    pub receptions: u64,
    pub robot_steps: u64,
    pub travel: Option<Travel>,
}

impl Samples {
    /// θ(0) of trial `key` of `model`, before any step.
    pub fn start(model: &Model, key: TrialKey, every: u32) -> Samples {
        let start = (0..model.params.robots)
            .map(|i| crate::model::random::initial_heading(key, i))
            .collect();
        Samples {
            every,
            headings: vec![start],
            last: vec![],
            receptions: 0,
            robot_steps: 0,
            travel: model.drives().then(|| Travel::start(model, every)),
        }
    }

    /// Step t's records: the headings θ(t + 1), how many robots heard a
    /// signal, under drive the centres p(t + 1) and the blocked moves.
    pub fn add(&mut self, t: u32, step: &[StepRecord]) {
        self.last.clear();
        self.last.extend(step.iter().map(|r| r.heading));
        self.receptions += step.iter().filter(|r| r.sensors != 0).count() as u64;
        if let Some(travel) = &mut self.travel {
            travel.add(t, step);
        }
        self.robot_steps += self.last.len() as u64;
        if (t + 1).is_multiple_of(self.every) {
            self.headings.push(self.last.clone());
        }
    }

    /// From a trial's records (`record`) of `model`.
    pub fn from_records(
        model: &Model,
        key: TrialKey,
        every: u32,
        records: &[StepRecord],
    ) -> Samples {
        let mut samples = Samples::start(model, key, every);
        for (t, step) in records.chunks(model.params.robots as usize).enumerate() {
            samples.add(t as u32, step);
        }
        samples
    }
}

/// An error (exit 2) unless the samples of one trial of `model` every
/// `every` steps fit in memory, before anything runs.
pub fn check_samples(model: &crate::model::Model, every: u32) -> Result<()> {
    let (steps, robots) = (model.steps() as u64, model.params.robots as u64);
    let samples = steps / every.max(1) as u64 + 2;
    // Under drive also p(T/2), p(T), and K, C and the centroid per sample.
    let travel = if model.drives() {
        16 * robots + 24 * samples
    } else {
        0
    };
    crate::memory::check(
        samples * robots * 4 + travel,
        &format!("{samples} samples of {robots} headings"),
        |limit| {
            format!(
                "a stride of at least {} steps fits",
                (steps * robots * 4).div_ceil(limit.max(1))
            )
        },
    )
}

/// Bytes a command holds per group of a batch: its spec, its F_e and its
/// share of the output.
pub const BYTES_PER_GROUP: u64 = 64;

/// An error (exit 2) unless a batch of `groups` fits in memory
/// (`memory::check`), before anything is allocated for it.
pub fn check_batch(groups: u64) -> Result<()> {
    crate::memory::check(
        groups.saturating_mul(BYTES_PER_GROUP),
        &format!("a batch of {groups} groups"),
        |limit| format!("at most {} groups fit", limit / BYTES_PER_GROUP),
    )
}

/// The same for the step records of one trial of `model` (`record`).
pub fn check_records(model: &crate::model::Model) -> Result<()> {
    let (steps, robots) = (model.steps() as u64, model.params.robots as u64);
    crate::memory::check(
        steps * robots * size_of::<StepRecord>() as u64,
        &format!("a trace of {steps} steps × {robots} robots"),
        |limit| {
            format!(
                "at most {} steps fit",
                limit / (robots * size_of::<StepRecord>() as u64)
            )
        },
    )
}

/// A fitness outside [0, 1] (or NaN) is a broken evaluator, never a
/// result; `evaluator` names it in the error. Both backends check theirs.
pub fn check_fitness(fitness: Vec<f32>, evaluator: &str) -> Result<Vec<f32>> {
    match fitness.iter().position(|f| !(0.0..=1.0).contains(f)) {
        None => Ok(fitness),
        Some(i) => Err(crate::error::Error::BadFitness(format!(
            "{evaluator} returned F_e = {} for group {i}, outside [0, 1]",
            fitness[i]
        ))),
    }
}

/// Every genotype on every key, genotype-major: group `g * keys.len() + e`
/// is genotype g on `keys[e]`.
pub fn groups_on_trials(genotypes: usize, keys: &[TrialKey]) -> Vec<Group> {
    (0..genotypes as u32)
        .flat_map(|genotype| keys.iter().map(move |&key| Group { genotype, key }))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::check_fitness;

    #[test]
    fn fitness_outside_0_1_or_nan_is_an_error() {
        assert_eq!(
            check_fitness(vec![0.0, 0.5, 1.0], "x").unwrap(),
            [0.0, 0.5, 1.0]
        );
        for bad in [f32::NAN, -1e-7, 1.0 + 1e-6, f32::INFINITY] {
            let err = check_fitness(vec![0.2, bad], "cpu, 2 threads").unwrap_err();
            assert!(
                err.to_string().contains("cpu, 2 threads returned F_e"),
                "{err}"
            );
            assert!(err.to_string().contains("group 1"), "{err}");
        }
    }
}
