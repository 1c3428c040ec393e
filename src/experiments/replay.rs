//! One trial as an animated SVG that a browser plays: robots as discs
//! with a heading mark, emitters highlighted, received signals drawn from
//! sender to receiver, time and polarisation shown; robots that drive
//! (SPEC §10) move, over their whole paths (`<polyline class="trajectory">`).
//!
//! Frame k shows the group after step k·every (and frame 0 before any
//! step, from θ(0) only). Each frame is a `<g class="frame">` hidden until
//! an `<animate>` of its visibility shows it for its slot of the timeline;
//! it holds one
//! `<g class="robot">` per robot (with `data-robot` and `data-heading`,
//! θ in radians) and one `<line class="signal">` per received signal.

use svg::node::element::{Animate, Circle, Group, Line, Rectangle, Text};
use svg::Document;

use crate::experiments::trace::{Trace, TraceRow};
use crate::model::random::initial_heading;
use crate::model::{Model, TrialKey};

pub struct Replay {
    /// Steps per frame.
    pub every: u32,
    /// Simulated seconds per second of playback.
    pub speed: f64,
}

const PIXELS_PER_M: f64 = 2500.0;
/// Robots that drive cover more ground: the scale shrinks to keep the
/// picture within this many pixels a side.
const MAX_PIXELS: f64 = 1600.0;
const MARGIN_M: f64 = 0.06;

/// World metres (y up) to screen pixels (y down), below a 40 px banner.
struct Screen {
    min_x: f64,
    max_y: f64,
    pixels_per_m: f64,
    width: f64,
    height: f64,
}

impl Screen {
    /// Holds every point of `positions`, at `PIXELS_PER_M` or (`fit`)
    /// within `MAX_PIXELS`.
    fn of(positions: &[glam::DVec2], fit: bool) -> Screen {
        let (min_x, max_x) = extent(positions.iter().map(|p| p.x));
        let (min_y, max_y) = extent(positions.iter().map(|p| p.y));
        let (w, h) = (
            max_x - min_x + 2.0 * MARGIN_M,
            max_y - min_y + 2.0 * MARGIN_M,
        );
        let pixels_per_m = if fit {
            PIXELS_PER_M.min(MAX_PIXELS / w.max(h))
        } else {
            PIXELS_PER_M
        };
        Screen {
            min_x,
            max_y,
            pixels_per_m,
            width: w * pixels_per_m,
            height: h * pixels_per_m + 40.0,
        }
    }

    fn at(&self, p: glam::DVec2) -> (f64, f64) {
        (
            (p.x - self.min_x + MARGIN_M) * self.pixels_per_m,
            40.0 + (self.max_y - p.y + MARGIN_M) * self.pixels_per_m,
        )
    }
}

/// The robots' centres at each frame: the layout's, or under drive
/// (SPEC §10) where the trace puts them after step frame·every − 1.
fn frame_centres(
    model: &Model,
    trace: &Trace,
    every: usize,
    frames: usize,
) -> Vec<Vec<glam::DVec2>> {
    let n = model.params.robots as usize;
    let layout = &model.geometry.positions;
    (0..frames)
        .map(|frame| {
            if frame == 0 || !model.drives() {
                return layout.clone();
            }
            trace.rows[(frame * every - 1) * n..][..n]
                .iter()
                .zip(layout)
                .map(|(r, &p)| match (r.x, r.y) {
                    (Some(x), Some(y)) => glam::DVec2::new(x as f64, y as f64),
                    _ => p,
                })
                .collect()
        })
        .collect()
}

/// The animated SVG of `trace` (a trial of `key` on `model`).
pub fn replay_svg(model: &Model, key: TrialKey, trace: &Trace, replay: &Replay) -> String {
    let n = model.params.robots as usize;
    let steps = model.steps() as usize;
    let every = replay.every.max(1) as usize;
    let frame_s = every as f64 * model.config.arena.dt_s / replay.speed;
    let frames = steps / every + 1;
    let centres = frame_centres(model, trace, every, frames);
    let screen = Screen::of(&centres.concat(), model.drives());
    let radius = model.config.arena.body_radius_m * screen.pixels_per_m;
    let positions = &centres[0];

    let mut doc = Document::new()
        .set("width", screen.width.round())
        .set("height", screen.height.round())
        .set(
            "viewBox",
            (0, 0, screen.width.round(), screen.height.round()),
        )
        .set("data-frames", frames)
        .set("data-robots", n)
        .add(
            Rectangle::new()
                .set("width", "100%")
                .set("height", "100%")
                .set("fill", "white"),
        );
    // Under drive each robot's whole path, under the frames.
    if model.drives() {
        for i in 0..n {
            doc = doc.add(trajectory(&screen, &centres, i));
        }
    }
    for (i, &p) in positions.iter().enumerate() {
        let (x, y) = screen.at(p);
        doc = doc.add(
            Text::new(format!("{}", i + 1))
                .set("x", x)
                .set("y", y + radius + 14.0)
                .set("text-anchor", "middle")
                .set("font-family", "sans-serif")
                .set("font-size", 12),
        );
    }
    let shown = Frames {
        screen: &screen,
        key,
        trace,
        every,
        frame_s,
        frames,
        radius,
    };
    for (frame, here) in centres.iter().enumerate() {
        doc = doc.add(shown.frame(model, frame, here));
    }
    doc.to_string()
}

