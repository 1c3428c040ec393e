//! Long runs survive faults: `evolve --runs 10`, `post-evaluate` and a
//! study, each hit by 20 faults and resumed after each, end with the files
//! of an uninterrupted run. Half the faults are SIGKILL at a moment drawn
//! from the run's own progress (in an evaluation, between writes or
//! between generations); the other half abort the process in the middle
//! of its K-th file write, K random (`GPU_ALIGN_CRASH_AT_WRITE`,
//! src/files.rs): a checkpoint, a CSV row or a result half written. Every
//! fault counted landed mid-work, on any machine: a process that finished
//! first is a clean run, checked and started over.

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use rand::{Rng, SeedableRng};

use super::util::{files, succeeds, wait_for, Ending};

fn fresh(name: &str) -> PathBuf {
    super::util::fresh("faults", name)
}

/// Rows of every CSV file under `dir`, headers aside: grow with every
/// generation or batch, and only after the command's first checkpoint.
fn progress(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .map(|e| e.unwrap().path())
        .map(|p| {
            if p.is_dir() {
                progress(&p)
            } else if p.extension().is_some_and(|x| x == "csv") {
                std::fs::read_to_string(&p).map_or(0, |t| t.lines().count().saturating_sub(1))
            } else {
                0
            }
        })
        .sum()
}

/// The faults each test lands: this many SIGKILLs mid-work and as many
/// aborts mid-write.
const FAULTS: usize = 10;

/// Runs `first` (the work from its start) and then `again` (resumes),
/// faulting one process after another until `FAULTS` SIGKILLs have landed
/// mid-work and `FAULTS` aborts mid-write, alternately; then `again` to
/// the end. A kill's moment comes from the work's own progress: once the
/// CSV rows under `dir` reach a mark drawn from the rows still to come
/// (`total` in all), and a random 0–5 ms later, so that kills land in
/// evaluations, between writes and between generations. A process that
/// finishes before its fault (the delay, or the abort's write number,
/// outlasted the work left) is a clean run: its files must be those of
/// the run never interrupted (`expected`), and `reset` starts the work
/// over. At the end the files must be `expected`; the counts are printed.
#[allow(clippy::too_many_arguments)]
fn fault_and_resume(
    what: &str,
    first: &[&str],
    again: &[&str],
    dir: &Path,
    total: usize,
    max_write: u64,
    seed: u64,
    expected: &BTreeMap<String, Vec<u8>>,
    reset: impl Fn(),
) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut kills, mut aborted_at, mut clean) = (0, vec![], 0);
    let mut from_start = true;
    while kills < FAULTS || aborted_at.len() < FAULTS {
        assert!(clean < 20, "20 clean runs before the faults landed");
        let fault = kills + aborted_at.len();
        let mut command = Command::new(env!("CARGO_BIN_EXE_gpu-align"));
        command
            .args(if from_start { first } else { again })
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        let ending = if kills > aborted_at.len() {
            let k = rng.random_range(1..=max_write);
            let out = command
                .env("GPU_ALIGN_CRASH_AT_WRITE", k.to_string())
                .stderr(Stdio::piped())
                .output()
                .unwrap();
            if out.status.signal() == Some(6) {
                aborted_at.push(k);
                Ending::MidWork
            } else {
                assert!(
                    out.status.success(),
                    "fault {fault}: neither aborted at its write {k} nor finished ({}): {}",
                    out.status,
                    String::from_utf8_lossy(&out.stderr)
                );
                Ending::Finished
            }
        } else {
            let done = progress(dir);
            let spread = (total - done) / (FAULTS - kills + 1);
            let mark = done + 1 + rng.random_range(0..spread.max(1));
            let delay = Duration::from_micros(rng.random_range(0..5_000));
            let mut child = command.spawn().unwrap();
            let what = format!("fault {fault}: row {mark} of {total}");
            if wait_for(&mut child, &what, || progress(dir) >= mark) {
                std::thread::sleep(delay);
                let _ = child.kill();
            }
            let status = child.wait().unwrap();
            if status.signal() == Some(9) {
                kills += 1;
                Ending::MidWork
            } else {
                assert!(status.success(), "{what}: {status}");
                Ending::Finished
            }
        };
        from_start = ending == Ending::Finished;
        if from_start {
            assert_eq!(
                &files(dir),
                expected,
                "fault {fault}: a clean run after faults"
            );
            clean += 1;
            reset();
        }
    }
    succeeds(again);
    eprintln!("{what}: {FAULTS} kills mid-work, aborts mid-write at writes {aborted_at:?}, {clean} clean runs");
    assert_eq!(&files(dir), expected);
}

