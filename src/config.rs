//! Every parameter of the model (SPEC §1–7) and of its GA (§8), with the spec's defaults.
//!
//! A config file is TOML with the sections below; any key may be left out.
//! Unknown keys and out-of-range values are errors that name the key.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

mod flags;
pub use flags::{Flag, FlagValue, FLAGS};

/// Most robots a group may have: robot indices are packed into 16 bits of the
/// pcg4d counter (SPEC §6), and 0xFFFF marks a robot draw.
pub const MAX_ROBOTS: u32 = 65534;

/// One value set on top of a config file: by a command's flag, a study
/// condition's override or a keyword of the Python module. A refusal
/// names the flag where one set it, else the key.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The dotted config key (`arena.steps`).
    pub key: String,
    pub value: toml::Value,
    /// The flag that set it, without its dashes (`steps`).
    pub flag: Option<&'static str>,
}

impl Setting {
    /// An override of the dotted `key`.
    pub fn new(key: &str, value: impl Into<toml::Value>) -> Setting {
        Setting {
            key: key.to_owned(),
            value: value.into(),
            flag: None,
        }
    }

    /// `key` set by `--flag`.
    pub fn flag(flag: &'static str, key: &str, value: impl Into<toml::Value>) -> Setting {
        Setting {
            flag: Some(flag),
            ..Setting::new(key, value)
        }
    }

    /// An error naming the key (and the flag that set it).
    fn refusal(&self, message: &str) -> Error {
        let message = match self.flag {
            Some(flag) => format!("{message} (set by --{flag})"),
            None => message.to_owned(),
        };
        Error::config(&self.key, message)
    }

    /// Writes the value into a config's table; the key must name a value
    /// (or an option left out of the config, such as
    /// `controller.input_tau_s`; if it is no key at all, deserialising says so).
    fn apply(&self, table: &mut toml::Table) -> Result<()> {
        let mut parts = self.key.split('.').peekable();
        let mut at = table;
        loop {
            let part = parts.next().expect("split yields at least one part");
            if parts.peek().is_none() && !at.contains_key(part) {
                at.insert(part.to_owned(), self.value.clone());
                return Ok(());
            }
            let Some(slot) = at.get_mut(part) else {
                return Err(self.refusal("names no config key"));
            };
            if parts.peek().is_none() {
                if slot.is_table() {
                    return Err(self.refusal("names a section, not a value"));
                }
                *slot = self.value.clone();
                return Ok(());
            }
            match slot {
                toml::Value::Table(t) => at = t,
                _ => return Err(self.refusal("names no config key")),
            }
        }
    }
}

/// The value at a dotted key of a config's table.
fn lookup<'t>(table: &'t toml::Table, key: &str) -> Option<&'t toml::Value> {
    let (section, rest) = key.split_once('.').unwrap_or((key, ""));
    let value = table.get(section)?;
    match (rest, value) {
        ("", v) => Some(v),
        (rest, toml::Value::Table(t)) => lookup(t, rest),
        _ => None,
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub arena: Arena,
    pub channel: Channel,
    pub sensors: Sensors,
    pub controller: Controller,
    pub fitness: Fitness,
    pub ga: Ga,
}

/// SPEC §1: arena, robots and time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Arena {
    /// Robots per group N.
    pub robots: u32,
    pub layout: Layout,
    pub body_radius_m: f64,
    /// Neighbour spacing s.
    pub spacing_m: f64,
    /// Wheel axle L.
    pub axle_m: f64,
    pub max_wheel_speed_m_s: f64,
    /// Control step dt.
    pub dt_s: f64,
    /// Trial length T in control steps (even).
    pub steps: u32,
    /// The seed of the `disc` layout's placement (SPEC §1); unused by the others.
    pub layout_seed: u32,
    /// Whether robots turn on the spot (`spin`, the paper's) or drive
    /// forward while they steer (`drive`, SPEC §10).
    pub motion: Motion,
    /// Under `drive`, the forward speed f as a fraction of
    /// `max_wheel_speed_m_s`, in [0, 1) (SPEC §10).
    pub forward_speed: f64,
}

/// SPEC §10: how robots move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Motion {
    /// Robots turn on the spot; positions are fixed (SPEC §1–9).
    Spin,
    /// Robots drive forward at `forward_speed` while the network steers.
    Drive,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    Ring,
    Grid,
    Line,
    /// A swarm spread over a disc of radius s·√N, placed at random from
    /// `arena.layout_seed` (SPEC §1).
    Disc,
}

