//! `gpu-align`: parses the command line, runs it, maps errors to exit codes
//! (2: bad input or an unusable device, 1: anything else).

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gpu-align: {e:#}");
            ExitCode::from(cli::exit_code(&e))
        }
    }
}
