//! Shared helpers: configs, random genotypes, hand-built robot states, and
//! running the binary.

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::Child;
use std::time::{Duration, Instant};

use gpu_align::config::{Layout, Medium};
use gpu_align::cpu::lanes::{F32s, Mask, U32s};
use gpu_align::cpu::robot::RobotLanes;
use gpu_align::model::genotype::{Shape, GENES};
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

/// Two genotypes of `shape` (SPEC §11): one at random, one whose inters
/// all drive the emission output hard (it talks most steps).
pub fn shaped_genotypes(shape: Shape, seed: u32) -> Vec<Genotype> {
    let s = shape;
    let random = |k: u32| -> Vec<f32> {
        (0..s.genes() as u32)
            .map(|i| unit(pcg4d([seed, i, k, 0x0B75])[0]))
            .collect()
    };
    let mut talkative = random(1);
    let to_outputs = s.inputs * s.inters + s.inters * s.inters;
    for j in 0..s.inters {
        talkative[to_outputs + j * s.outputs + 1] = 1.0;
    }
    talkative[s.genes() - 2] = 1.0; // β_o = −2
    [random(0), talkative]
        .into_iter()
        .map(|g| Genotype::shaped(s, g).unwrap())
        .collect()
}

pub fn random_genotypes(count: u32, seed: u32) -> Vec<Genotype> {
    (0..count)
        .map(|g| random_genotype(seed.wrapping_mul(7919).wrapping_add(g)))
        .collect()
}

/// A robot with the given heading in every lane, silent, all else 0.
pub fn robot(heading: f32) -> RobotLanes {
    RobotLanes::at_start(F32s::splat(heading), F32s::splat(0.0), F32s::splat(0.0))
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

/// How long a child may take to reach its next mark of progress before a
/// test calls it hung. A hang guard only, never a verdict on speed: a
/// one-core machine under load and the portable lanes stay far inside it.
pub const HANG_GUARD: Duration = Duration::from_secs(900);

/// Rows of a CSV file, its header aside (0 while it does not exist).
pub fn rows(csv: &Path) -> usize {
    std::fs::read_to_string(csv).map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// How a child that a test meant to stop mid-work ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// The signal landed while the child was still at work.
    MidWork,
    /// The child finished on its own first (exit 0): a clean run.
    Finished,
}

/// Waits until `reached()` holds or the child exits. Returns whether the
/// child is still running; a child that exits must have succeeded.
pub fn wait_for(child: &mut Child, what: &str, reached: impl Fn() -> bool) -> bool {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "{what}: the child failed first: {status}");
            return false;
        }
        if reached() {
            return true;
        }
        assert!(
            start.elapsed() < HANG_GUARD,
            "hang guard: {what} not reached in {HANG_GUARD:?}"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Sends `signal` to the child once `reached()` holds, and waits for it.
/// MidWork where the signal came while the child was at work (it then died
/// of the signal, or exited with `interrupted`, the code it gives on one),
/// Finished where it had already exited 0.
pub fn signal_when(
    child: &mut Child,
    signal: i32,
    interrupted: Option<i32>,
    what: &str,
    reached: impl Fn() -> bool,
) -> Ending {
    if wait_for(child, what, reached) {
        // SAFETY: kill has no preconditions; the child is not yet reaped.
        unsafe { libc::kill(child.id() as i32, signal) };
    }
    let status = child.wait().unwrap();
    if status.signal() == Some(signal) || (interrupted.is_some() && status.code() == interrupted) {
        Ending::MidWork
    } else {
        assert!(status.success(), "{what}: {status}");
        Ending::Finished
    }
}

/// SIGKILLs the child once `reached()` holds (see `signal_when`).
pub fn kill_when(child: &mut Child, what: &str, reached: impl Fn() -> bool) -> Ending {
    signal_when(child, libc::SIGKILL, None, what, reached)
}

/// Kills a resumable run at each of `marks` in turn: `start` spawns its
/// first process, `resume` each one after a kill, and the last resume runs
/// to the end. A run that finishes before a kill lands (a quick machine,
/// or a late poll) is one clean run, not a failure: `reset` clears its
/// directory and the schedule starts over, at most 10 times. Returns the
/// number of clean runs it took; every kill of the last schedule landed
/// mid-work.
pub fn kill_at_marks(
    mut start: impl FnMut() -> Child,
    mut resume: impl FnMut() -> Child,
    marks: &[(&str, &dyn Fn() -> bool)],
    mut reset: impl FnMut(),
) -> usize {
    'schedule: for clean in 0..10 {
        let mut child = start();
        for (what, reached) in marks {
            if kill_when(&mut child, what, reached) == Ending::Finished {
                eprintln!("finished before the kill at {what}: a clean run, drawn again");
                reset();
                continue 'schedule;
            }
            child = resume();
        }
        let status = child.wait().unwrap();
        assert!(status.success(), "the last resume: {status}");
        return clean;
    }
    panic!("the run finished before its kills in 10 schedules out of 10")
}

/// Waits until the child has stopped itself (`GPU_ALIGN_STOP_AT_WRITE`,
/// src/files.rs): its state in /proc is `T`.
pub fn wait_until_stopped(child: &Child) {
    let stat = format!("/proc/{}/stat", child.id());
    let start = Instant::now();
    // The state follows the parenthesised command name.
    while !std::fs::read_to_string(&stat).is_ok_and(|s| {
        s.rsplit_once(") ")
            .is_some_and(|(_, rest)| rest.starts_with('T'))
    }) {
        assert!(
            start.elapsed() < HANG_GUARD,
            "hang guard: the child never stopped at its write"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}