/// The name a config file and the flags give a value (`drive`, `grid`).
pub fn value_name(value: &impl clap::ValueEnum) -> String {
    value
        .to_possible_value()
        .map(|v| v.get_name().to_owned())
        .unwrap_or_default()
}

impl Motion {
    pub fn name(&self) -> String {
        value_name(self)
    }
}

impl Layout {
    pub fn name(&self) -> String {
        value_name(self)
    }
}

/// SPEC §2–3: sensors and the infrared channel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Channel {
    pub medium: Medium,
    /// A signal is a candidate if distance + noise is below this.
    pub range_m: f64,
    /// Bearing noise is uniform in ±this.
    pub bearing_noise_deg: f64,
    /// Distance noise is uniform in ±this.
    pub distance_noise_m: f64,
    /// Loss probability at `loss_near_m` and below ...
    pub loss_near: f64,
    /// ... and at `loss_far_m` and beyond, linear in between.
    pub loss_far: f64,
    pub loss_near_m: f64,
    pub loss_far_m: f64,
    /// Sensor bearings S1..S8 relative to the heading, counter-clockwise.
    pub sensor_bearings_deg: [f64; 8],
    /// An ablation of message content, not in the paper: every received
    /// message reads as these 3 bits (0–7, m1 as bit 0) instead of what its
    /// sender sent; range, bearing and reception are unchanged. Absent: as sent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub received_message: Option<u32>,
    /// What a signal carries (SPEC §3 "Heading messages", version 5): the
    /// 3 bits the sender's network chose, or the sender's heading relative
    /// to the receiver's, as a Gray-coded sector (an ablation: a compass).
    pub message: Message,
    /// Compass noise of heading messages, uniform in ±this, in [0, 180]
    /// (at 180 a message says nothing of the sender's heading).
    pub heading_noise: f64,
    /// What a sensor input says of a received signal (SPEC §11): that one
    /// impinged (`binary`), or how near its sender sounded (`range`).
    pub sensing: Sensing,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Sensing {
    /// The paper's: 1 if a received signal impinged the sensor, else 0.
    Binary,
    /// The largest q = 1 − d'/(2·range_m) among the signals on the sensor.
    Range,
}

