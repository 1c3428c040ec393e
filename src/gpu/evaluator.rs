//! The GPU evaluator: a whole batch of trials on the device, fitness read back.
//!
//! Per pass: upload networks and group specs, then dispatch the kernel
//! over chunks of steps (each short enough for a desktop driver's
//! watchdog), with the robots' state left in a device buffer between
//! chunks; at the end copy the per-group fitness sums to a readback buffer.
//! One submit and one wait per pass. Buffers and pipelines live as long as
//! the evaluator and grow only when a batch needs more.

use super::batch::{BatchBuffers, BatchShape, Capacity};
use super::buffers::{network_bytes, robot_state_bytes, Chunk, GroupSpec, CANARY_LOOPS, CUT_SHORT};
use super::kernel::Kernel;
use super::layouts::{swarm_phases, Phase, ThreadLayout, CPU_DRIVE_GROUPS_ROBOTS};
use super::shaders::trial_source;
use super::{GpuContext, MAX_NARROW_ROBOTS, WORKGROUP};
use crate::error::{Error, Result};
use crate::evaluator::{check_fitness, Evaluator, RecordedStep, Recording, StepRecord, StepSink};
use crate::model::params::MEASURE_FLOCK_CLUSTER;
use crate::model::{motion, Genotype, Group, Model, Network, TrialKey};

/// Robot-steps one dispatch may run: ~1 ms on a large discrete GPU, well
/// under a second on lavapipe, so no watchdog fires.
pub const ROBOT_STEPS_PER_DISPATCH: u64 = 1 << 24;

/// Loop iterations one invocation may run in a dispatch. llvmpipe
/// (lavapipe) counts the back-edges of every loop an invocation takes
/// against one limit of 65535 and silently ends its loops past it, so
/// longer dispatches give wrong results there with no error. Half of it.
pub const LOOPS_PER_DISPATCH: u64 = 1 << 15;

/// How the kernel is built; the default is what runs fastest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GpuOptions {
    /// None: chosen from the adapter.
    pub layout: Option<ThreadLayout>,
    /// Compile with wgpu's runtime checks (index clamping, loop bounds), for
    /// debugging; the results are the same, only slower.
    pub checked: bool,
    /// Steps per dispatch instead of what the loop budget allows
    /// (`LOOPS_PER_DISPATCH`): to measure a dispatch's cost
    /// (`--gpu-steps-per-dispatch`) and to test the check that catches a
    /// dispatch cut short.
    pub steps_per_dispatch: Option<u32>,
}

pub struct GpuEvaluator {
    ctx: GpuContext,
    model: Model,
    kernel: Kernel,
    layout: ThreadLayout,
    /// One per entry point the layout runs, by name.
    pipelines: Vec<(&'static str, wgpu::ComputePipeline)>,
    /// The swarm layout's phases of a step (none for the others).
    phases: Vec<Phase>,
    batch: Option<BatchBuffers>,
    pass_limit: Option<u64>,
    steps_per_dispatch: Option<u32>,
    /// The most bytes of step records the device holds at once while
    /// recording (`RECORD_SEGMENT_BYTES`).
    record_segment_bytes: u64,
}

/// Where a pass hands on its steps: every step's records to `sink`, and
/// with `potentials` the networks' potentials beside them.
struct Tap<'s, 'f> {
    sink: &'s mut StepSink<'f>,
    potentials: bool,
}

/// The chunks a segment of a pass runs, and the steps they cover.
struct Segment {
    chunks: u32,
    steps: u32,
}

/// What a segment copies back: the fitness sums and steps done of
/// `groups`, after the last segment the robots' moves (bytes, where the
/// batch keeps them), and the segment's records (how many) when recording.
struct Readback {
    groups: u64,
    moves: Option<u64>,
    records: Option<u64>,
}

impl Readback {
    fn encode(&self, encoder: &mut wgpu::CommandEncoder, batch: &BatchBuffers) {
        let groups = self.groups;
        let copy = |encoder: &mut wgpu::CommandEncoder, from, to| {
            encoder.copy_buffer_to_buffer(from, 0, &batch.fitness_readback, to, groups * 4)
        };
        copy(encoder, &batch.fitness_sums, 0);
        copy(encoder, &batch.steps_done, groups * 4);
        if let (Some(to), Some(swarm), Some(bytes)) =
            (&batch.moves_readback, &batch.swarm, self.moves)
        {
            encoder.copy_buffer_to_buffer(&swarm.rows, 0, to, 0, bytes);
        }
        if let Some(records) = self.records {
            let bytes = records * size_of::<StepRecord>() as u64;
            encoder.copy_buffer_to_buffer(&batch.records, 0, &batch.records_readback, 0, bytes);
        }
    }
}

/// How one pass lays its groups out on the device.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DispatchPlan {
    pub groups_per_workgroup: u32,
    pub workgroups_x: u32,
    pub workgroups_y: u32,
    pub steps_per_chunk: u32,
    pub chunks: u32,
}

