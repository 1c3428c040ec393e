//! `gpu-align evolve`: runs batched together equal runs alone, the same
//! files whatever the thread count, exact resume after SIGKILL and SIGINT,
//! and bad input refused without touching the run directory.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

use super::util::{
    files, gpu_align, kill_at_marks, rows, signal_when, succeeds, wait_until_stopped, Ending,
};

fn fresh(name: &str) -> PathBuf {
    super::util::fresh("evolve", name)
}

/// A small evolution: 8 genotypes × 2 trials of 60 steps.
const SMALL: [&str; 8] = [
    "evolve",
    "--population",
    "8",
    "--trials",
    "2",
    "--steps",
    "60",
    "--quiet",
];

/// A small evolution on the CPU path.
fn evolve(out: &Path, extra: &[&str]) -> Output {
    evolve_on("cpu", out, extra)
}

fn evolve_on(backend: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&str> = SMALL.to_vec();
    args.extend_from_slice(&["--backend", backend]);
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    succeeds(&args)
}

#[test]
fn writes_the_run_directory() {
    let dir = fresh("layout");
    evolve(&dir, &["--generations", "6", "--seed", "3"]);
    let csv = std::fs::read_to_string(dir.join("fitness.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "generation,best,mean,worst,sd,seconds,ga_seconds,robot_steps_per_s"
    );
    assert_eq!(rows(&dir.join("fitness.csv")), 6);
    for line in csv.lines().skip(1) {
        let c: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert!(
            c[4] >= 0.0 && c[3] <= c[2] && c[2] <= c[1] && c[1] <= 1.0,
            "{line}"
        );
    }
    let bests = std::fs::read_to_string(dir.join("best-per-generation.jsonl")).unwrap();
    assert_eq!(bests.lines().count(), 6);
    // best.json is a genotype file that evaluate reads, with the FF it had.
    let best: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("best.json")).unwrap()).unwrap();
    assert_eq!(best["seed"], 3);
    let generation = best["generation"].as_u64().unwrap() as usize;
    let row: Vec<f64> = csv
        .lines()
        .nth(1 + generation)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(best["fitness"].as_f64().unwrap(), row[1]);
    let all_best = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap());
    assert_eq!(all_best.fold(0.0, f64::max), row[1]);
    // The best's FF is the mean of its trials of that generation: E = 2, so trials 2g, 2g + 1.
    let evaluated = succeeds(&[
        "evaluate",
        "--genotype",
        dir.join("best.json").to_str().unwrap(),
        "--seed",
        "3",
        "--first-trial",
        &(2 * generation).to_string(),
        "--trials",
        "2",
        "--steps",
        "60",
        "--backend",
        "cpu",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&evaluated.stdout).unwrap();
    assert!((v[0]["mean"].as_f64().unwrap() - row[1]).abs() < 1e-12);
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    let config = gpu_align::Config::from_toml(&config).unwrap();
    assert_eq!(
        (
            config.ga.population,
            config.fitness.trials,
            config.arena.steps
        ),
        (8, 2, 60)
    );
    assert!(std::fs::read_to_string(dir.join("command.txt"))
        .unwrap()
        .contains("evolve"));
    let svg = std::fs::read_to_string(dir.join("fitness.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("<polyline"),
        "{svg}"
    );
}

#[test]
fn batched_runs_equal_runs_alone_and_threads_do_not_matter() {
    let batch = fresh("batch");
    evolve(
        &batch,
        &["--generations", "5", "--seed", "7", "--runs", "3"],
    );
    let all = files(&batch);
    assert!(all.contains_key("fitness-runs.svg"));
    for seed in [7, 8, 9] {
        let alone = fresh(&format!("alone-{seed}"));
        evolve(
            &alone,
            &[
                "--generations",
                "5",
                "--seed",
                &seed.to_string(),
                "--threads",
                "1",
            ],
        );
        let alone = files(&alone);
        for (name, bytes) in &alone {
            if name != "config.toml" {
                assert_eq!(
                    all.get(&format!("seed-{seed}/{name}")),
                    Some(bytes),
                    "seed {seed}: {name}"
                );
            }
        }
    }
}

#[test]
fn gpu_runs_batched_equal_runs_alone() {
    let batch = fresh("gpu-batch");
    evolve_on(
        "gpu",
        &batch,
        &["--generations", "3", "--seed", "4", "--runs", "2"],
    );
    let alone = fresh("gpu-alone");
    evolve_on("gpu", &alone, &["--generations", "3", "--seed", "5"]);
    let batch = files(&batch);
    for (name, bytes) in files(&alone) {
        if name != "config.toml" {
            assert_eq!(batch.get(&format!("seed-5/{name}")), Some(&bytes), "{name}");
        }
    }
}

/// Starts a run that takes a while: 24 genotypes × 4 trials of 600 steps a
/// generation, under `config` if one is given.
pub(super) fn spawn_long(out: &Path, config: Option<&Path>) -> Child {
    long(out, config).spawn().unwrap()
}

/// The command of `spawn_long`.
fn long(out: &Path, config: Option<&Path>) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_gpu-align"));
    command
        .args([
            "evolve",
            "--population",
            "24",
            "--trials",
            "4",
            "--steps",
            "600",
            "--generations",
            "30",
            "--seed",
            "11",
            "--runs",
            "2",
            "--backend",
            "cpu",
            "--out",
        ])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if let Some(config) = config {
        command.arg("--config").arg(config);
    }
    command
}