/// SPEC §11: the e-puck's proximity sensors (reflected IR), under drive.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensors {
    /// P: how far beyond the body's surface a proximity sensor sees; 0
    /// turns the eight proximity inputs off (a real e-puck: about 0.03).
    pub proximity_m: f64,
    /// The reading's noise on the gap, uniform ±this, in metres.
    pub proximity_noise_m: f64,
    /// How far from its bearing each proximity sensor sees, ±degrees.
    pub proximity_aperture_deg: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Message {
    /// The paper's: the sender's o_21..o_23.
    Network,
    /// The sender's heading relative to the receiver's, in 8 sectors.
    Heading,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Medium {
    /// Every candidate is received (less the loss draw).
    Ideal,
    /// A robot is deaf in its own emission slot.
    HalfDuplex,
    /// Half-duplex, and candidates in the same slot destroy each other.
    Slotted,
}

/// SPEC §4–5: the genotype mapping and the motors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Controller {
    /// Connection weights map linearly from a gene in [0, 1] into this range.
    pub weight_range: [f64; 2],
    /// τ = 10^e with e linear in the gene over this range (SPEC §9.4).
    pub tau_log10_range: [f64; 2],
    /// Biases of the inter-neurons (printed as [−4, −2]; SPEC §9.3).
    pub bias_range: [f64; 2],
    /// The one bias shared by the output neurons.
    pub output_bias_range: [f64; 2],
    pub gain_range: [f64; 2],
    /// Uniform noise on the wheel command, ±this (SPEC §9.8) ...
    pub motor_noise: f64,
    /// ... added to the command (`additive`) or scaling it (`multiplicative`:
    /// c·(1 ± noise), so a robot commanded to stand still stands still).
    pub motor_noise_kind: MotorNoise,
    /// What the emission and message thresholds (> 0.5) read: the output
    /// firing rate o_i (`rate`, SPEC §9.2) or the cell potential y_i
    /// (`potential`, as the paper prints them).
    pub emission: Emission,
    /// SPEC §9.5: absent, the input neurons follow their input within the
    /// step; a time constant τ ≥ dt integrates them like the other neurons
    /// (y ← y + (dt/τ)·(g·input − y), firing rate σ(y)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_tau_s: Option<f64>,
    /// H, the inter-neurons, 1..=16 (SPEC §11; the paper's 7).
    pub inter_neurons: u32,
    /// A sixth output neuron sets the forward speed (SPEC §11, drive only).
    pub speed_output: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum MotorNoise {
    Additive,
    Multiplicative,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Emission {
    Rate,
    Potential,
}

/// SPEC §7: fitness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fitness {
    /// How H_t combines the angular distances of the pairs.
    pub pairs: FitnessPairs,
    /// What a step scores: 1 − H_t/π (`spread`) or the order parameter R (`order`).
    pub measure: FitnessMeasure,
    /// Trials per genotype E.
    pub trials: u32,
    /// Evaluation at several group sizes at once (not in the paper): each
    /// genotype runs its E trials at every size and FF is the mean of the
    /// sizes' FF. Increasing; the last is `arena.robots`. Empty: `arena.robots` only.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub robots: Vec<u32>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum FitnessPairs {
    /// H_t is the largest angular distance of any pair: all must align.
    Max,
    /// H_t is the mean over pairs.
    Mean,
    /// H_t is the largest angular distance of a pair in each other's
    /// earshot (SPEC §3): neighbours must align.
    Earshot,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum FitnessMeasure {
    /// 1 − H_t/π, H_t as `pairs` says.
    Spread,
    /// R = |(1/N) Σ (cos θ_i, sin θ_i)|, comparable across N (`pairs` unused).
    Order,
    /// Under `arena.motion = drive`: Φ × the mean of K over the second
    /// half, the group's net travel times the share of robots not alone
    /// (SPEC §10; `pairs` unused).
    Flock,
    /// Under `arena.motion = drive`: Φ × the mean of C, the largest
    /// cluster's share, on every fifth step's centres of the second half
    /// (`crate::model::motion::CLUSTER_EVERY`). Unlike K it sees a flock
    /// that sheds pairs and threes (docs/FLOCKING.md, issue 48 part 2;
    /// an addition of this program's, not in SPEC §10).
    #[serde(alias = "flock_cluster")]
    #[value(alias = "flock_cluster")]
    FlockCluster,
}

impl FitnessMeasure {
    /// Whether F_e is Φ times a share of robots, so that robots must drive.
    pub fn travels(self) -> bool {
        matches!(self, FitnessMeasure::Flock | FitnessMeasure::FlockCluster)
    }
}

/// SPEC §8: the generational genetic algorithm on the host.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ga {
    /// Genotypes per generation (80 in the paper; `--groups G` sets G / E).
    pub population: u32,
    pub generations: u32,
    /// The best this many genotypes are copied unchanged into the next generation.
    pub elite: u32,
    /// Chance that a child is a one-point crossover of two parents rather than a copy of one.
    pub crossover_probability: f64,
    /// Chance that a gene of a non-elite child is mutated.
    pub mutation_probability: f64,
    /// Standard deviation of the Gaussian offset of a mutated gene (before clamping to [0, 1]).
    pub mutation_sigma: f64,
    /// Evolution over growing group sizes (not in the paper); absent, every
    /// generation runs `arena.robots`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub curriculum: Option<Curriculum>,
    /// A JSON genotype file (one genotype or a list) that generation 0
    /// starts from instead of random genes (not in the paper): those
    /// genotypes in order, then mutated copies of them in turn
    /// (`Population::started`). A relative path is read from the working
    /// directory; the run directory keeps the genotypes as start.json.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<std::path::PathBuf>,
}

/// A curriculum over group size: a run starts at the first size and moves
/// to the next once its best FF (or the `advance_on` statistic) has been
/// at least `threshold` for `generations` generations in a row; the last
/// size is `arena.robots`, where it stays. Each run of a batch moves on
/// its own.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curriculum {
    /// The sizes, increasing.
    pub robots: Vec<u32>,
    /// In (0, 1].
    pub threshold: f64,
    /// At least 1.
    pub generations: u32,
    /// What must meet the threshold.
    #[serde(default)]
    pub advance_on: Advance,
}

/// The statistic of a generation a curriculum tests against its threshold.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Advance {
    /// The generation's best FF: one genotype, on one generation's trials,
    /// which a lucky set of trials can lift.
    #[default]
    Best,
    /// The mean FF of the generation's elite (`ga.elite` genotypes): a
    /// steadier measure of what the population can do.
    Elite,
}

impl Default for Ga {
    fn default() -> Self {
        Ga {
            population: 80,
            generations: 1000,
            elite: 5,
            crossover_probability: 0.3,
            mutation_probability: 0.15,
            mutation_sigma: 0.1,
            curriculum: None,
            start: None,
        }
    }
}

