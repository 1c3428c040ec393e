//! `gpu-align export`: a genotype's network as a dependency-free C99
//! controller for the e-puck (the paper's §8: the best genotype "is
//! decoded into an artificial neural network which is then cloned and
//! ported onto physical robots").
//!
//! The C is SPEC §4 as the CPU path computes it (src/cpu/ctrnn.rs): the
//! decoded parameters baked in as exact hexadecimal float literals, the
//! same straight-line exp (src/model/sigmoid.rs), the same order of every
//! sum, no libm, no fused multiply-add (compile with `-ffp-contract=off`)
//! and no allocation. Given one robot's inputs, it gives the simulator's
//! outputs bit for bit (tests/suite/export.rs, on x86-64, 32-bit ARM and,
//! compiled only, the e-puck2's Cortex-M4F).

use std::fmt::Write as _;
use std::path::Path;

use crate::config::{Channel, Config, Emission, Medium, Message, Motion, Sensing};
use crate::error::{Error, Result};
use crate::files::write_atomic;
use crate::model::genotype::Shape;
use crate::model::sigmoid::exp_constants;
use crate::model::{Genotype, Network};

/// The files `export` writes into its directory.
pub const HEADER: &str = "gpu_align_controller.h";
pub const SOURCE: &str = "gpu_align_controller.c";
pub const README: &str = "README.md";

/// e-puck motor steps per metre of wheel travel: 1000 steps a wheel turn,
/// a wheel of 41 mm diameter.
pub const EPUCK_STEPS_PER_M: f64 = 1000.0 / (std::f64::consts::PI * 0.041);

/// The C99 literal of exactly `x`: a hexadecimal float (`0x1.8p+1f`), or
/// the sign and zero. A NaN or infinity cannot be a network parameter.
pub fn c_float(x: f32) -> String {
    assert!(x.is_finite(), "a network parameter is finite");
    let bits = x.to_bits();
    let sign = if bits >> 31 == 1 { "-" } else { "" };
    let exponent = ((bits >> 23) & 0xFF) as i32;
    // 23 mantissa bits, shifted to 24 so that they make 6 hex digits.
    let mantissa = (bits & 0x7F_FFFF) << 1;
    match exponent {
        0 if mantissa == 0 => format!("{sign}0x0p+0f"),
        0 => format!("{sign}0x0.{mantissa:06x}p-126f"),
        _ => format!("{sign}0x1.{mantissa:06x}p{:+}f", exponent - 127),
    }
}

/// Motor steps per second of a wheel at command `c` ∈ [−1, 1], `max` at
/// |c| = 1: rounded half away from zero, as the C controller does it.
pub fn wheel_steps(c: f32, max: f32) -> i16 {
    let x = c * max;
    (if c >= 0.0 { x + 0.5 } else { x - 0.5 }) as i16
}

/// The wheels' motor steps per second under drive (SPEC §10) at command
/// `c`: v_R = v_max·(f + a) and v_L = v_max·(f − a) with a = A·c, f =
/// `forward` and A = `steer_share` (Params' f32 values), each rounded as
/// `wheel_steps` rounds; under the speed output (SPEC §11) f·o_s in place
/// of f, o_s = `speed` (`Some` only then, as `motion::speed_share` gives
/// it). (right, left).
pub fn drive_wheel_steps(
    c: f32,
    forward: f32,
    steer_share: f32,
    speed: Option<f32>,
    max: f32,
) -> (i16, i16) {
    let a = steer_share * c;
    let f = speed.map_or(forward, |o_s| forward * o_s);
    (wheel_steps(f + a, max), wheel_steps(f - a, max))
}

/// What the export bakes in besides the network.
struct Baked {
    /// k = dt/τ of the input neurons, where they integrate (`input_tau_s`).
    input_rate: Option<f32>,
    emission: Emission,
    /// Motor steps per second at |c| = 1: v_max in steps.
    max_steps_s: f32,
    /// Under drive (SPEC §10): the forward speed f and the steering share
    /// A = 1 − f, as f32.
    drive: Option<(f32, f32)>,
    /// Messages carry the sender's heading (SPEC §3), not the network's bits.
    heading_messages: bool,
    /// Under range sensing (SPEC §11), k = 1/range_m as f32.
    range_scale: Option<f32>,
    /// With proximity sensors (SPEC §11), P as f32.
    proximity_m: Option<f32>,
    /// A sixth output sets the forward speed (SPEC §11).
    speed_output: bool,
}

impl Baked {
    /// The inputs come as a struct (graded levels among them), not bits.
    fn graded(&self) -> bool {
        self.range_scale.is_some() || self.proximity_m.is_some()
    }
}

/// An error for the config options the export cannot honour on an
/// e-puck: options of what the robot's hardware is or what a message says.
fn refuse_unsupported(config: &Config) -> Result<()> {
    let refuse = |key: &str, why: &str| Err(Error::config(key, why));
    if config.channel.received_message.is_some() {
        return refuse(
            "channel.received_message",
            "is an ablation of what messages say; a controller on real robots hears what they send, so the export cannot honour it",
        );
    }
    if config.channel.sensor_bearings_deg != Channel::default().sensor_bearings_deg {
        return refuse(
            "channel.sensor_bearings_deg",
            "differs from the e-puck's sensors, which the exported controller reads: the export cannot move them",
        );
    }
    Ok(())
}

