//! Shared helpers: configs, random genotypes, hand-built robot states, and
//! running the binary.

use std::collections::BTreeMap;
use std::path::Path;

use gpu_align::config::{Layout, Medium};
use gpu_align::cpu::lanes::{F32s, Mask, U32s};
use gpu_align::cpu::trial::RobotLanes;
use gpu_align::model::genotype::GENES;
use gpu_align::model::random::{pcg4d, unit};
use gpu_align::{Config, Genotype, Model};

pub fn model(layout: Layout, robots: u32, medium: Medium) -> Model {
    let mut config = Config::default();
    config.arena.layout = layout;
    config.arena.robots = robots;
    config.channel.medium = medium;
    Model::new(config).unwrap()
}

/// A channel without noise or loss: what is received follows from the rules alone.
pub fn noiseless(layout: Layout, robots: u32, medium: Medium) -> Model {
    let mut config = model(layout, robots, medium).config;
    config.channel.bearing_noise_deg = 0.0;
    config.channel.distance_noise_m = 0.0;
    config.channel.loss_near = 0.0;
    config.channel.loss_far = 0.0;
    Model::new(config).unwrap()
}

pub fn random_genotype(seed: u32) -> Genotype {
    Genotype::new(
        (0..GENES as u32)
            .map(|i| unit(pcg4d([seed, i, 0xC0FFEE, 3])[0]))
            .collect(),
    )
    .unwrap()
}

/// A random genotype whose robots emit most steps: every inter neuron
/// drives the emission output hard.
pub fn talkative(seed: u32) -> Genotype {
    let mut genes = random_genotype(seed).genes().to_vec();
    for j in 0..7 {
        genes[126 + j * 5 + 1] = 1.0; // w(inter → output 20) = +6
    }
    genes[180] = 1.0; // β_o = −2
    Genotype::new(genes).unwrap()
}

pub fn random_genotypes(count: u32, seed: u32) -> Vec<Genotype> {
    (0..count)
        .map(|g| random_genotype(seed.wrapping_mul(7919).wrapping_add(g)))
        .collect()
}

/// A robot with the given heading in every lane, silent, all else 0.
pub fn robot(heading: f32) -> RobotLanes {
    RobotLanes::at_start(F32s::splat(heading))
}

pub fn emitting(heading: f32, message: u32) -> RobotLanes {
    RobotLanes {
        emitting: Mask::splat(true),
        message_out: U32s::splat(message),
        ..robot(heading)
    }
}

/// Runs the gpu-align binary.
pub fn gpu_align(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_gpu-align"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs the gpu-align binary, which must succeed.
pub fn succeeds(args: &[&str]) -> std::process::Output {
    let out = gpu_align(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A path that does not exist yet, in a temporary folder of this test run.
pub fn fresh(module: &str, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir()
        .join(format!("gpu-align-{module}-{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.parent().unwrap()).unwrap();
    dir
}

/// Every file under `dir` by relative path, with fitness.csv's wall-clock
/// columns dropped; command.txt (which names the directory) and the
/// (empty) lock file left out.
pub fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut all = BTreeMap::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let name = path.strip_prefix(dir).unwrap().to_str().unwrap().to_owned();
            let bytes = std::fs::read(&path).unwrap();
            match path.file_name().unwrap().to_str().unwrap() {
                "command.txt" | ".gpu-align.lock" => {}
                "fitness.csv" => {
                    all.insert(name, without_wall_clock(&bytes));
                }
                // The checkpoint counts fitness.csv's bytes, which include wall-clock figures.
                "checkpoint.bin" => {}
                _ => {
                    all.insert(name, bytes);
                }
            }
        }
    }
    all
}

pub fn without_wall_clock(csv: &[u8]) -> Vec<u8> {
    let text = String::from_utf8(csv.to_vec()).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = ["seconds", "ga_seconds", "robot_steps_per_s"];
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !wall.contains(&header[i]))
        .collect();
    std::iter::once(header.join(","))
        .chain(lines.map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i]).collect::<Vec<_>>().join(",")
        }))
        .collect::<Vec<_>>()
        .join("\n")
        .into_bytes()
}
