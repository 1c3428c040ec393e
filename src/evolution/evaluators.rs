//! One evaluator per group size that evolution runs (a curriculum's
//! stages, or the sizes of `fitness.robots`). Every size's model is built
//! at the start, so a size that its layout or the memory check refuses is
//! an error before anything runs; its evaluator is made when first used.

use crate::backend::BackendChoice;
use crate::config::Config;
use crate::error::Result;
use crate::evaluator::Evaluator;
use crate::model::Model;

pub struct Evaluators<'a> {
    /// The backend the user chose.
    backend: &'a BackendChoice,
    /// Ascending.
    sizes: Vec<Size>,
}

struct Size {
    robots: u32,
    model: Model,
    /// Made when first used.
    evaluator: Option<Box<dyn Evaluator>>,
}

impl<'a> Evaluators<'a> {
    /// The models of every size of `config` (`Config::sizes`); the target
    /// size's evaluator (`arena.robots`) is made at once, so that a backend
    /// that cannot run it fails here.
    pub fn new(config: &Config, backend: &'a BackendChoice) -> Result<Evaluators<'a>> {
        let sizes = config
            .sizes()
            .into_iter()
            .map(|robots| {
                Ok(Size {
                    robots,
                    model: Model::new(config.with_robots(robots))?,
                    evaluator: None,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut evaluators = Evaluators { backend, sizes };
        evaluators.get(config.arena.robots)?;
        Ok(evaluators)
    }

    /// The evaluator of groups of `robots`, one of the config's sizes.
    pub fn get(&mut self, robots: u32) -> Result<&mut dyn Evaluator> {
        let size = self
            .sizes
            .iter_mut()
            .find(|s| s.robots == robots)
            .expect("evolution evaluates only its config's sizes");
        if size.evaluator.is_none() {
            size.evaluator = Some(self.backend.evaluator(size.model.clone())?);
        }
        Ok(size.evaluator.as_mut().expect("made above").as_mut())
    }

    /// The evaluator of the target size, `arena.robots`: the last size.
    pub fn target(&mut self) -> &mut dyn Evaluator {
        let size = self.sizes.last_mut().expect("a config has a size");
        size.evaluator.as_mut().expect("made by new").as_mut()
    }
}
