//! Arguments that several commands share: the model and where output goes.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use gpu_align::config::{Flag, FlagValue, Setting, FLAGS};
use gpu_align::files::{check_space, StreamedFile};
use gpu_align::gpu::{GpuOptions, ThreadLayout};
pub use gpu_align::Backend;
use gpu_align::{BackendChoice, Config, Error, Evaluator, Genotype, Model};

#[derive(clap::Args, Debug)]
pub struct ModelArgs {
    /// Robots per group N.
    #[arg(long)]
    pub robots: Option<u32>,
    #[command(flatten)]
    pub arena: ArenaArgs,
}

/// The model flags apart from N, for commands that sweep N: `--config`
/// and one flag a row of `config::FLAGS`, built from that table (clap's
/// id of each is its flag), each given flag read as the setting of its key.
#[derive(Debug)]
pub struct ArenaArgs {
    /// `--config`, the file the flags change.
    pub config: Option<PathBuf>,
    settings: Vec<Setting>,
}

impl clap::Args for ArenaArgs {
    fn augment_args(command: clap::Command) -> clap::Command {
        let config = clap::Arg::new("config")
            .long("config")
            .value_name("FILE")
            .value_parser(clap::value_parser!(PathBuf))
            .help("TOML config file (see `gpu-align config`); flags below override it.");
        command.arg(config).args(FLAGS.iter().map(flag_arg))
    }

    fn augment_args_for_update(command: clap::Command) -> clap::Command {
        Self::augment_args(command)
    }
}

/// The clap argument of one model flag.
fn flag_arg(f: &'static Flag) -> clap::Arg {
    let arg = clap::Arg::new(f.flag).long(f.flag).help(f.help);
    match f.value {
        FlagValue::Choice(name, names) => arg
            .value_name(name)
            .value_parser(clap::builder::PossibleValuesParser::new(names())),
        FlagValue::Float(name) => arg.value_name(name).value_parser(clap::value_parser!(f64)),
        FlagValue::Count(name) => arg.value_name(name).value_parser(clap::value_parser!(u32)),
        FlagValue::Switch => arg
            .value_name("BOOL")
            .value_parser(clap::value_parser!(bool))
            .num_args(0..=1)
            .default_missing_value("true"),
    }
}

impl clap::FromArgMatches for ArenaArgs {
    fn from_arg_matches(matches: &clap::ArgMatches) -> Result<Self, clap::Error> {
        let settings = FLAGS
            .iter()
            .filter_map(|f| {
                let value: toml::Value = match f.value {
                    FlagValue::Choice(..) => matches.get_one::<String>(f.flag)?.as_str().into(),
                    FlagValue::Float(_) => (*matches.get_one::<f64>(f.flag)?).into(),
                    FlagValue::Count(_) => i64::from(*matches.get_one::<u32>(f.flag)?).into(),
                    FlagValue::Switch => (*matches.get_one::<bool>(f.flag)?).into(),
                };
                Some(Setting::flag(f.flag, f.key, value))
            })
            .collect();
        Ok(ArenaArgs {
            config: matches.get_one::<PathBuf>("config").cloned(),
            settings,
        })
    }

    fn update_from_arg_matches(&mut self, matches: &clap::ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(matches)?;
        Ok(())
    }
}

impl ArenaArgs {
    /// The flags given, each as the config key it sets.
    pub fn settings(&self) -> Vec<Setting> {
        self.settings.clone()
    }

    /// Whether a flag set `key`.
    pub fn sets(&self, key: &str) -> bool {
        self.settings.iter().any(|s| s.key == key)
    }

    /// The config file (or the defaults) with these flags and N applied,
    /// validated once. N runs that one size: an evolution's other sizes (a
    /// curriculum, `fitness.robots`) are dropped (`Config::with_robots`).
    pub fn config_with(&self, robots: Option<u32>) -> gpu_align::Result<Config> {
        self.config_with_settings(robots, &[])
    }

    /// `config_with`, and then `more` (a command's own flags) on top.
    pub fn config_with_settings(
        &self,
        robots: Option<u32>,
        more: &[Setting],
    ) -> gpu_align::Result<Config> {
        self.config_over(Config::default(), robots, more)
    }

    /// `config_with_settings` on `base` where no --config file is given
    /// (a run directory's own config, say).
    pub fn config_over(
        &self,
        base: Config,
        robots: Option<u32>,
        more: &[Setting],
    ) -> gpu_align::Result<Config> {
        let mut settings = self.settings();
        settings.extend_from_slice(more);
        self.base_over(base, robots)?.resolve(&settings)
    }

    /// The --config file (else `base`) at N = `robots`, not yet validated:
    /// what the flags then change.
    pub fn base_over(&self, base: Config, robots: Option<u32>) -> gpu_align::Result<Config> {
        let mut base = match &self.config {
            Some(path) => Config::read(path)?,
            None => base,
        };
        if let Some(n) = robots {
            base = base.with_robots(n);
        }
        Ok(base)
    }
}

