//! The paper's experiments on a run directory: post-evaluation (and its
//! resume), polarisation per group size, the Fig. 8 trace and its message
//! summary, and the replay animation checked against the trace.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use super::util::{gpu_align, kill_at_marks, kill_when, rows, succeeds, Ending};

fn fresh(name: &str) -> PathBuf {
    super::util::fresh("experiments", name)
}

/// A finished batch of two small runs (seeds 3 and 4), 6 generations of 60 steps.
fn evolved(name: &str) -> PathBuf {
    let dir = fresh(name);
    succeeds(&[
        "evolve",
        "--population",
        "8",
        "--trials",
        "2",
        "--steps",
        "60",
        "--generations",
        "6",
        "--seed",
        "3",
        "--runs",
        "2",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    dir
}

fn post_csv(dir: &Path) -> Vec<(u32, f64, f64)> {
    std::fs::read_to_string(dir.join("post.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[0].parse().unwrap(),
                c[1].parse().unwrap(),
                c[2].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn post_evaluation_scores_every_kth_best_on_fresh_trials() {
    let dir = evolved("post");
    let d = dir.to_str().unwrap();
    succeeds(&[
        "post-evaluate",
        d,
        "--trials",
        "20",
        "--every",
        "2",
        "--backend",
        "cpu",
        "-q",
    ]);
    for seed in [3u32, 4] {
        let run = dir.join(format!("seed-{seed}"));
        let rows = post_csv(&run);
        // Generations 0, 2, 4 and the last, 5.
        assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 2, 4, 5]);
        // Row g is generation g's best on the post-evaluation key (seed ^ 0x9E3779B9, k).
        let bests = std::fs::read_to_string(run.join("best-per-generation.jsonl")).unwrap();
        let line = bests.lines().nth(4).unwrap();
        let genotype = run.join("g4.json");
        std::fs::write(&genotype, line).unwrap();
        let out = succeeds(&[
            "evaluate",
            "--genotype",
            genotype.to_str().unwrap(),
            "--seed",
            &(seed ^ 0x9E37_79B9).to_string(),
            "--trials",
            "20",
            "--steps",
            "60",
            "--backend",
            "cpu",
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let f: Vec<f64> = v[0]["trials"]
            .as_array()
            .unwrap()
            .iter()
            // The JSON holds f32s: parse each to its f32, as the evaluator had it.
            .map(|t| t["fitness"].as_f64().unwrap() as f32 as f64)
            .collect();
        let mean = f.iter().sum::<f64>() / 20.0;
        let sd = (f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 19.0).sqrt();
        assert!((rows[2].1 - mean).abs() < 1e-12, "{} vs {mean}", rows[2].1);
        assert!((rows[2].2 - sd / 20f64.sqrt()).abs() < 1e-12);
        // best-evolved.json is the highest mean, the earlier generation on ties.
        let best: serde_json::Value =
            serde_json::from_slice(&std::fs::read(run.join("best-evolved.json")).unwrap()).unwrap();
        let top = rows
            .iter()
            .fold(rows[0], |b, r| if r.1 > b.1 { *r } else { b });
        assert_eq!(best["generation"], top.0);
        assert_eq!(best["post_mean"].as_f64().unwrap(), top.1);
        assert!(run.join("post.svg").exists());
    }
    assert!(dir.join("best-evolved.json").exists() && dir.join("post-runs.svg").exists());

    // Other settings need --force; done is done; --force redoes it the same.
    let before = post_csv(&dir.join("seed-3"));
    let out = gpu_align(&["post-evaluate", d, "--trials", "10", "--backend", "cpu"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    succeeds(&[
        "post-evaluate",
        d,
        "--trials",
        "20",
        "--every",
        "2",
        "--backend",
        "cpu",
        "-q",
    ]);
    succeeds(&[
        "post-evaluate",
        d,
        "--trials",
        "20",
        "--every",
        "2",
        "--force",
        "--backend",
        "cpu",
        "-q",
    ]);
    assert_eq!(post_csv(&dir.join("seed-3")), before);
}

#[test]
fn post_evaluation_resumes_after_sigkill() {
    let dir = evolved("post-killed");
    let whole = evolved("post-whole");
    let args = [
        "--trials",
        "400",
        "--batch-groups",
        "400",
        "--backend",
        "cpu",
        "-q",
    ];
    succeeds(&[&["post-evaluate", whole.to_str().unwrap()][..], &args].concat());
    let post = || {
        Command::new(env!("CARGO_BIN_EXE_gpu-align"))
            .arg("post-evaluate")
            .arg(&dir)
            .args(args)
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    let csv = dir.join("seed-4/post.csv");
    // Killed once its second row of seed 4 is written, then resumed to the end.
    let clean = kill_at_marks(
        post,
        post,
        &[("the second row of seed 4", &|| rows(&csv) >= 2)],
        || drop(evolved("post-killed")),
    );
    eprintln!("post-evaluate: killed mid-work after {clean} clean runs");
    for seed in ["seed-3", "seed-4"] {
        assert_eq!(
            post_csv(&dir.join(seed)),
            post_csv(&whole.join(seed)),
            "{seed}"
        );
        assert_eq!(
            std::fs::read(dir.join(seed).join("best-evolved.json")).unwrap(),
            std::fs::read(whole.join(seed).join("best-evolved.json")).unwrap()
        );
    }
}

#[test]
fn post_evaluation_refuses_unfinished_or_foreign_directories() {
    let dir = fresh("not-a-run");
    std::fs::create_dir_all(&dir).unwrap();
    let out = gpu_align(&["post-evaluate", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("checkpoint.bin"));
    // Evolution killed half-way: post-evaluation says to finish it first.
    let run = fresh("unfinished");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gpu-align"))
        .args([
            "evolve",
            "--population",
            "24",
            "--steps",
            "600",
            "--generations",
            "200",
            "--backend",
            "cpu",
            "--quiet",
            "--out",
        ])
        .arg(&run)
        .spawn()
        .unwrap();
    let ending = kill_when(&mut child, "generation 3", || {
        rows(&run.join("fitness.csv")) >= 3
    });
    assert_eq!(
        ending,
        Ending::MidWork,
        "200 generations ran before the poll saw the third"
    );
    let out = gpu_align(&["post-evaluate", run.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("of 200 generations") && stderr.contains("--resume"),
        "{stderr}"
    );
    assert!(!run.join("post.csv").exists() && !run.join("post-progress.json").exists());
}

fn genotype_file(name: &str) -> PathBuf {
    let path = fresh(name).with_extension("json");
    std::fs::write(&path, std::fs::read("examples/talking.json").unwrap()).unwrap();
    path
}

/// Under drive scaling.csv gains SPEC §10's columns: standing still
/// (f = 0) nothing travels or blocks; driving, the centroid's speed is Φ
/// times the most a robot drives, f · v_max.
#[test]
fn scaling_under_drive_reports_travel_clusters_and_blocks() {
    let g = genotype_file("scaling-drive-genotype");
    let columns = |speed: &str| -> Vec<Vec<f64>> {
        let dir = fresh(&format!("scaling-drive-{speed}"));
        succeeds(&[
            "scaling",
            "--genotype",
            g.to_str().unwrap(),
            "--robots",
            "4,9",
            "--layouts",
            "grid",
            "--trials",
            "2",
            "--steps",
            "300",
            "--motion",
            "drive",
            "--forward-speed",
            speed,
            "--backend",
            "cpu",
            "--out",
            dir.to_str().unwrap(),
        ]);
        let text = std::fs::read_to_string(dir.join("scaling.csv")).unwrap();
        let header = text.lines().next().unwrap();
        assert!(
            header.ends_with(
                "diameter_m,final_not_alone,final_cluster,travel,blocked_per_robot_s,\
                 centroid_speed_m_s,half_order,half_not_alone,half_cluster"
            ),
            "{header}"
        );
        text.lines()
            .skip(1)
            .map(|l| l.split(',').skip(12).map(|v| v.parse().unwrap()).collect())
            .collect()
    };
    for row in columns("0") {
        // A grid 10 cm apart: everyone within range of someone, one cluster,
        // at the end and over the second half.
        assert_eq!(row[..5], [1.0, 1.0, 0.0, 0.0, 0.0]);
        assert_eq!(row[6..], [1.0, 1.0]);
        assert!((0.0..=1.0).contains(&row[5]), "{row:?}");
    }
    let config = gpu_align::config::Config::default();
    let most = 0.5 * config.arena.max_wheel_speed_m_s;
    for row in columns("0.5") {
        let [k, c, travel, blocked, speed, r, half_k, half_c] = row[..] else {
            panic!("{row:?}")
        };
        assert!(
            (0.0..=1.0).contains(&k) && (0.0..=1.0).contains(&c),
            "{row:?}"
        );
        assert!(travel > 0.0 && travel <= 1.0 && blocked >= 0.0, "{row:?}");
        assert!((speed - travel * most).abs() < 1e-4 * most, "{row:?}");
        for v in [r, half_k, half_c] {
            assert!((0.0..=1.0 + 1e-12).contains(&v), "{row:?}");
        }
    }
}

/// `--time-to-order` adds the swarm's diameter in hops and when each trial
/// was first ordered: the static aligner of docs/SCALING.md orders grids
/// of 9 and 25 under spin (R >= 0.9) within the trial; driving at f = 0.1
/// it keeps R but goes nowhere, so under drive it is never ordered.
#[test]
fn scaling_times_order_in_hops_across() {
    let rows = |motion: &str| -> Vec<Vec<String>> {
        let dir = fresh(&format!("scaling-order-time-{motion}"));
        let mut args = vec![
            "scaling",
            "--genotype",
            "docs/scaling/best-heading.json",
            "--config",
            "docs/scaling/best-heading.toml",
            "--robots",
            "9,25",
            "--layouts",
            "grid",
            "--trials",
            "2",
            "--steps",
            "1500",
            "--motion",
            motion,
            "--time-to-order",
            "--backend",
            "cpu",
            "--out",
            dir.to_str().unwrap(),
        ];
        // A forward speed is refused under spin, where it changes nothing.
        if motion == "drive" {
            args.extend_from_slice(&["--forward-speed", "0.1"]);
        }
        let out = succeeds(&args);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("hops across"), "{stdout}");
        let text = std::fs::read_to_string(dir.join("scaling.csv")).unwrap();
        let header = text.lines().next().unwrap();
        assert!(
            header.ends_with("hops,ordered_trials,ordered_s"),
            "{header}"
        );
        text.lines()
            .skip(1)
            .map(|l| l.split(',').rev().take(3).map(str::to_owned).collect())
            .collect()
    };
    // Reversed: ordered_s, ordered_trials, hops. A 3 × 3 grid 10 cm apart
    // is 2 hops across (the corners 28 cm apart, range 25 cm), 5 × 5 is 3.
    let spin = rows("spin");
    for (row, hops) in spin.iter().zip(["2", "3"]) {
        assert_eq!((row[2].as_str(), row[1].as_str()), (hops, "2"), "{row:?}");
        let seconds: f64 = row[0].parse().unwrap();
        assert!(
            (0.0..=300.0).contains(&seconds) && seconds.fract() == 0.0,
            "{row:?}"
        );
    }
    for (row, hops) in rows("drive").iter().zip(["2", "3"]) {
        assert_eq!(row, &["", "0", hops], "{row:?}");
    }
}

/// Under drive `polarisation` also writes R, K and C against time.
#[test]
fn polarisation_under_drive_writes_order_and_clusters_over_time() {
    let g = genotype_file("polarisation-drive-genotype");
    let dir = fresh("polarisation-drive");
    succeeds(&[
        "polarisation",
        "--genotype",
        g.to_str().unwrap(),
        "--robots",
        "4,9",
        "--layout",
        "grid",
        "--trials",
        "2",
        "--steps",
        "100",
        "--motion",
        "drive",
        "--backend",
        "cpu",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(dir.join("flocking.svg").is_file());
    let text = std::fs::read_to_string(dir.join("flocking.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "robots,second,order,order_sem,not_alone,not_alone_sem,cluster,cluster_sem,trials"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // θ(0), θ(5), …, θ(100): 21 samples a size, 1 s apart.
    assert_eq!(rows.len(), 2 * 21);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row[0], [4.0, 9.0][i / 21]);
        assert_eq!(row[1], (i % 21) as f64);
        for v in [row[2], row[4], row[6]] {
            assert!((0.0..=1.0 + 1e-12).contains(&v), "{row:?}");
        }
    }
    // At p(0) the grid is one cluster, nobody alone.
    assert_eq!((rows[0][4], rows[0][6]), (1.0, 1.0));
    // Under spin, no such file.
    let spin = fresh("polarisation-spin-no-flocking");
    succeeds(&[
        "polarisation",
        "--genotype",
        g.to_str().unwrap(),
        "--robots",
        "4",
        "--trials",
        "1",
        "--steps",
        "20",
        "--backend",
        "cpu",
        "--out",
        spin.to_str().unwrap(),
    ]);
    assert!(spin.join("polarisation.csv").is_file() && !spin.join("flocking.csv").exists());
}

#[test]
fn scaling_gives_a_row_per_layout_and_size() {
    let g = genotype_file("scaling-genotype");
    let dir = fresh("scaling");
    let args = [
        "scaling",
        "--genotype",
        g.to_str().unwrap(),
        "--robots",
        "3,40",
        "--layouts",
        "ring,line",
        "--trials",
        "3",
        "--steps",
        "40",
        "--seed",
        "9",
        "--backend",
        "cpu",
        "--out",
        dir.to_str().unwrap(),
    ];
    succeeds(&args);
    let text = std::fs::read_to_string(dir.join("scaling.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "layout,robots,trials,mean_f,sem_f,final_polarisation,final_order,threshold,\
         negotiation_s,reception_rate,neighbours_in_range,diameter_m"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let cells: Vec<(&str, &str)> = rows.iter().map(|r| (r[0], r[1])).collect();
    assert_eq!(
        cells,
        [("ring", "3"), ("ring", "40"), ("line", "3"), ("line", "40")]
    );
    for r in &rows {
        let order: f64 = r[6].parse().unwrap();
        assert!((0.0..=1.0).contains(&order), "{r:?}");
        let hear: f64 = r[10].parse().unwrap();
        let n: f64 = r[1].parse().unwrap();
        assert!(hear > 0.0 && hear <= n - 1.0, "{r:?}");
    }
    // A line of 40 hears only its neighbours: 2 at most, 78/40 on average.
    assert_eq!(rows[3][10], "1.95");
    for svg in ["polarisation", "order", "fitness", "negotiation"] {
        assert!(dir.join(format!("scaling-{svg}.svg")).exists(), "{svg}");
    }
    // Nothing is replaced without --force, and --layout is not its flag.
    let again = gpu_align(&args);
    assert_eq!(again.status.code(), Some(2));
    let mut with_layout = args.to_vec();
    with_layout.extend(["--force", "--layout", "grid"]);
    let out = gpu_align(&with_layout);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--layouts"));
}

#[test]
fn correlation_bins_every_pair_and_starts_from_the_initial_headings() {
    use gpu_align::model::random::initial_heading;
    let g = genotype_file("correlation-genotype");
    let dir = fresh("correlation");
    let args = [
        "correlation",
        "--genotype",
        g.to_str().unwrap(),
        "--robots",
        "40",
        "--layout",
        "ring",
        "--trials",
        "2",
        "--steps",
        "100",
        "--every-s",
        "4",
        "--seed",
        "9",
        "--backend",
        "cpu",
        "--out",
        dir.to_str().unwrap(),
    ];
    succeeds(&args);
    let text = std::fs::read_to_string(dir.join("correlation.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time_s,from_m,to_m,pairs,correlation,order"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    let mut times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    times.dedup();
    assert_eq!(times, [0.0, 4.0, 8.0, 12.0, 16.0, 20.0]);
    for &t in &times {
        let pairs: f64 = rows.iter().filter(|r| r[0] == t).map(|r| r[3]).sum();
        assert_eq!(pairs, 780.0, "t = {t}: every pair of 40 robots in a bin");
    }
    assert!(rows.iter().all(|r| (-1.0..=1.0).contains(&r[4])));
    // At t = 0, the pair-weighted mean over the bins is the mean of
    // cos(θi − θj) over all pairs of the initial headings of both trials.
    let by_hand: f64 = (0..2)
        .map(|trial| {
            let key = gpu_align::TrialKey { seed: 9, trial };
            let h: Vec<f64> = (0..40).map(|i| initial_heading(key, i) as f64).collect();
            let mut sum = 0.0;
            for i in 0..40 {
                for j in i + 1..40 {
                    sum += (h[i] - h[j]).cos();
                }
            }
            sum / 780.0
        })
        .sum::<f64>()
        / 2.0;
    let binned: f64 = rows
        .iter()
        .filter(|r| r[0] == 0.0)
        .map(|r| r[3] * r[4])
        .sum::<f64>()
        / 780.0;
    assert!(
        (binned - by_hand).abs() < 1e-12,
        "{binned} against {by_hand}"
    );
    for svg in ["correlation.svg", "reach.svg"] {
        assert!(dir.join(svg).exists(), "{svg}");
    }
    // Bad input: one line, exit 2, nothing replaced.
    for (flag, value) in [("--every-s", "0.3"), ("--bin-m", "0"), ("--max-m", "0")] {
        let mut bad = args.to_vec();
        bad.extend(["--force", flag, value]);
        let out = gpu_align(&bad);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(flag.trim_start_matches('-')));
    }
    assert_eq!(
        gpu_align(&args).status.code(),
        Some(2),
        "replaced without --force"
    );
}

#[test]
fn polarisation_gives_a_curve_per_size_and_a_summary() {
    let g = genotype_file("pol-genotype");
    let out_dir = fresh("pol");
    let out = succeeds(&[
        "polarisation",
        "--genotype",
        g.to_str().unwrap(),
        "--robots",
        "2,3",
        "--trials",
        "4",
        "--steps",
        "100",
        "--seed",
        "9",
        "--backend",
        "cpu",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.lines().count() >= 3, "{stdout}");
    let csv = std::fs::read_to_string(out_dir.join("polarisation.csv")).unwrap();
    // P(θ(0)) and one value per simulated second: 100 steps = 20 s, so 21 per size.
    assert_eq!(csv.lines().count(), 1 + 2 * 21);
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(&first[..2], &["2", "0.0"]);
    // The mean F matches evaluate on the same trials.
    let summary = std::fs::read_to_string(out_dir.join("summary.csv")).unwrap();
    let row: Vec<&str> = summary.lines().nth(2).unwrap().split(',').collect();
    assert_eq!(row[0], "3");
    let eval = succeeds(&[
        "evaluate",
        "--genotype",
        g.to_str().unwrap(),
        "--robots",
        "3",
        "--trials",
        "4",
        "--steps",
        "100",
        "--seed",
        "9",
        "--backend",
        "cpu",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&eval.stdout).unwrap();
    let mean_f: f64 = row[2].parse().unwrap();
    assert!((mean_f - v[0]["mean"].as_f64().unwrap()).abs() < 1e-9);
    for f in [
        "polarisation.svg",
        "polarisation-n2.svg",
        "polarisation-n3.svg",
    ] {
        assert!(out_dir.join(f).exists(), "{f}");
    }
    // Nothing is overwritten without --force.
    let again = gpu_align(&[
        "polarisation",
        "--genotype",
        g.to_str().unwrap(),
        "--robots",
        "2",
        "--trials",
        "1",
        "--steps",
        "10",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2));
    assert_eq!(
        std::fs::read_to_string(out_dir.join("polarisation.csv")).unwrap(),
        csv
    );
}

#[test]
fn trace_plots_fig8_and_summarises_the_messages() {
    let g = genotype_file("trace-genotype");
    let dir = fresh("trace");
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, plot) = (dir.join("t.csv"), dir.join("t.svg"));
    let out = succeeds(&[
        "trace",
        "--genotype",
        g.to_str().unwrap(),
        "--robots",
        "2",
        "--steps",
        "200",
        "--backend",
        "cpu",
        "-o",
        csv.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let line = stderr.lines().find(|l| l.starts_with("messages:")).unwrap();
    // Count the emitted messages in the CSV and compare with the summary.
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut header = text.lines().next().unwrap().split(',');
    let col = |name: &str| header.clone().position(|c| c == name).unwrap();
    let (emitted, m1, m2, m3) = (col("emitted"), col("m1"), col("m2"), col("m3"));
    assert!(header.any(|c| c == "senders"));
    let mut counts = [0usize; 8];
    for row in text.lines().skip(1) {
        let c: Vec<&str> = row.split(',').collect();
        if c[emitted] == "1" {
            let m = c[m1].parse::<usize>().unwrap()
                | c[m2].parse::<usize>().unwrap() << 1
                | c[m3].parse::<usize>().unwrap() << 2;
            counts[m] += 1;
        }
    }
    let total: usize = counts.iter().sum();
    assert!(total > 0, "examples/talking.json talks");
    assert!(
        line.starts_with(&format!("messages: {total} emissions in 400 robot-steps")),
        "{line}"
    );
    let distinct = counts.iter().filter(|&&c| c > 0).count();
    assert!(line.contains(&format!("{distinct} distinct")), "{line}");
    let entropy: f64 = counts
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| -(c as f64 / total as f64) * (c as f64 / total as f64).log2())
        .sum::<f64>()
        .abs();
    assert!(
        line.contains(&format!("entropy {entropy:.3} bits")),
        "{line}"
    );
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.contains("robot 1") && svg.contains("robot 2") && svg.contains("H_t / π"));
}

#[test]
fn replay_has_a_frame_per_step_and_the_trace_headings() {
    let g = genotype_file("replay-genotype");
    let dir = fresh("replay");
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, svg) = (dir.join("t.csv"), dir.join("r.svg"));
    let common = [
        "--genotype",
        g.to_str().unwrap(),
        "--robots",
        "3",
        "--steps",
        "40",
        "--seed",
        "5",
        "--trial",
        "2",
        "--backend",
        "cpu",
    ];
    succeeds(&[&["trace"][..], &common, &["-o", csv.to_str().unwrap()]].concat());
    succeeds(
        &[
            &["replay"][..],
            &common,
            &["--every", "2", "-o", svg.to_str().unwrap()],
        ]
        .concat(),
    );

    // Headings (and emission) of every robot after every step, from the trace.
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|&c| c == name).unwrap();
    let (heading, emitted, senders) = (col("heading"), col("emitted"), col("senders"));
    let trace: Vec<(f32, u8, u32)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[heading].parse().unwrap(),
                c[emitted].parse().unwrap(),
                c[senders].parse().unwrap(),
            )
        })
        .collect();

    let content = std::fs::read_to_string(&svg).unwrap();
    // Per frame: its step, (heading, emitting) per robot, and its signal lines.
    type Frame = (u32, Vec<(f32, u8)>, usize);
    let mut frames: Vec<Frame> = vec![];
    for event in svg::read(&content).unwrap() {
        if let svg::parser::Event::Tag(name, kind, attrs) = event {
            if kind == svg::node::element::tag::Type::End {
                continue;
            }
            match (name, attrs.get("class").map(|c| c.to_string())) {
                ("g", Some(c)) if c == "frame" => {
                    frames.push((attrs["data-step"].parse().unwrap(), vec![], 0));
                }
                ("g", Some(c)) if c == "robot" => frames.last_mut().unwrap().1.push((
                    attrs["data-heading"].parse().unwrap(),
                    attrs["data-emitting"].parse().unwrap(),
                )),
                ("line", Some(c)) if c == "signal" => frames.last_mut().unwrap().2 += 1,
                _ => {}
            }
        }
    }
    // θ(0), then after steps 2, 4, …, 40: 21 frames of 3 robots.
    assert_eq!(frames.len(), 21);
    for (k, (step, robots, signals)) in frames.iter().enumerate() {
        assert_eq!(*step, 2 * k as u32);
        assert_eq!(robots.len(), 3, "frame {k}");
        if k > 0 {
            let rows = &trace[(2 * k - 1) * 3..][..3];
            for (r, (&(heading, emitting), row)) in robots.iter().zip(rows).enumerate() {
                assert_eq!(heading, row.0, "frame {k}, robot {r}");
                assert_eq!(emitting, row.1, "frame {k}, robot {r}");
            }
            let heard: u32 = rows.iter().map(|r| r.2.count_ones()).sum();
            assert_eq!(*signals as u32, heard, "frame {k}");
        }
    }
    assert!(frames.iter().any(|f| f.2 > 0), "some signal is drawn");
}

#[test]
fn compare_tests_conditions_against_the_base() {
    let a = evolved("compare-a");
    let b = fresh("compare-b");
    succeeds(&[
        "evolve",
        "--population",
        "8",
        "--trials",
        "2",
        "--steps",
        "60",
        "--generations",
        "4",
        "--seed",
        "3",
        "--runs",
        "3",
        "--medium",
        "ideal",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        b.to_str().unwrap(),
    ]);
    for dir in [&a, &b] {
        succeeds(&[
            "post-evaluate",
            dir.to_str().unwrap(),
            "--trials",
            "30",
            "--backend",
            "cpu",
            "-q",
        ]);
    }
    let csv = a.join("compare.csv");
    let out = succeeds(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("| compare-a | 2 |") && table.contains("| compare-b | 3 |"),
        "{table}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let col = |name: &str| header.iter().position(|&c| c == name).unwrap();
    let mean = |dir: &Path, seeds: &[u32]| {
        seeds
            .iter()
            .map(|s| {
                let p = dir.join(format!("seed-{s}/best-evolved.json"));
                let v: serde_json::Value =
                    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap();
                v["post_mean"].as_f64().unwrap()
            })
            .sum::<f64>()
            / seeds.len() as f64
    };
    let (ma, mb) = (mean(&a, &[3, 4]), mean(&b, &[3, 4, 5]));
    assert!((rows[0][col("mean")].parse::<f64>().unwrap() - ma).abs() < 1e-12);
    assert!((rows[1][col("difference")].parse::<f64>().unwrap() - (mb - ma)).abs() < 1e-12);
    let p: f64 = rows[1][col("p")].parse().unwrap();
    assert!((0.0..=1.0).contains(&p));
    assert_eq!(rows[0][col("p")], "", "no test of the base against itself");

    // Re-evaluated under the runs' own model on the same trials: the post-evaluation again.
    let out = succeeds(&[
        "compare",
        a.to_str().unwrap(),
        "--reevaluate",
        "30",
        "--steps",
        "60",
        "--backend",
        "cpu",
    ]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains(&format!("| {ma:.4} |")), "{table}\n{ma}");
    // Not post-evaluated: a clear error.
    let c = evolved("compare-c");
    let out = gpu_align(&["compare", a.to_str().unwrap(), c.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("post-evaluate"));
}

#[test]
fn post_evaluation_simulates_each_distinct_genotype_once_with_the_same_rows() {
    use gpu_align::experiments::post_evaluation::{mean_and_sem, read_post_csv, PostEvaluation};
    use gpu_align::{cpu::CpuEvaluator, Evaluator, Genotype, Group, Model, TrialKey};
    // Elitism makes a run's best the same genotype for generations on end.
    let dir = fresh("post-distinct");
    succeeds(&[
        "evolve",
        "--population",
        "8",
        "--trials",
        "2",
        "--steps",
        "60",
        "--generations",
        "30",
        "--seed",
        "5",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let mut post = PostEvaluation::open(&dir, 12, 1, false).unwrap();
    let (_, total) = post.size();
    assert!(
        post.distinct() < total,
        "{} distinct of {total}: no repeat to save",
        post.distinct()
    );
    let model = Model::new(post.config().clone()).unwrap();
    let mut cpu = CpuEvaluator::new(model, None).unwrap();
    while !post.is_finished() {
        post.step(&mut cpu, 7).unwrap();
    }
    drop(post);
    // Every row is its generation's best simulated on its own.
    let bests = std::fs::read_to_string(dir.join("best-per-generation.jsonl")).unwrap();
    let rows = read_post_csv(&dir.join("post.csv")).unwrap();
    assert_eq!(rows.len(), 30);
    for (row, line) in rows.iter().zip(bests.lines()) {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let genes: Vec<f32> = serde_json::from_value(v["genes"].clone()).unwrap();
        let groups: Vec<Group> = (0..12)
            .map(|k| Group {
                genotype: 0,
                key: TrialKey::post_evaluation(5, k),
            })
            .collect();
        let f = cpu
            .evaluate(&[Genotype::new(genes).unwrap()], &groups)
            .unwrap();
        let (mean, sem) = mean_and_sem(&f);
        assert_eq!(
            (row.mean.to_bits(), row.sem.to_bits()),
            (mean.to_bits(), sem.to_bits()),
            "generation {}",
            row.generation
        );
    }
}