impl Default for Arena {
    fn default() -> Self {
        Arena {
            robots: 4,
            layout: Layout::Ring,
            body_radius_m: 0.035,
            spacing_m: 0.10,
            axle_m: 0.053,
            max_wheel_speed_m_s: 0.128,
            dt_s: 0.2,
            steps: 1500,
            layout_seed: 1,
            motion: Motion::Spin,
            forward_speed: 0.25,
        }
    }
}

impl Default for Channel {
    fn default() -> Self {
        Channel {
            medium: Medium::Slotted,
            range_m: 0.25,
            bearing_noise_deg: 45.0,
            distance_noise_m: 0.025,
            loss_near: 0.01,
            loss_far: 0.50,
            loss_near_m: 0.01,
            loss_far_m: 0.25,
            sensor_bearings_deg: [-17.0, -50.0, -90.0, -150.0, 150.0, 90.0, 50.0, 17.0],
            received_message: None,
            message: Message::Network,
            heading_noise: 0.0,
            sensing: Sensing::Binary,
        }
    }
}

impl Default for Sensors {
    fn default() -> Self {
        Sensors {
            proximity_m: 0.0,
            proximity_noise_m: 0.005,
            proximity_aperture_deg: 40.0,
        }
    }
}

impl Default for Controller {
    fn default() -> Self {
        Controller {
            weight_range: [-6.0, 6.0],
            tau_log10_range: [0.2f64.log10(), 1.2],
            bias_range: [-4.0, -2.0],
            output_bias_range: [-4.0, -2.0],
            gain_range: [1.0, 10.0],
            motor_noise: 0.1,
            motor_noise_kind: MotorNoise::Additive,
            emission: Emission::Rate,
            input_tau_s: None,
            inter_neurons: 7,
            speed_output: false,
        }
    }
}

impl Default for Fitness {
    fn default() -> Self {
        Fitness {
            pairs: FitnessPairs::Max,
            measure: FitnessMeasure::Spread,
            trials: 8,
            robots: vec![],
        }
    }
}

impl Config {
    /// Reads and validates a TOML config file.
    pub fn load(path: &Path) -> Result<Config> {
        let config = Config::read(path)?;
        config.validate()?;
        Ok(config)
    }

    pub fn from_toml(text: &str) -> Result<Config> {
        let config = Config::parse_toml(text)?;
        config.validate()?;
        Ok(config)
    }

    /// Reads a TOML config file without validating it: the base that a
    /// command's flags then change (`Config::resolve` validates the result).
    pub fn read(path: &Path) -> Result<Config> {
        let text = std::fs::read_to_string(path).map_err(Error::io(path))?;
        Config::parse_toml(&text).map_err(|e| match e {
            Error::ConfigFile { message, .. } => Error::ConfigFile {
                path: path.to_owned(),
                message,
            },
            other => other,
        })
    }

    fn parse_toml(text: &str) -> Result<Config> {
        toml::from_str(text).map_err(|e| Error::ConfigFile {
            path: "<text>".into(),
            message: one_line(text, &e),
        })
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a Config always serialises")
    }

    /// This config with each dotted key of `overrides` (`"channel.medium"`)
    /// replaced, as `resolve` does; study files and the Python module use it.
    pub fn with_overrides(&self, overrides: &toml::Table) -> std::result::Result<Config, String> {
        let settings: Vec<Setting> = overrides
            .iter()
            .map(|(key, value)| Setting::new(key, value.clone()))
            .collect();
        self.resolve(&settings).map_err(|e| e.to_string())
    }

    /// Checks every value against its range and the sections against each
    /// other; the error names the key. Every config a command, a study or
    /// the Python module runs passes here once, after its file, flags and
    /// overrides are merged (`Config::resolve`).
    pub fn validate(&self) -> Result<()> {
        self.arena.validate(&self.fitness)?;
        self.channel.validate()?;
        self.sensors.validate(&self.arena)?;
        self.controller.validate(&self.arena)?;
        self.fitness.validate(&self.arena)?;
        self.ga.validate(&self.arena, &self.fitness)
    }