impl DispatchPlan {
    /// The plan with a dispatch a step, `steps` chunks.
    fn one_step_chunks(self, steps: u32) -> DispatchPlan {
        DispatchPlan {
            steps_per_chunk: 1,
            chunks: steps,
            ..self
        }
    }
}

impl GpuEvaluator {
    pub fn new(ctx: GpuContext, model: Model) -> Result<GpuEvaluator> {
        GpuEvaluator::with_options(ctx, model, GpuOptions::default())
    }

    pub fn with_options(
        ctx: GpuContext,
        model: Model,
        options: GpuOptions,
    ) -> Result<GpuEvaluator> {
        let drives = model.drives();
        let layout = options
            .layout
            .unwrap_or_else(|| ThreadLayout::for_adapter(&ctx, model.params.robots, drives));
        let cpu_like = ctx.adapter.get_info().device_type == wgpu::DeviceType::Cpu;
        if drives
            && cpu_like
            && layout == ThreadLayout::Groups
            && model.params.robots > CPU_DRIVE_GROUPS_ROBOTS
        {
            eprintln!(
                "gpu-align: warning: compiling the groups layout's drive kernel for N = {} on this CPU adapter takes long \
                 (on lavapipe 42 s at N = 16, over 2 minutes at 32); --gpu-layout swarm compiles in seconds",
                model.params.robots
            );
        }
        if drives && !matches!(layout, ThreadLayout::Groups | ThreadLayout::Swarm) {
            return Err(Error::DoesNotFit(format!(
                "the {} layout does not run arena.motion = drive (use --gpu-layout groups, up to {MAX_NARROW_ROBOTS} robots, or swarm)",
                layout.name()
            )));
        }
        let folds = model.config.fitness.pairs == crate::config::FitnessPairs::Mean
            || model.config.fitness.measure == crate::config::FitnessMeasure::Order;
        if layout == ThreadLayout::Swarm
            && folds
            && cpu_like
            && model.params.robots as u64 > LOOPS_PER_DISPATCH
        {
            return Err(Error::DoesNotFit(format!(
                "the swarm layout folds the {} robots' shares of the fitness term in one invocation, \
                 past the {LOOPS_PER_DISPATCH} loop turns this CPU adapter runs (use fitness.pairs max or \
                 earshot, or --backend cpu)",
                model.params.robots
            )));
        }
        let kernel = Kernel::new(&ctx, &model, layout, options.checked)?;
        let source = trial_source(&model, layout);
        let pipelines = layout
            .entries(&model)
            .into_iter()
            .map(|entry| Ok((entry, kernel.pipeline(&ctx, &source, entry, &[])?)))
            .collect::<Result<Vec<_>>>()?;
        let phases = if layout == ThreadLayout::Swarm {
            swarm_phases(&model)
        } else {
            vec![]
        };
        Ok(GpuEvaluator {
            ctx,
            model,
            kernel,
            layout,
            pipelines,
            phases,
            batch: None,
            pass_limit: None,
            steps_per_dispatch: options.steps_per_dispatch,
            record_segment_bytes: RECORD_SEGMENT_BYTES,
        })
    }

