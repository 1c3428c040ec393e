//! The model's flags: which config keys every command that takes the
//! model sets from its command line, one row each. The CLI builds its
//! flags from this table, `evolve --resume` refuses each of them, and the
//! Python module takes each flag's name as a keyword: a key added here is
//! a flag everywhere, and an option left out of it is still a config key
//! that files, study conditions and the Python module set.

use clap::builder::PossibleValue;
use clap::ValueEnum;

use super::{Layout, Medium, Message, Motion, Sensing};

/// One model flag: `--flag VALUE` sets the config key `key`.
pub struct Flag {
    /// The dotted config key (`channel.heading_noise`).
    pub key: &'static str,
    /// The flag without its dashes: the key's last part, `_` as `-`.
    pub flag: &'static str,
    /// What `--help` says.
    pub help: &'static str,
    pub value: FlagValue,
}

/// What a flag takes, and so how its text becomes the key's TOML value.
pub enum FlagValue {
    /// One name of a value enum (a TOML string), shown as the first.
    Choice(&'static str, fn() -> Vec<PossibleValue>),
    /// A number (a TOML float), shown in `--help` as this name.
    Float(&'static str),
    /// A whole number (a TOML integer), shown as this name.
    Count(&'static str),
    /// `--flag` alone, or `--flag true|false` (a TOML boolean).
    Switch,
}

/// The names a value enum takes, with their help.
fn choices<E: ValueEnum>() -> Vec<PossibleValue> {
    E::value_variants()
        .iter()
        .filter_map(ValueEnum::to_possible_value)
        .collect()
}

/// Every model flag but N (`--robots`, which commands that sweep N take
/// their own way) and `--config`.
pub const FLAGS: [Flag; 13] = [
    Flag {
        key: "arena.layout",
        flag: "layout",
        help: "Where the robots start (config `arena.layout`; SPEC §1).",
        value: FlagValue::Choice("LAYOUT", choices::<Layout>),
    },
    Flag {
        key: "channel.medium",
        flag: "medium",
        help: "Which candidates are received (config `channel.medium`; SPEC §3).",
        value: FlagValue::Choice("MEDIUM", choices::<Medium>),
    },
    Flag {
        key: "channel.message",
        flag: "message",
        help: "What a signal carries (config `channel.message`; SPEC §3 \"Heading messages\").",
        value: FlagValue::Choice("MESSAGE", choices::<Message>),
    },
    Flag {
        key: "channel.heading_noise",
        flag: "heading-noise",
        help: "Compass noise of heading messages, ±degrees in [0, 180] (config `channel.heading_noise`).",
        value: FlagValue::Float("DEG"),
    },
    Flag {
        key: "arena.steps",
        flag: "steps",
        help: "Trial length T in steps (even; config `arena.steps`).",
        value: FlagValue::Count("STEPS"),
    },
    Flag {
        key: "arena.motion",
        flag: "motion",
        help: "Whether robots turn on the spot or drive while they steer (config `arena.motion`; SPEC §10).",
        value: FlagValue::Choice("MOTION", choices::<Motion>),
    },
    Flag {
        key: "arena.forward_speed",
        flag: "forward-speed",
        help: "Under drive, the forward speed as a fraction of the wheels' top speed, in [0, 1) (config `arena.forward_speed`).",
        value: FlagValue::Float("F"),
    },
    Flag {
        key: "channel.sensing",
        flag: "sensing",
        help: "What a sensor input says of a received signal: that one impinged, or how near its sender sounded (config `channel.sensing`; SPEC §11).",
        value: FlagValue::Choice("SENSING", choices::<Sensing>),
    },
    Flag {
        key: "sensors.proximity_m",
        flag: "proximity-m",
        help: "How far beyond the body the proximity sensors see, metres; 0 = none (config `sensors.proximity_m`; SPEC §11, drive only).",
        value: FlagValue::Float("M"),
    },
    Flag {
        key: "sensors.proximity_noise_m",
        flag: "proximity-noise-m",
        help: "The proximity reading's noise, ±metres (config `sensors.proximity_noise_m`).",
        value: FlagValue::Float("M"),
    },
    Flag {
        key: "sensors.proximity_aperture_deg",
        flag: "proximity-aperture-deg",
        help: "Each proximity sensor's half aperture, degrees in (0, 90] (config `sensors.proximity_aperture_deg`).",
        value: FlagValue::Float("DEG"),
    },
    Flag {
        key: "controller.inter_neurons",
        flag: "inter-neurons",
        help: "H, the network's inter-neurons, 1..=16 (config `controller.inter_neurons`).",
        value: FlagValue::Count("H"),
    },
    Flag {
        key: "controller.speed_output",
        flag: "speed-output",
        help: "A sixth output neuron sets the forward speed (config `controller.speed_output`; drive only).",
        value: FlagValue::Switch,
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Each flag is its key's last part spelt with dashes, names a key of
    /// the default config, and no two rows set one key.
    #[test]
    fn each_flag_spells_its_key() {
        let defaults = toml::Table::try_from(super::super::Config::default()).unwrap();
        for (i, f) in FLAGS.iter().enumerate() {
            let tail = f.key.rsplit('.').next().unwrap();
            assert_eq!(f.flag, tail.replace('_', "-"), "{}", f.key);
            assert!(
                super::super::lookup(&defaults, f.key).is_some(),
                "{} is no key of the default config",
                f.key
            );
            assert!(FLAGS[..i].iter().all(|g| g.key != f.key), "{} twice", f.key);
        }
    }
}
