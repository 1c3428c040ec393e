//! SPEC §5: one trial of LANES groups (same N and layout, each lane its own
//! genotype and trial key), stepped in lockstep. Twin: shaders/trial.wgsl.

use super::channel::{self, Candidate};
use super::ctrnn::{self, NetworkLanes};
use super::fitness::alignment_term;
use super::kinematics::turn;
use super::lanes::{F32s, U32s, LANES};
use super::random::{robot_draw, KeyLanes};
use super::robot::RobotLanes;
use crate::model::random::{initial_heading, slot};
use crate::model::{Geometry, Model, Network, Params, TrialKey};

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
        channel::receive_any(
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
