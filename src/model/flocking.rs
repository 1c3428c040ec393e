//! SPEC §10 "Metrics under drive", for analysis: what a trial of robots
//! that drive leaves besides its fitness. K and the largest cluster C at
//! every sample, the travel Φ and the centroid's speed over the second
//! half, and the blocked moves per robot-second; when a trial first
//! flocks, and a swarm's diameter in communication hops.

use super::motion::{self, largest_cluster, Cells, Point};
use super::record::{StepRecord, BLOCKED};
use super::{Model, Params};

/// A drive trial's positions as an experiment reads them, step by step.
#[derive(Clone, Debug, PartialEq)]
pub struct Travel {
    params: Params,
    dt_s: f64,
    steps: u32,
    every: u32,
    /// K at p(0), p(k), p(2k), … (the heading samples' instants), and p(T).
    pub not_alone: Vec<f32>,
    /// C at the same instants.
    pub cluster: Vec<f32>,
    /// The centroid (mean centre, in f64) at the same instants.
    pub centroid: Vec<[f64; 2]>,
    /// p(T/2) and the latest centres, p(T) at the end.
    pub half: Vec<Point>,
    pub last: Vec<Point>,
    /// Blocked moves over the trial so far.
    pub blocked: u64,
    /// Contacts so far (SPEC §11): (robot, sensor, step) with x_j > 0.5.
    pub contacts: u64,
}

impl Travel {
    /// At p(0), the layout's centres, sampled every `every` steps.
    pub fn start(model: &Model, every: u32) -> Travel {
        let mut travel = Travel {
            params: model.params,
            dt_s: model.config.arena.dt_s,
            steps: model.steps(),
            every,
            not_alone: vec![],
            cluster: vec![],
            centroid: vec![],
            half: vec![],
            last: model.start_centres(),
            blocked: 0,
            contacts: 0,
        };
        travel.sample();
        travel
    }

    fn sample(&mut self) {
        self.not_alone
            .push(motion::not_alone(&self.params, &self.last));
        self.cluster.push(largest_cluster(&self.params, &self.last));
        let (x, y) = self
            .last
            .iter()
            .fold((0.0, 0.0), |(x, y), p| (x + p.x as f64, y + p.y as f64));
        let n = self.last.len() as f64;
        self.centroid.push([x / n, y / n]);
    }

    /// The step at which sample `i` was taken: i · every, and T for the
    /// last sample when T is not a multiple of `every`.
    pub fn sample_step(&self, i: usize) -> u32 {
        (i as u32 * self.every).min(self.steps)
    }

    /// Φ between samples `from` and `to` (`to` > `from`): the centroid's
    /// displacement over the most a robot could drive in those steps, in
    /// f64 (SPEC §10's Φ over any window; 0 when V = 0).
    pub fn travel_between(&self, from: usize, to: usize) -> f64 {
        let steps = (self.sample_step(to) - self.sample_step(from)) as f64;
        let most = self.params.step_m as f64 * steps;
        if most == 0.0 {
            return 0.0;
        }
        let ([x0, y0], [x1, y1]) = (self.centroid[from], self.centroid[to]);
        ((x1 - x0).hypot(y1 - y0) / most).min(1.0)
    }

    /// Step t's records (p(t + 1) and whether each move was blocked).
    pub fn add(&mut self, t: u32, step: &[StepRecord]) {
        self.last.clear();
        self.last.extend(step.iter().map(StepRecord::centre));
        self.blocked += step.iter().filter(|r| r.flags & BLOCKED != 0).count() as u64;
        self.contacts += step
            .iter()
            .map(|r| r.proximity.iter().filter(|&&x| x > 0.5).count() as u64)
            .sum::<u64>();
        if t + 1 == self.steps / 2 {
            self.half = self.last.clone();
        }
        if (t + 1).is_multiple_of(self.every) || t + 1 == self.steps {
            self.sample();
        }
    }

    /// Φ of the trial (SPEC §10), once it has ended.
    pub fn travel(&self) -> f32 {
        motion::travel(&self.params, self.steps, &self.half, &self.last)
    }

    /// The centroid's mean speed over the second half, m/s:
    /// |(DX, DY)| / (N · (T/2) · dt) in f64.
    pub fn centroid_speed_m_s(&self) -> f64 {
        let (dx, dy) = self
            .half
            .iter()
            .zip(&self.last)
            .fold((0.0, 0.0), |(x, y), (h, e)| {
                (x + (e.x - h.x) as f64, y + (e.y - h.y) as f64)
            });
        let time = self.last.len() as f64 * (self.steps / 2) as f64 * self.dt_s;
        dx.hypot(dy) / time
    }

    /// Blocked moves per robot-second over the steps so far.
    pub fn blocked_per_robot_s(&self, steps_run: u32) -> f64 {
        self.blocked as f64 / self.robot_s(steps_run)
    }

    /// Proximity contacts per robot-second over the steps so far (SPEC §11).
    pub fn contacts_per_robot_s(&self, steps_run: u32) -> f64 {
        self.contacts as f64 / self.robot_s(steps_run)
    }

    fn robot_s(&self, steps_run: u32) -> f64 {
        self.last.len() as f64 * steps_run as f64 * self.dt_s
    }
}

/// When a trial is ordered (issue 39, "time to order"): R ≥ this, and
/// under drive C ≥ this and Φ over the next [`ORDER_WINDOW_S`] ≥ this.
pub const ORDERED: f64 = 0.9;
/// The window after an ordered sample over which a flock must travel.
pub const ORDER_WINDOW_S: f64 = 100.0;

