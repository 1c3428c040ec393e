//! SPEC §5 step 4: the robot turns on the spot. Twin: shaders/kinematics.wgsl.

use std::f32::consts::TAU;

use crate::model::params::NOISE_MULTIPLICATIVE;
use crate::model::random::unit;
use crate::model::Params;

/// The heading after one step of wheel command `command` ∈ [−1, 1] (right
/// wheel; the left is its opposite), with motor noise from draw `x`:
/// added to the command, or scaling it (SPEC §9.8).
#[inline(always)]
pub fn turn(params: &Params, heading: f32, command: f32, x: u32) -> f32 {
    let noise = params.motor_noise * (2.0 * unit(x) - 1.0);
    let c = if params.motor_noise_kind == NOISE_MULTIPLICATIVE {
        command * (1.0 + noise)
    } else {
        command + noise
    }
    .clamp(-1.0, 1.0);
    let omega = ((2.0 * c) * params.max_wheel_speed_m_s) / params.axle_m;
    let mut theta = heading + omega * params.dt_s;
    if theta < 0.0 {
        theta += TAU;
    }
    if theta >= TAU {
        theta -= TAU;
    }
    theta
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn stays_in_zero_two_pi() {
        let p = Params::new(&Config::default());
        for (h, c, x) in [
            (0.0, -1.0, 0u32),
            (TAU - 1e-7, 1.0, u32::MAX),
            (1e-9, -0.01, 0x8000_0000),
        ] {
            let theta = turn(&p, h, c, x);
            assert!((0.0..TAU).contains(&theta), "{h} {c} -> {theta}");
        }
    }

    #[test]
    fn full_command_turns_at_the_wheel_limit() {
        let p = Params::new(&Config::default());
        // u = 0.5 exactly: no noise.
        let theta = turn(&p, 1.0, 1.0, 0x8000_0000);
        let expected = 1.0 + 2.0 * 0.128 / 0.053 * 0.2;
        assert!((theta - expected).abs() < 1e-6);
        // Noise is ±0.1 of the command at most and is clamped to [−1, 1].
        let still = turn(&p, 1.0, 0.0, 0);
        assert!((still - (1.0 - 0.2 * 0.128 / 0.053 * 0.2)).abs() < 1e-6);
        assert_eq!(turn(&p, 1.0, 1.0, u32::MAX), theta);
    }

    #[test]
    fn multiplicative_noise_leaves_a_still_robot_still() {
        let mut config = Config::default();
        config.controller.motor_noise_kind = crate::config::MotorNoise::Multiplicative;
        let p = Params::new(&config);
        assert_eq!(turn(&p, 1.0, 0.0, 0), 1.0);
        // At half speed the noise is ±10 % of the command: 0.5 · 0.9 at u = 0.
        let slow = turn(&p, 1.0, 0.5, 0);
        assert!((slow - (1.0 + 2.0 * 0.45 * 0.128 / 0.053 * 0.2)).abs() < 1e-6);
    }
}
