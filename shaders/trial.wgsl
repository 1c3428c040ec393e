// SPEC §5: steps of every group, the state kept in the robots buffer
// between dispatches. Two thread layouts of the same steps: one invocation
// per robot (`run_robots`, the group's robots exchange signals through
// workgroup memory) and one invocation per group (`run_groups`, the whole
// group in one invocation's registers, no barriers). Twin: src/cpu/trial.rs.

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

@group(0) @binding(1) var<storage, read> groups: array<Group>;
@group(0) @binding(2) var<storage, read_write> robots: array<Robot>;
@group(0) @binding(3) var<storage, read_write> fitness_sums: array<f32>;
@group(0) @binding(4) var<uniform> chunk: Chunk;
@group(0) @binding(5) var<storage, read_write> records: array<StepRecord>;

// The group `member` of workgroup `wg` works on.
fn group_index(wg: vec3<u32>, member: u32) -> u32 {
    return (wg.x + wg.y * chunk.workgroups_x) * chunk.groups_per_workgroup + member;
}

// SPEC §5 step 1: a robot's state at t = 0.
fn start(key: TrialKey, r: u32) -> Robot {
    var robot: Robot;
    robot.heading = TAU * unit(robot_draw(key, INIT_STEP, r).x);
    return robot;
}

// SPEC §5 step 2 at t: what a robot sends, decided at the step before.
fn signal_of(robot: Robot, slot_draw: u32) -> Signal {
    return Signal(robot.flags & 1u, (robot.flags >> 1u) & 7u, slot(slot_draw));
}

// SPEC §5 steps 2–4 of robot r: channel, network, wheels. Returns the
// step's record (written only for traces).
fn step_robot(net: ptr<function, Network>, robot: ptr<function, Robot>, signals: ptr<function, array<Signal, ROBOTS>>, r: u32, key: TrialKey, t: u32, motor_draw: u32) -> StepRecord {
    let sent = (*robot).flags & 15u;
    let heard = receive(signals, r, key, t, (*robot).heading, ((*robot).flags >> 4u) & 7u);
    let d = ctrnn_update(net, robot, heard.x, heard.y);
    (*robot).heading = turn((*robot).heading, d.command, motor_draw);
    (*robot).flags = d.emitting | (d.message << 1u) | (heard.y << 4u);
    return StepRecord((*robot).heading, d.command, heard.x, sent | (heard.y << 4u), heard.z);
}

fn record_step(t: u32, g: u32, r: u32, record: StepRecord) {
    records[(t * chunk.groups + g) * ROBOTS + r] = record;
}

// One invocation per robot; a workgroup holds ⌊WORKGROUP / N⌋ whole groups.
var<workgroup> shared_signals: array<Signal, WORKGROUP>;
var<workgroup> shared_headings: array<f32, WORKGROUP>;

@compute @workgroup_size(WORKGROUP)
fn run_robots(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let member = li / ROBOTS;
    let r = li % ROBOTS;
    let base = member * ROBOTS;
    let group = group_index(wg, member);
    // Idle invocations (the workgroup's remainder, or past the last group)
    // still meet every barrier but do no work.
    let working = member < chunk.groups_per_workgroup && group < chunk.groups;
    let g = min(group, chunk.groups - 1u);
    let spec = groups[g];
    var net = networks[spec.genotype];
    let index = g * ROBOTS + r;

    var robot: Robot;
    var fitness_sum = 0.0;
    if (chunk.first_step == 0u) {
        robot = start(spec.key, r);
    } else {
        robot = robots[index];
        fitness_sum = fitness_sums[g];
    }

    let half = PARAMS.steps / 2u;
    for (var t = chunk.first_step; t < chunk.first_step + chunk.step_count; t++) {
        let draw = robot_draw(spec.key, t, r);
        if (working) {
            shared_signals[li] = signal_of(robot, draw.y);
        }
        workgroupBarrier();
        if (working) {
            var signals: array<Signal, ROBOTS>;
            for (var s = 0u; s < ROBOTS; s++) {
                signals[s] = shared_signals[base + s];
            }
            let record = step_robot(&net, &robot, &signals, r, spec.key, t, draw.x);
            shared_headings[li] = robot.heading;
            if (chunk.record != 0u) {
                record_step(t, g, r, record);
            }
        }
        workgroupBarrier();
        // SPEC §5 step 5: fitness on θ(t + 1), second half only.
        if (working && r == 0u && t >= half) {
            var headings: array<f32, ROBOTS>;
            for (var s = 0u; s < ROBOTS; s++) {
                headings[s] = shared_headings[base + s];
            }
            fitness_sum += alignment_term(&headings);
        }
    }

    if (working) {
        robots[index] = robot;
        if (r == 0u) {
            fitness_sums[g] = fitness_sum;
        }
    }
}

// One invocation per group, its robots stepped in turn.
@compute @workgroup_size(WORKGROUP)
fn run_groups(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let g = group_index(wg, li);
    if (g >= chunk.groups) {
        return;
    }
    let spec = groups[g];
    var net = networks[spec.genotype];
    var group: array<Robot, ROBOTS>;
    var fitness_sum = 0.0;
    if (chunk.first_step == 0u) {
        for (var r = 0u; r < ROBOTS; r++) {
            group[r] = start(spec.key, r);
        }
    } else {
        for (var r = 0u; r < ROBOTS; r++) {
            group[r] = robots[g * ROBOTS + r];
        }
        fitness_sum = fitness_sums[g];
    }

    let half = PARAMS.steps / 2u;
    for (var t = chunk.first_step; t < chunk.first_step + chunk.step_count; t++) {
        var signals: array<Signal, ROBOTS>;
        var motor_draws: array<u32, ROBOTS>;
        for (var r = 0u; r < ROBOTS; r++) {
            let draw = robot_draw(spec.key, t, r);
            signals[r] = signal_of(group[r], draw.y);
            motor_draws[r] = draw.x;
        }
        var headings: array<f32, ROBOTS>;
        for (var r = 0u; r < ROBOTS; r++) {
            var robot = group[r];
            let record = step_robot(&net, &robot, &signals, r, spec.key, t, motor_draws[r]);
            group[r] = robot;
            headings[r] = robot.heading;
            if (chunk.record != 0u) {
                record_step(t, g, r, record);
            }
        }
        if (t >= half) {
            fitness_sum += alignment_term(&headings);
        }
    }

    for (var r = 0u; r < ROBOTS; r++) {
        robots[g * ROBOTS + r] = group[r];
    }
    fitness_sums[g] = fitness_sum;
}
