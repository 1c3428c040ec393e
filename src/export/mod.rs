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

use crate::config::{Channel, Config, Emission, Medium, Message, Motion};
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
/// `wheel_steps` rounds. (right, left).
pub fn drive_wheel_steps(c: f32, forward: f32, steer_share: f32, max: f32) -> (i16, i16) {
    let a = steer_share * c;
    (wheel_steps(forward + a, max), wheel_steps(forward - a, max))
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
    if config.channel.sensing != crate::config::Sensing::Binary {
        return refuse(
            "channel.sensing",
            "range: the exported controller takes sensor bits, not yet graded inputs",
        );
    }
    if config.sensors.proximity() {
        return refuse(
            "sensors.proximity_m",
            "the exported controller does not yet take proximity inputs",
        );
    }
    if config.controller.speed_output {
        return refuse(
            "controller.speed_output",
            "the exported controller does not yet drive the wheels from a speed output",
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
    let baked = Baked {
        input_rate: config
            .controller
            .input_tau_s
            .map(|tau| (config.arena.dt_s / tau) as f32),
        emission: config.controller.emission,
        max_steps_s: (config.arena.max_wheel_speed_m_s * EPUCK_STEPS_PER_M) as f32,
        drive: (config.arena.motion == Motion::Drive).then(|| {
            let params = crate::model::Params::new(config);
            (config.arena.forward_speed as f32, params.steer_share)
        }),
        heading_messages: config.channel.message == Message::Heading,
    };
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let files = [
        (HEADER, header(origin, config)),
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

fn header(origin: &str, config: &Config) -> String {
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
            ("INTER_NEURONS", Shape::of(config).inters.to_string()),
            ("OUTPUT_NEURONS", Shape::of(config).outputs.to_string()),
            ("INPUT_NEURONS", Shape::of(config).inputs.to_string()),
            (
                "HEADING_MESSAGE",
                if config.channel.message == Message::Heading {
                    HEADING_MESSAGE_DECLARATION.into()
                } else {
                    String::new()
                },
            ),
        ],
    )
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
    let (input_constants, input_step) = match baked.input_rate {
        Some(k) => (
            format!(
                "static const float GAIN = {};\nstatic const float INPUT_RATE = {};\n",
                e(net.gain),
                e(k)
            ),
            r#"    /* Input neurons integrate their input (config input_tau_s). */
    for (j = 0; j < 11; j++) {
        const float y = state->input[j];
        state->input[j] = y + INPUT_RATE * ((((inputs >> j) & 1u) ? GAIN : 0.0f) - y);
        input_rate[j] = sigmoid(state->input[j]);
    }
"#,
        ),
        None => (
            format!(
                "/* The firing rate of an input neuron whose input is 1: sigma(gain). */\nstatic const float INPUT_ON = {};\n",
                e(net.input_on)
            ),
            r#"    /* Input neurons follow their input within the step: sigma(g) or sigma(0). */
    for (j = 0; j < 11; j++) input_rate[j] = ((inputs >> j) & 1u) ? INPUT_ON : 0.5f;
"#,
        ),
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
            ("INPUT_STEP", input_step.into()),
            ("EMIT_ON", emit_on.into()),
            ("WHEELS", wheels(baked)),
            (
                "HEADING_MESSAGE",
                if baked.heading_messages {
                    heading_message_definition()
                } else {
                    String::new()
                },
            ),
        ],
    )
}

/// How the command sets the wheels: turning on the spot (right at c, left
/// at −c), or under drive SPEC §10's two speeds (`drive_wheel_steps`).
fn wheels(baked: &Baked) -> String {
    match baked.drive {
        None => "    out.right_steps_s = wheel_steps(out.command);\n    \
                 out.left_steps_s = (int16_t)-out.right_steps_s;"
            .into(),
        Some((forward, steer_share)) => format!(
            "    {{\n        /* SPEC section 10: forward at f = {forward} of the most, steering by a = A*c. */\n        \
             const float a = {} * out.command;\n        \
             out.right_steps_s = wheel_steps({} + a);\n        \
             out.left_steps_s = wheel_steps({} - a);\n    }}",
            c_float(steer_share),
            c_float(forward),
            c_float(forward)
        ),
    }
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
    let inputs = if config.controller.input_tau_s.is_some() {
        i * (3 + sigmoid)
    } else {
        0
    };
    // An inter: its rate, I + H products and I + H − 1 sums, the Euler step.
    let inter = h * (1 + sigmoid) + h * ((i + h) + (i + h - 1)) + h * 3;
    let output = o * (h + (h - 1)) + o * 3 + o * (1 + sigmoid);
    // Command, wheel steps (multiply, compare, add, convert: under drive
    // also A·c and f ± a, for both wheels), 4 thresholds.
    let wheels = match config.arena.motion {
        Motion::Spin => 4,
        Motion::Drive => 1 + 2 * (1 + 4),
    };
    let tail = 2 + wheels + 4;
    let sigmoids = h + o + if inputs > 0 { i } else { 0 };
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
                        "right f + a, left f − a with f = {forward} (`{}`) and a = A·c, A = {steer_share} (`{}`), each product and sum in f32",
                        c_float(forward),
                        c_float(steer_share)
                    ),
                },
            ),
            ("MESSAGES", messages_readme(config)),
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