    /// Why setting `key` changes nothing under this config, if it does not:
    /// such a setting, given by a flag or an override, is refused rather
    /// than silently ignored.
    pub fn inert(&self, key: &str) -> Option<&'static str> {
        match key {
            "arena.forward_speed" if self.arena.motion == Motion::Spin => {
                Some("applies only under arena.motion = drive (SPEC §10)")
            }
            "sensors.proximity_noise_m" | "sensors.proximity_aperture_deg"
                if !self.sensors.proximity() =>
            {
                Some("applies only with sensors.proximity_m > 0 (SPEC §11)")
            }
            _ => None,
        }
    }

    /// This config with `settings` applied in order, then validated once:
    /// what every command runs (the config file, then its flags) and what
    /// a study condition or the Python module runs (its overrides). A
    /// refusal names the key, and the flag where one set it; a setting
    /// that would change nothing (`Config::inert`) is refused too.
    pub fn resolve(&self, settings: &[Setting]) -> Result<Config> {
        let base = toml::Table::try_from(self).expect("a Config serialises to a table");
        let mut table = base.clone();
        for setting in settings {
            setting.apply(&mut table)?;
        }
        let config: Config =
            toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| {
                    // Name the setting whose value was refused: the one, or the
                    // first that fails alone.
                    let culprit = if settings.len() == 1 {
                        settings.first()
                    } else {
                        settings
                            .iter()
                            .find(|s| self.resolve(std::slice::from_ref(*s)).is_err())
                    };
                    match culprit {
                        Some(s) if e.message().contains("unknown field") => {
                            s.refusal("names no config key")
                        }
                        Some(s) => s.refusal(e.message().trim()),
                        None => Error::config("overrides", e.message().trim()),
                    }
                })?;
        config.validate().map_err(|e| match e {
            Error::Config { key, message } => {
                let from = settings.iter().rev().find(|s| s.key == key);
                let message = match from.and_then(|s| s.flag) {
                    Some(flag) => format!("{message} (set by --{flag})"),
                    None => message,
                };
                Error::Config { key, message }
            }
            other => other,
        })?;
        for s in settings {
            if let Some(why) = config.inert(&s.key) {
                let unchanged = s.flag.is_none() && lookup(&base, &s.key) == Some(&s.value);
                if !unchanged {
                    return Err(s.refusal(&format!("has no effect: {}", why)));
                }
            }
        }
        Ok(config)
    }

    /// The group sizes evolution runs: the curriculum's stages, the sizes
    /// of `fitness.robots`, or `arena.robots` alone.
    pub fn sizes(&self) -> Vec<u32> {
        match &self.ga.curriculum {
            Some(c) => c.robots.clone(),
            None if !self.fitness.robots.is_empty() => self.fitness.robots.clone(),
            None => vec![self.arena.robots],
        }
    }

    /// This config for groups of `robots`, as one model runs them: the
    /// sizes of evolution (a curriculum, `fitness.robots`) dropped.
    pub fn with_robots(&self, robots: u32) -> Config {
        let mut config = self.clone();
        config.arena.robots = robots;
        config.ga.curriculum = None;
        config.fitness.robots.clear();
        config
    }
}

/// The most a coordinate may reach under drive, in metres (SPEC §10): at
/// 1 km one f32 step of a position is 61 µm, 1 % of the default move.
pub const MAX_REACH_M: f64 = 1000.0;

impl Arena {
    /// How far from the origin the layout's centres lie at most, in
    /// metres, in closed form (src/model/geometry.rs places them; its test
    /// checks this bound against the centres).
    pub fn reach_m(&self) -> f64 {
        let n = self.robots as f64;
        let s = self.spacing_m;
        match self.layout {
            Layout::Ring => s / (2.0 * (std::f64::consts::PI / n).sin()),
            Layout::Grid => {
                let columns = n.sqrt().ceil();
                let rows = (n / columns).ceil();
                s * (columns - 1.0).hypot(rows - 1.0)
            }
            Layout::Line => s * (n - 1.0),
            Layout::Disc => s * n.sqrt(),
        }
    }

    /// The most a robot drives in one trial, T · f · v_max · dt, in metres.
    pub fn travel_m(&self) -> f64 {
        self.steps as f64 * self.forward_speed * self.max_wheel_speed_m_s * self.dt_s
    }

