//! `gpu-align report`: one self-contained page per directory, tolerant of
//! runs still going, and a player whose step detail is the trial's own.
//! (tests/report-browser.sh opens the pages in a real browser.)

use base64::engine::general_purpose::STANDARD;
use base64::Engine;
use gpu_align::config::{Layout, Medium};
use gpu_align::cpu::CpuEvaluator;
use gpu_align::gpu::GpuEvaluator;
use gpu_align::report::player::{player, DETAIL_ALL, DETAIL_SPREAD};
use gpu_align::{Evaluator, TrialKey};
use serde_json::Value;

use crate::gpu::context;
use crate::util::{fresh, gpu_align, model, succeeds, talkative};

/// The JSON the page draws from.
fn page_data(html: &str) -> Value {
    let start = html
        .find(r#"<script type="application/json" id="report-data">"#)
        .expect("the page holds its data")
        + r#"<script type="application/json" id="report-data">"#.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

fn sections<'a>(data: &'a Value, kind: &str) -> Vec<&'a Value> {
    data["sections"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["type"] == kind)
        .collect()
}

fn small_run(dir: &std::path::Path, extra: &[&str]) {
    let mut args = vec![
        "evolve",
        "--runs",
        "2",
        "--generations",
        "4",
        "--population",
        "10",
        "--trials",
        "2",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
    ];
    args.push(dir.to_str().unwrap());
    args.extend_from_slice(extra);
    succeeds(&args);
}

