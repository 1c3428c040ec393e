use std::io::Write;
use std::path::PathBuf;

use super::args::{refuse_existing, ArenaArgs, Backend, BackendArgs, GpuArgs, OutputArgs, Switch};
use gpu_align::config::{value_name, Motion, Setting};
use gpu_align::evaluator::Evaluator;
use gpu_align::experiments::bench::{
    drive_over_spin, fused_over_exact, gpu_over_cpu, measure, Measurement,
};
use gpu_align::gpu::ThreadLayout;
use gpu_align::plots::{Series, SvgChart};
use gpu_align::{Config, Model};

#[derive(clap::Args)]
pub struct Args {
    /// Group counts to measure (`640,8192` or `640 8192`).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = [640, 8192],
          value_parser = clap::value_parser!(u64).range(1..))]
    groups: Vec<u64>,
    /// Instead of --groups: at each N, one batch of ⌈M / N⌉ groups (M robots
    /// in all), so that small groups fill the lanes and a large one runs alone.
    #[arg(long, value_name = "M", conflicts_with = "groups",
          value_parser = clap::value_parser!(u64).range(1..))]
    robots_per_batch: Option<u64>,
    /// How robots move, in turn (`spin,drive`) [default: the config's
    /// arena.motion]; drive rows give their rate over the spin row's.
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1.., conflicts_with = "motion")]
    motions: Vec<Motion>,
    /// Robots per group N to measure, in turn [default: the config's].
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    robots: Vec<u32>,
    /// Backends to measure, in turn (`cpu,gpu` or `cpu gpu`); `gpu` runs each
    /// of --gpu-layouts.
    #[arg(long = "backends", value_enum, value_delimiter = ',', num_args = 1.., default_values_t = [Backend::Cpu, Backend::Gpu])]
    backends: Vec<Backend>,
    /// The GPU kernel's thread layouts to measure [default: robots and
    /// groups up to N = 32, workgroup and swarm above]; a layout is skipped
    /// at the N it does not take.
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1..)]
    gpu_layouts: Vec<ThreadLayout>,
    /// Build the GPU kernel with wgpu's runtime checks.
    #[arg(long)]
    gpu_checks: bool,
    /// The GPU shaders to measure, in turn (`on,off`): `on` the exact ones
    /// (bit for bit the CPU path), `off` the driver's own compilation with
    /// fused multiply-adds. An adapter without the exact path (not Vulkan)
    /// has only `off`: its `on` row is skipped where `off` is measured too.
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1.., default_values_t = [Switch::On, Switch::Off])]
    gpu_exact: Vec<Switch>,
    /// Steps per GPU dispatch instead of what the adapter's limits allow.
    #[arg(long, value_name = "STEPS", value_parser = clap::value_parser!(u32).range(1..))]
    gpu_steps_per_dispatch: Option<u32>,
    /// Timed evaluations per size (after one warm-up); the median is reported.
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also plot robot-steps/s against groups, one line per backend and N (SVG).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// CPU threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Measure copies of this genotype (a file holding one) instead of
    /// random genotypes: a real controller, such as a flock that stays
    /// together where random genotypes scatter (pass its --config too).
    #[arg(long, value_name = "FILE")]
    genotype: Option<PathBuf>,
    #[command(flatten)]
    arena: ArenaArgs,
    #[command(flatten)]
    output: OutputArgs,
}

/// What one row at N = `robots` runs on: a backend, and for the GPU a
/// thread layout. The CPU comes first, so each GPU row finds the CPU row it
/// is compared with.
fn evaluators(args: &Args, robots: u32, motion: Motion) -> Vec<BackendArgs> {
    let gpu_layouts: Vec<ThreadLayout> = if args.gpu_layouts.is_empty() {
        // The layouts for large groups only where the others cannot go;
        // under drive those that run it.
        if motion == Motion::Drive {
            vec![if ThreadLayout::Groups.takes(robots) {
                ThreadLayout::Groups
            } else {
                ThreadLayout::Swarm
            }]
        } else if ThreadLayout::Robots.takes(robots) {
            vec![ThreadLayout::Robots, ThreadLayout::Groups]
        } else {
            vec![ThreadLayout::Workgroup, ThreadLayout::Swarm]
        }
    } else {
        let (taken, skipped): (Vec<ThreadLayout>, Vec<ThreadLayout>) = args
            .gpu_layouts
            .iter()
            .copied()
            .partition(|l| l.takes(robots));
        for layout in skipped {
            eprintln!(
                "gpu-align: note: the {} layout does not take N = {robots}; skipped",
                layout.name()
            );
        }
        taken
    };
    let mut out: Vec<BackendArgs> = vec![];
    for &backend in &args.backends {
        if backend == Backend::Cpu {
            out.push(BackendArgs {
                backend,
                threads: args.threads,
                gpu: GpuArgs::default(),
            });
            continue;
        }
        for &gpu_layout in &gpu_layouts {
            for &gpu_exact in &args.gpu_exact {
                out.push(BackendArgs {
                    backend,
                    threads: args.threads,
                    gpu: GpuArgs {
                        gpu_layout: Some(gpu_layout),
                        gpu_checks: args.gpu_checks,
                        gpu_steps_per_dispatch: args.gpu_steps_per_dispatch,
                        gpu_exact: Some(gpu_exact),
                    },
                });
            }
        }
    }
    out.sort_by_key(|b| b.backend != Backend::Cpu);
    out
}