    pub fn thread_layout(&self) -> ThreadLayout {
        self.layout
    }

    /// Caps the groups of one pass below what the adapter allows, so a test
    /// can see a batch split into passes.
    pub fn limit_groups_per_pass(&mut self, groups: u64) {
        self.pass_limit = Some(groups.max(1));
    }

    /// Caps the step records the device holds at once below
    /// `RECORD_SEGMENT_BYTES`, so a test can see a trace streamed in
    /// segments (at least one chunk of steps each).
    pub fn limit_record_segment(&mut self, bytes: u64) {
        self.record_segment_bytes = bytes;
    }

    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// The most groups one pass holds within the adapter's limits.
    pub fn max_groups_per_pass(&self) -> u64 {
        let limits = self.ctx.limits();
        let binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let n = self.model.params.robots as u64;
        let per_workgroup = self.layout.groups_per_workgroup(self.model.params.robots) as u64;
        let dim = limits.max_compute_workgroups_per_dimension as u64;
        // The swarm layout's groups run along y, its rows and signals are
        // 8 bytes a robot, and under drive its places 16 and its cells
        // (shaders/swarm_drive.wgsl) 4 a bucket and 4 a robot.
        let (grid, row_bytes) = match self.layout {
            ThreadLayout::Swarm => (dim, 8),
            _ => (per_workgroup * dim * dim, 0),
        };
        let (place_bytes, cell_bytes) = match self.cell_buckets() {
            Some(b) => (16 * n, 4 * (b + 1 + n)),
            None => (0, 0),
        };
        // Under flock-cluster, each robot's label and component size.
        let cluster_bytes = if self.clusters() { 8 * n } else { 0 };
        [
            binding / (n * robot_state_bytes(self.model.shape)),
            binding / size_of::<GroupSpec>() as u64,
            binding / (n * row_bytes).max(1),
            binding / place_bytes.max(1),
            binding / cell_bytes.max(1),
            binding / cluster_bytes.max(1),
            grid,
            self.pass_limit.unwrap_or(u64::MAX),
        ]
        .into_iter()
        .min()
        .unwrap()
    }

    /// The neighbour cells' buckets of a group, where the swarm layout
    /// drives (SPEC §10).
    fn cell_buckets(&self) -> Option<u64> {
        (self.layout == ThreadLayout::Swarm && self.model.drives())
            .then(|| crate::model::motion::buckets(self.model.params.robots) as u64)
    }

    /// Whether the swarm layout finds C on the device (`flock-cluster`,
    /// shaders/swarm_drive.wgsl `largest_cluster`).
    fn clusters(&self) -> bool {
        self.cell_buckets().is_some() && self.model.params.fitness_measure == MEASURE_FLOCK_CLUSTER
    }

    fn pipeline(&self, entry: &str) -> &wgpu::ComputePipeline {
        let found = self.pipelines.iter().find(|(name, _)| *name == entry);
        &found.unwrap_or_else(|| panic!("no pipeline {entry}")).1
    }

    /// The dispatch grid and step chunks for `groups` groups.
    pub fn dispatch_plan(&self, groups: u64) -> DispatchPlan {
        let n = self.model.params.robots;
        let steps = self.model.steps();
        if self.layout == ThreadLayout::Swarm {
            // Robots along x, groups along y, a chunk per step.
            return DispatchPlan {
                groups_per_workgroup: 1,
                workgroups_x: n.div_ceil(WORKGROUP),
                workgroups_y: groups as u32,
                steps_per_chunk: 1,
                chunks: steps,
            };
        }
        let per_workgroup = self.layout.groups_per_workgroup(n);
        let workgroups = groups.div_ceil(per_workgroup as u64);
        let dim = self.ctx.limits().max_compute_workgroups_per_dimension as u64;
        let x = workgroups.min(dim);
        let budget = (ROBOT_STEPS_PER_DISPATCH / (groups * n as u64))
            .min(LOOPS_PER_DISPATCH / self.layout.loops_per_step(&self.model, self.kernel.checked));
        let per_chunk = self
            .steps_per_dispatch
            .map_or(budget, u64::from)
            .clamp(1, steps as u64) as u32;
        DispatchPlan {
            groups_per_workgroup: per_workgroup,
            workgroups_x: x as u32,
            workgroups_y: workgroups.div_ceil(x) as u32,
            steps_per_chunk: per_chunk,
            chunks: steps.div_ceil(per_chunk),
        }
    }

