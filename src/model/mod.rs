//! The model of SPEC.md, apart from any backend: genotypes and their
//! decoding, layouts and static geometry, random draws, metrics.

pub mod flocking;
pub mod genotype;
pub mod geometry;
pub mod metrics;
pub mod motion;
pub mod params;
pub mod random;
pub mod record;
pub mod sigmoid;

pub use genotype::{Genotype, Network, Shape};
pub use geometry::Geometry;
pub use motion::Point;
pub use params::Params;
pub use random::TrialKey;

use crate::config::Config;
use crate::error::{Error, Result};

/// One group: N clones of `genotypes[genotype]` on trial `key`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Group {
    pub genotype: u32,
    pub key: TrialKey,
}

/// A validated config with what it implies: the f32 step constants and the
/// static geometry of the layout.
#[derive(Clone, Debug)]
pub struct Model {
    pub config: Config,
    pub params: Params,
    pub geometry: Geometry,
    /// The network's (I, H, O) (SPEC §11).
    pub shape: Shape,
}

impl Model {
    /// Trial length T in steps. Not a shader constant (it is each
    /// dispatch's `Chunk::steps`), so kernels of every T are one.
    pub fn steps(&self) -> u32 {
        self.config.arena.steps
    }

    pub fn new(config: Config) -> Result<Model> {
        config.validate()?;
        let geometry = Geometry::new(&config)?;
        if config.fitness.pairs == crate::config::FitnessPairs::Earshot
            && config.fitness.measure == crate::config::FitnessMeasure::Spread
            && !geometry.has_earshot()
        {
            return Err(Error::config(
                "fitness.pairs",
                "earshot: no two robots of this layout are in each other's earshot",
            ));
        }
        let model = Model {
            params: Params::new(&config),
            geometry,
            shape: Shape::of(&config),
            config,
        };
        if model.drives() {
            let bytes = motion::step_state_bytes(&model.params);
            let n = model.params.robots;
            crate::memory::check(
                bytes,
                &format!("N = {n} driving (its neighbour lists)"),
                |limit| {
                    format!(
                        "at most about {} robots fit",
                        limit * n as u64 / bytes.max(1)
                    )
                },
            )?;
        }
        Ok(model)
    }

    /// H_t of one group's headings, under `fitness.pairs` (SPEC §7).
    pub fn spread(&self, headings: &[f32]) -> f32 {
        metrics::heading_spread(headings, self.config.fitness.pairs, |r| {
            self.geometry.earshot(r)
        })
    }

    /// Whether `fitness_term` reads the headings as a set, the same in any
    /// order (`max`); the others sum over or look up robots by index.
    pub fn term_reads_a_set(&self) -> bool {
        self.config.fitness.measure == crate::config::FitnessMeasure::Spread
            && self.config.fitness.pairs == crate::config::FitnessPairs::Max
    }

    /// The term of the measures that read headings (SPEC §7): 1 − H_t/π,
    /// or R under `fitness.measure = order`.
    pub fn heading_term(&self, headings: &[f32]) -> f32 {
        match self.config.fitness.measure {
            crate::config::FitnessMeasure::Order => metrics::order(headings),
            _ => metrics::alignment(self.spread(headings)),
        }
    }

    /// Step t's term of F_e for one group, if step t has one (t in the
    /// second half): `heading_term`, K on `centres` (p(t + 1), robot
    /// order) under `flock` (SPEC §10), and under `flock-cluster` C on
    /// them at every `motion::cluster_step`. The CPU path computes the
    /// same for LANES groups at once (src/cpu/fitness.rs).
    pub fn fitness_term(&self, t: u32, headings: &[f32], centres: &[Point]) -> Option<f32> {
        use crate::config::FitnessMeasure as M;
        let steps = self.steps();
        if t < steps / 2 {
            return None;
        }
        match self.config.fitness.measure {
            M::Flock => Some(motion::not_alone(&self.params, centres)),
            M::FlockCluster => motion::cluster_step(steps, t)
                .then(|| motion::largest_cluster(&self.params, centres)),
            M::Spread | M::Order => Some(self.heading_term(headings)),
        }
    }

    /// F_e from the sum of the second half's terms, and under `flock` and
    /// `flock-cluster` the centres at T/2 and T (SPEC §10).
    pub fn fitness_of(&self, term_sum: f32, half: &[Point], end: &[Point]) -> f32 {
        let (steps, terms) = (
            self.steps(),
            motion::fitness_terms(&self.params, self.steps()),
        );
        if self.config.fitness.measure.travels() {
            let travel = motion::travel(&self.params, steps, half, end);
            return motion::flock(travel, term_sum, terms);
        }
        term_sum / terms as f32
    }

    /// Whether robots drive (SPEC §10).
    pub fn drives(&self) -> bool {
        self.config.arena.motion == crate::config::Motion::Drive
    }

    /// The layout's centres rounded once to f32: p(0) (SPEC §10).
    pub fn start_centres(&self) -> Vec<Point> {
        self.geometry
            .positions
            .iter()
            .map(|p| Point {
                x: p.x as f32,
                y: p.y as f32,
            })
            .collect()
    }

    /// The network of `genotype`, refused unless its genes fit this
    /// model's shape (SPEC §11).
    pub fn decode(&self, genotype: &Genotype) -> Result<Network> {
        genotype.check(self.shape)?;
        Ok(Network::decode(
            genotype,
            self.shape,
            &self.config.controller,
            self.config.arena.dt_s,
        ))
    }

    /// Decodes every genotype once, after checking that each group names one.
    pub fn decode_all(&self, genotypes: &[Genotype], groups: &[Group]) -> Result<Vec<Network>> {
        if let Some(g) = groups
            .iter()
            .find(|g| g.genotype as usize >= genotypes.len())
        {
            return Err(Error::Genotype(format!(
                "a group names genotype {} of {}",
                g.genotype,
                genotypes.len()
            )));
        }
        genotypes.iter().map(|g| self.decode(g)).collect()
    }
}
