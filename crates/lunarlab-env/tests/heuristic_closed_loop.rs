//! Gymnasium's heuristic controller flown closed-loop here on seeds 0..999
//! must land as well as it does in gymnasium (fixtures/gymnasium/heuristic_0_999.json):
//! mean return, success rate (return > 200) and mean episode length each
//! inside the 95% confidence interval of gymnasium's own figures.

mod common;

use lunarlab_env::{heuristic_action, LunarLander, LunarLanderConfig};
use serde::Deserialize;

#[derive(Deserialize)]
struct Recorded {
    returns: Vec<f64>,
    lengths: Vec<f64>,
}

#[derive(Deserialize)]
struct Fixture {
    discrete: Recorded,
    continuous: Recorded,
}

fn mean_and_half_width(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, 1.96 * (var / n).sqrt())
}

fn check(continuous: bool, recorded: &Recorded) {
    let config = LunarLanderConfig {
        continuous,
        ..LunarLanderConfig::default()
    };
    let mut env = LunarLander::new(config).unwrap();
    let (mut returns, mut lengths) = (Vec::new(), Vec::new());
    let mut identical = 0;
    for seed in 0..recorded.returns.len() as u64 {
        let mut obs = env.reset(Some(seed));
        let mut total = 0.0;
        loop {
            let step = env.step(heuristic_action(&obs, continuous)).unwrap();
            total += step.reward;
            obs = step.obs;
            if step.done() {
                break;
            }
        }
        if total == recorded.returns[seed as usize] {
            identical += 1;
        }
        returns.push(total);
        lengths.push(f64::from(env.elapsed_steps()));
    }
    let successes = |rs: &[f64]| {
        rs.iter()
            .map(|&r| f64::from(u8::from(r > 200.0)))
            .collect::<Vec<_>>()
    };
    let label = if continuous { "continuous" } else { "discrete" };
    println!(
        "{label}: {identical} of {} seeds give gymnasium's return to the bit",
        returns.len()
    );
    for (name, ours, theirs) in [
        ("mean return", &returns, &recorded.returns),
        (
            "success rate",
            &successes(&returns),
            &successes(&recorded.returns),
        ),
        ("mean length", &lengths, &recorded.lengths),
    ] {
        let (ours, _) = mean_and_half_width(ours);
        let (theirs, half) = mean_and_half_width(theirs);
        println!("{label} {name}: lunarlab {ours:.4}, gymnasium {theirs:.4} ± {half:.4}");
        assert!(
            (ours - theirs).abs() <= half,
            "{label} {name}: {ours} outside gymnasium's 95% interval {theirs} ± {half}"
        );
    }
}

fn fixture() -> Fixture {
    let path = common::fixtures().join("gymnasium/heuristic_0_999.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn discrete_heuristic_lands_like_gymnasiums() {
    check(false, &fixture().discrete);
}

#[test]
fn continuous_heuristic_lands_like_gymnasiums() {
    check(true, &fixture().continuous);
}
