//! SPEC §2–3: sensor choice, occlusion, deafness, collisions, the nearest
//! sender's message and latching, on hand-built states with the noise and
//! loss turned off (and, for the loss, on).

use std::f32::consts::{FRAC_PI_2, PI};

use gpu_align::config::{Layout, Medium};
use gpu_align::cpu::channel::{nearest_sensor, receive, wrap_pi, Candidate};
use gpu_align::cpu::lanes::{F32s, U32s, LANES};
use gpu_align::cpu::random::KeyLanes;
use gpu_align::cpu::trial::RobotLanes;
use gpu_align::Model;

use crate::util::{emitting, noiseless, robot};

fn keys() -> KeyLanes {
    KeyLanes {
        seed: U32s(std::array::from_fn(|l| 1 + l as u32)),
        trial: U32s(std::array::from_fn(|l| 9 + 3 * l as u32)),
    }
}

/// Runs the channel of step 3 with the given emission slots.
fn channel(model: &Model, robots: &mut [RobotLanes], slots: &[u32]) {
    let slots: Vec<U32s> = slots.iter().map(|&k| U32s::splat(k)).collect();
    let mut scratch = vec![Candidate::default(); robots.len()];
    receive(
        &model.params,
        &model.geometry,
        &keys(),
        3,
        &slots,
        robots,
        &mut scratch,
    );
}

fn deg(d: f32) -> f32 {
    d.to_radians()
}

#[test]
fn sensor_at_each_bearing_and_at_the_boundaries() {
    let b = gpu_align::model::Params::new(&gpu_align::Config::default()).sensor_bearing_rad;
    // Straight at each sensor.
    for (i, &alpha) in b.iter().enumerate() {
        assert_eq!(nearest_sensor(alpha, &b), i as u32);
    }
    // A sender 90° to the left is seen by S6 (paper §4).
    assert_eq!(nearest_sensor(FRAC_PI_2, &b), 5);
    // Dead ahead S1 and S8 tie: the lower index wins.
    assert_eq!(nearest_sensor(0.0, &b), 0);
    assert_eq!(nearest_sensor(1e-6, &b), 7);
    assert_eq!(nearest_sensor(-1e-6, &b), 0);
    // S1 (−17°) | S2 (−50°) at −33.5°; S3 (−90°) | S4 (−150°) at −120°.
    assert_eq!(nearest_sensor(deg(-33.4), &b), 0);
    assert_eq!(nearest_sensor(deg(-33.6), &b), 1);
    assert_eq!(nearest_sensor(deg(-119.9), &b), 2);
    assert_eq!(nearest_sensor(deg(-120.1), &b), 3);
    // Behind: S4 (−150°) | S5 (+150°) at ±180°, across the wrap.
    assert_eq!(nearest_sensor(deg(179.9), &b), 4);
    assert_eq!(nearest_sensor(deg(-179.9), &b), 3);
    assert_eq!(nearest_sensor(PI, &b), 4);
    // S7 (+50°) | S8 (+17°) at +33.5°.
    assert_eq!(nearest_sensor(deg(33.6), &b), 6);
    assert_eq!(nearest_sensor(deg(33.4), &b), 7);
}

#[test]
fn wrap_pi_lands_in_the_half_open_range() {
    let wrap = |phi: f32| wrap_pi(F32s::splat(phi)).0[0];
    assert_eq!(wrap(-PI), PI);
    assert_eq!(wrap(PI), PI);
    assert!((wrap(-2.5 * PI) + 0.5 * PI).abs() < 1e-5);
    assert!((wrap(1.5 * PI) + 0.5 * PI).abs() < 1e-5);
}

