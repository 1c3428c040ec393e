//! Evolution (SPEC §8): the GA on the host, many runs in one batch, and
//! their run directory with its exact resume.

pub mod checkpoint;
pub mod curriculum;
pub mod evaluators;
pub mod ga;
pub mod run;
pub mod run_dir;

pub use evaluators::Evaluators;
pub use ga::{Population, Summary};
pub use run::{Evolution, Report};