impl ModelArgs {
    pub fn config(&self) -> gpu_align::Result<Config> {
        self.arena.config_with(self.robots)
    }

    pub fn model(&self) -> gpu_align::Result<Model> {
        Model::new(self.config()?)
    }
}

#[derive(clap::Args, Debug)]
pub struct GenotypeArgs {
    /// JSON genotype file: {"genes": [182 numbers in 0..1]}, or a list of them.
    #[arg(long, value_name = "FILE")]
    pub genotype: PathBuf,
    /// The seed of the trial keys (seed, trial).
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
}

/// The trials of a polarisation curve and when a group has negotiated.
#[derive(clap::Args)]
pub struct CurveArgs {
    /// Trials per size: keys (seed, first-trial + k).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..))]
    pub trials: u32,
    #[arg(long, default_value_t = 0)]
    pub first_trial: u32,
    /// The group has negotiated a heading once the mean polarisation stays
    /// below this (radians) [default: π/4, a quarter of E[P] for independent
    /// random headings (π for every N), and above the ≈0.5 rad at which
    /// motor noise keeps an aligned group of an evolved controller].
    #[arg(long)]
    threshold: Option<f64>,
}

impl CurveArgs {
    pub fn threshold(&self) -> gpu_align::Result<f64> {
        let threshold = self
            .threshold
            .unwrap_or(gpu_align::experiments::polarisation::DEFAULT_THRESHOLD_RAD);
        if !(threshold.is_finite() && threshold > 0.0) {
            return Err(Error::Config {
                key: "threshold".into(),
                message: format!("must be a positive number of radians, got {threshold}"),
            });
        }
        Ok(threshold)
    }
}

impl GenotypeArgs {
    pub fn load(&self) -> gpu_align::Result<Vec<Genotype>> {
        Genotype::load_all(&self.genotype)
    }

    /// The one genotype of a file that must hold exactly one.
    pub fn load_one(&self) -> gpu_align::Result<Genotype> {
        load_one(&self.genotype)
    }
}

/// The one genotype of the file at `path`, which must hold exactly one.
pub fn load_one(path: &Path) -> gpu_align::Result<Genotype> {
    let mut genotypes = Genotype::load_all(path)?;
    if genotypes.len() != 1 {
        return Err(Error::GenotypeFile {
            path: path.to_owned(),
            message: format!(
                "holds {} genotypes; this command takes one",
                genotypes.len()
            ),
        });
    }
    Ok(genotypes.remove(0))
}

#[derive(clap::Args, Debug)]
pub struct OutputArgs {
    /// Write here instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub force: bool,
}

impl OutputArgs {
    /// The output, refusing to overwrite an existing file without --force
    /// or to start one that `most_bytes` (an upper bound of what it will
    /// hold, where known) would not fit. A file is written beside its path
    /// and takes its place at `Output::finish`: a command stopped half-way
    /// leaves an earlier file as it was.
    pub fn open(&self, most_bytes: Option<u64>, what: &str) -> gpu_align::Result<Output> {
        let Some(path) = &self.output else {
            return Ok(Output::Stdout(io::stdout().lock()));
        };
        if let Some(bytes) = most_bytes {
            check_space(path, bytes, what)?;
        }
        refuse_existing(std::slice::from_ref(path), self.force)?;
        Ok(Output::File(StreamedFile::create(path)?))
    }

    /// Where the output goes, for messages.
    pub fn name(&self) -> PathBuf {
        self.output
            .clone()
            .unwrap_or_else(|| "standard output".into())
    }
}

/// A command's output: standard output, or a file that is whole or not there.
pub enum Output {
    Stdout(io::StdoutLock<'static>),
    File(StreamedFile),
}

impl Output {
    /// Flushes, and puts a file in its place.
    pub fn finish(self) -> gpu_align::Result<()> {
        match self {
            Output::Stdout(mut out) => out.flush().map_err(Error::io(Path::new("standard output"))),
            Output::File(file) => file.commit(),
        }
    }
}

impl Write for Output {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        match self {
            Output::Stdout(out) => out.write(bytes),
            Output::File(file) => file.write(bytes),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Output::Stdout(out) => out.flush(),
            Output::File(file) => file.flush(),
        }
    }
}

/// What every experiment that writes a folder of results takes: where
/// they go, whether they may replace an earlier run's, and where it runs.
#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// Where the CSV files and plots go [default: a folder named after the
    /// command, in the current directory].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Replace files of an earlier run in DIR.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub backend: BackendArgs,
}

impl ExperimentArgs {
    /// --out, else ./`command`.
    pub fn out(&self, command: &str) -> PathBuf {
        self.out.clone().unwrap_or_else(|| PathBuf::from(command))
    }
}

