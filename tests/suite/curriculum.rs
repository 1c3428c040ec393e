//! Evolution over several group sizes: a curriculum (`ga.curriculum`)
//! that moves each run to a larger N, and evaluation at several sizes at
//! once (`fitness.robots`). Resume is exact across a stage change, runs at
//! different stages batch as they run alone, and bad sizes are refused
//! before anything is written.

use std::path::{Path, PathBuf};
use std::process::Command;

use gpu_align::cpu::CpuEvaluator;
use gpu_align::evaluator::groups_on_trials;
use gpu_align::evolution::{Evaluators, Evolution};
use gpu_align::model::TrialKey;
use gpu_align::{Config, Evaluator, Genotype, Model};

use super::evolve::spawn_long;
use super::util::{files, gpu_align, kill_at_marks, rows, succeeds};

fn fresh(name: &str) -> PathBuf {
    super::util::fresh("curriculum", name)
}

fn write_config(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The group size of every generation of a run, from its fitness.csv.
fn sizes(csv: &Path) -> Vec<u32> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = header.iter().position(|&h| h == "robots").unwrap();
    lines
        .map(|l| l.split(',').nth(column).unwrap().parse().unwrap())
        .collect()
}

/// A curriculum N = 2, 3, 4 on a ring whose threshold every run meets:
/// each run moves on after 4 generations, at generations 4 and 8 of 30.
const STAGES: &str =
    "[arena]\nrobots = 4\n[ga.curriculum]\nrobots = [2, 3, 4]\nthreshold = 0.25\ngenerations = 4\n";

#[test]
fn a_curriculum_resumes_exactly_across_its_stage_changes() {
    let root = fresh("resume");
    let config = write_config(&root, "stages.toml", STAGES);
    let whole = root.join("whole");
    assert!(spawn_long(&whole, Some(&config)).wait().unwrap().success());
    let expected = files(&whole);
    // The premise: both runs went through every size, in order.
    for seed in [11, 12] {
        let n = sizes(&whole.join(format!("seed-{seed}/fitness.csv")));
        assert_eq!(&n[..9], &[2, 2, 2, 2, 3, 3, 3, 3, 4], "seed {seed}");
        assert!(n[9..].iter().all(|&x| x == 4), "seed {seed}: {n:?}");
    }
    let csv = std::fs::read_to_string(whole.join("seed-11/fitness.csv")).unwrap();
    assert!(csv.starts_with(
        "generation,best,mean,worst,sd,seconds,ga_seconds,robot_steps_per_s,stage,robots\n"
    ));

    // Killed before, at and after each stage change, resumed each time.
    let killed = root.join("killed");
    let csv = killed.join("seed-11/fitness.csv");
    let resume = || {
        Command::new(env!("CARGO_BIN_EXE_gpu-align"))
            .args(["evolve", "--backend", "cpu", "--quiet", "--resume"])
            .arg(&killed)
            .spawn()
            .unwrap()
    };
    let clean = kill_at_marks(
        || spawn_long(&killed, Some(&config)),
        resume,
        &[
            ("generation 3", &|| rows(&csv) >= 3),
            ("generation 5", &|| rows(&csv) >= 5),
            ("generation 9", &|| rows(&csv) >= 9),
            ("generation 14", &|| rows(&csv) >= 14),
        ],
        || drop(std::fs::remove_dir_all(&killed)),
    );
    eprintln!("curriculum: 4 kills mid-work after {clean} clean runs");
    assert_eq!(files(&killed), expected);
}

