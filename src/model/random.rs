//! SPEC §6: every draw inside a trial is pcg4d of where it is used.
//! Twin: shaders/random.wgsl.

/// pcg4d (Jarzynski & Olano 2020), all arithmetic wrapping u32.
#[inline(always)]
pub fn pcg4d(v: [u32; 4]) -> [u32; 4] {
    // Plain loops rather than `map`, which may stay out of line in the
    // vectorised callers.
    let mut v = v;
    for x in &mut v {
        *x = x.wrapping_mul(1664525).wrapping_add(1013904223);
    }
    mix(&mut v);
    for x in &mut v {
        *x ^= *x >> 16;
    }
    mix(&mut v);
    v
}

#[inline(always)]
fn mix(v: &mut [u32; 4]) {
    v[0] = v[0].wrapping_add(v[1].wrapping_mul(v[3]));
    v[1] = v[1].wrapping_add(v[2].wrapping_mul(v[0]));
    v[2] = v[2].wrapping_add(v[0].wrapping_mul(v[1]));
    v[3] = v[3].wrapping_add(v[1].wrapping_mul(v[2]));
}

/// The step counter of the draws for the initial headings.
pub const INIT_STEP: u32 = 0xFFFF_FFFF;

/// Which trial a group runs: every random draw of the trial follows from it.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TrialKey {
    pub seed: u32,
    pub trial: u32,
}

impl TrialKey {
    /// Trial `e` of generation `g`, shared by every genotype of it (common random numbers).
    pub fn evolution(seed: u32, generation: u32, trials_per_genotype: u32, e: u32) -> Self {
        TrialKey {
            seed,
            trial: generation * trials_per_genotype + e,
        }
    }

    /// Trial `k` of post-evaluation, disjoint from evolution's by the seed.
    pub fn post_evaluation(seed: u32, k: u32) -> Self {
        TrialKey {
            seed: seed ^ 0x9E37_79B9,
            trial: k,
        }
    }
}

/// The counter word of robot `i`'s own draw.
#[inline(always)]
pub fn robot_counter(i: u32) -> u32 {
    (i << 16) | 0xFFFF
}

/// The counter word of the draw of receiver `r` for sender `s`.
#[inline(always)]
pub fn pair_counter(r: u32, s: u32) -> u32 {
    (r << 16) | s
}

/// `.x` motor noise, `.y` emission slot.
#[inline(always)]
pub fn robot_draw(key: TrialKey, t: u32, i: u32) -> [u32; 4] {
    pcg4d([key.seed, key.trial, t, robot_counter(i)])
}

/// `.x` bearing noise, `.y` distance noise, `.z` loss.
#[inline(always)]
pub fn pair_draw(key: TrialKey, t: u32, r: u32, s: u32) -> [u32; 4] {
    pcg4d([key.seed, key.trial, t, pair_counter(r, s)])
}

/// SPEC §11's `prox_draw(key, t, r, h)` = pcg4d([seed, trial, t ^
/// PROXIMITY_STEP, prox_counter(r, h)]): robot r's draw h ∈ {0, 1}, whose
/// words are the noise of its sensors 4h..4h + 3 (`cpu::random::prox_draws`,
/// shaders/random.wgsl). Bit 31 of the step keeps it apart from every
/// other draw (T < 2³¹ with proximity).
pub const PROXIMITY_STEP: u32 = 0x8000_0000;

#[inline(always)]
pub fn prox_counter(r: u32, h: u32) -> u32 {
    (r << 16) | h
}

/// SPEC §1: θ_i(0) = 2π·u.
#[inline(always)]
pub fn initial_heading(key: TrialKey, i: u32) -> f32 {
    std::f32::consts::TAU * unit(robot_draw(key, INIT_STEP, i)[0])
}

/// Uniform in [0, 1) from the top 24 bits.
#[inline(always)]
pub fn unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The emission slot ⌊8u⌋ with u = unit(x): exactly the top 3 bits of x.
#[inline(always)]
pub fn slot(x: u32) -> u32 {
    x >> 29
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_test_vectors() {
        let cases: [([u32; 4], [u32; 4]); 4] = [
            (
                [0, 0, 0, 0],
                [0x0f02f829, 0x2d568769, 0x32b0c43b, 0xd32548ea],
            ),
            (
                [1, 2, 3, 4],
                [0x3622cd16, 0xf11471d8, 0xe1109b3f, 0x02b94c2f],
            ),
            (
                [0x2a, 7, 0x5db, 0x3ffff],
                [0xe9a65c1e, 0x6764b396, 0xdbf0612f, 0x059605e9],
            ),
            (
                [0xdeadbeef, 0x1e240, 0xffffffff, 0xffff],
                [0x37dd2198, 0x84838a1d, 0x6571519a, 0x6b0b798c],
            ),
        ];
        for (input, output) in cases {
            assert_eq!(pcg4d(input), output, "pcg4d({input:x?})");
        }
    }

    #[test]
    fn slot_is_floor_of_eight_u() {
        for x in (0..=u32::MAX)
            .step_by(65_521)
            .chain([u32::MAX, 0xE000_0000, 0xDFFF_FFFF])
        {
            assert_eq!(slot(x), (8.0 * unit(x)).floor() as u32, "x = {x:#x}");
        }
    }

    #[test]
    fn unit_is_in_zero_one() {
        assert_eq!(unit(0), 0.0);
        assert!(unit(u32::MAX) < 1.0);
    }
}
