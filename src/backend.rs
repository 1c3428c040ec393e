//! Which backend runs a model: the user's choice, its fallback and the
//! warning that says so, in one place for every caller (the CLI, the
//! Python module, studies and evolution).

use crate::cpu::CpuEvaluator;
use crate::error::Result;
use crate::evaluator::Evaluator;
use crate::gpu::{GpuContext, GpuEvaluator, GpuOptions};
use crate::model::Model;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// A real GPU if there is one, else the CPU path (a software adapter
    /// such as lavapipe is slower than the CPU path: it is used only when
    /// named with WGPU_ADAPTER_NAME).
    #[default]
    Auto,
    Cpu,
    Gpu,
}

/// A backend and how to build it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BackendChoice {
    pub backend: Backend,
    /// CPU threads; None: all cores.
    pub threads: Option<usize>,
    /// The GPU's shaders compute the CPU path's floats bit for bit where
    /// the platform allows (Vulkan), else the driver may fuse (docs/EXACTNESS.md).
    pub gpu_exact: bool,
    pub gpu: GpuOptions,
}

impl Default for BackendChoice {
    fn default() -> BackendChoice {
        BackendChoice {
            backend: Backend::Auto,
            threads: None,
            gpu_exact: true,
            gpu: GpuOptions::default(),
        }
    }
}

impl BackendChoice {
    /// The CPU path on `threads` threads (None: all cores).
    pub fn cpu(threads: Option<usize>) -> BackendChoice {
        BackendChoice {
            backend: Backend::Cpu,
            threads,
            ..BackendChoice::default()
        }
    }

    /// The evaluator of `model`; where `auto` falls back to the CPU path,
    /// a warning on standard error says why.
    pub fn evaluator(&self, model: Model) -> Result<Box<dyn Evaluator>> {
        let (evaluator, fallback) = self.evaluator_and_fallback(model)?;
        if let Some(why) = fallback {
            eprintln!("gpu-align: warning: {why}; running on the CPU path");
        }
        Ok(evaluator)
    }

    /// The evaluator of `model`, and why `auto` fell back to the CPU path
    /// where it did: no adapter, only a software one, or a GPU that cannot
    /// run the model.
    pub fn evaluator_and_fallback(
        &self,
        model: Model,
    ) -> Result<(Box<dyn Evaluator>, Option<String>)> {
        let cpu = |model| -> Result<Box<dyn Evaluator>> {
            Ok(Box::new(CpuEvaluator::new(model, self.threads)?))
        };
        let gpu = |ctx, model| -> Result<Box<dyn Evaluator>> {
            Ok(Box::new(GpuEvaluator::with_options(ctx, model, self.gpu)?))
        };
        match self.backend {
            Backend::Cpu => Ok((cpu(model)?, None)),
            Backend::Gpu => Ok((gpu(GpuContext::new(self.gpu_exact)?, model)?, None)),
            Backend::Auto => {
                let why = match GpuContext::new(self.gpu_exact) {
                    Ok(ctx) if ctx.preferred_over_cpu() => match gpu(ctx, model.clone()) {
                        Ok(g) => return Ok((g, None)),
                        Err(e) => e.to_string(),
                    },
                    Ok(ctx) => format!("only a software adapter ({})", ctx.describe()),
                    Err(e) => e.to_string(),
                };
                Ok((cpu(model)?, Some(why)))
            }
        }
    }
}
