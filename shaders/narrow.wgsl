// SPEC §5 for groups of at most 32 robots: a group's candidates fit the
// bits of one u32. Two thread layouts of the same steps: one invocation
// per robot (`run_robots`, the group's robots exchange signals through
// workgroup memory) and one invocation per group (`run_groups`, the whole
// group in one invocation's registers, no barriers). Twin: src/cpu/trial.rs.

// The geometry never changes within a model: `pairs`, receiver r and
// sender s at r·N + s, and `rank_of`, where s stands in r's distance
// ranking (0 = nearest), also at r·N + s. src/gpu/shaders.rs declares
// them after this file: as private copies of constant tables for small
// N (folded into the code), as device memory above.

// SPEC §3: r and c can ever hear each other (for `fitness.pairs = earshot`).
fn in_earshot(r: u32, c: u32) -> bool {
    return (pairs[r * ROBOTS + c].flags & EARSHOT) != 0u;
}

// SPEC §3 for receiver r of a group whose robots send `signals`. Both
// passes run over senders in index order, with constant bounds, so that
// they unroll and `signals` never needs a runtime index.
fn receive(signals: ptr<function, array<Signal, ROBOTS>>, r: u32, key: TrialKey, t: u32, heading: f32, message_in: u32) -> Heard {
    // Pass 1: candidates, and which slots hold one or more than one.
    var candidates = 0u;
    var slots = no_slots();
    for (var s = 0u; s < ROBOTS; s++) {
        if (s == r || (*signals)[s].emitting == 0u) {
            continue;
        }
        if (in_reach(pairs[r * ROBOTS + s], pair_draw(key, t, r, s))) {
            candidates |= 1u << s;
            contend(&slots, (*signals)[s]);
        }
    }

    // Pass 2. The draw is made again rather than kept: registers are
    // scarcer than ALU.
    let me = (*signals)[r];
    var heard = nothing_heard(message_in);
    for (var s = 0u; s < ROBOTS; s++) {
        if ((candidates & (1u << s)) == 0u) {
            continue;
        }
        let i = r * ROBOTS + s;
        let c = ranked(s, (*signals)[s], pairs[i], rank_of[i]);
        let draw = pair_draw(key, t, r, s);
        if (received(me, c, draw, slots.collided)) {
            hear(&heard, c, draw, heading);
        }
    }
    return heard;
}

