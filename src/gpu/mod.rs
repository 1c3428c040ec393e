//! The GPU path: the model of SPEC §1–7 as WGSL compute shaders (shaders/),
//! one invocation per robot or per group, every group of a batch at once,
//! the state kept on the device for the whole trial and only the fitness
//! read back.

pub mod buffers;
pub mod context;
pub mod evaluator;
pub mod kernel;
pub mod shaders;
pub mod stages;

pub use context::GpuContext;
pub use evaluator::{GpuEvaluator, GpuOptions, ThreadLayout};

/// Invocations per workgroup; shaders/params.wgsl says the same.
pub const WORKGROUP: u32 = 64;

/// The most robots per group the shaders take: a group lives inside one
/// workgroup and its candidates fit the bits of one u32.
pub const MAX_ROBOTS: u32 = 32;