/// Writes the controller of `genotype` under `config` into `dir` (made if
/// missing): the header, the source and a README.
pub fn write(dir: &Path, genotype: &Genotype, config: &Config, origin: &str) -> Result<()> {
    config.validate()?;
    refuse_unsupported(config)?;
    let shape = Shape::of(config);
    genotype.check(shape)?;
    let network = Network::decode(genotype, shape, &config.controller, config.arena.dt_s);
    let params = crate::model::Params::new(config);
    let baked = Baked {
        input_rate: config
            .controller
            .input_tau_s
            .map(|tau| (config.arena.dt_s / tau) as f32),
        emission: config.controller.emission,
        max_steps_s: (config.arena.max_wheel_speed_m_s * EPUCK_STEPS_PER_M) as f32,
        drive: (config.arena.motion == Motion::Drive)
            .then_some((config.arena.forward_speed as f32, params.steer_share)),
        heading_messages: config.channel.message == Message::Heading,
        range_scale: (config.channel.sensing == Sensing::Range).then_some(params.range_scale),
        proximity_m: config.sensors.proximity().then_some(params.proximity_m),
        speed_output: config.controller.speed_output,
    };
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let files = [
        (HEADER, header(&baked, origin, config)),
        (SOURCE, source(&network, &baked, origin)),
        (README, readme(&baked, config, origin)),
    ];
    for (name, text) in files {
        write_atomic(&dir.join(name), text.as_bytes())?;
    }
    Ok(())
}

/// `template` with each `@KEY@` replaced by its value: the template's
/// placeholders and the keys given are the same set (the export tests
/// fill every template under every option).
fn fill(template: &str, values: &[(&str, String)]) -> String {
    let mut placeholders: Vec<&str> = template.split('@').skip(1).step_by(2).collect();
    placeholders.sort_unstable();
    placeholders.dedup();
    let mut keys: Vec<&str> = values.iter().map(|(k, _)| *k).collect();
    keys.sort_unstable();
    assert_eq!(
        placeholders, keys,
        "a template's placeholders and its values"
    );
    values
        .iter()
        .fold(template.to_owned(), |text, (key, value)| {
            text.replace(&format!("@{key}@"), value)
        })
}

/// Milliseconds of one control step.
fn period_ms(config: &Config) -> f64 {
    config.arena.dt_s * 1000.0
}

fn header(baked: &Baked, origin: &str, config: &Config) -> String {
    let flag = |on: bool| if on { "1" } else { "0" }.to_owned();
    let mut helpers = String::new();
    if baked.heading_messages {
        helpers += HEADING_MESSAGE_DECLARATION;
    }
    if baked.range_scale.is_some() {
        helpers += RANGE_INPUT_DECLARATION;
    }
    if baked.proximity_m.is_some() {
        helpers += PROXIMITY_INPUT_DECLARATION;
    }
    fill(
        include_str!("controller.h"),
        &[
            ("HEADER", HEADER.into()),
            ("VERSION", env!("CARGO_PKG_VERSION").into()),
            ("ORIGIN", origin.into()),
            ("PERIOD_MS", period_ms(config).round().to_string()),
            (
                "COMMAND",
                match config.arena.motion {
                    Motion::Spin => "the right wheel's, the left's is -c.",
                    Motion::Drive => "the steering (SPEC section 10), a = (1 - f)*c of the most.",
                }
                .into(),
            ),
            ("RANGE", flag(baked.range_scale.is_some())),
            ("PROXIMITY", flag(baked.proximity_m.is_some())),
            ("SPEED_OUTPUT", flag(baked.speed_output)),
            (
                "SPEED_FIELD",
                if baked.speed_output {
                    "    /* The speed output o_s in [0, 1] (SPEC section 11): the share of\n     * f of the most speed that the robot drives forward at (0 below 2^-24). */\n    float speed;\n".into()
                } else {
                    String::new()
                },
            ),
            ("INTER_NEURONS", Shape::of(config).inters.to_string()),
            ("OUTPUT_NEURONS", Shape::of(config).outputs.to_string()),
            ("INPUT_NEURONS", Shape::of(config).inputs.to_string()),
            ("STEP_DECLARATION", step_declaration(baked)),
            ("HELPERS", helpers),
        ],
    )
}

