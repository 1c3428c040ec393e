//! Types that cross to the GPU and exist only there (the model's own,
//! `Params`, `Network`, `Pair`, `TrialKey`, are in `model`).

use crate::model::{Network, Shape, TrialKey};

/// The bytes of one robot's state between dispatches, `Robot` in
/// shaders/trial.wgsl: the I + H + O potentials, then the heading, the
/// flags, the centre and where it stood at T/2, one word each.
pub fn robot_state_bytes(shape: Shape) -> u64 {
    4 * (shape.neurons() as u64 + 6)
}

/// The bytes of one network in the shaders' `Network` (`Network::words`).
pub fn network_bytes(shape: Shape) -> u64 {
    4 * Network::words_of(shape) as u64
}

/// A group as the kernel reads it. Mirrors `Group` in shaders/trial.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GroupSpec {
    pub genotype: u32,
    pub key: TrialKey,
}

/// The steps one dispatch runs. Mirrors `Chunk` in shaders/trial.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Chunk {
    pub first_step: u32,
    pub step_count: u32,
    pub groups: u32,
    pub groups_per_workgroup: u32,
    pub workgroups_x: u32,
    /// 1: write a `StepRecord` of every robot and step (for traces).
    pub record: u32,
    /// The step whose records go first in the records buffer: a trace is
    /// recorded a segment of steps at a time (`GpuEvaluator::record_steps`).
    pub record_first: u32,
    /// The iterations of the loop that checks no loop was cut short
    /// (`report_steps` in shaders/trial.wgsl): `CANARY_LOOPS`.
    pub canary: u32,
    /// The trial length T (not a module constant, so one kernel serves every T).
    pub steps: u32,
}

/// See `Chunk::canary`.
pub const CANARY_LOOPS: u32 = 2;

/// Set in a group's step count when an invocation's loops were cut short.
/// Mirrors `CUT_SHORT` in shaders/trial.wgsl.
pub const CUT_SHORT: u32 = 1 << 31;
