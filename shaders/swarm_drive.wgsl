// SPEC §10 for groups of any size (the swarm layout under drive): an
// invocation per robot (or per bucket), a dispatch per phase of a step.
// Every step bins the centres into neighbour cells on the device with a
// counting sort: `emit_drive` counts each bucket's robots, `scan_cells`
// turns the counts into starts, `place_cells` drops each robot into its
// bucket and `order_cells` sorts every bucket by index, so the lists are
// those of src/model/motion.rs `Cells` whatever order the atomics took.
// Then `act_drive` (channel, network, proposal) and `settle_drive`
// (collisions, the move) read only the robots of the 3 × 3 cells; in the
// second half under flock `count_not_alone` counts K's robots (under
// flock-cluster `largest_cluster` finds C's on every fifth step), and after
// the last step `travel_rows` leaves each robot's move over the second
// half, which the host folds in index order into Φ.
// Twin: src/cpu/swarm/drive.rs.

// Per group 2N: the centres at the step's start (robot r at 2gN + r),
// then the proposals (2gN + N + r).
@group(0) @binding(13) var<storage, read_write> places: array<vec2<f32>>;
// Per group BUCKETS: the robots binned into each bucket so far.
@group(0) @binding(14) var<storage, read_write> cell_counts: array<atomic<u32>>;
// Per group BUCKETS + 1 + N: each bucket's start, then the members.
@group(0) @binding(15) var<storage, read_write> cell_lists: array<u32>;
// Under flock-cluster, per group 2N: each robot's label (2gN + r), then
// each label's robots (2gN + N + r).
@group(0) @binding(16) var<storage, read_write> clusters: array<atomic<u32>>;

fn centre_at(g: u32, r: u32) -> vec2<f32> {
    return places[2u * g * ROBOTS + r];
}

fn proposal_at(g: u32, r: u32) -> vec2<f32> {
    return places[(2u * g + 1u) * ROBOTS + r];
}

fn lists_base(g: u32) -> u32 {
    return g * (BUCKETS + 1u + ROBOTS);
}

// ⌊x / cell_m⌋.
fn cell_of(x: f32) -> i32 {
    return i32(floor(x / PARAMS.cell_m));
}

fn bucket_of(cx: i32, cy: i32) -> u32 {
    return ((bitcast<u32>(cx) * 0x9E3779B1u) ^ (bitcast<u32>(cy) * 0x85EBCA77u)) & (BUCKETS - 1u);
}

fn bucket_at(p: vec2<f32>) -> u32 {
    return bucket_of(cell_of(p.x), cell_of(p.y));
}

// The distinct buckets of the 3 × 3 cells around a point.
struct Around {
    buckets: array<u32, 9>,
    count: u32,
}

fn around(p: vec2<f32>) -> Around {
    let cx = cell_of(p.x);
    let cy = cell_of(p.y);
    var a: Around;
    a.count = 0u;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let b = bucket_of(cx + dx, cy + dy);
            var known = false;
            for (var k = 0u; k < a.count; k++) {
                known = known || a.buckets[k] == b;
            }
            if (!known) {
                a.buckets[a.count] = b;
                a.count++;
            }
        }
    }
    return a;
}

// Member k of group g's bucket lists.
fn member(g: u32, k: u32) -> u32 {
    return cell_lists[lists_base(g) + BUCKETS + 1u + k];
}

fn bucket_start(g: u32, b: u32) -> u32 {
    return cell_lists[lists_base(g) + b];
}

// SPEC §5 steps 1–2 at t: each robot's signal, and its centre binned.
@compute @workgroup_size(WORKGROUP)
fn emit_drive(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let r = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (r >= ROBOTS || g >= chunk.groups) {
        return;
    }
    let spec = groups[g];
    let robot = robot_at_dispatch(spec.key, g, r);
    publish_signal(spec.key, g, r, robot);
    let at = vec2<f32>(robot.x, robot.y);
    places[2u * g * ROBOTS + r] = at;
    atomicAdd(&cell_counts[g * BUCKETS + bucket_at(at)], 1u);
}

// Buckets of one `scan_cells` invocation.
const SCAN_SPAN: u32 = (BUCKETS + WORKGROUP - 1u) / WORKGROUP;

var<workgroup> scan_totals: array<u32, WORKGROUP>;

