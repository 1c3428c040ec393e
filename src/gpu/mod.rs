//! The GPU path: the model of SPEC §1–7 as WGSL compute shaders (shaders/),
//! one invocation per robot or per group (or a workgroup per group for
//! large groups), every group of a batch at once,
//! the state kept on the device for the whole trial and only the fitness
//! read back.

mod batch;
pub mod buffers;
pub mod context;
pub mod evaluator;
pub mod kernel;
pub mod layouts;
pub mod shaders;
pub mod spirv;
pub mod stages;

pub use context::GpuContext;
pub use evaluator::{GpuEvaluator, GpuOptions};
pub use layouts::{ThreadLayout, CPU_DRIVE_GROUPS_ROBOTS};

/// Invocations per workgroup; src/gpu/shaders.rs writes it into the WGSL.
pub const WORKGROUP: u32 = 64;

/// The most robots per group of the `robots` and `groups` layouts
/// (shaders/narrow.wgsl): a group's candidates fit the bits of one u32 and
/// its N² geometry is part of the module. Larger groups take the
/// workgroup layout (shaders/wide.wgsl), up to `GpuContext::max_robots`.
pub const MAX_NARROW_ROBOTS: u32 = 32;

/// The most robots per group the GPU path takes on an adapter with
/// `limits`: the workgroup layout runs a group in one workgroup, an
/// invocation per robot, with 20 bytes of workgroup memory per robot
/// (shaders/wide.wgsl).
pub fn max_robots(limits: &wgpu::Limits) -> u32 {
    limits
        .max_compute_invocations_per_workgroup
        .min(limits.max_compute_workgroup_size_x)
        .min(limits.max_compute_workgroup_storage_size / 20)
}
