//! How much of the paper's heuristic and of HuRL's term gymnasium's own
//! shaping reward already explains, as a markdown table.
//!
//! ```text
//! cargo run --release -p lunarlab-shaping --example shaping_overlap [EPISODES]
//! ```
//!
//! `EPISODES` (default 50) episodes per behaviour, the landing controller
//! and uniform random actions, on reset seeds from 2^37
//! ([`OVERLAP_SEED_BASE`]), gamma 0.99 as in every DQN
//! preset.

use lunarlab_env::seeds::OVERLAP_SEED_BASE;
use std::time::Instant;

use lunarlab_env::LunarLanderConfig;
use lunarlab_shaping::measure_overlap;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let episodes: u64 = match std::env::args().nth(1) {
        Some(arg) => arg.parse()?,
        None => 50,
    };
    let start = Instant::now();
    let report = measure_overlap(
        LunarLanderConfig::default(),
        0.99,
        OVERLAP_SEED_BASE,
        episodes,
    )?;
    let elapsed = start.elapsed();
    println!(
        "Heuristic terms regressed on gymnasium's shaping (OLS with intercept), \
         {episodes} episodes per behaviour from reset seed 2^37, gamma {}:\n",
        report.gamma
    );
    print!("{}", report.markdown());
    println!("\n(measured in {:.2} s)", elapsed.as_secs_f64());
    Ok(())
}
