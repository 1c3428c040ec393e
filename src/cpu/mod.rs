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
use crate::evaluator::{check_fitness, Evaluator, RecordSink, StepRecord, BLOCKED};
use crate::model::{Genotype, Group, Model, Network, TrialKey};
use lanes::{with_simd, F32s, Simd, LANES};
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
        if self.mapping(groups.len()) == Mapping::Robots && model.drives() {
            let fitness = self.pool.install(|| {
                groups
                    .par_iter()
                    .map(|g| swarm::drive::run_drive(model, &networks[g.genotype as usize], g.key))
                    .collect()
            });
            return check_fitness(fitness, &self.describe());
        }
        if self.mapping(groups.len()) == Mapping::Robots {
            let fitness = self.pool.install(|| {
                groups
                    .iter()
                    .map(|g| swarm::run_swarm(simd, model, &networks[g.genotype as usize], g.key))
                    .collect()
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
    fn record_each(
        &mut self,
        genotype: &Genotype,
        key: TrialKey,
        each: &mut RecordSink,
    ) -> Result<()> {
        if self.mapping(1) == Mapping::Groups {
            return record_lanes(&self.model, genotype, key, each);
        }
        let network = self.model.decode(genotype);
        if self.model.drives() {
            let mut trial = swarm::drive::DriveSwarm::new(&self.model, &network, key);
            for t in 0..self.model.steps() {
                let sent = trial.sending();
                self.pool.install(|| trial.step_robots(t));
                each(t, &trial.records(&sent))?;
            }
            return Ok(());
        }
        let mut trial = swarm::SwarmTrial::new(self.simd, &self.model, &network, key);
        for t in 0..self.model.steps() {
            let sent = trial.sending();
            // The fitness term is the caller's, from the records.
            self.pool.install(|| trial.step_robots(t));
            each(t, &trial.records(&sent))?;
        }
        Ok(())
    }
}

/// One trial recorded step by step on lanes over groups, each lane the
/// same trial: the records of the paper's mapping, against which the
/// swarm mapping's are tested (tests/suite/swarm.rs).
pub fn record_lanes(
    model: &Model,
    genotype: &Genotype,
    key: TrialKey,
    each: &mut RecordSink,
) -> Result<()> {
    let network = model.decode(genotype);
    let mut trial = TrialLanes::new(model, &[&network; LANES], &[key; LANES]);
    let mut records = Vec::with_capacity(model.params.robots as usize);
    for t in 0..model.steps() {
        let sent: Vec<u32> = trial
            .robots()
            .iter()
            .map(|r| r.emitting.0[0] as u32 | r.message_out.0[0] << 1)
            .collect();
        trial.step(t);
        records.clear();
        records.extend(trial.robots().iter().zip(sent).map(|(r, sent)| StepRecord {
            heading: r.heading.0[0],
            command: r.command.0[0],
            sensors: r.sensors.0[0],
            senders: r.senders.0[0],
            flags: sent | r.message_in.0[0] << 4 | if r.blocked.0[0] { BLOCKED } else { 0 },
            x: r.x.0[0],
            y: r.y.0[0],
        }));
        each(t, &records)?;
    }
    Ok(())
}

with_simd!(
    /// A whole trial of LANES groups; F_e per lane.
    pub fn run_trial = run_trial_inline(
        model: &Model,
        nets: &[&Network; LANES],
        keys: &[TrialKey; LANES]
    ) -> F32s
);

#[inline(always)]
fn run_trial_inline(model: &Model, nets: &[&Network; LANES], keys: &[TrialKey; LANES]) -> F32s {
    let mut trial = TrialLanes::new(model, nets, keys);
    for t in 0..model.steps() {
        trial.step(t);
    }
    trial.fitness()
}
