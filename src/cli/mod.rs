//! One module per subcommand; each turns its arguments into library calls.

mod args;
mod bench;
mod compare;
mod config;
mod correlation;
mod devices;
mod evaluate;
mod evolve;
mod export;
mod lift;
mod polarisation;
mod post_evaluate;
mod replay;
mod report;
mod scaling;
mod signals;
mod study;
mod trace;

#[cfg(test)]
mod docs_commands;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    version,
    about = "Evolve and evaluate neuro-controllers for robots' alignment (CPU or GPU)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// The most memory a run may take (512M, 24G) [default: what the OS
    /// reports available]: a size that needs more is refused up front.
    #[arg(long, global = true, value_parser = gpu_align::memory::parse)]
    max_memory: Option<u64>,
}

#[derive(Subcommand)]
enum Command {
    /// Evolve controllers with the paper's GA (SPEC §8), checkpointed every generation.
    Evolve(evolve::Args),
    /// Print the default config (or the one given, validated) as TOML.
    Config(config::Args),
    /// Post-evaluate the best genotype of every generation of a run directory on fresh trials.
    PostEvaluate(post_evaluate::Args),
    /// Polarisation over time for group sizes N, like the paper's Figs. 5–7.
    Polarisation(polarisation::Args),
    /// Polarisation, fitness and negotiation time against group size N, per layout.
    Scaling(scaling::Args),
    /// Heading correlation against distance and time in one swarm: how far alignment reaches.
    Correlation(correlation::Args),
    /// Write one trial as an animated SVG that a browser plays.
    Replay(replay::Args),
    /// Write one self-contained HTML page for a run, a study or a scaling sweep, with a trial player.
    Report(report::Args),
    /// Compare post-evaluated run directories across seeds (Mann–Whitney U, bootstrap CI).
    Compare(compare::Args),
    /// Studies: conditions × seeds from a study file, locally or as a Slurm job array.
    Study(study::Args),
    /// Evaluate genotypes on trials and print F_e per trial and the mean.
    Evaluate(evaluate::Args),
    /// Write one trial step by step as CSV.
    Trace(trace::Args),
    /// Write a genotype's network as a C99 controller for the e-puck.
    Export(export::Args),
    /// Write genotypes of a smaller network as networks of the config's shape that behave as they did (SPEC §11), for `ga.start`.
    Lift(lift::Args),
    /// Measure robot-steps per second of each backend on random generations.
    Bench(bench::Args),
    /// List the GPU adapters wgpu finds, with the limits that size a batch.
    Devices(devices::Args),
}

pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Some(bytes) = cli.max_memory {
        gpu_align::memory::set_limit(bytes);
    }
    match cli.command {
        Command::Evolve(args) => evolve::run(args),
        Command::PostEvaluate(args) => post_evaluate::run(args),
        Command::Polarisation(args) => polarisation::run(args),
        Command::Scaling(args) => scaling::run(args),
        Command::Correlation(args) => correlation::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Export(args) => export::run(args),
        Command::Lift(args) => lift::run(args),
        Command::Report(args) => report::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Study(args) => study::run(args),
        Command::Config(args) => config::run(args),
        Command::Evaluate(args) => evaluate::run(args),
        Command::Trace(args) => trace::run(args),
        Command::Devices(args) => devices::run(args),
        Command::Bench(args) => bench::run(args),
    }
}

/// 2 for what the user can fix (input, config, device choice), 130 for an
/// interrupted run (saved, resumable), 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    use gpu_align::Error;
    match e.downcast_ref::<Error>() {
        Some(Error::Interrupted(_)) => 130,
        Some(Error::Gpu(_) | Error::BadFitness(_)) | None => 1,
        Some(_) => 2,
    }
}
