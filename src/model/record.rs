//! What either backend records of one robot after one step (a trace's
//! row before it is spelt out): a model type, so that the model's
//! analyses (`flocking`) read it without reaching into the evaluators.

/// One robot after one step, as either backend records it for a trace.
/// Mirrors `StepRecord` in shaders/trial.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct StepRecord {
    /// θ(t + 1).
    pub heading: f32,
    /// The right-wheel command of step t, before motor noise.
    pub command: f32,
    /// Sensor bits of step t (bit i is S_{i+1}).
    pub sensors: u32,
    /// Bit 0: emitted at step t; bits 1–3 the message it would send;
    /// bits 4–6 the latched message input after step t; `BLOCKED`.
    pub flags: u32,
    /// The senders it received from at step t: bit s for robot s (s < 32).
    pub senders: u32,
    /// The centre p(t + 1) (SPEC §10; the layout's under spin).
    pub x: f32,
    pub y: f32,
    /// Under `channel.sensing = range`, I_S1..I_S8 of step t (0 otherwise).
    pub strength: [f32; 8],
    /// With proximity sensors, the readings x_1..x_8 of step t (0 otherwise).
    pub proximity: [f32; 8],
    /// Under `controller.speed_output`, o_s as step t's move read it (1
    /// otherwise; SPEC §11).
    pub speed: f32,
}

/// `StepRecord::flags`: the robot's move of step t was blocked (SPEC §10).
pub const BLOCKED: u32 = 1 << 7;

impl StepRecord {
    pub fn centre(&self) -> super::Point {
        super::Point {
            x: self.x,
            y: self.y,
        }
    }
}
