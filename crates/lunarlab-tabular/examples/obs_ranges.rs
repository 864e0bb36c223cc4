//! The observation ranges Lunar Lander actually visits, behind the hashed
//! tile coder's default clipping ranges.
//!
//! ```text
//! cargo run --release -p lunarlab-tabular --example obs_ranges
//! ```
//!
//! Flies 200 episodes with gymnasium's heuristic pilot and 200 with
//! uniformly random actions (seeds 0..199, below the evaluation seeds),
//! records every observation and prints, per dimension, the minimum, the
//! 0.1% and 99.9% quantiles and the maximum, as one JSON object per line.

use lunarlab_env::{BaselinePolicy, LunarLander, LunarLanderConfig, Policy};

const NAMES: [&str; 8] = [
    "x",
    "y",
    "vx",
    "vy",
    "angle",
    "angular_velocity",
    "left_leg",
    "right_leg",
];

fn main() -> Result<(), lunarlab_env::EnvError> {
    let mut env = LunarLander::new(LunarLanderConfig::default())?;
    let mut heuristic = BaselinePolicy::heuristic(false);
    let mut random = BaselinePolicy::random(1, false);
    let mut columns: Vec<Vec<f32>> = vec![Vec::new(); 8];
    for policy in ["heuristic", "random"] {
        for seed in 0..200 {
            let mut obs = env.reset(Some(seed));
            loop {
                for (column, value) in columns.iter_mut().zip(obs) {
                    column.push(value);
                }
                let action = if policy == "heuristic" {
                    heuristic.act(&obs)
                } else {
                    random.act(&obs)
                };
                let step = env.step(action)?;
                if step.done() {
                    break;
                }
                obs = step.obs;
            }
        }
    }
    for (name, column) in NAMES.iter().zip(&mut columns) {
        column.sort_by(f32::total_cmp);
        let at = |q: f64| column[((column.len() - 1) as f64 * q).round() as usize];
        println!(
            "{{\"dimension\":\"{name}\",\"min\":{},\"q001\":{},\"q999\":{},\"max\":{},\"observations\":{}}}",
            at(0.0),
            at(0.001),
            at(0.999),
            at(1.0),
            column.len()
        );
    }
    Ok(())
}
