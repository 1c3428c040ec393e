//! The trial player's data: one trial of one genotype, frame by frame
//! (headings, who emitted, who heard whom) and, for some robots, step by
//! step (sensors, messages, wheel command and the I + H + O neurons' firing rates).
//!
//! Frame k is the group after step k·stride (frame 0: θ(0), before any
//! step). The bulky arrays travel as base64 of little-endian typed arrays,
//! which the page reads as `Uint16Array` and the like. A group too large
//! for every step within `FRAME_BYTES` is shown every `stride` steps, and
//! the page says so. The trial streams through the evaluator's
//! `record_steps`, which keeps only the frames' steps and the detail
//! robots' records and potentials (`Kept`), so that a group of any size
//! plays; the firing rates shown are those of the backend that ran it.

use base64::engine::general_purpose::STANDARD;
use base64::Engine;
use serde::Serialize;

use crate::error::Result;
use crate::evaluator::{Evaluator, Recording, StepRecord};
use crate::model::genotype::Shape;
use crate::model::metrics::{order, polarisation};
use crate::model::motion;
use crate::model::motion::largest_cluster;
use crate::model::params::SENSING_RANGE;
use crate::model::random::initial_heading;
use crate::model::sigmoid::sigmoid;
use crate::model::{Genotype, Model, TrialKey};

/// About the most bytes of frames (3 per robot and frame, 11 under drive)
/// a page carries.
pub const FRAME_BYTES: usize = 2 << 20;
/// Under drive, the window of the player's travel Φ, seconds.
pub const TRAVEL_WINDOW_S: f64 = 10.0;
/// Groups up to this size keep every robot's every step for the page
/// (30 bytes a step) ...
pub const DETAIL_ALL: usize = 32;
/// ... larger ones this many robots' spread over the indices.
pub const DETAIL_SPREAD: usize = 16;
/// The most earshot entries sent for drawing signals past 32 robots.
const EARSHOT_ENTRIES: usize = 1 << 20;

#[derive(Clone, Debug, Serialize)]
pub struct Player {
    pub title: String,
    pub robots: u32,
    /// The network's neurons, inputs first, as the detail's rows name them.
    pub neurons: Vec<String>,
    pub layout: String,
    /// What a signal carries: "network" (the paper's) or "heading" (SPEC §3, v5).
    pub message: String,
    /// The trial's own model in words, for the caption: its channel,
    /// message and fitness measure (the run's config may differ).
    pub model: String,
    pub seed: u32,
    pub trial: u32,
    pub steps: u32,
    pub dt_s: f64,
    pub body_radius_m: f64,
    /// Steps between frames.
    pub stride: u32,
    pub frames: u32,
    /// F_e of the trial under the run's fitness.
    pub fitness: f32,
    /// x, y of each robot in metres: f32 pairs (the layout's).
    pub positions: String,
    /// Under drive, the centres at each frame, frame-major: f32 pairs
    /// (SPEC §10).
    pub tracks: Option<String>,
    /// Under drive, K, C and Φ at each frame.
    pub drive: Option<DriveSeries>,
    /// θ of each robot at each frame, frame-major: u16, θ·65536/2π.
    pub heading: String,
    /// Per robot and frame, u8: bit 0 emitted at the frame's step, bit 1
    /// sensed a signal, bits 2–4 the message it sent.
    pub flags: String,
    /// Per robot and frame, u32: bit s for each sender s it received from
    /// (N ≤ 32, as the records keep them).
    pub senders: Option<String>,
    /// With proximity sensors (SPEC §11), per robot and frame, u8: bit j
    /// where sensor S(j+1) read a contact (x_j > 0.5) at the frame's step.
    pub contacts: Option<String>,
    /// The sensors' bearings α_1..α_8 from the heading, radians, where the
    /// contacts are drawn.
    pub sensor_bearings_rad: Vec<f32>,
    /// Past 32 robots: each receiver's senders in earshot (u32 offsets,
    /// N + 1 of them, into u32 sender indices), to draw a sensed signal
    /// from the emitters that may have sent it.
    pub earshot: Option<Earshot>,
    /// H_t, P and R at each frame.
    pub spread: Vec<f32>,
    pub polarisation: Vec<f32>,
    pub order: Vec<f32>,
    pub detail: Vec<RobotDetail>,
    /// What the page must say about what it does not show.
    pub notes: Vec<String>,
}

