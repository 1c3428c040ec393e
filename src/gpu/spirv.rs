//! The modules of the exact path: WGSL compiled to SPIR-V here (naga, as
//! wgpu would) with every floating-point operation decorated
//! `NoContraction`, then handed to the driver as it is (wgpu's passthrough).
//!
//! Without the decoration a Vulkan driver may fuse a multiply and an add
//! into one FMA, and Mesa also treats such operations as free to rewrite
//! (its "inexact" algebra: `(x + c) − c` became `x` on lavapipe, `x / c`
//! may become `x · (1/c)`). With it every operation is rounded as the
//! source says, as the CPU path computes it, so the two give the same bits
//! (the cross-check tests hold them to it). Where the passthrough is not
//! offered the shaders go through wgpu's own compilation and agree to
//! rounding only.

use crate::error::{Error, Result};

/// SPIR-V opcodes (the SPIR-V specification, §3.52).
mod op {
    pub const DECORATE: u32 = 71;
    pub const MEMBER_DECORATE: u32 = 72;
    pub const DECORATION_GROUP: u32 = 73;
    pub const GROUP_DECORATE: u32 = 74;
    pub const GROUP_MEMBER_DECORATE: u32 = 75;
    pub const DECORATE_ID: u32 = 332;
    pub const DECORATE_STRING: u32 = 5632;
    pub const MEMBER_DECORATE_STRING: u32 = 5633;
    /// The arithmetic a driver may contract or reassociate: OpFNegate,
    /// OpFAdd, OpFSub, OpFMul, OpFDiv, OpFRem, OpFMod, OpVectorTimesScalar,
    /// OpMatrixTimesScalar, OpVectorTimesMatrix, OpMatrixTimesVector,
    /// OpMatrixTimesMatrix, OpOuterProduct, OpDot.
    pub const FLOAT_ARITHMETIC: [u32; 14] = [
        127, 129, 131, 133, 136, 140, 141, 142, 143, 144, 145, 146, 147, 148,
    ];
    pub const NO_CONTRACTION: u32 = 42;
}

/// `entry` of the WGSL `source` as SPIR-V words, every float operation
/// `NoContraction`, and the entry point's workgroup size. `checked`: with
/// bounds checks and loop bounding, as `wgpu::ShaderRuntimeChecks::checked`.
pub fn compile(source: &str, entry: &str, checked: bool) -> Result<(Vec<u32>, [u32; 3])> {
    use naga::back::spv;
    use naga::proc::{BoundsCheckPolicies, BoundsCheckPolicy};
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| Error::Gpu(format!("{entry}: {}", e.emit_to_string(source))))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| Error::Gpu(format!("{entry}: {}", e.emit_to_string(source))))?;
    let workgroup_size = module
        .entry_points
        .iter()
        .find(|e| e.name == entry)
        .ok_or_else(|| Error::Gpu(format!("no entry point {entry}")))?
        .workgroup_size;
    let policy = if checked {
        BoundsCheckPolicy::Restrict
    } else {
        BoundsCheckPolicy::Unchecked
    };
    let options = spv::Options {
        flags: spv::WriterFlags::empty(),
        bounds_check_policies: BoundsCheckPolicies {
            index: policy,
            buffer: policy,
            image_load: policy,
            binding_array: BoundsCheckPolicy::Unchecked,
        },
        force_loop_bounding: checked,
        emit_int_div_checks: checked,
        ..Default::default()
    };
    let pipeline = spv::PipelineOptions {
        shader_stage: naga::ShaderStage::Compute,
        entry_point: entry.to_owned(),
    };
    let mut words = spv::write_vec(&module, &info, &options, Some(&pipeline))
        .map_err(|e| Error::Gpu(format!("{entry}: {e}")))?;
    no_contraction(&mut words);
    Ok((words, workgroup_size))
}

/// Decorates the result of every float operation of `words` (a SPIR-V
/// module) `NoContraction`, among the module's other decorations.
pub fn no_contraction(words: &mut Vec<u32>) {
    const HEADER: usize = 5;
    let mut results = vec![];
    let mut end_of_annotations = None;
    let mut i = HEADER;
    while i < words.len() {
        let (count, opcode) = ((words[i] >> 16) as usize, words[i] & 0xFFFF);
        match opcode {
            op::DECORATE
            | op::MEMBER_DECORATE
            | op::DECORATION_GROUP
            | op::GROUP_DECORATE
            | op::GROUP_MEMBER_DECORATE
            | op::DECORATE_ID
            | op::DECORATE_STRING
            | op::MEMBER_DECORATE_STRING => end_of_annotations = Some(i + count),
            // Result type, then result id.
            o if op::FLOAT_ARITHMETIC.contains(&o) => results.push(words[i + 2]),
            _ => {}
        }
        i += count.max(1);
    }
    let at = end_of_annotations.expect("a module with bindings has decorations");
    let decorations = results
        .iter()
        .flat_map(|&id| [(3 << 16) | op::DECORATE, id, op::NO_CONTRACTION]);
    words.splice(at..at, decorations);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_float_operation_is_decorated_once() {
        let source = "@group(0) @binding(0) var<storage, read_write> v: array<f32>;
            @compute @workgroup_size(4) fn main(@builtin(global_invocation_id) id: vec3<u32>) {
                v[id.x] = v[id.x] * 2.5 + v[id.x + 1u] / 3.0 - 1.0;
            }";
        let (words, size) = compile(source, "main", false).unwrap();
        assert_eq!(size, [4, 1, 1]);
        let decorated = words
            .windows(3)
            .filter(|w| w[0] == (3 << 16) | op::DECORATE && w[2] == op::NO_CONTRACTION)
            .count();
        // One multiply, one divide, one add, one subtract.
        assert_eq!(decorated, 4);
    }
}
