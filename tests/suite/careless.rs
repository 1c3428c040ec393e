//! What a careless user meets under drive (SPEC §10): every input a
//! command would not honour is refused with one line naming the key (or
//! the flag that set it), the merged config (file, then flags, then
//! overrides) is validated once, and an output is whole or not there.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use gpu_align::config::Setting;
use gpu_align::Config;

use super::util::{gpu_align, succeeds, wait_for};

const GENOTYPE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/docs/reproduction/best-evolved.json"
);

fn fresh(name: &str) -> PathBuf {
    super::util::fresh("careless", name)
}

/// `gpu-align config`'s output with `edits` (`key = value` lines under
/// their section) applied: the cfg(…) of the issue.
fn config_file(name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut table = toml::Table::try_from(Config::default()).unwrap();
    for (key, value) in edits {
        let (section, field) = key.split_once('.').unwrap();
        // A number as a number, a name as a string; valid or not, as a user edits it.
        let value = value
            .parse::<toml::Value>()
            .unwrap_or_else(|_| toml::Value::String(value.to_string()));
        table[section]
            .as_table_mut()
            .unwrap()
            .insert(field.into(), value);
    }
    let path = fresh(name).with_extension("toml");
    std::fs::write(&path, toml::to_string(&table).unwrap()).unwrap();
    path
}

/// Exit 2 with one line that contains each of `says`.
fn refused(args: &[&str], says: &[&str]) {
    let out = gpu_align(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    let first = stderr.lines().next().unwrap_or_default();
    for s in says {
        assert!(first.contains(s), "{args:?}: {s:?} not in {stderr}");
    }
}

#[test]
fn positions_past_the_reach_of_f32_are_refused_where_the_layout_puts_them() {
    let far = config_file(
        "far",
        &[("arena.motion", "drive"), ("arena.spacing_m", "1e6")],
    );
    let f = far.to_str().unwrap();
    let t = fresh("far.csv");
    refused(
        &[
            "trace",
            "--genotype",
            GENOTYPE,
            "--config",
            f,
            "--steps",
            "20",
            "-o",
            t.to_str().unwrap(),
        ],
        &["arena.spacing_m", "707107 m", "f32"],
    );
    assert!(!t.exists());
    refused(
        &[
            "config", "--motion", "drive", "--layout", "line", "--robots", "65534", "--steps", "2",
        ],
        &["arena.spacing_m", "6553 m"],
    );
    // The layout and the travel together: 900 m of grid reach and 200 m of driving.
    refused(
        &[
            "config",
            "--config",
            &config_file("grid-far", &[("arena.spacing_m", "5.0")]).to_string_lossy(),
            "--motion",
            "drive",
            "--layout",
            "grid",
            "--robots",
            "16000",
            "--steps",
            "31250",
        ],
        &["arena.steps", "arena.dt_s", "1000 m"],
    );
    // Under spin positions are section 3's f64 tables: no limit.
    succeeds(&["config", "--layout", "line", "--robots", "65534"]);
    succeeds(&[
        "config", "--motion", "drive", "--layout", "line", "--robots", "9000",
    ]);
}

#[test]
fn forward_speed_is_checked_as_the_model_uses_it_in_f32() {
    let nearly_one = config_file(
        "nearly-one",
        &[
            ("arena.motion", "drive"),
            ("fitness.measure", "flock"),
            ("arena.forward_speed", "0.99999999"),
        ],
    );
    refused(
        &["config", "--config", nearly_one.to_str().unwrap()],
        &["arena.forward_speed", "f32"],
    );
    let export = fresh("nearly-one-export");
    refused(
        &[
            "export",
            "--genotype",
            GENOTYPE,
            "--config",
            nearly_one.to_str().unwrap(),
            "--out",
            export.to_str().unwrap(),
        ],
        &["arena.forward_speed"],
    );
    assert!(!export.exists(), "nothing written");
    for (key, value) in [
        ("arena.forward_speed", "1e-50"),
        ("arena.max_wheel_speed_m_s", "0.0"),
    ] {
        let still = config_file(
            "still",
            &[
                ("arena.motion", "drive"),
                ("fitness.measure", "flock"),
                (key, value),
            ],
        );
        refused(
            &["config", "--config", still.to_str().unwrap()],
            &["fitness.measure", "V = "],
        );
    }
    // Just under 1 in f32 is a speed, and the turn share A = 1 − f is not 0.
    let fast = config_file(
        "fast",
        &[
            ("arena.motion", "drive"),
            ("arena.forward_speed", "0.9999999"),
        ],
    );
    succeeds(&["config", "--config", fast.to_str().unwrap()]);
}

#[test]
fn flags_that_a_command_would_not_honour_are_refused() {
    refused(
        &[
            "evaluate",
            "--genotype",
            GENOTYPE,
            "--forward-speed",
            "0.9",
            "--backend",
            "cpu",
            "--steps",
            "2",
        ],
        &["arena.forward_speed", "--forward-speed", "drive"],
    );
    // With drive the same flag is taken.
    succeeds(&[
        "evaluate",
        "--genotype",
        GENOTYPE,
        "--forward-speed",
        "0.9",
        "--motion",
        "drive",
        "--backend",
        "cpu",
        "--steps",
        "2",
        "--trials",
        "1",
    ]);
    // An override that changes an inert key, as study files and Python give it.
    let spin = Config::default();
    let e = spin
        .with_overrides(&"\"arena.forward_speed\" = 0.5".parse().unwrap())
        .unwrap_err();
    assert!(
        e.contains("arena.forward_speed") && e.contains("no effect"),
        "{e}"
    );
    // The same value as the config holds changes nothing, and passes (a whole config as overrides).
    assert!(spin
        .with_overrides(&"\"arena.forward_speed\" = 0.25".parse().unwrap())
        .is_ok());
    refused(
        &[
            "bench",
            "--motions",
            "spin",
            "--motion",
            "drive",
            "--backends",
            "cpu",
        ],
        &["--motion"],
    );
    // A forward speed for bench's drive rows; its spin rows run without it.
    let out = succeeds(&[
        "bench",
        "--motions",
        "spin,drive",
        "--forward-speed",
        "0.5",
        "--backends",
        "cpu",
        "--groups",
        "4",
        "--steps",
        "4",
        "--repeats",
        "1",
        "--json",
    ]);
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 2, "{rows}");
    refused(
        &[
            "bench",
            "--motions",
            "spin",
            "--forward-speed",
            "0.5",
            "--backends",
            "cpu",
        ],
        &["--forward-speed"],
    );
    for flag in [
        ["--gpu-layout", "robots"],
        ["--gpu-exact", "off"],
        ["--gpu-steps-per-dispatch", "4"],
    ] {
        refused(
            &[
                "evaluate",
                "--genotype",
                GENOTYPE,
                "--backend",
                "cpu",
                "--motion",
                "drive",
                flag[0],
                flag[1],
            ],
            &[flag[0], "--backend cpu"],
        );
    }
    refused(
        &[
            "trace",
            "--genotype",
            GENOTYPE,
            "--backend",
            "cpu",
            "--gpu-checks",
            "--steps",
            "2",
        ],
        &["--gpu-checks"],
    );
}

