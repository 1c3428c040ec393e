use std::io::Write;

use super::args::{Backend, BackendArgs, ModelArgs, OutputArgs};
use gpu_align::experiments::bench::measure;

#[derive(clap::Args)]
pub struct Args {
    /// Group counts to measure (`640,8192` or `640 8192`).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = [640, 8192],
          value_parser = clap::value_parser!(u64).range(1..))]
    groups: Vec<u64>,
    /// Backends to measure, in turn (`cpu,gpu` or `cpu gpu`).
    #[arg(long = "backends", value_enum, value_delimiter = ',', num_args = 1.., default_values_t = [Backend::Cpu, Backend::Gpu])]
    backends: Vec<Backend>,
    /// Timed evaluations per size (after one warm-up); the median is reported.
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// CPU threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let mut out = args.output.open()?;
    let mut results = vec![];
    for &backend in &args.backends {
        let mut evaluator = BackendArgs {
            backend,
            threads: args.threads,
        }
        .evaluator(model.clone())?;
        for &groups in &args.groups {
            let m = measure(&model, evaluator.as_mut(), groups as usize, args.repeats)?;
            if !args.json {
                writeln!(
                    out,
                    "{:<48} {:>7} groups  N = {}  T = {}  {:>8.3} s  {:>8.2} M robot-steps/s",
                    m.backend,
                    m.groups,
                    m.robots,
                    m.steps,
                    m.median_seconds,
                    m.robot_steps_per_second / 1e6
                )?;
                out.flush()?;
            }
            results.push(m);
        }
    }
    if args.json {
        serde_json::to_writer_pretty(&mut out, &results)?;
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}
