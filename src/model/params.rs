//! The per-step constants of SPEC §2–5, rounded once to f32 for both backends.

use crate::config::{
    Config, Emission, FitnessMeasure, FitnessPairs, Medium, Message, Motion, MotorNoise, Sensing,
};

/// A field's WGSL type and how a value of it is written as a WGSL literal.
pub trait WgslField {
    const TYPE: &'static str;
    fn literal(&self) -> String;
}

impl WgslField for u32 {
    const TYPE: &'static str = "u32";
    fn literal(&self) -> String {
        format!("{self}u")
    }
}

impl WgslField for f32 {
    const TYPE: &'static str = "f32";
    /// Exactly `self`: Rust prints the shortest decimal that reads back as
    /// the same f32, and naga reads it correctly rounded.
    fn literal(&self) -> String {
        format!("{self:?}f")
    }
}

impl WgslField for [f32; 8] {
    const TYPE: &'static str = "array<f32, 8>";
    fn literal(&self) -> String {
        let items: Vec<String> = self.iter().map(WgslField::literal).collect();
        format!("array<f32, 8>({})", items.join(", "))
    }
}

/// Declares `Params` once for both backends: the Rust struct, its WGSL
/// twin (`wgsl_struct`, with these doc comments) and the WGSL value of one
/// model (`wgsl_value`), field for field in this order. A new parameter is
/// one line here, its value in `Params::new`, and the code that reads it.
macro_rules! params {
    ($(#[$meta:meta])* pub struct Params {
        $($(#[doc = $doc:expr])* pub $field:ident: $ty:ty,)*
    }) => {
        $(#[$meta])*
        pub struct Params {
            $($(#[doc = $doc])* pub $field: $ty,)*
        }

        impl Params {
            /// Each field's name and byte offset, in order.
            pub const FIELDS: &[(&str, usize)] = &[$((stringify!($field), std::mem::offset_of!(Params, $field))),*];

            /// The WGSL declaration of `Params`, in the fields' order.
            pub fn wgsl_struct() -> String {
                let mut s = String::from("struct Params {\n");
                $(
                    $(s += &format!("    //{}\n", $doc);)*
                    s += &format!("    {}: {},\n", stringify!($field), <$ty as WgslField>::TYPE);
                )*
                s + "}\n"
            }

            /// These values as a WGSL constant expression of type `Params`.
            pub fn wgsl_value(&self) -> String {
                let fields: Vec<String> = vec![$(WgslField::literal(&self.$field)),*];
                format!("Params({})", fields.join(", "))
            }
        }
    };
}

/// Declares the u32 constants that select among a parameter's values, for
/// Rust and, through `wgsl_constants`, for WGSL.
macro_rules! selectors {
    ($($(#[doc = $doc:expr])* pub const $name:ident: u32 = $value:expr;)*) => {
        $($(#[doc = $doc])* pub const $name: u32 = $value;)*

        /// The constants above as WGSL declarations.
        pub fn wgsl_constants() -> String {
            let mut s = String::new();
            $(s += &format!("const {}: u32 = {}u;\n", stringify!($name), $name);)*
            s
        }
    };
}

params! {
    /// The per-step constants of one model; the shaders read the same as
    /// `PARAMS` (src/gpu/shaders.rs writes it ahead of the stage files).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
    pub struct Params {
        pub robots: u32,
        /// MEDIUM_IDEAL, MEDIUM_HALF_DUPLEX or MEDIUM_SLOTTED.
        pub medium: u32,
        /// PAIRS_MAX, PAIRS_MEAN or PAIRS_EARSHOT.
        pub fitness_pairs: u32,
        /// MEASURE_SPREAD (1 − H_t/π), MEASURE_ORDER (R), MEASURE_FLOCK (Φ · K)
        /// or MEASURE_FLOCK_CLUSTER (Φ · C).
        pub fitness_measure: u32,
        pub range_m: f32,
        pub distance_noise_m: f32,
        pub bearing_noise_rad: f32,
        pub motor_noise: f32,
        /// NOISE_ADDITIVE or NOISE_MULTIPLICATIVE.
        pub motor_noise_kind: u32,
        /// EMIT_ON_RATE: emission and message bits from the firing rates o_i;
        /// EMIT_ON_POTENTIAL: from the potentials y_i.
        pub emission: u32,
        /// k = dt/τ of the input neurons, or 0 where they follow their input
        /// within the step (SPEC §4; config `controller.input_tau_s`).
        pub input_rate: f32,
        pub max_wheel_speed_m_s: f32,
        pub axle_m: f32,
        pub dt_s: f32,
        /// What every received message reads as, or AS_SENT (config
        /// `channel.received_message`, an ablation).
        pub received_message: u32,
        /// MESSAGE_NETWORK: a signal carries the network's bits;
        /// MESSAGE_HEADING: the sender's heading (SPEC §3, v5).
        pub message: u32,
        /// Compass noise of heading messages, ±this.
        pub heading_noise_rad: f32,
        /// S1..S8, relative to the heading.
        pub sensor_bearing_rad: [f32; 8],
        /// MOTION_SPIN or MOTION_DRIVE (SPEC §10); the fields below are
        /// read under drive only.
        pub motion: u32,
        /// A = f32(1 − f): the share of the wheel speeds left for steering.
        pub steer_share: f32,
        /// V = f32(f · v_max · dt): a step's forward move.
        pub step_m: f32,
        /// R2 = f32(R²): a third robot's centre this close (squared) to a
        /// line of sight blocks it.
        pub body_radius2_m2: f32,
        /// D2 = f32((2R)²): two centres never come closer (squared).
        pub contact2_m2: f32,
        /// Rg2 = f32(range_m²): a robot with another this close (squared)
        /// is not alone (K).
        pub range2_m2: f32,
        /// p_loss = L0 + L1·clamp((d − d0)·m, 0, 1): L0 ...
        pub loss_near: f32,
        /// ... L1 ...
        pub loss_span: f32,
        /// ... d0 ...
        pub loss_near_m: f32,
        /// ... and m = 1 / (loss_far_m − loss_near_m).
        pub loss_slope: f32,
        /// Only senders closer than this (squared) can be candidates:
        /// (range_m + distance_noise_m + 1 mm)².
        pub hear2_m2: f32,
        /// The side of the neighbour cells: every robot a robot-step reads
        /// (sender, occluder, blocker, neighbour for K, a body the
        /// proximity sensors see) lies in its own cell or one of the 8
        /// around it.
        pub cell_m: f32,
        /// SENSING_BINARY or SENSING_RANGE (SPEC §11) ...
        pub sensing: u32,
        /// ... whose q reads d' through k = f32(1 / range_m).
        pub range_scale: f32,
        /// P = f32(proximity_m), 0 without proximity sensors (SPEC §11) ...
        pub proximity_m: f32,
        /// ... σ_p ...
        pub proximity_noise_m: f32,
        /// ... A, each sensor's half aperture ...
        pub proximity_aperture_rad: f32,
        /// ... D2R = f32(2R), a gap's zero ...
        pub contact_m: f32,
        /// ... P + σ_p, one f32 sum: a body nearer lights a sensor ...
        pub proximity_reach_m: f32,
        /// ... and who can be seen: closer than this (squared),
        /// (P + σ_p + 2R + 1 mm)².
        pub see2_m2: f32,
        /// 1: a sixth output sets the forward step (SPEC §11).
        pub speed_output: u32,
    }
}

selectors! {
    pub const MEDIUM_IDEAL: u32 = 0;
    pub const MEDIUM_HALF_DUPLEX: u32 = 1;
    pub const MEDIUM_SLOTTED: u32 = 2;
    pub const PAIRS_MAX: u32 = 0;
    pub const PAIRS_MEAN: u32 = 1;
    pub const PAIRS_EARSHOT: u32 = 2;
    pub const MEASURE_SPREAD: u32 = 0;
    pub const MEASURE_ORDER: u32 = 1;
    pub const NOISE_ADDITIVE: u32 = 0;
    pub const NOISE_MULTIPLICATIVE: u32 = 1;
    pub const EMIT_ON_RATE: u32 = 0;
    pub const EMIT_ON_POTENTIAL: u32 = 1;
    /// `received_message` when messages arrive as they were sent.
    pub const AS_SENT: u32 = 0xFFFF_FFFF;
    pub const MESSAGE_NETWORK: u32 = 0;
    pub const MESSAGE_HEADING: u32 = 1;
    pub const MEASURE_FLOCK: u32 = 2;
    pub const MEASURE_FLOCK_CLUSTER: u32 = 3;
    pub const MOTION_SPIN: u32 = 0;
    pub const MOTION_DRIVE: u32 = 1;
    pub const SENSING_BINARY: u32 = 0;
    pub const SENSING_RANGE: u32 = 1;
}

/// SPEC §10: each cutoff of the neighbour search is this much wider
/// than the model's, so that f32 rounding never leaves out a robot that counts.
pub const CUTOFF_MARGIN_M: f64 = 1e-3;

impl Params {
    /// Whether F_e is Φ times a share of robots (`flock`, `flock-cluster`).
    pub fn travels(&self) -> bool {
        matches!(self.fitness_measure, MEASURE_FLOCK | MEASURE_FLOCK_CLUSTER)
    }

    pub fn new(config: &Config) -> Params {
        let a = &config.arena;
        let c = &config.channel;
        let radians = |deg: f64| (deg * std::f64::consts::PI / 180.0) as f32;
        let f = a.forward_speed;
        let step_m = f * a.max_wheel_speed_m_s * a.dt_s;
        // SPEC §10's cutoffs, each 1 mm wider against f32 rounding: a
        // sender, its occluders, a blocker, a neighbour after the move.
        let hear_m = c.range_m + c.distance_noise_m + CUTOFF_MARGIN_M;
        // SPEC §11: only a body this near can be seen (none without proximity).
        let s = &config.sensors;
        let see_m = if s.proximity() {
            s.proximity_m + s.proximity_noise_m + 2.0 * a.body_radius_m + CUTOFF_MARGIN_M
        } else {
            0.0
        };
        let cell_m = (hear_m + a.body_radius_m)
            .max(2.0 * a.body_radius_m + 2.0 * step_m)
            .max(c.range_m + 2.0 * step_m)
            .max(see_m)
            + 2.0 * CUTOFF_MARGIN_M;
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
                FitnessMeasure::Flock => MEASURE_FLOCK,
                FitnessMeasure::FlockCluster => MEASURE_FLOCK_CLUSTER,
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
            motion: match a.motion {
                Motion::Spin => MOTION_SPIN,
                Motion::Drive => MOTION_DRIVE,
            },
            steer_share: (1.0 - f) as f32,
            step_m: step_m as f32,
            body_radius2_m2: (a.body_radius_m * a.body_radius_m) as f32,
            contact2_m2: (4.0 * a.body_radius_m * a.body_radius_m) as f32,
            range2_m2: (c.range_m * c.range_m) as f32,
            loss_near: c.loss_near as f32,
            loss_span: (c.loss_far - c.loss_near) as f32,
            loss_near_m: c.loss_near_m as f32,
            loss_slope: (1.0 / (c.loss_far_m - c.loss_near_m)) as f32,
            hear2_m2: hear_m.powi(2) as f32,
            cell_m: cell_m as f32,
            sensing: match c.sensing {
                Sensing::Binary => SENSING_BINARY,
                Sensing::Range => SENSING_RANGE,
            },
            range_scale: (1.0 / c.range_m) as f32,
            proximity_m: if s.proximity() {
                s.proximity_m as f32
            } else {
                0.0
            },
            proximity_noise_m: s.proximity_noise_m as f32,
            proximity_aperture_rad: radians(s.proximity_aperture_deg),
            contact_m: (2.0 * a.body_radius_m) as f32,
            proximity_reach_m: if s.proximity() {
                s.proximity_m as f32
            } else {
                0.0
            } + s.proximity_noise_m as f32,
            see2_m2: see_m.powi(2) as f32,
            speed_output: config.controller.speed_output.into(),
        }
    }
}
