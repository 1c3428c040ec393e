//! The WGSL parses and validates with naga, and every struct that crosses
//! to the GPU has the size of its Rust twin.

use gpu_align::gpu::buffers::{Chunk, GroupSpec, RobotState};
use gpu_align::gpu::shaders::{stage_test_source, trial_source};
use gpu_align::gpu::ThreadLayout;
use gpu_align::model::geometry::Pair;
use gpu_align::{model::Params, Network, TrialKey};

fn module(source: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)));
    module
}

#[test]
fn shaders_validate_and_structs_match_their_rust_twins() {
    let m = crate::util::model(
        gpu_align::config::Layout::Ring,
        4,
        gpu_align::config::Medium::Slotted,
    );
    let _ = module(&stage_test_source(&m));
    let _ = module(&trial_source(&m, ThreadLayout::Workgroup));
    let m = module(&trial_source(&m, ThreadLayout::Robots));
    let twins = [
        ("Params", size_of::<Params>()),
        ("Network", size_of::<Network>()),
        ("Pair", size_of::<Pair>()),
        ("TrialKey", size_of::<TrialKey>()),
        ("Robot", size_of::<RobotState>()),
        ("Group", size_of::<GroupSpec>()),
        ("Chunk", size_of::<Chunk>()),
    ];
    for (name, size) in twins {
        let span = m
            .types
            .iter()
            .find_map(|(_, ty)| match (&ty.name, &ty.inner) {
                (Some(n), naga::TypeInner::Struct { span, .. }) if n == name => Some(*span),
                _ => None,
            })
            .unwrap_or_else(|| panic!("no struct {name} in the WGSL"));
        assert_eq!(span as usize, size, "WGSL {name} vs its Rust twin");
    }
    let workgroup = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some("WORKGROUP"))
        .map(|(_, c)| &m.global_expressions[c.init])
        .expect("WORKGROUP is declared");
    assert!(
        matches!(workgroup, naga::Expression::Literal(naga::Literal::U32(n)) if *n == gpu_align::gpu::WORKGROUP),
        "shaders/params.wgsl WORKGROUP is {workgroup:?}, the Rust side says {}",
        gpu_align::gpu::WORKGROUP
    );
}