    fn chunk_stride(&self) -> u64 {
        let align = self.ctx.limits().min_uniform_buffer_offset_alignment as u64;
        (size_of::<Chunk>() as u64).div_ceil(align) * align
    }

    fn ensure_buffers(&mut self, needed: Capacity) -> Result<()> {
        let old = self.batch.as_ref().map(|b| b.capacity);
        if old.is_some_and(|c| c.holds(&needed)) {
            return Ok(());
        }
        let shape = BatchShape {
            capacity: old.map_or(needed, |c| c.max(&needed)),
            robots: self.model.params.robots as u64,
            network_bytes: network_bytes(self.model.shape),
            robot_bytes: robot_state_bytes(self.model.shape),
            chunk_stride: self.chunk_stride(),
            swarm: self.layout == ThreadLayout::Swarm,
            cell_buckets: self.cell_buckets(),
            flock: self.model.params.travels(),
            clusters: self.clusters(),
        };
        // The old buffers go before the new ones are allocated.
        self.batch = None;
        self.batch = Some(BatchBuffers::allocate(&self.ctx, &self.kernel, &shape)?);
        Ok(())
    }

    /// Runs whole trials of `part`, F_e per group. With a `tap`, every
    /// step's records (the groups' robots, group-major) are handed to its
    /// sink in step order, a segment of chunks at a time: the device holds
    /// one segment's records, at most `RECORD_SEGMENT_BYTES` where a chunk
    /// fits. Where the tap asks for potentials, a dispatch runs one step and
    /// the robots' states are copied out after each.
    fn run_pass(
        &mut self,
        networks: &[Network],
        part: &[Group],
        mut tap: Option<Tap<'_, '_>>,
    ) -> Result<Vec<f32>> {
        let recording = tap.is_some();
        let potentials = tap.as_ref().is_some_and(|t| t.potentials);
        let groups = part.len() as u64;
        let mut layout = self.dispatch_plan(groups);
        let steps = self.model.steps();
        if potentials {
            layout = layout.one_step_chunks(steps);
        }
        let step_records = groups * self.model.params.robots as u64;
        let segment = self.segment(&layout, step_records, recording, potentials);
        let held = |on: bool| match on {
            true => segment.steps as u64 * step_records,
            false => 0,
        };
        self.ensure_buffers(Capacity {
            groups,
            networks: networks.len() as u64,
            chunks: layout.chunks as u64,
            records: held(recording).max(1),
            states: held(potentials),
        })?;
        let specs: Vec<GroupSpec> = part
            .iter()
            .map(|g| GroupSpec {
                genotype: g.genotype,
                key: g.key,
            })
            .collect();
        let chunk_bytes = self.chunk_bytes(&layout, groups, &segment, recording);
        let batch = self.batch.as_ref().expect("ensured above");
        let mut sums = vec![];
        for first_chunk in (0..layout.chunks).step_by(segment.chunks as usize) {
            let end_chunk = (first_chunk + segment.chunks).min(layout.chunks);
            let first_step = first_chunk * layout.steps_per_chunk;
            let end_step = (end_chunk * layout.steps_per_chunk).min(steps);
            let recorded = (end_step - first_step) as u64 * step_records;
            self.ctx.checked("running the trial kernel", || {
                let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
                if first_chunk == 0 {
                    self.upload(&mut encoder, batch, networks, &specs, &chunk_bytes, groups);
                }
                match (&batch.states_readback, potentials) {
                    (Some(states), true) => {
                        let bytes = step_records * robot_state_bytes(self.model.shape);
                        for c in first_chunk..end_chunk {
                            self.encode_chunks(&mut encoder, batch, &layout, c..c + 1);
                            let at = (c - first_chunk) as u64 * bytes;
                            encoder.copy_buffer_to_buffer(&batch.robots, 0, states, at, bytes);
                        }
                    }
                    _ => self.encode_chunks(&mut encoder, batch, &layout, first_chunk..end_chunk),
                }
                let last = end_step == steps;
                let readback = Readback {
                    groups,
                    moves: last.then_some(step_records * 8),
                    records: recording.then_some(recorded),
                };
                readback.encode(&mut encoder, batch);
                self.ctx.queue.submit([encoder.finish()]);
            })?;
            let bytes = self.ctx.read(&batch.fitness_readback, groups * 8)?;
            let (s, done) = bytes.split_at(groups as usize * 4);
            self.check_steps_done(&bytemuck::pod_collect_to_vec(done), end_step, &layout)?;
            if let Some(tap) = tap.as_mut() {
                let steps = first_step..end_step;
                self.hand_on(batch, steps, step_records, potentials, &mut *tap.sink)?;
            }
            sums = bytemuck::pod_collect_to_vec::<u8, f32>(s);
        }
        let moves = match &batch.moves_readback {
            Some(buffer) => {
                let bytes = self.ctx.read(buffer, step_records * 8)?;
                Some(bytemuck::pod_collect_to_vec(&bytes))
            }
            None => None,
        };
        Ok(self.finish_fitness(sums, moves))
    }

