// The constants every stage reads. Mirrors `gpu_align::model::Params`; the
// values come as `const PARAMS` in the first lines of the module, written
// by src/gpu/shaders.rs from the model.
struct Params {
    robots: u32,
    medium: u32,
    fitness_pairs: u32,
    fitness_measure: u32,
    range_m: f32,
    distance_noise_m: f32,
    bearing_noise_rad: f32,
    motor_noise: f32,
    motor_noise_kind: u32,
    emission: u32,
    // k = dt/τ of the input neurons, or 0 where they follow their input within the step.
    input_rate: f32,
    max_wheel_speed_m_s: f32,
    axle_m: f32,
    dt_s: f32,
    // AS_SENT, or the 3 bits every received message reads as (an ablation).
    received_message: u32,
    // MESSAGE_HEADING: a signal carries the sender's heading (SPEC §3, v5).
    message: u32,
    heading_noise_rad: f32,
    sensor_bearing_rad: array<f32, 8>,
}

const MEDIUM_IDEAL: u32 = 0u;
const MEDIUM_HALF_DUPLEX: u32 = 1u;
const MEDIUM_SLOTTED: u32 = 2u;
const PAIRS_MAX: u32 = 0u;
const PAIRS_MEAN: u32 = 1u;
const PAIRS_EARSHOT: u32 = 2u;
const MEASURE_ORDER: u32 = 1u;
const NOISE_MULTIPLICATIVE: u32 = 1u;
const EMIT_ON_POTENTIAL: u32 = 1u;
const AS_SENT: u32 = 0xFFFFFFFFu;
const MESSAGE_HEADING: u32 = 1u;

const PI: f32 = 3.14159265358979323846;
const TAU: f32 = 6.28318530717958647692;

// Invocations per workgroup: ⌊WORKGROUP / N⌋ whole groups in `run_robots`,
// WORKGROUP groups in `run_groups`.
const WORKGROUP: u32 = 64u;
