//! gpu-align: evolution of CTRNN controllers for e-puck alignment
//! (../shared/SPEC.md), simulated for thousands of groups at once.
//!
//! Data flows down: `cli` → `evolution` / `experiments` → `evaluator` (the one interface,
//! made by `backend`) → `cpu` / `gpu` → `model`. The model knows nothing of backends or files.

pub mod backend;
pub mod config;
pub mod cpu;
pub mod error;
pub mod escape;
pub mod evaluator;
pub mod evolution;
pub mod experiments;
pub mod export;
pub mod files;
pub mod gpu;
pub mod memory;
pub mod model;
pub mod plots;
pub mod report;
pub mod stats;
pub mod study;

pub use backend::{Backend, BackendChoice};
pub use config::Config;
pub use error::{Error, Result};
pub use evaluator::Evaluator;
pub use model::{Genotype, Group, Model, Network, TrialKey};
