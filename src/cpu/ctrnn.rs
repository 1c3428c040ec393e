//! SPEC §4: one forward-Euler step of the CTRNN, and the emission rule.
//! Twin: shaders/ctrnn.wgsl (same loops, one robot per invocation there,
//! LANES groups per call here).

// The loops index several arrays by the spec's neuron numbers, as the shader does.
#![allow(clippy::needless_range_loop)]

use super::lanes::F32s;
use super::robot::RobotLanes;
use crate::model::genotype::{
    INPUT_NEURONS, INTER_NEURONS, MESSAGE_NEURONS, OUTPUT_NEURONS, SENSOR_NEURONS,
};
use crate::model::params::EMIT_ON_POTENTIAL;
use crate::model::sigmoid::sigmoid;
use crate::model::{Network, Params};

/// A `Network` per lane, field by field.
pub struct NetworkLanes {
    pub input_weight: [F32s; INPUT_NEURONS * INTER_NEURONS],
    pub inter_weight: [F32s; INTER_NEURONS * INTER_NEURONS],
    pub output_weight: [F32s; INTER_NEURONS * OUTPUT_NEURONS],
    pub inter_rate: [F32s; INTER_NEURONS],
    pub output_rate: [F32s; OUTPUT_NEURONS],
    pub inter_bias: [F32s; INTER_NEURONS],
    pub output_bias: F32s,
    pub gain: F32s,
    pub input_on: F32s,
}

impl NetworkLanes {
    pub fn new(nets: &[&Network; super::lanes::LANES]) -> Self {
        let lanes = |f: &dyn Fn(&Network) -> f32| F32s(std::array::from_fn(|l| f(nets[l])));
        NetworkLanes {
            input_weight: std::array::from_fn(|i| lanes(&|n| n.input_weight[i])),
            inter_weight: std::array::from_fn(|i| lanes(&|n| n.inter_weight[i])),
            output_weight: std::array::from_fn(|i| lanes(&|n| n.output_weight[i])),
            inter_rate: std::array::from_fn(|i| lanes(&|n| n.inter_rate[i])),
            output_rate: std::array::from_fn(|i| lanes(&|n| n.output_rate[i])),
            inter_bias: std::array::from_fn(|i| lanes(&|n| n.inter_bias[i])),
            output_bias: lanes(&|n| n.output_bias),
            gain: lanes(&|n| n.gain),
            input_on: lanes(&|n| n.input_on),
        }
    }
}

#[inline(always)]
fn sigmoids(x: F32s) -> F32s {
    x.map(sigmoid)
}

/// Reads the robot's sensor and message inputs of this step, updates its
/// potentials, and sets its wheel command and what it emits next step.
#[inline(always)]
pub fn update(params: &Params, net: &NetworkLanes, robot: &mut RobotLanes) {
    // (Loops rather than closures: a closure may be compiled out of line,
    // without the caller's AVX2.)
    let half = F32s::splat(0.5);
    let mut input_rate = [half; INPUT_NEURONS];
    if params.input_rate == 0.0 {
        // Input neurons follow their input within the step: σ(g·1) or σ(0).
        for j in 0..SENSOR_NEURONS {
            input_rate[j] = robot.sensors.bit(j as u32).select(net.input_on, half);
        }
        for j in 0..MESSAGE_NEURONS {
            input_rate[SENSOR_NEURONS + j] =
                robot.message_in.bit(j as u32).select(net.input_on, half);
        }
    } else {
        // Config `controller.input_tau_s`: y_j ← y_j + k·(g·input_j − y_j), rate σ(y_j).
        let k = F32s::splat(params.input_rate);
        let zero = F32s::splat(0.0);
        for j in 0..INPUT_NEURONS {
            let on = if j < SENSOR_NEURONS {
                robot.sensors.bit(j as u32)
            } else {
                robot.message_in.bit((j - SENSOR_NEURONS) as u32)
            };
            let y = robot.input[j];
            robot.input[j] = y + k * (on.select(net.gain, zero) - y);
            input_rate[j] = sigmoids(robot.input[j]);
        }
    }
    // Synchronous: every right-hand side sees the inter potentials from before the update.
    let mut inter_rate = [half; INTER_NEURONS];
    for j in 0..INTER_NEURONS {
        inter_rate[j] = sigmoids(robot.inter[j] + net.inter_bias[j]);
    }

    for i in 0..INTER_NEURONS {
        let mut rhs = net.input_weight[i] * input_rate[0];
        for j in 1..INPUT_NEURONS {
            rhs = rhs + net.input_weight[j * INTER_NEURONS + i] * input_rate[j];
        }
        for j in 0..INTER_NEURONS {
            rhs = rhs + net.inter_weight[j * INTER_NEURONS + i] * inter_rate[j];
        }
        let y = robot.inter[i];
        robot.inter[i] = y + net.inter_rate[i] * (rhs - y);
    }
    for i in 0..OUTPUT_NEURONS {
        let mut rhs = net.output_weight[i] * inter_rate[0];
        for j in 1..INTER_NEURONS {
            rhs = rhs + net.output_weight[j * OUTPUT_NEURONS + i] * inter_rate[j];
        }
        let y = robot.output[i];
        robot.output[i] = y + net.output_rate[i] * (rhs - y);
    }

    let mut o = [half; OUTPUT_NEURONS];
    for i in 0..OUTPUT_NEURONS {
        o[i] = sigmoids(robot.output[i] + net.output_bias);
    }
    robot.command = o[0] * 2.0 - 1.0;
    // Emission and message bits: o_i > 0.5, or y_i > 0.5 (config `controller.emission`).
    let emit = if params.emission == EMIT_ON_POTENTIAL {
        robot.output
    } else {
        o
    };
    robot.emitting = emit[1].gt(half);
    robot.message_out = emit[2].gt(half).to_u32()
        | (emit[3].gt(half).to_u32().map(|b| b << 1))
        | (emit[4].gt(half).to_u32().map(|b| b << 2));
}
