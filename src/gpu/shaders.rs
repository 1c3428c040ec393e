//! The WGSL sources. WGSL has no includes: the stage files are joined into
//! one module (module-scope declarations may come in any order), after the
//! model's constants.

use super::ThreadLayout;
use crate::model::Model;

/// What every thread layout's module holds.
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

/// The entry points of the layouts for N ≤ 32 (`run_robots`, `run_groups`),
/// of the workgroup layout (`run_workgroup`), and the swarm layout's phases.
const NARROW: (&str, &str) = ("narrow.wgsl", include_str!("../../shaders/narrow.wgsl"));
const WIDE: (&str, &str) = ("wide.wgsl", include_str!("../../shaders/wide.wgsl"));
const SWARM: (&str, &str) = ("swarm.wgsl", include_str!("../../shaders/swarm.wgsl"));

const STAGE_TESTS: (&str, &str) = (
    "stage_tests.wgsl",
    include_str!("../../shaders/stage_tests.wgsl"),
);

/// A WGSL literal of exactly `x` (Rust prints the shortest decimal that
/// reads back as the same f32, and naga reads it correctly rounded).
fn f32_literal(x: f32) -> String {
    format!("{x:?}f")
}

/// The model as WGSL constants, ahead of the stage files. N fixes every
/// loop over a group's robots to a constant bound, so it unrolls and the
/// per-robot arrays stay in registers; the parameters fold into the code
/// instead of being loaded at every step, and so does the geometry when
/// `with_geometry` (narrow.wgsl; wide.wgsl reads it from a buffer).
pub fn model_constants(model: &Model, with_geometry: bool) -> String {
    let p = &model.params;
    let n = p.robots;
    let bearings: Vec<String> = p
        .sensor_bearing_rad
        .iter()
        .map(|&b| f32_literal(b))
        .collect();
    let mut s =
        format!("// The model, written by src/gpu/shaders.rs.\nconst ROBOTS: u32 = {n}u;\n");
    s += &format!(
        "const PARAMS = Params({}u, {}u, {}u, {}u, {}, {}, {}, {}, {}u, {}u, {}, {}, {}, {}, {}u, array<f32, 8>({}));\n",
        p.robots,
        p.medium,
        p.fitness_pairs,
        p.fitness_measure,
        f32_literal(p.range_m),
        f32_literal(p.distance_noise_m),
        f32_literal(p.bearing_noise_rad),
        f32_literal(p.motor_noise),
        p.motor_noise_kind,
        p.emission,
        f32_literal(p.input_rate),
        f32_literal(p.max_wheel_speed_m_s),
        f32_literal(p.axle_m),
        f32_literal(p.dt_s),
        p.received_message,
        bearings.join(", ")
    );
    if !with_geometry {
        return s;
    }
    let (pairs, places) = model.geometry.dense();
    let pairs: Vec<String> = pairs
        .iter()
        .map(|q| {
            format!(
                "Pair({}, {}, {}, {}u)",
                f32_literal(q.distance_m),
                f32_literal(q.bearing_rad),
                f32_literal(q.loss_probability),
                q.flags
            )
        })
        .collect();
    s += &format!(
        "const PAIRS = array<Pair, {}>({});\n",
        n * n,
        pairs.join(", ")
    );
    let places: Vec<String> = places.iter().map(|k| format!("{k}u")).collect();
    s += &format!(
        "const RANK_OF = array<u32, {}>({});\n",
        n * n,
        places.join(", ")
    );
    s
}

fn join<'a>(
    model: &Model,
    with_geometry: bool,
    files: impl IntoIterator<Item = &'a (&'a str, &'a str)>,
) -> String {
    let mut source = model_constants(model, with_geometry);
    for (name, text) in files {
        source += &format!("// ---- shaders/{name}\n{text}\n");
    }
    source
}

/// The module with `layout`'s kernel for `model`.
pub fn trial_source(model: &Model, layout: ThreadLayout) -> String {
    match layout {
        ThreadLayout::Robots | ThreadLayout::Groups => {
            join(model, true, STAGES.iter().chain([&NARROW]))
        }
        ThreadLayout::Workgroup => join(model, false, STAGES.iter().chain([&WIDE])),
        ThreadLayout::Swarm => join(model, false, STAGES.iter().chain([&SWARM])),
    }
}

/// The narrow module plus the one-stage entry points of the cross-check tests.
pub fn stage_test_source(model: &Model) -> String {
    join(model, true, STAGES.iter().chain([&NARROW, &STAGE_TESTS]))
}
