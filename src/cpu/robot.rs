//! The state of one robot in each of LANES groups: what every CPU stage
//! reads and writes (SPEC §4–5). A leaf: it imports no stage.

use super::lanes::{F32s, Mask, U32s};
use crate::model::genotype::{INPUT_NEURONS, INTER_NEURONS, OUTPUT_NEURONS};
use crate::model::record::{StepRecord, BLOCKED};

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
    /// The centre (SPEC §10: it changes under drive only).
    pub x: F32s,
    pub y: F32s,
    /// Whether this step's move was blocked (under drive).
    pub blocked: Mask,
}

impl RobotLanes {
    /// What lane `l` sends at the coming step, as `StepRecord::flags`
    /// holds it: bit 0 emits, bits 1–3 its message.
    pub fn sending(&self, l: usize) -> u32 {
        self.emitting.0[l] as u32 | self.message_out.0[l] << 1
    }

    /// Lane `l`'s record of the step just taken; `sent` is what it sent at
    /// that step (`sending`, before the step). Every CPU mapping's records
    /// are made here.
    pub fn record(&self, l: usize, sent: u32) -> StepRecord {
        StepRecord {
            heading: self.heading.0[l],
            command: self.command.0[l],
            sensors: self.sensors.0[l],
            senders: self.senders.0[l],
            flags: sent | self.message_in.0[l] << 4 | if self.blocked.0[l] { BLOCKED } else { 0 },
            x: self.x.0[l],
            y: self.y.0[l],
        }
    }

    /// SPEC §5 step 1: at `heading` and the centre (`x`, `y`), every
    /// potential 0, silent.
    pub fn at_start(heading: F32s, x: F32s, y: F32s) -> RobotLanes {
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
            x,
            y,
            blocked: Mask::splat(false),
        }
    }
}
