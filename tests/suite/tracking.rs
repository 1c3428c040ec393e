//! `gpu-align polarisation --tracking FILE.csv`: headings tracked on
//! physical robots analysed like simulated ones. A file written from
//! simulated trials gives their polarisation exactly; a bad file is one
//! line naming its line and column, exit 2, nothing written.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gpu_align::cpu::CpuEvaluator;
use gpu_align::{Config, Evaluator, Genotype, Model, TrialKey};

use super::util::{gpu_align, succeeds};

fn fresh(name: &str) -> PathBuf {
    super::util::fresh("tracking", name)
}

/// (trial, second, robot, heading in degrees): one row of a tracking file.
type Row = (u32, usize, usize, f64);

const EVOLVED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/evolved.json");

/// Trials 0..3 (seed 1) of the evolved genotype at N = 4 and 3, sampled
/// once a second as `polarisation` samples them: (trial, second, robot,
/// heading in degrees), with a tracker's extra column, rows in a shuffled
/// order.
fn rows_from_simulation() -> Vec<Row> {
    let genotype = Genotype::load_all(Path::new(EVOLVED)).unwrap().remove(0);
    let mut rows = vec![];
    for (robots, first) in [(4, 0), (3, 10)] {
        let mut config = Config::default();
        config.arena.robots = robots;
        let mut cpu = CpuEvaluator::new(Model::new(config).unwrap(), Some(1)).unwrap();
        for k in 0..3 {
            let samples = cpu
                .sample(&genotype, TrialKey { seed: 1, trial: k }, 5)
                .unwrap();
            for (second, headings) in samples.headings.iter().enumerate() {
                for (robot, &h) in headings.iter().enumerate() {
                    rows.push((
                        first + k,
                        second,
                        robot,
                        h as f64 * 180.0 / std::f64::consts::PI,
                    ));
                }
            }
        }
    }
    // Any order: a fixed shuffle.
    let n = rows.len();
    for i in 0..n {
        rows.swap(i, (i * 7919 + 13) % n);
    }
    rows
}

fn csv(rows: &[Row]) -> String {
    let mut s = "frame_px,trial,robot,second,heading_deg\n".to_owned();
    for (i, &(trial, second, robot, degrees)) in rows.iter().enumerate() {
        // Trial numbers of a tracker need not start at 0: they name trials.
        let _ = writeln!(s, "{},{trial},{robot},{second},{degrees}", i % 640);
    }
    s
}

fn column(csv: &str, name: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let at = lines
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == name)
        .unwrap();
    lines
        .map(|l| l.split(',').nth(at).unwrap().to_owned())
        .collect()
}

