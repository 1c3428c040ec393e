//! `gpu-align export`: the C controller, compiled by the system's C
//! compilers and driven with the inputs a trace recorded, gives the CPU
//! path's outputs bit for bit: every step's command (and wheel steps),
//! emission and message, on x86-64 at -O2 and -O0, and on 32-bit ARM
//! hard-float under qemu-user; it builds for the e-puck2's Cortex-M4F with
//! no undefined symbol (no libm, no libc). Bad configs are refused before
//! anything is written.
//!
//! Needs gcc, gcc-arm-linux-gnueabihf, qemu-user and gcc-arm-none-eabi
//! (.ci/run installs them); a missing compiler fails the test.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use gpu_align::config::{Emission, Layout, Medium, Motion};
use gpu_align::cpu::CpuEvaluator;
use gpu_align::experiments::trace::{trace, TraceRow};
use gpu_align::export::{
    drive_wheel_steps, flops_per_step, wheel_steps, EPUCK_STEPS_PER_M, HEADER, SOURCE,
};
use gpu_align::model::Params;
use gpu_align::{Config, Genotype, Model, TrialKey};

use super::util::{gpu_align, random_genotype, shaped_genotypes, succeeds};

fn fresh(name: &str) -> PathBuf {
    super::util::fresh("export", name)
}

const DRIVER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/export/driver.c");

/// The C flags of every build: C99, warnings as errors, no contraction.
const FLAGS: [&str; 6] = [
    "-std=c99",
    "-ffp-contract=off",
    "-Wall",
    "-Wextra",
    "-pedantic",
    "-Werror",
];

/// Compiles the controller in `dir` with the driver into `exe`.
fn build(cc: &str, extra: &[&str], dir: &Path, exe: &Path) {
    build_with(cc, extra, dir, Path::new(DRIVER), exe);
}

