//! The library's error type. Every variant says what the user can fix.

use std::path::{Path, PathBuf};

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A config value is out of its range; `key` is the TOML path (`arena.robots`).
    #[error("config: `{key}` {message}")]
    Config { key: String, message: String },

    #[error("config file {path}: {message}")]
    ConfigFile { path: PathBuf, message: String },

    #[error("genotype file {path}: {message}")]
    GenotypeFile { path: PathBuf, message: String },

    /// A file of headings tracked on physical robots that cannot be read.
    #[error("tracking file {path}: {message}")]
    TrackingFile { path: PathBuf, message: String },

    #[error("genotype: {0}")]
    Genotype(String),

    /// A file could not be read or written. The I/O error is part of the
    /// message, not a separate source, so it is printed once.
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },

    /// A run directory that cannot be started or resumed as asked.
    #[error("{path}: {message}")]
    RunDir { path: PathBuf, message: String },

    /// A checkpoint that is missing, truncated, corrupt or of another format version.
    #[error("checkpoint {path}: {message}")]
    Checkpoint { path: PathBuf, message: String },

    /// An evaluator returned a fitness that cannot be (NaN, or outside [0, 1]).
    #[error("{0}")]
    BadFitness(String),

    /// SIGINT or SIGTERM: the work done so far is saved; the message says how to go on.
    #[error("{0}")]
    Interrupted(String),

    /// No GPU adapter could be had (or none matched WGPU_ADAPTER_NAME / WGPU_BACKEND).
    #[error("no usable GPU adapter: {0}")]
    NoAdapter(String),

    /// The batch or the model does not fit what the adapter allows.
    #[error("does not fit the GPU: {0}")]
    DoesNotFit(String),

    /// The run would need more memory than the machine has (or `--max-memory`).
    #[error("too large: {0}")]
    TooLarge(String),

    /// A wgpu validation error, out-of-memory or device loss, with wgpu's message.
    #[error("GPU: {0}")]
    Gpu(String),
}

impl Error {
    /// For `map_err`: an I/O error on `path`.
    pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
        move |error| Error::Io {
            path: path.to_owned(),
            error,
        }
    }

    pub(crate) fn config(key: &str, message: impl Into<String>) -> Self {
        Error::Config {
            key: key.to_owned(),
            message: message.into(),
        }
    }
}
