//! SPEC §4 (and §11's shapes): one forward-Euler step of the CTRNN, and
//! the emission rule. Twin: shaders/ctrnn.wgsl (same loops, one robot per
//! invocation there, LANES groups per call here).

// The loops index several arrays by the spec's neuron numbers, as the shader does.
#![allow(clippy::needless_range_loop)]

use super::lanes::{each, F32s, Mask, LANES};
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

/// What an input neuron reads this step: a bit, or a level in [0, 1]
/// (under range sensing a sensor's I_S, and the proximity readings
/// P1..P8; SPEC §11).
#[derive(Clone, Copy)]
enum Input {
    Bit(Mask),
    Level(F32s),
}

/// Input neuron j's rate this step, reading `x`: σ(g·x) where the input
/// neurons follow their input within the step (a bit's σ(g·1) is
/// `input_on`, σ(0) = 0.5); with config `controller.input_tau_s`
/// (`INTEGRATE`), σ(y_j) after y_j ← y_j + k·(g·x − y_j), `y` being y_j.
#[inline(always)]
fn input_rate<const INTEGRATE: bool>(
    params: &Params,
    net: &NetworkLanes,
    y: &mut F32s,
    x: Input,
) -> F32s {
    if !INTEGRATE {
        return match x {
            Input::Bit(on) => on.select(net.input_on, F32s::splat(0.5)),
            Input::Level(x) => sigmoids(net.gain * x),
        };
    }
    let drive = match x {
        Input::Bit(on) => on.select(net.gain, F32s::splat(0.0)),
        Input::Level(x) => net.gain * x,
    };
    *y = *y + F32s::splat(params.input_rate) * (drive - *y);
    sigmoids(*y)
}

/// The rates of the first `n_in` input neurons (of `I`), in three loops,
/// one per kind of input, so that each unrolls with its kind known (SPEC
/// §4, §11: S1..S8, M1..M3, P1..P8).
#[inline(always)]
fn input_rates<const I: usize, const RANGE: bool, const INTEGRATE: bool>(
    params: &Params,
    net: &NetworkLanes,
    robot: &mut RobotLanes,
    n_in: usize,
) -> [F32s; I] {
    const S: usize = SENSOR_NEURONS;
    const M: usize = MESSAGE_NEURONS;
    let mut rate = [F32s::splat(0.5); I];
    for j in 0..S {
        let x = if RANGE {
            Input::Level(robot.strength[j])
        } else {
            Input::Bit(robot.sensors.bit(j as u32))
        };
        rate[j] = input_rate::<INTEGRATE>(params, net, &mut robot.input[j], x);
    }
    for j in 0..M {
        let x = Input::Bit(robot.message_in.bit(j as u32));
        rate[S + j] = input_rate::<INTEGRATE>(params, net, &mut robot.input[S + j], x);
    }
    for j in S + M..n_in {
        let x = Input::Level(robot.proximity[j - S - M]);
        rate[j] = input_rate::<INTEGRATE>(params, net, &mut robot.input[j], x);
    }
    rate
}

/// `table[k]` unchecked.
///
/// # Safety
/// `k` is below `table.len()`.
#[inline(always)]
unsafe fn weight(table: &[F32s], k: usize) -> F32s {
    debug_assert!(k < table.len());
    // SAFETY: the caller's.
    unsafe { *table.get_unchecked(k) }
}

/// Reads the robot's inputs of this step, updates its potentials, and
/// sets its wheel command and what it emits next step.
///
/// The paper's shape and its proximity twin run with their neuron counts
/// and the sensing kind as constants, so that every loop unrolls over
/// arrays of its exact length, as before the shape was a config's (SPEC
/// §11); any other shape runs with its counts read at run time, in arrays
/// of the largest. A caller that steps many robots of one model chooses
/// once and calls `step` itself (`TrialLanes::run`).
#[inline(always)]
pub fn update(params: &Params, net: &NetworkLanes, robot: &mut RobotLanes) {
    const P: Shape = Shape::PAPER;
    const X: Shape = Shape::PROXIMITY;
    const L: Shape = Shape::LARGEST;
    let range = params.sensing == SENSING_RANGE;
    match (net.shape, range) {
        (P, false) => step::<{ P.inputs }, { P.inters }, { P.outputs }, false>(params, net, robot),
        (P, true) => step::<{ P.inputs }, { P.inters }, { P.outputs }, true>(params, net, robot),
        (X, false) => step::<{ X.inputs }, { X.inters }, { X.outputs }, false>(params, net, robot),
        (X, true) => step::<{ X.inputs }, { X.inters }, { X.outputs }, true>(params, net, robot),
        (_, false) => step::<{ L.inputs }, { L.inters }, { L.outputs }, false>(params, net, robot),
        (_, true) => step::<{ L.inputs }, { L.inters }, { L.outputs }, true>(params, net, robot),
    }
}

