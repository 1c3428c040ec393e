//! What every pipeline shares: the bind group layout of shaders/*.wgsl
//! (group 0) and how the modules are built. What never changes for a model
//! is part of the module (src/gpu/shaders.rs), except its geometry: the N²
//! pairs of the narrow and workgroup layouts and the earshot lists of the
//! swarm layout, uploaded once here.

use wgpu::util::DeviceExt;

use super::buffers::Chunk;
use super::{GpuContext, ThreadLayout, MAX_NARROW_ROBOTS};
use crate::error::{Error, Result};
use crate::model::params::MEASURE_FLOCK_CLUSTER;
use crate::model::Model;

pub struct Kernel {
    pub layout: wgpu::BindGroupLayout,
    /// Built with wgpu's runtime checks (see `new`).
    pub checked: bool,
    /// Bindings 7 and 8: shaders/narrow.wgsl's `pairs` and `rank_of`,
    /// shaders/wide.wgsl's `pairs_by_sender` and `rank_by_sender`, or
    /// shaders/swarm.wgsl's `earshot` and `earshot_pairs`.
    geometry: (wgpu::Buffer, wgpu::Buffer),
    /// The layout's centres in f32 (binding 9, or 12 in the swarm layout):
    /// `start_centre` of shaders/wide.wgsl and swarm.wgsl.
    centres: wgpu::Buffer,
}

/// The buffers of a batch.
pub struct BatchBindings<'a> {
    pub networks: &'a wgpu::Buffer,
    pub groups: &'a wgpu::Buffer,
    pub robots: &'a wgpu::Buffer,
    pub fitness_sums: &'a wgpu::Buffer,
    pub chunks: &'a wgpu::Buffer,
    pub records: &'a wgpu::Buffer,
    pub steps_done: &'a wgpu::Buffer,
    /// The swarm layout's buffers (bindings 9–11).
    pub swarm: Option<&'a SwarmBuffers>,
    /// Under drive, its neighbour cells (bindings 13–15, and 16 under
    /// flock-cluster).
    pub cells: Option<&'a CellBuffers>,
}

/// The swarm layout's per-robot exchange (shaders/swarm.wgsl).
pub struct SwarmBuffers {
    /// What each robot sends, written by `emit` and read by `act`.
    pub signals: wgpu::Buffer,
    /// Each robot's row of the fitness term (under flock, its move over
    /// the second half, which the host reads for Φ).
    pub rows: wgpu::Buffer,
    /// Each group's fold of its rows.
    pub spreads: wgpu::Buffer,
}

/// The swarm layout's neighbour cells under drive, binned on the device
/// every step (shaders/swarm_drive.wgsl).
pub struct CellBuffers {
    /// Each robot's centre and proposal.
    pub places: wgpu::Buffer,
    /// Robots per cell bucket.
    pub counts: wgpu::Buffer,
    /// The buckets' starts, then the robots bucket by bucket.
    pub lists: wgpu::Buffer,
    /// Under flock-cluster, each robot's label and each label's robots
    /// (binding 16, `largest_cluster`).
    pub clusters: Option<wgpu::Buffer>,
}

pub(crate) fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The binding of the layout's centres: after the swarm layout's own.
fn centres_binding(swarm: bool) -> u32 {
    if swarm {
        12
    } else {
        9
    }
}

/// An N × N table at r·N + s, rewritten at s·N + r.
fn transpose<T: Copy>(table: &[T], n: usize) -> Vec<T> {
    (0..n * n).map(|i| table[(i % n) * n + i / n]).collect()
}

