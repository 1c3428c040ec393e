//! SPEC §5: one trial of LANES groups (same N and layout, each lane its own
//! genotype and trial key), stepped in lockstep. Twin: shaders/trial.wgsl.

use super::channel::{self, Candidate};
use super::ctrnn::{self, NetworkLanes};
use super::fitness::alignment_term;
use super::kinematics::turn;
use super::lanes::{F32s, Mask, U32s, LANES};
use super::random::{robot_draw, KeyLanes};
use crate::model::genotype::{INPUT_NEURONS, INTER_NEURONS, OUTPUT_NEURONS};
use crate::model::random::{initial_heading, slot};
use crate::model::{Geometry, Model, Network, Params, TrialKey};

/// One robot in each of the LANES groups. Mirrors `RobotState` in
/// shaders/trial.wgsl, plus what a trace reads of the last step.
#[derive(Clone, Copy, Debug)]
pub struct RobotLanes {
    pub heading: F32s,
    /// Potentials y_1..y_11 where the input neurons have a time constant
    /// (config `controller.input_tau_s`; unused otherwise).
    pub input: [F32s; INPUT_NEURONS],
    /// Potentials y_12..y_18 and y_19..y_23; all 0 at the start.
    pub inter: [F32s; INTER_NEURONS],
    pub output: [F32s; OUTPUT_NEURONS],
    /// Whether the robot emits at the next step, and its 3 message bits.
    pub emitting: Mask,
    pub message_out: U32s,
    /// The latched message input M_1..M_3 (bit j−1 is M_j).
    pub message_in: U32s,
    /// This step's sensor bits (bit i is S_{i+1}).
    pub sensors: U32s,
    /// Whom it received from this step: bit s for sender s < 32 (for traces).
    pub senders: U32s,
    /// This step's wheel command c ∈ [−1, 1] before motor noise.
    pub command: F32s,
}

impl RobotLanes {
    /// SPEC §5 step 1: at `heading`, every potential 0, silent.
    pub fn at_start(heading: F32s) -> RobotLanes {
        RobotLanes {
            heading,
            input: [F32s::splat(0.0); INPUT_NEURONS],
            inter: [F32s::splat(0.0); INTER_NEURONS],
            output: [F32s::splat(0.0); OUTPUT_NEURONS],
            emitting: Mask::splat(false),
            message_out: U32s::splat(0),
            message_in: U32s::splat(0),
            sensors: U32s::splat(0),
            senders: U32s::splat(0),
            command: F32s::splat(0.0),
        }
    }
}

pub struct TrialLanes<'m> {
    params: &'m Params,
    steps: u32,
    geometry: &'m Geometry,
    network: NetworkLanes,
    keys: KeyLanes,
    robots: Vec<RobotLanes>,
    slots: Vec<U32s>,
    motor_draws: Vec<U32s>,
    candidates: Vec<Candidate>,
    fitness_sum: F32s,
}

impl<'m> TrialLanes<'m> {
    pub fn new(model: &'m Model, networks: &[&Network; LANES], keys: &[TrialKey; LANES]) -> Self {
        let (params, geometry) = (&model.params, &model.geometry);
        let n = params.robots as usize;
        let robots = (0..n)
            .map(|i| RobotLanes::at_start(F32s(keys.map(|k| initial_heading(k, i as u32)))))
            .collect();
        TrialLanes {
            params,
            steps: model.steps(),
            geometry,
            network: NetworkLanes::new(networks),
            keys: KeyLanes {
                seed: U32s(keys.map(|k| k.seed)),
                trial: U32s(keys.map(|k| k.trial)),
            },
            robots,
            slots: vec![U32s::splat(0); n],
            motor_draws: vec![U32s::splat(0); n],
            candidates: vec![Candidate::default(); n],
            fitness_sum: F32s::splat(0.0),
        }
    }

    pub fn robots(&self) -> &[RobotLanes] {
        &self.robots
    }

    /// Step `t` of SPEC §5; the headings afterwards are θ(t + 1).
    #[inline(always)]
    pub fn step(&mut self, t: u32) {
        let n = self.robots.len();
        // 1. Who emits was set by the last step's outputs; each emitter draws its slot.
        for i in 0..n {
            let [x, y, _, _] = robot_draw(&self.keys, t, i as u32);
            self.motor_draws[i] = x;
            self.slots[i] = y.map(slot);
        }
        // 2. The channel sets each robot's sensor bits and message.
        channel::receive(
            self.params,
            self.geometry,
            &self.keys,
            t,
            &self.slots,
            &mut self.robots,
            &mut self.candidates,
        );
        // 3–4. The network, then the wheels.
        for (robot, x) in self.robots.iter_mut().zip(&self.motor_draws) {
            ctrnn::update(self.params, &self.network, robot);
            robot.heading = turn(self.params, robot.heading, robot.command, *x);
        }
        // 5. The fitness reads the second half of the trial.
        if t >= self.steps / 2 {
            self.fitness_sum =
                self.fitness_sum + alignment_term(self.params, self.geometry, &self.robots);
        }
    }

    /// F_e of each lane: the mean of 1 − H_t/π over the second half.
    pub fn fitness(&self) -> F32s {
        self.fitness_sum / (self.steps / 2) as f32
    }
}