#[test]
fn the_bearing_picks_the_sensor() {
    let model = noiseless(Layout::Line, 2, Medium::Ideal);
    // Robot 1 sits east of robot 0. Robot 0 faces north: the signal comes from its right (S3, −90°).
    let mut robots = [robot(FRAC_PI_2), emitting(0.0, 0)];
    channel(&model, &mut robots, &[0, 1]);
    assert_eq!(robots[0].sensors, U32s::splat(1 << 2));
    // Facing south: from its left, S6.
    let mut robots = [robot(3.0 * FRAC_PI_2), emitting(0.0, 0)];
    channel(&model, &mut robots, &[0, 1]);
    assert_eq!(robots[0].sensors, U32s::splat(1 << 5));
    // The silent robot 0 sends nothing to robot 1.
    assert_eq!(robots[1].sensors, U32s::splat(0));
}

#[test]
fn a_line_of_three_hides_its_ends_from_each_other() {
    let model = noiseless(Layout::Line, 3, Medium::Ideal);
    let mut robots = [robot(0.0), robot(0.0), emitting(0.0, 0b101)];
    channel(&model, &mut robots, &[0, 1, 2]);
    assert_eq!(
        robots[0].sensors,
        U32s::splat(0),
        "robot 1 blocks the line of sight"
    );
    assert_eq!(robots[0].message_in, U32s::splat(0));
    assert_ne!(robots[1].sensors, U32s::splat(0));
    assert_eq!(robots[1].message_in, U32s::splat(0b101));
}

#[test]
fn a_sender_is_deaf_only_in_its_own_slot() {
    for medium in [Medium::Ideal, Medium::HalfDuplex, Medium::Slotted] {
        let model = noiseless(Layout::Line, 2, medium);
        // Both emit; robot 0 in slot 3. Robot 1 in the same slot, then in another.
        for (slot1, heard) in [(3, medium == Medium::Ideal), (4, true)] {
            let mut robots = [emitting(0.0, 0b001), emitting(0.0, 0b110)];
            channel(&model, &mut robots, &[3, slot1]);
            let got = robots[0].sensors != U32s::splat(0);
            assert_eq!(got, heard, "{medium:?}, sender in slot {slot1}");
            assert_eq!(
                robots[0].message_in,
                U32s::splat(if heard { 0b110 } else { 0 })
            );
        }
        // A silent receiver hears a sender in any slot.
        let mut robots = [robot(0.0), emitting(0.0, 0b110)];
        channel(&model, &mut robots, &[3, 3]);
        assert_eq!(robots[0].message_in, U32s::splat(0b110), "{medium:?}");
    }
}

#[test]
fn signals_in_the_same_slot_collide_when_slotted() {
    // A 2×2 grid: robot 0 at the origin hears 1 (east), 2 (north), 3 (diagonal).
    for medium in [Medium::HalfDuplex, Medium::Slotted] {
        let model = noiseless(Layout::Grid, 4, medium);
        let mut robots = [
            robot(0.0),
            emitting(0.0, 1),
            emitting(0.0, 2),
            emitting(0.0, 3),
        ];
        // 1 and 2 share slot 5; 3 is alone in slot 6.
        channel(&model, &mut robots, &[0, 5, 5, 6]);
        let heard_east = robots[0].sensors.bit(0).any() || robots[0].sensors.bit(7).any();
        if medium == Medium::Slotted {
            assert!(
                !heard_east,
                "the collided signal from robot 1 sets no sensor bit"
            );
            assert_eq!(
                robots[0].message_in,
                U32s::splat(3),
                "only robot 3 gets through"
            );
            assert_eq!(
                robots[0].sensors,
                U32s::splat(1 << 6),
                "robot 3 at +45° is seen by S7"
            );
            assert_eq!(robots[0].senders, U32s::splat(1 << 3), "heard from 3 only");
        } else {
            assert!(heard_east);
            // Robots 1 and 2 are equally near; the lower index ranks first.
            assert_eq!(robots[0].message_in, U32s::splat(1));
            assert_eq!(
                robots[0].senders,
                U32s::splat(0b1110),
                "heard from 1, 2 and 3"
            );
        }
    }
}

