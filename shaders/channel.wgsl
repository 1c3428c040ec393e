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

// The geometry never changes within a model, so it is part of the module:
// `const PAIRS`, receiver r and sender s at r·N + s, and `const RANK_OF`,
// where s stands in r's distance ranking (0 = nearest), also at r·N + s.
// The loops index them at run time, which a const array does not allow
// cheaply (naga copies it to a local at every access), so they are read
// from private copies.
var<private> pairs: array<Pair, ROBOTS * ROBOTS> = PAIRS;
var<private> rank_of: array<u32, ROBOTS * ROBOTS> = RANK_OF;
var<private> sensor_bearing_rad: array<f32, 8> = PARAMS.sensor_bearing_rad;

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
    var best_d = angular_distance(phi, sensor_bearing_rad[0]);
    for (var i = 1u; i < 8u; i++) {
        let d = angular_distance(phi, sensor_bearing_rad[i]);
        if (d < best_d) {
            best = i;
            best_d = d;
        }
    }
    return best;
}

// Receiver r of a group whose robots send `signals`: returns (sensor bits,
// latched message, senders received from). N ≤ 32: candidates and senders
// fit one u32. Both passes run over senders in index order, with constant
// bounds, so that they unroll and `signals` never needs a runtime index.
fn receive(signals: ptr<function, array<Signal, ROBOTS>>, r: u32, key: TrialKey, t: u32, heading: f32, message_in: u32) -> vec3<u32> {
    // Pass 1: candidates, and which slots hold one or more than one.
    var candidates = 0u;
    var seen = 0u;
    var collided = 0u;
    for (var s = 0u; s < ROBOTS; s++) {
        if (s == r || (*signals)[s].emitting == 0u) {
            continue;
        }
        let pair = pairs[r * ROBOTS + s];
        let draw = pair_draw(key, t, r, s);
        let noise = (2.0 * unit(draw.y) - 1.0) * PARAMS.distance_noise_m;
        if (pair.distance_m + noise < PARAMS.range_m && pair.occluded == 0u) {
            candidates |= 1u << s;
            let bit = 1u << (*signals)[s].slot;
            collided |= seen & bit;
            seen |= bit;
        }
    }

    // Pass 2: the message is the one of the nearest sender received (the
    // first in r's ranking, as SPEC §3 walks it). The draw is made again
    // rather than kept: registers are scarcer than ALU.
    let me = (*signals)[r];
    var sensors = 0u;
    var senders = 0u;
    var message = message_in;
    var nearest = ROBOTS;
    for (var s = 0u; s < ROBOTS; s++) {
        if ((candidates & (1u << s)) == 0u) {
            continue;
        }
        let sender = (*signals)[s];
        var blocked = false;
        if (PARAMS.medium != MEDIUM_IDEAL) {
            blocked = me.emitting != 0u && sender.slot == me.slot;
        }
        if (PARAMS.medium == MEDIUM_SLOTTED) {
            blocked = blocked || ((collided >> sender.slot) & 1u) != 0u;
        }
        let pair = pairs[r * ROBOTS + s];
        let draw = pair_draw(key, t, r, s);
        if (blocked || !(unit(draw.z) >= pair.loss_probability)) {
            continue;
        }
        let noise = (2.0 * unit(draw.x) - 1.0) * PARAMS.bearing_noise_rad;
        let phi = wrap_pi((pair.bearing_rad - heading) + noise);
        sensors |= 1u << nearest_sensor(phi);
        senders |= 1u << s;
        let place = rank_of[r * ROBOTS + s];
        if (place < nearest) {
            nearest = place;
            message = select(PARAMS.received_message, sender.message, PARAMS.received_message == AS_SENT);
        }
    }
    return vec3<u32>(sensors, message, senders);
}
