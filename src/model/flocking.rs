//! SPEC §10 "Metrics under drive", for analysis: what a trial of robots
//! that drive leaves besides its fitness. K and the largest cluster C at
//! every sample, the travel Φ and the centroid's speed over the second
//! half, and the blocked moves per robot-second.

use super::motion::{self, Cells, Point};
use super::{Model, Params};
use crate::evaluator::{StepRecord, BLOCKED};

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
    /// p(T/2) and the latest centres, p(T) at the end.
    pub half: Vec<Point>,
    pub last: Vec<Point>,
    /// Blocked moves over the trial so far.
    pub blocked: u64,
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
            half: vec![],
            last: model.start_centres(),
            blocked: 0,
        };
        travel.sample();
        travel
    }

    fn sample(&mut self) {
        self.not_alone
            .push(motion::not_alone(&self.params, &self.last));
        self.cluster.push(largest_cluster(&self.params, &self.last));
    }

    /// Step t's records (p(t + 1) and whether each move was blocked).
    pub fn add(&mut self, t: u32, step: &[StepRecord]) {
        self.last.clear();
        self.last.extend(step.iter().map(StepRecord::centre));
        self.blocked += step.iter().filter(|r| r.flags & BLOCKED != 0).count() as u64;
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
        let robot_s = self.last.len() as f64 * steps_run as f64 * self.dt_s;
        self.blocked as f64 / robot_s
    }
}

/// C: the share of robots in the largest connected component of the graph
/// "centres within range_m" (the Rg2 test of K), by union–find over the
/// neighbour cells.
pub fn largest_cluster(params: &Params, centres: &[Point]) -> f32 {
    let n = centres.len();
    if n == 0 {
        return 0.0;
    }
    let mut cells = Cells::new(params);
    cells.fill(centres);
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            let up = parent[parent[i as usize] as usize];
            parent[i as usize] = up;
            i = up;
        }
        i
    }
    for (i, &p) in centres.iter().enumerate() {
        for j in cells.around(p) {
            if (j as usize) > i && motion::distance2(p, centres[j as usize]) < params.range2_m2 {
                let (a, b) = (root(&mut parent, i as u32), root(&mut parent, j));
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut sizes = vec![0u32; n];
    for i in 0..n as u32 {
        sizes[root(&mut parent, i) as usize] += 1;
    }
    *sizes.iter().max().expect("n > 0") as f32 / n as f32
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
}