impl Kernel {
    /// `checked`: compile with wgpu's runtime checks (index clamping, loop
    /// bounds). Without them every index the shaders use is in range by
    /// construction (group < chunk.groups, genotype < networks, r and s < N).
    pub fn new(
        ctx: &GpuContext,
        model: &Model,
        thread_layout: ThreadLayout,
        checked: bool,
    ) -> Result<Kernel> {
        let n = model.params.robots;
        if thread_layout != ThreadLayout::Swarm && n > ctx.max_robots() {
            return Err(Error::DoesNotFit(format!(
                "{n} robots per group; the {} layout takes at most {} on this adapter (use --gpu-layout swarm)",
                thread_layout.name(),
                ctx.max_robots()
            )));
        }
        if !thread_layout.takes(n) {
            // Under drive only the swarm layout takes large groups.
            let wide = if model.drives() { "swarm" } else { "workgroup" };
            return Err(Error::DoesNotFit(format!(
                "{n} robots per group; the {} layout takes at most {MAX_NARROW_ROBOTS} (use --gpu-layout {wide})",
                thread_layout.name()
            )));
        }
        let device = &ctx.device;
        let swarm = thread_layout == ThreadLayout::Swarm;
        // The bindings run 0, 1, 2, … in order: wgpu's Vulkan backend
        // numbers a set's bindings so, and the exact path's SPIR-V
        // (src/gpu/spirv.rs) keeps the numbers of the WGSL.
        ctx.checked("creating the bind group layout", || {
            let mut entries: Vec<_> = (0..=3).map(|b| storage(b, b < 2)).collect();
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: 4,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(size_of::<Chunk>() as u64),
                },
                count: None,
            });
            entries.extend([storage(5, false), storage(6, false)]);
            let init = |label, contents: &[u8]| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage: wgpu::BufferUsages::STORAGE,
                })
            };
            let geometry = if swarm {
                let g = &model.geometry;
                let lists: Vec<u32> = g.starts.iter().chain(&g.senders).copied().collect();
                // A binding holds at least one element.
                let mut pairs = g.pairs.clone();
                pairs.resize(pairs.len().max(1), Default::default());
                (
                    init("earshot", bytemuck::cast_slice(&lists)),
                    init("earshot pairs", bytemuck::cast_slice(&pairs)),
                )
            } else {
                let (mut pairs, mut places) = model.geometry.dense();
                if thread_layout == ThreadLayout::Workgroup {
                    // By sender (shaders/wide.wgsl).
                    pairs = transpose(&pairs, n as usize);
                    places = transpose(&places, n as usize);
                }
                (
                    init("pairs", bytemuck::cast_slice(&pairs)),
                    init("ranks", bytemuck::cast_slice(&places)),
                )
            };
            entries.extend([storage(7, true), storage(8, true)]);
            if swarm {
                entries.extend([storage(9, false), storage(10, false), storage(11, false)]);
            }
            entries.push(storage(centres_binding(swarm), true));
            if swarm && model.drives() {
                entries.extend((13..=15).map(|b| storage(b, false)));
                if model.params.fitness_measure == MEASURE_FLOCK_CLUSTER {
                    entries.push(storage(16, false));
                }
            }
            let centres: Vec<[f32; 2]> = model.start_centres().iter().map(|p| [p.x, p.y]).collect();
            let centres = init("centres", bytemuck::cast_slice(&centres));
            Kernel {
                layout: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("trial"),
                    entries: &entries,
                }),
                checked,
                geometry,
                centres,
            }
        })
    }

    /// Compiles `entry` of `source`; shader errors come back with naga's message.
    pub fn pipeline(
        &self,
        ctx: &GpuContext,
        source: &str,
        entry: &str,
        extra: &[&wgpu::BindGroupLayout],
    ) -> Result<wgpu::ComputePipeline> {
        let device = &ctx.device;
        let exact = if ctx.exact {
            Some(super::spirv::compile(source, entry, self.checked)?)
        } else {
            None
        };
        ctx.checked(&format!("compiling {entry}"), || {
            let module = if let Some((words, [x, y, z])) = exact {
                // SAFETY: naga wrote and validated the module, with the
                // bounds checks of `checked`; the bindings are those of the
                // explicit layout below.
                unsafe {
                    device.create_shader_module_passthrough(
                        wgpu::ShaderModuleDescriptorPassthrough {
                            label: Some(entry),
                            entry_points: vec![wgpu::PassthroughShaderEntryPoint {
                                name: entry.into(),
                                workgroup_size: (x, y, z),
                            }]
                            .into(),
                            spirv: Some(words.into()),
                            ..Default::default()
                        },
                    )
                }
            } else {
                let descriptor = wgpu::ShaderModuleDescriptor {
                    label: Some(entry),
                    source: wgpu::ShaderSource::Wgsl(source.into()),
                };
                // SAFETY: the indices the shaders use are in range by
                // construction (see `new`), and every loop has a bound.
                let checks = if self.checked {
                    wgpu::ShaderRuntimeChecks::checked()
                } else {
                    wgpu::ShaderRuntimeChecks::unchecked()
                };
                unsafe { device.create_shader_module_trusted(descriptor, checks) }
            };
            let layouts: Vec<Option<&wgpu::BindGroupLayout>> = std::iter::once(Some(&self.layout))
                .chain(extra.iter().map(|l| Some(*l)))
                .collect();
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry),
                bind_group_layouts: &layouts,
                immediate_size: 0,
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        })
    }

    pub fn bind_group(&self, ctx: &GpuContext, batch: BatchBindings) -> wgpu::BindGroup {
        fn whole(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            }
        }
        let mut entries = vec![
            whole(0, batch.networks),
            whole(1, batch.groups),
            whole(2, batch.robots),
            whole(3, batch.fitness_sums),
            wgpu::BindGroupEntry {
                binding: 4,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: batch.chunks,
                    offset: 0,
                    size: wgpu::BufferSize::new(size_of::<Chunk>() as u64),
                }),
            },
            whole(5, batch.records),
            whole(6, batch.steps_done),
        ];
        let (a, b) = &self.geometry;
        entries.extend([whole(7, a), whole(8, b)]);
        if let Some(swarm) = batch.swarm {
            entries.extend([
                whole(9, &swarm.signals),
                whole(10, &swarm.rows),
                whole(11, &swarm.spreads),
            ]);
        }
        entries.push(whole(centres_binding(batch.swarm.is_some()), &self.centres));
        if let Some(cells) = batch.cells {
            entries.extend([
                whole(13, &cells.places),
                whole(14, &cells.counts),
                whole(15, &cells.lists),
            ]);
            entries.extend(cells.clusters.iter().map(|c| whole(16, c)));
        }
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("trial"),
            layout: &self.layout,
            entries: &entries,
        })
    }
}