#[test]
fn evolve_survives_20_faults() {
    let run = |out: &Path| -> Vec<String> {
        [
            "evolve",
            "--runs",
            "10",
            "--population",
            "16",
            "--trials",
            "2",
            "--steps",
            "60",
            "--generations",
            "250",
            "--seed",
            "5",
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
    let whole = fresh("evolve-whole");
    succeeds(&run(&whole).iter().map(String::as_str).collect::<Vec<_>>());
    let expected = files(&whole);
    let hit = fresh("evolve-hit");
    let first = run(&hit);
    let first: Vec<&str> = first.iter().map(String::as_str).collect();
    let again = [
        "evolve",
        "--resume",
        hit.to_str().unwrap(),
        "--backend",
        "cpu",
        "--quiet",
    ];
    // A generation of 10 runs writes 21 times: a fitness.csv row and a
    // best per run, then the checkpoint.
    fault_and_resume(
        "evolve",
        &first,
        &again,
        &hit,
        progress(&whole),
        42,
        1,
        &expected,
        || drop(std::fs::remove_dir_all(&hit)),
    );
}

#[test]
fn post_evaluate_survives_20_faults() {
    let evolved = fresh("post-evolved");
    succeeds(&[
        "evolve",
        "--runs",
        "2",
        "--population",
        "8",
        "--trials",
        "2",
        "--steps",
        "60",
        "--generations",
        "30",
        "--seed",
        "3",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        evolved.to_str().unwrap(),
    ]);
    let copy = |name: &str| {
        let dir = fresh(name);
        let status = Command::new("cp")
            .arg("-r")
            .arg(&evolved)
            .arg(&dir)
            .status()
            .unwrap();
        assert!(status.success());
        dir
    };
    let (whole, hit) = (copy("post-whole"), fresh("post-hit"));
    let reset = || {
        let _ = std::fs::remove_dir_all(&hit);
        let status = Command::new("cp")
            .arg("-r")
            .arg(&evolved)
            .arg(&hit)
            .status()
            .unwrap();
        assert!(status.success());
    };
    reset();
    let args = |dir: &Path| -> Vec<String> {
        [
            "post-evaluate",
            dir.to_str().unwrap(),
            "--trials",
            "300",
            "--batch-groups",
            "300",
            "--backend",
            "cpu",
            "-q",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    succeeds(&args(&whole).iter().map(String::as_str).collect::<Vec<_>>());
    let expected = files(&whole);
    let again = args(&hit);
    let again: Vec<&str> = again.iter().map(String::as_str).collect();
    // A batch of 300 groups is one generation's best: a post.csv row.
    fault_and_resume(
        "post-evaluate",
        &again,
        &again,
        &hit,
        progress(&whole),
        3,
        2,
        &expected,
        reset,
    );

    // An abort at each of the first writes of a new post-evaluation (its
    // progress, then its first row): the next run goes on from there.
    for k in 1..=3 {
        let started = copy(&format!("post-start-{k}"));
        let status = Command::new(env!("CARGO_BIN_EXE_gpu-align"))
            .args(args(&started))
            .env("GPU_ALIGN_CRASH_AT_WRITE", k.to_string())
            .stderr(Stdio::null())
            .status()
            .unwrap();
        assert_eq!(status.signal(), Some(6), "write {k}");
        succeeds(
            &args(&started)
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
        );
        assert_eq!(files(&started), files(&whole), "aborted at write {k}");
    }
}

#[test]
fn a_study_survives_20_faults() {
    let file = fresh("study").with_extension("toml");
    std::fs::write(
        &file,
        r#"
name = "faults"
seeds = [1, 2, 3]
generations = 40
post_trials = 50

[base.arena]
steps = 60

[base.ga]
population = 8

[base.fitness]
trials = 2

[[conditions]]
label = "slotted"

[[conditions]]
label = "ideal"
overrides = { "channel.medium" = "ideal" }
"#,
    )
    .unwrap();
    let args = |out: &Path| -> Vec<String> {
        [
            "study",
            "run",
            file.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let whole = fresh("study-whole");
    succeeds(&args(&whole).iter().map(String::as_str).collect::<Vec<_>>());
    let expected = files(&whole);
    let hit = fresh("study-hit");
    let again = args(&hit);
    let again: Vec<&str> = again.iter().map(String::as_str).collect();
    fault_and_resume(
        "study",
        &again,
        &again,
        &hit,
        progress(&whole),
        60,
        3,
        &expected,
        || drop(std::fs::remove_dir_all(&hit)),
    );
}
