//! One trial step by step (SPEC §5, §7): what each robot sent, sensed and
//! commanded, with H_t and polarisation of every step. Either backend
//! records the trial; the rows are made here from its records.

use serde::Serialize;

use crate::error::Result;
use crate::evaluator::{Evaluator, Samples, StepRecord, BLOCKED, SAMPLE_STEPS};
use crate::model::metrics::polarisation;
use crate::model::params::{MESSAGE_HEADING, SENSING_RANGE};
use crate::model::{Genotype, Model, TrialKey};

/// One robot at one step; the CSV row of `gpu-align trace`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceRow {
    pub step: u32,
    pub robot: u32,
    /// θ(t + 1), after the step, in radians.
    pub heading: f32,
    /// Whether it emitted at step t, and the bits m1..m3 of that message (0 if silent).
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
    /// Under heading messages (SPEC §3), the sector 0–7 of the relative
    /// heading that M1..M3 encode (0 aligned, counter-clockwise); empty
    /// under the network's messages.
    pub sector: Option<u8>,
    /// Whom it received from at step t: bit s for robot s (s < 32).
    pub senders: u32,
    /// The right-wheel command c ∈ [−1, 1] before motor noise.
    pub command: f32,
    /// H_t and P of the group on θ(t + 1), repeated on each robot's row.
    pub spread: f32,
    pub polarisation: f32,
    /// Under drive (SPEC §10): the centre p(t + 1) in metres and whether
    /// the step's move was blocked; no columns under spin.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blocked: Option<u8>,
    /// Under `channel.sensing = range` (SPEC §11): I_S1..I_S8 of step t.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub i_s1: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub i_s2: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub i_s3: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub i_s4: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub i_s5: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub i_s6: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub i_s7: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub i_s8: Option<f32>,
    /// With proximity sensors: the readings x_1..x_8 of step t.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p1: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p2: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p3: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p4: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p5: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p6: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p7: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p8: Option<f32>,
    /// Under `controller.speed_output`: o_s as step t's move read it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed: Option<f32>,
}

pub struct Trace {
    pub rows: Vec<TraceRow>,
    /// F_e recomputed from the trace's own H_t.
    pub fitness: f32,
}

/// Records one trial of one genotype on `evaluator` and makes its rows,
/// kept whole (`check_rows` counts them first).
pub fn trace(
    model: &Model,
    evaluator: &mut dyn Evaluator,
    genotype: &Genotype,
    key: TrialKey,
) -> Result<Trace> {
    check_rows(model)?;
    let mut rows = Vec::with_capacity((model.steps() * model.params.robots) as usize);
    let summary = trace_each(model, evaluator, genotype, key, &mut |row| {
        rows.push(row);
        Ok(())
    })?;
    Ok(Trace {
        rows,
        fitness: summary.fitness,
    })
}

/// What a trace sums up besides its rows.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceSummary {
    /// F_e recomputed from the trace's own H_t.
    pub fitness: f32,
    pub messages: MessageSummary,
}

