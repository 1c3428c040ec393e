//! Every parser a user can feed, fuzzed with proptest: genotype JSON,
//! config TOML and overrides, checkpoints, study files, sizes, and the
//! command line's numbers. Each input parses to something valid or is a
//! clean error (exit 2 for the binary); none panics, hangs or allocates
//! without bound. `PROPTEST_CASES` sets the cases per property (CI runs
//! the default below; a longer run once is in the note).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use gpu_align::config::Setting;
use gpu_align::evolution::checkpoint;
use gpu_align::study::Study;
use gpu_align::{Config, Genotype, Model};
use proptest::prelude::*;

use super::util::HANG_GUARD;

fn fresh(name: &str) -> std::path::PathBuf {
    super::util::fresh("fuzz", name)
}

fn cases(default: u32) -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(default);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Tokens that break parsers: numbers at and past every limit, non-numbers.
const TOKENS: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "3",
    "7",
    "8",
    "255",
    "65535",
    "65536",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "0.5",
    "-0.0",
    "\"x\"",
    "[]",
    "{}",
    "true",
    "\"\"",
    "[1, 2]",
    "1_000",
    "0x10",
];

/// `text` with each edit applied: (where, what) replaces a byte, inserts a
/// token, or cuts the text there.
fn mutated(text: &str, edits: &[(usize, usize, u8)]) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    for &(at, kind, byte) in edits {
        let at = at % (bytes.len() + 1);
        match kind % 4 {
            0 => {
                if at < bytes.len() {
                    bytes[at] = byte;
                }
            }
            1 => {
                let token = TOKENS[byte as usize % TOKENS.len()].as_bytes();
                bytes.splice(at..at, token.iter().copied());
            }
            2 => bytes.truncate(at.max(bytes.len() / 2)),
            _ => {
                if at < bytes.len() {
                    bytes.remove(at);
                }
            }
        }
    }
    bytes
}

fn edits() -> impl Strategy<Value = Vec<(usize, usize, u8)>> {
    prop::collection::vec((any::<usize>(), any::<usize>(), any::<u8>()), 1..6)
}

fn genotype_json() -> String {
    let genes: Vec<String> = (0..182)
        .map(|i| format!("{}", (i % 10) as f32 / 9.0))
        .collect();
    format!("[{{\"genes\": [{}]}}]", genes.join(", "))
}

