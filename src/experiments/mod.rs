//! What the commands run on top of the evaluator: post-evaluation,
//! step-by-step traces and throughput measurements.

pub mod bench;
pub mod compare;
pub mod polarisation;
pub mod post_evaluation;
pub mod replay;
pub mod trace;
