//! SPEC §5 step 4: the robot turns on the spot. Twin: shaders/kinematics.wgsl.

use std::f32::consts::TAU;

use super::lanes::{F32s, U32s};
use crate::model::params::NOISE_MULTIPLICATIVE;
use crate::model::random::unit;
use crate::model::Params;

/// The command c' of SPEC §5 step 4: command `command` with motor noise
/// from draws `x`, added to it or scaling it (SPEC §9.8), clamped to
/// [−1, 1]. Twin: `noisy_command` in shaders/kinematics.wgsl.
#[inline(always)]
pub fn noisy_command(params: &Params, command: F32s, x: U32s) -> F32s {
    let one = F32s::splat(1.0);
    let noise = (x.map_f32(unit) * 2.0 - one) * params.motor_noise;
    let c = if params.motor_noise_kind == NOISE_MULTIPLICATIVE {
        command * (one + noise)
    } else {
        command + noise
    };
    // f32::clamp(−1, 1): a NaN stays NaN.
    let minus_one = F32s::splat(-1.0);
    let c = c.lt(minus_one).select(minus_one, c);
    c.gt(one).select(one, c)
}

/// The headings after one step of wheel commands `command` ∈ [−1, 1] (right
/// wheel; the left is its opposite), with motor noise from draws `x`:
/// added to the command, or scaling it (SPEC §9.8). Lane by lane, in the
/// vector unit: every branch is a select.
#[inline(always)]
pub fn turn(params: &Params, heading: F32s, command: F32s, x: U32s) -> F32s {
    let c = noisy_command(params, command, x);
    let omega = ((c * 2.0) * params.max_wheel_speed_m_s) / params.axle_m;
    let theta = heading + omega * params.dt_s;
    let theta = theta.lt(F32s::splat(0.0)).select(theta + TAU, theta);
    theta.ge(F32s::splat(TAU)).select(theta - TAU, theta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, MotorNoise};
    use crate::cpu::lanes::LANES;

    /// One lane's heading after `turn`.
    fn turn1(p: &Params, heading: f32, command: f32, x: u32) -> f32 {
        turn(
            p,
            F32s::splat(heading),
            F32s::splat(command),
            U32s::splat(x),
        )
        .0[0]
    }

    #[test]
    fn stays_in_zero_two_pi() {
        let p = Params::new(&Config::default());
        for (h, c, x) in [
            (0.0, -1.0, 0u32),
            (TAU - 1e-7, 1.0, u32::MAX),
            (1e-9, -0.01, 0x8000_0000),
        ] {
            let theta = turn1(&p, h, c, x);
            assert!((0.0..TAU).contains(&theta), "{h} {c} -> {theta}");
        }
    }

    #[test]
    fn full_command_turns_at_the_wheel_limit() {
        let p = Params::new(&Config::default());
        // u = 0.5 exactly: no noise.
        let theta = turn1(&p, 1.0, 1.0, 0x8000_0000);
        let expected = 1.0 + 2.0 * 0.128 / 0.053 * 0.2;
        assert!((theta - expected).abs() < 1e-6);
        // Noise is ±0.1 of the command at most and is clamped to [−1, 1].
        let still = turn1(&p, 1.0, 0.0, 0);
        assert!((still - (1.0 - 0.2 * 0.128 / 0.053 * 0.2)).abs() < 1e-6);
        assert_eq!(turn1(&p, 1.0, 1.0, u32::MAX), theta);
    }

    #[test]
    fn multiplicative_noise_leaves_a_still_robot_still() {
        let mut config = Config::default();
        config.controller.motor_noise_kind = crate::config::MotorNoise::Multiplicative;
        let p = Params::new(&config);
        assert_eq!(turn1(&p, 1.0, 0.0, 0), 1.0);
        // At half speed the noise is ±10 % of the command: 0.5 · 0.9 at u = 0.
        let slow = turn1(&p, 1.0, 0.5, 0);
        assert!((slow - (1.0 + 2.0 * 0.45 * 0.128 / 0.053 * 0.2)).abs() < 1e-6);
    }

    #[test]
    fn the_selects_are_the_branches() {
        // SPEC §5 step 4 written with branches, one robot at a time.
        fn branches(p: &Params, heading: f32, command: f32, x: u32) -> f32 {
            let noise = p.motor_noise * (2.0 * unit(x) - 1.0);
            let c = if p.motor_noise_kind == NOISE_MULTIPLICATIVE {
                command * (1.0 + noise)
            } else {
                command + noise
            }
            .clamp(-1.0, 1.0);
            let mut theta = heading + ((2.0 * c) * p.max_wheel_speed_m_s) / p.axle_m * p.dt_s;
            if theta < 0.0 {
                theta += TAU;
            }
            if theta >= TAU {
                theta -= TAU;
            }
            theta
        }
        let mut config = Config::default();
        let mut draw = 1u32;
        for kind in [MotorNoise::Additive, MotorNoise::Multiplicative] {
            config.controller.motor_noise_kind = kind;
            let p = Params::new(&config);
            for _ in 0..2000 {
                let lanes: [u32; 3 * LANES] = std::array::from_fn(|_| {
                    draw = crate::model::random::pcg4d([draw, 7, 0, 0])[0];
                    draw
                });
                let heading = F32s(std::array::from_fn(|l| TAU * unit(lanes[l])));
                // Commands past ±1 and exactly at it, and NaN.
                let command = F32s(std::array::from_fn(|l| match lanes[LANES + l] % 7 {
                    0 => 1.0,
                    1 => -1.0,
                    2 => f32::NAN,
                    _ => 3.0 * unit(lanes[LANES + l]) - 1.5,
                }));
                let x = U32s(std::array::from_fn(|l| lanes[2 * LANES + l]));
                let all = turn(&p, heading, command, x);
                for l in 0..LANES {
                    let one = branches(&p, heading.0[l], command.0[l], x.0[l]);
                    assert_eq!(all.0[l].to_bits(), one.to_bits(), "{kind:?} lane {l}");
                }
            }
        }
    }
}