fn row(m: &Measurement) -> String {
    let mut ratio = m
        .gpu_over_cpu
        .map_or(String::new(), |r| format!("  {r:>6.2}× cpu"));
    if let Some(r) = m.fused_over_exact {
        ratio += &format!("  {r:.2}× exact");
    }
    if let Some(r) = m.drive_over_spin {
        ratio += &format!("  {r:.2}× spin");
    }
    if m.genotypes != "random" {
        ratio += &format!("  genotype {}", m.genotypes);
    }
    format!(
        "{:<9} {:<5} {:<64} {:>6} groups  N = {:<4}  T = {}  {:>8.3} s [{:.3}, {:.3}]  {:>8.2} M robot-steps/s  tables {:.2} s  peak {}{ratio}",
        m.backend,
        m.motion,
        m.adapter,
        m.groups,
        m.robots,
        m.steps,
        m.median_seconds,
        m.min_seconds,
        m.max_seconds,
        m.robot_steps_per_second / 1e6,
        m.tables_seconds,
        m.peak_memory_bytes
            .map_or("?".to_owned(), gpu_align::memory::show)
    )
}

/// Robot-steps/s against the group count, one line per adapter and N; or
/// against N, one line per adapter, when the rows have one group count.
fn plot(rows: &[Measurement], path: &std::path::Path) -> gpu_align::Result<()> {
    // Against N where each N ran one group count.
    let one_size = rows.iter().all(|m| {
        rows.iter()
            .filter(|o| o.robots == m.robots)
            .all(|o| o.groups == m.groups)
    });
    // log2 N when the sizes span more than a few doublings.
    let (smallest, largest) = rows.iter().fold((u32::MAX, 0), |(lo, hi), m| {
        (lo.min(m.robots), hi.max(m.robots))
    });
    let log_n = largest > 64 * smallest;
    // Rows of robots that drive say so.
    let motion = |m: &Measurement| if m.motion == "drive" { ", drive" } else { "" };
    let mut series: Vec<Series> = vec![];
    for m in rows {
        let (label, x) = if one_size {
            let n = m.robots as f64;
            (
                format!("{}{}", m.adapter, motion(m)),
                if log_n { n.log2() } else { n },
            )
        } else {
            (
                format!("{}{}, N = {}", m.adapter, motion(m), m.robots),
                (m.groups as f64).log2(),
            )
        };
        let point = (x, m.robot_steps_per_second / 1e6);
        match series.iter_mut().find(|s| s.label == label) {
            Some(s) => s.points.push(point),
            None => series.push(Series::line(label, vec![point])),
        }
    }
    let title = if rows.iter().all(|m| m.groups == rows[0].groups) {
        format!("Throughput at {} groups", rows[0].groups)
    } else if one_size {
        "Throughput, one batch per N".to_owned()
    } else {
        "Throughput".to_owned()
    };
    SvgChart {
        title: &title,
        x_label: if one_size && log_n {
            "log2 robots per group N"
        } else if one_size {
            "robots per group N"
        } else {
            "log2 groups"
        },
        y_label: "M robot-steps/s",
        y_range: Some((
            0.0,
            1.1 * rows
                .iter()
                .map(|m| m.robot_steps_per_second / 1e6)
                .fold(0.0, f64::max),
        )),
        legend_top: true,
        series,
    }
    .write_svg(path)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(path) = &args.plot {
        refuse_existing(std::slice::from_ref(path), args.output.force)?;
    }
    // The base under --motions (drive where it is one of them, so that a
    // --forward-speed for the drive rows is taken); each row sets its own.
    let base_motion: Vec<Setting> = args
        .motions
        .iter()
        .find(|&&m| m == Motion::Drive)
        .or(args.motions.first())
        .map(|m| Setting::flag("motions", "arena.motion", value_name(m)))
        .into_iter()
        .collect();
    let base = args.arena.config_with_settings(None, &base_motion)?;
    let sizes = if args.robots.is_empty() {
        vec![base.arena.robots]
    } else {
        args.robots.clone()
    };
    let genotype = args
        .genotype
        .as_deref()
        .map(super::args::load_one)
        .transpose()?;
    let mut out = args.output.open(None, "the measurements")?;
    let mut rows = vec![];
    let motions = if args.motions.is_empty() {
        vec![base.arena.motion]
    } else {
        args.motions.clone()
    };
    for (&robots, &motion) in sizes
        .iter()
        .flat_map(|n| motions.iter().map(move |m| (n, m)))
    {
        let start = std::time::Instant::now();
        let model = Model::new(row_config(&args, robots, motion, &motions)?)?;
        let tables_seconds = start.elapsed().as_secs_f64();
        let groups = match args.robots_per_batch {
            Some(m) => vec![m.div_ceil(robots as u64)],
            None => args.groups.clone(),
        };
        for backend in evaluators(&args, robots, motion) {
            let Some(mut evaluator) = open(&args, &backend, &model)? else {
                continue;
            };
            for &groups in &groups {
                let mut m = measure(
                    &model,
                    evaluator.as_mut(),
                    groups as usize,
                    args.repeats,
                    genotype.as_ref(),
                )?;
                if let Some(path) = &args.genotype {
                    m.genotypes = path.display().to_string();
                }
                m.layout = backend.gpu.gpu_layout.map(ThreadLayout::name);
                m.gpu_over_cpu = gpu_over_cpu(&rows, &m);
                m.fused_over_exact = fused_over_exact(&rows, &m);
                m.drive_over_spin = drive_over_spin(&rows, &m);
                m.tables_seconds = tables_seconds;
                if !args.json {
                    writeln!(out, "{}", row(&m))?;
                    out.flush()?;
                }
                rows.push(m);
            }
        }
    }
    if args.json {
        serde_json::to_writer_pretty(&mut out, &rows)?;
        writeln!(out)?;
    }
    out.finish()?;
    if let Some(path) = &args.plot {
        plot(&rows, path)?;
    }
    Ok(())
}

