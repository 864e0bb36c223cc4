//! Trains the agents of the paper's Table 1 on several seeds, evaluates each
//! greedily on 100 held-out episodes, and prints the table beside the paper's.
//!
//! ```sh
//! cargo run --release -p lunarlab-dqn --example table1 -- --seeds 5 --threads 2
//! # Figure 2 (batch 1024, DQN vs heuristic DQN):
//! cargo run --release -p lunarlab-dqn --example table1 -- --seeds 3 \
//!     --configs configs/dqn/fig2-dqn-b1024.toml,configs/dqn/fig2-dqn-heuristic-b1024.toml --out runs/figure2
//! # the same agents, trained on until the 100-episode mean reaches 250:
//! cargo run --release -p lunarlab-dqn --example table1 -- --seeds 3 --solve-threshold 250 --out runs/table1-250
//! ```
//!
//! `--solve-threshold X` and `--max-episodes N` override those keys of every
//! config (the paper gives no threshold; its base code stops at 200).
//!
//! Per run, `<out>/<agent>/seed<k>/` gets `log.csv` (one line per episode),
//! `online.safetensors`, `checkpoint.safetensors`, `q_surface.csv` and
//! `q_surface.png` and `eval.json`; `<out>/summary.json` has every number.

use std::path::{Path, PathBuf};
use std::time::Instant;

use lunarlab_dqn::{
    save_weights, CheckpointPlan, DqnConfig, EpisodeLog, QSurface, Solved, Trainer,
};
use lunarlab_env::LunarLanderConfig;
use lunarlab_eval::{aggregate, evaluate, EvalConfig, PaperMetrics};
use serde::Serialize;

/// The paper's Table 1 rows: (config stem, label, average score, success).
const PAPER: [(&str, &str, f64, f64); 6] = [
    ("dqn", "DQN", 198.84, 0.63),
    ("dqn-heuristic", "DQN+Heuristic", 258.23, 0.99),
    ("double-dqn", "Double DQN", 104.82, 0.5),
    ("double-dqn-heuristic", "Double DQN+Heuristic", 228.52, 0.86),
    ("clipped-dqn", "Clipped DQN", 254.4, 0.98),
    (
        "clipped-dqn-heuristic",
        "Clipped DQN+Heuristic",
        248.33,
        0.9,
    ),
];

#[derive(Serialize)]
struct RunResult {
    agent: String,
    seed: u64,
    episodes: u64,
    env_steps: u64,
    solved: Option<Solved>,
    wall_seconds: f64,
    metrics: PaperMetrics,
}

fn write_log(path: &Path, log: &[EpisodeLog]) -> std::io::Result<()> {
    let mut text = String::from(EpisodeLog::CSV_HEADER);
    text.push('\n');
    for line in log {
        text.push_str(&line.csv_row());
        text.push('\n');
    }
    std::fs::write(path, text)
}

