//! Headings measured on physical robots (the paper's §9: filmed, tracked
//! once a second to 10°), read into the polarisation of simulated ones
//! (`gpu-align polarisation --tracking FILE.csv`, SPEC §7).
//!
//! The file is CSV with a header row naming at least the columns `trial`,
//! `second`, `robot` and `heading_deg`, in any order; a tracker's other
//! columns are ignored. One row per trial, second and robot; rows in any
//! order. Each trial holds robots 0..N at every second 0..S, and every
//! trial of one group size N the same seconds. Headings in degrees, in
//! [−180, 360] (either convention), counter-clockwise as in the simulator.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::experiments::polarisation::{mean_series, negotiation_time, tracked_all, SizeResult};
use crate::model::metrics::polarisation;

/// A trial's headings at each second, robot by robot: [second][robot].
type Headings = Vec<Vec<f32>>;

/// One trial's headings (radians, [0, 2π)) at each second, robot by robot.
struct Trial {
    /// seconds[s][r]: robot r at second s, with the file line it came from.
    seconds: BTreeMap<u32, BTreeMap<u32, (f32, u64)>>,
}

fn bad(path: &Path, line: u64, column: &str, message: impl std::fmt::Display) -> Error {
    Error::TrackingFile {
        path: path.to_owned(),
        message: format!("line {line}, column {column}: {message}"),
    }
}

/// Reads a tracking file into one result per group size, ascending N: the
/// polarisation of every trial at every second (headings read to
/// `tracking_deg` degrees first, 0: as measured), mean ± s.e. over trials.
/// Fitness and reception are not measured on robots: NaN.
pub fn read(path: &Path, tracking_deg: f64, threshold: f64) -> Result<Vec<SizeResult>> {
    let trials = read_trials(path)?;
    let sizes = by_size(path, &trials)?;
    size_results(path, &trials, sizes, tracking_deg, threshold)
}

/// Each trial's headings, from the file's rows: every field checked,
/// each (trial, second, robot) once.
fn read_trials(path: &Path) -> Result<BTreeMap<u32, Trial>> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| Error::TrackingFile {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
    let headers = reader.headers().map_err(|e| bad(path, 1, "-", e))?.clone();
    let column = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            bad(
                path,
                1,
                name,
                "the header has no such column (it needs trial, second, robot, heading_deg)",
            )
        })
    };
    let [trial_at, second_at, robot_at, heading_at] = [
        column("trial")?,
        column("second")?,
        column("robot")?,
        column("heading_deg")?,
    ];
    let mut trials: BTreeMap<u32, Trial> = BTreeMap::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            bad(path, line, "-", e)
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |at: usize, name: &str| -> Result<&str> {
            record
                .get(at)
                .ok_or_else(|| bad(path, line, name, "missing"))
        };
        let index = |at: usize, name: &str| -> Result<u32> {
            let text = field(at, name)?;
            text.parse().map_err(|_| {
                bad(
                    path,
                    line,
                    name,
                    format!("{text:?} is not a whole number ≥ 0"),
                )
            })
        };
        let (trial, second, robot) = (
            index(trial_at, "trial")?,
            index(second_at, "second")?,
            index(robot_at, "robot")?,
        );
        let radians = heading_radians(path, line, field(heading_at, "heading_deg")?)?;
        let at = trials
            .entry(trial)
            .or_insert_with(|| Trial {
                seconds: BTreeMap::new(),
            })
            .seconds
            .entry(second)
            .or_default();
        if let Some((_, first)) = at.insert(robot, (radians, line)) {
            return Err(bad(
                path,
                line,
                "robot",
                format!(
                    "trial {trial}, second {second}, robot {robot} again (first on line {first})"
                ),
            ));
        }
    }
    Ok(trials)
}

