//! The buffers of a batch of groups on the device, allocated to a
//! capacity and kept while later batches fit.

use std::mem::size_of;

use super::buffers::GroupSpec;
use super::kernel::{BatchBindings, CellBuffers, Kernel, SwarmBuffers};
use super::GpuContext;
use crate::error::Result;
use crate::model::record::StepRecord;

/// How many of each thing the batch buffers hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Capacity {
    pub groups: u64,
    pub networks: u64,
    pub chunks: u64,
    pub records: u64,
    /// Robot states read back after each step, where a recording asks for
    /// the potentials (`RecordedStep::potentials`); 0 otherwise.
    pub states: u64,
}

impl Capacity {
    pub fn holds(&self, other: &Capacity) -> bool {
        self.groups >= other.groups
            && self.networks >= other.networks
            && self.chunks >= other.chunks
            && self.records >= other.records
            && self.states >= other.states
    }

    pub fn max(&self, other: &Capacity) -> Capacity {
        Capacity {
            groups: self.groups.max(other.groups),
            networks: self.networks.max(other.networks),
            chunks: self.chunks.max(other.chunks),
            records: self.records.max(other.records),
            states: self.states.max(other.states),
        }
    }
}

pub(super) struct BatchBuffers {
    pub capacity: Capacity,
    pub networks: wgpu::Buffer,
    pub groups: wgpu::Buffer,
    /// Each robot's state between dispatches (`Robot` in shaders/trial.wgsl).
    pub robots: wgpu::Buffer,
    pub fitness_sums: wgpu::Buffer,
    pub steps_done: wgpu::Buffer,
    /// The fitness sums, then the steps done, of every group.
    pub fitness_readback: wgpu::Buffer,
    pub chunks: wgpu::Buffer,
    pub records: wgpu::Buffer,
    pub records_readback: wgpu::Buffer,
    /// The robots' states after each step of a segment (`Capacity::states`).
    pub states_readback: Option<wgpu::Buffer>,
    pub swarm: Option<SwarmBuffers>,
    pub cells: Option<CellBuffers>,
    /// Under drive and flock, the swarm layout's rows (each robot's move
    /// over the second half) as the host reads them for Φ.
    pub moves_readback: Option<wgpu::Buffer>,
    pub bind_group: wgpu::BindGroup,
}

/// What the batch buffers' sizes follow from.
pub(super) struct BatchShape {
    pub capacity: Capacity,
    /// N.
    pub robots: u64,
    /// One network's bytes, and one robot's state's (src/gpu/buffers.rs).
    pub network_bytes: u64,
    pub robot_bytes: u64,
    /// A chunk's size in the uniform buffer, aligned as the device needs.
    pub chunk_stride: u64,
    /// The swarm layout's signals and rows.
    pub swarm: bool,
    /// Under drive on the swarm layout, the neighbour cells' buckets.
    pub cell_buckets: Option<u64>,
    /// Under flock and flock-cluster the host reads the swarm layout's
    /// rows for Φ.
    pub flock: bool,
    /// Under flock-cluster on the swarm layout, the cells' labels.
    pub clusters: bool,
}

use wgpu::BufferUsages as U;

fn buffer(device: &wgpu::Device, label: &str, size: u64, usage: U) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    })
}

impl SwarmBuffers {
    fn new(device: &wgpu::Device, groups: u64, n: u64) -> SwarmBuffers {
        SwarmBuffers {
            signals: buffer(device, "signals", groups * n * 8, U::STORAGE),
            rows: buffer(device, "rows", groups * n * 8, U::STORAGE | U::COPY_SRC),
            spreads: buffer(device, "spreads", groups * 4, U::STORAGE | U::COPY_DST),
        }
    }
}

impl CellBuffers {
    fn new(
        device: &wgpu::Device,
        groups: u64,
        n: u64,
        buckets: u64,
        clusters: bool,
    ) -> CellBuffers {
        CellBuffers {
            clusters: clusters.then(|| buffer(device, "clusters", groups * n * 8, U::STORAGE)),
            places: buffer(device, "places", groups * n * 16, U::STORAGE),
            counts: buffer(
                device,
                "cell counts",
                groups * buckets * 4,
                U::STORAGE | U::COPY_DST,
            ),
            lists: buffer(
                device,
                "cell lists",
                groups * (buckets + 1 + n) * 4,
                U::STORAGE,
            ),
        }
    }
}

impl BatchBuffers {
    /// Every buffer of `shape`, and the kernel's bind group over them.
    pub(super) fn allocate(
        ctx: &GpuContext,
        kernel: &Kernel,
        shape: &BatchShape,
    ) -> Result<BatchBuffers> {
        ctx.checked("allocating the batch buffers", || {
            let device = &ctx.device;
            let (capacity, n) = (shape.capacity, shape.robots);
            let groups = capacity.groups;
            let per_group = |label, bytes: u64, usage| buffer(device, label, groups * bytes, usage);
            let networks = buffer(
                device,
                "networks",
                capacity.networks * shape.network_bytes,
                U::STORAGE | U::COPY_DST,
            );
            let specs = per_group(
                "groups",
                size_of::<GroupSpec>() as u64,
                U::STORAGE | U::COPY_DST,
            );
            // The kernel's robot states, copied out only for the potentials.
            let robots = per_group("robots", n * shape.robot_bytes, U::STORAGE | U::COPY_SRC);
            let states_readback = (capacity.states > 0).then(|| {
                let bytes = capacity.states * shape.robot_bytes;
                buffer(device, "states readback", bytes, U::MAP_READ | U::COPY_DST)
            });
            let fitness_sums = per_group("fitness sums", 4, U::STORAGE | U::COPY_SRC | U::COPY_DST);
            let steps_done = per_group("steps done", 4, U::STORAGE | U::COPY_SRC | U::COPY_DST);
            let swarm = shape.swarm.then(|| SwarmBuffers::new(device, groups, n));
            let cells = shape
                .cell_buckets
                .map(|b| CellBuffers::new(device, groups, n, b, shape.clusters));
            let moves_readback = (swarm.is_some() && shape.flock)
                .then(|| per_group("moves readback", n * 8, U::MAP_READ | U::COPY_DST));
            let chunks = buffer(
                device,
                "chunks",
                capacity.chunks * shape.chunk_stride,
                U::UNIFORM | U::COPY_DST,
            );
            let record_bytes = capacity.records * size_of::<StepRecord>() as u64;
            let records = buffer(device, "records", record_bytes, U::STORAGE | U::COPY_SRC);
            let bindings = BatchBindings {
                networks: &networks,
                groups: &specs,
                robots: &robots,
                fitness_sums: &fitness_sums,
                steps_done: &steps_done,
                chunks: &chunks,
                records: &records,
                swarm: swarm.as_ref(),
                cells: cells.as_ref(),
            };
            let bind_group = kernel.bind_group(ctx, bindings);
            BatchBuffers {
                capacity,
                networks,
                groups: specs,
                fitness_readback: per_group("fitness readback", 8, U::MAP_READ | U::COPY_DST),
                fitness_sums,
                steps_done,
                chunks,
                records_readback: buffer(
                    device,
                    "records readback",
                    record_bytes,
                    U::MAP_READ | U::COPY_DST,
                ),
                records,
                states_readback,
                robots,
                swarm,
                cells,
                moves_readback,
                bind_group,
            }
        })
    }
}
