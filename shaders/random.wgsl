// SPEC §6: every draw inside a trial is pcg4d of where it is used.
// Twin: src/model/random.rs (and src/cpu/random.rs for lanes).

// Mirrors `gpu_align::model::TrialKey`.
struct TrialKey {
    seed: u32,
    trial: u32,
}

const INIT_STEP: u32 = 0xFFFFFFFFu;

fn pcg4d(input: vec4<u32>) -> vec4<u32> {
    var v = input * 1664525u + 1013904223u;
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    v = v ^ (v >> vec4<u32>(16u));
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    return v;
}

// .x motor noise, .y emission slot.
fn robot_draw(key: TrialKey, t: u32, i: u32) -> vec4<u32> {
    return pcg4d(vec4<u32>(key.seed, key.trial, t, (i << 16u) | 0xFFFFu));
}

// .x bearing noise, .y distance noise, .z loss.
fn pair_draw(key: TrialKey, t: u32, r: u32, s: u32) -> vec4<u32> {
    return pcg4d(vec4<u32>(key.seed, key.trial, t, (r << 16u) | s));
}

// SPEC §11: robot r's proximity draw h, the noise of its sensors 4h..4h + 3.
fn prox_draw(key: TrialKey, t: u32, r: u32, h: u32) -> vec4<u32> {
    return pcg4d(vec4<u32>(key.seed, key.trial, t ^ 0x80000000u, (r << 16u) | h));
}

// Uniform in [0, 1) from the top 24 bits.
fn unit(x: u32) -> f32 {
    return f32(x >> 8u) * (1.0 / 16777216.0);
}

// ⌊8u⌋ with u = unit(x): exactly the top 3 bits.
fn slot(x: u32) -> u32 {
    return x >> 29u;
}