#[test]
fn tracked_headings_of_simulated_robots_give_their_polarisation() {
    let dir = fresh("equal");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("tracked.csv");
    std::fs::write(&file, csv(&rows_from_simulation())).unwrap();
    let out = dir.join("out");
    succeeds(&[
        "polarisation",
        "--tracking",
        file.to_str().unwrap(),
        "--genotype",
        EVOLVED,
        "--trials",
        "3",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    // The file's trials of 4 robots are the simulation's trials 0..3 of 4
    // robots; its trials of 3 robots are other trials (10..13), so only
    // N = 4 is compared with the simulation beside it.
    let tracked = std::fs::read_to_string(out.join("polarisation.csv")).unwrap();
    let simulated = std::fs::read_to_string(out.join("simulated/polarisation.csv")).unwrap();
    let of = |csv: &str, n: &str, name: &str| -> Vec<String> {
        column(csv, "robots")
            .iter()
            .zip(column(csv, name))
            .filter(|(r, _)| r.as_str() == n)
            .map(|(_, v)| v)
            .collect()
    };
    assert_eq!(of(&tracked, "4", "second").len(), 301);
    for name in ["second", "mean", "sem", "trials"] {
        assert_eq!(of(&tracked, "4", name), of(&simulated, "4", name), "{name}");
    }
    assert_eq!(of(&tracked, "3", "second").len(), 301);
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let simulated_summary = std::fs::read_to_string(out.join("simulated/summary.csv")).unwrap();
    assert_eq!(
        column(&summary, "negotiation_s")[1],
        column(&simulated_summary, "negotiation_s")[1]
    );
    for file in [
        "tracked-vs-simulated.svg",
        "polarisation-n3.svg",
        "polarisation-n4.svg",
    ] {
        assert!(out.join(file).is_file(), "{file}");
    }
    // Nothing is replaced without --force.
    let again = gpu_align(&[
        "polarisation",
        "--tracking",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2));
}

#[test]
fn the_tracker_reads_simulated_headings_to_its_accuracy() {
    let dir = fresh("accuracy");
    let run = |deg: &str| -> String {
        let out = dir.join(format!("deg-{deg}"));
        succeeds(&[
            "polarisation",
            "--genotype",
            EVOLVED,
            "--robots",
            "4",
            "--trials",
            "4",
            "--tracking-deg",
            deg,
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ]);
        std::fs::read_to_string(out.join("polarisation.csv")).unwrap()
    };
    let (exact, coarse) = (run("0"), run("10"));
    let means = |csv: &str| -> Vec<f64> {
        column(csv, "mean")
            .iter()
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let (exact, coarse) = (means(&exact), means(&coarse));
    assert_ne!(exact, coarse);
    // Each robot's term moves by at most the accuracy (two headings each
    // off by 5° at most), so P by at most N · 10°.
    let bound = 4.0 * 10f64.to_radians() + 1e-6;
    assert!(exact
        .iter()
        .zip(&coarse)
        .all(|(a, b)| (a - b).abs() <= bound));
    for bad in [
        "--tracking-deg=-1",
        "--tracking-deg=200",
        "--tracking-deg=NaN",
    ] {
        let refused = gpu_align(&[
            "polarisation",
            "--genotype",
            EVOLVED,
            bad,
            "--out",
            dir.join("bad").to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{bad}: {stderr}");
        assert!(
            stderr.lines().count() == 1 && stderr.contains("tracking-deg"),
            "{bad}: {stderr}"
        );
        assert!(!dir.join("bad").exists());
    }
}

#[test]
fn a_bad_tracking_file_is_refused_naming_its_line_and_column() {
    let dir = fresh("bad");
    std::fs::create_dir_all(&dir).unwrap();
    // In order this time, so that line numbers are known: trial, second, robot.
    let mut rows: Vec<Row> = vec![];
    for trial in 0..2 {
        for second in 0..5 {
            for robot in 0..3 {
                rows.push((trial, second, robot, 10.0 * robot as f64));
            }
        }
    }
    // Row i is on line i + 2 (the header is line 1).
    let line_of =
        |trial: u32, second: usize, robot: usize| trial as usize * 15 + second * 3 + robot + 2;
    let without =
        |f: &dyn Fn(&Row) -> bool| -> Vec<Row> { rows.iter().copied().filter(|r| !f(r)).collect() };
    // The file with one cell replaced (columns: frame_px, trial, robot, second, heading_deg).
    let text_with = |line: usize, cell: usize, value: &str| -> String {
        let text = csv(&rows);
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        let mut cells: Vec<String> = lines[line - 1].split(',').map(str::to_owned).collect();
        cells[cell] = value.to_owned();
        lines[line - 1] = cells.join(",");
        lines.join("\n") + "\n"
    };
    let cases: Vec<(&str, String, String, &str)> = vec![
        // A missing second: trial 1 goes from second 1 to 3.
        (
            "second",
            csv(&without(&|r| r.0 == 1 && r.1 == 2)),
            "line".into(),
            "no second 2",
        ),
        // A missing robot: trial 0, second 3 has robots 0 and 2.
        (
            "robot",
            csv(&without(&|r| r.0 == 0 && r.1 == 3 && r.2 == 1)),
            "line".into(),
            "no robot 1",
        ),
        (
            "heading_deg",
            text_with(line_of(1, 2, 1), 4, "north"),
            format!("line {}", line_of(1, 2, 1)),
            "not a number",
        ),
        (
            "heading_deg",
            text_with(line_of(0, 4, 2), 4, "400"),
            format!("line {}", line_of(0, 4, 2)),
            "outside",
        ),
        (
            "heading_deg",
            text_with(line_of(0, 1, 0), 4, "NaN"),
            format!("line {}", line_of(0, 1, 0)),
            "not a number",
        ),
        // A trial of the wrong length: trial 1 stops after second 3.
        (
            "second",
            csv(&without(&|r| r.0 == 1 && r.1 == 4)),
            "line".into(),
            "has 4 seconds",
        ),
        (
            "trial",
            text_with(2, 1, "x"),
            "line 2".into(),
            "not a whole number",
        ),
    ];
    for (k, (column, text, line, says)) in cases.iter().enumerate() {
        let file = dir.join(format!("case-{k}.csv"));
        std::fs::write(&file, text).unwrap();
        let out = dir.join(format!("out-{k}"));
        let result = gpu_align(&[
            "polarisation",
            "--tracking",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "case {k}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "case {k}: {stderr}");
        assert!(
            stderr.contains(&format!("column {column}"))
                && stderr.contains(line.as_str())
                && stderr.contains(says),
            "case {k}: {stderr}"
        );
        assert!(!out.exists(), "case {k}: wrote {}", out.display());
    }
    // The file itself, unchanged, is good.
    let file = dir.join("good.csv");
    std::fs::write(&file, csv(&rows)).unwrap();
    succeeds(&[
        "polarisation",
        "--tracking",
        file.to_str().unwrap(),
        "--out",
        dir.join("good").to_str().unwrap(),
    ]);
}