// SPEC §5 steps 2–4 of robot r: channel, network, wheels.
fn step_robot(net: ptr<function, Network>, robot: ptr<function, Robot>, signals: ptr<function, array<Signal, ROBOTS>>, r: u32, key: TrialKey, t: u32, motor_draw: u32) -> StepRecord {
    let heard = receive(signals, r, key, t, (*robot).heading, ((*robot).flags >> 4u) & 7u);
    return act(net, robot, heard, motor_draw);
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
    var robot = robot_at_dispatch(spec.key, g, r);
    var fitness_sum = fitness_at_dispatch(g);

    let half = chunk.steps / 2u;
    var t = chunk.first_step;
    for (; t < chunk.first_step + chunk.step_count; t++) {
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
        leave_robot(g, r, robot);
        end_dispatch(g, fitness_sum, t - chunk.first_step, r == 0u);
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
    for (var r = 0u; r < ROBOTS; r++) {
        group[r] = robot_at_dispatch(spec.key, g, r);
    }
    var fitness_sum = fitness_at_dispatch(g);

    let half = chunk.steps / 2u;
    var t = chunk.first_step;
    for (; t < chunk.first_step + chunk.step_count; t++) {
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
        leave_robot(g, r, group[r]);
    }
    end_dispatch(g, fitness_sum, t - chunk.first_step, true);
}

// SPEC §10 (robots that drive), one invocation per group: every pair in
// index order, on the centres of the step's start; the network; the
// proposals; the collisions; then the term on θ(t + 1) and p(t + 1).
// Under `measure = flock` the last step leaves F_e itself (Φ times the
// mean K), which the host reads as it is. Twin: src/cpu/trial.rs `step_drive`.
@compute @workgroup_size(WORKGROUP)
fn drive_groups(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let g = group_index(wg, li);
    if (g >= chunk.groups) {
        return;
    }
    let spec = groups[g];
    var net = networks[spec.genotype];
    var group: array<Robot, ROBOTS>;
    for (var r = 0u; r < ROBOTS; r++) {
        group[r] = robot_at_dispatch(spec.key, g, r);
    }
    var fitness_sum = fitness_at_dispatch(g);

    let half = chunk.steps / 2u;
    var t = chunk.first_step;
    for (; t < chunk.first_step + chunk.step_count; t++) {
        var signals: array<Signal, ROBOTS>;
        var motor_draws: array<u32, ROBOTS>;
        var centres: array<vec2<f32>, ROBOTS>;
        for (var r = 0u; r < ROBOTS; r++) {
            let draw = robot_draw(spec.key, t, r);
            signals[r] = signal_of(group[r], draw.y);
            motor_draws[r] = draw.x;
            centres[r] = vec2<f32>(group[r].x, group[r].y);
        }
        var proposals: array<vec2<f32>, ROBOTS>;
        var sent: array<u32, ROBOTS>;
        for (var r = 0u; r < ROBOTS; r++) {
            var robot = group[r];
            let heard = receive_drive(&signals, &centres, r, spec.key, t, robot.heading, (robot.flags >> 4u) & 7u);
            sent[r] = robot.flags & 15u;
            var seen = array<f32, 8>();
            if (PARAMS.proximity_m > 0.0) {
                var gaps = no_bodies();
                for (var k = 0u; k < ROBOTS; k++) {
                    if (k != r) {
                        see_body(&gaps, centres[r], robot.heading, centres[k]);
                    }
                }
                seen = proximity_readings(gaps, spec.key, t, r);
            }
            let d = ctrnn_update(&net, &robot, heard, seen);
            if (chunk.record != 0u) {
                // Where it ends and whether it was blocked follow below.
                record_step(t, g, r, record_of(robot, d, heard, sent[r], seen));
            }
            proposals[r] = drive_robot(&robot, d.command, motor_draws[r], forward_step(d.speed));
            robot.flags = flags_after(d, heard);
            group[r] = robot;
        }
        var headings: array<f32, ROBOTS>;
        for (var i = 0u; i < ROBOTS; i++) {
            var blocked = false;
            for (var j = 0u; j < ROBOTS; j++) {
                if (j != i && blocks(proposals[i], centres[j], proposals[j])) {
                    blocked = true;
                }
            }
            if (!blocked) {
                group[i].x = proposals[i].x;
                group[i].y = proposals[i].y;
            }
            if (t + 1u == half) {
                group[i].half_x = group[i].x;
                group[i].half_y = group[i].y;
            }
            headings[i] = group[i].heading;
            if (chunk.record != 0u) {
                let at = record_index(t, g, i);
                records[at].heading = group[i].heading;
                records[at].flags = sent[i] | (group[i].flags & 0x70u) | select(0u, BLOCKED, blocked);
                records[at].x = group[i].x;
                records[at].y = group[i].y;
            }
        }
        let travels = PARAMS.fitness_measure == MEASURE_FLOCK || PARAMS.fitness_measure == MEASURE_FLOCK_CLUSTER;
        if (t >= half) {
            if (PARAMS.fitness_measure == MEASURE_FLOCK) {
                var count = 0u;
                for (var i = 0u; i < ROBOTS; i++) {
                    var found = false;
                    for (var j = 0u; j < ROBOTS; j++) {
                        if (j != i && distance2(vec2<f32>(group[i].x, group[i].y), vec2<f32>(group[j].x, group[j].y)) < PARAMS.range2_m2) {
                            found = true;
                        }
                    }
                    count += u32(found);
                }
                fitness_sum += f32(count) / f32(ROBOTS);
            } else if (PARAMS.fitness_measure == MEASURE_FLOCK_CLUSTER) {
                if ((t + 1u) % CLUSTER_EVERY == 0u) {
                    fitness_sum += f32(largest_component(&group)) / f32(ROBOTS);
                }
            } else {
                fitness_sum += alignment_term(&headings);
            }
        }
        if (t + 1u == chunk.steps && travels) {
            var dx = 0.0;
            var dy = 0.0;
            for (var i = 0u; i < ROBOTS; i++) {
                dx += group[i].x - group[i].half_x;
                dy += group[i].y - group[i].half_y;
            }
            var terms = half;
            if (PARAMS.fitness_measure == MEASURE_FLOCK_CLUSTER) {
                terms = chunk.steps / CLUSTER_EVERY - half / CLUSTER_EVERY;
            }
            fitness_sum = travel(dx, dy) * (fitness_sum / f32(terms));
        }
    }

    for (var r = 0u; r < ROBOTS; r++) {
        leave_robot(g, r, group[r]);
    }
    end_dispatch(g, fitness_sum, t - chunk.first_step, true);
}

// C's numerator under flock-cluster: the robots of the largest connected
// component of "centres within range_m" on the group's centres, grown
// from the lowest robot left as bit sets (N ≤ 32). Twin:
// src/model/motion.rs `largest_cluster`.
fn largest_component(group: ptr<function, array<Robot, ROBOTS>>) -> u32 {
    var near: array<u32, ROBOTS>;
    for (var i = 0u; i < ROBOTS; i++) {
        let me = vec2<f32>((*group)[i].x, (*group)[i].y);
        var bits = 0u;
        for (var j = 0u; j < ROBOTS; j++) {
            if (j != i && distance2(me, vec2<f32>((*group)[j].x, (*group)[j].y)) < PARAMS.range2_m2) {
                bits |= 1u << j;
            }
        }
        near[i] = bits;
    }
    var left = 0xFFFFFFFFu >> (32u - ROBOTS);
    var largest = 0u;
    while (left != 0u) {
        var component = left & (~left + 1u);
        loop {
            var grown = component;
            for (var i = 0u; i < ROBOTS; i++) {
                if ((component & (1u << i)) != 0u) {
                    grown |= near[i];
                }
            }
            if (grown == component) {
                break;
            }
            component = grown;
        }
        largest = max(largest, countOneBits(component));
        left &= ~component;
    }
    return largest;
}

// SPEC §10's channel for receiver r of a group whose robots send
// `signals` from `centres`: every other robot is a neighbour, and every
// robot but the two may hide one from the other.
fn receive_drive(signals: ptr<function, array<Signal, ROBOTS>>, centres: ptr<function, array<vec2<f32>, ROBOTS>>, r: u32, key: TrialKey, t: u32, heading: f32, message_in: u32) -> Heard {
    let me_at = (*centres)[r];
    var candidates = 0u;
    var slots = no_slots();
    for (var s = 0u; s < ROBOTS; s++) {
        if (s == r || (*signals)[s].emitting == 0u) {
            continue;
        }
        let o = offset_between(me_at, (*centres)[s]);
        if (o.d2 >= PARAMS.hear2_m2 || !in_reach(drive_pair(o), pair_draw(key, t, r, s))) {
            continue;
        }
        var hidden = false;
        for (var k = 0u; k < ROBOTS; k++) {
            if (k != r && k != s && hidden_by(o, me_at, (*centres)[k])) {
                hidden = true;
            }
        }
        if (!hidden) {
            candidates |= 1u << s;
            contend(&slots, (*signals)[s]);
        }
    }
    let me = (*signals)[r];
    var heard = nothing_heard(message_in);
    for (var s = 0u; s < ROBOTS; s++) {
        if ((candidates & (1u << s)) == 0u) {
            continue;
        }
        let c = nearby(s, (*signals)[s], offset_between(me_at, (*centres)[s]));
        let draw = pair_draw(key, t, r, s);
        if (received(me, c, draw, slots.collided)) {
            hear(&heard, c, draw, heading);
        }
    }
    return heard;
}