/// Records one trial and hands each row to `each` as it is made, in step
/// order and robot order within a step: what stays in memory is one step.
pub fn trace_each(
    model: &Model,
    evaluator: &mut dyn Evaluator,
    genotype: &Genotype,
    key: TrialKey,
    each: &mut dyn FnMut(TraceRow) -> Result<()>,
) -> Result<TraceSummary> {
    let steps = model.steps();
    let bit = |x: u32, i: u32| ((x >> i) & 1) as u8;
    let headings_sent = model.params.message == MESSAGE_HEADING;
    let drives = model.drives();
    let graded = model.params.sensing == SENSING_RANGE;
    let sees = model.params.proximity_m > 0.0;
    let paced = model.params.speed_output != 0;
    let mut fitness_sum = 0.0f32;
    let mut messages = MessageSummary::default();
    let mut headings = Vec::with_capacity(model.params.robots as usize);
    let (mut centres, mut half) = (vec![], vec![]);
    evaluator.record_each(genotype, key, &mut |t, step| {
        headings.clear();
        headings.extend(step.iter().map(|r| r.heading));
        let spread = model.spread(&headings);
        let p = polarisation(&headings);
        centres.clear();
        centres.extend(step.iter().map(StepRecord::centre));
        if let Some(term) = model.fitness_term(t, &headings, &centres) {
            fitness_sum += term;
        }
        if t + 1 == steps / 2 {
            half.clone_from(&centres);
        }
        for (i, r) in step.iter().enumerate() {
            let emitted = r.flags & 1;
            let sent = if emitted == 1 { r.flags >> 1 } else { 0 };
            let (s, m) = (r.sensors, r.flags >> 4);
            let row = TraceRow {
                step: t,
                robot: i as u32,
                heading: r.heading,
                emitted: emitted as u8,
                m1: bit(sent, 0),
                m2: bit(sent, 1),
                m3: bit(sent, 2),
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
                sector: headings_sent.then(|| sector_of_gray(m & 7) as u8),
                senders: r.senders,
                command: r.command,
                spread,
                polarisation: p,
                x: drives.then_some(r.x),
                y: drives.then_some(r.y),
                blocked: drives.then_some((r.flags & BLOCKED != 0) as u8),
                i_s1: graded.then_some(r.strength[0]),
                i_s2: graded.then_some(r.strength[1]),
                i_s3: graded.then_some(r.strength[2]),
                i_s4: graded.then_some(r.strength[3]),
                i_s5: graded.then_some(r.strength[4]),
                i_s6: graded.then_some(r.strength[5]),
                i_s7: graded.then_some(r.strength[6]),
                i_s8: graded.then_some(r.strength[7]),
                p1: sees.then_some(r.proximity[0]),
                p2: sees.then_some(r.proximity[1]),
                p3: sees.then_some(r.proximity[2]),
                p4: sees.then_some(r.proximity[3]),
                p5: sees.then_some(r.proximity[4]),
                p6: sees.then_some(r.proximity[5]),
                p7: sees.then_some(r.proximity[6]),
                p8: sees.then_some(r.proximity[7]),
                speed: paced.then_some(r.speed),
            };
            messages.add(&row);
            each(row)?;
        }
        Ok(())
    })?;
    Ok(TraceSummary {
        fitness: model.fitness_of(fitness_sum, &half, &centres),
        messages,
    })
}

/// The most bytes the CSV of one trial of `model` takes: its header and
/// a row per robot and step, each at its widest (u32 and f32 columns at
/// their longest spelling, 10 and 15 characters).
pub fn most_csv_bytes(model: &Model) -> u64 {
    const HEADER: u64 = 256;
    // step, senders; robot; heading, command, spread, polarisation, x, y;
    // 16 one-digit columns (emitted … in3, sector, blocked); 25 separators.
    const ROW: u64 = 2 * 10 + 5 + 6 * 15 + 16 + 25;
    HEADER + model.steps() as u64 * model.params.robots as u64 * ROW
}

/// An error (exit 2) unless every row of one trial of `model` fits in
/// memory, for a caller that keeps them all (`trace`).
pub fn check_rows(model: &Model) -> Result<()> {
    let (steps, robots) = (model.steps() as u64, model.params.robots as u64);
    let row = size_of::<TraceRow>() as u64;
    crate::memory::check(
        steps * robots * row,
        &format!("the rows of a trace of {steps} steps × {robots} robots"),
        |limit| format!("at most {} steps fit", limit / (robots * row)),
    )
}

pub fn sector_of_gray(g: u32) -> u32 {
    g ^ (g >> 1) ^ (g >> 2)
}

