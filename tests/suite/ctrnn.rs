//! SPEC §4: the lane-vectorised CTRNN step against a one-robot version
//! written straight from the spec's equations with its 1-based numbering.

// `rhs = rhs + …` spells out the summation order the spec fixes.
#![allow(clippy::assign_op_pattern)]

use gpu_align::cpu::ctrnn::{update, NetworkLanes};
use gpu_align::cpu::lanes::{U32s, LANES};
use gpu_align::model::params::EMIT_ON_POTENTIAL;
use gpu_align::model::sigmoid::sigmoid;
use gpu_align::model::{Network, Params};

use crate::util::{model, random_genotype, robot};

struct Neurons {
    y: [f32; 24], // 1-based as in the spec: y[1..=11] inputs (with a time constant), y[12..=23]
}

/// τ_i ẏ_i = −y_i + Σ_j w_ji σ(·), forward Euler, synchronous. The inputs
/// follow their bits within the step, or with `params.input_rate` k:
/// y_j ← y_j + k·(g·bit − y_j); emission reads o_i or, by
/// `params.emission`, the potentials y_i.
fn reference_step(
    params: &Params,
    net: &Network,
    n: &mut Neurons,
    sensors: u32,
    message: u32,
) -> ([f32; 5], bool, u32) {
    let bit = |j: usize| {
        if j <= 8 {
            (sensors >> (j - 1)) & 1
        } else {
            (message >> (j - 9)) & 1
        }
    };
    let k = params.input_rate;
    for j in 1..=11 {
        let drive = if bit(j) == 1 { net.gain } else { 0.0 };
        n.y[j] = n.y[j] + k * (drive - n.y[j]);
    }
    let rates: [f32; 12] = std::array::from_fn(|j| {
        if j == 0 {
            0.0
        } else if k != 0.0 {
            sigmoid(n.y[j])
        } else if bit(j) == 1 {
            net.input_on
        } else {
            0.5
        }
    });
    let input = |j: usize| rates[j];
    let inter = |y: &[f32; 24], j: usize| sigmoid(y[j] + net.inter_bias[j - 12]);
    let old = n.y;
    for i in 12..=18 {
        let mut rhs = net.w_input(1, i) * input(1);
        for j in 2..=11 {
            rhs = rhs + net.w_input(j, i) * input(j);
        }
        for j in 12..=18 {
            rhs = rhs + net.w_inter(j, i) * inter(&old, j);
        }
        n.y[i] = old[i] + net.inter_rate[i - 12] * (rhs - old[i]);
    }
    for i in 19..=23 {
        let mut rhs = net.w_output(12, i) * inter(&old, 12);
        for j in 13..=18 {
            rhs = rhs + net.w_output(j, i) * inter(&old, j);
        }
        n.y[i] = old[i] + net.output_rate[i - 19] * (rhs - old[i]);
    }
    let o: [f32; 5] = std::array::from_fn(|k| sigmoid(n.y[19 + k] + net.output_bias));
    let potential: [f32; 5] = std::array::from_fn(|k| n.y[19 + k]);
    let e = if params.emission == EMIT_ON_POTENTIAL {
        potential
    } else {
        o
    };
    let message_out = (e[2] > 0.5) as u32 | ((e[3] > 0.5) as u32) << 1 | ((e[4] > 0.5) as u32) << 2;
    (o, e[1] > 0.5, message_out)
}

#[test]
fn lanes_match_the_equations_bit_for_bit() {
    // The spec's network, then its two config variants (SPEC §9.2, §9.5).
    let spec = model(
        gpu_align::config::Layout::Ring,
        4,
        gpu_align::config::Medium::Slotted,
    );
    let mut slow_inputs = spec.config.clone();
    slow_inputs.controller.input_tau_s = Some(0.7);
    let mut on_potential = spec.config.clone();
    on_potential.controller.emission = gpu_align::config::Emission::Potential;
    for config in [spec.config.clone(), slow_inputs, on_potential] {
        let m = gpu_align::model::Model::new(config).unwrap();
        lanes_match_the_equations(&m);
    }
}

fn lanes_match_the_equations(m: &gpu_align::model::Model) {
    let nets: Vec<Network> = (0..LANES as u32)
        .map(|l| m.decode(&random_genotype(100 + l)).unwrap())
        .collect();
    let refs: [&Network; LANES] = std::array::from_fn(|l| &nets[l]);
    let lanes = NetworkLanes::new(&refs);
    let mut state = robot(0.0);
    let mut reference: Vec<Neurons> = (0..LANES).map(|_| Neurons { y: [0.0; 24] }).collect();
    let mut emitted = 0;
    for step in 0..200u32 {
        // Inputs vary per lane and per step.
        let sensors = U32s(std::array::from_fn(|l| (step * 37 + l as u32 * 11) % 256));
        let message = U32s(std::array::from_fn(|l| (step / 3 + l as u32) % 8));
        state.sensors = sensors;
        state.message_in = message;
        update(&m.params, &lanes, &mut state);
        for l in 0..LANES {
            let (o, emits, bits) = reference_step(
                &m.params,
                &nets[l],
                &mut reference[l],
                sensors.0[l],
                message.0[l],
            );
            for k in 0..7 {
                assert_eq!(
                    state.inter[k].0[l],
                    reference[l].y[12 + k],
                    "lane {l} step {step} inter {k}"
                );
            }
            for k in 0..5 {
                assert_eq!(
                    state.output[k].0[l],
                    reference[l].y[19 + k],
                    "lane {l} step {step} output {k}"
                );
            }
            assert_eq!(state.command.0[l], 2.0 * o[0] - 1.0);
            assert_eq!(state.emitting.0[l], emits);
            if emits {
                assert_eq!(state.message_out.0[l], bits);
                emitted += 1;
            }
        }
    }
    assert!(
        emitted > 0,
        "some lane must emit for the emission rule to be checked"
    );
}

#[test]
fn a_sensor_input_reaches_emission_two_steps_later() {
    // One strong path: S1 → inter 12 → output 20, with τ = dt (k = 1) and gain 10.
    // Every weight 0 (gene 0.5) but these. M_1 never fires, so it cancels
    // the drive that a silent S1 (rate 0.5) gives inter 12.
    let mut genes = vec![0.5f32; 182];
    genes[0] = 1.0; // w(1 → 12) = +6
    genes[(9 - 1) * 7] = 0.0; // w(9 → 12) = −6
    genes[126 + 1] = 1.0; // w(12 → 20) = +6
    for g in &mut genes[161..173] {
        *g = 0.0; // τ = dt
    }
    genes[173] = 1.0; // β_12 = −2
    genes[180] = 1.0; // β_o = −2
    genes[181] = 1.0; // g = 10
    let m = model(
        gpu_align::config::Layout::Ring,
        4,
        gpu_align::config::Medium::Slotted,
    );
    let net = m.decode(&gpu_align::Genotype::new(genes).unwrap()).unwrap();
    let lanes = NetworkLanes::new(&[&net; LANES]);
    let mut state = robot(0.0);
    let mut emits = vec![];
    for step in 0..4 {
        state.sensors = U32s::splat(if step == 1 { 1 } else { 0 });
        update(&m.params, &lanes, &mut state);
        emits.push(state.emitting.0[0]);
    }
    // Step 1: the inter rises; step 2: the output follows, so the robot emits at step 3.
    assert_eq!(emits, vec![false, false, true, false]);
}