proptest! {
    #![proptest_config(cases(256))]

    #[test]
    fn genotype_files(edits in edits(), raw in prop::collection::vec(any::<u8>(), 0..64)) {
        let path = fresh("genotype.json");
        for bytes in [mutated(&genotype_json(), &edits), raw.clone()] {
            std::fs::write(&path, &bytes).unwrap();
            match Genotype::load_all(&path) {
                Ok(list) => prop_assert!(list.iter().all(|g| g.genes().len() == 182
                    && g.genes().iter().all(|x| (0.0..=1.0).contains(x)))),
                Err(e) => prop_assert!(e.to_string().contains("genotype.json"), "{e}"),
            }
        }
    }

    #[test]
    fn config_files_and_overrides(edits in edits(), key in 0usize..64, token in 0usize..64) {
        let text = Config::default().to_toml();
        if let Ok(text) = String::from_utf8(mutated(&text, &edits)) {
            check_config(Config::from_toml(&text));
        }
        // One override, as study files and Python give them.
        let keys: Vec<String> = Config::default()
            .to_toml()
            .lines()
            .scan(String::new(), |section, line| {
                if let Some(s) = line.strip_prefix('[') {
                    *section = s.trim_end_matches(']').to_owned();
                    Some(None)
                } else {
                    Some(line.split_once(" = ").map(|(k, _)| format!("{section}.{k}")))
                }
            })
            .flatten()
            .collect();
        let key = &keys[key % keys.len()];
        let token = TOKENS[token % TOKENS.len()];
        if let Ok(table) = format!("\"{key}\" = {token}").parse::<toml::Table>() {
            if let Ok(config) = Config::default().with_overrides(&table) {
                check_config(config.validate().map(|()| config));
            }
        }
    }

    #[test]
    fn checkpoints(edits in edits(), at in any::<usize>(), byte in any::<u8>()) {
        let valid = checkpoint_bytes();
        let path = Path::new("checkpoint.bin");
        // As found on disk: any byte changed, cut or added.
        let mut raw = valid.clone();
        let i = at % raw.len();
        raw[i] ^= byte | 1;
        prop_assert!(checkpoint::decode(path, &raw).is_err(), "a changed byte {i} went unnoticed");
        // Past the checksum: the body changed and its CRC made to match.
        let json_len = u64::from_le_bytes(valid[16..24].try_into().unwrap()) as usize;
        let header = std::str::from_utf8(&valid[24..24 + json_len]).unwrap();
        let mut body = valid[16..24].to_vec();
        let new_header = mutated(header, &edits);
        body[..8].copy_from_slice(&(new_header.len() as u64).to_le_bytes());
        body.extend_from_slice(&new_header);
        body.extend_from_slice(&valid[24 + json_len..]);
        if at % 3 == 0 {
            body.truncate(at % (body.len() + 1));
        }
        // (A body cut shorter than its length field has no field to change.)
        if at % 5 == 0 && body.len() >= 8 {
            body[..8].copy_from_slice(&(at as u64).to_le_bytes());
        }
        let mut bytes = valid[..12].to_vec();
        bytes.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
        bytes.extend_from_slice(&body);
        let _ = checkpoint::decode(path, &bytes);
    }

    #[test]
    fn study_files(edits in edits()) {
        if let Ok(text) = String::from_utf8(mutated(super::study::STUDY, &edits)) {
            if let Ok(study) = Study::parse(&text) {
                prop_assert!(!study.tasks(None).is_empty());
            }
        }
    }

    #[test]
    fn sizes(text in prop::collection::vec(any::<char>(), 0..12), token in 0usize..64) {
        let text: String = text.into_iter().collect();
        let _ = gpu_align::memory::parse(&text);
        let token = TOKENS[token % TOKENS.len()];
        for suffix in ["", "K", "M", "G", "T", "P"] {
            let _ = gpu_align::memory::parse(&format!("{token}{suffix}"));
        }
    }
}

