// SPEC §5 for groups too large for narrow.wgsl: one workgroup per group
// and one invocation per robot (`run_workgroup`). The geometry, N² entries,
// is read from device memory; signals, headings and the fitness rows are
// exchanged through workgroup memory. Twin: src/cpu/trial.rs.

// narrow.wgsl's `pairs` and `rank_of`, uploaded once per model, but by
// sender: receiver r of sender s at s·N + r, so that the robots of a group,
// reading sender s together, read one run of memory.
@group(0) @binding(7) var<storage, read> pairs_by_sender: array<Pair>;
@group(0) @binding(8) var<storage, read> rank_by_sender: array<u32>;

var<workgroup> group_signals: array<Signal, ROBOTS>;
var<workgroup> group_headings: array<f32, ROBOTS>;
var<workgroup> group_rows: array<f32, ROBOTS>;

// SPEC §3 for receiver r, the group's signals in `group_signals`. Pass 2
// tests each sender's reach again rather than keeping N bits.
fn receive(r: u32, key: TrialKey, t: u32, heading: f32, message_in: u32) -> Heard {
    var slots = no_slots();
    for (var s = 0u; s < ROBOTS; s++) {
        let sender = group_signals[s];
        if (s != r && sender.emitting != 0u && in_reach(pairs_by_sender[s * ROBOTS + r], pair_draw(key, t, r, s))) {
            contend(&slots, sender);
        }
    }
    let me = group_signals[r];
    var heard = nothing_heard(message_in);
    for (var s = 0u; s < ROBOTS; s++) {
        let sender = group_signals[s];
        if (s == r || sender.emitting == 0u) {
            continue;
        }
        let c = ranked(s, sender, pairs_by_sender[s * ROBOTS + r], rank_by_sender[s * ROBOTS + r]);
        let draw = pair_draw(key, t, r, s);
        if (in_reach(c.pair, draw) && received(me, c, draw, slots.collided)) {
            hear(&heard, c, draw, heading);
        }
    }
    return heard;
}

// SPEC §3: r and c can ever hear each other (for `fitness.pairs = earshot`).
fn in_earshot(r: u32, c: u32) -> bool {
    return (pairs_by_sender[c * ROBOTS + r].flags & EARSHOT) != 0u;
}

@compute @workgroup_size(ROBOTS)
fn run_workgroup(@builtin(local_invocation_index) r: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let group = group_index(wg, 0u);
    // A workgroup past the last group still meets every barrier but writes nothing.
    let working = group < chunk.groups;
    let g = min(group, chunk.groups - 1u);
    let spec = groups[g];
    var net = networks[spec.genotype];
    var robot = robot_at_dispatch(spec.key, g, r);
    var fitness_sum = fitness_at_dispatch(g);

    let half = chunk.steps / 2u;
    var t = chunk.first_step;
    for (; t < chunk.first_step + chunk.step_count; t++) {
        let draw = robot_draw(spec.key, t, r);
        group_signals[r] = signal_of(robot, draw.y);
        workgroupBarrier();
        let heard = receive(r, spec.key, t, robot.heading, (robot.flags >> 4u) & 7u);
        let record = act(&net, &robot, heard, draw.x);
        if (working && chunk.record != 0u) {
            record_step(t, g, r, record);
        }
        group_headings[r] = robot.heading;
        workgroupBarrier();
        // SPEC §5 step 5: fitness on θ(t + 1), second half only. Each robot
        // folds its row of the spread, robot 0 the rows in order: the sums
        // of alignment_term, in its order. Under MEASURE_ORDER robot 0 sums
        // cos and sin over the group in index order.
        if (t >= half && PARAMS.fitness_measure == MEASURE_ORDER) {
            if (r == 0u) {
                var sum = vec2<f32>(0.0, 0.0);
                for (var k = 0u; k < ROBOTS; k++) {
                    let sc = sin_cos_twin(group_headings[k]);
                    sum = vec2<f32>(sum.x + sc.y, sum.y + sc.x);
                }
                fitness_sum += order_of(sum.x, sum.y);
            }
        } else if (t >= half) {
            let mine = group_headings[r];
            var row = 0.0;
            for (var c = r + 1u; c < ROBOTS; c++) {
                if (counts(r, c)) {
                    row = fold_spread(row, angular_distance(mine, group_headings[c]));
                }
            }
            group_rows[r] = row;
            workgroupBarrier();
            if (r == 0u) {
                var spread = 0.0;
                for (var k = 0u; k < ROBOTS; k++) {
                    spread = fold_spread(spread, group_rows[k]);
                }
                fitness_sum += alignment_of(spread);
            }
        }
    }

    if (working) {
        leave_robot(g, r, robot);
        end_dispatch(g, fitness_sum, t - chunk.first_step, r == 0u);
    }
}

// The layout's centres, robot r's at r (SPEC §1, rounded once to f32).
@group(0) @binding(9) var<storage, read> centres: array<vec2<f32>>;

fn start_centre(r: u32) -> vec2<f32> {
    return centres[r];
}