/// `update` for a network held in arrays of `I`, `H` and `O` neurons:
/// exactly its shape's (the counts are then constants), or the largest
/// shape's (the network's own counts read at run time); `RANGE`: whether
/// `params.sensing` is SENSING_RANGE.
#[inline(always)]
pub(in crate::cpu) fn step<const I: usize, const H: usize, const O: usize, const RANGE: bool>(
    params: &Params,
    net: &NetworkLanes,
    robot: &mut RobotLanes,
) {
    let arrays = Shape {
        inputs: I,
        inters: H,
        outputs: O,
    };
    let shape = if arrays == Shape::LARGEST {
        net.shape
    } else {
        debug_assert_eq!(net.shape, arrays);
        arrays
    };
    // (Loops rather than closures: a closure may be compiled out of line,
    // without the caller's AVX2.)
    let (n_in, h, n_out) = (shape.inputs, shape.inters, shape.outputs);
    assert!(
        n_in <= I
            && h <= H
            && n_out <= O
            && net.input_weight.len() >= n_in * h
            && net.inter_weight.len() >= h * h
            && net.output_weight.len() >= h * n_out
            && net.inter_rate.len() >= h
            && net.inter_bias.len() >= h
            && net.output_rate.len() >= n_out
    );
    let half = F32s::splat(0.5);
    let rate = if params.input_rate == 0.0 {
        input_rates::<I, RANGE, false>(params, net, robot, n_in)
    } else {
        input_rates::<I, RANGE, true>(params, net, robot, n_in)
    };
    // Synchronous: every right-hand side sees the inter potentials from before the update.
    // The inter rates in two passes of half the lanes: with AVX2 an
    // `F32s` is two registers, and the sigmoids of both halves at once
    // with their constants do not fit 16 (PERFORMANCE.md, issue 47).
    let mut inter_rate = [half; H];
    for first in [0, LANES / 2] {
        for j in 0..h {
            for l in first..first + LANES / 2 {
                inter_rate[j].0[l] = sigmoid(robot.inter[j].0[l] + net.inter_bias[j].0[l]);
            }
        }
    }

    // SAFETY (every `weight` below): the index is j·h + i (or j·n_out + i)
    // with j below n_in (or h) and i below h (or n_out), so below the
    // table's length, which the assert above checked. The compiler cannot
    // prove that product bound itself, and at run-time counts (H = 12)
    // its checks cost a sixth of the robot-step.
    for i in 0..h {
        let mut rhs = unsafe { weight(&net.input_weight, i) } * rate[0];
        for j in 1..n_in {
            rhs = rhs + unsafe { weight(&net.input_weight, j * h + i) } * rate[j];
        }
        for j in 0..h {
            rhs = rhs + unsafe { weight(&net.inter_weight, j * h + i) } * inter_rate[j];
        }
        let y = robot.inter[i];
        robot.inter[i] = y + net.inter_rate[i] * (rhs - y);
    }
    for i in 0..n_out {
        let mut rhs = unsafe { weight(&net.output_weight, i) } * inter_rate[0];
        for j in 1..h {
            rhs = rhs + unsafe { weight(&net.output_weight, j * n_out + i) } * inter_rate[j];
        }
        let y = robot.output[i];
        robot.output[i] = y + net.output_rate[i] * (rhs - y);
    }

    let mut o = [half; O];
    for i in 0..n_out {
        o[i] = sigmoids(robot.output[i] + net.output_bias);
    }
    robot.command = o[0] * 2.0 - 1.0;
    if n_out > Shape::PAPER.outputs {
        robot.speed = o[Shape::PAPER.outputs].map(crate::model::motion::speed_share);
    }
    // Emission and message bits: o_i > 0.5, or y_i > 0.5 (config `controller.emission`).
    let emit: [F32s; 5] = if params.emission == EMIT_ON_POTENTIAL {
        each(|i| robot.output[i])
    } else {
        each(|i| o[i])
    };
    robot.emitting = emit[1].gt(half);
    robot.message_out = emit[2].gt(half).to_u32()
        | (emit[3].gt(half).to_u32().map(|b| b << 1))
        | (emit[4].gt(half).to_u32().map(|b| b << 2));
}
