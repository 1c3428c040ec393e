//! The command line: outputs other tools read, and clear errors (exit 2)
//! on bad input without touching existing files.

use std::process::Command;

fn gpu_align(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gpu-align"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs a command that must succeed and print JSON.
fn gpu_align_json(args: &[&str]) -> serde_json::Value {
    let out = gpu_align(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("gpu-align-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn write_genotype(name: &str, genes: &[f64]) -> String {
    let path = temp(name);
    std::fs::write(&path, serde_json::json!({ "genes": genes }).to_string()).unwrap();
    path.to_str().unwrap().to_owned()
}

#[test]
fn bad_genotype_files_exit_2() {
    let short = write_genotype("short.json", &[0.5; 181]);
    let mut genes = vec![0.5; 182];
    genes[3] = 1.5;
    let outside = write_genotype("outside.json", &genes);
    let malformed = temp("malformed.json");
    std::fs::write(&malformed, "{\"genes\": [0.5, NaN]}").unwrap();
    let missing = temp("missing.json");
    for (path, says) in [
        (short.as_str(), "181 genes"),
        (outside.as_str(), "gene 3"),
        (malformed.to_str().unwrap(), "malformed.json"),
        (missing.to_str().unwrap(), "missing.json"),
    ] {
        let out = gpu_align(&[
            "evaluate",
            "--genotype",
            path,
            "--trials",
            "1",
            "--steps",
            "4",
        ]);
        assert_eq!(out.status.code(), Some(2), "{path}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(says), "{path}: {stderr}");
    }
}

#[test]
fn sizes_that_cannot_fit_are_refused_before_allocating() {
    let g = write_genotype("fit.json", &[0.5; 182]);
    let run = |robots: &str, cap: &str| {
        let args = [
            "evaluate",
            "--genotype",
            &g,
            "--trials",
            "1",
            "--steps",
            "2",
        ];
        gpu_align(
            &[
                &args[..],
                &[
                    "--backend",
                    "cpu",
                    "--layout",
                    "grid",
                    "--robots",
                    robots,
                    "--max-memory",
                    cap,
                ],
            ]
            .concat(),
        )
    };
    // N = 65534, the largest accepted, needs 108 MB of earshot tables on a grid.
    for (robots, cap, says) in [
        (
            "65534",
            "64M",
            "the largest N that fits at this density is about 38762",
        ),
        (
            "1000",
            "1M",
            "the largest N that fits at this density is about 694",
        ),
    ] {
        let out = run(robots, cap);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "N = {robots}: {stderr}");
        assert!(
            stderr.contains("too large") && stderr.contains(says),
            "N = {robots}: {stderr}"
        );
    }
    assert!(run("694", "1M").status.success());
    assert!(run("65534", "1G").status.success());
    let out = run("100", "lots");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("512M"));
}

#[test]
fn evaluate_prints_json_per_trial_and_mean() {
    let g = write_genotype("one.json", &[0.3; 182]);
    let v = gpu_align_json(&[
        "evaluate",
        "--genotype",
        &g,
        "--trials",
        "3",
        "--first-trial",
        "5",
        "--json",
    ]);
    let trials = v[0]["trials"].as_array().unwrap();
    assert_eq!(trials.len(), 3);
    assert_eq!(trials[0]["trial"], 5);
    let mean: f64 = trials
        .iter()
        .map(|t| t["fitness"].as_f64().unwrap())
        .sum::<f64>()
        / 3.0;
    assert!((v[0]["mean"].as_f64().unwrap() - mean).abs() < 1e-6);
}

#[test]
fn trace_writes_csv_and_never_overwrites() {
    let g = write_genotype("trace.json", &[0.6; 182]);
    let csv = temp("trace.csv");
    let _ = std::fs::remove_file(&csv);
    let csv_s = csv.to_str().unwrap();
    let out = gpu_align(&[
        "trace",
        "--genotype",
        &g,
        "--robots",
        "3",
        "--steps",
        "10",
        "-o",
        csv_s,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 3 * 10);
    assert!(text.starts_with("step,robot,heading,emitted"));
    let again = gpu_align(&["trace", "--genotype", &g, "--steps", "4", "-o", csv_s]);
    assert_eq!(again.status.code(), Some(2));
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        text,
        "the existing file is untouched"
    );
}

#[test]
fn heading_messages_are_refused_out_of_range_and_traced_as_sectors() {
    // Bad input: one line naming the key, exit 2, nothing written.
    let g = write_genotype("trace-heading.json", &[0.6; 182]);
    let csv = temp("trace-heading.csv");
    let _ = std::fs::remove_file(&csv);
    let csv_s = csv.to_str().unwrap();
    let bad = temp("bad-heading.toml");
    for (toml, key) in [
        ("[channel]\nmessage = \"compass\"\n", "message"),
        (
            "[channel]\nheading_noise = 180.5\n",
            "channel.heading_noise",
        ),
        ("[channel]\nheading_noise = -1\n", "channel.heading_noise"),
        ("[channel]\nheading_noise = nan\n", "channel.heading_noise"),
        ("[channel]\nheading_noise = inf\n", "channel.heading_noise"),
    ] {
        std::fs::write(&bad, toml).unwrap();
        let out = gpu_align(&[
            "trace",
            "--genotype",
            &g,
            "--config",
            bad.to_str().unwrap(),
            "-o",
            csv_s,
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{toml}: {stderr}");
        assert!(stderr.contains(key), "{toml}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{toml}: {stderr}");
        assert!(!csv.exists(), "{toml}: a file was written");
    }
    let out = gpu_align(&[
        "trace",
        "--genotype",
        &g,
        "--heading-noise",
        "200",
        "-o",
        csv_s,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("channel.heading_noise"));

    // The latched sector: where a robot heard exactly one sender, it is
    // the sector of the sender's heading relative to its own, both as they
    // were before the step (the rows of the step before).
    let genes: Vec<f64> = crate::util::talkative(77)
        .genes()
        .iter()
        .map(|&g| g.into())
        .collect();
    let talk = write_genotype("talking-trace.json", &genes);
    crate::util::succeeds(&[
        "trace",
        "--genotype",
        &talk,
        "--robots",
        "4",
        "--steps",
        "200",
        "--message",
        "heading",
        "--backend",
        "cpu",
        "-o",
        csv_s,
    ]);
    let mut reader = csv::Reader::from_path(&csv).unwrap();
    let header = reader.headers().unwrap().clone();
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (step, robot, heading, senders, sector) = (
        column("step"),
        column("robot"),
        column("heading"),
        column("senders"),
        column("sector"),
    );
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    let at = |t: usize, r: usize| &rows[4 * t + r];
    let mut checked = 0;
    for t in 1..200 {
        for r in 0..4 {
            let row = at(t, r);
            assert_eq!(row[step].parse::<usize>().unwrap(), t);
            assert_eq!(row[robot].parse::<usize>().unwrap(), r);
            let from: u32 = row[senders].parse().unwrap();
            if from.count_ones() != 1 {
                continue;
            }
            let s = from.trailing_zeros() as usize;
            let theta = |r: usize| at(t - 1, r)[heading].parse::<f32>().unwrap();
            let g = gpu_align::cpu::channel::heading_message(theta(s), theta(r), 0.0);
            let want = gpu_align::experiments::trace::sector_of_gray(g);
            assert_eq!(
                row[sector].parse::<u32>().unwrap(),
                want,
                "step {t} robot {r}"
            );
            checked += 1;
        }
    }
    assert!(checked > 50, "only {checked} single receptions");
    // Under the network's messages the column is there and empty.
    std::fs::remove_file(&csv).unwrap();
    crate::util::succeeds(&[
        "trace",
        "--genotype",
        &talk,
        "--robots",
        "4",
        "--steps",
        "20",
        "-o",
        csv_s,
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    assert!(reader.records().all(|r| r.unwrap()[sector].is_empty()));
}

#[test]
fn config_errors_name_the_key() {
    let bad = temp("bad.toml");
    std::fs::write(&bad, "[channel]\nloss_far = 1.5\n").unwrap();
    let out = gpu_align(&["config", "--config", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("channel.loss_far"));
    std::fs::write(&bad, "[arena]\nrobots = 4\nspeed = 3\n").unwrap();
    let out = gpu_align(&["config", "--config", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("speed"));
    // The default config round-trips through its own TOML.
    let out = gpu_align(&["config"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        gpu_align::Config::from_toml(&text).unwrap(),
        gpu_align::Config::default()
    );
}

#[test]
fn bench_reports_robot_steps_per_second() {
    let v = gpu_align_json(&[
        "bench",
        "--backends",
        "cpu",
        "--groups",
        "16,24",
        "--steps",
        "10",
        "--repeats",
        "2",
        "--json",
    ]);
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["groups"], 24);
    assert_eq!(rows[1]["seconds"].as_array().unwrap().len(), 2);
    let rate = rows[0]["robot_steps_per_second"].as_f64().unwrap();
    let median = rows[0]["median_seconds"].as_f64().unwrap();
    assert!((rate * median - 16.0 * 4.0 * 10.0).abs() < 1e-6 * rate * median);
}

/// `bench --genotype FILE` measures copies of one real controller, and
/// says so in its rows; a file of several genotypes is refused.
#[test]
fn bench_measures_a_given_genotype() {
    let genotype = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/flocking/best-flock-heading.json"
    );
    let config = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/flocking/best-flock-heading.toml"
    );
    let args = |genotype: &str| -> Vec<String> {
        [
            "bench",
            "--backends",
            "cpu",
            "--genotype",
            genotype,
            "--config",
            config,
            "--robots",
            "16",
            "--groups",
            "4",
            "--steps",
            "20",
            "--repeats",
            "1",
            "--json",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let given = args(genotype);
    let v = gpu_align_json(&given.iter().map(String::as_str).collect::<Vec<_>>());
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["genotypes"], genotype);
    assert_eq!(rows[0]["motion"], "drive");
    let random = gpu_align_json(&[
        "bench",
        "--backends",
        "cpu",
        "--groups",
        "4",
        "--steps",
        "4",
        "--json",
    ]);
    assert_eq!(random[0]["genotypes"], "random");
    let two = write_genotype_list("bench-two.json", 2);
    let many = args(&two);
    let out = gpu_align(&many.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("holds 2 genotypes"));
}

/// A genotype file of `count` genotypes.
fn write_genotype_list(name: &str, count: usize) -> String {
    let path = super::util::fresh("cli", name);
    let one = format!("{{\"genes\": [{}]}}", vec!["0.5"; 182].join(", "));
    std::fs::write(&path, format!("[{}]", vec![one; count].join(", "))).unwrap();
    path.to_str().unwrap().to_owned()
}

#[test]
fn gpu_backend_errors_are_exit_2_and_auto_falls_back() {
    let g = write_genotype("backend.json", &[0.4; 182]);
    let run_with = |backend: &str, adapter: &str, extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_gpu-align"))
            .args([
                "evaluate",
                "--genotype",
                &g,
                "--trials",
                "1",
                "--steps",
                "4",
                "--backend",
                backend,
            ])
            .args(extra)
            .env("WGPU_ADAPTER_NAME", adapter)
            .output()
            .unwrap()
    };
    let run = |backend: &str, adapter: &str| run_with(backend, adapter, &[]);
    let gpu = run("gpu", "no-such-adapter");
    assert_eq!(gpu.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&gpu.stderr).contains("no-such-adapter"));
    let auto = run("auto", "no-such-adapter");
    assert!(auto.status.success());
    let stderr = String::from_utf8_lossy(&auto.stderr);
    assert_eq!(
        stderr.lines().filter(|l| l.contains("warning")).count(),
        1,
        "{stderr}"
    );
    assert!(String::from_utf8_lossy(&auto.stdout).contains("cpu,"));
    // 2000 robots: more than any adapter runs in one workgroup (1024 at
    // most). The workgroup layout refuses them; the swarm layout, chosen
    // past the workgroup, takes them.
    let too_many = |backend: &str, layout: &[&str]| {
        run_with(
            backend,
            "llvmpipe",
            &[&["--robots", "2000"], layout].concat(),
        )
    };
    let workgroup = ["--gpu-layout", "workgroup"];
    let gpu = too_many("gpu", &workgroup);
    assert_eq!(gpu.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&gpu.stderr);
    assert!(
        stderr.contains("2000 robots per group")
            && stderr.contains("at most")
            && stderr.contains("--gpu-layout swarm"),
        "{stderr}"
    );
    let auto = too_many("auto", &workgroup);
    assert!(auto.status.success());
    let stderr = String::from_utf8_lossy(&auto.stderr);
    assert_eq!(
        stderr.lines().filter(|l| l.contains("warning")).count(),
        1,
        "{stderr}"
    );
    assert!(String::from_utf8_lossy(&auto.stdout).contains("cpu,"));
    let swarm = too_many("gpu", &[]);
    assert!(swarm.status.success());
    assert!(String::from_utf8_lossy(&swarm.stdout).contains("a dispatch per phase"));
}

#[test]
fn gpu_trace_writes_the_same_columns() {
    let g = write_genotype("gputrace.json", &[0.7; 182]);
    let (cpu, gpu) = (temp("cpu-trace.csv"), temp("gpu-trace.csv"));
    for (backend, path) in [("cpu", &cpu), ("gpu", &gpu)] {
        let out = gpu_align(&[
            "trace",
            "--genotype",
            &g,
            "--steps",
            "20",
            "--backend",
            backend,
            "--force",
            "-o",
            path.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{backend}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (cpu, gpu) = (
        std::fs::read_to_string(cpu).unwrap(),
        std::fs::read_to_string(gpu).unwrap(),
    );
    assert_eq!(cpu.lines().next(), gpu.lines().next());
    assert_eq!(cpu.lines().count(), gpu.lines().count());
}

#[test]
fn bad_swarm_configs_are_refused_before_anything_is_written() {
    let bad = temp("swarm.toml");
    for (text, says) in [
        // Too dense to place: 100 robots in a disc of radius 10 cm.
        ("[arena]\nlayout = \"disc\"\nrobots = 100\nspacing_m = 0.01\n", "disc: robot"),
        ("[arena]\nlayout = \"disc\"\nlayout_seed = -1\n", "layout_seed"),
        ("[arena]\nlayout = \"disc\"\nlayout_seed = 4294967296\n", "layout_seed"),
        // Two robots a metre apart: no pair in earshot.
        (
            "[arena]\nlayout = \"line\"\nrobots = 2\nspacing_m = 1.0\n[fitness]\npairs = \"earshot\"\n",
            "earshot",
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        let out_dir = temp("swarm-run");
        let _ = std::fs::remove_dir_all(&out_dir);
        let out = gpu_align(&[
            "evolve",
            "--config",
            bad.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {stderr}");
        assert!(stderr.contains(says), "{text}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(!out_dir.exists(), "{text}: nothing is written");
    }
}

#[test]
fn vector_level_and_dispatch_size_overrides_are_checked() {
    let evaluate = |backend: &str, env: &[(&str, &str)], extra: &[&str]| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_gpu-align"));
        command.args([
            "evaluate",
            "--genotype",
            "examples/evolved.json",
            "--trials",
            "3",
            "--steps",
            "40",
            "--json",
            "--backend",
            backend,
        ]);
        command.args(extra).env("WGPU_ADAPTER_NAME", "llvmpipe");
        for (k, v) in env {
            command.env(k, v);
        }
        command.output().unwrap()
    };
    let default = evaluate("cpu", &[], &[]);
    assert!(default.status.success());
    // A level the CPU path does not know, or one wider than the CPU has,
    // is a one-line error; a narrower one gives the same bits.
    let bad = evaluate("cpu", &[("GPU_ALIGN_SIMD", "avx1024")], &[]);
    assert_eq!(bad.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("GPU_ALIGN_SIMD") && stderr.contains("portable, avx2, avx512"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    let portable = evaluate("cpu", &[("GPU_ALIGN_SIMD", "portable")], &[]);
    assert!(portable.status.success());
    assert_eq!(portable.stdout, default.stdout);
    // Steps per dispatch: at least 1; any size that runs gives the bits of
    // the usual one.
    let zero = evaluate("gpu", &[], &["--gpu-steps-per-dispatch", "0"]);
    assert_eq!(zero.status.code(), Some(2));
    let usual = evaluate("gpu", &[], &[]);
    let short = evaluate("gpu", &[], &["--gpu-steps-per-dispatch", "3"]);
    assert!(usual.status.success() && short.status.success());
    assert_eq!(short.stdout, usual.stdout);
}

/// `correlation` keeps one trial's samples every `--every-s` (the pairs
/// are visited anew at each, not kept); `trace` streams its rows unless `--plot` needs them all. What
/// must stay in memory is counted up front, refused with one line, and
/// nothing is written.
#[test]
fn correlation_and_trace_count_what_they_keep() {
    let genotype = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/evolved.json");
    let out_dir = super::util::fresh("cli", "correlation-too-many");
    let base = [
        "--max-memory",
        "64M",
        "correlation",
        "--genotype",
        genotype,
        "--robots",
        "256",
        "--layout",
        "disc",
        "--backend",
        "cpu",
        "--trials",
        "1",
    ];
    // 200 001 samples of 256 headings: 205 MB.
    let args = [
        &base[..],
        &[
            "--steps",
            "1000000",
            "--every-s",
            "1",
            "--out",
            out_dir.to_str().unwrap(),
        ],
    ]
    .concat();
    let out = gpu_align(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("samples of their headings") && stderr.contains("samples every"),
        "{stderr}"
    );
    assert!(!out_dir.exists(), "correlation wrote {}", out_dir.display());
    // The same trial sampled every 100 s keeps 2 001 samples: it runs far
    // enough to start (a short trial of the same N, to keep the test quick).
    let args = [
        &base[..],
        &[
            "--steps",
            "400",
            "--every-s",
            "10",
            "--out",
            out_dir.to_str().unwrap(),
        ],
    ]
    .concat();
    super::util::succeeds(&args);

    // 2000 steps × 256 robots: 10 MB of records, more rows; streamed, the
    // CSV needs neither in memory, while --plot keeps every row.
    let csv = super::util::fresh("cli", "trace.csv");
    let trace = |extra: &[&str]| {
        let args = [
            &[
                "--max-memory",
                "8M",
                "trace",
                "--genotype",
                genotype,
                "--robots",
                "256",
                "--layout",
                "disc",
                "--steps",
                "2000",
                "--backend",
                "cpu",
                "-o",
                csv.to_str().unwrap(),
            ][..],
            extra,
        ]
        .concat();
        gpu_align(&args)
    };
    let plot = super::util::fresh("cli", "trace.svg");
    let out = trace(&["--plot", plot.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("the rows of a trace of 2000 steps × 256 robots"),
        "{stderr}"
    );
    assert!(!csv.exists() && !plot.exists(), "trace wrote a file");
    let out = trace(&[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(super::util::rows(&csv), 2000 * 256);
}