/// What robots that drive do, frame by frame (SPEC §10 "Metrics").
#[derive(Clone, Debug, Serialize)]
pub struct DriveSeries {
    /// K: the share of robots with another within range.
    pub not_alone: Vec<f32>,
    /// C: the largest cluster's share.
    pub cluster: Vec<f32>,
    /// Φ over the last `travel_window_s` (from the start, earlier): the
    /// group's net move as a share of the most it could drive.
    pub travel: Vec<f32>,
    pub travel_window_s: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Earshot {
    pub starts: String,
    pub senders: String,
}

/// One robot at every step t of the trial.
#[derive(Clone, Debug, Serialize)]
pub struct RobotDetail {
    pub robot: u32,
    /// u8: sensor bits S1..S8 of step t.
    pub sensors: String,
    /// u8: the latched message input M1..M3 after step t.
    pub message_in: String,
    /// u8: bit 0 emitted at step t, bits 1–3 the message it would send.
    pub sent: String,
    /// f32: the wheel command c of step t, before motor noise.
    pub command: String,
    /// u8, I + H + O per step: the firing rates of the neurons after step t,
    /// ·255 (inputs σ(y_j), inters σ(y + β), outputs σ(y + β_o)).
    pub rates: String,
}

fn b64<T: bytemuck::NoUninit>(values: &[T]) -> String {
    STANDARD.encode(bytemuck::cast_slice(values))
}

fn quantised_heading(theta: f32) -> u16 {
    ((theta as f64 / std::f64::consts::TAU * 65536.0).round() as u32 % 65536) as u16
}

/// Records trial `key` of `genotype` and makes the player's data.
pub fn player(
    title: &str,
    model: &Model,
    evaluator: &mut dyn Evaluator,
    genotype: &Genotype,
    key: TrialKey,
) -> Result<Player> {
    let n = model.params.robots as usize;
    let steps = model.steps() as usize;
    let mut notes = vec![];
    let drives = model.drives();
    // A frame's bytes a robot: heading 2, flags 1; under drive its centre
    // 8; with proximity its contacts 1.
    let sees = model.params.proximity_m > 0.0 && drives;
    let frame_bytes = 3 + if drives { 8 } else { 0 } + usize::from(sees);
    let stride = (1..=steps)
        .find(|s| (steps / s + 1) * n * frame_bytes <= FRAME_BYTES)
        .unwrap_or(steps);
    let detail_robots = detail_robots(&model.geometry.positions);
    let kept = Kept::record(model, evaluator, genotype, key, stride, &detail_robots)?;
    let frames = kept.frames();
    if stride > 1 {
        notes.push(format!(
            "{n} robots: the player shows one frame every {stride} steps ({frames} frames) to stay near {} MB",
            FRAME_BYTES >> 20
        ));
    }
    let frames_heading = kept.headings(key);
    let heading: Vec<u16> = frames_heading
        .iter()
        .flatten()
        .map(|&t| quantised_heading(t))
        .collect();
    let spread = frames_heading.iter().map(|h| model.spread(h)).collect();
    let polarisation_series = frames_heading.iter().map(|h| polarisation(h)).collect();
    let order_series = frames_heading.iter().map(|h| order(h)).collect();

    let signals = signal_frames(model, &kept, drives, &mut notes);
    let detail = robot_details(model, genotype, &kept, &detail_robots)?;
    if n > DETAIL_ALL {
        notes.push(format!(
            "step-by-step detail is kept for {DETAIL_SPREAD} robots spread over the swarm's area (outlined by a dashed ring)"
        ));
    }
    let positions: Vec<f32> = model
        .geometry
        .positions
        .iter()
        .flat_map(|p| [p.x as f32, p.y as f32])
        .collect();
    let (tracks, drive) = if drives {
        let (tracks, series) = drive_frames(model, &kept);
        (Some(tracks), Some(series))
    } else {
        (None, None)
    };
    Ok(Player {
        title: title.to_owned(),
        robots: n as u32,
        neurons: neuron_names(model.shape),
        layout: format!("{:?}", model.config.arena.layout).to_lowercase(),
        message: format!("{:?}", model.config.channel.message).to_lowercase(),
        model: model_in_words(&model.config),
        seed: key.seed,
        trial: key.trial,
        steps: steps as u32,
        dt_s: model.config.arena.dt_s,
        body_radius_m: model.config.arena.body_radius_m,
        stride: stride as u32,
        frames: frames as u32,
        fitness: kept.fitness,
        positions: b64(&positions),
        tracks,
        drive,
        heading: b64(&heading),
        flags: signals.flags,
        contacts: sees.then(|| contact_frames(&kept)),
        sensor_bearings_rad: model.params.sensor_bearing_rad.to_vec(),
        senders: signals.senders,
        earshot: signals.earshot,
        spread,
        polarisation: polarisation_series,
        order: order_series,
        detail,
        notes,
    })
}

/// What the player keeps of a trial as the evaluator streams it
/// (`record_steps`): all robots' records at each frame's step, and the
/// detail robots' records and potentials at every step.
struct Kept {
    n: usize,
    stride: usize,
    /// Frame k ≥ 1's records (of step k·stride − 1), frame-major.
    at_frames: Vec<StepRecord>,
    /// Step t's records of the detail robots, step-major.
    detail: Vec<StepRecord>,
    /// Step t's potentials of the detail robots (I + H + O each),
    /// step-major.
    potentials: Vec<f32>,
    /// The trial's F_e, as the evaluator scores it.
    fitness: f32,
}

impl Kept {
    /// Counts what it will hold (`memory::check`), then runs the trial.
    fn record(
        model: &Model,
        evaluator: &mut dyn Evaluator,
        genotype: &Genotype,
        key: TrialKey,
        stride: usize,
        detail_robots: &[usize],
    ) -> Result<Kept> {
        let (n, steps) = (model.params.robots as usize, model.steps() as usize);
        let neurons = model.shape.neurons();
        let record = std::mem::size_of::<StepRecord>();
        // A frame's records every stride steps, a detail robot's record
        // and potentials every step.
        let detail_bytes = detail_robots.len() * (record + 4 * neurons);
        let kept = steps / stride * n * record + steps * detail_bytes;
        let per_step = (n * record).div_ceil(stride) + detail_bytes;
        crate::memory::check(
            kept as u64,
            &format!(
                "the player's records ({} frames of {n} robots, {steps} steps of {} with their potentials)",
                steps / stride,
                detail_robots.len()
            ),
            |limit| format!("about {} steps fit", limit / per_step.max(1) as u64),
        )?;
        let mut at_frames = Vec::with_capacity(steps / stride * n);
        let mut detail = Vec::with_capacity(steps * detail_robots.len());
        let mut potentials = Vec::with_capacity(steps * detail_robots.len() * neurons);
        let recording = Recording {
            potentials: true,
            fitness: true,
        };
        let fitness = evaluator.record_steps(genotype, key, recording, &mut |t, step| {
            if (t as usize + 1).is_multiple_of(stride) {
                at_frames.extend_from_slice(step.records);
            }
            for &r in detail_robots {
                detail.push(step.records[r]);
                potentials.extend_from_slice(&step.potentials[r * neurons..(r + 1) * neurons]);
            }
            Ok(())
        })?;
        Ok(Kept {
            n,
            stride,
            at_frames,
            detail,
            potentials,
            fitness: fitness.expect("asked for"),
        })
    }

