//! One trial step by step (SPEC §5, §7): what each robot sent, sensed and
//! commanded, with H_t and polarisation of every step.

use serde::Serialize;

use crate::cpu::lanes::LANES;
use crate::cpu::trial::TrialLanes;
use crate::model::metrics::{alignment, heading_spread, polarisation};
use crate::model::{Model, Network, TrialKey};

/// One robot at one step; the CSV row of `gpu-align trace`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceRow {
    pub step: u32,
    pub robot: u32,
    /// θ(t + 1), after the step, in radians.
    pub heading: f32,
    /// Whether it emitted at step t, and the bits m1..m3 of that message.
    pub emitted: u8,
    pub m1: u8,
    pub m2: u8,
    pub m3: u8,
    /// Sensor bits S1..S8 of step t.
    pub s1: u8,
    pub s2: u8,
    pub s3: u8,
    pub s4: u8,
    pub s5: u8,
    pub s6: u8,
    pub s7: u8,
    pub s8: u8,
    /// The message inputs M1..M3 after step t's reception (latched).
    pub in1: u8,
    pub in2: u8,
    pub in3: u8,
    /// The right-wheel command c ∈ [−1, 1] before motor noise.
    pub command: f32,
    /// H_t and P of the group on θ(t + 1), repeated on each robot's row.
    pub spread: f32,
    pub polarisation: f32,
}

pub struct Trace {
    pub rows: Vec<TraceRow>,
    /// F_e recomputed from the trace's own H_t.
    pub fitness: f32,
}

/// Runs one trial of one genotype on the CPU path and records every step.
pub fn trace(model: &Model, network: &Network, key: TrialKey) -> Trace {
    let nets = [network; LANES];
    let mut trial = TrialLanes::new(&model.params, &model.geometry, &nets, &[key; LANES]);
    let n = model.params.robots as usize;
    let steps = model.params.steps;
    let mut rows = Vec::with_capacity(n * steps as usize);
    let mut fitness_sum = 0.0f32;
    let bit = |x: u32, i: u32| ((x >> i) & 1) as u8;
    for t in 0..steps {
        let sent: Vec<(bool, u32)> = trial
            .robots()
            .iter()
            .map(|r| (r.emitting.0[0], r.message_out.0[0]))
            .collect();
        trial.step(t);
        let headings: Vec<f32> = trial.robots().iter().map(|r| r.heading.0[0]).collect();
        let spread = heading_spread(&headings, model.config.fitness.pairs);
        let p = polarisation(&headings);
        if t >= steps / 2 {
            fitness_sum += alignment(spread);
        }
        for (i, robot) in trial.robots().iter().enumerate() {
            let (emitted, message) = sent[i];
            let (s, m) = (robot.sensors.0[0], robot.message_in.0[0]);
            let m_out = if emitted { message } else { 0 };
            rows.push(TraceRow {
                step: t,
                robot: i as u32,
                heading: headings[i],
                emitted: emitted as u8,
                m1: bit(m_out, 0),
                m2: bit(m_out, 1),
                m3: bit(m_out, 2),
                s1: bit(s, 0),
                s2: bit(s, 1),
                s3: bit(s, 2),
                s4: bit(s, 3),
                s5: bit(s, 4),
                s6: bit(s, 5),
                s7: bit(s, 6),
                s8: bit(s, 7),
                in1: bit(m, 0),
                in2: bit(m, 1),
                in3: bit(m, 2),
                command: robot.command.0[0],
                spread,
                polarisation: p,
            });
        }
    }
    Trace {
        rows,
        fitness: fitness_sum / (steps / 2) as f32,
    }
}

/// SPEC §7: P(θ(0)), then P after every 5 steps, θ(5k) for 5k ≤ T.
pub fn polarisation_series(model: &Model, network: &Network, key: TrialKey) -> Vec<f32> {
    let nets = [network; LANES];
    let mut trial = TrialLanes::new(&model.params, &model.geometry, &nets, &[key; LANES]);
    let headings = |trial: &TrialLanes| trial.robots().iter().map(|r| r.heading.0[0]).collect::<Vec<_>>();
    let mut series = vec![polarisation(&headings(&trial))];
    for t in 0..model.params.steps {
        trial.step(t);
        if (t + 1) % 5 == 0 {
            series.push(polarisation(&headings(&trial)));
        }
    }
    series
}