fn resume_args(dir: &Path) -> [&str; 6] {
    [
        "evolve",
        "--resume",
        dir.to_str().unwrap(),
        "--backend",
        "cpu",
        "--quiet",
    ]
}

fn resume(dir: &Path) -> Output {
    succeeds(&resume_args(dir))
}

fn resume_process(dir: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_gpu-align"))
        .args(resume_args(dir))
        .spawn()
        .unwrap()
}

#[test]
fn resumes_exactly_after_sigkill_and_sigint() {
    let whole = fresh("whole");
    let mut child = spawn_long(&whole, None);
    assert!(child.wait().unwrap().success());
    let expected = files(&whole);

    // SIGKILL at generations 3, 8 and 15 of 30 (the moments come from the
    // run's own rows), resuming each time.
    let killed = fresh("killed");
    killed_at_generations(&killed, None, [3, 8, 15]);
    assert_eq!(files(&killed), expected);

    // SIGINT: the generation in flight finishes, is saved, exit 130 with how to resume.
    let interrupted = fresh("interrupted");
    let csv = interrupted.join("seed-11/fitness.csv");
    let mut clean = 0;
    let stderr = loop {
        assert!(
            clean < 10,
            "the run finished before SIGINT in 10 runs out of 10"
        );
        let mut child = spawn_long(&interrupted, None);
        let ending = signal_when(&mut child, libc::SIGINT, Some(130), "generation 4", || {
            rows(&csv) >= 4
        });
        // A SIGINT in the last generation saves all 30: too late to test anything.
        if ending == Ending::MidWork && rows(&csv) < 30 {
            let mut stderr = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut stderr)
                .unwrap();
            break stderr;
        }
        clean += 1;
        std::fs::remove_dir_all(&interrupted).unwrap();
    };
    assert!(stderr.contains("--resume"), "{stderr}");
    // The first signal says at once what it waits for and how to stop now.
    assert!(
        stderr.contains("stopping after the generation in flight")
            && stderr.contains("interrupt again"),
        "{stderr}"
    );
    resume(&interrupted);
    assert_eq!(files(&interrupted), expected);
}

