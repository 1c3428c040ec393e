//! The library's error type. Every variant says what the user can fix.

use std::path::PathBuf;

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

    #[error("genotype: {0}")]
    Genotype(String),

    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// No GPU adapter could be had (or none matched WGPU_ADAPTER_NAME / WGPU_BACKEND).
    #[error("no usable GPU adapter: {0}")]
    NoAdapter(String),

    /// The batch or the model does not fit what the adapter allows.
    #[error("does not fit the GPU: {0}")]
    DoesNotFit(String),

    /// A wgpu validation error, out-of-memory or device loss, with wgpu's message.
    #[error("GPU: {0}")]
    Gpu(String),
}

impl Error {
    pub(crate) fn config(key: &str, message: impl Into<String>) -> Self {
        Error::Config {
            key: key.to_owned(),
            message: message.into(),
        }
    }
}