/// `gpu_align_step`'s declaration: the sensors as bits and the message
/// (the paper's inputs), or a struct of the inputs where some are graded
/// (SPEC §11).
fn step_declaration(baked: &Baked) -> String {
    if !baked.graded() {
        return "/* One control step. sensors: bit i set when sensor S(i+1) picked up a\n                 * signal this step. */\n\
                gpu_align_output gpu_align_step(gpu_align_state *state, uint8_t sensors, uint8_t message);\n"
            .into();
    }
    let sensors = if baked.range_scale.is_some() {
        "    /* I_S1..I_S8 in [0, 1] (channel.sensing = range): for each sensor the\n     \
         * largest gpu_align_range_input of the signals it picked up this\n     \
         * step, 0 where it picked up none. */\n    float sensor[8];\n"
    } else {
        "    /* Bit i set when sensor S(i+1) picked up a signal this step. */\n    uint8_t sensors;\n"
    };
    let proximity = if baked.proximity_m.is_some() {
        "    /* P1..P8 in [0, 1]: sensor S(i+1)'s reflected light as\n     \
         * gpu_align_proximity_input of the gap it sees (0: no body). */\n    float proximity[8];\n"
    } else {
        ""
    };
    format!(
        "/* One control step's inputs (SPEC section 11). */\n\
         typedef struct {{\n{sensors}    uint8_t message;\n{proximity}}} gpu_align_inputs;\n\n\
         /* One control step. */\n\
         gpu_align_output gpu_align_step(gpu_align_state *state, const gpu_align_inputs *in);\n"
    )
}

/// `gpu_align_step`'s parameters, as `step_declaration` declares them.
fn step_parameters(baked: &Baked) -> &'static str {
    if baked.graded() {
        "gpu_align_state *state, const gpu_align_inputs *in"
    } else {
        "gpu_align_state *state, uint8_t sensors, uint8_t message"
    }
}

/// Under heading messages (SPEC §3), the function a receiver computes its
/// message input with.
const HEADING_MESSAGE_DECLARATION: &str = "
/* Under heading messages (SPEC section 3): the message input a signal
 * gives, from the heading its sender sent and this robot's own, both in
 * radians in [0, 2*pi), counter-clockwise, in one frame for every robot
 * (a compass): the relative heading's sector 0-7, 0 within +-22.5 degrees
 * and counting counter-clockwise, as its Gray code (bit 0 = M1). Pass it
 * as gpu_align_step's message. */
uint8_t gpu_align_heading_message(float sender_heading, float own_heading);
";

/// Under range sensing (SPEC §11), the map from a distance to an input.
const RANGE_INPUT_DECLARATION: &str = "
/* Under range sensing (SPEC section 11): a signal's input q = 1 - 0.5 *
 * min(max(d * k, 0), 1) from the distance d, in metres, between the
 * sender's centre and this robot's, as the receiver estimates it (the
 * README says how from libIrcom's estimate), k = 1 / range_m. */
float gpu_align_range_input(float distance_m);
";

/// With proximity sensors (SPEC §11), the map from a gap to an input.
const PROXIMITY_INPUT_DECLARATION: &str = "
/* With proximity sensors (SPEC section 11): a sensor's input x =
 * min(max(1 - g / P, 0), 1) from the gap g, in metres, between this
 * robot's body and the nearest body the sensor sees (the README says how
 * from the sensor's raw reading), P = proximity_m. Pass 0 for a sensor
 * that sees no body. */
float gpu_align_proximity_input(float gap_m);
";

/// Its definition: SPEC §3's f32 operations in their order, without the
/// simulated compass noise (a real compass brings its own).
fn heading_message_definition() -> String {
    let e = |x: f32| c_float(x);
    format!(
        "
uint8_t gpu_align_heading_message(float sender_heading, float own_heading) {{
    /* SPEC adds the compass noise n_h before pi/8: 0 here. */
    float delta = (sender_heading - own_heading) + {pi_8}; /* pi/8 */
    uint32_t k;
    while (delta < 0.0f) delta += {tau}; /* 2 pi */
    while (delta >= {tau}) delta -= {tau};
    k = (uint32_t)(delta * {four_over_pi}); /* 4/pi; delta >= 0, so truncation is floor */
    if (k > 7u) k = 7u;
    return (uint8_t)(k ^ (k >> 1));
}}
",
        pi_8 = e(std::f32::consts::FRAC_PI_8),
        tau = e(std::f32::consts::TAU),
        four_over_pi = e(crate::cpu::channel::FOUR_OVER_PI),
    )
}

/// A C array initialiser of `values`, six to a line.
fn c_array(name: &str, values: &[f32]) -> String {
    let mut s = format!("static const float {name}[{}] = {{\n", values.len());
    for line in values.chunks(6) {
        let cells: Vec<String> = line.iter().map(|&x| c_float(x)).collect();
        let _ = writeln!(s, "    {},", cells.join(", "));
    }
    s + "};\n"
}

