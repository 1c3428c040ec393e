//! SPEC §4 (and §11's shapes): one forward-Euler step of the CTRNN, and
//! the emission rule. Twin: shaders/ctrnn.wgsl (same loops, one robot per
//! invocation there, LANES groups per call here).

// The loops index several arrays by the spec's neuron numbers, as the shader does.
#![allow(clippy::needless_range_loop)]

use super::lanes::{F32s, Mask};
use super::robot::RobotLanes;
use crate::model::genotype::{Shape, MESSAGE_NEURONS, SENSOR_NEURONS};
use crate::model::params::{EMIT_ON_POTENTIAL, SENSING_RANGE};
use crate::model::sigmoid::sigmoid;
use crate::model::{Network, Params};

/// A `Network` per lane, field by field; every lane's network has `shape`.
pub struct NetworkLanes {
    pub shape: Shape,
    pub input_weight: Vec<F32s>,
    pub inter_weight: Vec<F32s>,
    pub output_weight: Vec<F32s>,
    pub inter_rate: Vec<F32s>,
    pub output_rate: Vec<F32s>,
    pub inter_bias: Vec<F32s>,
    pub output_bias: F32s,
    pub gain: F32s,
    pub input_on: F32s,
}

impl NetworkLanes {
    pub fn new(nets: &[&Network; super::lanes::LANES]) -> Self {
        let shape = nets[0].shape;
        assert!(
            nets.iter().all(|n| n.shape == shape),
            "one model, one shape"
        );
        let lane = |f: &dyn Fn(&Network) -> f32| F32s(std::array::from_fn(|l| f(nets[l])));
        let lanes = |f: &dyn Fn(&Network) -> &[f32]| -> Vec<F32s> {
            (0..f(nets[0]).len()).map(|i| lane(&|n| f(n)[i])).collect()
        };
        NetworkLanes {
            shape,
            input_weight: lanes(&|n| &n.input_weight),
            inter_weight: lanes(&|n| &n.inter_weight),
            output_weight: lanes(&|n| &n.output_weight),
            inter_rate: lanes(&|n| &n.inter_rate),
            output_rate: lanes(&|n| &n.output_rate),
            inter_bias: lanes(&|n| &n.inter_bias),
            output_bias: lane(&|n| n.output_bias),
            gain: lane(&|n| n.gain),
            input_on: lane(&|n| n.input_on),
        }
    }
}

#[inline(always)]
fn sigmoids(x: F32s) -> F32s {
    x.map(sigmoid)
}

/// What input neuron j reads this step: a bit, or a level in [0, 1]
/// (under range sensing a sensor's I_S, and the proximity readings P1..P8;
/// SPEC §11).
#[derive(Clone, Copy)]
enum Input {
    Bit(Mask),
    Level(F32s),
}

#[inline(always)]
fn input(params: &Params, robot: &RobotLanes, j: usize) -> Input {
    if j < SENSOR_NEURONS {
        if params.sensing == SENSING_RANGE {
            return Input::Level(robot.strength[j]);
        }
        return Input::Bit(robot.sensors.bit(j as u32));
    }
    if j < SENSOR_NEURONS + MESSAGE_NEURONS {
        return Input::Bit(robot.message_in.bit((j - SENSOR_NEURONS) as u32));
    }
    Input::Level(robot.proximity[j - SENSOR_NEURONS - MESSAGE_NEURONS])
}

/// Reads the robot's inputs of this step, updates its potentials, and
/// sets its wheel command and what it emits next step. The paper's shape
/// runs with its counts as constants, so that every loop unrolls as it did
/// before the shape was a config's (SPEC §11); any other with them read at
/// run time.
#[inline(always)]
pub fn update(params: &Params, net: &NetworkLanes, robot: &mut RobotLanes) {
    const P: Shape = Shape::PAPER;
    const X: Shape = Shape::PROXIMITY;
    if net.shape == P {
        step::<{ P.inputs }, { P.inters }, { P.outputs }>(params, net, robot, P);
    } else if net.shape == X {
        step::<{ X.inputs }, { X.inters }, { X.outputs }>(params, net, robot, X);
    } else {
        step::<0, 0, 0>(params, net, robot, net.shape);
    }
}

/// `update` for a network of `I`, `H` and `O` neurons, or where they are
/// 0, of `shape`'s.
#[inline(always)]
fn step<const I: usize, const H: usize, const O: usize>(
    params: &Params,
    net: &NetworkLanes,
    robot: &mut RobotLanes,
    shape: Shape,
) {
    // (Loops rather than closures: a closure may be compiled out of line,
    // without the caller's AVX2.)
    let pick = |fixed: usize, given: usize| if fixed > 0 { fixed } else { given };
    let n_in = pick(I, shape.inputs);
    let h = pick(H, shape.inters);
    let n_out = pick(O, shape.outputs);
    assert!(
        net.input_weight.len() >= n_in * h
            && net.inter_weight.len() >= h * h
            && net.output_weight.len() >= h * n_out
            && net.inter_rate.len() >= h
            && net.inter_bias.len() >= h
            && net.output_rate.len() >= n_out
    );
    let half = F32s::splat(0.5);
    let zero = F32s::splat(0.0);
    let mut input_rate = [half; Shape::LARGEST.inputs];
    if params.input_rate == 0.0 {
        // Input neurons follow their input within the step: σ(g·x), where
        // a bit's σ(g·1) is `input_on` and σ(0) = 0.5.
        for j in 0..n_in {
            input_rate[j] = match input(params, robot, j) {
                Input::Bit(on) => on.select(net.input_on, half),
                Input::Level(x) => sigmoids(net.gain * x),
            };
        }
    } else {
        // Config `controller.input_tau_s`: y_j ← y_j + k·(g·input_j − y_j), rate σ(y_j).
        let k = F32s::splat(params.input_rate);
        for j in 0..n_in {
            let drive = match input(params, robot, j) {
                Input::Bit(on) => on.select(net.gain, zero),
                Input::Level(x) => net.gain * x,
            };
            let y = robot.input[j];
            robot.input[j] = y + k * (drive - y);
            input_rate[j] = sigmoids(robot.input[j]);
        }
    }
    // Synchronous: every right-hand side sees the inter potentials from before the update.
    let mut inter_rate = [half; Shape::LARGEST.inters];
    for j in 0..h {
        inter_rate[j] = sigmoids(robot.inter[j] + net.inter_bias[j]);
    }

    for i in 0..h {
        let mut rhs = net.input_weight[i] * input_rate[0];
        for j in 1..n_in {
            rhs = rhs + net.input_weight[j * h + i] * input_rate[j];
        }
        for j in 0..h {
            rhs = rhs + net.inter_weight[j * h + i] * inter_rate[j];
        }
        let y = robot.inter[i];
        robot.inter[i] = y + net.inter_rate[i] * (rhs - y);
    }
    for i in 0..n_out {
        let mut rhs = net.output_weight[i] * inter_rate[0];
        for j in 1..h {
            rhs = rhs + net.output_weight[j * n_out + i] * inter_rate[j];
        }
        let y = robot.output[i];
        robot.output[i] = y + net.output_rate[i] * (rhs - y);
    }

    let mut o = [half; Shape::LARGEST.outputs];
    for i in 0..n_out {
        o[i] = sigmoids(robot.output[i] + net.output_bias);
    }
    robot.command = o[0] * 2.0 - 1.0;
    if n_out > Shape::PAPER.outputs {
        robot.speed = o[Shape::PAPER.outputs].map(crate::model::motion::speed_share);
    }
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
