//! The WGSL parses and validates with naga, and every struct that crosses
//! to the GPU has the size of its Rust twin.

use gpu_align::gpu::buffers::{network_bytes, robot_state_bytes, Chunk, GroupSpec};
use gpu_align::gpu::shaders::{stage_test_source, trial_source};
use gpu_align::gpu::ThreadLayout;
use gpu_align::model::geometry::Pair;
use gpu_align::{model::Params, TrialKey};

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
    let shape = m.shape;
    let m = module(&trial_source(&m, ThreadLayout::Robots));
    let twins = [
        ("Params", size_of::<Params>()),
        ("Network", network_bytes(shape) as usize),
        ("Pair", size_of::<Pair>()),
        ("TrialKey", size_of::<TrialKey>()),
        ("Robot", robot_state_bytes(shape) as usize),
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
    // Params is generated from src/model/params.rs: the same fields in the
    // same order at the same offsets.
    let members: Vec<(String, usize)> = m
        .types
        .iter()
        .find_map(|(_, ty)| match (&ty.name, &ty.inner) {
            (Some(n), naga::TypeInner::Struct { members, .. }) if n == "Params" => Some(
                members
                    .iter()
                    .map(|f| (f.name.clone().unwrap_or_default(), f.offset as usize))
                    .collect(),
            ),
            _ => None,
        })
        .expect("Params is declared");
    let rust: Vec<(String, usize)> = Params::FIELDS
        .iter()
        .map(|&(name, offset)| (name.to_owned(), offset))
        .collect();
    assert_eq!(members, rust, "WGSL Params against src/model/params.rs");
}

/// `PARAMS` in the WGSL is the model's `Params`, value for value: naga
/// evaluates the generated constant expression, and every field reads back
/// with the bits of the Rust side.
#[test]
fn the_wgsl_params_constant_holds_the_models_values() {
    let mut config = gpu_align::Config::default();
    config.channel.heading_noise = 12.5;
    config.controller.input_tau_s = Some(0.3);
    config.channel.received_message = Some(5);
    let model = gpu_align::Model::new(config).unwrap();
    let m = module(&trial_source(&model, ThreadLayout::Robots));
    let (_, constant) = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some("PARAMS"))
        .expect("PARAMS is declared");
    let mut words = vec![];
    flatten(&m, constant.init, &mut words);
    let rust: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&model.params));
    assert_eq!(
        words, rust,
        "PARAMS against the model's Params, word by word"
    );
}

/// The 32-bit words of a constant expression of scalars, structs and arrays, in order.
fn flatten(m: &naga::Module, e: naga::Handle<naga::Expression>, words: &mut Vec<u32>) {
    match &m.global_expressions[e] {
        naga::Expression::Literal(naga::Literal::U32(x)) => words.push(*x),
        naga::Expression::Literal(naga::Literal::F32(x)) => words.push(x.to_bits()),
        naga::Expression::Compose { components, .. } => {
            for &c in components {
                flatten(m, c, words);
            }
        }
        other => panic!("unexpected expression in PARAMS: {other:?}"),
    }
}