/// What every frame of a replay reads.
struct Frames<'a> {
    screen: &'a Screen,
    key: TrialKey,
    trace: &'a Trace,
    /// Steps a frame.
    every: usize,
    /// Seconds a frame shows.
    frame_s: f64,
    frames: usize,
    /// A robot's radius on the screen.
    radius: f64,
}

impl Frames<'_> {
    /// Frame `frame`, the robots at `here`: hidden but while its time
    /// shows, with its clock and polarisation, the signals, the robots.
    fn frame(&self, model: &Model, frame: usize, here: &[glam::DVec2]) -> Group {
        let n = model.params.robots as usize;
        // θ(0) for frame 0, else the rows of step frame·every − 1 (θ after it).
        let (headings, rows): (Vec<f64>, Option<&[TraceRow]>) = if frame == 0 {
            (
                (0..n as u32)
                    .map(|i| initial_heading(self.key, i) as f64)
                    .collect(),
                None,
            )
        } else {
            let step = &self.trace.rows[(frame * self.every - 1) * n..][..n];
            (step.iter().map(|r| r.heading as f64).collect(), Some(step))
        };
        let time_s = (frame * self.every) as f64 * model.config.arena.dt_s;
        let polarisation = crate::model::metrics::polarisation(
            &headings.iter().map(|&h| h as f32).collect::<Vec<_>>(),
        );
        // A one-value animation holds that value for its whole duration.
        let mut show = Animate::new()
            .set("attributeName", "visibility")
            .set("values", "visible")
            .set("begin", format!("{:.3}s", frame as f64 * self.frame_s))
            .set("dur", format!("{:.3}s", self.frame_s));
        if frame + 1 == self.frames {
            show = show.set("fill", "freeze");
        }
        let mut group = Group::new()
            .set("class", "frame")
            .set("data-step", frame * self.every)
            .set("visibility", "hidden")
            .add(show)
            .add(
                Text::new(format!("t = {time_s:.1} s    P = {polarisation:.2} rad"))
                    .set("x", 10)
                    .set("y", 26)
                    .set("font-family", "sans-serif")
                    .set("font-size", 16),
            );
        for line in rows
            .into_iter()
            .flat_map(|rows| signals(self.screen, here, rows))
        {
            group = group.add(line);
        }
        for (i, &heading) in headings.iter().enumerate() {
            let emitting = rows.is_some_and(|rows| rows[i].emitted == 1);
            group = group.add(robot(
                self.screen.at(here[i]),
                self.radius,
                i,
                heading,
                emitting,
            ));
        }
        group
    }
}

/// Robot `i`'s path over every frame's centre.
fn trajectory(
    screen: &Screen,
    centres: &[Vec<glam::DVec2>],
    i: usize,
) -> svg::node::element::Polyline {
    let points: Vec<String> = centres
        .iter()
        .map(|frame| {
            let (x, y) = screen.at(frame[i]);
            format!("{x:.1},{y:.1}")
        })
        .collect();
    svg::node::element::Polyline::new()
        .set("class", "trajectory")
        .set("data-robot", i)
        .set("points", points.join(" "))
        .set("fill", "none")
        .set("stroke", "#9ab")
        .set("stroke-width", 1.5)
}

/// One line from sender to receiver per signal received at a step
/// (senders s < 32, as the records keep them).
fn signals(screen: &Screen, positions: &[glam::DVec2], rows: &[TraceRow]) -> Vec<Line> {
    let mut lines = vec![];
    for (r, row) in rows.iter().enumerate() {
        for s in (0..rows.len().min(32)).filter(|&s| row.senders >> s & 1 == 1) {
            let (x0, y0) = screen.at(positions[s]);
            let (x1, y1) = screen.at(positions[r]);
            lines.push(
                Line::new()
                    .set("class", "signal")
                    .set("data-from", s)
                    .set("data-to", r)
                    .set("x1", x0)
                    .set("y1", y0)
                    .set("x2", x1)
                    .set("y2", y1)
                    .set("stroke", "#d62728")
                    .set("stroke-width", 2)
                    .set("stroke-dasharray", "6 4"),
            );
        }
    }
    lines
}

/// Robot `i` at screen point (x, y), `radius` pixels: a disc, filled
/// while it emits, and a mark from its centre along `heading`.
fn robot((x, y): (f64, f64), radius: f64, i: usize, heading: f64, emitting: bool) -> Group {
    let tip = (x + radius * heading.cos(), y - radius * heading.sin());
    Group::new()
        .set("class", "robot")
        .set("data-robot", i)
        .set("data-heading", format!("{}", heading as f32))
        .set("data-emitting", emitting as u8)
        .add(
            Circle::new()
                .set("cx", x)
                .set("cy", y)
                .set("r", radius)
                .set("fill", if emitting { "#ffb000" } else { "#dddddd" })
                .set("stroke", "black")
                .set("stroke-width", 2),
        )
        .add(
            Line::new()
                .set("x1", x)
                .set("y1", y)
                .set("x2", tip.0)
                .set("y2", tip.1)
                .set("stroke", "black")
                .set("stroke-width", 4),
        )
}

fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    })
}