/// `compare --reevaluate` runs under the base run's own model (drive and
/// flock here), says which, and names a condition that evolved under another.
#[test]
fn compare_reevaluates_under_the_runs_own_model() {
    let config = config_file(
        "compare-drive",
        &[("arena.motion", "drive"), ("fitness.measure", "flock")],
    );
    let dir = fresh("compare-drive-run");
    let d = dir.to_str().unwrap();
    succeeds(&[
        "evolve",
        "--config",
        config.to_str().unwrap(),
        "--population",
        "8",
        "--trials",
        "2",
        "--steps",
        "40",
        "--generations",
        "2",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        d,
    ]);
    succeeds(&["post-evaluate", d, "--trials", "4", "--backend", "cpu"]);
    let out = succeeds(&["compare", d, "--reevaluate", "4", "--backend", "cpu"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("re-evaluating under motion drive, fitness.measure flock"),
        "{stderr}"
    );
    // Its own post-evaluation's trials: the same mean as post-evaluate wrote.
    let best: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("best-evolved.json")).unwrap()).unwrap();
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains(&format!("| {:.4} |", best["post_mean"].as_f64().unwrap())),
        "{table}"
    );
    // Under spin instead: said, per condition.
    let out = succeeds(&[
        "compare",
        d,
        "--reevaluate",
        "4",
        "--backend",
        "cpu",
        "--motion",
        "spin",
        "--config",
        &config_file("compare-spin", &[]).to_string_lossy(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("evolved under motion drive"), "{stderr}");
    refused(
        &[
            "compare",
            d,
            "--reevaluate",
            "4",
            "--backend",
            "cpu",
            "--config",
            &config_file("compare-spin-2", &[]).to_string_lossy(),
            "--forward-speed",
            "0.9",
        ],
        &["--forward-speed"],
    );
}

#[test]
fn body_overlap_is_part_of_config_validation() {
    let crowded = config_file(
        "crowded",
        &[("arena.motion", "drive"), ("arena.spacing_m", "0.01")],
    );
    refused(
        &["config", "--config", crowded.to_str().unwrap()],
        &["arena.spacing_m", "overlap"],
    );
    // Bodies exactly touching (spacing 2R) are taken on every layout alike.
    for layout in ["ring", "grid", "line"] {
        succeeds(&[
            "evaluate",
            "--genotype",
            GENOTYPE,
            "--backend",
            "cpu",
            "--motion",
            "drive",
            "--layout",
            layout,
            "--robots",
            "9",
            "--steps",
            "2",
            "--trials",
            "1",
            "--config",
            &config_file("touching", &[("arena.spacing_m", "0.07")]).to_string_lossy(),
        ]);
    }
    // A study with one overlapping condition fails its plan, naming the condition.
    let study = fresh("overlap-study").with_extension("toml");
    std::fs::write(
        &study,
        "name = \"overlap\"\nseeds = [1]\ngenerations = 2\npost_trials = 2\npost_every = 1\n\n\
         [base.arena]\nmotion = \"drive\"\nsteps = 20\n\n[base.ga]\npopulation = 8\n\n\
         [[conditions]]\nlabel = \"apart\"\noverrides = {}\n\n\
         [[conditions]]\nlabel = \"crowded\"\noverrides = { \"arena.spacing_m\" = 0.01 }\n",
    )
    .unwrap();
    let out = gpu_align(&["study", "plan", study.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("\"crowded\"") && stderr.contains("arena.spacing_m"),
        "{stderr}"
    );
}

/// `flock-cluster` (issue 48 part 2) is refused as `flock` is without
/// robots that move, and where the second half holds no fifth step; the
/// issue's spelling `flock_cluster` names it too.
#[test]
fn flock_cluster_is_refused_where_it_cannot_be_taken() {
    let spin = config_file("spin-cluster", &[("fitness.measure", "flock-cluster")]);
    refused(
        &["config", "--config", spin.to_str().unwrap()],
        &["fitness.measure", "flock-cluster needs robots that move"],
    );
    let drive = config_file(
        "drive-cluster",
        &[
            ("arena.motion", "drive"),
            ("fitness.measure", "flock_cluster"),
        ],
    );
    let f = drive.to_str().unwrap();
    succeeds(&["config", "--config", f]);
    refused(
        &["config", "--config", f, "--steps", "4"],
        &["fitness.measure", "arena.steps = 4 has none"],
    );
    succeeds(&["config", "--config", f, "--steps", "6"]);
}

#[test]
fn the_merged_config_is_validated_once_after_the_flags() {
    let spin_flock = config_file("spin-flock", &[("fitness.measure", "flock")]);
    let f = spin_flock.to_str().unwrap();
    // Alone the file is refused; with --motion drive it is a valid model.
    refused(&["config", "--config", f], &["fitness.measure"]);
    succeeds(&[
        "evaluate",
        "--genotype",
        GENOTYPE,
        "--config",
        f,
        "--motion",
        "drive",
        "--backend",
        "cpu",
        "--steps",
        "2",
        "--trials",
        "1",
    ]);
    let slow = config_file(
        "slow",
        &[("arena.motion", "drive"), ("arena.dt_s", "100.0")],
    );
    let s = slow.to_str().unwrap();
    succeeds(&[
        "evaluate",
        "--genotype",
        GENOTYPE,
        "--config",
        s,
        "--steps",
        "20",
        "--backend",
        "cpu",
        "--trials",
        "1",
    ]);
    refused(
        &["config", "--config", s],
        &["arena.steps", "arena.dt_s 100"],
    );
    refused(
        &["config", "--config", s, "--steps", "2000"],
        &["arena.steps", "(set by --steps)"],
    );
    // The library's one place: the same refusal from flags and from overrides.
    let base = Config::read(&slow).unwrap();
    let by_flag = base
        .resolve(&[Setting::flag("steps", "arena.steps", 2000i64)])
        .unwrap_err()
        .to_string();
    let by_override = base
        .with_overrides(&"\"arena.steps\" = 2000".parse().unwrap())
        .unwrap_err();
    assert_eq!(by_flag.replace(" (set by --steps)", ""), by_override);
}

#[test]
fn trace_checks_its_size_and_never_leaves_a_half_written_file() {
    let t = fresh("huge.csv");
    refused(
        &[
            "trace",
            "--genotype",
            GENOTYPE,
            "--motion",
            "drive",
            "--layout",
            "disc",
            "--robots",
            "65534",
            "--steps",
            "150000",
            "--backend",
            "cpu",
            "-o",
            t.to_str().unwrap(),
        ],
        &["the trace would take up to", "free"],
    );
    assert!(!t.exists() && !partial(&t).exists());

    // An existing file replaced with --force and the trace killed half-way:
    // the old file is as it was.
    let old = fresh("old.csv");
    std::fs::write(&old, "the old trace\n").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_gpu-align"))
        .args([
            "trace",
            "--genotype",
            GENOTYPE,
            "--steps",
            "400000",
            "--backend",
            "cpu",
            "--force",
            "-o",
        ])
        .arg(&old)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = wait_for(&mut child, "100 kB of the new trace", || {
        std::fs::metadata(partial(&old)).is_ok_and(|m| m.len() > 100_000)
    });
    assert!(started, "the trace finished before 100 kB");
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(std::fs::read(&old).unwrap(), b"the old trace\n");
    // Run to its end, the new trace takes the old one's place.
    succeeds(&[
        "trace",
        "--genotype",
        GENOTYPE,
        "--steps",
        "10",
        "--backend",
        "cpu",
        "--force",
        "-o",
        old.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&old).unwrap();
    assert!(
        text.starts_with("step,robot,heading") && text.lines().count() == 1 + 10 * 4,
        "{text}"
    );
    assert!(!partial(&old).exists());
}

fn partial(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap().to_owned();
    name.push(".partial");
    path.with_file_name(name)
}
