//! `gpu_align._native`: the model and its evaluators for Python. The
//! Python package (python/gpu_align/) wraps this with docstrings, type
//! hints and the pandas option; everything that runs the model is here.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use gpu_align::evaluator::groups_on_trials;
use gpu_align::experiments::polarisation::{polarisation_of, DEFAULT_THRESHOLD_RAD};
use gpu_align::experiments::trace::trace;
use gpu_align::model::genotype::{Shape, GENES};
use gpu_align::{Backend, BackendChoice, Config, Error, Evaluator, Genotype, Group, TrialKey};

/// Model errors are the caller's (ValueError), files the system's
/// (OSError), sizes past the machine's memory MemoryError, and the GPU's
/// RuntimeError.
fn py_error(e: Error) -> PyErr {
    match e {
        Error::Io { .. } => PyOSError::new_err(e.to_string()),
        Error::TooLarge(_) => PyMemoryError::new_err(e.to_string()),
        Error::Gpu(_) | Error::NoAdapter(_) | Error::DoesNotFit(_) => {
            PyRuntimeError::new_err(e.to_string())
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Where a call runs, as the CLI's --backend.
fn parse_backend(name: &str) -> PyResult<Backend> {
    match name {
        "auto" => Ok(Backend::Auto),
        "cpu" => Ok(Backend::Cpu),
        "gpu" => Ok(Backend::Gpu),
        _ => Err(PyValueError::new_err(format!(
            "backend must be \"auto\", \"cpu\" or \"gpu\", not {name:?}"
        ))),
    }
}

/// The evaluators a Model has made so far, one per backend choice (the
/// library's factory makes them; `auto` falls back to the CPU path quietly).
struct Evaluators {
    made: Vec<(BackendChoice, Box<dyn Evaluator>)>,
    /// The GPU's shaders: exact (bit for bit the CPU path) or fused.
    gpu_exact: bool,
}

impl Evaluators {
    fn get(
        &mut self,
        model: &gpu_align::Model,
        backend: Backend,
        threads: Option<usize>,
    ) -> PyResult<&mut dyn Evaluator> {
        let choice = BackendChoice {
            backend,
            threads,
            gpu_exact: self.gpu_exact,
            ..BackendChoice::default()
        };
        let at = match self.made.iter().position(|(c, _)| *c == choice) {
            Some(at) => at,
            None => {
                let (evaluator, _fallback) = choice
                    .evaluator_and_fallback(model.clone())
                    .map_err(py_error)?;
                self.made.push((choice, evaluator));
                self.made.len() - 1
            }
        };
        Ok(self.made[at].1.as_mut())
    }
}

/// The model of SPEC.md with a config; evaluates, traces and measures
/// polarisation on either backend.
#[pyclass(module = "gpu_align._native", frozen)]
struct Model {
    model: gpu_align::Model,
    evaluators: Mutex<Evaluators>,
}

/// A Python scalar as a TOML value, for a config override.
fn toml_value(key: &str, value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(b) = value.extract::<bool>() {
        return Ok(toml::Value::Boolean(b));
    }
    if let Ok(i) = value.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = value.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = value.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(list) = value.cast::<PyList>() {
        let items = list
            .iter()
            .map(|item| toml_value(key, &item))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    Err(PyValueError::new_err(format!(
        "{key}: a bool, number, string or list, not {}",
        value.get_type().name()?
    )))
}

/// (P, L) genes in [0, 1] from a float32 or float64 array, L the genes of
/// a network of `shape`: the one conversion to f32 happens here, straight
/// into the genotypes.
fn genotypes(genes: &Bound<'_, PyAny>, shape: Shape) -> PyResult<Vec<Genotype>> {
    fn rows<T: numpy::Element + Copy>(
        array: PyReadonlyArray2<'_, T>,
        length: usize,
        to_f32: impl Fn(T) -> f32,
    ) -> PyResult<Vec<Vec<f32>>> {
        let view = array.as_array();
        if view.ncols() != length {
            return Err(PyValueError::new_err(format!(
                "genes must have shape (P, {length}) or ({length},), not {:?}",
                array.shape()
            )));
        }
        Ok(view
            .rows()
            .into_iter()
            .map(|row| row.iter().map(|&g| to_f32(g)).collect())
            .collect())
    }
    let length = shape.genes();
    let rows = if let Ok(a) = genes.extract::<PyReadonlyArray2<'_, f32>>() {
        rows(a, length, |g| g)?
    } else if let Ok(a) = genes.extract::<PyReadonlyArray2<'_, f64>>() {
        rows(a, length, |g| g as f32)?
    } else {
        return Err(PyValueError::new_err(
            "genes must be a 2-D float32 or float64 array (the Python wrapper converts array-likes)",
        ));
    };
    rows.into_iter()
        .enumerate()
        .map(|(p, genes)| {
            Genotype::shaped(shape, genes)
                .map_err(|e| PyValueError::new_err(format!("genotype {p}: {e}")))
        })
        .collect()
}

/// Trial keys (seed, first_trial + e), refusing a range past u32.
fn keys(seed: u32, first_trial: u32, trials: u32) -> PyResult<Vec<TrialKey>> {
    if trials == 0 {
        return Err(PyValueError::new_err("trials must be at least 1"));
    }
    if first_trial.checked_add(trials - 1).is_none() {
        return Err(PyValueError::new_err(
            "first_trial + trials - 1 must fit in 32 bits",
        ));
    }
    Ok((0..trials)
        .map(|e| TrialKey {
            seed,
            trial: first_trial + e,
        })
        .collect())
}

/// A chunk of an evaluation may take about this long, so that Ctrl-C is
/// seen within about a second.
const CHUNK_TIME: Duration = Duration::from_millis(250);

/// Evaluates `groups` in chunks that grow while they stay short, checking
/// for Python signals between chunks. Each group's fitness depends on
/// nothing else in its batch, so the chunks give the one-batch result.
fn evaluate_in_chunks(
    evaluator: &mut dyn Evaluator,
    genotypes: &[Genotype],
    groups: &[Group],
) -> PyResult<Vec<f32>> {
    let mut fitness = Vec::with_capacity(groups.len());
    let mut size = 256;
    let mut rest = groups;
    while !rest.is_empty() {
        let (chunk, after) = rest.split_at(size.min(rest.len()));
        let start = Instant::now();
        fitness.extend(evaluator.evaluate(genotypes, chunk).map_err(py_error)?);
        if start.elapsed() < CHUNK_TIME / 2 {
            size *= 2;
        }
        rest = after;
        Python::attach(|py| py.check_signals())?;
    }
    Ok(fitness)
}

impl Model {
    /// Runs `f` on the evaluator of `backend` with the GIL released, one
    /// call at a time per Model.
    fn with_evaluator<T: Send>(
        &self,
        py: Python<'_>,
        backend: Backend,
        threads: Option<usize>,
        f: impl FnOnce(&mut dyn Evaluator) -> PyResult<T> + Send,
    ) -> PyResult<T> {
        py.detach(|| {
            let mut evaluators = self.evaluators.lock().unwrap();
            f(evaluators.get(&self.model, backend, threads)?)
        })
    }
}

#[pymethods]
impl Model {
    /// `config`: a TOML file's path, a dict of sections (as the TOML), or
    /// None for the defaults; `overrides`: dotted keys to values;
    /// `gpu_exact`: the GPU computes the CPU path's floats bit for bit
    /// (True, on Vulkan) or lets the driver fuse multiply-adds (False).
    #[new]
    #[pyo3(signature = (config = None, overrides = None, gpu_exact = true))]
    fn new(
        config: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
        gpu_exact: bool,
    ) -> PyResult<Model> {
        // A dict config is the defaults with its sections' keys as dotted
        // overrides; the keyword overrides come after, so they win.
        let mut table = toml::Table::new();
        let base = match config {
            Some(c) if c.is_instance_of::<PyDict>() => {
                for (section, values) in c.cast::<PyDict>()?.iter() {
                    let section: String = section.extract()?;
                    let values = values.cast::<PyDict>().map_err(|_| {
                        PyValueError::new_err(format!("config section {section:?} must be a dict"))
                    })?;
                    for (key, value) in values.iter() {
                        let key = format!("{section}.{}", key.extract::<String>()?);
                        let value = toml_value(&key, &value)?;
                        table.insert(key, value);
                    }
                }
                Config::default()
            }
            Some(path) => Config::read(&path.extract::<std::path::PathBuf>()?).map_err(py_error)?,
            None => Config::default(),
        };
        for (key, value) in overrides.into_iter().flat_map(|o| o.iter()) {
            let key: String = key.extract()?;
            let value = toml_value(&key, &value)?;
            table.insert(key, value);
        }
        let config = base.with_overrides(&table).map_err(PyValueError::new_err)?;
        Ok(Model {
            model: gpu_align::Model::new(config).map_err(py_error)?,
            evaluators: Mutex::new(Evaluators {
                made: vec![],
                gpu_exact,
            }),
        })
    }

    /// The resolved config as TOML.
    fn config_toml(&self) -> String {
        self.model.config.to_toml()
    }

    #[getter]
    fn robots(&self) -> u32 {
        self.model.params.robots
    }

    /// L, the genes of this model's genotypes (SPEC §11).
    #[getter]
    fn genes(&self) -> usize {
        self.model.shape.genes()
    }

    #[getter]
    fn steps(&self) -> u32 {
        self.model.steps()
    }

    /// What `backend` runs on: "cpu, 2 threads, avx2", or the GPU adapter.
    #[pyo3(signature = (backend = "auto", threads = None))]
    fn describe(&self, py: Python<'_>, backend: &str, threads: Option<usize>) -> PyResult<String> {
        let backend = parse_backend(backend)?;
        self.with_evaluator(py, backend, threads, |e| Ok(e.describe()))
    }

    /// F_e of every genotype (rows of `genes`) on trials (seed,
    /// first_trial + e), e < trials: float32 of shape (P, trials).
    #[pyo3(signature = (genes, seed = 1, first_trial = 0, trials = 8, backend = "auto", threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        genes: &Bound<'py, PyAny>,
        seed: u32,
        first_trial: u32,
        trials: u32,
        backend: &str,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let backend = parse_backend(backend)?;
        let genotypes = genotypes(genes, self.model.shape)?;
        let keys = keys(seed, first_trial, trials)?;
        let groups = groups_on_trials(genotypes.len(), &keys);
        let count = genotypes.len();
        let fitness = self.with_evaluator(py, backend, threads, |e| {
            evaluate_in_chunks(e, &genotypes, &groups)
        })?;
        let array = numpy::ndarray::Array2::from_shape_vec((count, trials as usize), fitness)
            .expect("one fitness per group, genotype-major");
        Ok(array.into_pyarray(py))
    }

    /// One trial of one genotype, step by step: a dict of column name to
    /// 1-D array, a row per robot and step (the columns of `gpu-align trace`).
    #[pyo3(signature = (genes, seed = 1, trial = 0, backend = "auto"))]
    fn trace<'py>(
        &self,
        py: Python<'py>,
        genes: &Bound<'py, PyAny>,
        seed: u32,
        trial: u32,
        backend: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let backend = parse_backend(backend)?;
        let genotype = one(genotypes(genes, self.model.shape)?)?;
        let t = self.with_evaluator(py, backend, None, |e| {
            trace(&self.model, e, &genotype, TrialKey { seed, trial }).map_err(py_error)
        })?;
        let out = PyDict::new(py);
        let rows = &t.rows;
        macro_rules! column {
            ($($name:ident),*) => {$(
                out.set_item(
                    stringify!($name),
                    rows.iter().map(|r| r.$name).collect::<Vec<_>>().into_pyarray(py),
                )?;
            )*};
        }
        column!(step, robot, heading, emitted, m1, m2, m3, s1, s2, s3, s4, s5, s6, s7, s8);
        column!(in1, in2, in3, senders, command, spread, polarisation);
        // The columns a config has, as the CLI's trace writes them: the
        // latched sector (heading messages), the centre and blocked
        // (drive, SPEC §10), I_S (range sensing), P (proximity) and o_s
        // (the speed output; SPEC §11).
        macro_rules! present {
            ($($name:ident),*) => {$(
                if rows.first().is_some_and(|r| r.$name.is_some()) {
                    let values = rows.iter().map(|r| r.$name.unwrap_or_default());
                    out.set_item(stringify!($name), values.collect::<Vec<_>>().into_pyarray(py))?;
                }
            )*};
        }
        present!(sector, x, y, blocked);
        present!(i_s1, i_s2, i_s3, i_s4, i_s5, i_s6, i_s7, i_s8);
        present!(p1, p2, p3, p4, p5, p6, p7, p8, speed);
        Ok(out)
    }

    /// Mean polarisation ± standard error at every simulated second over
    /// `trials` trials (seed, first_trial + k): a dict with arrays
    /// "second", "mean", "sem", and the mean F_e ("fitness", "fitness_sem")
    /// and negotiation time in seconds ("negotiation_s", None if never).
    #[pyo3(signature = (genes, seed = 1, first_trial = 0, trials = 30, threshold = DEFAULT_THRESHOLD_RAD, backend = "auto", tracking_deg = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn polarisation<'py>(
        &self,
        py: Python<'py>,
        genes: &Bound<'py, PyAny>,
        seed: u32,
        first_trial: u32,
        trials: u32,
        threshold: f64,
        backend: &str,
        tracking_deg: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let backend = parse_backend(backend)?;
        let genotype = one(genotypes(genes, self.model.shape)?)?;
        keys(seed, first_trial, trials)?;
        if !(threshold.is_finite() && threshold > 0.0) {
            return Err(PyValueError::new_err(format!(
                "threshold must be a positive number of radians, got {threshold}"
            )));
        }
        if !(tracking_deg.is_finite() && (0.0..=180.0).contains(&tracking_deg)) {
            return Err(PyValueError::new_err(format!(
                "tracking_deg must be a number of degrees in [0, 180], got {tracking_deg}"
            )));
        }
        let result = self.with_evaluator(py, backend, None, |evaluator| {
            polarisation_of(
                &self.model,
                evaluator,
                &genotype,
                seed,
                first_trial,
                trials,
                threshold,
                tracking_deg,
            )
            .map_err(py_error)
        })?;
        let out = PyDict::new(py);
        let column =
            |f: fn(&(f64, f64, f64)) -> f64| result.series.iter().map(f).collect::<Vec<f64>>();
        out.set_item("second", column(|s| s.0).into_pyarray(py))?;
        out.set_item("mean", column(|s| s.1).into_pyarray(py))?;
        out.set_item("sem", column(|s| s.2).into_pyarray(py))?;
        out.set_item("fitness", result.fitness.0)?;
        out.set_item("fitness_sem", result.fitness.1)?;
        out.set_item("negotiation_s", result.negotiation_s)?;
        Ok(out)
    }
}

fn one(mut genotypes: Vec<Genotype>) -> PyResult<Genotype> {
    if genotypes.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "one genotype wanted, got {}",
            genotypes.len()
        )));
    }
    Ok(genotypes.remove(0))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add("GENES", GENES)?;
    // The CLI's model flags as keywords (`heading_noise`), each with its key.
    let flags: std::collections::BTreeMap<String, &str> = gpu_align::config::FLAGS
        .iter()
        .map(|f| (f.flag.replace('-', "_"), f.key))
        .collect();
    m.add("FLAGS", flags)?;
    Ok(())
}
