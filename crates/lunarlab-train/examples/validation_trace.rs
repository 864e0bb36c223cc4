//! Every episode of every full validation check of a run, for choosing a
//! racing rule offline (`scripts/validation-ablation.sh`).
//!
//! Trains `--preset P --protocol lunarlab` on one seed the way
//! `lunarlab train` does, with full checks of `validation.episodes`
//! episodes every `validation.every` training episodes, and writes one CSV
//! row per validation episode: which check, its training episode and env
//! steps, the validation episode's index, return and length. A check
//! touches no training state of an agent without a jump-start guide, so
//! the rows show every check a raced schedule would start, and a racing
//! rule can be replayed on them exactly. It also prints the seconds spent
//! training and validating. It never plays a test episode.
//!
//!     cargo run --release -p lunarlab-train --example validation_trace -- dqn 100 trace.csv

use lunarlab_env::seeds::VALIDATION_SEED_BASE;
use std::fmt::Write as _;
use std::time::{Duration, Instant};

use lunarlab_eval::{evaluate, EvalConfig};
use lunarlab_train::{resolve, Overrides, Protocol, StopKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [preset, seed, out] = args.as_slice() else {
        return Err("usage: validation_trace PRESET SEED OUT.csv".into());
    };
    let seed: u64 = seed.parse()?;
    let config = resolve(&Overrides {
        preset: Some(preset),
        protocol: Protocol::Lunarlab,
        ..Overrides::default()
    })?;
    let validation = config.validation;
    if !validation.is_on() {
        return Err(format!("preset {preset} under lunarlab's protocol does not validate").into());
    }
    let mut trainer = config.agent.start(seed)?;
    trainer.set_threads(1);
    let eval = EvalConfig {
        episodes: validation.episodes,
        seed_base: VALIDATION_SEED_BASE,
        env: config.agent.env(),
    };
    let finished = |t: &dyn lunarlab_train::Trainer| {
        t.episodes_done() >= config.agent.episodes()
            || (config.stop.rule == StopKind::EnvSteps && t.env_steps() >= config.stop.env_steps)
    };
    let mut csv = String::from("seed,check,episode,env_steps,validation_episode,score,length\n");
    let (mut training, mut validating) = (Duration::ZERO, Duration::ZERO);
    let mut check = 0;
    loop {
        let started = Instant::now();
        trainer.train_episode()?;
        training += started.elapsed();
        let done = finished(trainer.as_ref());
        if done || trainer.episodes_done().is_multiple_of(validation.every) {
            let started = Instant::now();
            let played = evaluate(trainer.policy(0.0).as_mut(), &eval)?;
            validating += started.elapsed();
            for (i, e) in played.episodes.iter().enumerate() {
                writeln!(
                    csv,
                    "{seed},{check},{},{},{i},{},{}",
                    trainer.episodes_done(),
                    trainer.env_steps(),
                    e.score,
                    e.length
                )?;
            }
            check += 1;
        }
        if done {
            break;
        }
    }
    std::fs::write(out, csv)?;
    println!(
        "seed {seed}: {} episodes, {} env steps; training {:.1} s, validation {:.1} s",
        trainer.episodes_done(),
        trainer.env_steps(),
        training.as_secs_f64(),
        validating.as_secs_f64()
    );
    Ok(())
}
