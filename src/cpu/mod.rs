//! The CPU reference path: the model of SPEC §1–7 on all cores, LANES
//! groups per vector. Each stage has its WGSL twin in shaders/.

pub mod channel;
pub mod ctrnn;
pub mod drive;
pub mod fitness;
pub mod kinematics;
pub mod lanes;
pub mod random;
pub mod robot;
pub mod swarm;
pub mod trial;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::evaluator::{
    check_fitness, Evaluator, RecordSink, RecordedStep, Recording, StepRecord, StepSink,
};
use crate::model::{Genotype, Group, Model, Network, Shape, TrialKey};
use lanes::{F32s, Simd, LANES};
use robot::RobotLanes;
use trial::TrialLanes;

pub struct CpuEvaluator {
    model: Model,
    pool: rayon::ThreadPool,
    mapping: Option<Mapping>,
    simd: Simd,
}

/// How groups are spread over the lanes and threads. Both give the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mapping {
    /// Lane l of a batch is group l; threads take batches (src/cpu/trial.rs).
    Groups,
    /// One group at a time, its robots over the lanes and threads
    /// (src/cpu/swarm/mod.rs).
    Robots,
}

/// From this many robots on, a batch too small to fill every lane of every
/// thread runs group by group, lanes over robots (docs/PERFORMANCE.md).
pub const SWARM_FROM: u32 = 256;

/// Under drive (SPEC §10), lanes over groups visit every pair of a group
/// each step; from this many robots on, every group runs on the swarm
/// mapping, whose neighbour cells make a robot-step O(its neighbours).
pub const DRIVE_SWARM_FROM: u32 = 33;

impl CpuEvaluator {
    /// `threads = None` uses every core; the vector level is
    /// `Simd::from_env`'s.
    pub fn new(model: Model, threads: Option<usize>) -> Result<Self> {
        let simd = Simd::from_env()?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .build()
            .map_err(|e| Error::Config {
                key: "threads".into(),
                message: e.to_string(),
            })?;
        Ok(CpuEvaluator {
            model,
            pool,
            mapping: None,
            simd,
        })
    }

    /// Fixes the mapping instead of choosing it per batch.
    pub fn with_mapping(mut self, mapping: Mapping) -> Self {
        self.mapping = Some(mapping);
        self
    }

    /// The mapping of a batch of `groups`: lanes over robots when the
    /// groups cannot fill every lane of every thread and the groups are
    /// large enough to share out.
    pub fn mapping(&self, groups: usize) -> Mapping {
        let n = self.model.params.robots;
        if self.model.drives() {
            return self.mapping.unwrap_or(if n >= DRIVE_SWARM_FROM {
                Mapping::Robots
            } else {
                Mapping::Groups
            });
        }
        self.mapping.unwrap_or(
            if n >= SWARM_FROM && groups < LANES * self.pool.current_num_threads() {
                Mapping::Robots
            } else {
                Mapping::Groups
            },
        )
    }
}

impl Evaluator for CpuEvaluator {
    fn describe(&self) -> String {
        format!(
            "cpu, {} threads, {}",
            self.pool.current_num_threads(),
            self.simd.name()
        )
    }

    fn backend(&self) -> &'static str {
        "cpu"
    }

    fn exact(&self) -> bool {
        true
    }

    fn model(&self) -> &Model {
        &self.model
    }

    fn evaluate(&mut self, genotypes: &[Genotype], groups: &[Group]) -> Result<Vec<f32>> {
        let networks = self.model.decode_all(genotypes, groups)?;
        let (model, simd) = (&self.model, self.simd);
        if self.mapping(groups.len()) == Mapping::Robots {
            // Drive's groups on every thread at once, spin's one by one
            // with the threads inside each (`SwarmTrial` shares its steps).
            let fitness = |g: &Group| {
                let mut trial = self.group_trial(&networks[g.genotype as usize], g.key);
                for t in 0..model.steps() {
                    trial.step(t);
                }
                trial.fitness()
            };
            let fitness = self.pool.install(|| {
                if model.drives() {
                    groups.par_iter().map(fitness).collect()
                } else {
                    groups.iter().map(fitness).collect()
                }
            });
            return check_fitness(fitness, &self.describe());
        }
        let fitness: Vec<[f32; LANES]> = self.pool.install(|| {
            groups
                .par_chunks(LANES)
                .map(|chunk| {
                    // A short last chunk is padded with its own last group.
                    let pick = |l: usize| chunk[l.min(chunk.len() - 1)];
                    let nets = std::array::from_fn(|l| &networks[pick(l).genotype as usize]);
                    let keys = std::array::from_fn(|l| pick(l).key);
                    run_trial(simd, model, &nets, &keys).0
                })
                .collect()
        });
        let fitness = fitness.into_iter().flatten().take(groups.len()).collect();
        check_fitness(fitness, &self.describe())
    }

    /// Large groups run lanes over robots on every thread, as `evaluate`
    /// does; smaller ones lanes over groups, every lane the one trial.
    fn record_steps(
        &mut self,
        genotype: &Genotype,
        key: TrialKey,
        recording: Recording,
        each: &mut StepSink,
    ) -> Result<Option<f32>> {
        let network = self.model.decode(genotype)?;
        let mut trial: Box<dyn GroupTrial> = if self.mapping(1) == Mapping::Groups {
            Box::new(OnLanes(TrialLanes::new(
                &self.model,
                &[&network; LANES],
                &[key; LANES],
            )))
        } else {
            self.group_trial(&network, key)
        };
        let shape = self.model.shape;
        for t in 0..self.model.steps() {
            let sent = trial.sending();
            // The fitness term only where asked for.
            match recording.fitness {
                true => self.pool.install(|| trial.step(t)),
                false => self.pool.install(|| trial.step_robots(t)),
            }
            let potentials = match recording.potentials {
                true => trial.potentials(shape),
                false => vec![],
            };
            let records = trial.records(&sent);
            each(
                t,
                RecordedStep {
                    records: &records,
                    potentials: &potentials,
                },
            )?;
        }
        let fitness = recording.fitness.then(|| trial.fitness());
        match fitness {
            Some(f) => Ok(Some(check_fitness(vec![f], &self.describe())?[0])),
            None => Ok(None),
        }
    }
}

