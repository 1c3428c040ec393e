//! gpu-align's integration tests; each module names what it checks.

mod channel;
mod cli;
mod ctrnn;
mod determinism;
mod evolve;
mod experiments;
mod faults;
mod fitness;
mod fuzz;
mod gpu;
mod shaders;
mod study;
mod util;