// The counting sort's starts: an exclusive prefix sum of group wg.y's
// counts, a span of buckets per invocation; the counts return to zero.
@compute @workgroup_size(WORKGROUP)
fn scan_cells(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let g = wg.y;
    if (g >= chunk.groups) {
        return;
    }
    let first = min(li * SCAN_SPAN, BUCKETS);
    let end = min(first + SCAN_SPAN, BUCKETS);
    var total = 0u;
    for (var b = first; b < end; b++) {
        total += atomicLoad(&cell_counts[g * BUCKETS + b]);
    }
    scan_totals[li] = total;
    workgroupBarrier();
    if (li == 0u) {
        var sum = 0u;
        for (var k = 0u; k < WORKGROUP; k++) {
            let here = scan_totals[k];
            scan_totals[k] = sum;
            sum += here;
        }
    }
    workgroupBarrier();
    var start = scan_totals[li];
    let base = lists_base(g);
    for (var b = first; b < end; b++) {
        cell_lists[base + b] = start;
        start += atomicExchange(&cell_counts[g * BUCKETS + b], 0u);
    }
    if (li == WORKGROUP - 1u) {
        cell_lists[base + BUCKETS] = ROBOTS;
    }
}

// Each robot into its bucket, at a place the atomics pick.
@compute @workgroup_size(WORKGROUP)
fn place_cells(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let r = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (r >= ROBOTS || g >= chunk.groups) {
        return;
    }
    let b = bucket_at(centre_at(g, r));
    let k = bucket_start(g, b) + atomicAdd(&cell_counts[g * BUCKETS + b], 1u);
    cell_lists[lists_base(g) + BUCKETS + 1u + k] = r;
}

// Bucket wg.x·WORKGROUP + li sorted by robot index (insertion sort: a
// bucket holds a few robots), its count back to zero for the next step.
@compute @workgroup_size(WORKGROUP)
fn order_cells(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let b = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (b >= BUCKETS || g >= chunk.groups) {
        return;
    }
    atomicStore(&cell_counts[g * BUCKETS + b], 0u);
    let at = lists_base(g) + BUCKETS + 1u;
    let first = bucket_start(g, b);
    let end = bucket_start(g, b + 1u);
    for (var i = first + 1u; i < end; i++) {
        let r = cell_lists[at + i];
        var j = i;
        while (j > first && cell_lists[at + j - 1u] > r) {
            cell_lists[at + j] = cell_lists[at + j - 1u];
            j--;
        }
        cell_lists[at + j] = r;
    }
}

// Some robot of r's cells other than r and s hides s from r (SPEC §10).
fn hidden_near(g: u32, a: Around, me_at: vec2<f32>, o: Offset, r: u32, s: u32) -> bool {
    for (var i = 0u; i < a.count; i++) {
        let end = bucket_start(g, a.buckets[i] + 1u);
        for (var k = bucket_start(g, a.buckets[i]); k < end; k++) {
            let j = member(g, k);
            if (j != r && j != s && hidden_by(o, me_at, centre_at(g, j))) {
                return true;
            }
        }
    }
    return false;
}

// SPEC §10's channel for receiver r of group g from the robots of its
// cells. Pass 2 tests a sender's occlusion again, only where it would
// otherwise be heard.
fn receive_cells(g: u32, r: u32, key: TrialKey, t: u32, heading: f32, message_in: u32) -> Heard {
    let me_at = centre_at(g, r);
    let a = around(me_at);
    var slots = no_slots();
    for (var i = 0u; i < a.count; i++) {
        let end = bucket_start(g, a.buckets[i] + 1u);
        for (var k = bucket_start(g, a.buckets[i]); k < end; k++) {
            let s = member(g, k);
            let sender = signal_at(g, s);
            if (s == r || sender.emitting == 0u) {
                continue;
            }
            let o = offset_between(me_at, centre_at(g, s));
            if (o.d2 >= PARAMS.hear2_m2 || !in_reach(drive_pair(o), pair_draw(key, t, r, s))) {
                continue;
            }
            if (!hidden_near(g, a, me_at, o, r, s)) {
                contend(&slots, sender);
            }
        }
    }
    let me = signal_at(g, r);
    var heard = nothing_heard(message_in);
    for (var i = 0u; i < a.count; i++) {
        let end = bucket_start(g, a.buckets[i] + 1u);
        for (var k = bucket_start(g, a.buckets[i]); k < end; k++) {
            let s = member(g, k);
            let sender = signal_at(g, s);
            if (s == r || sender.emitting == 0u) {
                continue;
            }
            let o = offset_between(me_at, centre_at(g, s));
            if (o.d2 >= PARAMS.hear2_m2) {
                continue;
            }
            let c = nearby(s, sender, o);
            let draw = pair_draw(key, t, r, s);
            if (in_reach(c.pair, draw) && received(me, c, draw, slots.collided) && !hidden_near(g, a, me_at, o, r, s)) {
                hear(&heard, c, draw, heading);
            }
        }
    }
    return heard;
}