/// A tracked heading in degrees, in [−180, 360], as radians in [0, 2π).
fn heading_radians(path: &Path, line: u64, text: &str) -> Result<f32> {
    let degrees: f64 = text
        .parse()
        .ok()
        .filter(|d: &f64| d.is_finite())
        .ok_or_else(|| {
            bad(
                path,
                line,
                "heading_deg",
                format!("{text:?} is not a number"),
            )
        })?;
    if !(-180.0..=360.0).contains(&degrees) {
        return Err(bad(
            path,
            line,
            "heading_deg",
            format!("{degrees} is outside [-180, 360] degrees"),
        ));
    }
    let radians = (degrees.rem_euclid(360.0) * std::f64::consts::PI / 180.0) as f32;
    // 359.9999999° can round up to 2π in f32.
    Ok(if radians >= std::f32::consts::TAU {
        0.0
    } else {
        radians
    })
}

/// Each trial checked whole (every second from 0, every robot at each,
/// at least 2 robots), its headings second by second, grouped by size.
fn by_size(
    path: &Path,
    trials: &BTreeMap<u32, Trial>,
) -> Result<BTreeMap<u32, Vec<(u32, Headings)>>> {
    if trials.is_empty() {
        return Err(bad(path, 2, "-", "no rows"));
    }
    // Check each trial whole, then group the trials by their size.
    let mut sizes: BTreeMap<u32, Vec<(u32, Headings)>> = BTreeMap::new();
    for (&trial, t) in trials {
        let last_line = |s: &BTreeMap<u32, (f32, u64)>| s.values().map(|v| v.1).max().unwrap_or(0);
        let robots = t.seconds.values().map(|s| s.len()).max().unwrap_or(0) as u32;
        let mut headings = Vec::with_capacity(t.seconds.len());
        for (expected, (&second, at)) in t.seconds.iter().enumerate() {
            let expected = expected as u32;
            if second != expected {
                return Err(bad(
                    path,
                    last_line(at),
                    "second",
                    format!(
                        "trial {trial} has no second {expected} (it goes on at second {second})"
                    ),
                ));
            }
            if let Some(missing) = (0..robots).find(|r| !at.contains_key(r)) {
                return Err(bad(path, last_line(at), "robot", format!("trial {trial}, second {second} has no robot {missing} (the trial has {robots} robots)")));
            }
            headings.push(at.values().map(|v| v.0).collect());
        }
        if robots < 2 {
            return Err(bad(
                path,
                last_line(t.seconds.values().next().unwrap()),
                "robot",
                format!("trial {trial} has {robots} robot; polarisation needs 2 or more"),
            ));
        }
        sizes.entry(robots).or_default().push((trial, headings));
    }
    Ok(sizes)
}

/// The polarisation of each size's trials, mean ± s.e. at each second;
/// the trials of one size must have the same seconds.
fn size_results(
    path: &Path,
    trials: &BTreeMap<u32, Trial>,
    sizes: BTreeMap<u32, Vec<(u32, Headings)>>,
    tracking_deg: f64,
    threshold: f64,
) -> Result<Vec<SizeResult>> {
    let mut results = vec![];
    for (robots, trials_of_size) in sizes {
        let (first, ref first_headings) = trials_of_size[0];
        for (trial, headings) in &trials_of_size[1..] {
            if headings.len() != first_headings.len() {
                let t = &trials[trial];
                let line = t
                    .seconds
                    .values()
                    .flat_map(|s| s.values().map(|v| v.1))
                    .max()
                    .unwrap_or(0);
                return Err(bad(path, line, "second", format!("trial {trial} has {} seconds, trial {first} of the same {robots} robots has {}", headings.len(), first_headings.len())));
            }
        }
        let series: Vec<Vec<f32>> = trials_of_size
            .iter()
            .map(|(_, headings)| {
                headings
                    .iter()
                    .map(|h: &Vec<f32>| polarisation(&tracked_all(h, tracking_deg)))
                    .collect()
            })
            .collect();
        let points = mean_series(&series, 1.0);
        results.push(SizeResult {
            robots,
            trials: trials_of_size.len() as u32,
            negotiation_s: negotiation_time(&points, threshold),
            series: points,
            fitness: (f64::NAN, f64::NAN),
            reception_rate: f64::NAN,
            final_order: f64::NAN,
            drive: None,
            flock_series: None,
            ordered_s: vec![],
        });
    }
    Ok(results)
}
