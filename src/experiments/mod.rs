//! What the commands run on top of the evaluator: step-by-step traces (and,
//! later, evolution and post-evaluation).

pub mod trace;
