//! SPEC §4: σ(x) = 1 / (1 + e^(−x)) in f32, with an exp accurate to a few ulps.
//!
//! The exp is branch-free straight-line f32 arithmetic (Cody–Waite range
//! reduction and Cephes' degree-6 polynomial) so that a loop over lanes of
//! it vectorises; libm's expf is a call per value. Its error is within
//! 2 ulp over the whole range the CTRNN can reach (tested below), inside
//! the 3 + 2|x| ulp that WGSL allows its built-in `exp`.
//!
//! Twin: `exp_twin` in shaders/ctrnn.wgsl, operation for operation (the
//! shader rounds n with `round`, which gives the n of the 1.5·2^23 trick
//! below for every |x·log2 e| < 2^22), so the GPU path computes the same
//! bits where its arithmetic is exact (src/gpu/spirv.rs).

/// The exp's constants, named for its twins (shaders/ctrnn.wgsl, and the
/// C controller of `gpu-align export`, src/export/).
pub mod exp_constants {
    /// The range x is clamped to.
    pub const LOW: f32 = -87.3;
    pub const HIGH: f32 = 88.3;
    pub const LOG2_E: f32 = std::f32::consts::LOG2_E;
    /// 1.5 · 2^23: adding it rounds to an integer, held in the low mantissa bits.
    pub const ROUND: f32 = 12_582_912.0;
    /// ln 2 in two parts (Cody–Waite).
    pub const LN2_HI: f32 = 0.693_359_4;
    pub const LN2_LO: f32 = -2.121_944_4e-4;
    /// Cephes' polynomial, highest degree first; its last coefficient,
    /// 5.0000001201e-1, rounds to 0.5 in f32.
    pub const POLY: [f32; 6] = [
        1.987_569_1e-4,
        1.398_199_9e-3,
        8.333_452e-3,
        4.166_579_6e-2,
        1.666_666_5e-1,
        0.5,
    ];
}

/// e^x for x in [−87.3, 88.3]; outside, x is clamped there first, so
/// e^x never overflows and never underflows to 0 (σ's tails are then
/// 5e-39 rather than denormal or 0, far below anything a threshold sees).
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    use exp_constants::*;
    let x = x.clamp(LOW, HIGH);
    let t = x * LOG2_E + ROUND;
    let n = t - ROUND;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let mut p = POLY[0];
    p = p * r + POLY[1];
    p = p * r + POLY[2];
    p = p * r + POLY[3];
    p = p * r + POLY[4];
    p = p * r + POLY[5];
    let y = p * (r * r) + r + 1.0;
    let exponent = (t.to_bits() as i32 - ROUND.to_bits() as i32 + 127) as u32;
    y * f32::from_bits(exponent << 23)
}

#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(approx: f32, exact: f64) -> f64 {
        let e = exact as f32;
        let ulp = (f32::from_bits(e.to_bits() + 1) - e) as f64;
        (approx as f64 - exact).abs() / ulp
    }

    #[test]
    fn exp_is_within_two_ulp() {
        let mut worst = (0.0, 0.0f32);
        let n = 2_000_000;
        for i in 0..=n {
            let x = -87.0 + 175.0 * i as f32 / n as f32;
            let u = ulps(exp(x), (x as f64).exp());
            if u > worst.0 {
                worst = (u, x);
            }
        }
        assert!(worst.0 <= 2.0, "{} ulp at x = {}", worst.0, worst.1);
    }

    #[test]
    fn sigmoid_fixed_points() {
        assert_eq!(sigmoid(0.0), 0.5);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(sigmoid(200.0), 1.0);
        assert!(sigmoid(-200.0) < 1e-38);
        assert!(sigmoid(3.0) > 0.95 && sigmoid(-3.0) < 0.05);
    }
}
