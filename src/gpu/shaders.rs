//! The WGSL sources. WGSL has no includes: the stage files are joined into
//! one module (module-scope declarations may come in any order), after the
//! model's constants.

use super::ThreadLayout;
use crate::model::params::{wgsl_constants, WgslField};
use crate::model::{Model, Params};

/// What every thread layout's module holds.
const STAGES: [(&str, &str); 8] = [
    ("params.wgsl", include_str!("../../shaders/params.wgsl")),
    ("random.wgsl", include_str!("../../shaders/random.wgsl")),
    ("channel.wgsl", include_str!("../../shaders/channel.wgsl")),
    ("ctrnn.wgsl", include_str!("../../shaders/ctrnn.wgsl")),
    (
        "kinematics.wgsl",
        include_str!("../../shaders/kinematics.wgsl"),
    ),
    ("fitness.wgsl", include_str!("../../shaders/fitness.wgsl")),
    ("motion.wgsl", include_str!("../../shaders/motion.wgsl")),
    ("trial.wgsl", include_str!("../../shaders/trial.wgsl")),
];

/// The entry points of the layouts for N ≤ 32 (`run_robots`, `run_groups`),
/// of the workgroup layout (`run_workgroup`), and the swarm layout's phases.
const NARROW: (&str, &str) = ("narrow.wgsl", include_str!("../../shaders/narrow.wgsl"));
const WIDE: (&str, &str) = ("wide.wgsl", include_str!("../../shaders/wide.wgsl"));
const SWARM: (&str, &str) = ("swarm.wgsl", include_str!("../../shaders/swarm.wgsl"));
/// The swarm layout's phases under drive (SPEC §10).
const SWARM_DRIVE: (&str, &str) = (
    "swarm_drive.wgsl",
    include_str!("../../shaders/swarm_drive.wgsl"),
);

const STAGE_TESTS: (&str, &str) = (
    "stage_tests.wgsl",
    include_str!("../../shaders/stage_tests.wgsl"),
);

/// The largest N whose geometry narrow.wgsl takes as constants. Folded,
/// it ran lavapipe's `groups` and `robots` layouts 12–15 % faster at N = 4
/// than read from a buffer; but a table of N² constant pairs indexed at
/// run time compiles slowly, in minutes at N = 32 (docs/PERFORMANCE.md,
/// "The first run on a fresh machine").
const FOLDED_GEOMETRY_ROBOTS: u32 = 8;

/// The model as WGSL, ahead of the stage files: `Params` and its
/// selectors from src/model/params.rs, this model's values, and its
/// network's shape (INPUTS, INTERS, OUTPUTS: SPEC §11), and how often
/// flock-cluster takes C (CLUSTER_EVERY). N fixes
/// every loop over a group's robots to a constant bound, so it unrolls and
/// the per-robot arrays stay in registers; the parameters fold into the
/// code instead of being loaded at every step. WORKGROUP is the
/// invocations per workgroup: ⌊WORKGROUP / N⌋ whole groups in
/// `run_robots`, WORKGROUP groups in `run_groups`.
pub fn model_constants(model: &Model) -> String {
    let p = &model.params;
    format!(
        "// The model, written by src/gpu/shaders.rs.\n{}{}const PARAMS = {};\nconst ROBOTS: u32 = {}u;\nconst WORKGROUP: u32 = {}u;\n\
         const INPUTS: u32 = {}u;\nconst INTERS: u32 = {}u;\nconst OUTPUTS: u32 = {}u;\n\
         const CLUSTER_EVERY: u32 = {}u;\n",
        Params::wgsl_struct(),
        wgsl_constants(),
        p.wgsl_value(),
        p.robots,
        super::WORKGROUP,
        model.shape.inputs,
        model.shape.inters,
        model.shape.outputs,
        crate::model::motion::CLUSTER_EVERY,
    )
}

/// narrow.wgsl's `pairs` and `rank_of`, receiver r and sender s at r·N + s:
/// private copies of constant tables up to `FOLDED_GEOMETRY_ROBOTS`
/// robots (a const array cannot be indexed at run time cheaply: naga
/// copies it to a local at every access), else bindings 7 and 8, uploaded
/// by src/gpu/kernel.rs either way.
fn narrow_geometry(model: &Model) -> String {
    let n = model.params.robots;
    let centres: Vec<String> = model
        .start_centres()
        .iter()
        .map(|p| format!("vec2<f32>({}, {})", p.x.literal(), p.y.literal()))
        .collect();
    let centres = format!(
        "var<private> start_centres: array<vec2<f32>, {n}> = array<vec2<f32>, {n}>({});\n\
         fn start_centre(r: u32) -> vec2<f32> {{\n    return start_centres[r];\n}}\n",
        centres.join(", ")
    );
    centres + &narrow_tables(model)
}

/// `narrow_geometry`'s pair tables.
fn narrow_tables(model: &Model) -> String {
    let n = model.params.robots;
    if n > FOLDED_GEOMETRY_ROBOTS {
        return "@group(0) @binding(7) var<storage, read> pairs: array<Pair>;\n\
                @group(0) @binding(8) var<storage, read> rank_of: array<u32>;\n"
            .into();
    }
    let (pairs, places) = model.geometry.dense();
    let pairs: Vec<String> = pairs
        .iter()
        .map(|q| {
            format!(
                "Pair({}, {}, {}, {})",
                q.distance_m.literal(),
                q.bearing_rad.literal(),
                q.loss_probability.literal(),
                q.flags.literal()
            )
        })
        .collect();
    let places: Vec<String> = places.iter().map(|k| format!("{k}u")).collect();
    format!(
        "var<private> pairs: array<Pair, {0}> = array<Pair, {0}>({1});\n\
         var<private> rank_of: array<u32, {0}> = array<u32, {0}>({2});\n",
        n * n,
        pairs.join(", "),
        places.join(", ")
    )
}

fn join<'a>(model: &Model, files: impl IntoIterator<Item = &'a (&'a str, &'a str)>) -> String {
    let mut source = model_constants(model);
    for (name, text) in files {
        source += &format!("// ---- shaders/{name}\n{text}\n");
    }
    source
}

/// The module with `layout`'s kernel for `model`.
pub fn trial_source(model: &Model, layout: ThreadLayout) -> String {
    match layout {
        ThreadLayout::Robots | ThreadLayout::Groups => {
            join(model, STAGES.iter().chain([&NARROW])) + &narrow_geometry(model)
        }
        ThreadLayout::Workgroup => join(model, STAGES.iter().chain([&WIDE])),
        ThreadLayout::Swarm if model.drives() => {
            join(model, STAGES.iter().chain([&SWARM, &SWARM_DRIVE]))
                + &format!(
                    "const BUCKETS: u32 = {}u;\n",
                    crate::model::motion::buckets(model.params.robots)
                )
        }
        ThreadLayout::Swarm => join(model, STAGES.iter().chain([&SWARM])),
    }
}

/// The narrow module plus the one-stage entry points of the cross-check tests.
pub fn stage_test_source(model: &Model) -> String {
    join(model, STAGES.iter().chain([&NARROW, &STAGE_TESTS])) + &narrow_geometry(model)
}