#[derive(clap::Args, Debug)]
pub struct BackendArgs {
    /// Where the model runs; the GPU adapter follows WGPU_BACKEND and WGPU_ADAPTER_NAME.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// CPU threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct GpuArgs {
    /// The GPU kernel's thread layout [default: per group on a CPU-like
    /// adapter such as lavapipe, per robot on a real GPU].
    #[arg(long, value_enum)]
    pub gpu_layout: Option<ThreadLayout>,
    /// Build the GPU kernel with wgpu's runtime checks (index clamping, loop
    /// bounds): a debugging aid, slower, with the same results.
    #[arg(long)]
    pub gpu_checks: bool,
    /// Steps per GPU dispatch instead of what the adapter's limits allow,
    /// to measure what a dispatch costs; a dispatch the adapter cuts short
    /// (lavapipe's loop cap) is an error, never a fitness.
    #[arg(long, value_name = "STEPS", value_parser = clap::value_parser!(u32).range(1..))]
    pub gpu_steps_per_dispatch: Option<u32>,
    /// `on`: the shaders compute the CPU path's floats bit for bit (every
    /// float operation NoContraction, on Vulkan). `off`: the driver may
    /// fuse multiply-adds, faster on a GPU, equal to the CPU path to
    /// rounding only (a run records which; docs/EXACTNESS.md).
    /// [default: on]
    #[arg(long, value_enum)]
    pub gpu_exact: Option<Switch>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    #[default]
    On,
    Off,
}

impl GpuArgs {
    /// The first GPU flag given, for a refusal where no GPU runs.
    fn first_given(&self) -> Option<&'static str> {
        [
            (self.gpu_layout.is_some(), "--gpu-layout"),
            (self.gpu_checks, "--gpu-checks"),
            (
                self.gpu_steps_per_dispatch.is_some(),
                "--gpu-steps-per-dispatch",
            ),
            (self.gpu_exact.is_some(), "--gpu-exact"),
        ]
        .into_iter()
        .find_map(|(given, flag)| given.then_some(flag))
    }

    pub fn exact(&self) -> bool {
        self.gpu_exact.unwrap_or_default() == Switch::On
    }

    pub fn options(&self) -> GpuOptions {
        GpuOptions {
            layout: self.gpu_layout,
            checked: self.gpu_checks,
            steps_per_dispatch: self.gpu_steps_per_dispatch,
        }
    }
}

impl BackendArgs {
    /// The backend asked for; a GPU flag beside `--backend cpu`, which
    /// would ignore it, is refused.
    pub fn choice(&self) -> gpu_align::Result<BackendChoice> {
        if let (Backend::Cpu, Some(flag)) = (self.backend, self.gpu.first_given()) {
            return Err(Error::Config {
                key: flag.into(),
                message: "sets up the GPU kernel, and --backend cpu runs none: drop it, or use --backend gpu or auto".into(),
            });
        }
        Ok(BackendChoice {
            backend: self.backend,
            threads: self.threads,
            gpu_exact: self.gpu.exact(),
            gpu: self.gpu.options(),
        })
    }

    pub fn evaluator(&self, model: Model) -> gpu_align::Result<Box<dyn Evaluator>> {
        self.choice()?.evaluator(model)
    }
}

/// An error naming the first of `paths` that exists, unless `force`.
pub fn refuse_existing(paths: &[PathBuf], force: bool) -> gpu_align::Result<()> {
    match paths.iter().find(|p| p.exists()) {
        Some(p) if !force => Err(Error::Io {
            path: p.clone(),
            error: std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "already exists (pass --force to replace it)",
            ),
        }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use clap::{Args as _, FromArgMatches};

    /// `ArenaArgs`' flags are `--config` and the rows of `FLAGS`, and
    /// each flag given becomes the setting of its key, named by its flag.
    #[test]
    fn every_model_flag_is_one_row_of_flags() {
        let command = super::ArenaArgs::augment_args(clap::Command::new("model"));
        let mut ids: Vec<&str> = command
            .get_arguments()
            .map(|a| a.get_id().as_str())
            .filter(|&id| id != "config")
            .collect();
        ids.sort_unstable();
        let mut rows: Vec<&str> = super::FLAGS.iter().map(|f| f.flag).collect();
        rows.sort_unstable();
        assert_eq!(ids, rows);
        for f in &super::FLAGS {
            let arg = command
                .get_arguments()
                .find(|a| a.get_id() == f.flag)
                .unwrap();
            assert_eq!(arg.get_long(), Some(f.flag));
            let value = arg
                .get_possible_values()
                .first()
                .map_or("1".to_owned(), |v| v.get_name().to_owned());
            let flag = format!("--{}", f.flag);
            let matches = command
                .clone()
                .try_get_matches_from(["model", flag.as_str(), value.as_str()])
                .unwrap();
            let settings = super::ArenaArgs::from_arg_matches(&matches)
                .unwrap()
                .settings();
            assert_eq!(settings.len(), 1, "{flag}");
            assert_eq!(
                (settings[0].key.as_str(), settings[0].flag),
                (f.key, Some(f.flag))
            );
        }
    }
}
