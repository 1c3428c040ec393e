//! Runs one shader stage on given inputs (shaders/stage_tests.wgsl), so the
//! cross-check tests can hold each stage against its CPU twin.

use std::collections::HashMap;

use wgpu::util::DeviceExt;

use super::kernel::{storage, BatchBindings, Kernel};
use super::shaders::stage_test_source;
use super::{GpuContext, ThreadLayout, WORKGROUP};
use crate::error::Result;
use crate::model::{Model, Network};

pub struct StageHarness {
    ctx: GpuContext,
    kernel: Kernel,
    io_layout: wgpu::BindGroupLayout,
    pipelines: HashMap<String, wgpu::ComputePipeline>,
    source: String,
    shape: crate::model::Shape,
}

impl StageHarness {
    /// As `GpuEvaluator::exact`.
    pub fn exact(&self) -> bool {
        self.ctx.exact
    }

    pub fn new(ctx: GpuContext, model: &Model) -> Result<StageHarness> {
        // As the evaluator builds it: without wgpu's runtime checks.
        let kernel = Kernel::new(&ctx, model, ThreadLayout::Groups, false)?;
        let io_layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("stage test io"),
                entries: &[storage(0, true), storage(1, false)],
            });
        Ok(StageHarness {
            ctx,
            kernel,
            io_layout,
            pipelines: HashMap::new(),
            source: stage_test_source(model),
            shape: model.shape,
        })
    }

    /// Runs `entry` of shaders/stage_tests.wgsl over `workgroups`
    /// workgroups on `input`; returns `output_words` words.
    pub fn run(
        &mut self,
        entry: &str,
        networks: &[Network],
        input: &[u32],
        output_words: usize,
        workgroups: u32,
    ) -> Result<Vec<u32>> {
        if !self.pipelines.contains_key(entry) {
            let p = self
                .kernel
                .pipeline(&self.ctx, &self.source, entry, &[&self.io_layout])?;
            self.pipelines.insert(entry.to_owned(), p);
        }
        let pipeline = &self.pipelines[entry];
        let device = &self.ctx.device;
        use wgpu::BufferUsages as U;
        let init = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let empty = |label| init(label, &[0u8; 256], U::STORAGE | U::UNIFORM);
        let mut words: Vec<f32> = networks.iter().flat_map(Network::words).collect();
        if words.is_empty() {
            words = vec![0.0; Network::words_of(self.shape)];
        }
        let out_bytes = (output_words.max(1) * 4) as u64;
        let (groups, robots, sums, chunks, records, steps_done) = (
            empty("groups"),
            empty("robots"),
            empty("sums"),
            empty("chunk"),
            empty("records"),
            empty("steps done"),
        );
        let networks = init("networks", bytemuck::cast_slice(&words), U::STORAGE);
        let test_in = init("test in", bytemuck::cast_slice(input), U::STORAGE);
        let test_out = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("test out"),
            size: out_bytes,
            usage: U::STORAGE | U::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("test readback"),
            size: out_bytes,
            usage: U::MAP_READ | U::COPY_DST,
            mapped_at_creation: false,
        });
        let model_group = self.kernel.bind_group(
            &self.ctx,
            BatchBindings {
                networks: &networks,
                groups: &groups,
                robots: &robots,
                fitness_sums: &sums,
                chunks: &chunks,
                records: &records,
                steps_done: &steps_done,
                swarm: None,
                cells: None,
            },
        );
        let io_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("stage test io"),
            layout: &self.io_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: test_in.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: test_out.as_entire_binding(),
                },
            ],
        });
        self.ctx.checked(entry, || {
            let mut encoder = device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &model_group, &[0]);
                pass.set_bind_group(1, &io_group, &[]);
                pass.dispatch_workgroups(workgroups, 1, 1);
            }
            encoder.copy_buffer_to_buffer(&test_out, 0, &readback, 0, out_bytes);
            self.ctx.queue.submit([encoder.finish()]);
        })?;
        let bytes = self.ctx.read(&readback, out_bytes)?;
        let mut words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
        words.truncate(output_words);
        Ok(words)
    }

    /// Workgroups for one invocation per item.
    pub fn workgroups_for(items: usize) -> u32 {
        (items as u32).div_ceil(WORKGROUP)
    }
}
