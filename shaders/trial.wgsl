// SPEC §5: what every thread layout of a trial shares. The robots' state
// stays in the robots buffer between dispatches. The layouts' entry points
// are in narrow.wgsl (N ≤ 32: `run_robots`, `run_groups`, `drive_groups`),
// wide.wgsl (`run_workgroup`), swarm.wgsl and swarm_drive.wgsl. Each defines
// `start_centre(r)`, robot r's centre in the layout. Twin: src/cpu/trial.rs.

// Mirrors `gpu_align::gpu::buffers::RobotState`.
// Mirrors `gpu_align::gpu::buffers::robot_state_bytes`.
struct Robot {
    // The I input potentials, where the input neurons have a time constant (unused otherwise).
    input: array<f32, INPUTS>,
    inter: array<f32, INTERS>,
    output: array<f32, OUTPUTS>,
    heading: f32,
    // Bit 0: emits at the next step; bits 1–3 its message; bits 4–6 the latched message input.
    flags: u32,
    // The centre (it changes under drive only, SPEC §10), and where it
    // stood at T/2 (for Φ).
    x: f32,
    y: f32,
    half_x: f32,
    half_y: f32,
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
    // The step whose records go first in `records` (a segment of the trace).
    record_first: u32,
    canary: u32,
    // The trial length T (not a module constant, so one kernel serves every T).
    steps: u32,
}

// Mirrors `gpu_align::evaluator::StepRecord`.
struct StepRecord {
    heading: f32,
    command: f32,
    sensors: u32,
    flags: u32,
    senders: u32,
    x: f32,
    y: f32,
    strength: array<f32, 8>,
    proximity: array<f32, 8>,
    speed: f32,
}

@group(0) @binding(1) var<storage, read> groups: array<Group>;
@group(0) @binding(2) var<storage, read_write> robots: array<Robot>;
@group(0) @binding(3) var<storage, read_write> fitness_sums: array<f32>;
@group(0) @binding(4) var<uniform> chunk: Chunk;
@group(0) @binding(5) var<storage, read_write> records: array<StepRecord>;
// Per group, the steps its invocations ran in this pass (the host checks
// them against T), with CUT_SHORT set if any invocation's loops ended early.
@group(0) @binding(6) var<storage, read_write> steps_done: array<atomic<u32>>;

const CUT_SHORT: u32 = 0x80000000u;

// StepRecord.flags: the step's move was blocked (SPEC §10). Mirrors
// `gpu_align::evaluator::BLOCKED`.
const BLOCKED: u32 = 0x80u;

// The group `member` of workgroup `wg` works on.
fn group_index(wg: vec3<u32>, member: u32) -> u32 {
    return (wg.x + wg.y * chunk.workgroups_x) * chunk.groups_per_workgroup + member;
}

// SPEC §5 step 1: a robot's state at t = 0.
fn start(key: TrialKey, r: u32) -> Robot {
    var robot: Robot;
    robot.heading = TAU * unit(robot_draw(key, INIT_STEP, r).x);
    let at = start_centre(r);
    robot.x = at.x;
    robot.y = at.y;
    return robot;
}

// Robot r of group g as this dispatch finds it: SPEC §5 step 1, or where
// the last dispatch left it.
fn robot_at_dispatch(key: TrialKey, g: u32, r: u32) -> Robot {
    if (chunk.first_step == 0u) {
        return start(key, r);
    }
    return robots[g * ROBOTS + r];
}

// Group g's fitness sum as this dispatch finds it.
fn fitness_at_dispatch(g: u32) -> f32 {
    if (chunk.first_step == 0u) {
        return 0.0;
    }
    return fitness_sums[g];
}

// Leaves robot r of group g for the next dispatch.
fn leave_robot(g: u32, r: u32, robot: Robot) {
    robots[g * ROBOTS + r] = robot;
}

// An invocation of group g ends its dispatch after `done` steps; the
// group's `writer` also leaves the fitness sum (and counts the steps).
fn end_dispatch(g: u32, fitness_sum: f32, done: u32, writer: bool) {
    if (writer) {
        fitness_sums[g] = fitness_sum;
    }
    report_steps(g, done, writer);
}

// SPEC §5 step 2 at t: what a robot sends, decided at the step before.
fn signal_of(robot: Robot, slot_draw: u32) -> Signal {
    return Signal(robot.flags & 1u, (robot.flags >> 1u) & 7u, slot(slot_draw), robot.heading);
}

// The record of a robot that sent `sent`, heard `heard`, saw `seen` and
// decided `d` at step t, as it stands after the step.
fn record_of(robot: Robot, d: Decision, heard: Heard, sent: u32, seen: array<f32, 8>) -> StepRecord {
    return StepRecord(robot.heading, d.command, heard.sensors, sent | (heard.message << 4u), heard.senders, robot.x, robot.y, heard.strength, seen, d.speed);
}

// A robot's flags after its network decided `d` on what it heard: what it
// sends next (bit 0, bits 1–3) and the message it holds (bits 4–6).
fn flags_after(d: Decision, heard: Heard) -> u32 {
    return d.emitting | (d.message << 1u) | (heard.message << 4u);
}

// SPEC §5 steps 3–4 of a robot that heard `heard` from the channel:
// network, wheels. Returns the step's record (written only for traces).
fn act(net: ptr<function, Network>, robot: ptr<function, Robot>, heard: Heard, motor_draw: u32) -> StepRecord {
    let sent = (*robot).flags & 15u;
    let d = ctrnn_update(net, robot, heard, array<f32, 8>());
    (*robot).heading = turn((*robot).heading, d.command, motor_draw);
    (*robot).flags = flags_after(d, heard);
    return record_of(*robot, d, heard, sent, array<f32, 8>());
}

// After a dispatch's steps: `done` steps ran of chunk.step_count. A
// driver that caps the loop iterations of an invocation (llvmpipe: 65535,
// then every loop exits at its next turn, with no error) cuts the step
// loop or, past its last turn, the canary loop, whose `chunk.canary` turns
// the compiler cannot count in advance. The `writer` of the group adds its
// steps; any invocation that ran short flags the group.
fn report_steps(g: u32, done: u32, writer: bool) {
    var turns = 0u;
    for (var i = 0u; i < chunk.canary; i++) {
        turns++;
    }
    if (writer) {
        atomicAdd(&steps_done[g], done);
    }
    if (done != chunk.step_count || turns != chunk.canary) {
        atomicOr(&steps_done[g], CUT_SHORT);
    }
}

fn record_index(t: u32, g: u32, r: u32) -> u32 {
    return ((t - chunk.record_first) * chunk.groups + g) * ROBOTS + r;
}

fn record_step(t: u32, g: u32, r: u32, record: StepRecord) {
    records[record_index(t, g, r)] = record;
}