/// One group's trial stepped on the CPU path, whatever the mapping: what
/// an evaluation and a trace drive. The swarm mapping implements it under
/// spin (`SwarmTrial`) and drive (`DriveSwarm`), lanes over groups for a
/// trial run on every lane (`OnLanes`).
pub trait GroupTrial: Send {
    /// What each robot sends at the coming step, as `StepRecord::flags`
    /// holds it (bit 0 emits, bits 1–3 its message), in the mapping's order.
    fn sending(&self) -> Vec<u32>;
    /// Step `t` with the fitness term.
    fn step(&mut self, t: u32);
    /// Step `t` without it, for a caller that records the trial and
    /// computes its own metrics from the records.
    fn step_robots(&mut self, t: u32);
    /// N.
    fn robots(&self) -> usize;
    /// Each robot after the last step: `f(r, place, lanes, l)` for robot
    /// r, lane l of `lanes`, `place` its index in `sending`'s order.
    fn each_robot(&self, f: &mut dyn FnMut(usize, usize, &RobotLanes, usize));
    /// The last step's records in robot order; `sent` as `sending` gave
    /// it before the step.
    fn records(&self, sent: &[u32]) -> Vec<StepRecord> {
        let mut records = vec![StepRecord::default(); self.robots()];
        self.each_robot(&mut |r, place, lanes, l| records[r] = lanes.record(l, sent[place]));
        records
    }
    /// The robots' potentials after the last step, robot-major
    /// (`RecordedStep::potentials`).
    fn potentials(&self, shape: Shape) -> Vec<f32> {
        let neurons = shape.neurons();
        let mut potentials = vec![0.0; self.robots() * neurons];
        self.each_robot(&mut |r, _, lanes, l| {
            let row = &mut potentials[r * neurons..(r + 1) * neurons];
            for (y, p) in row.iter_mut().zip(lanes.potentials(l, shape)) {
                *y = p;
            }
        });
        potentials
    }
    /// F_e of the trial.
    fn fitness(&self) -> f32;
}

impl CpuEvaluator {
    /// The swarm mapping's trial of one group: per step neighbour cells
    /// under drive, the static earshot under spin.
    fn group_trial<'m>(&'m self, network: &Network, key: TrialKey) -> Box<dyn GroupTrial + 'm> {
        if self.model.drives() {
            Box::new(swarm::drive::DriveSwarm::new(
                self.simd,
                &self.model,
                network,
                key,
            ))
        } else {
            Box::new(swarm::SwarmTrial::new(self.simd, &self.model, network, key))
        }
    }
}

/// One trial run on every lane of lanes over groups, read from lane 0:
/// the paper's mapping as a `GroupTrial`, against whose records the swarm
/// mapping's are tested (tests/suite/swarm.rs).
struct OnLanes<'m>(TrialLanes<'m>);

impl GroupTrial for OnLanes<'_> {
    fn sending(&self) -> Vec<u32> {
        self.0.robots().iter().map(|r| r.sending(0)).collect()
    }

    fn step(&mut self, t: u32) {
        self.0.step(t);
    }

    fn step_robots(&mut self, t: u32) {
        self.0.step(t);
    }

    fn robots(&self) -> usize {
        self.0.robots().len()
    }

    fn each_robot(&self, f: &mut dyn FnMut(usize, usize, &RobotLanes, usize)) {
        for (r, robot) in self.0.robots().iter().enumerate() {
            f(r, r, robot, 0);
        }
    }

    fn fitness(&self) -> f32 {
        self.0.fitness().0[0]
    }
}

/// One trial recorded step by step on lanes over groups, each lane the
/// same trial: the records of the paper's mapping.
pub fn record_lanes(
    model: &Model,
    genotype: &Genotype,
    key: TrialKey,
    each: &mut RecordSink,
) -> Result<()> {
    let network = model.decode(genotype)?;
    let mut trial = OnLanes(TrialLanes::new(model, &[&network; LANES], &[key; LANES]));
    for t in 0..model.steps() {
        let sent = trial.sending();
        trial.step_robots(t);
        each(t, &trial.records(&sent))?;
    }
    Ok(())
}

/// A whole trial of LANES groups on `simd`; F_e per lane.
pub fn run_trial(
    simd: Simd,
    model: &Model,
    nets: &[&Network; LANES],
    keys: &[TrialKey; LANES],
) -> F32s {
    let mut trial = TrialLanes::new(model, nets, keys);
    trial.run(simd, 0..model.steps());
    trial.fitness()
}
