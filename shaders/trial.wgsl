// SPEC §5: steps of every group, one invocation per robot, the state kept
// in this buffer between dispatches. Twin: src/cpu/trial.rs.

// Mirrors `gpu_align::gpu::buffers::RobotState`.
struct Robot {
    inter: array<f32, 7>,
    output: array<f32, 5>,
    heading: f32,
    // Bit 0: emits at the next step; bits 1–3 its message; bits 4–6 the latched message input.
    flags: u32,
}

// Mirrors `gpu_align::gpu::buffers::GroupSpec`.
struct Group {
    genotype: u32,
    key: TrialKey,
}

// Mirrors `gpu_align::gpu::buffers::Chunk`: which steps this dispatch runs.
struct Chunk {
    first_step: u32,
    step_count: u32,
    groups: u32,
    groups_per_workgroup: u32,
    workgroups_x: u32,
    // 1: write a StepRecord of every robot and step (for traces).
    record: u32,
}

// Mirrors `gpu_align::evaluator::StepRecord`.
struct StepRecord {
    heading: f32,
    command: f32,
    sensors: u32,
    flags: u32,
    senders: u32,
}

@group(0) @binding(4) var<storage, read> groups: array<Group>;
@group(0) @binding(5) var<storage, read_write> robots: array<Robot>;
@group(0) @binding(6) var<storage, read_write> fitness_sums: array<f32>;
@group(0) @binding(7) var<uniform> chunk: Chunk;
@group(0) @binding(8) var<storage, read_write> records: array<StepRecord>;

@compute @workgroup_size(WORKGROUP)
fn run_steps(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let n = params.robots;
    let member = li / n;
    let r = li % n;
    let base = member * n;
    let group = (wg.x + wg.y * chunk.workgroups_x) * chunk.groups_per_workgroup + member;
    // Idle invocations (the workgroup's remainder, or past the last group)
    // still meet every barrier but do no work.
    let working = member < chunk.groups_per_workgroup && group < chunk.groups;
    let g = min(group, chunk.groups - 1u);
    let spec = groups[g];
    let index = g * n + r;

    var robot: Robot;
    var fitness_sum = 0.0;
    if (chunk.first_step == 0u) {
        robot.heading = TAU * unit(robot_draw(spec.key, INIT_STEP, r).x);
    } else {
        robot = robots[index];
        fitness_sum = fitness_sums[g];
    }

    let half = params.steps / 2u;
    for (var t = chunk.first_step; t < chunk.first_step + chunk.step_count; t++) {
        // 1. Emission decided last step; the slot is drawn afresh.
        let draw = robot_draw(spec.key, t, r);
        if (working) {
            signals[li] = Signal(robot.flags & 1u, (robot.flags >> 1u) & 7u, slot(draw.y));
        }
        workgroupBarrier();
        if (working) {
            // 2–4. Channel, network, wheels.
            let sent = robot.flags & 15u;
            let heard = receive(base, r, spec.key, t, robot.heading, (robot.flags >> 4u) & 7u);
            let d = ctrnn_update(spec.genotype, &robot, heard.x, heard.y);
            robot.heading = turn(robot.heading, d.command, draw.x);
            robot.flags = d.emitting | (d.message << 1u) | (heard.y << 4u);
            headings[li] = robot.heading;
            if (chunk.record != 0u) {
                records[(t * chunk.groups + g) * n + r] = StepRecord(robot.heading, d.command, heard.x, sent | (heard.y << 4u), heard.z);
            }
        }
        workgroupBarrier();
        // 5. Fitness on θ(t + 1), second half only.
        if (working && r == 0u && t >= half) {
            fitness_sum += alignment_term(base);
        }
    }

    if (working) {
        robots[index] = robot;
        if (r == 0u) {
            fitness_sums[g] = fitness_sum;
        }
    }
}
