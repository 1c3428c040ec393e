// SPEC §5 for groups of any size (the `swarm` layout): one invocation per
// robot over as many workgroups as the group needs, and a dispatch per
// phase of each step, so that the robots of a group meet through device
// memory: `emit` publishes what each robot sends, `act` receives from the
// robot's earshot (device buffers, nearest first), updates the network and
// turns; in the second half `spread_rows` computes each robot's share of
// the fitness term and `add_term` folds them in index order. Workgroup
// x covers robots, y the groups (z: PAIRS_MAX's blocks of columns).
// Under drive swarm_drive.wgsl's phases replace `emit` and `act_swarm`.
// Twin: src/cpu/swarm.rs.

// src/model/geometry.rs's earshot lists: the N + 1 starts, then the
// senders; receiver r's are earshot[N + 1 + k] for k in
// earshot[r]..earshot[r + 1], and what r knows of each is earshot_pairs[k].
@group(0) @binding(7) var<storage, read> earshot: array<u32>;
@group(0) @binding(8) var<storage, read> earshot_pairs: array<Pair>;
// What each robot of each group sends at this step, 2N words a group:
// robot r's packed signal at 2gN + r (bit 0 emits, bits 1–3 the message,
// bits 4–6 the slot: src/cpu/channel.rs `signal`), its heading's bits at
// 2gN + N + r (read by heading messages only).
@group(0) @binding(9) var<storage, read_write> signals: array<u32>;
// Each robot's share of the step's term: its row sum (PAIRS_MEAN) or its
// (sin θ, cos θ) (MEASURE_ORDER); under flock after the last step its
// move over the second half.
@group(0) @binding(10) var<storage, read_write> rows: array<vec2<f32>>;
// Per group, the step's spread under PAIRS_MAX or PAIRS_EARSHOT as f32
// bits: for non-negative floats the bits order as the values, so
// atomicMax takes the largest; under flock, K's count of robots.
@group(0) @binding(11) var<storage, read_write> spreads: array<atomic<u32>>;

// The layout's centres, robot r's at r (SPEC §1, rounded once to f32).
@group(0) @binding(12) var<storage, read> centres: array<vec2<f32>>;

fn start_centre(r: u32) -> vec2<f32> {
    return centres[r];
}

// Columns of one `spread_rows` invocation under PAIRS_MAX.
const COLUMNS: u32 = 4096u;

fn signal_at(g: u32, r: u32) -> Signal {
    let bits = signals[2u * g * ROBOTS + r];
    var heading = 0.0;
    if (PARAMS.message == MESSAGE_HEADING) {
        heading = bitcast<f32>(signals[(2u * g + 1u) * ROBOTS + r]);
    }
    return Signal(bits & 1u, (bits >> 1u) & 7u, bits >> 4u, heading);
}

// SPEC §3 for receiver r of group g: both passes walk r's earshot nearest
// first; pass 2 tests each sender's reach again rather than keeping one
// bit per sender.
fn receive_earshot(g: u32, r: u32, key: TrialKey, t: u32, heading: f32, message_in: u32) -> Heard {
    let first = earshot[r];
    let end = earshot[r + 1u];
    var slots = no_slots();
    for (var k = first; k < end; k++) {
        let s = earshot[ROBOTS + 1u + k];
        let sender = signal_at(g, s);
        if (sender.emitting != 0u && in_reach(earshot_pairs[k], pair_draw(key, t, r, s))) {
            contend(&slots, sender);
        }
    }
    let me = signal_at(g, r);
    var heard = nothing_heard(message_in);
    for (var k = first; k < end; k++) {
        let s = earshot[ROBOTS + 1u + k];
        let sender = signal_at(g, s);
        if (sender.emitting == 0u) {
            continue;
        }
        let c = ranked(s, sender, earshot_pairs[k], k);
        let draw = pair_draw(key, t, r, s);
        if (in_reach(c.pair, draw) && received(me, c, draw, slots.collided)) {
            hear(&heard, c, draw, heading);
        }
    }
    return heard;
}

// SPEC §3: r and c can ever hear each other.
fn in_earshot(r: u32, c: u32) -> bool {
    for (var k = earshot[r]; k < earshot[r + 1u]; k++) {
        if (earshot[ROBOTS + 1u + k] == c) {
            return true;
        }
    }
    return false;
}

