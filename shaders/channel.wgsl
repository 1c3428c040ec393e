// SPEC §3 "Per step": which emitted signals a receiver picks up, on which
// sensor, and the message it latches. Twin: src/cpu/channel.rs.

// Mirrors `gpu_align::model::geometry::Pair`.
struct Pair {
    distance_m: f32,
    bearing_rad: f32,
    loss_probability: f32,
    // EARSHOT, or 0 for a pair outside earshot (all of it zero).
    flags: u32,
}

const EARSHOT: u32 = 1u;

// What a robot sends at this step, seen by the others of its group.
struct Signal {
    emitting: u32,
    message: u32,
    slot: u32,
    // θ_s(t), before this step's turn (read by heading messages only).
    heading: f32,
}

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

// Pass 1's test: sender s is a candidate of receiver r, in range after the
// distance noise and in sight (only a pair in earshot can be, SPEC §3).
// `draw` is pair_draw(key, t, r, s).
fn in_reach(pair: Pair, draw: vec4<u32>) -> bool {
    let noise = (2.0 * unit(draw.y) - 1.0) * PARAMS.distance_noise_m;
    return pair.distance_m + noise < PARAMS.range_m && (pair.flags & EARSHOT) != 0u;
}

// The medium drops a candidate: the receiver emits in its slot
// (half-duplex), or another candidate shares it (slotted; `collided` has
// bit k set when slot k holds more than one candidate).
fn drowned(me: Signal, sender: Signal, collided: u32) -> bool {
    var blocked = false;
    if (PARAMS.medium != MEDIUM_IDEAL) {
        blocked = me.emitting != 0u && sender.slot == me.slot;
    }
    if (PARAMS.medium == MEDIUM_SLOTTED) {
        blocked = blocked || ((collided >> sender.slot) & 1u) != 0u;
    }
    return blocked;
}

// The loss draw keeps the signal.
fn survives(pair: Pair, draw: vec4<u32>) -> bool {
    return unit(draw.z) >= pair.loss_probability;
}

// The sensor a received signal lands on, by its noisy relative bearing.
fn sensor_of(pair: Pair, draw: vec4<u32>, heading: f32) -> u32 {
    let noise = (2.0 * unit(draw.x) - 1.0) * PARAMS.bearing_noise_rad;
    return nearest_sensor(wrap_pi((pair.bearing_rad - heading) + noise));
}

const FRAC_PI_8: f32 = 0.39269908169872415481;
const FOUR_OVER_PI: f32 = 1.27323954473516268615;

// SPEC §3 "Heading messages": the Gray code of the sector of the sender's
// heading relative to the receiver's, with the compass noise of draw.w.
fn heading_message(sender: f32, receiver: f32, draw: vec4<u32>) -> u32 {
    let noise = (2.0 * unit(draw.w) - 1.0) * PARAMS.heading_noise_rad;
    var delta = ((sender - receiver) + noise) + FRAC_PI_8;
    while (delta < 0.0) {
        delta += TAU;
    }
    while (delta >= TAU) {
        delta -= TAU;
    }
    let k = min(u32(floor(delta * FOUR_OVER_PI)), 7u);
    return k ^ (k >> 1u);
}

// The message a receiver heading `heading` latches from the nearest
// sender it received, whose pair draw is `draw`.
fn message_of(sender: Signal, draw: vec4<u32>, heading: f32) -> u32 {
    var carried = sender.message;
    if (PARAMS.message == MESSAGE_HEADING) {
        carried = heading_message(sender.heading, heading, draw);
    }
    return select(PARAMS.received_message, carried, PARAMS.received_message == AS_SENT);
}

// Pass 2's running result for one receiver: its sensor bits, whom it
// received from (bit s for s < 32, as src/cpu/channel.rs records it), the
// latched message and where its sender stands in the receiver's ranking.
struct Heard {
    sensors: u32,
    senders: u32,
    message: u32,
    nearest: u32,
}

// Before pass 2: nothing received, the message held from the last step.
fn nothing_heard(message_in: u32) -> Heard {
    return Heard(0u, 0u, message_in, 0xFFFFFFFFu);
}

// Pass 2 for candidate s, at `place` in the receiver's ranking (0 =
// nearest): unless the medium drowns it or the loss draw drops it, it
// lights its sensor, and the best-ranked sender received sets the message.
fn hear(heard: ptr<function, Heard>, me: Signal, sender: Signal, s: u32, place: u32, pair: Pair, draw: vec4<u32>, collided: u32, heading: f32) {
    if (drowned(me, sender, collided) || !survives(pair, draw)) {
        return;
    }
    (*heard).sensors |= 1u << sensor_of(pair, draw, heading);
    if (s < 32u) {
        (*heard).senders |= 1u << s;
    }
    if (place < (*heard).nearest) {
        (*heard).nearest = place;
        (*heard).message = message_of(sender, draw, heading);
    }
}
