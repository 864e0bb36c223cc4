//! Every shipped config under `configs/dqn/` parses, validates, and says
//! what its name says.

use lunarlab_dqn::{DqnConfig, TargetRule};
use lunarlab_shaping::ShapingMode;

#[test]
fn shipped_configs_are_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/dqn");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let c = DqnConfig::from_toml_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let heuristic = stem.contains("heuristic");
        assert_eq!(
            c.heuristic.mode == ShapingMode::Vanishing,
            heuristic,
            "{stem}"
        );
        let rule = if stem.starts_with("double-dqn-paper") {
            TargetRule::DoubleDqnPaper
        } else if stem.starts_with("double") {
            TargetRule::DoubleDqn
        } else if stem.starts_with("clipped") {
            TargetRule::ClippedDoubleQ
        } else {
            TargetRule::Dqn
        };
        assert_eq!(c.target_rule, rule, "{stem}");
        assert_eq!(
            c.batch_size,
            if stem.ends_with("b1024") { 1024 } else { 64 },
            "{stem}"
        );
        seen += 1;
    }
    assert!(seen >= 8, "found {seen} configs");
}
