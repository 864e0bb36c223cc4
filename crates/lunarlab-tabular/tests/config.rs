//! Configuration: TOML loading, defaults, and validation errors that name
//! the key and its allowed range; every shipped config loads.

use std::path::Path;

use lunarlab_env::ConfigError;
use lunarlab_shaping::ShapingMode;
use lunarlab_tabular::{Algorithm, CoderKind, Preset, Resolution, TabularConfig, TabularError};

fn error_of(toml: &str) -> TabularError {
    TabularConfig::from_toml_str(toml, "test.toml").unwrap_err()
}

fn assert_key(toml: &str, key: &str, allowed: &str) {
    match error_of(toml) {
        TabularError::Config(ConfigError {
            key: k, allowed: a, ..
        }) => {
            assert_eq!(k, key, "{toml}");
            assert!(a.contains(allowed), "{toml}: allowed = {a}");
        }
        other => panic!("{toml}: {other}"),
    }
}

#[test]
fn an_empty_file_is_the_papers_table_1_q_learning() {
    let config = TabularConfig::from_toml_str("", "empty").unwrap();
    assert_eq!(config, TabularConfig::default());
    assert_eq!(config.algorithm, Algorithm::QLearning);
    assert_eq!((config.episodes, config.gamma), (5000, 0.9));
    assert_eq!(config.learning_rate.alpha0, 0.9);
    assert_eq!(config.learning_rate.at(0), 0.9);
    assert_eq!(config.learning_rate.at(999), 0.9);
    assert_eq!(config.learning_rate.at(1000), 0.9 * 5.0 / 6.0);
    assert_eq!(config.learning_rate.at(4999), 0.9 * 5.0 / 9.0);
    assert_eq!(config.coder.resolution, Resolution::preset(Preset::Res1));
    assert!(!config.env.continuous);
}

#[test]
fn out_of_range_values_name_their_key_and_range() {
    assert_key("gamma = 1.5", "gamma", "0 to 1");
    assert_key("episodes = 0", "episodes", "1 to 10^9");
    assert_key(
        "[learning_rate]\nalpha0 = -0.1",
        "learning_rate.alpha0",
        "> 0",
    );
    assert_key(
        "[learning_rate]\ndecay_every = 0",
        "learning_rate.decay_every",
        ">= 1",
    );
    assert_key(
        "[exploration]\nepsilon = 2.0",
        "exploration.epsilon",
        "0 to 1",
    );
    assert_key("[coder]\ntilings = 0", "coder.tilings", "1 to 64");
    assert_key("[coder]\ntilings = 65", "coder.tilings", "1 to 64");
    assert_key(
        "[coder]\nresolution = [0.5, 0.5, 0.5, 0.5, -0.2, 0.2, 0, 0]",
        "coder.resolution[4]",
        ">= 0",
    );
    assert_key(
        "[coder]\nkind = \"hashed\"\ntable_size = 0",
        "coder.table_size",
        "1 to 2^28",
    );
    assert_key(
        "[heuristic]\nmode = \"vanishing\"\ndecay = 0.0",
        "heuristic.decay",
        "(0, 1]",
    );
    assert_key("[env]\ngravity = 3.0", "env.gravity", "-12 and 0");
    assert_key("[env]\ncontinuous = true", "env.continuous", "false");
    let message = error_of("gamma = 1.5").to_string();
    assert!(
        message.contains("gamma = 1.5") && message.contains("allowed"),
        "{message}"
    );
}

#[test]
fn unknown_keys_and_wrong_types_are_parse_errors_that_name_them() {
    for (toml, needle) in [
        ("gama = 0.9", "gama"),
        ("[coder]\ntiles = 2", "tiles"),
        ("[coder]\nresolution = \"res9\"", "res9"),
        ("algorithm = \"dqn\"", "dqn"),
        ("episodes = \"many\"", "episodes"),
        // Keys of older configs are refused, not silently ignored: the
        // heuristic's table was `[shaping]`, and `name`, `description` and
        // `[eval]` are no longer part of a training config.
        ("[shaping]\nmode = \"vanishing\"", "shaping"),
        ("name = \"table1-q-learning\"", "name"),
        ("description = \"a run\"", "description"),
        ("[eval]\nepisodes = 100", "eval"),
    ] {
        match error_of(toml) {
            TabularError::ConfigParse { path, message } => {
                assert_eq!(path, "test.toml");
                assert!(message.contains(needle), "{toml}: {message}");
            }
            other => panic!("{toml}: {other}"),
        }
    }
}

#[test]
fn resolutions_are_presets_or_eight_numbers_and_round_trip() {
    let config = TabularConfig::from_toml_str(
        "[coder]\nkind = \"hashed\"\ntilings = 8\nresolution = [1, 1, 1, 1, 0.5, 0.5, 0, 0]",
        "t",
    )
    .unwrap();
    assert_eq!(config.coder.kind, CoderKind::Hashed);
    assert_eq!(
        config.coder.resolution.widths(),
        [1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.0, 0.0]
    );
    let again = TabularConfig::from_toml_str(&config.to_toml(), "again").unwrap();
    assert_eq!(again, config);
    let preset = TabularConfig::from_toml_str("[coder]\nresolution = \"res3\"", "p").unwrap();
    assert!(preset.to_toml().contains("resolution = \"res3\""));
    assert_eq!(
        Preset::Res2.widths(),
        [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.0, 0.0]
    );
}

#[test]
fn the_heuristic_table_sets_the_heuristic_and_round_trips() {
    let config =
        TabularConfig::from_toml_str("[heuristic]\nmode = \"vanishing\"\nalpha0 = 2.0", "h")
            .unwrap();
    assert_eq!(config.heuristic.mode, ShapingMode::Vanishing);
    assert_eq!(config.heuristic.alpha0, 2.0);
    assert_eq!(TabularConfig::default().heuristic.mode, ShapingMode::Off);
    assert!(config.to_toml().contains("[heuristic]"));
    let again = TabularConfig::from_toml_str(&config.to_toml(), "again").unwrap();
    assert_eq!(again, config);
}

#[test]
fn every_shipped_config_loads() {
    // configs/tabular/: the rows of the paper's tables and the lunarlab-*
    // variants beyond them (which file is which row of the paper is checked
    // with the paper's tables, in another crate).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/tabular");
    let mut loaded = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            if let Err(e) = TabularConfig::load(&path) {
                panic!("{}: {e}", path.display());
            }
            loaded += 1;
        }
    }
    assert!(loaded > 0, "no configs found in {}", dir.display());
}