    fn validate(&self, fitness: &Fitness) -> Result<()> {
        if !(2..=MAX_ROBOTS).contains(&self.robots) {
            return Err(Error::config(
                "arena.robots",
                format!("must be in 2..={MAX_ROBOTS}, got {}", self.robots),
            ));
        }
        if self.steps < 2 || !self.steps.is_multiple_of(2) {
            return Err(Error::config(
                "arena.steps",
                format!("must be even and at least 2, got {}", self.steps),
            ));
        }
        positive("arena.body_radius_m", self.body_radius_m)?;
        positive("arena.spacing_m", self.spacing_m)?;
        positive("arena.axle_m", self.axle_m)?;
        non_negative("arena.max_wheel_speed_m_s", self.max_wheel_speed_m_s)?;
        positive("arena.dt_s", self.dt_s)?;
        finite("arena.forward_speed", self.forward_speed)?;
        // The model uses f32(f) (the wheels' v_max·(f ± a), the export's f).
        if !(0.0..1.0).contains(&self.forward_speed) || self.forward_speed as f32 >= 1.0 {
            return Err(Error::config(
                "arena.forward_speed",
                format!(
                    "must be in [0, 1) as an f32 (the model's precision), got {}",
                    self.forward_speed
                ),
            ));
        }
        let drives = self.motion == Motion::Drive;
        // V = f32(f · v_max · dt), a step's forward move (SPEC §10).
        let step_m = (self.forward_speed * self.max_wheel_speed_m_s * self.dt_s) as f32;
        if fitness.measure.travels() && !(drives && step_m > 0.0) {
            return Err(Error::config(
                "fitness.measure",
                format!(
                    "{} needs robots that move: arena.motion = drive and a forward move \
                     V = f32(arena.forward_speed · arena.max_wheel_speed_m_s · arena.dt_s) > 0, \
                     got motion {} and V = {}",
                    value_name(&fitness.measure),
                    self.motion.name(),
                    step_m
                ),
            ));
        }
        if fitness.measure == FitnessMeasure::FlockCluster
            && crate::model::motion::cluster_samples(self.steps) == 0
        {
            return Err(Error::config(
                "fitness.measure",
                format!(
                    "flock-cluster takes C on every {}th step of the second half, and \
                     arena.steps = {} has none: at least 6 steps",
                    crate::model::motion::CLUSTER_EVERY,
                    self.steps
                ),
            ));
        }
        if !drives {
            return Ok(());
        }
        // SPEC §10: robots are discs that never overlap. The nearest two
        // centres of a ring, a grid or a line are spacing_m apart; the disc
        // keeps 2R + 1 cm between them by construction.
        if self.layout != Layout::Disc && self.spacing_m < 2.0 * self.body_radius_m {
            return Err(Error::config(
                "arena.spacing_m",
                format!(
                    "{} puts neighbours closer than 2 · arena.body_radius_m ({}), and under \
                     arena.motion = drive the bodies must not overlap",
                    self.spacing_m,
                    2.0 * self.body_radius_m
                ),
            ));
        }
        // SPEC §10: f32 positions would round away a visible share of each
        // step; where the layout puts the robots counts as well as how far
        // they drive.
        let (reach_m, travel_m) = (self.reach_m(), self.travel_m());
        if reach_m > MAX_REACH_M {
            return Err(Error::config(
                "arena.spacing_m",
                format!(
                    "{}: the {} of {} robots reaches {reach_m:.0} m from the origin, and under \
                     arena.motion = drive f32 positions hold {MAX_REACH_M} m",
                    self.spacing_m,
                    self.layout.name(),
                    self.robots
                ),
            ));
        }
        if reach_m + travel_m > MAX_REACH_M {
            return Err(Error::config(
                "arena.steps",
                format!(
                    "{} steps of arena.dt_s {} s at arena.forward_speed {} of {} m/s drive \
                     {travel_m:.0} m, and the layout reaches {reach_m:.0} m: over the \
                     {MAX_REACH_M} m that f32 positions hold",
                    self.steps, self.dt_s, self.forward_speed, self.max_wheel_speed_m_s
                ),
            ));
        }
        Ok(())
    }
}

impl Channel {
    fn validate(&self) -> Result<()> {
        non_negative("channel.range_m", self.range_m)?;
        within(
            "channel.bearing_noise_deg",
            self.bearing_noise_deg,
            0.0,
            180.0,
        )?;
        non_negative("channel.distance_noise_m", self.distance_noise_m)?;
        within("channel.loss_near", self.loss_near, 0.0, 1.0)?;
        within("channel.loss_far", self.loss_far, 0.0, 1.0)?;
        non_negative("channel.loss_near_m", self.loss_near_m)?;
        finite("channel.loss_far_m", self.loss_far_m)?;
        if self.loss_far_m <= self.loss_near_m {
            return Err(Error::config(
                "channel.loss_far_m",
                format!("must exceed channel.loss_near_m, got {}", self.loss_far_m),
            ));
        }
        for (i, &b) in self.sensor_bearings_deg.iter().enumerate() {
            if !(b > -180.0 && b <= 180.0) {
                return Err(Error::config(
                    "channel.sensor_bearings_deg",
                    format!("sensor {} must lie in (-180, 180], got {b}", i + 1),
                ));
            }
        }
        if let Some(m) = self.received_message.filter(|&m| m > 7) {
            return Err(Error::config(
                "channel.received_message",
                format!("must be 3 bits, 0..=7, got {m}"),
            ));
        }
        within("channel.heading_noise", self.heading_noise, 0.0, 180.0)
    }
}