    /// A segment's steps, read back, handed to `sink` in step order: each
    /// step's `step_records` records and, with `potentials`, the first
    /// I + H + O words of each robot's state.
    fn hand_on(
        &self,
        batch: &BatchBuffers,
        steps: std::ops::Range<u32>,
        step_records: u64,
        potentials: bool,
        sink: &mut StepSink,
    ) -> Result<()> {
        let recorded = steps.len() as u64 * step_records;
        let bytes = recorded * size_of::<StepRecord>() as u64;
        let records: Vec<StepRecord> =
            bytemuck::pod_collect_to_vec(&self.ctx.read(&batch.records_readback, bytes)?);
        let state_bytes = robot_state_bytes(self.model.shape);
        let states: Vec<f32> = match (&batch.states_readback, potentials) {
            (Some(states), true) => {
                bytemuck::pod_collect_to_vec(&self.ctx.read(states, recorded * state_bytes)?)
            }
            _ => vec![],
        };
        let (words, neurons) = (state_bytes as usize / 4, self.model.shape.neurons());
        let step_words = step_records as usize * words;
        let mut step_potentials = vec![];
        for (i, (t, step)) in steps.zip(records.chunks(step_records as usize)).enumerate() {
            if let Some(step_states) = states.get(i * step_words..(i + 1) * step_words) {
                step_potentials.clear();
                let robots = step_states.chunks(words);
                step_potentials.extend(robots.flat_map(|robot| &robot[..neurons]));
            }
            let step = RecordedStep {
                records: step,
                potentials: &step_potentials,
            };
            sink(t, step)?;
        }
        Ok(())
    }

    /// How many chunks a segment of a pass runs: all of them, or (when
    /// recording) as many as `record_segment_bytes` holds the records, and
    /// with `potentials` the robot states, of.
    fn segment(
        &self,
        layout: &DispatchPlan,
        step_records: u64,
        recording: bool,
        potentials: bool,
    ) -> Segment {
        let steps = self.model.steps();
        let per_record = size_of::<StepRecord>() as u64
            + if potentials {
                robot_state_bytes(self.model.shape)
            } else {
                0
            };
        let chunk_bytes = layout.steps_per_chunk as u64 * step_records * per_record;
        let chunks = match recording {
            true => (self.record_segment_bytes / chunk_bytes).clamp(1, layout.chunks as u64) as u32,
            false => layout.chunks,
        };
        Segment {
            chunks,
            steps: (chunks * layout.steps_per_chunk).min(steps),
        }
    }

