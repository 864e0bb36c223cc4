//! Trains every configuration in `configs/tabular/` on several seeds,
//! evaluates each on 100 held-out episodes and prints the paper's four
//! metrics beside its published numbers.
//!
//! ```text
//! cargo run --release -p lunarlab-tabular --example paper_tables -- --seeds 3
//! ```
//!
//! Flags: `--seeds N` (default 3), `--first-seed S` (seeds S..S+N, default
//! 0), `--threads N` (default 2),
//! `--configs DIR` (default the repository's `configs/tabular`), `--only
//! a,b` (configuration names), `--out DIR` (per-run logs and evaluations,
//! default `runs/tabular`), `--checkpoints` (also save each final table).
//! Progress goes to stderr, one line per run; the Markdown table to stdout,
//! followed by the summaries as one JSON line.

use std::path::PathBuf;
use std::time::Instant;

use lunarlab_tabular::experiment::{markdown_table, run_all, summarise, Output, PAPER_ROWS};
use lunarlab_tabular::TabularConfig;

struct Options {
    seeds: u64,
    first_seed: u64,
    threads: usize,
    configs: PathBuf,
    only: Option<Vec<String>>,
    output: Output,
}

fn options() -> Result<Options, String> {
    let mut options = Options {
        seeds: 3,
        first_seed: 0,
        threads: 2,
        configs: PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../configs/tabular"
        )),
        only: None,
        output: Output {
            dir: Some(PathBuf::from("runs/tabular")),
            checkpoints: false,
        },
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        if flag == "--checkpoints" {
            options.output.checkpoints = true;
            continue;
        }
        let value = args.next().ok_or(format!("{flag} needs a value"))?;
        let bad = |_| format!("{flag} {value}: not a valid value");
        match flag.as_str() {
            "--seeds" => options.seeds = value.parse().map_err(bad)?,
            "--first-seed" => options.first_seed = value.parse().map_err(bad)?,
            "--threads" => options.threads = value.parse().map_err(bad)?,
            "--configs" => options.configs = PathBuf::from(&value),
            "--only" => options.only = Some(value.split(',').map(String::from).collect()),
            "--out" => options.output.dir = Some(PathBuf::from(&value)),
            _ => return Err(format!("unknown flag {flag}")),
        }
    }
    Ok(options)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let options = options()?;
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&options.configs)?
        .map(|entry| entry.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    paths.retain(|p| p.extension().is_some_and(|e| e == "toml"));
    let mut configs = Vec::new();
    for path in paths {
        let config = TabularConfig::load(&path)?;
        if options
            .only
            .as_ref()
            .is_none_or(|only| only.contains(&config.name))
        {
            configs.push(config);
        }
    }
    // The paper's order (Table 1, tile coding, epsilon), then the rest by name.
    configs.sort_by_key(|c| {
        let rank = PAPER_ROWS.iter().position(|(name, _)| *name == c.name);
        (rank.unwrap_or(PAPER_ROWS.len()), c.name.clone())
    });
    let seeds: Vec<u64> = (options.first_seed..options.first_seed + options.seeds).collect();
    let start = Instant::now();
    let results = run_all(&configs, &seeds, options.threads, &options.output, |r| {
        eprintln!("{}", r.progress_line())
    })?;
    let summaries = summarise(&results);
    println!("{}", markdown_table(&summaries));
    println!(
        "wall time {:.0} s for {} configs x {} seeds on {} threads",
        start.elapsed().as_secs_f64(),
        configs.len(),
        seeds.len(),
        options.threads
    );
    println!("{}", serde_json::to_string(&summaries)?);
    Ok(())
}
