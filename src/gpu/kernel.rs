//! What every pipeline shares: the bind group layout of shaders/*.wgsl
//! (group 0) and how the modules are built. What never changes for a model
//! is not a buffer but part of the module (src/gpu/shaders.rs).

use super::buffers::Chunk;
use super::{GpuContext, MAX_ROBOTS};
use crate::error::{Error, Result};
use crate::model::Model;

pub struct Kernel {
    pub layout: wgpu::BindGroupLayout,
    /// Built with wgpu's runtime checks (see `new`).
    pub checked: bool,
}

/// The buffers of a batch.
pub struct BatchBindings<'a> {
    pub networks: &'a wgpu::Buffer,
    pub groups: &'a wgpu::Buffer,
    pub robots: &'a wgpu::Buffer,
    pub fitness_sums: &'a wgpu::Buffer,
    pub chunks: &'a wgpu::Buffer,
    pub records: &'a wgpu::Buffer,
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

impl Kernel {
    /// `checked`: compile with wgpu's runtime checks (index clamping, loop
    /// bounds). Without them every index the shaders use is in range by
    /// construction (group < chunk.groups, genotype < networks, r and s < N).
    pub fn new(ctx: &GpuContext, model: &Model, checked: bool) -> Result<Kernel> {
        if model.params.robots > MAX_ROBOTS {
            return Err(Error::DoesNotFit(format!(
                "{} robots per group; the GPU path takes at most {MAX_ROBOTS} (use --backend cpu)",
                model.params.robots
            )));
        }
        let device = &ctx.device;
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
            entries.push(storage(5, false));
            Kernel {
                layout: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("trial"),
                    entries: &entries,
                }),
                checked,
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
        ctx.checked(&format!("compiling {entry}"), || {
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
            let module = unsafe { device.create_shader_module_trusted(descriptor, checks) };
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
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("trial"),
            layout: &self.layout,
            entries: &[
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
            ],
        })
    }
}
