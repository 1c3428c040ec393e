//! SPEC §2–3: sensor choice, occlusion, deafness, collisions, the nearest
//! sender's message and latching, on hand-built states with the noise and
//! loss turned off (and, for the loss, on).

use std::f32::consts::{FRAC_PI_2, PI};

use gpu_align::config::{Layout, Medium, Message};
use gpu_align::cpu::channel::{
    compass_noise, heading_message, nearest_sensor, receive_each, wrap_pi, Candidate,
};
use gpu_align::cpu::lanes::{F32s, U32s, LANES};
use gpu_align::cpu::random::KeyLanes;
use gpu_align::cpu::robot::RobotLanes;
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
    receive_each(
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
        receive_each(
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

/// SPEC §3 "Heading messages": the Gray codes of sectors 0..8.
const GRAY: [u32; 8] = [0b000, 0b001, 0b011, 0b010, 0b110, 0b111, 0b101, 0b100];

#[test]
fn a_heading_message_is_the_gray_coded_sector_of_the_relative_heading() {
    // Neighbouring sectors differ in one input, 7 and 0 too.
    for k in 0..8 {
        assert_eq!(GRAY[k], (k ^ (k >> 1)) as u32);
        assert_eq!((GRAY[k] ^ GRAY[(k + 1) % 8]).count_ones(), 1);
    }
    // Each sector's centre and both sides of each boundary (k·45° − 22.5°),
    // from receivers facing anywhere: sector 0 is aligned, sectors count
    // counter-clockwise.
    for receiver in [0.0f32, 1.0, 3.0, 5.5, 6.25] {
        for k in 0..8 {
            let centre = deg(45.0 * k as f32);
            let boundary = deg(45.0 * k as f32 - 22.5);
            let at = |rel: f32| {
                let mut sender = receiver + rel;
                sender = sender.rem_euclid(std::f32::consts::TAU);
                heading_message(sender, receiver, 0.0)
            };
            assert_eq!(at(centre), GRAY[k], "sector {k} from {receiver}");
            assert_eq!(at(boundary + deg(0.01)), GRAY[k], "above boundary {k}");
            assert_eq!(
                at(boundary - deg(0.01)),
                GRAY[(k + 7) % 8],
                "below boundary {k}"
            );
        }
    }
    // The boundary itself belongs to the sector above it: δ = k·π/4 in
    // f32 exactly, by headings whose difference is exact.
    let quarter = std::f32::consts::FRAC_PI_4;
    let eighth = std::f32::consts::FRAC_PI_8;
    assert_eq!(heading_message(quarter - eighth, 0.0, 0.0), GRAY[1]);
    assert_eq!(heading_message(0.0, eighth, 0.0), GRAY[0]);
    assert_eq!(heading_message(0.0, eighth + 1e-3, 0.0), GRAY[7]);
    // δ = −1 ulp: adding 2π rounds to 2π exactly, which the second loop
    // takes back to 0.
    let just_past = f32::from_bits(eighth.to_bits() + 1);
    assert_eq!(heading_message(0.0, just_past, 0.0), GRAY[0]);
    // The wraps: below 0 twice (difference −2π and noise −π), at and past
    // 2π, and δ within an ulp of 2π, where δ·4/π rounds to 8: sector 7.
    assert_eq!(
        heading_message(0.0, 6.25, -3.0),
        GRAY[4],
        "−530.0° is 190.0°"
    );
    assert_eq!(heading_message(6.25, 0.0, 3.0), GRAY[4], "530.0° is 170.0°");
    assert_eq!(heading_message(6.2, 0.1, 0.0), GRAY[0], "−10.5°");
    assert_eq!(heading_message(0.1, 6.2, 0.0), GRAY[0], "+10.5°");
    assert_eq!(
        heading_message(0.0, eighth, -std::f32::consts::TAU),
        GRAY[0]
    );
    let mut clamped = 0;
    let mut sender = std::f32::consts::TAU - eighth - 1e-5;
    while sender < std::f32::consts::TAU - eighth + 1e-5 {
        let m = heading_message(sender, 0.0, 0.0);
        assert!(m == GRAY[7] || m == GRAY[0], "{sender}: {m}");
        let delta = (sender + eighth) as f64;
        clamped += (delta < std::f64::consts::TAU && m == GRAY[7]) as u32;
        sender = f32::from_bits(sender.to_bits() + 1);
    }
    assert!(clamped > 0);
}

#[test]
fn heading_messages_reach_the_receiver_with_the_pair_draws_compass_noise() {
    // Robots 0 and 1 side by side on the line, noiseless but for the
    // compass: robot 1 sends, robot 0 latches the sector of θ_1 − θ_0 with
    // n_h from pair_draw(key, 3, 0, 1).w, in every lane its own draw.
    let heading_model = |noise: f64| {
        let mut config = noiseless(Layout::Line, 2, Medium::Slotted).config;
        config.channel.message = Message::Heading;
        config.channel.heading_noise = noise;
        Model::new(config).unwrap()
    };
    let (theta_0, theta_1) = (deg(10.0), deg(100.0));
    for noise in [0.0, 30.0, 180.0] {
        let model = heading_model(noise);
        let mut robots = [robot(theta_0), emitting(theta_1, 0b111)];
        channel(&model, &mut robots, &[0, 1]);
        let w = gpu_align::cpu::random::pair_draw(&keys(), 3, 0, 1)[3];
        let mut differ = 0;
        for l in 0..LANES {
            let n_h = compass_noise(&model.params, w.0[l]);
            assert!(n_h.abs() <= deg(noise as f32));
            let want = heading_message(theta_1, theta_0, n_h);
            assert_eq!(robots[0].message_in.0[l], want, "noise {noise}°, lane {l}");
            differ += (want != GRAY[2]) as u32;
        }
        // 90° is sector 2 without noise; ±180° moves most lanes off it.
        if noise == 0.0 {
            assert_eq!(differ, 0);
        } else if noise == 180.0 {
            assert!(differ > 0, "the compass noise never moved a sector");
        }
        // The sensors do not change with the message.
        let mut paper = [robot(theta_0), emitting(theta_1, 0b111)];
        channel(
            &noiseless(Layout::Line, 2, Medium::Slotted),
            &mut paper,
            &[0, 1],
        );
        assert_ne!(paper[0].sensors, U32s::splat(0));
        assert_eq!(robots[0].sensors, paper[0].sensors);
        assert_eq!(paper[0].message_in, U32s::splat(0b111));
        // The held message: nobody emits, M stays.
        let held = robots[0].message_in;
        robots[1].emitting = gpu_align::cpu::lanes::Mask::splat(false);
        robots[0].heading = F32s::splat(deg(250.0));
        channel(&model, &mut robots, &[0, 1]);
        assert_eq!(robots[0].message_in, held);
        assert_eq!(robots[0].sensors, U32s::splat(0));
    }
    // The nearest sender received sets it, as for the network's bits: on
    // the grid of 4, robot 2 (north) before robot 3 (diagonal).
    let mut config = noiseless(Layout::Grid, 4, Medium::Slotted).config;
    config.channel.message = Message::Heading;
    let model = Model::new(config).unwrap();
    let mut robots = [
        robot(0.0),
        robot(0.0),
        emitting(deg(45.0), 0b000),
        emitting(deg(180.0), 0b000),
    ];
    channel(&model, &mut robots, &[0, 1, 2, 3]);
    assert_eq!(robots[0].message_in, U32s::splat(GRAY[1]));
}