proptest! {
    #![proptest_config(cases(24))]

    /// The binary with one numeric flag set to a fuzzed value: exit 0 or 2
    /// within a minute, under a 512 MiB memory cap.
    #[test]
    fn command_line_numbers(flag in 0usize..64, token in 0usize..64, number in any::<u64>()) {
        let genotype = fresh("cli.json");
        std::fs::write(&genotype, genotype_json()).unwrap();
        let g = genotype.to_str().unwrap();
        let out = fresh("cli-run");
        let o = out.to_str().unwrap();
        let commands: [(&[&str], &[&str]); 2] = [
            (&["evaluate", "--genotype", g, "--backend", "cpu"],
             &["--trials", "--robots", "--seed", "--first-trial", "--steps"]),
            (&["evolve", "--backend", "cpu", "--quiet", "--generations", "1", "--steps", "2", "--out", o],
             &["--population", "--trials", "--runs", "--groups", "--seed", "--robots"]),
        ];
        let (base, flags) = commands[flag % 2];
        let flag = flags[flag / 2 % flags.len()];
        let number = number.to_string();
        let value = if token % 2 == 0 { TOKENS[token / 2 % TOKENS.len()] } else { &number };
        // Small defaults for the others, so a valid value runs in seconds.
        let mut args: Vec<&str> = vec!["--max-memory", "512M"];
        args.extend_from_slice(base);
        for (f, v) in [("--trials", "1"), ("--robots", "3"), ("--population", "8")] {
            if f != flag && flags.contains(&f) {
                args.extend_from_slice(&[f, v]);
            }
        }
        // A valid T or trial count that large is work, not a parser case
        // (`evaluate --trials 1000000` takes 40 s here alone, past the
        // minute on a loaded machine).
        let work = match flag {
            "--steps" => 2000,
            "--trials" => 100_000,
            _ => u64::MAX,
        };
        if value.parse::<u64>().is_ok_and(|v| v > work) {
            return Ok(());
        }
        args.extend_from_slice(&[flag, value]);
        let mut child = Command::new(env!("CARGO_BIN_EXE_gpu-align"))
            .args(&args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if start.elapsed() > HANG_GUARD {
                child.kill().unwrap();
                prop_assert!(false, "hang guard: {args:?} ran past {HANG_GUARD:?}");
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        prop_assert!(matches!(status.code(), Some(0 | 2)), "{args:?}: {status}");
    }
}

fn check_config(config: gpu_align::Result<Config>) {
    if let Ok(config) = config {
        assert!(config.validate().is_ok());
        // Building the model (its tables) must not fail or panic for a
        // valid config small enough to build quickly.
        if config.arena.robots <= 64 {
            let _ = Model::new(config);
        }
    }
}

/// A valid checkpoint of a tiny evolution, made once.
fn checkpoint_bytes() -> Vec<u8> {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES
        .get_or_init(|| {
            let dir = fresh("evolved");
            super::util::succeeds(&[
                "evolve",
                "--runs",
                "2",
                "--population",
                "8",
                "--trials",
                "1",
                "--steps",
                "2",
                "--generations",
                "2",
                "--backend",
                "cpu",
                "--quiet",
                "--out",
                dir.to_str().unwrap(),
            ]);
            std::fs::read(dir.join("checkpoint.bin")).unwrap()
        })
        .clone()
}

/// Drive's keys (SPEC §10) and those of SPEC §11, fuzzed in a config
/// file, with the model flags on top.
const DRIVE_KEYS: &[&str] = &[
    "arena.motion",
    "arena.forward_speed",
    "arena.spacing_m",
    "arena.body_radius_m",
    "arena.max_wheel_speed_m_s",
    "arena.dt_s",
    "arena.steps",
    "arena.robots",
    "arena.layout",
    "fitness.measure",
    "fitness.pairs",
    "channel.range_m",
    "channel.loss_far_m",
    "channel.sensing",
    "sensors.proximity_m",
    "sensors.proximity_noise_m",
    "sensors.proximity_aperture_deg",
    "controller.inter_neurons",
    "controller.speed_output",
];

/// Values for them: every name they take, then the breaking tokens.
fn drive_value(pick: usize, number: f64) -> String {
    const NAMES: &[&str] = &[
        "\"drive\"",
        "\"spin\"",
        "\"ring\"",
        "\"grid\"",
        "\"line\"",
        "\"disc\"",
        "\"flock\"",
        "\"flock-cluster\"",
        "\"order\"",
        "\"spread\"",
        "\"earshot\"",
        "\"max\"",
        "0.07",
        "0.99999999",
        "1e-50",
        "\"range\"",
        "\"binary\"",
        "true",
        "0.03",
        "0.036",
        "16",
        "17",
        "90",
    ];
    match pick % 3 {
        0 => NAMES[pick / 3 % NAMES.len()].to_owned(),
        1 => TOKENS[pick / 3 % TOKENS.len()].to_owned(),
        _ => format!("{number:?}").replace("NaN", "nan"),
    }
}

/// The model flags a command takes, each with a fuzzed value.
fn drive_flag(pick: usize, value: usize) -> [String; 2] {
    let names = ["drive", "spin", "ring", "grid", "line", "disc"];
    match pick % 5 {
        0 => ["--motion".into(), names[value % 2].into()],
        1 => ["--layout".into(), names[2 + value % 4].into()],
        2 => [
            "--forward-speed".into(),
            ["0", "0.5", "0.9999", "1", "-0.1", "1e-50"][value % 6].into(),
        ],
        3 => [
            "--steps".into(),
            ["2", "3", "1500", "200000", "0"][value % 5].into(),
        ],
        _ => [
            "--robots".into(),
            ["2", "9", "64", "65534", "1"][value % 5].into(),
        ],
    }
}

proptest! {
    #![proptest_config(cases(48))]

    /// A drive config file with fuzzed values and fuzzed flags on top: the
    /// library's one place (`Config::resolve`) either gives a config that
    /// builds its model or refuses with a key, and `gpu-align config` with
    /// the same file and flags agrees (exit 0 or 2 alike).
    #[test]
    fn drive_configs_with_flags(
        edits in prop::collection::vec((0usize..64, 0usize..256, any::<f64>()), 1..4),
        flags in prop::collection::vec((0usize..64, 0usize..64), 0..3),
    ) {
        let mut table = toml::Table::try_from(Config::default()).unwrap();
        table["arena"].as_table_mut().unwrap().insert("motion".into(), "drive".into());
        let mut text = toml::to_string(&table).unwrap();
        for &(key, pick, number) in &edits {
            let key = DRIVE_KEYS[key % DRIVE_KEYS.len()];
            let (section, field) = key.split_once('.').unwrap();
            let mut at = String::new();
            text = text
                .lines()
                .map(|line| {
                    if let Some(s) = line.strip_prefix('[') {
                        at = s.trim_end_matches(']').to_owned();
                    }
                    if at == section && line.starts_with(&format!("{field} = ")) {
                        format!("{field} = {}", drive_value(pick, number))
                    } else {
                        line.to_owned()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n");
        }
        let path = fresh("drive-fuzz.toml");
        std::fs::write(&path, &text).unwrap();
        let flags: Vec<[String; 2]> = flags.iter().map(|&(p, v)| drive_flag(p, v)).collect();
        // The library, as the CLI's flags give it.
        let resolved = Config::read(&path).and_then(|base| {
            let mut base = base;
            let mut settings = vec![];
            for [flag, value] in &flags {
                let flag = flag.trim_start_matches("--");
                match flag {
                    "robots" => match value.parse::<u32>() {
                        Ok(n) => base = base.with_robots(n),
                        Err(_) => unreachable!(),
                    },
                    "forward-speed" => settings.push(Setting::flag("forward-speed", "arena.forward_speed", value.parse::<f64>().unwrap())),
                    "steps" => settings.push(Setting::flag("steps", "arena.steps", value.parse::<i64>().unwrap())),
                    "motion" => settings.push(Setting::flag("motion", "arena.motion", value.clone())),
                    _ => settings.push(Setting::flag("layout", "arena.layout", value.clone())),
                }
            }
            base.resolve(&settings)
        });
        match &resolved {
            Ok(config) => {
                prop_assert!(config.validate().is_ok());
                if config.arena.robots <= 64 {
                    if let Err(e) = Model::new(config.clone()) {
                        // Only the layout's own geometry may refuse past validation:
                        // a disc with no room, or no earshot for an earshot fitness.
                        let text = e.to_string();
                        prop_assert!(text.contains("arena.layout") || text.contains("fitness.pairs"), "{text}\n{config:?}");
                    }
                }
            }
            Err(e) => prop_assert!(
                matches!(e, gpu_align::Error::Config { .. } | gpu_align::Error::ConfigFile { .. }),
                "{e}"
            ),
        }
        let mut args: Vec<String> = vec!["config".into(), "--config".into(), path.to_string_lossy().into_owned()];
        // The CLI applies --robots first, as `with_robots` above, whatever its place.
        args.extend(flags.iter().map(|[flag, value]| format!("{flag}={value}")));
        let out = Command::new(env!("CARGO_BIN_EXE_gpu-align")).args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        // clap keeps the last of a repeated flag; the library above applies each in turn.
        let repeated = flags.iter().enumerate().any(|(i, f)| flags[..i].iter().any(|g| g[0] == f[0]));
        if !repeated {
            prop_assert_eq!(out.status.code(), Some(if resolved.is_ok() { 0 } else { 2 }), "{:?}: {} / {:?}", args, stderr, resolved.err().map(|e| e.to_string()));
            if let Err(e) = &resolved {
                let first = stderr.lines().next().unwrap_or_default();
                prop_assert!(first.contains(&e.to_string()), "{first} / {e}");
            }
        }
    }
}