fn refused(args: &[&str], says: &str) {
    let out = gpu_align(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    // One line (clap adds a usage hint below its own errors).
    assert!(
        stderr.lines().next().unwrap_or("").contains(says),
        "{args:?}: {stderr}"
    );
}

#[test]
fn bad_input_is_refused_and_changes_nothing() {
    let dir = fresh("existing");
    evolve(&dir, &["--generations", "2"]);
    let before = std::fs::read_dir(&dir).unwrap().count();
    let snapshot = files(&dir);
    let checkpoint = std::fs::read(dir.join("checkpoint.bin")).unwrap();
    let d = dir.to_str().unwrap();

    refused(
        &["evolve", "--out", d, "--generations", "1"],
        "is not empty",
    );
    refused(&["evolve", "--resume", d, "--seed", "3"], "--seed");
    // Model flags too (src/cli/evolve.rs walks every one of them).
    refused(
        &["evolve", "--resume", d, "--heading-noise", "10"],
        "--heading-noise",
    );
    refused(
        &["evolve", "--resume", d, "--message", "heading"],
        "--message",
    );
    refused(&["evolve", "--groups", "641"], "multiple of the trials");
    refused(
        &["evolve", "--groups", "40"],
        "must exceed ga.elite (5), got 5 (set by --groups)",
    );
    refused(
        &["evolve", "--groups", "640", "--population", "80"],
        "--population",
    );
    refused(&["evolve", "--population", "0"], "population");
    refused(&["evolve", "--population", "5"], "ga.population");
    refused(&["evolve", "--robots", "1"], "arena.robots");
    refused(&["evolve", "--runs", "2", "--seed", "4294967295"], "seed");
    let fresh_out = fresh("gpu-too-many");
    refused(
        &[
            "evolve",
            "--robots",
            "2000",
            "--backend",
            "gpu",
            "--gpu-layout",
            "workgroup",
            "--out",
            fresh_out.to_str().unwrap(),
        ],
        "robots per group; the workgroup layout takes at most",
    );
    assert!(
        !fresh_out.exists(),
        "nothing is made when the GPU cannot take the model"
    );
    let config = fresh("bad-config").with_extension("toml");
    std::fs::write(&config, "[ga]\nelitism = 3\n").unwrap();
    refused(&["evolve", "--config", config.to_str().unwrap()], "elitism");

    // A checkpoint that is missing, truncated, corrupt or of another version.
    let no_checkpoint = fresh("no-checkpoint");
    std::fs::create_dir_all(&no_checkpoint).unwrap();
    refused(
        &["evolve", "--resume", no_checkpoint.to_str().unwrap()],
        "checkpoint.bin",
    );
    let path = dir.join("checkpoint.bin");
    let mut newer = checkpoint.clone();
    newer[8] = 9;
    for (bytes, says) in [
        (
            checkpoint[..checkpoint.len() / 2].to_vec(),
            "truncated or corrupt",
        ),
        (newer, "format version 9"),
    ] {
        std::fs::write(&path, &bytes).unwrap();
        refused(&["evolve", "--resume", d], says);
        assert_eq!(
            std::fs::read(&path).unwrap(),
            bytes,
            "the checkpoint is left as it was"
        );
    }
    std::fs::write(&path, &checkpoint).unwrap();
    // config.toml changed under the run.
    let config_path = dir.join("config.toml");
    let original = std::fs::read_to_string(&config_path).unwrap();
    std::fs::write(&config_path, original.replace("elite = 5", "elite = 4")).unwrap();
    refused(&["evolve", "--resume", d], "differs from the config");
    std::fs::write(&config_path, &original).unwrap();

    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), before);
    assert_eq!(files(&dir), snapshot);
    // A finished run resumes to nothing to do.
    let out = succeeds(&["evolve", "--resume", d]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("done"));
    assert_eq!(files(&dir), snapshot);
}