    /// Every chunk of a pass, each at its aligned offset of the uniform buffer.
    fn chunk_bytes(
        &self,
        layout: &DispatchPlan,
        groups: u64,
        segment: &Segment,
        recording: bool,
    ) -> Vec<u8> {
        let (stride, steps) = (self.chunk_stride(), self.model.steps());
        let mut bytes = vec![0u8; (layout.chunks as u64 * stride) as usize];
        for c in 0..layout.chunks {
            let first = c * layout.steps_per_chunk;
            let chunk = Chunk {
                first_step: first,
                step_count: layout.steps_per_chunk.min(steps - first),
                groups: groups as u32,
                groups_per_workgroup: layout.groups_per_workgroup,
                workgroups_x: layout.workgroups_x,
                record: recording as u32,
                record_first: c / segment.chunks * segment.steps,
                canary: CANARY_LOOPS,
                steps,
            };
            let at = (c as u64 * stride) as usize;
            bytes[at..at + size_of::<Chunk>()].copy_from_slice(bytemuck::bytes_of(&chunk));
        }
        bytes
    }

    /// A pass's inputs, and its counters cleared, before its first segment.
    fn upload(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        batch: &BatchBuffers,
        networks: &[Network],
        specs: &[GroupSpec],
        chunk_bytes: &[u8],
        groups: u64,
    ) {
        let queue = &self.ctx.queue;
        let words: Vec<f32> = networks.iter().flat_map(Network::words).collect();
        queue.write_buffer(&batch.networks, 0, bytemuck::cast_slice(&words));
        queue.write_buffer(&batch.groups, 0, bytemuck::cast_slice(specs));
        queue.write_buffer(&batch.chunks, 0, chunk_bytes);
        encoder.clear_buffer(&batch.steps_done, 0, Some(groups * 4));
        if let Some(swarm) = &batch.swarm {
            encoder.clear_buffer(&batch.fitness_sums, 0, Some(groups * 4));
            encoder.clear_buffer(&swarm.spreads, 0, Some(groups * 4));
        }
        if let Some(cells) = &batch.cells {
            encoder.clear_buffer(&cells.counts, 0, None);
        }
    }

    /// The dispatches of `chunks`, each with its chunk's uniform offset.
    fn encode_chunks(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        batch: &BatchBuffers,
        layout: &DispatchPlan,
        chunks: std::ops::Range<u32>,
    ) {
        let stride = self.chunk_stride();
        let mut pass = encoder.begin_compute_pass(&Default::default());
        for c in chunks {
            pass.set_bind_group(0, &batch.bind_group, &[(c as u64 * stride) as u32]);
            if self.layout == ThreadLayout::Swarm {
                self.dispatch_step(&mut pass, layout, c);
            } else {
                pass.set_pipeline(&self.pipelines[0].1);
                pass.dispatch_workgroups(layout.workgroups_x, layout.workgroups_y, 1);
            }
        }
    }

    /// F_e of each group from what the pass read back: the sums of its
    /// second-half terms, and under flock on the swarm layout each robot's
    /// move over the second half, folded here in robot order for Φ. (Under
    /// `flock` the narrow kernel leaves F_e itself: Φ is known at the end
    /// only.)
    fn finish_fitness(&self, sums: Vec<f32>, moves: Option<Vec<[f32; 2]>>) -> Vec<f32> {
        let (params, steps) = (&self.model.params, self.model.steps());
        if let Some(moves) = moves {
            let n = params.robots as usize;
            return sums
                .iter()
                .zip(moves.chunks(n))
                .map(|(&term_sum, group)| {
                    let travel =
                        motion::travel_of_moves(params, steps, group.iter().map(|m| (m[0], m[1])));
                    motion::flock(travel, term_sum, motion::fitness_terms(params, steps))
                })
                .collect();
        }
        if params.travels() {
            return sums;
        }
        let half = (steps / 2) as f32;
        sums.iter().map(|s| s / half).collect()
    }