/// Compiles the controller in `dir` with the program `main` into `exe`.
fn build_with(cc: &str, extra: &[&str], dir: &Path, main: &Path, exe: &Path) {
    let out = Command::new(cc)
        .args(FLAGS)
        .args(extra)
        .arg("-I")
        .arg(dir)
        .arg(dir.join(SOURCE))
        .arg(main)
        .arg("-o")
        .arg(exe)
        .output()
        .unwrap_or_else(|e| panic!("{cc}: {e} (install it: .ci/run lists the packages)"));
    assert!(
        out.status.success(),
        "{cc} {extra:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// One step's outputs as the driver prints them.
#[derive(Debug, PartialEq)]
struct Step {
    command_bits: u32,
    right: i16,
    left: i16,
    emit: u8,
    message: u8,
    /// Under the speed output (SPEC §11): o_s's bits.
    speed_bits: Option<u32>,
}

/// A trace row as the driver reads it: the sensors (bits, or under range
/// sensing I_S1..I_S8's f32 bits), the message bits, and with proximity
/// P1..P8's f32 bits.
fn driver_line(r: &TraceRow) -> String {
    let hex = |levels: [Option<f32>; 8]| -> String {
        levels
            .iter()
            .map(|x| format!("{:08x}", x.expect("a level the trace records").to_bits()))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let sensors = match r.i_s1 {
        Some(_) => hex([
            r.i_s1, r.i_s2, r.i_s3, r.i_s4, r.i_s5, r.i_s6, r.i_s7, r.i_s8,
        ]),
        None => [r.s1, r.s2, r.s3, r.s4, r.s5, r.s6, r.s7, r.s8]
            .iter()
            .enumerate()
            .fold(0u32, |acc, (i, &b)| acc | (b as u32) << i)
            .to_string(),
    };
    let message = r.in1 as u32 | (r.in2 as u32) << 1 | (r.in3 as u32) << 2;
    let mut line = format!("{sensors} {message}");
    if r.p1.is_some() {
        line += " ";
        line += &hex([r.p1, r.p2, r.p3, r.p4, r.p5, r.p6, r.p7, r.p8]);
    }
    line + "\n"
}

fn run_driver(run: &[&str], robots: u32, rows: &[TraceRow]) -> Vec<Step> {
    let input: String = rows.iter().map(driver_line).collect();
    let mut child = Command::new(run[0])
        .args(&run[1..])
        .arg(robots.to_string())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{run:?}: {e}"));
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(out.status.success(), "{run:?}: {}", out.status);
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(' ').collect();
            Step {
                command_bits: u32::from_str_radix(f[0], 16).unwrap(),
                right: f[1].parse().unwrap(),
                left: f[2].parse().unwrap(),
                emit: f[3].parse().unwrap(),
                message: f[4].parse().unwrap(),
                speed_bits: f.get(5).map(|x| u32::from_str_radix(x, 16).unwrap()),
            }
        })
        .collect()
}

/// Every step of the trace against the controller's: the command of step
/// t (and under the speed output o_s), and the emission and message that
/// step t + 1 sent.
fn compare(what: &str, config: &Config, rows: &[TraceRow], steps: &[Step]) {
    let n = config.arena.robots as usize;
    let max = (config.arena.max_wheel_speed_m_s * EPUCK_STEPS_PER_M) as f32;
    assert_eq!(steps.len(), rows.len(), "{what}");
    for (k, (row, step)) in rows.iter().zip(steps).enumerate() {
        let at = format!("{what}: step {} robot {}", row.step, row.robot);
        assert_eq!(step.command_bits, row.command.to_bits(), "{at}: command");
        assert_eq!(
            step.speed_bits,
            row.speed.map(f32::to_bits),
            "{at}: speed output"
        );
        let wheels = match config.arena.motion {
            Motion::Spin => {
                let right = wheel_steps(row.command, max);
                (right, -right)
            }
            Motion::Drive => {
                let p = Params::new(config);
                let f = config.arena.forward_speed as f32;
                drive_wheel_steps(row.command, f, p.steer_share, row.speed, max)
            }
        };
        assert_eq!((step.right, step.left), wheels, "{at}: wheels");
        if let Some(next) = rows.get(k + n) {
            assert_eq!(step.emit, next.emitted, "{at}: emission");
            if next.emitted == 1 {
                let sent = next.m1 | next.m2 << 1 | next.m3 << 2;
                assert_eq!(step.message, sent, "{at}: message");
            }
        }
    }
}

fn genotypes() -> Vec<(String, Genotype)> {
    let examples = concat!(env!("CARGO_MANIFEST_DIR"), "/examples");
    let load = |name: &str| {
        Genotype::load_all(&Path::new(examples).join(name))
            .unwrap()
            .remove(0)
    };
    vec![
        ("evolved.json".into(), load("evolved.json")),
        ("talking.json".into(), load("talking.json")),
        ("random 11".into(), random_genotype(11)),
    ]
}

#[test]
fn the_exported_controller_computes_the_cpu_paths_bits() {
    let root = fresh("bits");
    let mut compared = 0;
    let mut emitted = 0;
    // Every option the C takes a different shape under: emission on the
    // rates or the potentials, input neurons that integrate or follow.
    let options = [
        (Emission::Rate, None),
        (Emission::Potential, None),
        (Emission::Rate, Some(0.6)),
    ];
    for (emission, input_tau_s) in options {
        for (g, (name, genotype)) in genotypes().iter().enumerate() {
            let mut config = Config::default();
            config.controller.emission = emission;
            config.controller.input_tau_s = input_tau_s;
            let dir = root.join(format!("{emission:?}-{input_tau_s:?}-{g}"));
            gpu_align::export::write(&dir, genotype, &config, name).unwrap();
            let exe = |tag: &str| {
                dir.join(format!("driver-{tag}"))
                    .to_str()
                    .unwrap()
                    .to_owned()
            };
            build("gcc", &["-O2"], &dir, Path::new(&exe("o2")));
            build("gcc", &["-O0"], &dir, Path::new(&exe("o0")));
            build(
                "arm-linux-gnueabihf-gcc",
                &["-O2", "-static"],
                &dir,
                Path::new(&exe("armhf")),
            );
            let runs: [Vec<String>; 3] = [
                vec![exe("o2")],
                vec![exe("o0")],
                vec!["qemu-arm".into(), exe("armhf")],
            ];
            for robots in [2, 4, 6, 40] {
                for medium in [Medium::Ideal, Medium::HalfDuplex, Medium::Slotted] {
                    let mut config = config.clone();
                    config.arena.robots = robots;
                    config.channel.medium = medium;
                    // 40 robots on a ring would sit 64 cm from the centre, most out of range.
                    if robots == 40 {
                        config.arena.layout = Layout::Grid;
                    }
                    let model = Model::new(config.clone()).unwrap();
                    let mut cpu = CpuEvaluator::new(model.clone(), Some(1)).unwrap();
                    let key = TrialKey {
                        seed: 3,
                        trial: robots,
                    };
                    let rows = trace(&model, &mut cpu, genotype, key).unwrap().rows;
                    emitted += rows.iter().filter(|r| r.emitted == 1).count();
                    // qemu-user takes 25 µs a robot-step: 32-bit ARM runs
                    // every case but the two other media at N = 40.
                    let arm = robots < 40 || medium == Medium::Slotted;
                    for run in &runs[..if arm { 3 } else { 2 }] {
                        let run: Vec<&str> = run.iter().map(String::as_str).collect();
                        let what = format!(
                            "{name}, {emission:?}, input τ {input_tau_s:?}, N = {robots}, {medium:?}, {}",
                            run.join(" ")
                        );
                        compare(&what, &config, &rows, &run_driver(&run, robots, &rows));
                        compared += rows.len();
                    }
                }
            }
        }
    }
    // The cases exercise the messages: robots emitted on many steps.
    assert!(emitted > 50_000, "only {emitted} emissions");
    eprintln!(
        "export: {compared} robot-steps compared bit for bit, {emitted} emissions in the traces"
    );
}

/// Under drive (SPEC §10) the controller sets two wheel speeds, f + a and
/// f − a of the most: the C against the CPU path's trace of robots that
/// drive, on x86-64 and 32-bit ARM.
#[test]
fn the_exported_controller_drives_both_wheels() {
    let root = fresh("drive");
    let mut asymmetric = 0;
    for (k, forward_speed) in [0.25, 0.5].into_iter().enumerate() {
        for (g, (name, genotype)) in genotypes().iter().enumerate() {
            let mut config = Config::default();
            config.arena.motion = Motion::Drive;
            config.arena.forward_speed = forward_speed;
            let dir = root.join(format!("{k}-{g}"));
            gpu_align::export::write(&dir, genotype, &config, name).unwrap();
            let exe = dir.join("driver").to_str().unwrap().to_owned();
            let arm = dir.join("driver-armhf").to_str().unwrap().to_owned();
            build("gcc", &["-O2"], &dir, Path::new(&exe));
            build(
                "arm-linux-gnueabihf-gcc",
                &["-O2", "-static"],
                &dir,
                Path::new(&arm),
            );
            for (layout, robots) in [(Layout::Ring, 4), (Layout::Grid, 9)] {
                let mut config = config.clone();
                config.arena.layout = layout;
                config.arena.robots = robots;
                let model = Model::new(config.clone()).unwrap();
                let mut cpu = CpuEvaluator::new(model.clone(), Some(1)).unwrap();
                let key = TrialKey {
                    seed: 8,
                    trial: g as u32,
                };
                let rows = trace(&model, &mut cpu, genotype, key).unwrap().rows;
                for run in [vec![exe.as_str()], vec!["qemu-arm", arm.as_str()]] {
                    let steps = run_driver(&run, robots, &rows);
                    compare(
                        &format!("{name}, f = {forward_speed}, {layout:?}"),
                        &config,
                        &rows,
                        &steps,
                    );
                    asymmetric += steps.iter().filter(|s| s.left != -s.right).count();
                }
            }
        }
    }
    // Left is no longer minus right.
    assert!(asymmetric > 1000, "{asymmetric}");
}

/// SPEC §11's options (range sensing, the proximity sensors, H inter-
/// neurons, the speed output), alone and together under both message
/// kinds: the C takes the graded inputs as floats and drives both wheels
/// from the speed output, and gives the CPU path's bits on x86-64 and
/// 32-bit ARM.
#[test]
fn graded_inputs_and_the_speed_output_are_exported_bit_for_bit() {
    use gpu_align::config::{Message, Sensing};
    let root = fresh("graded");
    let drive = |layout: Layout, robots: u32| {
        let mut config = Config::default();
        config.arena.motion = Motion::Drive;
        config.arena.forward_speed = 0.5;
        config.arena.layout = layout;
        config.arena.robots = robots;
        config.arena.steps = 600;
        config
    };
    let mut range_spin = Config::default();
    range_spin.channel.sensing = Sensing::Range;
    let mut range = drive(Layout::Ring, 6);
    range.channel.sensing = Sensing::Range;
    let mut proximity = drive(Layout::Disc, 9);
    proximity.sensors.proximity_m = 0.03;
    let mut paced = drive(Layout::Ring, 4);
    paced.controller.speed_output = true;
    paced.controller.inter_neurons = 3;
    let every = |message: Message, input_tau_s: Option<f64>| {
        let mut config = drive(Layout::Disc, 9);
        config.channel.sensing = Sensing::Range;
        config.channel.message = message;
        config.sensors.proximity_m = 0.03;
        config.controller.speed_output = true;
        config.controller.inter_neurons = 12;
        config.controller.input_tau_s = input_tau_s;
        config
    };
    let cases = [
        ("range, spin", range_spin),
        ("range, drive", range),
        ("proximity", proximity),
        ("speed output, H = 3", paced),
        ("every option", every(Message::Network, None)),
        (
            "every option, heading messages",
            every(Message::Heading, None),
        ),
        (
            "every option, integrating inputs",
            every(Message::Network, Some(0.6)),
        ),
    ];
    let (mut lit, mut graded, mut slow, mut compared) = (0, 0, 0, 0);
    for (c, (what, config)) in cases.iter().enumerate() {
        let model = Model::new(config.clone()).unwrap();
        for (g, genotype) in shaped_genotypes(model.shape, 40 + c as u32)
            .iter()
            .enumerate()
        {
            let dir = root.join(format!("{c}-{g}"));
            gpu_align::export::write(&dir, genotype, config, what).unwrap();
            let exe = dir.join("driver").to_str().unwrap().to_owned();
            let arm = dir.join("driver-armhf").to_str().unwrap().to_owned();
            build("gcc", &["-O2"], &dir, Path::new(&exe));
            build(
                "arm-linux-gnueabihf-gcc",
                &["-O2", "-static"],
                &dir,
                Path::new(&arm),
            );
            let mut cpu = CpuEvaluator::new(model.clone(), Some(1)).unwrap();
            let key = TrialKey {
                seed: 12,
                trial: g as u32,
            };
            let rows = trace(&model, &mut cpu, genotype, key).unwrap().rows;
            lit += rows
                .iter()
                .filter(|r| r.p1.is_some_and(|_| proximity_of(r) > 0.0))
                .count();
            graded += rows
                .iter()
                .filter(|r| r.i_s1.is_some_and(|_| strength_of(r) > 0.5))
                .count();
            slow += rows
                .iter()
                .filter(|r| r.speed.is_some_and(|v| v < 0.9))
                .count();
            for run in [vec![exe.as_str()], vec!["qemu-arm", arm.as_str()]] {
                let steps = run_driver(&run, config.arena.robots, &rows);
                compare(
                    &format!("{what}, genotype {g}, {}", run.join(" ")),
                    config,
                    &rows,
                    &steps,
                );
                compared += rows.len();
            }
        }
    }
    // The cases exercise the new inputs and output: bodies seen, signals
    // heard at a range, robots slower than the most.
    assert!(
        lit > 1000 && graded > 1000 && slow > 1000,
        "{lit} {graded} {slow}"
    );
    eprintln!("export: {compared} robot-steps of SPEC §11's options compared bit for bit");
}

/// The largest proximity input of a row.
fn proximity_of(r: &TraceRow) -> f32 {
    [r.p1, r.p2, r.p3, r.p4, r.p5, r.p6, r.p7, r.p8]
        .iter()
        .map(|x| x.unwrap())
        .fold(0.0, f32::max)
}

/// The largest sensor level of a row.
fn strength_of(r: &TraceRow) -> f32 {
    [
        r.i_s1, r.i_s2, r.i_s3, r.i_s4, r.i_s5, r.i_s6, r.i_s7, r.i_s8,
    ]
    .iter()
    .map(|x| x.unwrap())
    .fold(0.0, f32::max)
}

/// The maps a firmware makes the graded inputs with,
/// `gpu_align_range_input` and `gpu_align_proximity_input`, against SPEC
/// §11's as the CPU path computes them, over the range, its edges and
/// beyond, on x86-64 and 32-bit ARM.
#[test]
fn the_graded_inputs_maps_are_the_cpu_paths() {
    use gpu_align::config::Sensing;
    use gpu_align::model::motion::{proximity_level, range_level};
    let dir = fresh("maps");
    let mut config = Config::default();
    config.arena.motion = Motion::Drive;
    config.channel.sensing = Sensing::Range;
    config.channel.range_m = 0.3;
    config.sensors.proximity_m = 0.027;
    let model = Model::new(config.clone()).unwrap();
    let genotype = shaped_genotypes(model.shape, 3).remove(0);
    gpu_align::export::write(&dir, &genotype, &config, "maps").unwrap();
    let main = dir.join("maps.c");
    std::fs::write(
        &main,
        "#include <inttypes.h>\n#include <stdio.h>\n#include <string.h>\n#include \"gpu_align_controller.h\"\n\
         int main(void) {\n    uint32_t a, r, p;\n    float x, q, g;\n\
         while (scanf(\"%\" SCNx32, &a) == 1) {\n        memcpy(&x, &a, 4);\n\
         q = gpu_align_range_input(x);\n        g = gpu_align_proximity_input(x);\n\
         memcpy(&r, &q, 4);\n        memcpy(&p, &g, 4);\n\
         printf(\"%08\" PRIx32 \" %08\" PRIx32 \"\\n\", r, p);\n    }\n    return 0;\n}\n",
    )
    .unwrap();
    let p = &model.params;
    let mut xs: Vec<f32> = (-20..400).map(|k| k as f32 * 0.001).collect();
    for edge in [0.0f32, 0.3, 0.027, 1.0 / p.range_scale, p.proximity_m] {
        let b = edge.to_bits();
        xs.extend([
            edge,
            f32::from_bits(b + 1),
            f32::from_bits(b.saturating_sub(1)),
            -edge,
        ]);
    }
    xs.extend([f32::MAX, -f32::MAX, 1e-30, -1e-30]);
    let input: String = xs
        .iter()
        .map(|x| format!("{:08x}\n", x.to_bits()))
        .collect();
    let expected: Vec<String> = xs
        .iter()
        .map(|&x| {
            format!(
                "{:08x} {:08x}",
                range_level(p, x).to_bits(),
                proximity_level(p, x).to_bits()
            )
        })
        .collect();
    let got = on_both_targets(&dir, &main, "maps", &input);
    for (cc, lines) in got {
        assert_eq!(lines.len(), expected.len(), "{cc}");
        for (k, (g, e)) in lines.iter().zip(&expected).enumerate() {
            assert_eq!(g, e, "{cc}: x = {:e}", xs[k]);
        }
    }
}

/// The lines the program `main`, built with the controller in `dir` for
/// x86-64 and for 32-bit ARM (run under qemu-arm), prints for `input`:
/// (compiler, lines) for each.
fn on_both_targets(
    dir: &Path,
    main: &Path,
    tag: &str,
    input: &str,
) -> Vec<(&'static str, Vec<String>)> {
    [
        ("gcc", vec!["-O2"], None),
        (
            "arm-linux-gnueabihf-gcc",
            vec!["-O2", "-static"],
            Some("qemu-arm"),
        ),
    ]
    .into_iter()
    .map(|(cc, extra, emulator)| {
        let exe = dir.join(format!("{tag}-{cc}"));
        build_with(cc, &extra, dir, main, &exe);
        (cc, run_with_input(emulator, &exe, input))
    })
    .collect()
}

/// The lines `exe` (under `emulator`, where given) prints for `input`.
fn run_with_input(emulator: Option<&str>, exe: &Path, input: &str) -> Vec<String> {
    let mut command = match emulator {
        Some(emulator) => {
            let mut c = Command::new(emulator);
            c.arg(exe);
            c
        }
        None => Command::new(exe),
    };
    let mut child = command
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{exe:?}: {}", out.status);
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect()
}

#[test]
fn the_controller_builds_for_the_epuck2_without_libraries() {
    let dir = fresh("m4");
    let (_, genotype) = genotypes().remove(0);
    let config = Config::default();
    gpu_align::export::write(&dir, &genotype, &config, "evolved.json").unwrap();
    let object = dir.join("controller.o");
    let cortex = [
        "-O2",
        "-mcpu=cortex-m4",
        "-mthumb",
        "-mfpu=fpv4-sp-d16",
        "-mfloat-abi=hard",
        "-c",
    ];
    let out = Command::new("arm-none-eabi-gcc")
        .args(FLAGS)
        .args(cortex)
        .arg(dir.join(SOURCE))
        .arg("-o")
        .arg(&object)
        .output()
        .expect("arm-none-eabi-gcc (gcc-arm-none-eabi)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Dependency-free: the object calls nothing outside itself (no libm,
    // no soft-float helpers: the FPU does every float operation).
    let tool = |name: &str, args: &[&str]| {
        let out = Command::new(name).args(args).arg(&object).output().unwrap();
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let undefined = tool("arm-none-eabi-nm", &["-u"]);
    assert_eq!(undefined.trim(), "", "undefined symbols");
    let symbols = tool("arm-none-eabi-nm", &[]);
    assert!(
        symbols.contains("T gpu_align_step") && symbols.contains("T gpu_align_init"),
        "{symbols}"
    );
    let size = tool("arm-none-eabi-size", &[]);
    let fields: Vec<u64> = size
        .lines()
        .nth(1)
        .unwrap()
        .split_whitespace()
        .take(3)
        .map(|x| x.parse().unwrap())
        .collect();
    let (flops, divisions) = flops_per_step(&config);
    eprintln!(
        "export: Cortex-M4F -O2: text {} B, data {} B, bss {} B; {flops} float operations a step ({divisions} divisions)",
        fields[0], fields[1], fields[2]
    );
    // The parameters (182 of them as 188 floats) are read-only data in text.
    assert!(fields[0] > 188 * 4, "{size}");
    // The header is C99 on its own too.
    let out = Command::new("gcc")
        .args(FLAGS)
        .args(["-fsyntax-only", "-x", "c"])
        .arg(dir.join(HEADER))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn export_refuses_what_it_cannot_honour_and_overwrites_nothing() {
    let dir = fresh("refused");
    let genotype = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/evolved.json");
    let d = dir.to_str().unwrap();
    let configs = [
        ("received", "[channel]\nreceived_message = 5\n", "channel.received_message"),
        (
            "bearings",
            "[channel]\nsensor_bearings_deg = [-10.0, -50.0, -90.0, -150.0, 150.0, 90.0, 50.0, 17.0]\n",
            "channel.sensor_bearings_deg",
        ),
    ];
    for (name, text, key) in configs {
        let config = fresh(name).with_extension("toml");
        std::fs::write(&config, text).unwrap();
        let out = gpu_align(&[
            "export",
            "--genotype",
            genotype,
            "--config",
            config.to_str().unwrap(),
            "-o",
            d,
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(key), "{stderr}");
        assert!(!dir.exists(), "{name}: wrote something");
    }
    succeeds(&["export", "--genotype", genotype, "-o", d]);
    let written = std::fs::read(dir.join(SOURCE)).unwrap();
    let out = gpu_align(&[
        "export",
        "--genotype",
        concat!(env!("CARGO_MANIFEST_DIR"), "/examples/talking.json"),
        "-o",
        d,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    assert_eq!(std::fs::read(dir.join(SOURCE)).unwrap(), written);
    // The emission option is honoured: the potentials' controller differs.
    let potential = fresh("potential").with_extension("toml");
    std::fs::write(&potential, "[controller]\nemission = \"potential\"\n").unwrap();
    succeeds(&[
        "export",
        "--genotype",
        genotype,
        "--config",
        potential.to_str().unwrap(),
        "-o",
        d,
        "--force",
    ]);
    assert_ne!(std::fs::read(dir.join(SOURCE)).unwrap(), written);
}

/// The README says what the config gives (the control period, its rate,
/// the slots, the medium) and what firmware needs: when `emit` is sent,
/// what `message` holds when nothing was heard, the bearings' sign and
/// which e-puck sensor each S_i is.
#[test]
fn the_readme_says_what_the_config_gives() {
    let (_, genotype) = genotypes().remove(0);
    let read = |config: &Config, name: &str| {
        let dir = fresh(name);
        gpu_align::export::write(&dir, &genotype, config, "evolved.json").unwrap();
        // Every config exported here builds with -Werror too.
        let out = Command::new("gcc")
            .args(FLAGS)
            .args(["-c", "-o"])
            .arg(dir.join("controller.o"))
            .arg(dir.join(SOURCE))
            .output()
            .expect("gcc");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = std::fs::read_to_string(dir.join(gpu_align::export::README)).unwrap();
        // Its sentences as one line each, whatever the wrapping.
        text.split_whitespace().collect::<Vec<_>>().join(" ")
    };
    let paper = read(&Config::default(), "readme-paper");
    for says in [
        "200 ms",
        "5 Hz",
        "8 slots of 25 ms",
        "`slotted` medium",
        "is sent in the next",
        "held from the last period that received a signal",
        "counter-clockwise",
        "| e-puck | IR0 | IR1 | IR2 | IR3 | IR4 | IR5 | IR6 | IR7 |",
    ] {
        assert!(paper.contains(says), "README lacks {says:?}:\n{paper}");
    }
    let mut config = Config::default();
    config.arena.dt_s = 0.1;
    config.channel.medium = Medium::Ideal;
    let fast = read(&config, "readme-fast");
    for says in ["100 ms", "10 Hz", "8 slots of 12.5 ms", "`ideal` medium"] {
        assert!(fast.contains(says), "README lacks {says:?}:\n{fast}");
    }
    assert!(!fast.contains("5 Hz") && !fast.contains("25 ms"), "{fast}");
}

/// Under heading messages (SPEC §3) the controller is exported too: driven
/// with the message inputs a trace recorded it gives the CPU path's bits,
/// and its `gpu_align_heading_message` computes SPEC §3's message input
/// from two compass headings exactly as the CPU path does (without the
/// simulated compass noise), on x86-64 and 32-bit ARM.
#[test]
fn heading_messages_are_exported_bit_for_bit() {
    use gpu_align::config::Message;
    use gpu_align::cpu::channel::heading_message;
    let root = fresh("heading");
    let (name, genotype) = genotypes().remove(1);
    let mut config = Config::default();
    config.channel.message = Message::Heading;
    config.channel.heading_noise = 20.0;
    let dir = root.join("controller");
    gpu_align::export::write(&dir, &genotype, &config, &name).unwrap();
    let readme = std::fs::read_to_string(dir.join("README.md")).unwrap();
    assert!(
        readme.contains("gpu_align_heading_message(sender_heading")
            && readme.contains("| 3 | 135° | 0 1 0 |"),
        "{readme}"
    );
    let exe = |tag: &str| dir.join(format!("driver-{tag}"));
    build("gcc", &["-O2"], &dir, &exe("o2"));
    build(
        "arm-linux-gnueabihf-gcc",
        &["-O2", "-static"],
        &dir,
        &exe("armhf"),
    );
    let runs: [Vec<String>; 2] = [
        vec![exe("o2").to_string_lossy().into_owned()],
        vec![
            "qemu-arm".into(),
            exe("armhf").to_string_lossy().into_owned(),
        ],
    ];
    let mut emitted = 0;
    for robots in [4, 6] {
        let mut config = config.clone();
        config.arena.robots = robots;
        let model = Model::new(config.clone()).unwrap();
        let mut cpu = CpuEvaluator::new(model.clone(), Some(1)).unwrap();
        let rows = trace(
            &model,
            &mut cpu,
            &genotype,
            TrialKey {
                seed: 4,
                trial: robots,
            },
        )
        .unwrap()
        .rows;
        emitted += rows.iter().filter(|r| r.emitted == 1).count();
        for run in &runs {
            let run: Vec<&str> = run.iter().map(String::as_str).collect();
            compare(
                &format!("heading, N = {robots}, {}", run.join(" ")),
                &config,
                &rows,
                &run_driver(&run, robots, &rows),
            );
        }
    }
    assert!(emitted > 1000, "only {emitted} emissions");

    // The message input from two headings: the C against the CPU path's
    // function, over a grid of headings and the sectors' edges.
    let main = root.join("headings.c");
    std::fs::write(
        &main,
        "#include <inttypes.h>\n#include <stdio.h>\n#include <string.h>\n#include \"gpu_align_controller.h\"\n\
         int main(void) {\n    uint32_t a, b;\n    while (scanf(\"%\" SCNx32 \" %\" SCNx32, &a, &b) == 2) {\n\
         float s, r;\n        memcpy(&s, &a, 4);\n        memcpy(&r, &b, 4);\n\
         printf(\"%u\\n\", (unsigned)gpu_align_heading_message(s, r));\n    }\n    return 0;\n}\n",
    )
    .unwrap();
    let mut pairs: Vec<(f32, f32)> = vec![];
    let tau = std::f32::consts::TAU;
    for i in 0..97 {
        for j in 0..53 {
            pairs.push((tau * i as f32 / 97.0, tau * j as f32 / 53.0));
        }
    }
    for k in 0..16 {
        let edge = std::f32::consts::FRAC_PI_8 * (2 * k + 1) as f32;
        for x in [
            edge,
            f32::from_bits(edge.to_bits() + 1),
            f32::from_bits(edge.to_bits() - 1),
        ] {
            pairs.extend([(x % tau, 0.0), (0.0, x % tau), (tau - 1e-6, x % tau)]);
        }
    }
    let input: String = pairs
        .iter()
        .map(|(s, r)| format!("{:08x} {:08x}\n", s.to_bits(), r.to_bits()))
        .collect();
    let expected: Vec<String> = pairs
        .iter()
        .map(|&(s, r)| heading_message(s, r, 0.0).to_string())
        .collect();
    for (cc, got) in on_both_targets(&dir, &main, "headings", &input) {
        assert_eq!(got.len(), expected.len(), "{cc}");
        for (k, (g, e)) in got.iter().zip(&expected).enumerate() {
            assert_eq!(g, e, "{cc}: headings {:?}", pairs[k]);
        }
    }
}