/// The config of one row: the flags at `robots` and `motion`. A
/// --forward-speed is for the drive rows: a spin row beside them runs
/// without it.
fn row_config(
    args: &Args,
    robots: u32,
    motion: Motion,
    motions: &[Motion],
) -> anyhow::Result<Config> {
    let mut settings: Vec<Setting> = args
        .arena
        .settings()
        .into_iter()
        .filter(|s| {
            !(motion == Motion::Spin
                && motions.contains(&Motion::Drive)
                && s.key == "arena.forward_speed")
        })
        .collect();
    settings.push(Setting::flag(
        "motions",
        "arena.motion",
        value_name(&motion),
    ));
    Ok(args
        .arena
        .base_over(Config::default(), Some(robots))?
        .resolve(&settings)?)
}

/// The evaluator of one backend's rows, or None (with a note) where it
/// cannot measure them: a layout past the adapter's workgroup, or exact
/// shaders an adapter does not have while the fused ones are measured too.
fn open(
    args: &Args,
    backend: &BackendArgs,
    model: &Model,
) -> anyhow::Result<Option<Box<dyn Evaluator>>> {
    let wants_exact = backend.gpu.exact();
    let evaluator = match backend.evaluator(model.clone()) {
        Err(e @ gpu_align::Error::DoesNotFit(_)) if backend.backend != Backend::Cpu => {
            eprintln!("gpu-align: note: {e}; skipped");
            return Ok(None);
        }
        evaluator => evaluator?,
    };
    if backend.backend != Backend::Cpu
        && wants_exact
        && !evaluator.exact()
        && args.gpu_exact.contains(&Switch::Off)
    {
        eprintln!(
            "gpu-align: note: {} has no exact shaders (not Vulkan); measured once, as gpu-fused",
            evaluator.describe()
        );
        return Ok(None);
    }
    Ok(Some(evaluator))
}