    /// An error unless every group ran its steps up to `end`: a dispatch
    /// the driver cut short gives no fitness and no records.
    fn check_steps_done(&self, done: &[u32], end: u32, layout: &DispatchPlan) -> Result<()> {
        let Some(g) = done.iter().position(|&d| d != end) else {
            return Ok(());
        };
        let cut = if done[g] & CUT_SHORT != 0 {
            ", and loops of its invocations ended early"
        } else {
            ""
        };
        let of = if end == self.model.steps() {
            format!("of its {end} steps")
        } else {
            format!("of its first {end} steps")
        };
        Err(Error::Gpu(format!(
            "group {g} of {} ran {} {of}{cut}, on {} in dispatches of {} steps \
             (a driver limit on loop iterations?); no fitness is returned",
            done.len(),
            done[g] & !CUT_SHORT,
            self.ctx.describe(),
            layout.steps_per_chunk
        )))
    }
}

/// The most bytes of step records the device holds at once while
/// recording: a trace of any length streams through them.
pub const RECORD_SEGMENT_BYTES: u64 = 64 << 20;

impl GpuEvaluator {
    /// The swarm layout's step `t`: the phases of `swarm_phases` that run then.
    fn dispatch_step(&self, pass: &mut wgpu::ComputePass, layout: &DispatchPlan, t: u32) {
        let steps = self.model.steps();
        for phase in self.phases.iter().filter(|p| p.when.at(t, steps)) {
            let (x, y, z) =
                phase
                    .grid
                    .workgroups(&self.model, layout.workgroups_x, layout.workgroups_y);
            pass.set_pipeline(self.pipeline(phase.entry));
            pass.dispatch_workgroups(x, y, z);
        }
    }
}

impl Evaluator for GpuEvaluator {
    fn describe(&self) -> String {
        let layout = match self.layout {
            ThreadLayout::Robots => "a thread per robot",
            ThreadLayout::Groups => "a thread per group",
            ThreadLayout::Workgroup => "a workgroup per group",
            ThreadLayout::Swarm => "a thread per robot, a dispatch per phase",
        };
        let checks = if self.kernel.checked { ", checked" } else { "" };
        let exact = if self.ctx.exact {
            ", exact (bit for bit the CPU path)"
        } else {
            ", fused (multiply-adds as the driver compiles them)"
        };
        format!("gpu, {}, {layout}{checks}{exact}", self.ctx.describe())
    }

    fn backend(&self) -> &'static str {
        if self.ctx.exact {
            "gpu"
        } else {
            "gpu-fused"
        }
    }

    fn exact(&self) -> bool {
        self.ctx.exact
    }

    fn model(&self) -> &Model {
        &self.model
    }

    fn evaluate(&mut self, genotypes: &[Genotype], groups: &[Group]) -> Result<Vec<f32>> {
        let networks = self.model.decode_all(genotypes, groups)?;
        if groups.is_empty() {
            return Ok(Vec::new());
        }
        let limits = self.ctx.limits();
        let bytes = networks.len() as u64 * network_bytes(self.model.shape);
        if bytes
            > limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size)
        {
            return Err(Error::DoesNotFit(format!(
                "{} genotypes take {bytes} bytes; the adapter binds at most {} (evaluate fewer at a time)",
                networks.len(),
                limits.max_storage_buffer_binding_size
            )));
        }
        let per_pass = self.max_groups_per_pass() as usize;
        let mut fitness = Vec::with_capacity(groups.len());
        for part in groups.chunks(per_pass) {
            fitness.extend(self.run_pass(&networks, part, None)?);
        }
        check_fitness(fitness, &self.describe())
    }

    fn record_steps(
        &mut self,
        genotype: &Genotype,
        key: TrialKey,
        recording: Recording,
        each: &mut StepSink,
    ) -> Result<Option<f32>> {
        let network = self.model.decode(genotype)?;
        let group = Group { genotype: 0, key };
        let tap = Tap {
            sink: each,
            potentials: recording.potentials,
        };
        let fitness = self.run_pass(&[network], &[group], Some(tap))?;
        match recording.fitness {
            true => Ok(Some(check_fitness(fitness, &self.describe())?[0])),
            false => Ok(None),
        }
    }
}