#[test]
fn runs_at_different_stages_batch_as_they_run_alone() {
    let root = fresh("batch");
    // A threshold some runs meet early and others late.
    let config = write_config(
        &root,
        "stages.toml",
        "[arena]\nrobots = 4\n[ga.curriculum]\nrobots = [2, 4]\nthreshold = 0.8\ngenerations = 1\n",
    );
    let evolve = |out: &Path, seed: &str, runs: &str| {
        succeeds(&[
            "evolve",
            "--population",
            "10",
            "--trials",
            "2",
            "--steps",
            "60",
            "--generations",
            "12",
            "--backend",
            "cpu",
            "--quiet",
            "--seed",
            seed,
            "--runs",
            runs,
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
    };
    let batch = root.join("batch");
    evolve(&batch, "1", "4");
    let stages: Vec<Vec<u32>> = (1..=4)
        .map(|s| sizes(&batch.join(format!("seed-{s}/fitness.csv"))))
        .collect();
    assert!(
        (0..12).any(|g| stages.iter().any(|s| s[g] != stages[0][g])),
        "the runs never stood at different stages in one generation: {stages:?}"
    );
    let batched = files(&batch);
    for seed in 1..=4 {
        let alone = root.join(format!("alone-{seed}"));
        evolve(&alone, &seed.to_string(), "1");
        let run_files = [
            "fitness.csv",
            "best-per-generation.jsonl",
            "best.json",
            "fitness.svg",
        ];
        for (name, bytes) in files(&alone) {
            if !run_files.contains(&name.as_str()) {
                continue;
            }
            assert_eq!(
                batched.get(&format!("seed-{seed}/{name}")),
                Some(&bytes),
                "seed {seed}: {name}"
            );
        }
    }
    let svg = std::fs::read_to_string(batch.join("seed-1/fitness.svg")).unwrap();
    let moved = stages[0].windows(2).position(|w| w[0] != w[1]).unwrap() + 1;
    assert!(
        svg.contains(&format!("N = 4 from generation {moved}")),
        "fitness.svg marks no stage change"
    );
}

#[test]
fn a_curriculum_can_advance_on_the_elites_mean() {
    // `advance_on = "elite"`: the mean FF of the ga.elite best must meet
    // the threshold. It is at most the best, so the run moves no earlier
    // (here a generation later); until the first move both runs are the
    // same GA on the same trials, generation for generation.
    let root = fresh("elite");
    let run = |name: &str, advance_on: &str| {
        let config = write_config(
            &root,
            &format!("{name}.toml"),
            &format!(
                "[arena]\nrobots = 4\n[ga]\nelite = 5\n[ga.curriculum]\nrobots = [2, 4]\nthreshold = 0.75\ngenerations = 2\nadvance_on = \"{advance_on}\"\n"
            ),
        );
        let out = root.join(name);
        succeeds(&[
            "evolve",
            "--population",
            "20",
            "--trials",
            "2",
            "--steps",
            "60",
            "--generations",
            "40",
            "--backend",
            "cpu",
            "--quiet",
            "--seed",
            "3",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let csv = out.join("fitness.csv");
        let moved = sizes(&csv).iter().position(|&n| n == 4);
        (moved, std::fs::read_to_string(csv).unwrap())
    };
    let (best, best_csv) = run("best", "best");
    let (elite, elite_csv) = run("elite", "elite");
    let best = best.expect("the best met 0.75 at N = 2");
    assert!(
        elite.is_none_or(|e| e > best),
        "best {best}, elite {elite:?}"
    );
    // generation, best, mean, worst, sd: the GA's numbers, not its timings.
    let first = |text: &str| -> Vec<String> {
        let row = |l: &str| l.split(',').take(5).collect::<Vec<_>>().join(",");
        text.lines().take(best + 1).map(row).collect()
    };
    assert_eq!(first(&best_csv), first(&elite_csv));
    // A statistic other than the two is refused.
    let bad = write_config(
        &root,
        "bad.toml",
        "[arena]\nrobots = 4\n[ga.curriculum]\nrobots = [2, 4]\nthreshold = 0.8\ngenerations = 2\nadvance_on = \"mean\"\n",
    );
    let out = super::util::gpu_align(&["config", "--config", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("advance_on"));
}

#[test]
fn several_sizes_score_each_genotype_by_the_mean_of_their_fitness() {
    let dir = fresh("sizes");
    let mut config = Config::default();
    config.arena.robots = 6;
    config.arena.steps = 40;
    config.fitness.robots = vec![3, 6];
    config.fitness.trials = 2;
    config.ga.population = 8;
    config.ga.generations = 1;
    let backend = gpu_align::BackendChoice::cpu(Some(1));
    let mut evaluators = Evaluators::new(&config, &backend).unwrap();
    let mut evolution = Evolution::create(&dir, config.clone(), &[7], "cpu", "test").unwrap();
    let population: Vec<Genotype> =
        gpu_align::evolution::Population::random(7, 8, gpu_align::model::Shape::PAPER).genotypes;
    let report = evolution.step(&mut evaluators).unwrap();

    // By hand: generation 0 has E·S = 4 trials, size j taking j·E + e.
    let ff: Vec<f64> = [3, 6]
        .iter()
        .enumerate()
        .map(|(j, &n)| {
            let keys: Vec<TrialKey> = (0..2)
                .map(|e| TrialKey::evolution(7, 0, 4, j as u32 * 2 + e))
                .collect();
            let mut cpu =
                CpuEvaluator::new(Model::new(config.with_robots(n)).unwrap(), Some(1)).unwrap();
            let f = cpu
                .evaluate(&population, &groups_on_trials(8, &keys))
                .unwrap();
            f.chunks(2)
                .map(|f| (f[0] as f64 + f[1] as f64) / 2.0)
                .collect::<Vec<f64>>()
        })
        .fold(vec![0.0; 8], |acc, size: Vec<f64>| {
            acc.iter().zip(size).map(|(a, b)| a + b).collect()
        })
        .into_iter()
        .map(|sum| sum / 2.0)
        .collect();
    let best = ff.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(report.runs[0].0.best, best);
    assert_eq!(report.runs[0].0.mean, ff.iter().sum::<f64>() / 8.0);
}

#[test]
fn bad_sizes_are_refused_before_anything_is_written() {
    let root = fresh("bad");
    let cases: &[(&str, &[&str], &str)] = &[
        ("[arena]\nrobots = 8\n[ga.curriculum]\nrobots = [8, 4]\nthreshold = 0.5\ngenerations = 3\n", &[], "`ga.curriculum.robots` must be increasing"),
        ("[arena]\nrobots = 8\n[ga.curriculum]\nrobots = [4, 4, 8]\nthreshold = 0.5\ngenerations = 3\n", &[], "`ga.curriculum.robots` must be increasing"),
        ("[arena]\nrobots = 8\n[ga.curriculum]\nrobots = [4, 16]\nthreshold = 0.5\ngenerations = 3\n", &[], "must end at arena.robots (8)"),
        ("[arena]\nrobots = 8\n[ga.curriculum]\nrobots = [4, 8]\nthreshold = 0.0\ngenerations = 3\n", &[], "`ga.curriculum.threshold` must be in (0, 1]"),
        ("[arena]\nrobots = 8\n[ga.curriculum]\nrobots = [4, 8]\nthreshold = 1.01\ngenerations = 3\n", &[], "`ga.curriculum.threshold` must be in (0, 1]"),
        ("[arena]\nrobots = 8\n[ga.curriculum]\nrobots = [4, 8]\nthreshold = 0.5\ngenerations = 0\n", &[], "`ga.curriculum.generations` must be at least 1"),
        ("[arena]\nrobots = 8\n[fitness]\nrobots = [8, 2]\n", &[], "`fitness.robots` must be increasing"),
        ("[arena]\nrobots = 8\n[fitness]\nrobots = [4, 8]\n[ga.curriculum]\nrobots = [4, 8]\nthreshold = 0.5\ngenerations = 3\n", &[], "cannot be combined"),
        // A stage that its layout refuses: two robots a metre apart hear nothing.
        ("[arena]\nrobots = 3\nlayout = \"line\"\nspacing_m = 1.0\n[fitness]\npairs = \"earshot\"\nrobots = [2, 3]\n", &[], "earshot"),
        // --robots on a config of several sizes: ambiguous for evolve.
        (STAGES, &["--robots", "8"], "set arena.robots there"),
        // A stage the memory check refuses, with the largest N that fits.
        ("[arena]\nrobots = 65534\nlayout = \"grid\"\n[ga.curriculum]\nrobots = [4, 65534]\nthreshold = 0.5\ngenerations = 3\n", &["--max-memory", "64M"], "the largest N that fits"),
    ];
    for &(text, extra, says) in cases {
        let config = write_config(&root, "bad.toml", text);
        let out_dir = root.join("out");
        let mut args = vec![
            "evolve",
            "--backend",
            "cpu",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = gpu_align(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(says), "{text}: {stderr}");
        assert!(!out_dir.exists(), "{text}: the run directory was made");
    }
    // --robots is one size for every other command.
    let config = write_config(&root, "stages.toml", STAGES);
    let genotype = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/evolved.json");
    succeeds(&[
        "evaluate",
        "--backend",
        "cpu",
        "--genotype",
        genotype,
        "--robots",
        "8",
        "--trials",
        "1",
        "--steps",
        "20",
        "--config",
        config.to_str().unwrap(),
    ]);
}
