//! What the commands run on top of the evaluator: post-evaluation,
//! step-by-step traces, polarisation against group size and throughput
//! measurements.

pub mod bench;
pub mod compare;
pub mod correlation;
pub mod polarisation;
pub mod post_evaluation;
pub mod replay;
pub mod scaling;
pub mod trace;
pub mod tracking;