    /// Frame 0 (before any step) and one a stride.
    fn frames(&self) -> usize {
        self.at_frames.len() / self.n + 1
    }

    /// Frame k ≥ 1's records.
    fn at(&self, k: usize) -> &[StepRecord] {
        &self.at_frames[(k - 1) * self.n..k * self.n]
    }

    /// θ at each frame: θ(0), then each frame's step's.
    fn headings(&self, key: TrialKey) -> Vec<Vec<f32>> {
        let start = (0..self.n as u32)
            .map(|i| initial_heading(key, i))
            .collect();
        let later = (1..self.frames()).map(|k| self.at(k).iter().map(|r| r.heading).collect());
        std::iter::once(start).chain(later).collect()
    }
}

/// Who emitted, sensed and what, at each frame (base64), and who heard
/// whom: the senders where the records name them (below 33 robots), else
/// under spin the earshot lists where they fit.
struct Signals {
    flags: String,
    senders: Option<String>,
    earshot: Option<Earshot>,
}

fn signal_frames(model: &Model, kept: &Kept, drives: bool, notes: &mut Vec<String>) -> Signals {
    let n = model.params.robots as usize;
    let frames = kept.frames();
    // Frame 0 is before any step: nobody has emitted or heard.
    let at = |k: usize, i: usize| (k > 0).then(|| &kept.at(k)[i]);
    let mut f = vec![0u8; frames * n];
    for k in 0..frames {
        for i in 0..n {
            if let Some(r) = at(k, i) {
                let emitted = r.flags & 1;
                let message = if emitted == 1 { (r.flags >> 1) & 7 } else { 0 };
                f[k * n + i] = (emitted | u32::from(r.sensors != 0) << 1 | message << 2) as u8;
            }
        }
    }
    let mut signals = Signals {
        flags: b64(&f),
        senders: None,
        earshot: None,
    };
    if n <= 32 {
        let s: Vec<u32> = (0..frames * n)
            .map(|j| at(j / n, j % n).map_or(0, |r| r.senders))
            .collect();
        signals.senders = Some(b64(&s));
    } else if drives {
        notes.push(format!(
            "{n} robots driving: signals are not drawn (the records name the senders only below 33 robots, and the earshot moves)"
        ));
    } else {
        let g = &model.geometry;
        let entries = g.starts[n] as usize;
        if entries <= EARSHOT_ENTRIES {
            signals.earshot = Some(Earshot {
                starts: b64(&g.starts),
                senders: b64(&g.senders),
            });
            notes.push(format!(
                "{n} robots: a robot that sensed a signal is joined to the emitters in its earshot (the records name the senders only below 33 robots)"
            ));
        } else {
            notes.push(format!(
                "{n} robots: signals are not drawn ({entries} earshot pairs)"
            ));
        }
    }
    signals
}

/// With proximity sensors, each frame's contacts (SPEC §11: x_j > 0.5,
/// as `contacts_per_robot_s` counts them), a byte of sensor bits per
/// robot, base64; frame 0, before any step, has none.
fn contact_frames(kept: &Kept) -> String {
    let n = kept.n;
    let mut c = vec![0u8; kept.frames() * n];
    for k in 1..kept.frames() {
        for (i, r) in kept.at(k).iter().enumerate() {
            c[k * n + i] = (0..8).fold(0, |bits, j| bits | u8::from(r.proximity[j] > 0.5) << j);
        }
    }
    b64(&c)
}

/// Under drive, the frames' centres (base64 f32 pairs, frame-major) and
/// K, C and the windowed Φ at each frame.
fn drive_frames(model: &Model, kept: &Kept) -> (String, DriveSeries) {
    let (n, stride) = (kept.n, kept.stride);
    let mut frames = vec![model.start_centres()];
    for k in 1..kept.frames() {
        frames.push(kept.at(k).iter().map(StepRecord::centre).collect());
    }
    let params = &model.params;
    let window =
        ((TRAVEL_WINDOW_S / (stride as f64 * model.config.arena.dt_s)).round() as usize).max(1);
    let travel = (0..frames.len())
        .map(|k| {
            let from = k.saturating_sub(window);
            let most = n as f64 * params.step_m as f64 * ((k - from) * stride) as f64;
            let (dx, dy) = frames[from]
                .iter()
                .zip(&frames[k])
                .fold((0.0, 0.0), |(x, y), (a, b)| {
                    (x + (b.x - a.x) as f64, y + (b.y - a.y) as f64)
                });
            if most > 0.0 {
                (dx.hypot(dy) / most).min(1.0) as f32
            } else {
                0.0
            }
        })
        .collect();
    let series = DriveSeries {
        not_alone: frames
            .iter()
            .map(|f| motion::not_alone(params, f))
            .collect(),
        cluster: frames.iter().map(|f| largest_cluster(params, f)).collect(),
        travel,
        travel_window_s: window as f64 * stride as f64 * model.config.arena.dt_s,
    };
    let flat: Vec<f32> = frames.iter().flatten().flat_map(|p| [p.x, p.y]).collect();
    (b64(&flat), series)
}

/// "slotted medium, network messages, F_e from 1 − H_t/π (max over pairs)".
fn model_in_words(config: &crate::Config) -> String {
    use crate::config::{FitnessMeasure, FitnessPairs, Medium, Message};
    let c = &config.channel;
    let medium = match c.medium {
        Medium::Ideal => "ideal",
        Medium::HalfDuplex => "half-duplex",
        Medium::Slotted => "slotted",
    };
    let message = match c.message {
        Message::Network => "network messages".to_owned(),
        Message::Heading => format!("heading messages (±{}° compass noise)", c.heading_noise),
    };
    let measure = match config.fitness.measure {
        FitnessMeasure::Order => "R".to_owned(),
        FitnessMeasure::Flock => "Φ × mean K".to_owned(),
        FitnessMeasure::FlockCluster => "Φ × mean C".to_owned(),
        FitnessMeasure::Spread => format!(
            "1 − H_t/π ({} over pairs)",
            match config.fitness.pairs {
                FitnessPairs::Max => "max",
                FitnessPairs::Mean => "mean",
                FitnessPairs::Earshot => "max in earshot",
            }
        ),
    };
    let motion = match config.arena.motion {
        crate::config::Motion::Spin => String::new(),
        crate::config::Motion::Drive => {
            format!(", driving at {} of full speed", config.arena.forward_speed)
        }
    };
    // SPEC §11's options, where set.
    let mut senses = String::new();
    if c.sensing == crate::config::Sensing::Range {
        senses += ", range sensing";
    }
    if config.sensors.proximity() {
        senses += &format!(", proximity sensors to {} m", config.sensors.proximity_m);
    }
    let shape = crate::model::genotype::Shape::of(config);
    if shape.inters != crate::model::genotype::Shape::PAPER.inters {
        senses += &format!(", {} inter-neurons", shape.inters);
    }
    if config.controller.speed_output {
        senses += ", a speed output";
    }
    format!("{medium} medium, {message}{senses}, F_e from {measure}{motion}")
}

/// The detail robots, ascending: all up to `DETAIL_ALL`, else up to
/// `DETAIL_SPREAD` spread over the swarm's area: the layout's bounding box
/// cut into a √K × √K grid of cells and, for each cell, the robot nearest
/// its centre (interior and edges alike; a robot nearest two centres
/// counts once).
pub fn detail_robots(positions: &[glam::DVec2]) -> Vec<usize> {
    let n = positions.len();
    if n <= DETAIL_ALL {
        return (0..n).collect();
    }
    let side = (DETAIL_SPREAD as f64).sqrt().round() as usize;
    let low = positions.iter().fold(glam::DVec2::MAX, |a, &p| a.min(p));
    let high = positions.iter().fold(glam::DVec2::MIN, |a, &p| a.max(p));
    let cell = (high - low) / side as f64;
    let mut robots: Vec<usize> = (0..side * side)
        .map(|c| {
            let centre =
                low + cell * glam::DVec2::new((c % side) as f64 + 0.5, (c / side) as f64 + 0.5);
            (0..n)
                .min_by(|&a, &b| {
                    let (da, db) = (
                        positions[a].distance_squared(centre),
                        positions[b].distance_squared(centre),
                    );
                    da.total_cmp(&db)
                })
                .expect("n > DETAIL_ALL robots")
        })
        .collect();
    robots.sort_unstable();
    robots.dedup();
    robots
}

/// The names of a network's neurons, 1-based as SPEC §4 numbers them:
/// S1..S8, M1..M3, P1..P8, the inters, then the outputs by role.
fn neuron_names(shape: Shape) -> Vec<String> {
    let mut names: Vec<String> = (1..=8).map(|j| format!("S{j}")).collect();
    names.extend((1..=3).map(|j| format!("M{j}")));
    names.extend((1..=shape.inputs - 11).map(|j| format!("P{j}")));
    let first = shape.inputs + 1;
    names.extend((first..first + shape.inters).map(|i| format!("I{i}")));
    let roles = ["motor", "emit", "m1", "m2", "m3", "speed"];
    let first = first + shape.inters;
    names.extend((0..shape.outputs).map(|k| format!("O{} {}", first + k, roles[k])));
    names
}

/// Each detail robot's firing rates from its recorded inputs and
/// potentials (SPEC §4, §11: a robot's network sees only its sensor bits or
/// levels, its latched message and its proximity readings).
fn robot_details(
    model: &Model,
    genotype: &Genotype,
    kept: &Kept,
    robots: &[usize],
) -> Result<Vec<RobotDetail>> {
    let d = robots.len();
    let steps = model.steps() as usize;
    let shape = model.shape;
    let graded = model.params.sensing == SENSING_RANGE;
    let neurons = shape.neurons();
    let net = model.decode(genotype)?;
    let details = robots.iter().enumerate().map(|(at, &robot)| {
        let record = |t: usize| &kept.detail[t * d + at];
        let mut rates = vec![0u8; steps * neurons];
        for (t, row) in rates.chunks_mut(neurons).enumerate() {
            let rec = record(t);
            let y = &kept.potentials[(t * d + at) * neurons..(t * d + at + 1) * neurons];
            let sensed = rec.sensors | ((rec.flags >> 4) & 7) << 8;
            for (j, r) in row.iter_mut().take(shape.inputs).enumerate() {
                // A level (I_S under range, P1..P8) fires at σ(g·x), a bit
                // at σ(g) or σ(0) (SPEC §4, §11); an integrating input at σ(y).
                let level = match j {
                    0..8 if graded => Some(rec.strength[j]),
                    0..11 => None,
                    _ => Some(rec.proximity[j - 11]),
                };
                *r = quantised_rate(if model.params.input_rate != 0.0 {
                    sigmoid(y[j])
                } else if let Some(x) = level {
                    sigmoid(net.gain * x)
                } else if (sensed >> j) & 1 == 1 {
                    net.input_on
                } else {
                    0.5
                });
            }
            let inters = shape.inputs..shape.inputs + shape.inters;
            for (i, j) in inters.enumerate() {
                row[j] = quantised_rate(sigmoid(y[j] + net.inter_bias[i]));
            }
            for j in shape.inputs + shape.inters..neurons {
                row[j] = quantised_rate(sigmoid(y[j] + net.output_bias));
            }
        }
        let column = |f: &dyn Fn(&StepRecord) -> u8| -> Vec<u8> {
            (0..steps).map(|t| f(record(t))).collect()
        };
        let command: Vec<f32> = (0..steps).map(|t| record(t).command).collect();
        RobotDetail {
            robot: robot as u32,
            sensors: b64(&column(&|r| r.sensors as u8)),
            message_in: b64(&column(&|r| ((r.flags >> 4) & 7) as u8)),
            sent: b64(&column(&|r| (r.flags & 0xF) as u8)),
            command: b64(&command),
            rates: b64(&rates),
        }
    });
    Ok(details.collect())
}

fn quantised_rate(rate: f32) -> u8 {
    (rate * 255.0).round().clamp(0.0, 255.0) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headings_quantise_within_zero_two_pi() {
        assert_eq!(quantised_heading(0.0), 0);
        assert_eq!(quantised_heading(std::f32::consts::PI), 32768);
        assert_eq!(quantised_heading(std::f32::consts::TAU - 1e-7), 0);
    }

    #[test]
    fn detail_robots_spread_over_the_swarms_area() {
        // At N = 256 on a 16 × 16 grid: one robot per quarter of each
        // axis, interior included, not a column of indices.
        let grid = |n: u32| {
            let mut config = crate::Config::default();
            config.arena.layout = crate::config::Layout::Grid;
            config.arena.robots = n;
            crate::Model::new(config).unwrap().geometry.positions
        };
        assert_eq!(detail_robots(&grid(4)), vec![0, 1, 2, 3]);
        let positions = grid(256);
        let picked = detail_robots(&positions);
        assert_eq!(picked.len(), DETAIL_SPREAD);
        let columns: std::collections::BTreeSet<i64> = picked
            .iter()
            .map(|&r| (positions[r].x * 1000.0).round() as i64)
            .collect();
        let rows: std::collections::BTreeSet<i64> = picked
            .iter()
            .map(|&r| (positions[r].y * 1000.0).round() as i64)
            .collect();
        assert_eq!((columns.len(), rows.len()), (4, 4), "{picked:?}");
    }
}