// SPEC §11: robot r's proximity readings at t from the robots of its cells.
fn seen_near(g: u32, r: u32, key: TrialKey, t: u32, heading: f32) -> array<f32, 8> {
    if (PARAMS.proximity_m <= 0.0) {
        return array<f32, 8>();
    }
    let me_at = centre_at(g, r);
    let a = around(me_at);
    var gaps = no_bodies();
    for (var i = 0u; i < a.count; i++) {
        let end = bucket_start(g, a.buckets[i] + 1u);
        for (var k = bucket_start(g, a.buckets[i]); k < end; k++) {
            let j = member(g, k);
            if (j != r) {
                see_body(&gaps, me_at, heading, centre_at(g, j));
            }
        }
    }
    return proximity_readings(gaps, key, t, r);
}

// SPEC §5 steps 2–3 and §10's kinematics at t: channel, network, proposal.
@compute @workgroup_size(WORKGROUP)
fn act_drive(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let r = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (r >= ROBOTS || g >= chunk.groups) {
        return;
    }
    let spec = groups[g];
    var net = networks[spec.genotype];
    var robot = robot_at_dispatch(spec.key, g, r);
    let t = chunk.first_step;
    let heard = receive_cells(g, r, spec.key, t, robot.heading, (robot.flags >> 4u) & 7u);
    let sent = robot.flags & 15u;
    let seen = seen_near(g, r, spec.key, t, robot.heading);
    let d = ctrnn_update(&net, &robot, heard, seen);
    places[(2u * g + 1u) * ROBOTS + r] = drive_robot(&robot, d.command, robot_draw(spec.key, t, r).x, forward_step(d.speed));
    robot.flags = flags_after(d, heard);
    if (chunk.record != 0u) {
        // `settle_drive` writes where the robot ends and whether it was blocked.
        record_step(t, g, r, record_of(robot, d, heard, sent, seen));
    }
    leave_robot(g, r, robot);
    report_steps(g, 1u, r == 0u);
}

// SPEC §10 "Collisions" at t: the move unless a robot of the cells blocks it.
@compute @workgroup_size(WORKGROUP)
fn settle_drive(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let r = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (r >= ROBOTS || g >= chunk.groups) {
        return;
    }
    let mine = proposal_at(g, r);
    let a = around(centre_at(g, r));
    var blocked = false;
    for (var i = 0u; i < a.count; i++) {
        let end = bucket_start(g, a.buckets[i] + 1u);
        for (var k = bucket_start(g, a.buckets[i]); k < end; k++) {
            let j = member(g, k);
            blocked = blocked || (j != r && blocks(mine, centre_at(g, j), proposal_at(g, j)));
        }
    }
    var robot = robots[g * ROBOTS + r];
    if (!blocked) {
        robot.x = mine.x;
        robot.y = mine.y;
    }
    let t = chunk.first_step;
    if (t + 1u == chunk.steps / 2u) {
        robot.half_x = robot.x;
        robot.half_y = robot.y;
    }
    robots[g * ROBOTS + r] = robot;
    if (chunk.record != 0u) {
        let at = record_index(t, g, r);
        records[at].x = robot.x;
        records[at].y = robot.y;
        records[at].flags |= select(0u, BLOCKED, blocked);
    }
}

// K at t + 1 (SPEC §10 metrics): robot r counts when another robot of its
// cells (binned on p(t): within range after the move means within range
// + 2V before) stands within range_m; `add_term` takes the count.
@compute @workgroup_size(WORKGROUP)
fn count_not_alone(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let r = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (r >= ROBOTS || g >= chunk.groups) {
        return;
    }
    let base = g * ROBOTS;
    let me = vec2<f32>(robots[base + r].x, robots[base + r].y);
    let a = around(centre_at(g, r));
    var found = false;
    for (var i = 0u; i < a.count; i++) {
        let end = bucket_start(g, a.buckets[i] + 1u);
        for (var k = bucket_start(g, a.buckets[i]); k < end; k++) {
            let j = member(g, k);
            let other = vec2<f32>(robots[base + j].x, robots[base + j].y);
            found = found || (j != r && distance2(me, other) < PARAMS.range2_m2);
        }
    }
    if (found) {
        atomicAdd(&spreads[g], 1u);
    }
}

