//! `gpu-align study`: a study file run locally and resumed after SIGKILL,
//! the same results whatever the split into tasks, the Slurm scripts, and
//! bad study files refused before anything runs. (tests/slurm.sh runs a
//! study on a real Slurm.)

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use super::util::gpu_align;

fn fresh(name: &str) -> PathBuf {
    super::util::fresh("study", name)
}

pub const STUDY: &str = r#"
name = "tiny"
seeds = [1, 2]
generations = 12
post_trials = 20

[base.arena]
steps = 300

[base.ga]
population = 16

[base.fitness]
trials = 4

[[conditions]]
label = "slotted"

[[conditions]]
label = "ideal"
overrides = { "channel.medium" = "ideal" }

[analyses]
polarisation = { robots = [3, 4], trials = 3, seed = 7 }
communication = { robots = 2, seed = 7 }
"#;

fn study_file(name: &str, text: &str) -> PathBuf {
    let path = fresh(name).with_extension("toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "study",
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ];
    args.extend_from_slice(extra);
    let out = gpu_align(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn a_study_resumes_after_sigkill_and_any_split_gives_the_same_results() {
    let file = study_file("study", STUDY);
    let whole = fresh("whole");
    let out = run(&file, &whole, &[]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("| slotted | 2 |") && table.contains("| ideal | 2 |"),
        "{table}"
    );
    let results = std::fs::read(whole.join("results.csv")).unwrap();
    assert!(whole.join("results.svg").exists() && whole.join("results.md").exists());

    // Killed twice mid-study (once while evolving the second condition), then finished.
    let killed = fresh("killed");
    for csv in [
        "slotted/seeds-1-2/seed-1/fitness.csv",
        "ideal/seeds-1-2/seed-2/fitness.csv",
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gpu-align"))
            .args([
                "study",
                "run",
                file.to_str().unwrap(),
                "--backend",
                "cpu",
                "--out",
            ])
            .arg(&killed)
            .stderr(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .unwrap();
        let path = killed.join(csv);
        let start = Instant::now();
        while std::fs::read_to_string(&path).map_or(0, |t| t.lines().count()) < 4 {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "no progress on {csv}"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        assert!(
            !killed.join("results.csv").exists(),
            "killed before the end"
        );
    }
    run(&file, &killed, &[]);
    assert_eq!(std::fs::read(killed.join("results.csv")).unwrap(), results);

    // One seed per task: other run directories, the same results.
    let split = fresh("split");
    run(&file, &split, &["--seeds-per-task", "1"]);
    assert!(split.join("ideal/seeds-2-2").is_dir());
    assert_eq!(std::fs::read(split.join("results.csv")).unwrap(), results);
    // The split is fixed once started.
    let out = gpu_align(&[
        "study",
        "run",
        file.to_str().unwrap(),
        "--out",
        split.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--seeds-per-task 1"));
}

#[test]
fn collect_lists_what_is_not_done() {
    let file = study_file("partial", STUDY);
    let dir = fresh("partial-out");
    // Only task 0 of 4 (slotted, seed 1).
    let out = gpu_align(&[
        "study",
        "task",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--index",
        "0",
        "--seeds-per-task",
        "1",
        "--backend",
        "cpu",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = gpu_align(&["study", "collect", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.contains("| slotted | 1 |"), "{md}");
    assert!(
        md.contains("slotted seeds [2]: not started")
            && md.contains("ideal seeds [1]: not started"),
        "{md}"
    );
}

#[test]
fn slurm_scripts_ask_for_an_array_that_requeues() {
    let file = study_file("slurm", STUDY);
    let dir = fresh("slurm-out");
    let out = gpu_align(&[
        "study",
        "slurm",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--seeds-per-task",
        "1",
        "--gpus",
        "1",
        "--cpus",
        "4",
        "--time",
        "01:00:00",
        "--partition",
        "gpu",
        "--dry-run",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let array = std::fs::read_to_string(dir.join("slurm/array.sbatch")).unwrap();
    for line in [
        "#SBATCH --array=0-3",
        "#SBATCH --requeue",
        "#SBATCH --gpus=1",
        "#SBATCH --cpus-per-task=4",
        "#SBATCH --time=01:00:00",
        "#SBATCH --partition=gpu",
        "--index \"$SLURM_ARRAY_TASK_ID\"",
        "--seeds-per-task 1",
        "--backend gpu",
    ] {
        assert!(array.contains(line), "{line}:\n{array}");
    }
    let collect = std::fs::read_to_string(dir.join("slurm/collect.sbatch")).unwrap();
    assert!(collect.contains("study collect"), "{collect}");
}

#[test]
fn bad_study_files_are_refused_before_anything_runs() {
    for (name, text, says) in [
        ("unparsable", "name = \"x\"\nseeds = [1,\n", "line"),
        (
            "unknown",
            &STUDY.replace("post_trials", "post_trails"),
            "post_trails",
        ),
        (
            "no-key",
            &STUDY.replace("channel.medium", "channel.mediums"),
            "names no config key",
        ),
        (
            "bad-value",
            &STUDY.replace("= \"ideal\" }", "= \"foggy\" }"),
            "foggy",
        ),
        (
            "twice",
            &STUDY.replace("label = \"ideal\"", "label = \"slotted\""),
            "used twice",
        ),
        (
            "no-seeds",
            &STUDY.replace("seeds = [1, 2]", "seeds = []"),
            "seeds",
        ),
    ] {
        let file = study_file(name, text);
        let out_dir = fresh(&format!("{name}-out"));
        for command in ["run", "slurm", "plan"] {
            let mut args = vec!["study", command, file.to_str().unwrap()];
            if command != "plan" {
                args.extend(["--out", out_dir.to_str().unwrap()]);
            }
            let out = gpu_align(&args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{name} {command}: {stderr}");
            assert!(stderr.contains(says), "{name} {command}: {stderr}");
            assert_eq!(
                stderr.trim().lines().count(),
                1,
                "{name} {command}: {stderr}"
            );
            assert!(!out_dir.exists(), "{name} {command}: nothing is made");
        }
    }
}
