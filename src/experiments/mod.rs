//! What the commands run on top of the evaluator: step-by-step traces and
//! throughput measurements.

pub mod bench;
pub mod trace;