#[test]
fn one_process_at_a_time_per_run_directory() {
    let dir = fresh("locked");
    // The run stops itself at its 10th write (a few generations in), so
    // that it holds the directory however quick the machine.
    let mut child = long(&dir, None)
        .env("GPU_ALIGN_STOP_AT_WRITE", "10")
        .spawn()
        .unwrap();
    wait_until_stopped(&child);
    refused(
        &[
            "evolve",
            "--resume",
            dir.to_str().unwrap(),
            "--backend",
            "cpu",
        ],
        "in use by another gpu-align process",
    );
    refused(
        &["post-evaluate", dir.to_str().unwrap(), "--backend", "cpu"],
        "in use",
    );
    child.kill().unwrap();
    child.wait().unwrap();
    // The lock goes with the process: the run resumes.
    let out = gpu_align(&[
        "evolve",
        "--resume",
        dir.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `evolve --resume DIR --generations N [--backend B]` on `dir`.
fn extend(dir: &Path, generations: &str, backend: &str) -> Output {
    succeeds(&[
        "evolve",
        "--resume",
        dir.to_str().unwrap(),
        "--generations",
        generations,
        "--backend",
        backend,
        "--quiet",
    ])
}

/// The files of a run, but command.txt, as `files` gives them, with
/// config.toml as it is (it names the generations).
fn same_files(a: &Path, b: &Path) {
    let (a, b) = (files(a), files(b));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(&b[name] == bytes, "{name} differs");
    }
}

#[test]
fn a_finished_run_extends_to_the_run_of_more_generations() {
    for runs in ["1", "2"] {
        let whole = fresh(&format!("whole-{runs}"));
        evolve(
            &whole,
            &["--generations", "7", "--seed", "8", "--runs", runs],
        );
        let extended = fresh(&format!("extended-{runs}"));
        evolve(
            &extended,
            &["--generations", "3", "--seed", "8", "--runs", runs],
        );
        extend(&extended, "5", "cpu");
        extend(&extended, "7", "cpu");
        same_files(&whole, &extended);
        let command = std::fs::read_to_string(extended.join("command.txt")).unwrap();
        assert_eq!(command.lines().count(), 3, "{command}");
        assert!(
            command.lines().last().unwrap().contains("--generations 7"),
            "{command}"
        );
    }
    // A crash after the extension's checkpoint and before its config.toml:
    // the resume finishes the extension.
    let dir = fresh("extended-crash");
    evolve(&dir, &["--generations", "3", "--seed", "8"]);
    let before = std::fs::read(dir.join("config.toml")).unwrap();
    extend(&dir, "5", "cpu");
    std::fs::write(dir.join("config.toml"), &before).unwrap();
    extend(&dir, "7", "cpu");
    same_files(&fresh_whole(), &dir);
    // Fewer generations than are done: refused, nothing changed.
    let files_before = files(&dir);
    let out = gpu_align(&[
        "evolve",
        "--resume",
        dir.to_str().unwrap(),
        "--generations",
        "4",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("has 7 generations done"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(files(&dir) == files_before);
}

/// A 7-generation run of seed 8, alone.
fn fresh_whole() -> PathBuf {
    let dir = fresh("whole-alone");
    evolve(&dir, &["--generations", "7", "--seed", "8"]);
    dir
}

#[test]
fn a_run_moves_between_backends_exactly() {
    // On the exact shaders (Vulkan: lavapipe here) the GPU path is the
    // CPU path bit for bit, so a run resumed on the other backend writes
    // the files of a run that never moved.
    let ctx = super::gpu::context();
    assert!(
        ctx.exact,
        "{}: this test needs the exact shaders (Vulkan)",
        ctx.describe()
    );
    drop(ctx);
    let cpu = fresh("moves-cpu");
    evolve(&cpu, &["--generations", "6", "--seed", "12"]);
    let gpu = fresh("moves-gpu");
    evolve_on("gpu", &gpu, &["--generations", "6", "--seed", "12"]);
    same_files(&cpu, &gpu);
    let moved = fresh("moves-both");
    evolve(&moved, &["--generations", "2", "--seed", "12"]);
    extend(&moved, "4", "gpu");
    extend(&moved, "6", "cpu");
    same_files(&cpu, &moved);
}

#[test]
fn a_run_never_mixes_exact_and_fused_arithmetic() {
    // `--gpu-exact off` runs the driver's own compilation (gpu-fused): a
    // resume on an exact backend (or the reverse) is refused, naming the
    // flag that continues the run as it ran, and changes nothing.
    let fused = fresh("fused");
    evolve_on("gpu", &fused, &["--generations", "2", "--gpu-exact", "off"]);
    let exact = fresh("exact");
    evolve(&exact, &["--generations", "2"]);
    // (The CPU path takes no --gpu-exact: it is exact.)
    for (dir, backend, flag, says) in [
        (&fused, "gpu", &["--gpu-exact", "on"][..], "--gpu-exact off"),
        (&fused, "cpu", &[][..], "--gpu-exact off"),
        (&exact, "gpu", &["--gpu-exact", "off"][..], "--gpu-exact on"),
    ] {
        let before = files(dir);
        let checkpoint = std::fs::read(dir.join("checkpoint.bin")).unwrap();
        let d = dir.to_str().unwrap();
        let mut args = vec![
            "evolve",
            "--resume",
            d,
            "--generations",
            "3",
            "--backend",
            backend,
        ];
        args.extend_from_slice(flag);
        refused(&args, says);
        assert_eq!(files(dir), before);
        assert_eq!(
            std::fs::read(dir.join("checkpoint.bin")).unwrap(),
            checkpoint
        );
    }
    extend(&exact, "3", "gpu");
    succeeds(&[
        "evolve",
        "--resume",
        fused.to_str().unwrap(),
        "--generations",
        "3",
        "--backend",
        "gpu",
        "--gpu-exact",
        "off",
        "--quiet",
    ]);
}

/// `--start` (config `ga.start`): generation 0 holds the file's genotype
/// and mutated copies of it, the run directory keeps them as start.json,
/// and a file that cannot be read is refused before anything is written.
#[test]
fn a_run_can_start_from_given_genotypes() {
    let dir = fresh("start");
    evolve(
        &dir,
        &["--generations", "2", "--start", "examples/talking.json"],
    );
    let start = gpu_align::Genotype::load_all(&dir.join("start.json")).unwrap();
    let given = gpu_align::Genotype::load_all(Path::new("examples/talking.json")).unwrap();
    assert_eq!(start, given);
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(
        config.contains("start = \"examples/talking.json\""),
        "{config}"
    );
    // Not the random generation 0 of the same seed.
    let random = fresh("start-random");
    evolve(&random, &["--generations", "2"]);
    let first = |d: &Path| {
        std::fs::read_to_string(d.join("fitness.csv"))
            .unwrap()
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .take(5)
            .collect::<Vec<_>>()
            .join(",")
    };
    assert_ne!(first(&dir), first(&random));

    for (name, bad) in [("missing", "no/such/start.json"), ("empty", "empty-list")] {
        let path = if bad == "empty-list" {
            let p = fresh("start-empty-list").with_extension("json");
            std::fs::write(&p, "[]").unwrap();
            p
        } else {
            PathBuf::from(bad)
        };
        let out_dir = fresh(&format!("start-{name}"));
        let mut args: Vec<&str> = SMALL.to_vec();
        args.extend_from_slice(&["--backend", "cpu", "--out", out_dir.to_str().unwrap()]);
        args.extend_from_slice(&["--start", path.to_str().unwrap()]);
        let out = gpu_align(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains(path.file_name().unwrap().to_str().unwrap()),
            "{stderr}"
        );
        assert!(!out_dir.exists(), "{name}");
    }
}

/// A drive config (SPEC §10): four robots on the ring that drive at
/// f = 0.25 and score `flock`.
fn drive_config(name: &str) -> PathBuf {
    let path = fresh(name).with_extension("toml");
    std::fs::write(
        &path,
        "[arena]\nmotion = \"drive\"\n\n[fitness]\nmeasure = \"flock\"\n",
    )
    .unwrap();
    path
}

#[test]
fn a_drive_run_killed_at_marks_resumes_to_the_files_of_one_never_killed() {
    let config = drive_config("drive-kills");
    let whole = fresh("drive-whole");
    let mut child = spawn_long(&whole, Some(&config));
    assert!(child.wait().unwrap().success());
    let expected = files(&whole);
    assert!(
        std::fs::read_to_string(whole.join("config.toml"))
            .unwrap()
            .contains("motion = \"drive\""),
        "the run drove"
    );

    let killed = fresh("drive-killed");
    killed_at_generations(&killed, Some(&config), [2, 9, 17]);
    assert_eq!(files(&killed), expected);
}

/// `spawn_long` into `dir` SIGKILLed at each of `marks` (generations of
/// its run of seed 12, then of seed 11: the moments come from the run's
/// own rows), resumed after each, and resumed to its end.
fn killed_at_generations(dir: &Path, config: Option<&Path>, marks: [usize; 3]) {
    let (seed_11, seed_12) = (
        dir.join("seed-11/fitness.csv"),
        dir.join("seed-12/fitness.csv"),
    );
    let names = marks.map(|g| format!("generation {g}"));
    let clean = kill_at_marks(
        || spawn_long(dir, config),
        || resume_process(dir),
        &[
            (&names[0], &|| rows(&seed_12) >= marks[0]),
            (&names[1], &|| rows(&seed_11) >= marks[1]),
            (&names[2], &|| rows(&seed_11) >= marks[2]),
        ],
        || drop(std::fs::remove_dir_all(dir)),
    );
    eprintln!("SIGKILL: 3 kills mid-work after {clean} clean runs");
}

/// Killed while starting (at its first and second writes: config.toml,
/// command.txt), before any checkpoint: `--resume` says what happened and
/// how to go on, and the same command takes the folder back and ends with
/// the files of a run never killed.
#[test]
fn a_run_killed_before_its_first_checkpoint_starts_again_in_its_folder() {
    let args = |out: &Path| -> Vec<String> {
        [
            "evolve",
            "--population",
            "8",
            "--trials",
            "2",
            "--steps",
            "20",
            "--generations",
            "3",
            "--backend",
            "cpu",
            "--quiet",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.to_str().unwrap().to_owned()])
        .collect()
    };
    let whole = fresh("start-whole");
    let whole_args = args(&whole);
    succeeds(&whole_args.iter().map(String::as_str).collect::<Vec<_>>());
    let expected = files(&whole);
    for write in [1, 2] {
        let dir = fresh(&format!("start-killed-{write}"));
        let dir_args = args(&dir);
        let dir_args: Vec<&str> = dir_args.iter().map(String::as_str).collect();
        let out = Command::new(env!("CARGO_BIN_EXE_gpu-align"))
            .args(&dir_args)
            .env("GPU_ALIGN_CRASH_AT_WRITE", write.to_string())
            .output()
            .unwrap();
        assert!(!out.status.success(), "write {write}: aborted");
        assert!(!dir.join("checkpoint.bin").exists());
        let resumed = gpu_align(&resume_args(&dir));
        let stderr = String::from_utf8_lossy(&resumed.stderr);
        assert_eq!(resumed.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("stopped while starting") && stderr.contains("command.txt"),
            "write {write}: {stderr}"
        );
        succeeds(&dir_args);
        assert_eq!(files(&dir), expected, "write {write}");
    }
    // A folder of other files is still refused, and left as it was.
    let other = fresh("start-other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("config.toml"), "").unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let other_args = args(&other);
    refused(
        &other_args.iter().map(String::as_str).collect::<Vec<_>>(),
        "holds no run of `gpu-align evolve`",
    );
    assert_eq!(std::fs::read(other.join("notes.txt")).unwrap(), b"mine");
}