/// SPEC §7: P(θ(0)), then P after every 5 steps, θ(5k) for 5k ≤ T, from a
/// trial's records.
pub fn polarisation_series(model: &Model, key: TrialKey, records: &[StepRecord]) -> Vec<f32> {
    Samples::from_records(model, key, SAMPLE_STEPS, records)
        .headings
        .iter()
        .map(|h| polarisation(h))
        .collect()
}

/// What the robots of a trace said to each other (the paper's §10 asks
/// whether the messages carry information).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MessageSummary {
    pub robot_steps: u64,
    pub emissions: u64,
    /// Emissions of each 3-bit message, m1 as bit 0.
    pub counts: [u64; 8],
    /// Robot-steps in which a robot received at least one signal.
    pub receptions: u64,
}

impl MessageSummary {
    /// One more robot-step.
    pub fn add(&mut self, row: &TraceRow) {
        if row.emitted == 1 {
            self.counts[(row.m1 | row.m2 << 1 | row.m3 << 2) as usize] += 1;
            self.emissions += 1;
        }
        self.receptions += (row.senders != 0) as u64;
        self.robot_steps += 1;
    }

    pub fn distinct(&self) -> usize {
        self.counts.iter().filter(|&&c| c > 0).count()
    }

    /// Shannon entropy of the emitted messages in bits: 0 when every
    /// emission says the same, 3 when all eight are equally used.
    pub fn entropy_bits(&self) -> f64 {
        let n = self.emissions as f64;
        self.counts
            .iter()
            .filter(|&&c| c > 0)
            .map(|&c| {
                let p = c as f64 / n;
                -p * p.log2()
            })
            .sum::<f64>()
            .max(0.0)
    }

    /// One line: emissions, the messages used and their entropy, receptions.
    pub fn line(&self) -> String {
        let used: Vec<String> = (0..8)
            .filter(|&m| self.counts[m] > 0)
            .map(|m| format!("{m:03b}×{}", self.counts[m]))
            .collect();
        format!(
            "{} emissions in {} robot-steps ({:.1}%); {} distinct message(s) [m3m2m1: {}], entropy {:.3} bits; a signal received in {:.1}% of robot-steps",
            self.emissions,
            self.robot_steps,
            100.0 * self.emissions as f64 / self.robot_steps.max(1) as f64,
            self.distinct(),
            if used.is_empty() { "none".to_owned() } else { used.join(", ") },
            self.entropy_bits(),
            100.0 * self.receptions as f64 / self.robot_steps.max(1) as f64,
        )
    }
}

/// The paper's Fig. 8 for any N: per robot, which sensors are active and
/// when it emits; below, H_t / π.
pub fn trace_chart(model: &Model, trace: &Trace, path: &std::path::Path) -> Result<()> {
    let n = model.params.robots as usize;
    let dt = model.config.arena.dt_s;
    let mut rows: Vec<String> = (1..=8).map(|i| format!("S{i}")).collect();
    rows.push("emit".into());
    let panels = (0..n)
        .map(|i| {
            let events = trace
                .rows
                .iter()
                .filter(|r| r.robot as usize == i)
                .flat_map(|r| {
                    let bits = [r.s1, r.s2, r.s3, r.s4, r.s5, r.s6, r.s7, r.s8, r.emitted];
                    let t = r.step as f64 * dt;
                    bits.into_iter()
                        .enumerate()
                        .filter(|&(_, b)| b == 1)
                        .map(move |(row, _)| (row, t, t + dt))
                })
                .collect();
            (format!("robot {}", i + 1), events)
        })
        .collect();
    let spread = trace
        .rows
        .iter()
        .filter(|r| r.robot == 0)
        .map(|r| {
            (
                (r.step + 1) as f64 * dt,
                r.spread as f64 / std::f64::consts::PI,
            )
        })
        .collect();
    crate::plots::EventChart {
        title: &format!("{n} robots: sensors, emission and H_t / π"),
        rows,
        panels,
        line: ("H_t / π", spread),
        x_label: "time (s)",
        x_range: (0.0, model.steps() as f64 * dt),
    }
    .write_svg(path)
}