/// SPEC §11: an option for moving bodies, refused unless they move.
fn needs_motion(key: &str, arena: &Arena, what: &str) -> Result<()> {
    if arena.motion == Motion::Drive && arena.forward_speed > 0.0 {
        return Ok(());
    }
    Err(Error::config(
        key,
        format!(
            "needs robots that move (arena.motion = drive and arena.forward_speed > 0, got {} and {}): {what}",
            arena.motion.name(),
            arena.forward_speed
        ),
    ))
}

/// SPEC §11's limit on T where a step index meets bit 31 in a draw.
pub const MAX_PROXIMITY_STEPS: u32 = 1 << 31;

impl Sensors {
    /// Whether the proximity inputs P1..P8 are on.
    pub fn proximity(&self) -> bool {
        self.proximity_m > 0.0
    }

    fn validate(&self, arena: &Arena) -> Result<()> {
        let p = self.proximity_m;
        within("sensors.proximity_m", p, 0.0, arena.body_radius_m).map_err(|_| {
            Error::config(
                "sensors.proximity_m",
                format!(
                    "must be in [0, arena.body_radius_m = {}] (beyond it one body can hide behind another), got {p}",
                    arena.body_radius_m
                ),
            )
        })?;
        if !self.proximity() {
            return Ok(());
        }
        needs_motion(
            "sensors.proximity_m",
            arena,
            "bodies that never move read constants",
        )?;
        finite("sensors.proximity_noise_m", self.proximity_noise_m)?;
        if !(0.0..p).contains(&self.proximity_noise_m) {
            return Err(Error::config(
                "sensors.proximity_noise_m",
                format!(
                    "must be in [0, sensors.proximity_m = {p}), got {}",
                    self.proximity_noise_m
                ),
            ));
        }
        let a = self.proximity_aperture_deg;
        if !(a.is_finite() && a > 0.0 && a <= 90.0) {
            return Err(Error::config(
                "sensors.proximity_aperture_deg",
                format!("must be in (0, 90], got {a}"),
            ));
        }
        if arena.steps >= MAX_PROXIMITY_STEPS {
            return Err(Error::config(
                "arena.steps",
                format!("must be below 2^31 with proximity sensors (their draws use bit 31 of the step), got {}", arena.steps),
            ));
        }
        Ok(())
    }
}

/// The most inter-neurons a network may have (SPEC §11).
pub const MAX_INTER_NEURONS: u32 = 16;

impl Controller {
    fn validate(&self, arena: &Arena) -> Result<()> {
        let dt_s = arena.dt_s;
        if !(1..=MAX_INTER_NEURONS).contains(&self.inter_neurons) {
            return Err(Error::config(
                "controller.inter_neurons",
                format!(
                    "must be in 1..={MAX_INTER_NEURONS}, got {}",
                    self.inter_neurons
                ),
            ));
        }
        if self.speed_output {
            needs_motion("controller.speed_output", arena, "there is no speed to set")?;
        }
        range("controller.weight_range", self.weight_range)?;
        range("controller.tau_log10_range", self.tau_log10_range)?;
        range("controller.bias_range", self.bias_range)?;
        range("controller.output_bias_range", self.output_bias_range)?;
        range("controller.gain_range", self.gain_range)?;
        within("controller.motor_noise", self.motor_noise, 0.0, 2.0)?;
        if let Some(tau) = self.input_tau_s {
            finite("controller.input_tau_s", tau)?;
            if tau < dt_s {
                return Err(Error::config(
                    "controller.input_tau_s",
                    format!("must be at least arena.dt_s ({dt_s}), got {tau}"),
                ));
            }
        }
        Ok(())
    }
}

impl Fitness {
    fn validate(&self, arena: &Arena) -> Result<()> {
        if arena.motion == Motion::Drive
            && self.pairs == FitnessPairs::Earshot
            && self.measure == FitnessMeasure::Spread
        {
            return Err(Error::config(
                "fitness.pairs",
                "earshot is a static notion: under arena.motion = drive use max or mean, or another fitness.measure",
            ));
        }
        if self.trials == 0 {
            return Err(Error::config("fitness.trials", "must be at least 1, got 0"));
        }
        if !self.robots.is_empty() {
            sizes("fitness.robots", &self.robots, arena.robots)?;
        }
        Ok(())
    }
}