#[test]
fn a_run_reports_as_one_self_contained_page_with_its_player() {
    let dir = fresh("report", "run");
    // evolve --report writes the page during the run and at its end.
    small_run(&dir, &["--report", "2"]);
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains(r#"<meta name="generator" content="gpu-align report">"#));
    for outside in [
        "src=\"http",
        "href=\"http",
        "<link",
        "@import",
        "<script src",
    ] {
        assert!(
            !html.contains(outside),
            "the page reaches outside: {outside}"
        );
    }
    let data = page_data(&html);
    assert_eq!(data["kind"], "run");
    let meta = &sections(&data, "meta")[0]["items"];
    assert!(
        meta.to_string()
            .contains("[\"generations done\",\"4 of 4\"]"),
        "{meta}"
    );
    let charts = sections(&data, "chart");
    let training = charts[0];
    assert_eq!(
        training["series"].as_array().unwrap().len(),
        4,
        "2 runs × best, mean"
    );
    assert_eq!(training["x"].as_array().unwrap().len(), 4);
    assert_eq!(training["x_integer"], true);
    assert!(data.to_string().contains("not post-evaluated yet"));
    let player = sections(&data, "player")[0];
    assert_eq!(player["robots"], 4);
    assert_eq!(player["frames"], 1501);
    assert_eq!(player["detail"].as_array().unwrap().len(), 4);

    // Post-evaluated: its curves, and the player takes the post-evaluated best.
    succeeds(&[
        "post-evaluate",
        dir.to_str().unwrap(),
        "--trials",
        "10",
        "--backend",
        "cpu",
    ]);
    succeeds(&["report", dir.to_str().unwrap(), "--backend", "cpu"]);
    let data = page_data(&std::fs::read_to_string(dir.join("report.html")).unwrap());
    let post = sections(&data, "chart")[1];
    assert!(post["title"]
        .as_str()
        .unwrap()
        .starts_with("Post-evaluation"));
    assert_eq!(post["series"].as_array().unwrap().len(), 2);
    let title = sections(&data, "player")[0]["title"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(title.contains("best-evolved.json"), "{title}");
}

#[test]
fn a_run_still_going_or_half_written_still_reports() {
    let dir = fresh("report", "half");
    small_run(&dir, &[]);
    // As a reader may find it mid-write: a cut last row, no checkpoint yet.
    let csv = dir.join("seed-1/fitness.csv");
    let mut text = std::fs::read_to_string(&csv).unwrap();
    text.push_str("4,0.31");
    std::fs::write(&csv, text).unwrap();
    std::fs::remove_file(dir.join("checkpoint.bin")).unwrap();
    std::fs::remove_dir_all(dir.join("seed-2")).unwrap();
    succeeds(&["report", dir.to_str().unwrap(), "--no-player"]);
    let data = page_data(&std::fs::read_to_string(dir.join("report.html")).unwrap());
    let training = sections(&data, "chart")[0];
    assert_eq!(
        training["x"].as_array().unwrap().len(),
        4,
        "the cut row is left out"
    );
    assert!(data.to_string().contains("no checkpoint read"));

    // A folder of something else says what it holds; no folder is an error.
    let other = fresh("report", "other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "x").unwrap();
    succeeds(&["report", other.to_str().unwrap()]);
    let data = page_data(&std::fs::read_to_string(other.join("report.html")).unwrap());
    assert_eq!(data["kind"], "unknown");
    assert!(data.to_string().contains("It holds: notes.txt"));
    let missing = gpu_align(&["report", fresh("report", "none").to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(2));
}

#[test]
fn a_file_that_is_not_a_report_is_replaced_only_with_force() {
    let dir = fresh("report", "force");
    small_run(&dir, &[]);
    let mine = dir.join("mine.html");
    std::fs::write(&mine, "<html>mine</html>").unwrap();
    let out = gpu_align(&[
        "report",
        dir.to_str().unwrap(),
        "-o",
        mine.to_str().unwrap(),
        "--no-player",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), "<html>mine</html>");
    succeeds(&[
        "report",
        dir.to_str().unwrap(),
        "-o",
        mine.to_str().unwrap(),
        "--no-player",
        "--force",
    ]);
    assert!(std::fs::read_to_string(&mine)
        .unwrap()
        .contains("gpu-align report"));
}

#[test]
fn the_players_step_detail_is_the_recorded_trial() {
    // Each detail robot's step detail is its own records, and its firing
    // rates are the trial's: the motor output's gives the recorded wheel
    // command (c = 2·o19 − 1, to the rates' 1/255), and the emitter's is
    // above one half exactly before the robot emits.
    for n in [4u32, 40] {
        let m = model(Layout::Grid, n, Medium::Slotted);
        let genotype = talkative(77);
        let key = TrialKey { seed: 3, trial: 1 };
        let mut cpu = CpuEvaluator::new(m.clone(), Some(1)).unwrap();
        let records = cpu.record(&genotype, key).unwrap();
        let p = player("t", &m, &mut cpu, &genotype, key).unwrap();
        let robots: Vec<u32> = p.detail.iter().map(|d| d.robot).collect();
        let kept = if n as usize <= DETAIL_ALL {
            n as usize
        } else {
            DETAIL_SPREAD
        };
        assert_eq!(robots.len(), kept);
        let fitness = cpu
            .evaluate(
                std::slice::from_ref(&genotype),
                &[gpu_align::Group { genotype: 0, key }],
            )
            .unwrap()[0];
        assert_eq!(
            p.fitness, fitness,
            "N = {n}: the player's F_e is the evaluator's"
        );
        let mut emitted = 0;
        for d in &p.detail {
            let bytes = STANDARD.decode(&d.command).unwrap();
            let commands: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes);
            let rates = STANDARD.decode(&d.rates).unwrap();
            for (t, c) in commands.iter().enumerate() {
                let r = &records[t * n as usize + d.robot as usize];
                assert_eq!(
                    c.to_bits(),
                    r.command.to_bits(),
                    "N = {n} robot {} step {t}",
                    d.robot
                );
                let o19 = rates[t * 23 + 18] as f32 / 255.0;
                assert!(
                    (2.0 * o19 - 1.0 - c).abs() <= 1.0 / 255.0 + 1e-6,
                    "N = {n} robot {} step {t}: o19 = {o19} against c = {c}",
                    d.robot
                );
                // Output 20's rate above one half at step t is emission at t + 1.
                if let Some(next) = records.get((t + 1) * n as usize + d.robot as usize) {
                    let o20 = rates[t * 23 + 19];
                    if next.flags & 1 == 1 {
                        assert!(
                            o20 >= 128,
                            "N = {n} robot {} step {t}: emits at o20 = {o20}/255",
                            d.robot
                        );
                        emitted += 1;
                    }
                }
            }
        }
        assert!(emitted > 0, "N = {n}: some detail robot must emit");
    }
}

#[test]
fn the_player_shows_the_same_trial_on_either_backend() {
    // Its records, firing rates and F_e come from the backend that ran
    // the trial: on the GPU's exact path the CPU's, bit for bit.
    for (layout, n) in [(Layout::Ring, 4u32), (Layout::Grid, 40)] {
        let m = model(layout, n, Medium::Slotted);
        let genotype = talkative(78);
        let key = TrialKey { seed: 5, trial: 2 };
        let mut cpu = CpuEvaluator::new(m.clone(), Some(1)).unwrap();
        let mut gpu = GpuEvaluator::new(context(), m.clone()).unwrap();
        assert!(gpu.exact(), "the exact path on lavapipe");
        let page = |e: &mut dyn Evaluator| {
            serde_json::to_value(player("t", &m, e, &genotype, key).unwrap()).unwrap()
        };
        assert_eq!(page(&mut cpu), page(&mut gpu), "N = {n}");
    }
}

#[test]
fn replay_writes_the_player_as_a_page() {
    let out = fresh("report", "trial.html");
    succeeds(&[
        "replay",
        "--genotype",
        "examples/evolved.json",
        "--robots",
        "3",
        "--backend",
        "cpu",
        "-o",
        out.to_str().unwrap(),
    ]);
    let data = page_data(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(data["kind"], "trial");
    assert_eq!(sections(&data, "player")[0]["robots"], 3);
}

/// Under drive (SPEC §10) the player carries each frame's centres, the
/// recorded ones, and K, C and Φ per frame; the SVG replay draws each
/// robot's path through the same centres.
#[test]
fn robots_that_drive_move_in_the_player_and_the_replay() {
    use gpu_align::config::{FitnessMeasure, Motion};
    let mut config = gpu_align::Config::default();
    config.arena.layout = Layout::Grid;
    config.arena.robots = 9;
    config.arena.steps = 200;
    config.arena.motion = Motion::Drive;
    config.arena.forward_speed = 0.5;
    config.fitness.measure = FitnessMeasure::Flock;
    let m = gpu_align::Model::new(config).unwrap();
    let genotype = talkative(5);
    let key = TrialKey { seed: 2, trial: 0 };
    let mut cpu = CpuEvaluator::new(m.clone(), Some(1)).unwrap();
    let records = cpu.record(&genotype, key).unwrap();
    let p = player("t", &m, &mut cpu, &genotype, key).unwrap();
    assert_eq!(p.stride, 1);
    let tracks: Vec<f32> =
        bytemuck::pod_collect_to_vec(&STANDARD.decode(p.tracks.unwrap()).unwrap());
    assert_eq!(tracks.len(), 2 * 9 * 201);
    // Frame k + 1 holds p(k + 1), what step k recorded.
    for (j, r) in records.iter().enumerate() {
        assert_eq!(
            (tracks[2 * (9 + j)], tracks[2 * (9 + j) + 1]),
            (r.x, r.y),
            "record {j}"
        );
    }
    assert_ne!(tracks[..18], tracks[tracks.len() - 18..], "nobody moved");
    assert!(p.contacts.is_none(), "contacts without proximity sensors");
    let drive = p.drive.unwrap();
    for series in [&drive.not_alone, &drive.cluster, &drive.travel] {
        assert_eq!(series.len(), 201);
        assert!(series.iter().all(|v| (0.0..=1.0).contains(v)));
    }
    // A grid 10 cm apart starts as one cluster, nobody alone.
    assert_eq!((drive.not_alone[0], drive.cluster[0]), (1.0, 1.0));
    assert!(drive.travel[1..].iter().any(|&v| v > 0.0));

    // With proximity sensors (SPEC §11) the player carries each frame's
    // contacts, the records' x_j > 0.5.
    let mut config = m.config.clone();
    config.sensors.proximity_m = 0.03;
    config.arena.spacing_m = 0.08;
    let m = gpu_align::Model::new(config).unwrap();
    let genotype = crate::util::shaped_genotypes(m.shape, 2).remove(1);
    let mut cpu = CpuEvaluator::new(m.clone(), Some(1)).unwrap();
    let records = cpu.record(&genotype, key).unwrap();
    let p = player("t", &m, &mut cpu, &genotype, key).unwrap();
    let contacts = STANDARD.decode(p.contacts.unwrap()).unwrap();
    assert_eq!(contacts.len(), 9 * 201);
    assert!(
        contacts[..9].iter().all(|&c| c == 0),
        "frame 0 is before any step"
    );
    for (j, r) in records.iter().enumerate() {
        let lit = (0..8).fold(0u8, |b, s| b | u8::from(r.proximity[s] > 0.5) << s);
        assert_eq!(contacts[9 + j], lit, "record {j}");
    }
    assert!(
        contacts.iter().filter(|&&c| c != 0).count() > 50,
        "few contacts"
    );
    assert_eq!(p.sensor_bearings_rad, m.params.sensor_bearing_rad);

    let svg = fresh("report", "drive.svg");
    succeeds(&[
        "replay",
        "--genotype",
        "examples/talking.json",
        "--robots",
        "6",
        "--steps",
        "100",
        "--motion",
        "drive",
        "--every",
        "10",
        "--backend",
        "cpu",
        "-o",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    let paths: Vec<&str> = text
        .match_indices("class=\"trajectory\"")
        .map(|(i, _)| &text[i..])
        .collect();
    assert_eq!(paths.len(), 6);
    for path in paths {
        let points = path
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let points: Vec<&str> = points.split(' ').collect();
        // One point per frame (0, 10, …, 100), and the robot moved.
        assert_eq!(points.len(), 11);
        assert_ne!(points[0], points[10]);
    }
}
