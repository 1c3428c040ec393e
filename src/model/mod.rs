//! The model of SPEC.md, apart from any backend: genotypes and their
//! decoding, layouts and static geometry, random draws, metrics.

pub mod genotype;
pub mod geometry;
pub mod metrics;
pub mod params;
pub mod random;
pub mod sigmoid;

pub use genotype::{Genotype, Network};
pub use geometry::Geometry;
pub use params::Params;
pub use random::TrialKey;

use crate::config::Config;
use crate::error::{Error, Result};
use crate::evaluator::Group;

/// A validated config with what it implies: the f32 step constants and the
/// static geometry of the layout.
#[derive(Clone, Debug)]
pub struct Model {
    pub config: Config,
    pub params: Params,
    pub geometry: Geometry,
}

impl Model {
    pub fn new(config: Config) -> Result<Model> {
        config.validate()?;
        let n = config.arena.robots;
        crate::memory::check(
            Geometry::table_bytes(n),
            &format!("N = {n} (its N² pair table)"),
            |limit| {
                let fits = (1..=n)
                    .rev()
                    .find(|&m| Geometry::table_bytes(m) <= limit)
                    .unwrap_or(0);
                format!("the largest N that fits is {fits}")
            },
        )?;
        Ok(Model {
            params: Params::new(&config),
            geometry: Geometry::new(&config),
            config,
        })
    }

    pub fn decode(&self, genotype: &Genotype) -> Network {
        Network::decode(genotype, &self.config.controller, self.config.arena.dt_s)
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
        Ok(genotypes.iter().map(|g| self.decode(g)).collect())
    }
}
