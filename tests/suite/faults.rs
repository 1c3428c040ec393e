//! Long runs survive faults: `evolve --runs 10`, `post-evaluate` and a
//! study, each hit by 20 faults and resumed after each, end with the files
//! of an uninterrupted run. Half the faults are SIGKILL at a random moment
//! (in an evaluation or between generations); the other half abort the
//! process in the middle of its K-th file write, K random
//! (`GPU_ALIGN_CRASH_AT_WRITE`, src/files.rs): a checkpoint, a CSV row or
//! a result half written.

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};

use super::util::{files, succeeds};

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

/// Runs `first` once and then `again` until 20 faults have hit them, then
/// `again` to the end. Returns the write numbers the aborts came at.
fn fault_and_resume(
    first: &[&str],
    again: &[&str],
    dir: &Path,
    max_write: u64,
    seed: u64,
) -> Vec<u64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut aborted_at = vec![];
    for fault in 0..20 {
        let args = if fault == 0 { first } else { again };
        let mut command = Command::new(env!("CARGO_BIN_EXE_gpu-align"));
        command
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        if fault % 2 == 1 {
            let k = rng.random_range(1..=max_write);
            let out = command
                .env("GPU_ALIGN_CRASH_AT_WRITE", k.to_string())
                .stderr(Stdio::piped())
                .output()
                .unwrap();
            assert_eq!(
                out.status.signal(),
                Some(6),
                "fault {fault}: not aborted at its write {k} ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr)
            );
            aborted_at.push(k);
        } else {
            let before = progress(dir);
            let mut child = command.spawn().unwrap();
            let start = Instant::now();
            while progress(dir) <= before {
                assert!(
                    start.elapsed() < Duration::from_secs(60),
                    "fault {fault}: no progress"
                );
                assert!(
                    child.try_wait().unwrap().is_none(),
                    "fault {fault}: ended before the kill"
                );
                std::thread::sleep(Duration::from_millis(1));
            }
            std::thread::sleep(Duration::from_micros(rng.random_range(0..20_000)));
            assert!(
                child.try_wait().unwrap().is_none(),
                "fault {fault}: finished before the kill"
            );
            child.kill().unwrap();
            child.wait().unwrap();
        }
    }
    succeeds(again);
    aborted_at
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
    let aborted = fault_and_resume(&first, &again, &hit, 42, 1);
    eprintln!("evolve: aborted mid-write at writes {aborted:?}");
    assert_eq!(files(&hit), files(&whole));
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
    let (whole, hit) = (copy("post-whole"), copy("post-hit"));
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
    let again = args(&hit);
    let again: Vec<&str> = again.iter().map(String::as_str).collect();
    // A batch of 300 groups is one generation's best: a post.csv row.
    let aborted = fault_and_resume(&again, &again, &hit, 3, 2);
    eprintln!("post-evaluate: aborted mid-write at writes {aborted:?}");
    assert_eq!(files(&hit), files(&whole));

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
    let hit = fresh("study-hit");
    let again = args(&hit);
    let again: Vec<&str> = again.iter().map(String::as_str).collect();
    let aborted = fault_and_resume(&again, &again, &hit, 60, 3);
    eprintln!("study: aborted mid-write at writes {aborted:?}");
    assert_eq!(files(&hit), files(&whole));
}
