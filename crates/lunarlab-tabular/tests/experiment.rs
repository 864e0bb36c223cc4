//! The experiment runner: configurations that differ only in evaluation
//! share one training run, results come back in order, and the table puts
//! the paper's numbers beside lunarlab's.

use lunarlab_env::LunarLanderConfig;
use lunarlab_tabular::experiment::{markdown_table, paper_row, run_all, summarise, Output};
use lunarlab_tabular::TabularConfig;

fn tiny(name: &str, eval_epsilon: f64) -> TabularConfig {
    let mut config = TabularConfig {
        name: name.into(),
        episodes: 3,
        env: LunarLanderConfig {
            max_episode_steps: 150,
            ..LunarLanderConfig::default()
        },
        ..TabularConfig::default()
    };
    config.eval.episodes = 3;
    config.eval.epsilon = eval_epsilon;
    config
}

#[test]
fn eval_only_variants_share_training_and_the_table_shows_the_paper() {
    let configs = [
        tiny("epsilon-0.00", 0.0),
        tiny("epsilon-0.05", 0.05),
        tiny("lunarlab-other", 0.0),
    ];
    let mut other = configs[2].clone();
    other.gamma = 0.5;
    let configs = [configs[0].clone(), configs[1].clone(), other];
    let dir = tempfile::tempdir().unwrap();
    let output = Output {
        dir: Some(dir.path().to_path_buf()),
        checkpoints: true,
    };
    let results = run_all(&configs, &[4, 5], 2, &output, |_| {}).unwrap();
    let order: Vec<(&str, u64)> = results
        .iter()
        .map(|r| (r.config.as_str(), r.seed))
        .collect();
    assert_eq!(
        order,
        [
            ("epsilon-0.00", 4),
            ("epsilon-0.00", 5),
            ("epsilon-0.05", 4),
            ("epsilon-0.05", 5),
            ("lunarlab-other", 4),
            ("lunarlab-other", 5)
        ]
    );
    // The two epsilon configs were trained once per seed: same steps, same
    // training time (it is the same measurement).
    for seed in 0..2 {
        let (a, b) = (&results[seed], &results[2 + seed]);
        assert_eq!(a.training_steps, b.training_steps);
        assert_eq!(a.train_seconds, b.train_seconds);
    }
    let folder = dir.path().join("epsilon-0.00");
    for file in ["seed-4.csv", "seed-4.eval.json", "seed-4.ckpt"] {
        assert!(folder.join(file).is_file(), "{file}");
    }
    let csv = std::fs::read_to_string(folder.join("seed-4.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3, "header and one row per episode");

    let summaries = summarise(&results);
    assert_eq!(summaries.len(), 3);
    assert_eq!(summaries[0].seeds, 2);
    let table = markdown_table(&summaries);
    let paper = paper_row("epsilon-0.05").unwrap();
    assert!(table.contains(&format!("{:.2}", paper.score)), "{table}");
    assert!(table
        .lines()
        .any(|l| l.starts_with("| lunarlab-other | 2 |") && l.contains("| - |")));
}
