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

use crate::config::{Channel, Config, Emission, Message};
use crate::error::{Error, Result};
use crate::files::write_atomic;
use crate::model::genotype::{INPUT_NEURONS, INTER_NEURONS, OUTPUT_NEURONS};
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

/// What the export bakes in besides the network.
struct Baked {
    /// k = dt/τ of the input neurons, where they integrate (`input_tau_s`).
    input_rate: Option<f32>,
    emission: Emission,
    /// Motor steps per second at |c| = 1: v_max in steps.
    max_steps_s: f32,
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
    if config.channel.message == Message::Heading {
        return refuse(
            "channel.message",
            "is heading: its messages are compass readings the e-puck has no sensor for, so the export cannot honour it",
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
    let network = Network::decode(genotype, &config.controller, config.arena.dt_s);
    let baked = Baked {
        input_rate: config
            .controller
            .input_tau_s
            .map(|tau| (config.arena.dt_s / tau) as f32),
        emission: config.controller.emission,
        max_steps_s: (config.arena.max_wheel_speed_m_s * EPUCK_STEPS_PER_M) as f32,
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

fn header(origin: &str, config: &Config) -> String {
    let period_ms = (config.arena.dt_s * 1000.0).round();
    format!(
        r#"/* {HEADER}: an evolved CTRNN controller for the e-puck (SPEC §4).
 * Exported by gpu-align {version} from {origin}.
 * C99, no dependencies, no libm, no allocation. Compile with
 * -ffp-contract=off (no fused multiply-add) on a target whose float
 * arithmetic is IEEE single precision (FLT_EVAL_METHOD 0: x86-64 SSE, ARM
 * VFP), and it computes the simulator's floats bit for bit. */
#ifndef GPU_ALIGN_CONTROLLER_H
#define GPU_ALIGN_CONTROLLER_H

#include <stdint.h>

/* The control step the network was evolved with: call gpu_align_step once
 * every period. */
#define GPU_ALIGN_PERIOD_MS {period_ms}

/* The network's state: the cell potentials. */
typedef struct {{
    float inter[{INTER_NEURONS}];
    float output[{OUTPUT_NEURONS}];
    /* The input neurons', where they integrate (config input_tau_s). */
    float input[{INPUT_NEURONS}];
}} gpu_align_state;

/* What one step decides. */
typedef struct {{
    /* The right wheel's command c in [-1, 1]; the left wheel's is -c. */
    float command;
    /* The same as e-puck motor speeds, in steps per second. */
    int16_t right_steps_s;
    int16_t left_steps_s;
    /* 1: emit a signal during the next step. */
    uint8_t emit;
    /* That signal's 3 message bits: bit 0 is m1. */
    uint8_t message;
}} gpu_align_output;

/* Every potential 0: the state at the start of a trial. */
void gpu_align_init(gpu_align_state *state);

/* One control step. sensors: bit i set when infrared sensor S(i+1) picked
 * up a signal this step (bit 0 = S1 at -17 degrees, ... bit 7 = S8 at +17).
 * message: the 3 bits of the nearest sender's signal received this step,
 * bit 0 = M1; when nothing was received, the bits of the last step again
 * (all 0 until the first signal). */
gpu_align_output gpu_align_step(gpu_align_state *state, uint8_t sensors, uint8_t message);

#endif
"#,
        version = env!("CARGO_PKG_VERSION"),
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

fn source(net: &Network, baked: &Baked, origin: &str) -> String {
    let e = |x: f32| c_float(x);
    let mut s = format!(
        "/* {SOURCE}: SPEC §4, one forward-Euler step of the CTRNN, as the\n * gpu-align CPU path computes it (src/cpu/ctrnn.rs). Exported from {origin}. */\n#include \"{HEADER}\"\n\n"
    );
    s += "/* Weights: input j to inter i at [j * 7 + i], inter j to inter i at\n * [j * 7 + i], inter j to output i at [j * 5 + i]. */\n";
    s += &c_array("INPUT_WEIGHT", &net.input_weight);
    s += &c_array("INTER_WEIGHT", &net.inter_weight);
    s += &c_array("OUTPUT_WEIGHT", &net.output_weight);
    s += "/* k = dt / tau. */\n";
    s += &c_array("INTER_RATE", &net.inter_rate);
    s += &c_array("OUTPUT_RATE", &net.output_rate);
    s += &c_array("INTER_BIAS", &net.inter_bias);
    let _ = writeln!(
        s,
        "static const float OUTPUT_BIAS = {};",
        e(net.output_bias)
    );
    let _ = writeln!(
        s,
        "/* The firing rate of an input neuron whose input is 1: sigma(gain). */\nstatic const float INPUT_ON = {};",
        e(net.input_on)
    );
    if let Some(k) = baked.input_rate {
        let _ = writeln!(
            s,
            "static const float GAIN = {};\nstatic const float INPUT_RATE = {};",
            e(net.gain),
            e(k)
        );
    }
    let _ = writeln!(
        s,
        "/* e-puck motor steps per second at |c| = 1. */\nstatic const float MAX_STEPS_S = {};\n",
        e(baked.max_steps_s)
    );
    let c = exp_constants::POLY.map(c_float);
    let _ = write!(
        s,
        r#"typedef union {{ float f; uint32_t u; }} bits32;

/* e^x, straight-line f32 (src/model/sigmoid.rs): Cody-Waite reduction,
 * Cephes' polynomial, the power of two from the exponent bits. */
static float exp_twin(float x) {{
    const float rounder = {round}; /* 1.5 * 2^23 */
    bits32 t, scale;
    float n, r, p, y;
    if (x < {low}) x = {low};
    if (x > {high}) x = {high};
    t.f = x * {log2e} + rounder;
    n = t.f - rounder;
    r = (x - n * {ln2_hi}) - n * {ln2_lo};
    p = {c0};
    p = p * r + {c1};
    p = p * r + {c2};
    p = p * r + {c3};
    p = p * r + {c4};
    p = p * r + {c5};
    y = p * (r * r) + r + 1.0f;
    scale.u = (uint32_t)((int32_t)t.u - (int32_t){round_bits:#010x} + 127) << 23;
    return y * scale.f;
}}

static float sigmoid(float x) {{
    return 1.0f / (1.0f + exp_twin(-x));
}}

void gpu_align_init(gpu_align_state *state) {{
{zeros}}}

gpu_align_output gpu_align_step(gpu_align_state *state, uint8_t sensors, uint8_t message) {{
    float input_rate[{INPUT_NEURONS}], inter_rate[{INTER_NEURONS}], o[{OUTPUT_NEURONS}];
    const float *emit_on;
    const uint32_t inputs = (uint32_t)sensors | ((uint32_t)(message & 7u) << 8);
    gpu_align_output out;
    int i, j;
"#,
        round = e(exp_constants::ROUND),
        round_bits = exp_constants::ROUND.to_bits(),
        zeros = zeros(),
        low = e(exp_constants::LOW),
        high = e(exp_constants::HIGH),
        log2e = e(exp_constants::LOG2_E),
        ln2_hi = e(exp_constants::LN2_HI),
        ln2_lo = e(exp_constants::LN2_LO),
        c0 = c[0],
        c1 = c[1],
        c2 = c[2],
        c3 = c[3],
        c4 = c[4],
        c5 = c[5],
    );
    if baked.input_rate.is_some() {
        s += r#"    /* Input neurons integrate their input (config input_tau_s). */
    for (j = 0; j < 11; j++) {
        const float y = state->input[j];
        state->input[j] = y + INPUT_RATE * ((((inputs >> j) & 1u) ? GAIN : 0.0f) - y);
        input_rate[j] = sigmoid(state->input[j]);
    }
"#;
    } else {
        s += r#"    /* Input neurons follow their input within the step: sigma(g) or sigma(0). */
    for (j = 0; j < 11; j++) input_rate[j] = ((inputs >> j) & 1u) ? INPUT_ON : 0.5f;
"#;
    }
    let emit_on = match baked.emission {
        Emission::Rate => "o; /* the firing rates (SPEC §9.2) */",
        Emission::Potential => "state->output; /* the cell potentials (config emission) */",
    };
    let _ = write!(
        s,
        r#"    /* Synchronous: every right-hand side sees the potentials from before the update. */
    for (j = 0; j < 7; j++) inter_rate[j] = sigmoid(state->inter[j] + INTER_BIAS[j]);
    for (i = 0; i < 7; i++) {{
        float rhs = INPUT_WEIGHT[i] * input_rate[0];
        float y;
        for (j = 1; j < 11; j++) rhs = rhs + INPUT_WEIGHT[j * 7 + i] * input_rate[j];
        for (j = 0; j < 7; j++) rhs = rhs + INTER_WEIGHT[j * 7 + i] * inter_rate[j];
        y = state->inter[i];
        state->inter[i] = y + INTER_RATE[i] * (rhs - y);
    }}
    for (i = 0; i < 5; i++) {{
        float rhs = OUTPUT_WEIGHT[i] * inter_rate[0];
        float y;
        for (j = 1; j < 7; j++) rhs = rhs + OUTPUT_WEIGHT[j * 5 + i] * inter_rate[j];
        y = state->output[i];
        state->output[i] = y + OUTPUT_RATE[i] * (rhs - y);
    }}
    for (i = 0; i < 5; i++) o[i] = sigmoid(state->output[i] + OUTPUT_BIAS);

    out.command = o[0] * 2.0f - 1.0f;
    {{
        const float x = out.command * MAX_STEPS_S;
        out.right_steps_s = (int16_t)(out.command >= 0.0f ? x + 0.5f : x - 0.5f);
        out.left_steps_s = (int16_t)-out.right_steps_s;
    }}
    emit_on = {emit_on}
    out.emit = emit_on[1] > 0.5f;
    out.message = (uint8_t)((emit_on[2] > 0.5f) | ((emit_on[3] > 0.5f) << 1) | ((emit_on[4] > 0.5f) << 2));
    return out;
}}
"#
    );
    s
}

/// The body of `gpu_align_init`: every potential set to 0 one by one, as
/// a loop would be compiled into a call of memset, which is not there on
/// a bare e-puck.
fn zeros() -> String {
    let mut s = String::new();
    for (array, len) in [
        ("inter", INTER_NEURONS),
        ("output", OUTPUT_NEURONS),
        ("input", INPUT_NEURONS),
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
    let inputs = if config.controller.input_tau_s.is_some() {
        11 * (3 + sigmoid)
    } else {
        0
    };
    let inter = 7 * (1 + sigmoid) + 7 * (18 + 17) + 7 * 3;
    let output = 5 * (7 + 6) + 5 * 3 + 5 * (1 + sigmoid);
    // Command, wheel steps (multiply, compare, add, convert), 4 thresholds.
    let tail = 2 + 4 + 4;
    let sigmoids = 12 + if inputs > 0 { 11 } else { 0 };
    (inputs + inter + output + tail, sigmoids)
}

fn readme(baked: &Baked, config: &Config, origin: &str) -> String {
    let (flops, divisions) = flops_per_step(config);
    let period_ms = (config.arena.dt_s * 1000.0).round();
    format!(
        r#"# An evolved controller for the e-puck

Exported by `gpu-align export` (gpu-align {version}) from {origin}: the
23-neuron CTRNN of SPEC §4 with this genotype's decoded parameters baked
in, in dependency-free C99 (`{HEADER}`, `{SOURCE}`). One step costs
{flops} floating-point operations ({divisions} of them divisions), no
allocation, {state} bytes of state per robot.

Compile it with the robot's firmware, with `-ffp-contract=off` so that
the compiler fuses no multiply-add: the controller then computes the
simulator's floats bit for bit, given the same inputs. For the e-puck2
(STM32F407, Cortex-M4F):

```sh
arm-none-eabi-gcc -std=c99 -O2 -ffp-contract=off -mcpu=cortex-m4 -mthumb \
    -mfpu=fpv4-sp-d16 -mfloat-abi=hard -c {SOURCE}
```

## The control loop

The network was evolved with a control step of {period_ms} ms
(`GPU_ALIGN_PERIOD_MS`, 5 Hz at the paper's 0.2 s). Every period, each
robot, running its own copy:

1. **Emits or stays silent.** If the last step's `emit` was 1, the robot
   sends its signal during this period, carrying the 3 bits of the last
   step's `message`. In the paper the robot's own eight infrared sensors
   do the communication, as the e-puck's infrared communication library
   (libIrcom) does it: each emitter sends in one of the period's 8 slots
   of 25 ms, and a robot cannot hear while it sends, nor two signals
   that arrive in one slot. No extra board is needed.
2. **Listens for the rest of the period**, noting which of its sensors
   S1..S8 picked up a signal (`sensors`, bit 0 = S1 at −17°, … bit 7 =
   S8 at +17°) and the message bits of the nearest sender it received
   (with libIrcom, the strongest signal). When nothing was received this
   period, it passes the message bits of the last period again (all 0
   before the first signal).
3. **Steps the network** with `gpu_align_step(&state, sensors, message)`
   and sets its wheels to `right_steps_s` and `left_steps_s` (the left
   wheel turns backwards: the robots only turn on the spot).

```c
#include "{HEADER}"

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
}}
```

(`ircom_…` and `set_wheel_speeds` stand for the firmware's own calls.)

The simulation added motor noise (±{noise} on the command) to break
deadlocks; on a robot that noise is left to the real motors, and the
controller adds none. At |c| = 1 a wheel turns at {max_steps:.1} steps/s
({vmax} m/s with the e-puck's 41 mm wheels, 1000 steps a turn).

Config that shaped this network: emission on the {emission} (SPEC §9.2),
{inputs}.
"#,
        version = env!("CARGO_PKG_VERSION"),
        state = 4 * (INTER_NEURONS + OUTPUT_NEURONS + INPUT_NEURONS),
        noise = config.controller.motor_noise,
        max_steps = baked.max_steps_s,
        vmax = config.arena.max_wheel_speed_m_s,
        emission = match baked.emission {
            Emission::Rate => "output firing rates",
            Emission::Potential => "output cell potentials",
        },
        inputs = match config.controller.input_tau_s {
            Some(tau) => format!("input neurons integrating with τ = {tau} s"),
            None => "input neurons following their input within the step".to_owned(),
        },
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
