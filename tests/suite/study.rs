//! `gpu-align study`: a study file run locally and resumed after SIGKILL,
//! the same results whatever the split into tasks, the Slurm scripts, and
//! bad study files refused before anything runs. (tests/slurm.sh runs a
//! study on a real Slurm.)

use super::util::{gpu_align, kill_at_marks, rows};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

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
    let study = || {
        Command::new(env!("CARGO_BIN_EXE_gpu-align"))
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
            .unwrap()
    };
    let (slotted, ideal) = (
        killed.join("slotted/seeds-1-2/seed-1/fitness.csv"),
        killed.join("ideal/seeds-1-2/seed-2/fitness.csv"),
    );
    let clean = kill_at_marks(
        study,
        study,
        &[
            ("slotted seed 1, generation 3", &|| rows(&slotted) >= 3),
            ("ideal seed 2, generation 3", &|| rows(&ideal) >= 3),
        ],
        || drop(std::fs::remove_dir_all(&killed)),
    );
    eprintln!("study: 2 kills mid-work after {clean} clean runs");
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
        "--backend gpu --threads",
    ] {
        assert!(array.contains(line), "{line}:\n{array}");
    }
    let collect = std::fs::read_to_string(dir.join("slurm/collect.sbatch")).unwrap();
    assert!(collect.contains("study collect"), "{collect}");
    // The tasks take the shaders asked for.
    let fused = fresh("slurm-fused");
    let out = gpu_align(&[
        "study",
        "slurm",
        file.to_str().unwrap(),
        "--out",
        fused.to_str().unwrap(),
        "--gpus",
        "1",
        "--gpu-exact",
        "off",
        "--dry-run",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let array = std::fs::read_to_string(fused.join("slurm/array.sbatch")).unwrap();
    assert!(
        array.contains("--backend gpu --gpu-exact off --threads"),
        "{array}"
    );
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
        (
            "name-injects",
            &STUDY.replace("name = \"tiny\"", r#"name = "x\ntouch pwned\n#""#),
            "`name`",
        ),
        (
            "name-substitutes",
            &STUDY.replace("\"tiny\"", "\"$(id)\""),
            "`name`",
        ),
        ("name-flag", &STUDY.replace("\"tiny\"", "\"-x\""), "`name`"),
        (
            "label-flag",
            &STUDY.replace("label = \"ideal\"", "label = \"-ideal\""),
            "label",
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

/// The scripts of `study slurm --dry-run` for an output directory named
/// `leaf` and the extra flags, or the command's output if it failed.
fn slurm_scripts(leaf: &str, extra: &[&str]) -> Result<(PathBuf, String, String), Output> {
    let file = study_file("hostile", STUDY);
    let parent = fresh("hostile-out");
    std::fs::create_dir_all(&parent).unwrap();
    let dir = parent.join(leaf);
    let mut args = vec![
        "study",
        "slurm",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--dry-run",
    ];
    args.extend_from_slice(extra);
    let out = gpu_align(&args);
    if !out.status.success() {
        assert!(!dir.exists(), "{leaf:?} {extra:?}: nothing is made");
        return Err(out);
    }
    let read = |name: &str| std::fs::read_to_string(dir.join("slurm").join(name)).unwrap();
    Ok((dir.clone(), read("array.sbatch"), read("collect.sbatch")))
}

/// bash parses the script, and every `#SBATCH` line comes before the
/// first command (sbatch reads none after it).
fn check_script(script: &str) {
    let out = Command::new("bash")
        .args(["-n", "-c", script])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "bash -n: {}\n{script}",
        String::from_utf8_lossy(&out.stderr)
    );
    let first_command = script
        .lines()
        .position(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .unwrap();
    let lines: Vec<&str> = script.lines().collect();
    let last_sbatch = lines
        .iter()
        .rposition(|l| l.starts_with("#SBATCH"))
        .unwrap();
    assert!(last_sbatch < first_command, "{script}");
}

/// The words bash makes of the script's `exec` line, run in `cwd` (where a
/// command smuggled into the line would leave a file).
fn exec_words(script: &str, cwd: &Path) -> Vec<String> {
    let line = script.lines().find(|l| l.starts_with("exec ")).unwrap();
    let out = Command::new("bash")
        .arg("-c")
        .arg(line.replacen("exec ", "printf '%s\\n' ", 1))
        .env("SLURM_ARRAY_TASK_ID", "3")
        .current_dir(cwd)
        .output()
        .unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

#[test]
fn hostile_values_never_reach_a_slurm_script_unquoted() {
    // Paths the scripts can hold: each lands quoted, as one word.
    for leaf in [
        "my dir",
        "$(touch pwned)",
        "`touch pwned`",
        "it's",
        "a;touch pwned",
        "-lead",
        "100%A",
        "#hash",
    ] {
        let (dir, array, collect) = slurm_scripts(leaf, &[])
            .unwrap_or_else(|out| panic!("{leaf:?}: {}", String::from_utf8_lossy(&out.stderr)));
        check_script(&array);
        check_script(&collect);
        let cwd = fresh("hostile-cwd");
        std::fs::create_dir_all(&cwd).unwrap();
        let words = exec_words(&array, &cwd);
        let dir_s = dir.to_str().unwrap();
        assert_eq!(
            words[1..4],
            ["study", "task", &format!("{dir_s}/study.toml")],
            "{leaf:?}"
        );
        assert_eq!(words[4..8], ["--out", dir_s, "--index", "3"], "{leaf:?}");
        assert_eq!(
            exec_words(&collect, &cwd)[1..],
            ["study", "collect", dir_s],
            "{leaf:?}"
        );
        assert_eq!(
            std::fs::read_dir(&cwd).unwrap().count(),
            0,
            "{leaf:?}: a command ran"
        );
        // sbatch reads `"…"` as one argument, and `%%` as a `%`.
        let output = format!(
            "#SBATCH --output=\"{}/slurm/%A_%a.out\"",
            dir_s.replace('%', "%%")
        );
        assert!(array.lines().any(|l| l == output), "{output}\n{array}");
    }
    // Values that cannot be written safely: refused, naming the flag.
    let refused: &[(&str, &[&str], &str)] = &[
        ("new\nline", &[], "--out"),
        ("quote\"d", &[], "--out"),
        ("back\\slash", &[], "--out"),
        ("ok", &["--time", "1:00\ntouch pwned"], "--time"),
        ("ok", &["--time", "$(id)"], "--time"),
        ("ok", &["--time=-1"], "--time"),
        ("ok", &["--partition", "gpu;touch pwned"], "--partition"),
        ("ok", &["--partition", "gpu\n#SBATCH --x"], "--partition"),
        ("ok", &["--partition", "a b"], "--partition"),
        ("ok", &["--partition=-p"], "--partition"),
    ];
    for (leaf, extra, says) in refused {
        let out = slurm_scripts(leaf, extra)
            .err()
            .unwrap_or_else(|| panic!("{leaf:?} {extra:?} accepted"));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{leaf:?} {extra:?}: {stderr}");
        assert!(stderr.contains(says), "{leaf:?} {extra:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    }
}

#[test]
fn a_study_whose_generations_were_raised_goes_on() {
    // Run with fewer generations, raise them in the study file, run again:
    // every file as in a study run with the higher number from the start.
    let file = study_file(
        "raised",
        &STUDY.replace("generations = 12", "generations = 7"),
    );
    let raised = fresh("raised-out");
    run(&file, &raised, &[]);
    std::fs::write(&file, STUDY).unwrap();
    let out = run(&file, &raised, &[]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("| ideal | 2 |"));
    let whole = fresh("raised-whole");
    run(&study_file("raised-whole", STUDY), &whole, &[]);
    let (a, b) = (super::util::files(&raised), super::util::files(&whole));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(&b[name] == bytes, "{name} differs");
    }
    // A condition appended (a curriculum, N = 2 then 4): it runs, and the
    // runs before it are left as they were.
    let more = STUDY.replace(
        "[analyses]",
        "[[conditions]]\nlabel = \"curriculum\"\noverrides = { \"ga.curriculum\" = { robots = [2, 4], threshold = 0.3, generations = 2 } }\n\n[analyses]",
    );
    std::fs::write(&file, &more).unwrap();
    let out = run(&file, &raised, &[]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("| curriculum | 2 |"));
    let c = super::util::files(&raised);
    for (name, bytes) in &a {
        assert!(
            name == "study.toml" || name.starts_with("results") || &c[name] == bytes,
            "{name} changed"
        );
    }
    let csv =
        std::fs::read_to_string(raised.join("curriculum/seeds-1-2/seed-1/fitness.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().ends_with(",0,2"), "{csv}");
    assert!(csv.lines().last().unwrap().ends_with(",1,4"), "{csv}");
    // A condition taken away is another study.
    let out = gpu_align(&[
        "study",
        "run",
        study_file("fewer", STUDY).to_str().unwrap(),
        "--out",
        raised.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    // Anything else changed is another study.
    std::fs::write(&file, STUDY.replace("post_trials = 20", "post_trials = 21")).unwrap();
    let out = gpu_align(&[
        "study",
        "run",
        file.to_str().unwrap(),
        "--out",
        raised.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("holds another study"));
}
