//! A grid of variations on one configuration, each trained on several seeds
//! and evaluated like `paper_tables`: the small experiments that settle the
//! values the paper does not give (training epsilon, the heuristic's decay
//! `p` and pad radius).
//!
//! ```text
//! cargo run --release -p lunarlab-tabular --example sweep -- \
//!     --base configs/tabular/table1-q-learning.toml --set shaping.mode=vanishing \
//!     --grid shaping.decay=0.9,0.97,0.99 --grid shaping.pad_radius=0.1,0.2,0.4 --seeds 3
//! ```
//!
//! `--set KEY=VALUE` overrides a dotted TOML key of the base; `--grid
//! KEY=V1,V2,...` makes one configuration per value (the grids' cartesian
//! product). Values are TOML (`0.5`, `"random"`, `[1, 2]`). Other flags as
//! `paper_tables`: `--seeds`, `--first-seed`, `--threads`, `--out` (default
//! `runs/sweep`).

use std::path::PathBuf;
use std::time::Instant;

use lunarlab_tabular::experiment::{markdown_table, run_all, summarise, Output};
use lunarlab_tabular::TabularConfig;

fn set(table: &mut toml::Table, key: &str, value: &str) -> Result<(), String> {
    let parsed: toml::Table =
        toml::from_str(&format!("v = {value}")).map_err(|e| format!("{key}={value}: {e}"))?;
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().ok_or("empty key")?;
    let mut here = table;
    for part in parts {
        here = here
            .entry(part)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or(format!("{key}: {part} is not a table"))?;
    }
    here.insert(last.into(), parsed["v"].clone());
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut base: Option<PathBuf> = None;
    let mut sets: Vec<(String, String)> = Vec::new();
    let mut grids: Vec<(String, Vec<String>)> = Vec::new();
    let (mut seeds, mut first_seed, mut threads) = (3u64, 0u64, 2usize);
    let mut out = PathBuf::from("runs/sweep");
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let value = args.next().ok_or(format!("{flag} needs a value"))?;
        let pair = || -> Result<(String, String), String> {
            let (k, v) = value
                .split_once('=')
                .ok_or(format!("{flag} {value}: want KEY=VALUE"))?;
            Ok((k.to_string(), v.to_string()))
        };
        match flag.as_str() {
            "--base" => base = Some(PathBuf::from(&value)),
            "--set" => sets.push(pair()?),
            "--grid" => {
                let (k, v) = pair()?;
                grids.push((k, v.split(',').map(String::from).collect()));
            }
            "--seeds" => seeds = value.parse()?,
            "--first-seed" => first_seed = value.parse()?,
            "--threads" => threads = value.parse()?,
            "--out" => out = PathBuf::from(&value),
            _ => return Err(format!("unknown flag {flag}").into()),
        }
    }
    let base = base.ok_or("--base FILE is required")?;
    let mut table: toml::Table = toml::from_str(&std::fs::read_to_string(&base)?)?;
    for (k, v) in &sets {
        set(&mut table, k, v)?;
    }
    let base_name = table
        .get("name")
        .and_then(|v| v.as_str())
        .unwrap_or("sweep")
        .to_string();
    let mut variants: Vec<(String, toml::Table)> = vec![(base_name, table)];
    for (key, values) in &grids {
        let mut next = Vec::new();
        for (name, table) in &variants {
            for value in values {
                let mut t = table.clone();
                set(&mut t, key, value)?;
                let short = key.rsplit('.').next().unwrap_or(key);
                next.push((format!("{name} {short}={value}"), t));
            }
        }
        variants = next;
    }
    let mut configs = Vec::new();
    for (name, mut table) in variants {
        table.insert("name".into(), toml::Value::String(name.clone()));
        configs.push(TabularConfig::from_toml_str(
            &toml::to_string(&table)?,
            &name,
        )?);
    }
    let seed_list: Vec<u64> = (first_seed..first_seed + seeds).collect();
    let output = Output {
        dir: Some(out),
        checkpoints: false,
    };
    let start = Instant::now();
    let results = run_all(&configs, &seed_list, threads, &output, |r| {
        eprintln!("{}", r.progress_line())
    })?;
    println!("{}", markdown_table(&summarise(&results)));
    println!(
        "wall time {:.0} s for {} configs x {} seeds on {} threads",
        start.elapsed().as_secs_f64(),
        configs.len(),
        seeds,
        threads
    );
    Ok(())
}