fn run(
    agent: &str,
    config: &DqnConfig,
    seed: u64,
    out: &Path,
) -> Result<RunResult, Box<dyn std::error::Error + Send + Sync>> {
    let dir = out.join(agent).join(format!("seed{seed}"));
    std::fs::create_dir_all(&dir)?;
    let started = Instant::now();
    let checkpoint = dir.join("checkpoint.safetensors");
    let mut trainer = if checkpoint.exists() {
        Trainer::resume_expecting(&checkpoint, config)?
    } else {
        Trainer::new(config.clone(), seed)?
    };
    let plan = CheckpointPlan {
        path: &checkpoint,
        every: 100,
    };
    trainer.train(Some(&plan), &mut |line| {
        if line.episode % 100 == 99 {
            eprintln!(
                "{agent} seed {seed}: episode {} mean100 {:.1} eps {:.3} w {:.3} steps {} ({:.0} steps/s)",
                line.episode + 1,
                line.mean_score_window,
                line.epsilon,
                line.heuristic_weight,
                line.env_steps,
                line.steps_per_second
            );
        }
    })?;
    let train_seconds = started.elapsed().as_secs_f64();
    write_log(&dir.join("log.csv"), trainer.log())?;
    save_weights(trainer.agent().online(), &dir.join("online.safetensors"))?;
    let surface = QSurface::paper(trainer.agent().online());
    surface.write_csv(&dir.join("q_surface.csv"))?;
    surface.write_png(&dir.join("q_surface.png"), "Q(x, y, 0, 0, 0, 0, 0, 0; a)")?;

    let eval_config = EvalConfig {
        env: LunarLanderConfig {
            max_episode_steps: config.max_episode_steps,
            ..LunarLanderConfig::default()
        },
        ..EvalConfig::default()
    };
    let evaluation = evaluate(&mut trainer.agent().greedy_policy(), &eval_config)?;
    std::fs::write(
        dir.join("eval.json"),
        serde_json::to_string_pretty(&evaluation)?,
    )?;
    eprintln!(
        "{agent} seed {seed}: done in {train_seconds:.0} s, {} episodes, solved {:?}, eval score {:.1} success {:.2}",
        trainer.episodes_done(),
        trainer.solved(),
        evaluation.metrics.average_score.mean,
        evaluation.metrics.probability_of_success.mean
    );
    Ok(RunResult {
        agent: agent.to_string(),
        seed,
        episodes: trainer.episodes_done(),
        env_steps: trainer.env_steps(),
        solved: trainer.solved(),
        wall_seconds: train_seconds,
        metrics: evaluation.metrics,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let seeds: u64 = flag("--seeds").map_or(Ok(5), |s| s.parse())?;
    let threads: usize = flag("--threads").map_or(Ok(2), |s| s.parse())?;
    let out = PathBuf::from(flag("--out").unwrap_or_else(|| "runs/table1".into()));
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/dqn");
    let configs: Vec<PathBuf> = match flag("--configs") {
        Some(list) => list.split(',').map(PathBuf::from).collect(),
        None => PAPER
            .iter()
            .map(|(stem, ..)| root.join(format!("{stem}.toml")))
            .collect(),
    };
    let threshold: Option<f64> = flag("--solve-threshold").map(|s| s.parse()).transpose()?;
    let max_episodes: Option<u64> = flag("--max-episodes").map(|s| s.parse()).transpose()?;
    let mut agents: Vec<(String, DqnConfig)> = Vec::new();
    for path in &configs {
        let stem = path
            .file_stem()
            .expect("a config file name")
            .to_string_lossy()
            .into_owned();
        let mut config = DqnConfig::from_toml_file(path)?;
        config.solve_threshold = threshold.unwrap_or(config.solve_threshold);
        config.max_episodes = max_episodes.unwrap_or(config.max_episodes);
        config.validate()?;
        agents.push((stem, config));
    }
    let jobs: Vec<(usize, u64)> = (0..agents.len())
        .flat_map(|a| (0..seeds).map(move |s| (a, s)))
        .collect();
    eprintln!(
        "{} runs ({} agents x {seeds} seeds) on {threads} threads",
        jobs.len(),
        agents.len()
    );

    let started = Instant::now();
    let results = lunarlab_dqn::parallel_map(&jobs, threads, |&(a, seed)| {
        let (name, config) = &agents[a];
        run(name, config, seed, &out).map_err(|e| format!("{name} seed {seed}: {e}"))
    });
    let results: Vec<RunResult> = results.into_iter().collect::<Result<_, _>>()?;
    let wall = started.elapsed().as_secs_f64();
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&results)?,
    )?;

    let goal = agents[0].1.solve_threshold;
    println!(
        "| agent | seeds | average score: mean [95% CI] | success: mean [95% CI] | reached {goal} | episodes to {goal} | env steps to {goal} | train s/run | paper score | paper success |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (name, _) in &agents {
        let runs: Vec<&RunResult> = results.iter().filter(|r| &r.agent == name).collect();
        let score: Vec<f64> = runs.iter().map(|r| r.metrics.average_score.mean).collect();
        let success: Vec<f64> = runs
            .iter()
            .map(|r| r.metrics.probability_of_success.mean)
            .collect();
        let s = aggregate(&score, 2000, 0);
        let p = aggregate(&success, 2000, 0);
        let solved: Vec<Solved> = runs.iter().filter_map(|r| r.solved).collect();
        let mean_of = |f: fn(&Solved) -> u64| {
            if solved.is_empty() {
                "never".to_string()
            } else {
                format!(
                    "{:.0}",
                    solved.iter().map(f).sum::<u64>() as f64 / solved.len() as f64
                )
            }
        };
        let secs = runs.iter().map(|r| r.wall_seconds).sum::<f64>() / runs.len() as f64;
        let stem = name.trim_start_matches("fig2-").trim_end_matches("-b1024");
        let paper = PAPER.iter().find(|(st, ..)| *st == stem);
        let (ps, pp) = paper.map_or(("-".into(), "-".into()), |(_, _, s, p)| {
            (format!("{s}"), format!("{p}"))
        });
        println!(
            "| {name} | {} | {:.1} [{:.1}, {:.1}] | {:.2} [{:.2}, {:.2}] | {}/{} | {} | {} | {secs:.0} | {ps} | {pp} |",
            runs.len(),
            s.mean,
            s.mean_ci.0,
            s.mean_ci.1,
            p.mean,
            p.mean_ci.0,
            p.mean_ci.1,
            solved.len(),
            runs.len(),
            mean_of(|s| s.episodes),
            mean_of(|s| s.env_steps),
        );
    }
    println!(
        "\nwall time {wall:.0} s for {} runs on {threads} threads",
        results.len()
    );
    Ok(())
}
