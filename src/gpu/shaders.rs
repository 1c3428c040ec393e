//! The WGSL sources. WGSL has no includes: the stage files are joined into
//! one module (module-scope declarations may come in any order).

const STAGES: [(&str, &str); 7] = [
    ("params.wgsl", include_str!("../../shaders/params.wgsl")),
    ("random.wgsl", include_str!("../../shaders/random.wgsl")),
    ("channel.wgsl", include_str!("../../shaders/channel.wgsl")),
    ("ctrnn.wgsl", include_str!("../../shaders/ctrnn.wgsl")),
    (
        "kinematics.wgsl",
        include_str!("../../shaders/kinematics.wgsl"),
    ),
    ("fitness.wgsl", include_str!("../../shaders/fitness.wgsl")),
    ("trial.wgsl", include_str!("../../shaders/trial.wgsl")),
];

const STAGE_TESTS: (&str, &str) = (
    "stage_tests.wgsl",
    include_str!("../../shaders/stage_tests.wgsl"),
);

fn join<'a>(files: impl IntoIterator<Item = &'a (&'a str, &'a str)>) -> String {
    files
        .into_iter()
        .map(|(name, text)| format!("// ---- shaders/{name}\n{text}\n"))
        .collect()
}

/// The module with the `run_steps` kernel.
pub fn trial_source() -> String {
    join(&STAGES)
}

/// The same, plus the one-stage entry points of the cross-check tests.
pub fn stage_test_source() -> String {
    join(STAGES.iter().chain([&STAGE_TESTS]))
}