impl Ga {
    fn validate(&self, arena: &Arena, fitness: &Fitness) -> Result<()> {
        if self.population <= self.elite {
            return Err(Error::config(
                "ga.population",
                format!(
                    "must exceed ga.elite ({}), got {}",
                    self.elite, self.population
                ),
            ));
        }
        if self.generations == 0 {
            return Err(Error::config("ga.generations", "must be at least 1, got 0"));
        }
        within(
            "ga.crossover_probability",
            self.crossover_probability,
            0.0,
            1.0,
        )?;
        within(
            "ga.mutation_probability",
            self.mutation_probability,
            0.0,
            1.0,
        )?;
        non_negative("ga.mutation_sigma", self.mutation_sigma)?;
        let Some(c) = &self.curriculum else {
            return Ok(());
        };
        sizes("ga.curriculum.robots", &c.robots, arena.robots)?;
        if !(c.threshold > 0.0 && c.threshold <= 1.0) {
            return Err(Error::config(
                "ga.curriculum.threshold",
                format!("must be in (0, 1], got {}", c.threshold),
            ));
        }
        if c.generations == 0 {
            return Err(Error::config(
                "ga.curriculum.generations",
                "must be at least 1, got 0",
            ));
        }
        if !fitness.robots.is_empty() {
            return Err(Error::config(
                "fitness.robots",
                "cannot be combined with ga.curriculum: give one of them",
            ));
        }
        Ok(())
    }
}

/// A list of group sizes: not empty, increasing, each a valid N, the last `robots`.
fn sizes(key: &str, list: &[u32], robots: u32) -> Result<()> {
    let bad = |message: String| Err(Error::config(key, message));
    if list.is_empty() {
        return bad("must name at least one size".into());
    }
    if list.windows(2).any(|w| w[0] >= w[1]) {
        return bad(format!("must be increasing, got {list:?}"));
    }
    if let Some(n) = list.iter().find(|&&n| !(2..=MAX_ROBOTS).contains(&n)) {
        return bad(format!("sizes must be in 2..={MAX_ROBOTS}, got {n}"));
    }
    if list[list.len() - 1] != robots {
        return bad(format!(
            "must end at arena.robots ({robots}), the size the run is for; got {list:?}"
        ));
    }
    Ok(())
}

/// toml's message without its multi-line excerpt: "line L, column C: message".
pub(crate) fn one_line(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let start = before.rfind('\n').map_or(0, |i| i + 1);
            let column = before.len() - start + 1;
            // The line itself names the key when the value is the fault.
            let source = text[start..].lines().next().unwrap_or_default().trim();
            if source.is_empty() || source.len() > 80 {
                format!("line {line}, column {column}: {message}")
            } else {
                format!("line {line}, column {column} (`{source}`): {message}")
            }
        }
        None => message,
    }
}

fn finite(key: &str, x: f64) -> Result<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(Error::config(key, format!("must be finite, got {x}")))
    }
}

fn positive(key: &str, x: f64) -> Result<()> {
    finite(key, x)?;
    if x > 0.0 {
        Ok(())
    } else {
        Err(Error::config(key, format!("must be positive, got {x}")))
    }
}

fn non_negative(key: &str, x: f64) -> Result<()> {
    finite(key, x)?;
    if x >= 0.0 {
        Ok(())
    } else {
        Err(Error::config(key, format!("must not be negative, got {x}")))
    }
}

fn within(key: &str, x: f64, lo: f64, hi: f64) -> Result<()> {
    finite(key, x)?;
    if (lo..=hi).contains(&x) {
        Ok(())
    } else {
        Err(Error::config(
            key,
            format!("must be in [{lo}, {hi}], got {x}"),
        ))
    }
}

fn range(key: &str, [lo, hi]: [f64; 2]) -> Result<()> {
    finite(key, lo)?;
    finite(key, hi)?;
    if lo <= hi {
        Ok(())
    } else {
        Err(Error::config(
            key,
            format!("must be [low, high] with low ≤ high, got [{lo}, {hi}]"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_override_may_set_an_absent_option_but_no_unknown_key() {
        let set = |text: &str| Config::default().with_overrides(&text.parse().unwrap());
        let config = set("\"controller.input_tau_s\" = 1.0").unwrap();
        assert_eq!(config.controller.input_tau_s, Some(1.0));
        assert!(set("\"controller.input_tau_s\" = 0.1")
            .unwrap_err()
            .contains("controller.input_tau_s"));
        assert!(set("\"controller.input_tau\" = 1.0")
            .unwrap_err()
            .contains("`controller.input_tau` names no config key"));
    }
}
