//! The per-step constants of SPEC §2–5, rounded once to f32 for both backends.

use crate::config::{Config, Emission, FitnessMeasure, FitnessPairs, Medium, Message, MotorNoise};

/// Mirrors `Params` in shaders/params.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Params {
    pub robots: u32,
    /// 0 ideal, 1 half-duplex, 2 slotted.
    pub medium: u32,
    /// 0 max, 1 mean, 2 earshot.
    pub fitness_pairs: u32,
    /// 0 spread (1 − H_t/π), 1 order (R).
    pub fitness_measure: u32,
    pub range_m: f32,
    pub distance_noise_m: f32,
    pub bearing_noise_rad: f32,
    pub motor_noise: f32,
    /// 0 additive, 1 multiplicative.
    pub motor_noise_kind: u32,
    /// 0: emission and message bits from the firing rates o_i; 1: from the potentials y_i.
    pub emission: u32,
    /// k = dt/τ of the input neurons, or 0 where they follow their input
    /// within the step (SPEC §4; config `controller.input_tau_s`).
    pub input_rate: f32,
    pub max_wheel_speed_m_s: f32,
    pub axle_m: f32,
    pub dt_s: f32,
    /// What every received message reads as, or `AS_SENT` (config
    /// `channel.received_message`, an ablation).
    pub received_message: u32,
    /// 0: a signal carries the network's bits; 1: the sender's heading (SPEC §3, v5).
    pub message: u32,
    /// Compass noise of heading messages, ±this.
    pub heading_noise_rad: f32,
    /// S1..S8, relative to the heading.
    pub sensor_bearing_rad: [f32; 8],
}

pub const MEDIUM_IDEAL: u32 = 0;
pub const MEDIUM_HALF_DUPLEX: u32 = 1;
pub const MEDIUM_SLOTTED: u32 = 2;
pub const PAIRS_MAX: u32 = 0;
/// `received_message` when messages arrive as they were sent.
pub const AS_SENT: u32 = 0xFFFF_FFFF;
pub const PAIRS_MEAN: u32 = 1;
pub const PAIRS_EARSHOT: u32 = 2;
pub const MEASURE_SPREAD: u32 = 0;
pub const MEASURE_ORDER: u32 = 1;
pub const NOISE_ADDITIVE: u32 = 0;
pub const NOISE_MULTIPLICATIVE: u32 = 1;
pub const EMIT_ON_RATE: u32 = 0;
pub const EMIT_ON_POTENTIAL: u32 = 1;
pub const MESSAGE_NETWORK: u32 = 0;
pub const MESSAGE_HEADING: u32 = 1;

impl Params {
    pub fn new(config: &Config) -> Params {
        let a = &config.arena;
        let c = &config.channel;
        let radians = |deg: f64| (deg * std::f64::consts::PI / 180.0) as f32;
        Params {
            robots: a.robots,
            medium: match c.medium {
                Medium::Ideal => MEDIUM_IDEAL,
                Medium::HalfDuplex => MEDIUM_HALF_DUPLEX,
                Medium::Slotted => MEDIUM_SLOTTED,
            },
            fitness_pairs: match config.fitness.pairs {
                FitnessPairs::Max => PAIRS_MAX,
                FitnessPairs::Mean => PAIRS_MEAN,
                FitnessPairs::Earshot => PAIRS_EARSHOT,
            },
            fitness_measure: match config.fitness.measure {
                FitnessMeasure::Spread => MEASURE_SPREAD,
                FitnessMeasure::Order => MEASURE_ORDER,
            },
            range_m: c.range_m as f32,
            distance_noise_m: c.distance_noise_m as f32,
            bearing_noise_rad: radians(c.bearing_noise_deg),
            motor_noise: config.controller.motor_noise as f32,
            motor_noise_kind: match config.controller.motor_noise_kind {
                MotorNoise::Additive => NOISE_ADDITIVE,
                MotorNoise::Multiplicative => NOISE_MULTIPLICATIVE,
            },
            emission: match config.controller.emission {
                Emission::Rate => EMIT_ON_RATE,
                Emission::Potential => EMIT_ON_POTENTIAL,
            },
            input_rate: config
                .controller
                .input_tau_s
                .map_or(0.0, |tau| (a.dt_s / tau) as f32),
            max_wheel_speed_m_s: a.max_wheel_speed_m_s as f32,
            axle_m: a.axle_m as f32,
            dt_s: a.dt_s as f32,
            received_message: c.received_message.unwrap_or(AS_SENT),
            message: match c.message {
                Message::Network => MESSAGE_NETWORK,
                Message::Heading => MESSAGE_HEADING,
            },
            heading_noise_rad: radians(c.heading_noise),
            sensor_bearing_rad: c.sensor_bearings_deg.map(radians),
        }
    }
}