/// controller.c filled in: the network's parameters, the exp constants,
/// and the input neurons and emission that the config chose.
fn source(net: &Network, baked: &Baked, origin: &str) -> String {
    let e = |x: f32| c_float(x);
    let mut input_constants = String::new();
    if baked.input_rate.is_some() || baked.graded() {
        input_constants += &format!(
            "/* The shared gain g of the inputs. */\nstatic const float GAIN = {};\n",
            e(net.gain)
        );
    }
    match baked.input_rate {
        Some(k) => {
            input_constants += &format!("static const float INPUT_RATE = {};\n", e(k));
        }
        None => {
            input_constants += &format!(
                "/* The firing rate of an input neuron whose input is 1: sigma(gain). */\nstatic const float INPUT_ON = {};\n",
                e(net.input_on)
            );
        }
    }
    if let Some(k) = baked.range_scale {
        input_constants += &format!(
            "/* k = 1 / range_m (SPEC section 11). */\nstatic const float RANGE_SCALE = {};\n",
            e(k)
        );
    }
    if let Some(p) = baked.proximity_m {
        input_constants += &format!(
            "/* P = proximity_m (SPEC section 11). */\nstatic const float PROXIMITY_M = {};\n",
            e(p)
        );
    }
    let integrate = if baked.input_rate.is_some() {
        "/* An input neuron that integrates its drive x (config input_tau_s):\n * y <- y + k*(x - y), its rate sigma(y). */\n\
         static float integrate(float *y, float x) {\n    *y = *y + INPUT_RATE * (x - *y);\n    return sigmoid(*y);\n}\n\n"
    } else {
        ""
    };
    let emit_on = match baked.emission {
        Emission::Rate => "o; /* the firing rates (SPEC §9.2) */",
        Emission::Potential => "state->output; /* the cell potentials (config emission) */",
    };
    let c = exp_constants::POLY.map(c_float);
    fill(
        include_str!("controller.c"),
        &[
            ("SOURCE", SOURCE.into()),
            ("ORIGIN", origin.into()),
            ("HEADER", HEADER.into()),
            ("INPUT_WEIGHT", c_array("INPUT_WEIGHT", &net.input_weight)),
            ("INTER_WEIGHT", c_array("INTER_WEIGHT", &net.inter_weight)),
            (
                "OUTPUT_WEIGHT",
                c_array("OUTPUT_WEIGHT", &net.output_weight),
            ),
            ("INTER_RATE", c_array("INTER_RATE", &net.inter_rate)),
            ("OUTPUT_RATE", c_array("OUTPUT_RATE", &net.output_rate)),
            ("INTER_BIAS", c_array("INTER_BIAS", &net.inter_bias)),
            ("OUTPUT_BIAS", e(net.output_bias)),
            ("INPUT_CONSTANTS", input_constants),
            ("MAX_STEPS_S", e(baked.max_steps_s)),
            ("ROUND", e(exp_constants::ROUND)),
            (
                "ROUND_BITS",
                format!("{:#010x}", exp_constants::ROUND.to_bits()),
            ),
            ("LOW", e(exp_constants::LOW)),
            ("HIGH", e(exp_constants::HIGH)),
            ("LOG2_E", e(exp_constants::LOG2_E)),
            ("LN2_HI", e(exp_constants::LN2_HI)),
            ("LN2_LO", e(exp_constants::LN2_LO)),
            ("C0", c[0].clone()),
            ("C1", c[1].clone()),
            ("C2", c[2].clone()),
            ("C3", c[3].clone()),
            ("C4", c[4].clone()),
            ("C5", c[5].clone()),
            ("ZEROS", zeros(net.shape)),
            ("INPUT_NEURONS", net.shape.inputs.to_string()),
            ("INTER_NEURONS", net.shape.inters.to_string()),
            ("OUTPUT_NEURONS", net.shape.outputs.to_string()),
            ("INPUT_STEP", input_step(baked)),
            ("INTEGRATE", integrate.into()),
            ("STEP_PARAMETERS", step_parameters(baked).into()),
            ("EMIT_ON", emit_on.into()),
            ("WHEELS", wheels(baked)),
            ("HELPERS", helper_definitions(baked)),
        ],
    )
}