// SPEC §5 steps 1–2 at t: each robot's signal.
@compute @workgroup_size(WORKGROUP)
fn emit(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let r = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (r >= ROBOTS || g >= chunk.groups) {
        return;
    }
    let spec = groups[g];
    publish_signal(spec.key, g, r, robot_at_dispatch(spec.key, g, r));
}

// What robot r of group g sends at this step, into `signals`.
fn publish_signal(key: TrialKey, g: u32, r: u32, robot: Robot) {
    let s = signal_of(robot, robot_draw(key, chunk.first_step, r).y);
    signals[2u * g * ROBOTS + r] = s.emitting | (s.message << 1u) | (s.slot << 4u);
    signals[(2u * g + 1u) * ROBOTS + r] = bitcast<u32>(s.heading);
}

// SPEC §5 steps 2–4 at t: channel, network, wheels.
@compute @workgroup_size(WORKGROUP)
fn act_swarm(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let r = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (r >= ROBOTS || g >= chunk.groups) {
        return;
    }
    let spec = groups[g];
    var net = networks[spec.genotype];
    var robot = robot_at_dispatch(spec.key, g, r);
    let t = chunk.first_step;
    let heard = receive_earshot(g, r, spec.key, t, robot.heading, (robot.flags >> 4u) & 7u);
    let record = act(&net, &robot, heard, robot_draw(spec.key, t, r).x);
    if (chunk.record != 0u) {
        record_step(t, g, r, record);
    }
    leave_robot(g, r, robot);
    report_steps(g, 1u, r == 0u);
}

// SPEC §5 step 5, each robot's share: its row of the spread over c > r
// (under PAIRS_MAX the columns of block wg.z), or its sin and cos.
@compute @workgroup_size(WORKGROUP)
fn spread_rows(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let r = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (r >= ROBOTS || g >= chunk.groups) {
        return;
    }
    let base = g * ROBOTS;
    let mine = robots[base + r].heading;
    if (PARAMS.fitness_measure == MEASURE_ORDER) {
        rows[base + r] = sin_cos_twin(mine);
        return;
    }
    if (PARAMS.fitness_pairs == PAIRS_MEAN) {
        var row = 0.0;
        for (var c = r + 1u; c < ROBOTS; c++) {
            row += angular_distance(mine, robots[base + c].heading);
        }
        rows[base + r] = vec2<f32>(row, 0.0);
        return;
    }
    var row = 0.0;
    if (PARAMS.fitness_pairs == PAIRS_EARSHOT) {
        for (var k = earshot[r]; k < earshot[r + 1u]; k++) {
            let c = earshot[ROBOTS + 1u + k];
            if (c > r) {
                row = max(row, angular_distance(mine, robots[base + c].heading));
            }
        }
    } else {
        let end = min(ROBOTS, (wg.z + 1u) * COLUMNS);
        for (var c = max(r + 1u, wg.z * COLUMNS); c < end; c++) {
            row = max(row, angular_distance(mine, robots[base + c].heading));
        }
    }
    atomicMax(&spreads[g], bitcast<u32>(row));
}

// SPEC §5 step 5: the step's term from the shares, in index order, added
// to each group's sum. One invocation per group.
@compute @workgroup_size(WORKGROUP)
fn add_term(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let g = wg.x * WORKGROUP + li;
    if (g >= chunk.groups) {
        return;
    }
    let base = g * ROBOTS;
    var term: f32;
    if (PARAMS.fitness_measure == MEASURE_FLOCK || PARAMS.fitness_measure == MEASURE_FLOCK_CLUSTER) {
        // K(t + 1) from swarm_drive.wgsl's count, or C(t + 1)'s numerator.
        term = f32(atomicExchange(&spreads[g], 0u)) / f32(ROBOTS);
    } else if (PARAMS.fitness_measure == MEASURE_ORDER) {
        var sum = vec2<f32>(0.0, 0.0);
        for (var r = 0u; r < ROBOTS; r++) {
            let sc = rows[base + r];
            sum = vec2<f32>(sum.x + sc.y, sum.y + sc.x);
        }
        term = order_of(sum.x, sum.y);
    } else if (PARAMS.fitness_pairs == PAIRS_MEAN) {
        var spread = 0.0;
        for (var r = 0u; r < ROBOTS; r++) {
            spread += rows[base + r].x;
        }
        term = alignment_of(spread);
    } else {
        term = alignment_of(bitcast<f32>(atomicExchange(&spreads[g], 0u)));
    }
    fitness_sums[g] += term;
}
