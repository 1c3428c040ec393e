// SPEC §4: one forward-Euler step of the CTRNN, and the emission rule.
// Twin: src/cpu/ctrnn.rs.

// Mirrors `gpu_align::model::Network`.
struct Network {
    input_weight: array<f32, 77>,
    inter_weight: array<f32, 49>,
    output_weight: array<f32, 35>,
    inter_rate: array<f32, 7>,
    output_rate: array<f32, 5>,
    inter_bias: array<f32, 7>,
    output_bias: f32,
    gain: f32,
    input_on: f32,
}

// What the network decides this step.
struct Decision {
    command: f32,
    emitting: u32,
    message: u32,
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

fn ctrnn_update(net: ptr<function, Network>, robot: ptr<function, Robot>, sensors: u32, message_in: u32) -> Decision {
    var input_rate: array<f32, 11>;
    // The 11 input bits: S1..S8, then M1..M3.
    let inputs = sensors | (message_in << 8u);
    if (PARAMS.input_rate == 0.0) {
        // Input neurons follow their input within the step: σ(g·1) or σ(0).
        for (var j = 0u; j < 11u; j++) {
            input_rate[j] = select(0.5, (*net).input_on, ((inputs >> j) & 1u) != 0u);
        }
    } else {
        // Config `controller.input_tau_s`: y_j ← y_j + k·(g·input_j − y_j), rate σ(y_j).
        for (var j = 0u; j < 11u; j++) {
            let y = (*robot).input[j];
            let drive = select(0.0, (*net).gain, ((inputs >> j) & 1u) != 0u);
            (*robot).input[j] = y + PARAMS.input_rate * (drive - y);
            input_rate[j] = sigmoid((*robot).input[j]);
        }
    }
    // Synchronous: every right-hand side sees the inter potentials from before the update.
    var inter_rate: array<f32, 7>;
    for (var j = 0u; j < 7u; j++) {
        inter_rate[j] = sigmoid((*robot).inter[j] + (*net).inter_bias[j]);
    }
    for (var i = 0u; i < 7u; i++) {
        var rhs = (*net).input_weight[i] * input_rate[0];
        for (var j = 1u; j < 11u; j++) {
            rhs = rhs + (*net).input_weight[j * 7u + i] * input_rate[j];
        }
        for (var j = 0u; j < 7u; j++) {
            rhs = rhs + (*net).inter_weight[j * 7u + i] * inter_rate[j];
        }
        let y = (*robot).inter[i];
        (*robot).inter[i] = y + (*net).inter_rate[i] * (rhs - y);
    }
    for (var i = 0u; i < 5u; i++) {
        var rhs = (*net).output_weight[i] * inter_rate[0];
        for (var j = 1u; j < 7u; j++) {
            rhs = rhs + (*net).output_weight[j * 5u + i] * inter_rate[j];
        }
        let y = (*robot).output[i];
        (*robot).output[i] = y + (*net).output_rate[i] * (rhs - y);
    }
    var o: array<f32, 5>;
    for (var i = 0u; i < 5u; i++) {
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
    return d;
}