var<workgroup> cluster_changed: atomic<u32>;
var<workgroup> cluster_more: u32;
var<workgroup> cluster_largest: atomic<u32>;

// The label of robot r, and its label's: r's component holds both.
fn label_of(labels: u32, r: u32) -> u32 {
    let l = atomicLoad(&clusters[labels + r]);
    return min(l, atomicLoad(&clusters[labels + l]));
}

// C's numerator at t + 1 under flock-cluster, one workgroup per group:
// the robots of the largest connected component of "centres within
// range_m" (p(t + 1), the neighbours from the cells binned on p(t) as in
// `count_not_alone`), left in `spreads` for `add_term`. Every robot's label
// starts as its index and each round lowers it to the least label of
// itself, its neighbours and their labels' labels; a robot's label is
// written by its own invocation only, and only ever to a robot of its
// component. A round that lowers none leaves every pair within range one
// label, each component the index of its lowest robot; then each robot
// counts itself into its label. The partition, so C, is that of
// src/model/motion.rs `largest_cluster` whatever order the rounds take.
@compute @workgroup_size(WORKGROUP)
fn largest_cluster(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let g = wg.y;
    if (g >= chunk.groups) {
        return;
    }
    let base = g * ROBOTS;
    let labels = 2u * g * ROBOTS;
    let sizes = labels + ROBOTS;
    for (var r = li; r < ROBOTS; r += WORKGROUP) {
        atomicStore(&clusters[labels + r], r);
        atomicStore(&clusters[sizes + r], 0u);
    }
    if (li == 0u) {
        atomicStore(&cluster_largest, 0u);
    }
    // A label falls at least once a round until the last: at most N rounds.
    for (var round = 0u; round <= ROBOTS; round++) {
        if (li == 0u) {
            atomicStore(&cluster_changed, 0u);
        }
        storageBarrier();
        workgroupBarrier();
        for (var r = li; r < ROBOTS; r += WORKGROUP) {
            let mine = atomicLoad(&clusters[labels + r]);
            var least = label_of(labels, r);
            let me = vec2<f32>(robots[base + r].x, robots[base + r].y);
            let a = around(centre_at(g, r));
            for (var i = 0u; i < a.count; i++) {
                let end = bucket_start(g, a.buckets[i] + 1u);
                for (var k = bucket_start(g, a.buckets[i]); k < end; k++) {
                    let j = member(g, k);
                    let other = vec2<f32>(robots[base + j].x, robots[base + j].y);
                    if (j != r && distance2(me, other) < PARAMS.range2_m2) {
                        least = min(least, label_of(labels, j));
                    }
                }
            }
            if (least < mine) {
                atomicStore(&clusters[labels + r], least);
                atomicStore(&cluster_changed, 1u);
            }
        }
        storageBarrier();
        workgroupBarrier();
        if (li == 0u) {
            cluster_more = atomicLoad(&cluster_changed);
        }
        if (workgroupUniformLoad(&cluster_more) == 0u) {
            break;
        }
    }
    for (var r = li; r < ROBOTS; r += WORKGROUP) {
        let label = atomicLoad(&clusters[labels + r]);
        let size = atomicAdd(&clusters[sizes + label], 1u) + 1u;
        atomicMax(&cluster_largest, size);
    }
    workgroupBarrier();
    if (li == 0u) {
        atomicStore(&spreads[g], atomicLoad(&cluster_largest));
    }
}

// After the last step: each robot's move over the second half, for Φ.
@compute @workgroup_size(WORKGROUP)
fn travel_rows(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let r = wg.x * WORKGROUP + li;
    let g = wg.y;
    if (r >= ROBOTS || g >= chunk.groups) {
        return;
    }
    let robot = robots[g * ROBOTS + r];
    rows[g * ROBOTS + r] = vec2<f32>(robot.x - robot.half_x, robot.y - robot.half_y);
}