#[test]
fn the_message_comes_from_the_nearest_sender_and_is_latched() {
    let model = noiseless(Layout::Grid, 4, Medium::Slotted);
    // Robot 3 (diagonal) and robot 2 (north) send different messages in different slots.
    let mut robots = [
        robot(0.0),
        robot(0.0),
        emitting(0.0, 0b010),
        emitting(0.0, 0b111),
    ];
    channel(&model, &mut robots, &[0, 1, 2, 3]);
    assert_eq!(robots[0].message_in, U32s::splat(0b010));
    assert_eq!(
        robots[0].sensors,
        U32s::splat((1 << 5) | (1 << 6)),
        "S6 (north) and S7 (north-east)"
    );
    // The content ablation: the same reception, every message read as 0b101.
    let mut config = model.config.clone();
    config.channel.received_message = Some(0b101);
    let ablated = Model::new(config).unwrap();
    let mut heard = [
        robot(0.0),
        robot(0.0),
        emitting(0.0, 0b010),
        emitting(0.0, 0b111),
    ];
    channel(&ablated, &mut heard, &[0, 1, 2, 3]);
    assert_eq!(heard[0].message_in, U32s::splat(0b101));
    assert_eq!(heard[0].sensors, robots[0].sensors);
    assert_eq!(heard[0].senders, robots[0].senders);
    // Nobody emits: the sensors clear, the message stays.
    for r in robots.iter_mut() {
        r.emitting = gpu_align::cpu::lanes::Mask::splat(false);
    }
    channel(&model, &mut robots, &[0, 1, 2, 3]);
    assert_eq!(robots[0].sensors, U32s::splat(0));
    assert_eq!(robots[0].senders, U32s::splat(0));
    assert_eq!(robots[0].message_in, U32s::splat(0b010));
}

/// Robot 0, silent, listens to robot 1 over `steps` steps (LANES lanes each):
/// the fraction of signals it picks up.
fn heard_fraction(model: &Model, steps: u32) -> f64 {
    let mut heard = 0;
    for t in 0..steps {
        let mut robots = [robot(0.0), emitting(0.0, 0)];
        let slots = [U32s::splat(0), U32s::splat(1)];
        let mut scratch = vec![Candidate::default(); 2];
        receive(
            &model.params,
            &model.geometry,
            &keys(),
            t,
            &slots,
            &mut robots,
            &mut scratch,
        );
        heard += robots[0].sensors.0.iter().filter(|&&s| s != 0).count();
    }
    heard as f64 / (LANES as u32 * steps) as f64
}

#[test]
fn losses_follow_the_distance() {
    // With the spec's loss, two robots 25 cm apart lose half the signals, 1 cm apart 1%.
    for (spacing, expected) in [(0.01, 0.01), (0.25, 0.50), (0.13, 0.255)] {
        let mut config = noiseless(Layout::Line, 2, Medium::Ideal).config;
        config.channel.loss_near = 0.01;
        config.channel.loss_far = 0.5;
        config.channel.range_m = 0.3;
        config.arena.spacing_m = spacing;
        let lost = 1.0 - heard_fraction(&Model::new(config).unwrap(), 4000);
        assert!((lost - expected).abs() < 0.015, "{spacing} m: lost {lost}");
    }
}

#[test]
fn range_is_checked_with_distance_noise() {
    // 26 cm apart: out of range without noise, sometimes in range with ±2.5 cm.
    let mut config = noiseless(Layout::Line, 2, Medium::Ideal).config;
    config.arena.spacing_m = 0.26;
    assert_eq!(
        heard_fraction(&Model::new(config.clone()).unwrap(), 1000),
        0.0
    );
    config.channel.distance_noise_m = 0.025;
    // P(26 cm + n < 25 cm) = P(n < −1 cm) = 0.3.
    let p = heard_fraction(&Model::new(config).unwrap(), 1000);
    assert!((p - 0.3).abs() < 0.03, "{p}");
}
