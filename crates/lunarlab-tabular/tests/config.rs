//! Configuration: TOML loading, defaults, and validation errors that name
//! the key and its allowed range; every shipped experiment config loads.

use std::path::Path;

use lunarlab_tabular::experiment::{paper_row, PAPER_ROWS};
use lunarlab_tabular::{Algorithm, CoderKind, Preset, Resolution, TabularConfig, TabularError};

fn error_of(toml: &str) -> TabularError {
    TabularConfig::from_toml_str(toml, "test.toml").unwrap_err()
}

fn assert_key(toml: &str, key: &str, allowed: &str) {
    match error_of(toml) {
        TabularError::Config {
            key: k, allowed: a, ..
        } => {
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
    assert_eq!((config.eval.episodes, config.eval.epsilon), (100, 0.0));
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
    assert_key("[eval]\nepsilon = -0.01", "eval.epsilon", "0 to 1");
    assert_key("[eval]\nepisodes = 0", "eval.episodes", ">= 1");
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
        "[shaping]\nmode = \"vanishing\"\ndecay = 0.0",
        "shaping.decay",
        "(0, 1]",
    );
    assert_key("[env]\ngravity = 3.0", "env.gravity", "-12 and 0");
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
fn every_shipped_experiment_config_loads_and_each_paper_row_has_one() {
    // configs/tabular/: one file per row of the paper's tables (its name is
    // the row's key in experiment::PAPER_ROWS), plus lunarlab-* variants
    // that go beyond the paper and have no published row.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/tabular");
    let mut paper = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let config = TabularConfig::load(&path).unwrap();
            assert_eq!(
                path.file_stem().unwrap().to_str().unwrap(),
                config.name,
                "file name = config name"
            );
            if config.name.starts_with("lunarlab-") {
                assert!(paper_row(&config.name).is_none());
            } else {
                assert!(paper_row(&config.name).is_some(), "{}", config.name);
                paper.push(config.name);
            }
        }
    }
    paper.sort();
    // The deep agents' rows of Table 1 live under configs/dqn/.
    let mut want: Vec<&str> = PAPER_ROWS
        .iter()
        .map(|(name, _)| *name)
        .filter(|name| {
            ["table1-", "tiles-", "epsilon-"]
                .iter()
                .any(|p| name.starts_with(p))
        })
        .collect();
    want.sort();
    assert_eq!(paper, want);
}
