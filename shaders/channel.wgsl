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
// `draw` is pair_draw(key, t, r, s). Under drive a layout tests the
// occlusion of SPEC §10 after this, where this holds.
fn in_reach(pair: Pair, draw: vec4<u32>) -> bool {
    let noise = (2.0 * unit(draw.y) - 1.0) * PARAMS.distance_noise_m;
    return pair.distance_m + noise < PARAMS.range_m && (pair.flags & EARSHOT) != 0u;
}

// Pass 1's running result for one receiver: the slots that hold a
// candidate, and those (bit k for slot k) that hold more than one.
struct Slots {
    seen: u32,
    collided: u32,
}

fn no_slots() -> Slots {
    return Slots(0u, 0u);
}

// Candidate `sender` takes its slot.
fn contend(slots: ptr<function, Slots>, sender: Signal) {
    let bit = 1u << sender.slot;
    (*slots).collided |= (*slots).seen & bit;
    (*slots).seen |= bit;
}

// The medium drops a candidate: the receiver emits in its slot
// (half-duplex), or another candidate shares it (slotted).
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

// A candidate of pass 2 as a layout's neighbour access yields it: robot s,
// what it sends, the pair's geometry, and its rank for the latched message,
// smaller first and compared as (x, y): under spin (its place in the
// receiver's fixed ranking, 0), the first received in SPEC §3's walk;
// under drive (the bits of d2, s), the nearest received, ties to the lower
// index (SPEC §10; for d2 ≥ 0 the bits order as the values).
struct Candidate {
    s: u32,
    sender: Signal,
    pair: Pair,
    rank: vec2<u32>,
}

// A candidate of a fixed geometry, at `place` in the receiver's ranking.
fn ranked(s: u32, sender: Signal, pair: Pair, place: u32) -> Candidate {
    return Candidate(s, sender, pair, vec2<u32>(place, 0u));
}

// Pass 2's first test: neither the medium nor the loss draw drops c.
fn received(me: Signal, c: Candidate, draw: vec4<u32>, collided: u32) -> bool {
    return !drowned(me, c.sender, collided) && survives(c.pair, draw);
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

// Pass 2's running result for one receiver, what its network then reads:
// its sensor bits, whom it received from (bit s for s < 32, as
// src/cpu/channel.rs records it), the latched message and the rank of
// the sender that set it.
struct Heard {
    sensors: u32,
    senders: u32,
    message: u32,
    nearest: vec2<u32>,
    // Under range sensing, I_S1..I_S8: each sensor's largest q (SPEC §11).
    strength: array<f32, 8>,
}

// Before pass 2: nothing received, the message held from the last step.
fn nothing_heard(message_in: u32) -> Heard {
    return Heard(0u, 0u, message_in, vec2<u32>(0xFFFFFFFFu), array<f32, 8>());
}

// SPEC §11: how near a received signal's sender sounded, from d' = d + n_d
// as `in_reach` forms it: q = 1 − 0.5·min(max(d'·k, 0), 1).
fn nearness(pair: Pair, draw: vec4<u32>) -> f32 {
    let noise = (2.0 * unit(draw.y) - 1.0) * PARAMS.distance_noise_m;
    let d = pair.distance_m + noise;
    return 1.0 - 0.5 * min(max(d * PARAMS.range_scale, 0.0), 1.0);
}

// Pass 2 for candidate c, received: it lights its sensor, and the
// best-ranked sets the message.
fn hear(heard: ptr<function, Heard>, c: Candidate, draw: vec4<u32>, heading: f32) {
    let sensor = sensor_of(c.pair, draw, heading);
    (*heard).sensors |= 1u << sensor;
    if (PARAMS.sensing == SENSING_RANGE) {
        (*heard).strength[sensor] = max((*heard).strength[sensor], nearness(c.pair, draw));
    }
    if (c.s < 32u) {
        (*heard).senders |= 1u << c.s;
    }
    let best = (*heard).nearest;
    if (c.rank.x < best.x || (c.rank.x == best.x && c.rank.y < best.y)) {
        (*heard).nearest = c.rank;
        (*heard).message = message_of(c.sender, draw, heading);
    }
}
