//! The GPU kernel's thread layouts: which invocation runs what
//! (shaders/trial.wgsl), which layout a model gets, and the swarm
//! layout's phases of a step, one table that pipeline creation and
//! dispatch both read.

use super::{GpuContext, MAX_NARROW_ROBOTS, WORKGROUP};
use crate::config::{FitnessMeasure, FitnessPairs};
use crate::model::params::{MEASURE_FLOCK, MEASURE_FLOCK_CLUSTER};
use crate::model::Model;

/// On lavapipe the groups layout's drive kernel runs 55 to 60 times the
/// swarm layout's robot-steps/s (640 groups of 4 and 8 robots), but
/// compiling it takes 5 s at N = 4, 11 s at 8, 22 s at 12, 42 s at 16
/// and over 2 minutes at 32 (the swarm layout's: 2.3 s at any N); past
/// this N a CPU adapter runs drive on the swarm layout unless told.
pub const CPU_DRIVE_GROUPS_ROBOTS: u32 = 8;

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ThreadLayout {
    /// One invocation per robot: many light threads, for a real GPU.
    Robots,
    /// One invocation per group: no barriers, for a CPU-like adapter
    /// (lavapipe) whose invocations are SIMD lanes of a few cores.
    Groups,
    /// One workgroup per group, an invocation per robot, the geometry in
    /// device memory: for groups of more than 32 robots.
    Workgroup,
    /// An invocation per robot over as many workgroups as a group needs, a
    /// dispatch per phase of each step, the earshot lists in device memory:
    /// for groups larger than a workgroup.
    Swarm,
}

impl ThreadLayout {
    /// The swarm layout past the adapter's workgroup, and past 32 robots on
    /// a CPU adapter such as lavapipe (3 to 25 times the workgroup layout's
    /// robot-steps/s there at N = 64 to 1024, docs/PERFORMANCE.md); the
    /// workgroup layout past 32 robots elsewhere; below, per group on a CPU
    /// adapter and per robot anywhere else.
    /// Under drive (SPEC §10) only the groups and swarm layouts run: per
    /// group up to 32 robots and the swarm layout past them, except that a
    /// CPU adapter takes per group only up to `CPU_DRIVE_GROUPS_ROBOTS`,
    /// where compiling its kernel stops paying (docs/PERFORMANCE.md).
    pub fn for_adapter(ctx: &GpuContext, robots: u32, drives: bool) -> ThreadLayout {
        let cpu_like = ctx.adapter.get_info().device_type == wgpu::DeviceType::Cpu;
        if drives {
            let most = if cpu_like {
                CPU_DRIVE_GROUPS_ROBOTS
            } else {
                MAX_NARROW_ROBOTS
            };
            return if robots > most {
                ThreadLayout::Swarm
            } else {
                ThreadLayout::Groups
            };
        }
        if robots > ctx.max_robots() || (cpu_like && robots > MAX_NARROW_ROBOTS) {
            ThreadLayout::Swarm
        } else if robots > MAX_NARROW_ROBOTS {
            ThreadLayout::Workgroup
        } else if cpu_like {
            ThreadLayout::Groups
        } else {
            ThreadLayout::Robots
        }
    }

    /// Whether the layout takes groups of `robots` (the workgroup layout
    /// up to the adapter's `GpuContext::max_robots`).
    pub fn takes(self, robots: u32) -> bool {
        matches!(self, ThreadLayout::Workgroup | ThreadLayout::Swarm) || robots <= MAX_NARROW_ROBOTS
    }

    /// As `--gpu-layout` spells it.
    pub fn name(self) -> &'static str {
        match self {
            ThreadLayout::Robots => "robots",
            ThreadLayout::Groups => "groups",
            ThreadLayout::Workgroup => "workgroup",
            ThreadLayout::Swarm => "swarm",
        }
    }

    /// The entry points the layout runs for `model`: one, or the swarm
    /// layout's phases of a step (`swarm_phases`).
    pub(super) fn entries(self, model: &Model) -> Vec<&'static str> {
        match self {
            ThreadLayout::Robots => vec!["run_robots"],
            ThreadLayout::Groups if model.drives() => vec!["drive_groups"],
            ThreadLayout::Groups => vec!["run_groups"],
            ThreadLayout::Workgroup => vec!["run_workgroup"],
            ThreadLayout::Swarm => swarm_phases(model).iter().map(|p| p.entry).collect(),
        }
    }

    /// At least the loop iterations of one invocation's step (see
    /// `LOOPS_PER_DISPATCH`). For the checked build, as if nothing unrolled: the CTRNN's
    /// ~200 per robot, the channel's 10 per sender, the fitness term's N²/2.
    /// Unchecked, lavapipe (Mesa 22.3) unrolls the fixed loops, and
    /// lengthening the dispatches until the fitness went wrong (N = 4, 6,
    /// 16, 32) put the rest below 3·N² (groups) and 6·N (robots). The
    /// counts here leave dispatches 2.6 to 10 times shorter than those that
    /// failed, and still hundreds of steps long at N = 4. The workgroup
    /// layout's loops have N iterations and do not unroll: two channel
    /// passes, the fitness row and robot 0's sum of rows, a sensor search
    /// of 7 per sender received, the CTRNN's ~200. The swarm layout's
    /// dispatches are one step each; its longest loop folds N shares
    /// (`add_term` under `mean` and `order`, checked in `with_options`).
    pub(super) fn loops_per_step(self, model: &Model, checked: bool) -> u64 {
        let n = model.params.robots as u64;
        if model.drives() && self == ThreadLayout::Groups {
            // Every pair, its occluders and blockers: N³ at most, as if
            // nothing unrolled; under flock-cluster as much again, the
            // components' growth (N rounds of N robots for each of up to
            // N components) on every fifth step taken as on every step.
            let clusters = model.params.fitness_measure == MEASURE_FLOCK_CLUSTER;
            return n * (200 + 12 * n + n * n * (1 + clusters as u64));
        }
        match (self, checked) {
            (ThreadLayout::Swarm, _) => n,
            (ThreadLayout::Workgroup, _) => 200 + 11 * n,
            (ThreadLayout::Robots, true) => 200 + 10 * n + n * n / 2,
            (ThreadLayout::Groups, true) => n * (200 + 10 * n + n * n / 2),
            (ThreadLayout::Robots, false) => 16 * n + 32,
            (ThreadLayout::Groups, false) => 8 * n * n,
        }
    }

    /// Whole groups in a workgroup of WORKGROUP invocations.
    pub(super) fn groups_per_workgroup(self, robots: u32) -> u32 {
        match self {
            ThreadLayout::Robots => WORKGROUP / robots,
            ThreadLayout::Groups => WORKGROUP,
            ThreadLayout::Workgroup | ThreadLayout::Swarm => 1,
        }
    }
}