/// The first sample index at which a trial is ordered: R ≥ [`ORDERED`]
/// (`order`, one per heading sample), and under drive (`travel`) also
/// C ≥ [`ORDERED`] there and Φ from it to the sample `ORDER_WINDOW_S`
/// later ≥ [`ORDERED`], that sample within the trial. `None` if never.
pub fn first_ordered(
    order: &[f64],
    travel: Option<&Travel>,
    seconds_per_sample: f64,
) -> Option<usize> {
    let window = (ORDER_WINDOW_S / seconds_per_sample).round() as usize;
    (0..order.len()).find(|&i| {
        order[i] >= ORDERED
            && travel.is_none_or(|t| {
                i + window < t.centroid.len()
                    && t.cluster[i] as f64 >= ORDERED
                    && t.travel_between(i, i + window) >= ORDERED
            })
    })
}

/// The swarm's diameter in communication hops: the longest shortest path
/// of the graph "centres within range_m" (the Rg2 test of K), by a double
/// sweep (a breadth-first search from robot 0, then one from the robot
/// farthest from it), which is exact on trees and a lower bound within a
/// hop or two on the layouts' convex swarms. Robots out of reach of robot
/// 0 are left out.
pub fn hop_diameter(params: &Params, centres: &[Point]) -> u32 {
    if centres.is_empty() {
        return 0;
    }
    let mut cells = Cells::new(params);
    cells.fill(centres);
    let sweep = |from: usize| -> (usize, u32) {
        let mut hops = vec![u32::MAX; centres.len()];
        let mut queue = std::collections::VecDeque::from([from]);
        hops[from] = 0;
        let mut last = (from, 0);
        while let Some(i) = queue.pop_front() {
            last = (i, hops[i]);
            for j in cells.around(centres[i]) {
                let j = j as usize;
                if hops[j] == u32::MAX
                    && motion::distance2(centres[i], centres[j]) < params.range2_m2
                {
                    hops[j] = hops[i] + 1;
                    queue.push_back(j);
                }
            }
        }
        last
    };
    let (far, _) = sweep(0);
    sweep(far).1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> Params {
        let mut config = crate::config::Config::default();
        config.arena.robots = 6;
        Params::new(&config)
    }

    #[test]
    fn the_largest_cluster_is_a_chain_within_range() {
        let p = params();
        let at = |x: f32| Point { x, y: 0.0 };
        // 0–1–2 a chain 20 cm apart (range 25 cm); 3–4 a pair far off; 5 alone.
        let centres = [at(0.0), at(0.2), at(0.4), at(5.0), at(5.2), at(9.0)];
        assert_eq!(largest_cluster(&p, &centres), 0.5);
        assert_eq!(largest_cluster(&p, &centres[3..5]), 1.0);
        assert_eq!(largest_cluster(&p, &[at(0.0), at(0.3)]), 0.5);
    }

    #[test]
    fn a_line_20_cm_apart_is_one_hop_per_robot() {
        let p = params();
        let line: Vec<Point> = (0..6)
            .map(|i| Point {
                x: 0.2 * i as f32,
                y: 0.0,
            })
            .collect();
        assert_eq!(hop_diameter(&p, &line), 5);
        // 10 cm apart: the robot two along is in range (25 cm), so 0.5 m
        // takes 3 hops.
        let dense: Vec<Point> = (0..6)
            .map(|i| Point {
                x: 0.1 * i as f32,
                y: 0.0,
            })
            .collect();
        assert_eq!(hop_diameter(&p, &dense), 3);
        assert_eq!(hop_diameter(&p, &dense[..1]), 0);
    }

    /// A trial of robots that drive straight east at `speed_share` of V a
    /// step, all together: Φ over any window is that share.
    fn straight(speed_share: f32, samples: usize) -> Travel {
        let mut config = crate::config::Config::default();
        config.arena.robots = 2;
        config.arena.motion = crate::config::Motion::Drive;
        config.arena.steps = 5 * (samples as u32 - 1);
        let model = Model::new(config).unwrap();
        let mut travel = Travel::start(&model, 5);
        let step = model.params.step_m as f64 * speed_share as f64 * 5.0;
        travel.centroid = (0..samples).map(|i| [i as f64 * step, 0.0]).collect();
        travel.cluster = vec![1.0; samples];
        travel
    }

    #[test]
    fn a_trial_is_ordered_where_r_and_c_are_high_and_the_next_window_travels() {
        // 1 s a sample: the window is 100 samples.
        let travel = straight(0.95, 301);
        let mut order = vec![0.5; 301];
        order[40..].fill(0.95);
        assert_eq!(first_ordered(&order, Some(&travel), 1.0), Some(40));
        // Without a whole window after it, an ordered sample does not count.
        order[..250].fill(0.5);
        assert_eq!(first_ordered(&order, Some(&travel), 1.0), None);
        // Under spin R alone.
        assert_eq!(first_ordered(&order, None, 1.0), Some(250));
        // A flock too slow, or split, is not ordered.
        order.fill(0.95);
        assert_eq!(first_ordered(&order, Some(&straight(0.85, 301)), 1.0), None);
        let mut split = straight(0.95, 301);
        split.cluster[..10].fill(0.5);
        assert_eq!(first_ordered(&order, Some(&split), 1.0), Some(10));
    }
}
