//! The state of one robot in each of LANES groups: what every CPU stage
//! reads and writes (SPEC §4–5). A leaf: it imports no stage.

use super::lanes::{F32s, Mask, U32s};
use crate::model::genotype::{Shape, PROXIMITY_NEURONS, SENSOR_NEURONS};
use crate::model::record::{StepRecord, BLOCKED};

/// One robot in each of the LANES groups. Mirrors `RobotState` in
/// shaders/trial.wgsl, plus what a trace reads of the last step.
#[derive(Clone, Copy, Debug)]
pub struct RobotLanes {
    pub heading: F32s,
    /// Potentials of the I input neurons where they have a time constant
    /// (config `controller.input_tau_s`; unused otherwise). Each array
    /// holds room for the largest shape; the network's own shape says how
    /// much of it is used (SPEC §11).
    pub input: [F32s; Shape::LARGEST.inputs],
    /// Potentials of the H inters and the O outputs; all 0 at the start.
    pub inter: [F32s; Shape::LARGEST.inters],
    pub output: [F32s; Shape::LARGEST.outputs],
    /// Whether the robot emits at the next step, and its 3 message bits.
    pub emitting: Mask,
    pub message_out: U32s,
    /// The latched message input M_1..M_3 (bit j−1 is M_j).
    pub message_in: U32s,
    /// This step's sensor bits (bit i is S_{i+1}).
    pub sensors: U32s,
    /// Under `channel.sensing = range`, this step's I_S1..I_S8 (SPEC §11).
    pub strength: [F32s; SENSOR_NEURONS],
    /// With proximity sensors, this step's readings x_1..x_8 (SPEC §11).
    pub proximity: [F32s; PROXIMITY_NEURONS],
    /// Whom it received from this step: bit s for sender s < 32 (for traces).
    pub senders: U32s,
    /// This step's wheel command c ∈ [−1, 1] before motor noise.
    pub command: F32s,
    /// This step's speed output o_s as the step reads it (1 without one;
    /// SPEC §11).
    pub speed: F32s,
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
            strength: self.strength.map(|s| s.0[l]),
            proximity: self.proximity.map(|p| p.0[l]),
            speed: self.speed.0[l],
        }
    }

    /// Lane `l`'s I input, H inter and O output potentials (SPEC §4,
    /// §11), as `RecordedStep::potentials` holds a robot's.
    pub fn potentials(&self, l: usize, shape: Shape) -> impl Iterator<Item = f32> + '_ {
        let (input, inter, output) = (
            &self.input[..shape.inputs],
            &self.inter[..shape.inters],
            &self.output[..shape.outputs],
        );
        input.iter().chain(inter).chain(output).map(move |y| y.0[l])
    }

    /// SPEC §5 step 1: at `heading` and the centre (`x`, `y`), every
    /// potential 0, silent.
    pub fn at_start(heading: F32s, x: F32s, y: F32s) -> RobotLanes {
        RobotLanes {
            heading,
            input: [F32s::splat(0.0); Shape::LARGEST.inputs],
            inter: [F32s::splat(0.0); Shape::LARGEST.inters],
            output: [F32s::splat(0.0); Shape::LARGEST.outputs],
            emitting: Mask::splat(false),
            message_out: U32s::splat(0),
            message_in: U32s::splat(0),
            sensors: U32s::splat(0),
            strength: [F32s::splat(0.0); SENSOR_NEURONS],
            proximity: [F32s::splat(0.0); PROXIMITY_NEURONS],
            senders: U32s::splat(0),
            command: F32s::splat(0.0),
            speed: F32s::splat(1.0),
            x,
            y,
            blocked: Mask::splat(false),
        }
    }
}