/// When a phase of the swarm layout's step runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum When {
    EveryStep,
    /// Steps T/2 .. T − 1, where the fitness terms are taken.
    SecondHalf,
    /// After the last step (under flock: the moves for Φ).
    LastStep,
    /// The second half's steps whose p(t + 1) is one of C's samples
    /// (`crate::model::motion::cluster_step`, under flock-cluster).
    ClusterSteps,
}

/// A phase's dispatch grid, from the pass's robots along x and groups along y.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Grid {
    /// An invocation per robot of every group.
    Robots,
    /// One workgroup per group (the cells' prefix scan, C's components).
    Groups,
    /// An invocation per neighbour-cell bucket of every group.
    Buckets,
    /// Under `max` spread, an invocation per robot and block of
    /// `SWARM_COLUMNS` columns; else per robot.
    SpreadBlocks,
    /// An invocation per group (each group's fold of its shares).
    Fold,
}

/// One dispatch of the swarm layout's step.
#[derive(Clone, Copy, Debug)]
pub(super) struct Phase {
    pub entry: &'static str,
    pub when: When,
    pub grid: Grid,
}

/// Columns of one `spread_rows` invocation under `max`; shaders/swarm.wgsl
/// says the same.
pub(super) const SWARM_COLUMNS: u32 = 4096;

/// The swarm layout's step t, in order (shaders/swarm.wgsl,
/// swarm_drive.wgsl): emit and act (under drive: the cells binned, act,
/// the collisions), then in the second half each robot's share of the
/// term (under flock whether it is alone; under flock-cluster on every
/// fifth step C's component sizes) and each group's fold; under both
/// after the last step the moves for Φ.
pub(super) fn swarm_phases(model: &Model) -> Vec<Phase> {
    let phase = |entry, when, grid| Phase { entry, when, grid };
    use Grid::*;
    use When::*;
    let mut phases = if model.drives() {
        vec![
            phase("emit_drive", EveryStep, Robots),
            phase("scan_cells", EveryStep, Groups),
            phase("place_cells", EveryStep, Robots),
            phase("order_cells", EveryStep, Buckets),
            phase("act_drive", EveryStep, Robots),
            phase("settle_drive", EveryStep, Robots),
        ]
    } else {
        vec![
            phase("emit", EveryStep, Robots),
            phase("act_swarm", EveryStep, Robots),
        ]
    };
    if model.params.fitness_measure == MEASURE_FLOCK {
        phases.extend([
            phase("count_not_alone", SecondHalf, Robots),
            phase("add_term", SecondHalf, Fold),
            phase("travel_rows", LastStep, Robots),
        ]);
    } else if model.params.fitness_measure == MEASURE_FLOCK_CLUSTER {
        phases.extend([
            phase("largest_cluster", ClusterSteps, Groups),
            phase("add_term", ClusterSteps, Fold),
            phase("travel_rows", LastStep, Robots),
        ]);
    } else {
        phases.extend([
            phase("spread_rows", SecondHalf, SpreadBlocks),
            phase("add_term", SecondHalf, Fold),
        ]);
    }
    phases
}

impl Grid {
    /// Workgroups (x, y, z) for a pass of `groups` groups of `model`, whose
    /// robots take `workgroups_x` along x.
    pub(super) fn workgroups(
        self,
        model: &Model,
        workgroups_x: u32,
        groups: u32,
    ) -> (u32, u32, u32) {
        let config = &model.config.fitness;
        match self {
            Grid::Robots => (workgroups_x, groups, 1),
            Grid::Groups => (1, groups, 1),
            Grid::Buckets => {
                let buckets = crate::model::motion::buckets(model.params.robots);
                (buckets.div_ceil(WORKGROUP), groups, 1)
            }
            Grid::SpreadBlocks => {
                let max =
                    config.pairs == FitnessPairs::Max && config.measure == FitnessMeasure::Spread;
                let blocks = if max {
                    model.params.robots.div_ceil(SWARM_COLUMNS)
                } else {
                    1
                };
                (workgroups_x, groups, blocks)
            }
            Grid::Fold => (groups.div_ceil(WORKGROUP), 1, 1),
        }
    }
}

impl When {
    /// Whether the phase runs at step `t` of `steps`.
    pub(super) fn at(self, t: u32, steps: u32) -> bool {
        match self {
            When::EveryStep => true,
            When::SecondHalf => t >= steps / 2,
            When::LastStep => t + 1 == steps,
            When::ClusterSteps => crate::model::motion::cluster_step(steps, t),
        }
    }
}
