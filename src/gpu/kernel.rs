//! What every pipeline shares: the bind group layout of shaders/*.wgsl
//! (group 0) and the buffers that never change for a model.

use wgpu::util::DeviceExt;

use super::buffers::Chunk;
use super::{GpuContext, MAX_ROBOTS};
use crate::error::{Error, Result};
use crate::model::Model;

pub struct Kernel {
    pub layout: wgpu::BindGroupLayout,
    pub params: wgpu::Buffer,
    pub pairs: wgpu::Buffer,
    pub ranking: wgpu::Buffer,
}

/// The buffers that change with the batch, bound beside the model's.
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
    pub fn new(ctx: &GpuContext, model: &Model) -> Result<Kernel> {
        if model.params.robots > MAX_ROBOTS {
            return Err(Error::DoesNotFit(format!(
                "{} robots per group; the GPU path takes at most {MAX_ROBOTS} (use --backend cpu)",
                model.params.robots
            )));
        }
        let device = &ctx.device;
        let init = |label, contents: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        ctx.checked("creating the model's buffers", || {
            let mut entries: Vec<_> = (0..=6).map(|b| storage(b, b < 5)).collect();
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: 7,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(size_of::<Chunk>() as u64),
                },
                count: None,
            });
            entries.push(storage(8, false));
            Kernel {
                layout: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("trial"),
                    entries: &entries,
                }),
                params: init("params", bytemuck::bytes_of(&model.params)),
                pairs: init("pairs", bytemuck::cast_slice(&model.geometry.pairs)),
                ranking: init("ranking", bytemuck::cast_slice(&model.geometry.ranking)),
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
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(entry),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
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
                whole(0, &self.params),
                whole(1, batch.networks),
                whole(2, &self.pairs),
                whole(3, &self.ranking),
                whole(4, batch.groups),
                whole(5, batch.robots),
                whole(6, batch.fitness_sums),
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: batch.chunks,
                        offset: 0,
                        size: wgpu::BufferSize::new(size_of::<Chunk>() as u64),
                    }),
                },
                whole(8, batch.records),
            ],
        })
    }
}
