// SPEC §3 "Per step": which emitted signals a receiver picks up, on which
// sensor, and the message it latches. Twin: src/cpu/channel.rs.

// Mirrors `gpu_align::model::geometry::Pair`.
struct Pair {
    distance_m: f32,
    bearing_rad: f32,
    loss_probability: f32,
    occluded: u32,
}

// What a robot sends at this step, seen by the others of its group.
struct Signal {
    emitting: u32,
    message: u32,
    slot: u32,
}

@group(0) @binding(2) var<storage, read> pairs: array<Pair>;
@group(0) @binding(3) var<storage, read> ranking: array<u32>;

var<workgroup> signals: array<Signal, WORKGROUP>;

// Into (−π, π].
fn wrap_pi(angle: f32) -> f32 {
    var phi = angle;
    while (phi <= -PI) {
        phi += TAU;
    }
    if (phi > PI) {
        phi -= TAU;
    }
    return phi;
}

// SPEC §2: smallest angular distance, first minimum from S1.
fn nearest_sensor(phi: f32) -> u32 {
    var best = 0u;
    var best_d = angular_distance(phi, params.sensor_bearing_rad[0]);
    for (var i = 1u; i < 8u; i++) {
        let d = angular_distance(phi, params.sensor_bearing_rad[i]);
        if (d < best_d) {
            best = i;
            best_d = d;
        }
    }
    return best;
}

// Receiver r of the group whose signals start at signals[base]: returns
// (sensor bits, latched message, senders received from). N ≤ 32:
// candidates and senders fit one u32.
fn receive(base: u32, r: u32, key: TrialKey, t: u32, heading: f32, message_in: u32) -> vec3<u32> {
    let n = params.robots;
    // Pass 1: candidates, and which slots hold one or more than one.
    var candidates = 0u;
    var seen = 0u;
    var collided = 0u;
    for (var s = 0u; s < n; s++) {
        if (s == r || signals[base + s].emitting == 0u) {
            continue;
        }
        let pair = pairs[r * n + s];
        let draw = pair_draw(key, t, r, s);
        let noise = (2.0 * unit(draw.y) - 1.0) * params.distance_noise_m;
        if (pair.distance_m + noise < params.range_m && pair.occluded == 0u) {
            candidates |= 1u << s;
            let bit = 1u << signals[base + s].slot;
            collided |= seen & bit;
            seen |= bit;
        }
    }

    // Pass 2: in r's distance ranking, so the first received sets the message.
    // The draw is made again rather than kept: registers are scarcer than ALU.
    let me = signals[base + r];
    var sensors = 0u;
    var senders = 0u;
    var message = message_in;
    var got = false;
    for (var k = 0u; k + 1u < n; k++) {
        let s = ranking[r * (n - 1u) + k];
        if ((candidates & (1u << s)) == 0u) {
            continue;
        }
        let sender = signals[base + s];
        var blocked = false;
        if (params.medium != MEDIUM_IDEAL) {
            blocked = me.emitting != 0u && sender.slot == me.slot;
        }
        if (params.medium == MEDIUM_SLOTTED) {
            blocked = blocked || ((collided >> sender.slot) & 1u) != 0u;
        }
        let pair = pairs[r * n + s];
        let draw = pair_draw(key, t, r, s);
        if (blocked || !(unit(draw.z) >= pair.loss_probability)) {
            continue;
        }
        let noise = (2.0 * unit(draw.x) - 1.0) * params.bearing_noise_rad;
        let phi = wrap_pi((pair.bearing_rad - heading) + noise);
        sensors |= 1u << nearest_sensor(phi);
        senders |= 1u << s;
        if (!got) {
            message = select(params.received_message, sender.message, params.received_message == AS_SENT);
            got = true;
        }
    }
    return vec3<u32>(sensors, message, senders);
}
