//! The per-step constants of SPEC §2–5, rounded once to f32 for both backends.

use crate::config::{Config, FitnessMeasure, FitnessPairs, Medium};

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
    pub max_wheel_speed_m_s: f32,
    pub axle_m: f32,
    pub dt_s: f32,
    /// What every received message reads as, or `AS_SENT` (config
    /// `channel.received_message`, an ablation).
    pub received_message: u32,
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
            max_wheel_speed_m_s: a.max_wheel_speed_m_s as f32,
            axle_m: a.axle_m as f32,
            dt_s: a.dt_s as f32,
            received_message: c.received_message.unwrap_or(AS_SENT),
            sensor_bearing_rad: c.sensor_bearings_deg.map(radians),
        }
    }
}
