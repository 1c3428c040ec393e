// Entry points that run one stage on given state, for the cross-check
// tests (tests/suite/gpu.rs) against the CPU twins. Not used in evolution.
// Input and output are raw u32 words; floats travel as their bits.

@group(1) @binding(0) var<storage, read> test_in: array<u32>;
@group(1) @binding(1) var<storage, read_write> test_out: array<u32>;

// 4 words in, 4 out per invocation.
@compute @workgroup_size(WORKGROUP)
fn test_pcg4d(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (4u * i + 3u >= arrayLength(&test_in)) {
        return;
    }
    let v = pcg4d(vec4<u32>(test_in[4u * i], test_in[4u * i + 1u], test_in[4u * i + 2u], test_in[4u * i + 3u]));
    test_out[4u * i] = v.x;
    test_out[4u * i + 1u] = v.y;
    test_out[4u * i + 2u] = v.z;
    test_out[4u * i + 3u] = v.w;
}

// In per invocation: genotype, sensors, message, then 12 potentials.
// Out: 12 potentials, command, emitting, message.
const CTRNN_IN: u32 = 15u;
const CTRNN_OUT: u32 = 15u;

@compute @workgroup_size(WORKGROUP)
fn test_ctrnn(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (CTRNN_IN * (i + 1u) > arrayLength(&test_in)) {
        return;
    }
    let at = CTRNN_IN * i;
    var robot: Robot;
    for (var k = 0u; k < 7u; k++) {
        robot.inter[k] = bitcast<f32>(test_in[at + 3u + k]);
    }
    for (var k = 0u; k < 5u; k++) {
        robot.output[k] = bitcast<f32>(test_in[at + 10u + k]);
    }
    var net = networks[test_in[at]];
    var heard = nothing_heard(test_in[at + 2u]);
    heard.sensors = test_in[at + 1u];
    let d = ctrnn_update(&net, &robot, heard, array<f32, 8>());
    let out = CTRNN_OUT * i;
    for (var k = 0u; k < 7u; k++) {
        test_out[out + k] = bitcast<u32>(robot.inter[k]);
    }
    for (var k = 0u; k < 5u; k++) {
        test_out[out + 7u + k] = bitcast<u32>(robot.output[k]);
    }
    test_out[out + 12u] = bitcast<u32>(d.command);
    test_out[out + 13u] = d.emitting;
    test_out[out + 14u] = d.message;
}

// In: heading, command, draw. Out: heading.
@compute @workgroup_size(WORKGROUP)
fn test_kinematics(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (3u * (i + 1u) > arrayLength(&test_in)) {
        return;
    }
    test_out[i] = bitcast<u32>(turn(bitcast<f32>(test_in[3u * i]), bitcast<f32>(test_in[3u * i + 1u]), test_in[3u * i + 2u]));
}

// One group per workgroup. In per group: seed, trial, t, then per robot
// emitting, message, slot, heading, message_in. Out per robot: sensors, message, senders.
@compute @workgroup_size(WORKGROUP)
fn test_channel(@builtin(local_invocation_index) r: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let n = ROBOTS;
    let at = wg.x * (3u + 5u * n);
    let key = TrialKey(test_in[at], test_in[at + 1u]);
    let t = test_in[at + 2u];
    let me = at + 3u + 5u * r;
    var signals: array<Signal, ROBOTS>;
    for (var s = 0u; s < n; s++) {
        let sender = at + 3u + 5u * s;
        signals[s] = Signal(test_in[sender], test_in[sender + 1u], test_in[sender + 2u], bitcast<f32>(test_in[sender + 3u]));
    }
    if (r < n) {
        let heard = receive(&signals, r, key, t, bitcast<f32>(test_in[me + 3u]), test_in[me + 4u]);
        test_out[3u * (wg.x * n + r)] = heard.sensors;
        test_out[3u * (wg.x * n + r) + 1u] = heard.message;
        test_out[3u * (wg.x * n + r) + 2u] = heard.senders;
    }
}

// One group per workgroup. In: N headings per group. Out: 1 − H/π.
@compute @workgroup_size(WORKGROUP)
fn test_fitness(@builtin(local_invocation_index) r: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let n = ROBOTS;
    if (r == 0u) {
        var headings: array<f32, ROBOTS>;
        for (var s = 0u; s < n; s++) {
            headings[s] = bitcast<f32>(test_in[wg.x * n + s]);
        }
        test_out[wg.x] = bitcast<u32>(alignment_term(&headings));
    }
}

fn test_f32(i: u32) -> f32 {
    return bitcast<f32>(test_in[i]);
}

// SPEC §10's helpers and per-pair geometry. In per item: receiver x, y,
// sender x, y, third robot x, y, heading in [0, 2π), command, motor draw.
// Out: d2, sqrt(d2), atan2(dy, dx), p_loss, hidden, sin, cos of the
// heading, then the drive's heading and proposal, and whether the third
// robot (standing, and proposing the sender's centre) blocks the proposal.
const MOTION_IN: u32 = 9u;
const MOTION_OUT: u32 = 11u;

@compute @workgroup_size(WORKGROUP)
fn test_motion(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (MOTION_IN * (i + 1u) > arrayLength(&test_in)) {
        return;
    }
    let at = MOTION_IN * i;
    let r = vec2<f32>(test_f32(at), test_f32(at + 1u));
    let s = vec2<f32>(test_f32(at + 2u), test_f32(at + 3u));
    let k = vec2<f32>(test_f32(at + 4u), test_f32(at + 5u));
    let o = offset_between(r, s);
    let pair = drive_pair(o);
    let out = MOTION_OUT * i;
    test_out[out] = bitcast<u32>(o.d2);
    test_out[out + 1u] = bitcast<u32>(pair.distance_m);
    test_out[out + 2u] = bitcast<u32>(pair.bearing_rad);
    test_out[out + 3u] = bitcast<u32>(pair.loss_probability);
    test_out[out + 4u] = u32(hidden_by(o, r, k));
    let sc = sin_cos_twin(test_f32(at + 6u));
    test_out[out + 5u] = bitcast<u32>(sc.x);
    test_out[out + 6u] = bitcast<u32>(sc.y);
    var robot: Robot;
    robot.heading = test_f32(at + 6u);
    robot.x = r.x;
    robot.y = r.y;
    let p = drive_robot(&robot, test_f32(at + 7u), test_in[at + 8u], PARAMS.step_m);
    test_out[out + 7u] = bitcast<u32>(robot.heading);
    test_out[out + 8u] = bitcast<u32>(p.x);
    test_out[out + 9u] = bitcast<u32>(p.y);
    test_out[out + 10u] = u32(blocks(p, k, s));
}
