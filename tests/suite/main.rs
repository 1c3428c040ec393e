//! gpu-align's integration tests; each module names what it checks.

mod careless;
mod channel;
mod cli;
mod ctrnn;
mod curriculum;
mod determinism;
mod drive;
mod evolve;
mod experiments;
mod export;
mod faults;
mod fitness;
mod fuzz;
mod geometry;
mod gpu;
mod gpu_drive;
mod options;
mod report;
mod shaders;
mod study;
mod swarm;
mod tracking;
mod util;