/// The input neurons' rates, group by group in SPEC §11's order (the
/// sensors, the message bits, the proximity readings): a bit's σ(g·1) is
/// `INPUT_ON` and σ(0) = 0.5, a level x's σ(g·x); or, where the inputs
/// integrate, each drive (g or 0 for a bit, g·x for a level) through
/// `integrate`, as cpu::ctrnn computes them.
fn input_step(baked: &Baked) -> String {
    enum Source {
        Bits(&'static str),
        Levels(&'static str),
    }
    let (sensors, message) = if baked.graded() {
        (
            if baked.range_scale.is_some() {
                Source::Levels("in->sensor")
            } else {
                Source::Bits("in->sensors")
            },
            Source::Bits("in->message"),
        )
    } else {
        (Source::Bits("sensors"), Source::Bits("message"))
    };
    let mut groups = vec![(0, 8, sensors), (8, 3, message)];
    if baked.proximity_m.is_some() {
        groups.push((11, 8, Source::Levels("in->proximity")));
    }
    let integrating = baked.input_rate.is_some();
    let mut s = String::from(if integrating {
        "    /* Input neurons integrate their drive (config input_tau_s). */\n"
    } else {
        "    /* Input neurons follow their input within the step: sigma(g*x). */\n"
    });
    for (offset, count, source) in groups {
        let value = match (&source, integrating) {
            (Source::Bits(b), false) => format!("(({b} >> j) & 1u) ? INPUT_ON : 0.5f"),
            (Source::Levels(x), false) => format!("sigmoid(GAIN * {x}[j])"),
            (Source::Bits(b), true) => format!("(({b} >> j) & 1u) ? GAIN : 0.0f"),
            (Source::Levels(x), true) => format!("GAIN * {x}[j]"),
        };
        let index = if offset == 0 {
            "j".to_owned()
        } else {
            format!("{offset} + j")
        };
        let rate = if integrating {
            format!("integrate(&state->input[{index}], {value})")
        } else {
            value
        };
        let _ = writeln!(
            s,
            "    for (j = 0; j < {count}; j++) input_rate[{index}] = {rate};"
        );
    }
    s
}

/// What the source defines besides the step: the heading message (SPEC
/// §3) and the graded inputs' maps (SPEC §11), where the network has them.
fn helper_definitions(baked: &Baked) -> String {
    let mut s = String::new();
    if baked.heading_messages {
        s += &heading_message_definition();
    }
    if baked.range_scale.is_some() {
        s += "
float gpu_align_range_input(float distance_m) {
    float t = distance_m * RANGE_SCALE;
    if (t < 0.0f) t = 0.0f;
    if (t > 1.0f) t = 1.0f;
    return 1.0f - 0.5f * t;
}
";
    }
    if baked.proximity_m.is_some() {
        s += "
float gpu_align_proximity_input(float gap_m) {
    float x = 1.0f - gap_m / PROXIMITY_M;
    if (x < 0.0f) x = 0.0f;
    if (x > 1.0f) x = 1.0f;
    return x;
}
";
    }
    s
}

/// How the command sets the wheels: turning on the spot (right at c, left
/// at −c), or under drive SPEC §10's two speeds (`drive_wheel_steps`),
/// with f·o_s for f under the speed output (SPEC §11).
fn wheels(baked: &Baked) -> String {
    let Some((forward, steer_share)) = baked.drive else {
        return "    out.right_steps_s = wheel_steps(out.command);\n    \
                out.left_steps_s = (int16_t)-out.right_steps_s;"
            .into();
    };
    let (speed, f) = if baked.speed_output {
        (
            format!(
                "        /* SPEC section 11: the speed output, 0 below 2^-24. */\n        \
                 out.speed = o[{o_s}] < {tiny} ? 0.0f : o[{o_s}];\n",
                o_s = Shape::PAPER.outputs,
                tiny = c_float(f32::powi(2.0, -24)),
            ),
            format!("{} * out.speed", c_float(forward)),
        )
    } else {
        (String::new(), c_float(forward))
    };
    format!(
        "    {{\n        /* SPEC section 10: forward at f = {forward} of the most, steering by a = A*c. */\n        \
         const float a = {} * out.command;\n{speed}        \
         out.right_steps_s = wheel_steps({f} + a);\n        \
         out.left_steps_s = wheel_steps({f} - a);\n    }}",
        c_float(steer_share),
    )
}

/// The body of `gpu_align_init`: every potential set to 0 one by one, as
/// a loop would be compiled into a call of memset, which is not there on
/// a bare e-puck.
fn zeros(shape: Shape) -> String {
    let mut s = String::new();
    for (array, len) in [
        ("inter", shape.inters),
        ("output", shape.outputs),
        ("input", shape.inputs),
    ] {
        for i in 0..len {
            let _ = writeln!(s, "    state->{array}[{i}] = 0.0f;");
        }
    }
    s
}

/// Floating-point operations of one step, counted from the source above:
/// (all operations, of them divisions).
pub fn flops_per_step(config: &Config) -> (u32, u32) {
    // exp: 2 compares, 2 for t, 1 for n, 4 for r, 10 for the polynomial,
    // 4 for y, 1 for the power of two; sigmoid: negate, add, divide.
    let sigmoid = 24 + 3;
    let Shape {
        inputs: i,
        inters: h,
        outputs: o,
    } = Shape::of(config);
    let (i, h, o) = (i as u32, h as u32, o as u32);
    // The graded inputs (SPEC §11): the sensors under range, P1..P8.
    let levels = if config.channel.sensing == Sensing::Range {
        8
    } else {
        0
    } + if config.sensors.proximity() { 8 } else { 0 };
    let integrating = config.controller.input_tau_s.is_some();
    // Integrating: g·x for a level, the Euler step, a sigmoid each;
    // within the step a level's g·x and sigmoid (a bit's rate is a select).
    let inputs = if integrating {
        levels + i * (3 + sigmoid)
    } else {
        levels * (1 + sigmoid)
    };
    // An inter: its rate, I + H products and I + H − 1 sums, the Euler step.
    let inter = h * (1 + sigmoid) + h * ((i + h) + (i + h - 1)) + h * 3;
    let output = o * (h + (h - 1)) + o * 3 + o * (1 + sigmoid);
    // Command, wheel steps (multiply, compare, add, convert: under drive
    // also A·c and f ± a, for both wheels; under the speed output o_s's
    // compare and f·o_s), 4 thresholds.
    let wheels = match config.arena.motion {
        Motion::Spin => 4,
        Motion::Drive => 1 + 2 * (1 + 4) + if config.controller.speed_output { 2 } else { 0 },
    };
    let tail = 2 + wheels + 4;
    let sigmoids = h + o + if integrating { i } else { levels };
    (inputs + inter + output + tail, sigmoids)
}

/// A number of milliseconds or hertz as the README prints it: whole where it is whole.
fn short(x: f64) -> String {
    let rounded = (x * 1000.0).round() / 1000.0;
    format!("{rounded}")
}

fn readme(baked: &Baked, config: &Config, origin: &str) -> String {
    let (flops, divisions) = flops_per_step(config);
    let medium = match config.channel.medium {
        Medium::Slotted => "a robot cannot hear a signal sent in its own slot while it sends, nor two signals that arrive in one slot (the `slotted` medium this network was evolved with). No extra board is needed.",
        Medium::HalfDuplex => "a robot cannot hear a signal sent in its own slot while it sends; this network was evolved with signals sharing a slot both heard (the `half-duplex` medium), which real infrared does not grant.",
        Medium::Ideal => "this network was evolved with every signal heard (the `ideal` medium): real infrared loses a signal sent in the robot's own slot while it sends, and two that arrive in one slot.",
    };
    fill(
        include_str!("README.md"),
        &[
            ("VERSION", env!("CARGO_PKG_VERSION").into()),
            ("ORIGIN", origin.into()),
            ("HEADER", HEADER.into()),
            ("SOURCE", SOURCE.into()),
            ("NEURONS", Shape::of(config).neurons().to_string()),
            ("SHAPE", Shape::of(config).describe()),
            ("FLOPS", flops.to_string()),
            ("DIVISIONS", divisions.to_string()),
            (
                "STATE_BYTES",
                (4 * Shape::of(config).neurons()).to_string(),
            ),
            ("PERIOD_MS", short(period_ms(config))),
            ("RATE_HZ", short(1.0 / config.arena.dt_s)),
            ("SLOT_MS", short(period_ms(config) / 8.0)),
            ("MEDIUM", medium.into()),
            ("MOTOR_NOISE", config.controller.motor_noise.to_string()),
            (
                "WHEELS",
                match config.arena.motion {
                    Motion::Spin => "the left wheel turns backwards: the robots only turn on the spot".to_owned(),
                    Motion::Drive if baked.speed_output => format!(
                        "the robots drive forward at f·o_s of the most speed, f = {} and o_s the network's speed output, while the network steers: right at f·o_s + a, left at f·o_s − a of it, a = (1 − f)·c (SPEC §10 and §11)",
                        config.arena.forward_speed
                    ),
                    Motion::Drive => format!(
                        "the robots drive forward at f = {} of the most speed while the network steers: right at f + a, left at f − a of it, a = (1 − f)·c (SPEC §10)",
                        config.arena.forward_speed
                    ),
                },
            ),
            (
                "MAX_STEPS_S",
                format!("{} (`{}`)", baked.max_steps_s, c_float(baked.max_steps_s)),
            ),
            (
                "WHEEL_SHARES",
                match baked.drive {
                    None => "right c, left −c".into(),
                    Some((forward, steer_share)) => format!(
                        "right {f} + a, left {f} − a with f = {forward} (`{}`) and a = A·c, A = {steer_share} (`{}`), each product and sum in f32",
                        c_float(forward),
                        c_float(steer_share),
                        f = if baked.speed_output { "f·o_s" } else { "f" },
                    ),
                },
            ),
            ("MESSAGES", messages_readme(config)),
            ("GRADED_INPUTS", graded_readme(baked, config)),
            (
                "SENSORS_INPUT",
                match (baked.graded(), baked.range_scale.is_some()) {
                    (false, _) => "`sensors`**, bit i",
                    (true, false) => "`in.sensors`**, bit i",
                    (true, true) => "`in.sensor[i]`** (its level below)",
                }
                .into(),
            ),
            (
                "MESSAGE_INPUT",
                if baked.graded() { "`in.message`" } else { "`message`" }.into(),
            ),
            ("CONTROL_LOOP", control_loop(baked)),
            (
                "YOURS",
                if baked.proximity_m.is_some() {
                    " and `proximity_gap_m`"
                } else {
                    ""
                }
                .into(),
            ),
            ("MAX_SPEED", config.arena.max_wheel_speed_m_s.to_string()),
            (
                "EMISSION",
                match baked.emission {
                    Emission::Rate => "output firing rates",
                    Emission::Potential => "output cell potentials",
                }
                .into(),
            ),
            (
                "INPUTS",
                match config.controller.input_tau_s {
                    Some(tau) => format!("input neurons integrating with τ = {tau} s"),
                    None => "input neurons following their input within the step".to_owned(),
                },
            ),
        ],
    )
}

/// The README's example of a control period, for this network's inputs.
fn control_loop(baked: &Baked) -> String {
    if !baked.graded() {
        return format!(
            r#"#include "{HEADER}"

static gpu_align_state state;
static uint8_t message_in;             /* held while nothing is received */
static gpu_align_output last;          /* what the last step decided */

void control_init(void) {{
    gpu_align_init(&state);
    last.emit = 0;                     /* nobody emits at the first step */
}}

/* Called every GPU_ALIGN_PERIOD_MS by the firmware's timer. */
void control_period(void) {{
    uint8_t sensors;
    int received;
    if (last.emit) ircom_send_in_random_slot(last.message);  /* yours */
    received = ircom_listen_rest_of_period(&sensors, &message_in);  /* yours */
    if (!received) sensors = 0;        /* message_in keeps its last value */
    last = gpu_align_step(&state, sensors, message_in);
    set_wheel_speeds(last.left_steps_s, last.right_steps_s);  /* yours */
}}"#
        );
    }
    let mut s = format!(
        r#"#include "{HEADER}"

static gpu_align_state state;
static gpu_align_inputs in;            /* in.message is held while nothing is received */
static gpu_align_output last;          /* what the last step decided */

void control_init(void) {{
    gpu_align_init(&state);
    last.emit = 0;                     /* nobody emits at the first step */
}}

/* Called every GPU_ALIGN_PERIOD_MS by the firmware's timer. */
void control_period(void) {{
    float distance_m, nearest_m = 1e30f;
    int j, sensor;
    uint8_t bits;
"#
    );
    if baked.proximity_m.is_some() {
        s += r#"    float gap_m;
    /* Before listening: libIrcom pauses proximity sampling while it receives. */
    for (j = 0; j < 8; j++)
        in.proximity[j] = proximity_gap_m(j, &gap_m) ? gpu_align_proximity_input(gap_m) : 0.0f;
"#;
    }
    s += if baked.range_scale.is_some() {
        "    for (j = 0; j < 8; j++) in.sensor[j] = 0.0f;
"
    } else {
        "    in.sensors = 0;
"
    };
    s += r#"    if (last.emit) ircom_send_in_random_slot(last.message);  /* yours */
    /* Each message received in the rest of the period: its bits, the sensor
     * that received it (0 = IR0 = S1) and libIrcom's distance in metres. */
    while (ircom_next_message(&bits, &sensor, &distance_m)) {  /* yours */
"#;
    s += if baked.range_scale.is_some() {
        r#"        const float q = gpu_align_range_input(distance_m);
        if (q > in.sensor[sensor]) in.sensor[sensor] = q;
"#
    } else {
        "        in.sensors |= (uint8_t)(1u << sensor);
"
    };
    s += r#"        if (distance_m < nearest_m) {    /* the nearest sender's bits */
            nearest_m = distance_m;
            in.message = bits;
        }
    }
    last = gpu_align_step(&state, &in);
    set_wheel_speeds(last.left_steps_s, last.right_steps_s);  /* yours */
}"#;
    s
}

/// The README's section on the graded inputs (SPEC §11): how a firmware
/// makes them from what libIrcom and the proximity sensors give, and the
/// calibration the network was evolved with.
fn graded_readme(baked: &Baked, config: &Config) -> String {
    let mut s = String::new();
    let params = crate::model::Params::new(config);
    if baked.range_scale.is_some() {
        let contact = 2.0 * config.arena.body_radius_m as f32;
        let _ = write!(
            s,
            "
- **`in.sensor[8]`**, under range sensing (`channel.sensing = \"range\"`,
  SPEC §11): I_Sj, the largest q among the signals sensor j picked up
  this period, 0 where it picked up none. A signal's q is
  `gpu_align_range_input(d)`, d its sender's centre distance in metres:
  1 at d ≤ 0, {contact_q} for two bodies in contact (d = 2R = {contact} m),
  falling linearly to 0.5 at `range_m` = {range} m and beyond, so that a
  heard signal is never silence (0). The simulation formed d from the
  true centre distance plus a uniform error of ±{noise} m
  (`channel.distance_noise_m`), the same error that decides which
  signals are received.

  *Calibration.* On the e-puck, libIrcom estimates each message's
  distance from the amplitude of the received signal
  (`IrcomMessage.distance`, in centimetres: `ircomEstimateDistance` in
  its ircomTools.c interpolates a table of amplitude against distance,
  7.5 to 22.5 cm, measured by its authors, Campo, Gutiérrez and
  Longchamp) and names the sensor that received it
  (`receivingSensor`, IR0..IR7 = S1..S8). Pass
  `gpu_align_range_input(msg.distance / 100.0f)` for that sensor. We
  read the estimate as a centre distance, as its first entry (7.5 cm,
  just over the {contact_cm} cm between two touching centres) suggests;
  where your own measurement shows gaps between bodies instead, add 2R.
  The network assumes an estimate with no bias and an error within
  ±{noise} m; libIrcom's table was measured on other robots, and it
  reports 7.5 cm for any nearer sender (q = {q_first}) and nothing
  beyond 22.5 cm. Measure it on yours: two robots facing at known
  centre distances from 7 to 25 cm, the mean and spread of the estimate
  over a hundred messages at each; correct its bias with that table, and
  where the spread is wider than ±{noise} m, evolve again with a larger
  `channel.distance_noise_m`.
",
            contact_q = crate::model::motion::range_level(&params, contact),
            contact = contact,
            contact_cm = 100.0 * contact,
            range = config.channel.range_m,
            noise = config.channel.distance_noise_m,
            q_first = crate::model::motion::range_level(&params, 0.075),
        );
    }
    if let Some(p) = baked.proximity_m {
        let _ = write!(
            s,
            "
- **`in.proximity[8]`**, the proximity sensors (`sensors.proximity_m`,
  SPEC §11): x_j, sensor j's reflected light, as
  `gpu_align_proximity_input(g)` with g the gap in metres between this
  robot's body and the nearest body within ±{aperture}° of the sensor's
  bearing (any robot, silent or not), 0 where the sensor sees none. x
  is 1 at contact and falls linearly to 0 at g = P = {p} m.

  *Calibration.* The simulation assumes a reading linear in the gap, the
  same for every sensor and every body: x = 1 − (g + n)/P with n uniform
  in ±{noise} m (`sensors.proximity_noise_m`). A real sensor is none of
  these: the e-puck's calibrated proximity value (reflected infrared
  less the ambient light: `e_get_calibrated_prox(j)` on the e-puck,
  `get_calibrated_prox(j)` on the e-puck2) grows steeply as the gap
  shrinks, depends on the other body's surface and differs from sensor
  to sensor. So the firmware's `proximity_gap_m(j, &g)` inverts a table
  measured on the robot: another e-puck at gaps of 0, 2, 4, … mm up to
  P + σ_p = {reach} m in front of each sensor, the mean calibrated value
  v_j(g) over a hundred readings at each; at run time a reading becomes g
  by linear interpolation in sensor j's table, and a reading at or below
  v_j(P + σ_p) is no body (return 0). The spread at each gap is the
  sensor's noise: this network was evolved with ±{noise} m, so where
  yours is wider, evolve again with a larger `sensors.proximity_noise_m`.
  The aperture ±{aperture}° (`sensors.proximity_aperture_deg`) is the
  angle off a sensor's axis at which a body at P/2 still reads above the
  no-body level: measure it in the same rig, and evolve with what you
  find. libIrcom pauses the proximity sampling while it receives, so
  read the proximity values before the period's listening, as below.
",
            aperture = config.sensors.proximity_aperture_deg,
            p = p,
            noise = config.sensors.proximity_noise_m,
            reach = short(config.sensors.proximity_m + config.sensors.proximity_noise_m),
        );
    }
    s
}

/// The README's paragraph on what a signal carries: nothing to add under
/// the network's messages; under heading messages (SPEC §3) how a robot
/// makes its message input from a compass.
fn messages_readme(config: &Config) -> String {
    if config.channel.message == Message::Network {
        return String::new();
    }
    let sectors: Vec<String> = (0..8u32)
        .map(|k| {
            let g = k ^ (k >> 1);
            format!(
                "| {k} | {}° | {} {} {} |",
                45 * k,
                g & 1,
                (g >> 1) & 1,
                (g >> 2) & 1
            )
        })
        .collect();
    format!(
        "**Heading messages.** This network was evolved with signals that carry
the sender's heading (`channel.message = \"heading\"`, SPEC §3), not the
3 bits it chose: its `message` output is unused. Each robot needs a
compass giving its heading θ in radians in [0, 2π), counter-clockwise,
in one frame for every robot (on the e-puck2, the IMU's magnetometer,
calibrated on the arena floor). An emitting robot sends its own heading
(with libIrcom, quantised to its payload: 256 steps of 1.4° fit
one byte, and a sector edge then moves by up to 0.7°). A receiver passes `gpu_align_heading_message(sender_heading,
own_heading)` as `gpu_align_step`'s `message` (held while nothing is
received, as above): the relative heading's sector k, 0 within ±22.5°
and counting counter-clockwise, as its Gray code g = k ^ (k >> 1), bit
0 = M1, so that neighbouring sectors differ in one input. The
simulation added compass noise of ±{noise}° (`channel.heading_noise`);
on a robot the compass brings its own.

| sector k | relative heading (centre) | M1 M2 M3 |
|---|---|---|
{table}
",
        noise = config.channel.heading_noise,
        table = sectors.join("\n")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_literals_are_exact() {
        for x in [
            0.0f32,
            -0.0,
            1.0,
            -2.5,
            0.1,
            1e-40,
            f32::MIN_POSITIVE,
            f32::MAX,
            -6.0,
        ] {
            let literal = c_float(x);
            // Parse the literal back: sign, mantissa and binary exponent.
            let body = literal.trim_start_matches('-').trim_end_matches('f');
            let (mantissa, exponent) = body.split_once('p').unwrap();
            let (whole, fraction) = mantissa
                .trim_start_matches("0x")
                .split_once('.')
                .unwrap_or((mantissa.trim_start_matches("0x"), "0"));
            let value = (u64::from_str_radix(whole, 16).unwrap() as f64
                + u64::from_str_radix(fraction, 16).unwrap() as f64
                    / 16f64.powi(fraction.len() as i32))
                * 2f64.powi(exponent.parse().unwrap());
            let value = if literal.starts_with('-') {
                -value
            } else {
                value
            };
            assert_eq!((value as f32).to_bits(), x.to_bits(), "{x:e} as {literal}");
        }
        assert_eq!(c_float(1.5), "0x1.800000p+0f");
        assert_eq!(c_float(-0.75), "-0x1.800000p-1f");
    }

    #[test]
    fn wheel_steps_round_half_away_from_zero() {
        assert_eq!(wheel_steps(1.0, 993.7), 994);
        assert_eq!(wheel_steps(-1.0, 993.7), -994);
        assert_eq!(wheel_steps(0.0, 993.7), 0);
        assert_eq!(wheel_steps(0.5, 3.0), 2);
        assert_eq!(wheel_steps(-0.5, 3.0), -2);
    }
}
