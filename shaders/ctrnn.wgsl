// SPEC §4: one forward-Euler step of the CTRNN, and the emission rule, for
// a network of INPUTS, INTERS and OUTPUTS neurons (SPEC §11).
// Twin: src/cpu/ctrnn.rs.

// Mirrors `gpu_align::model::Network::words`.
struct Network {
    input_weight: array<f32, INPUTS * INTERS>,
    inter_weight: array<f32, INTERS * INTERS>,
    output_weight: array<f32, INTERS * OUTPUTS>,
    inter_rate: array<f32, INTERS>,
    output_rate: array<f32, OUTPUTS>,
    inter_bias: array<f32, INTERS>,
    output_bias: f32,
    gain: f32,
    input_on: f32,
}

// What the network decides this step.
struct Decision {
    command: f32,
    emitting: u32,
    message: u32,
    // The speed output o_s as the step reads it, 1 without one (SPEC §11).
    speed: f32,
}

// SPEC §11: o_s, 0 below 2^-24 so that no subnormal reaches a position.
fn speed_of(o: array<f32, OUTPUTS>) -> f32 {
    if (OUTPUTS <= 5u) {
        return 1.0;
    }
    let s = o[OUTPUTS - 1u];
    return select(s, 0.0, s < 0x1p-24f);
}

@group(0) @binding(0) var<storage, read> networks: array<Network>;

// SPEC §4's exp, the CPU path's (Twin: src/model/sigmoid.rs), operation
// for operation: Cody–Waite reduction, Cephes' polynomial, the power of two
// from the exponent bits. The CPU rounds x·log2(e) to an integer by adding
// and subtracting 1.5·2^23; `round` (to even, like that addition) gives the
// same n here without an expression a compiler could simplify away.
fn exp_twin(x_in: f32) -> f32 {
    let x = clamp(x_in, -87.3, 88.3);
    let n = round(x * 1.442695);
    let r = (x - n * 0.6933594) - n * -2.1219444e-4;
    var p = 1.9875691e-4;
    p = p * r + 1.3981999e-3;
    p = p * r + 8.333452e-3;
    p = p * r + 4.1665796e-2;
    p = p * r + 1.6666665e-1;
    p = p * r + 0.5;
    let y = p * (r * r) + r + 1.0;
    return y * bitcast<f32>(u32(i32(n) + 127) << 23u);
}

fn sigmoid(x: f32) -> f32 {
    return 1.0 / (1.0 + exp_twin(-x));
}

// Input neuron j's input this step: a bit as 0 or 1, or a level in [0, 1]
// (I_S under range sensing; P1..P8, SPEC §11).
fn input_level(heard: Heard, proximity: array<f32, 8>, j: u32) -> f32 {
    if (j < 8u) {
        if (PARAMS.sensing == SENSING_RANGE) {
            return heard.strength[j];
        }
        return f32((heard.sensors >> j) & 1u);
    }
    if (j < 11u) {
        return f32((heard.message >> (j - 8u)) & 1u);
    }
    return proximity[j - 11u];
}

// Whether input j is a bit (its rate within the step is then `input_on`
// or σ(0), as the CPU path takes it) rather than a level.
fn input_is_bit(j: u32) -> bool {
    return j < 11u && (j >= 8u || PARAMS.sensing != SENSING_RANGE);
}

fn ctrnn_update(net: ptr<function, Network>, robot: ptr<function, Robot>, heard: Heard, proximity: array<f32, 8>) -> Decision {
    var input_rate: array<f32, INPUTS>;
    for (var j = 0u; j < INPUTS; j++) {
        let x = input_level(heard, proximity, j);
        if (PARAMS.input_rate == 0.0) {
            // Input neurons follow their input within the step: σ(g·x).
            if (input_is_bit(j)) {
                input_rate[j] = select(0.5, (*net).input_on, x != 0.0);
            } else {
                input_rate[j] = sigmoid((*net).gain * x);
            }
        } else {
            // Config `controller.input_tau_s`: y_j ← y_j + k·(g·input_j − y_j), rate σ(y_j).
            var drive = (*net).gain * x;
            if (input_is_bit(j)) {
                drive = select(0.0, (*net).gain, x != 0.0);
            }
            let y = (*robot).input[j];
            (*robot).input[j] = y + PARAMS.input_rate * (drive - y);
            input_rate[j] = sigmoid((*robot).input[j]);
        }
    }
    // Synchronous: every right-hand side sees the inter potentials from before the update.
    var inter_rate: array<f32, INTERS>;
    for (var j = 0u; j < INTERS; j++) {
        inter_rate[j] = sigmoid((*robot).inter[j] + (*net).inter_bias[j]);
    }
    for (var i = 0u; i < INTERS; i++) {
        var rhs = (*net).input_weight[i] * input_rate[0];
        for (var j = 1u; j < INPUTS; j++) {
            rhs = rhs + (*net).input_weight[j * INTERS + i] * input_rate[j];
        }
        for (var j = 0u; j < INTERS; j++) {
            rhs = rhs + (*net).inter_weight[j * INTERS + i] * inter_rate[j];
        }
        let y = (*robot).inter[i];
        (*robot).inter[i] = y + (*net).inter_rate[i] * (rhs - y);
    }
    for (var i = 0u; i < OUTPUTS; i++) {
        var rhs = (*net).output_weight[i] * inter_rate[0];
        for (var j = 1u; j < INTERS; j++) {
            rhs = rhs + (*net).output_weight[j * OUTPUTS + i] * inter_rate[j];
        }
        let y = (*robot).output[i];
        (*robot).output[i] = y + (*net).output_rate[i] * (rhs - y);
    }
    var o: array<f32, OUTPUTS>;
    for (var i = 0u; i < OUTPUTS; i++) {
        o[i] = sigmoid((*robot).output[i] + (*net).output_bias);
    }
    var d: Decision;
    d.command = o[0] * 2.0 - 1.0;
    // Emission and message bits: o_i > 0.5, or y_i > 0.5 (config `controller.emission`).
    var emit = o;
    if (PARAMS.emission == EMIT_ON_POTENTIAL) {
        emit = (*robot).output;
    }
    d.emitting = u32(emit[1] > 0.5);
    d.message = u32(emit[2] > 0.5) | (u32(emit[3] > 0.5) << 1u) | (u32(emit[4] > 0.5) << 2u);
    d.speed = speed_of(o);
    return d;
}
