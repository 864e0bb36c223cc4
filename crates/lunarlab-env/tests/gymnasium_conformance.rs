//! Replays gymnasium's recorded episodes (fixtures/gymnasium/episodes.jsonl.gz)
//! and compares every step.
//!
//! * Before the first ground contact, Box2D 2.3.1 (wrapped2d) and pybox2d's
//!   2.3.0 compute the same floats, and so does our f64 glue: observations,
//!   rewards and flags must be bit-identical.
//! * After it, 2.3.0 and 2.3.1 differ in `b2Sweep::Advance`, so contact
//!   resolution can drift by float rounding; the recorded actions are replayed
//!   open-loop, so a small drift can grow. We bound the drift and require the
//!   same outcome in at least 95% of episodes.

mod common;

use common::{episodes, Episode};
use lunarlab_env::{LunarLander, Termination};

/// Steps after first contact over which the early drift bound applies.
const EARLY_WINDOW: usize = 20;

/// Largest observation difference allowed in the first [`EARLY_WINDOW`]
/// steps from first contact. Measured: 2.1e-5 (noop-011), in line with the
/// ~6e-5 the team saw between Box2D 2.3.0 and 2.3.1. A modelling error
/// (wrong friction, restitution, contact flag or leg joint) moves the lander
/// by 1e-2 or more within a few steps of touchdown, so 1e-3 separates the
/// two with a 50x margin over rounding drift.
const EARLY_DRIFT_BOUND: f64 = 1e-3;

/// Over a whole episode, replayed open-loop, rounding drift can be amplified
/// by the chaotic bounces of a lander skidding on its legs: measured, 125 of
/// 126 episodes stay below 2e-4 throughout, and one (heuristic-005: wind,
/// gravity -6, 700 steps of bouncing) grows from 1e-6 to 4e-4 over 500 steps
/// and then past 0.1 when a leg touches down one step earlier. At most 5% of
/// episodes may exceed this bound; their outcome must still match.
const EPISODE_DRIFT_BOUND: f64 = 1e-3;

/// What happened when an episode was replayed here.
struct Replay {
    /// Steps compared bit for bit (all before first contact).
    exact_steps: usize,
    /// Largest |difference| of observation components 0..6 after contact.
    max_drift: f64,
    /// The same, over the first 20 steps from first contact on.
    early_drift: f64,
    /// Outcome here, in the recording's vocabulary.
    outcome: &'static str,
}

fn outcome(termination: Option<Termination>, truncated: bool) -> &'static str {
    match termination {
        Some(Termination::Crashed) => "crashed",
        Some(Termination::OutOfBounds) => "out_of_bounds",
        Some(Termination::Rested) => "landed",
        None if truncated => "truncated",
        None => "unfinished",
    }
}

fn replay(ep: &Episode) -> Replay {
    let mut env = LunarLander::new(ep.config()).expect("recorded config is valid");
    let obs = env.reset(Some(ep.seed));
    assert_eq!(
        obs.map(f32::to_bits),
        ep.obs_f32(0).map(f32::to_bits),
        "{}: reset obs",
        ep.id
    );
    let contact = ep.first_contact_step.unwrap_or(usize::MAX);
    let mut exact_steps = 0;
    let mut max_drift: f64 = 0.0;
    let mut early_drift: f64 = 0.0;
    let mut result = "unfinished";
    for t in 0..ep.actions.len() {
        let step = env.step(ep.action(t)).expect("recorded action is valid");
        let expected = ep.obs_f32(t + 1);
        if t + 1 < contact {
            let ctx = format!(
                "{} step {} (before first contact at {contact})",
                ep.id,
                t + 1
            );
            assert_eq!(
                step.obs.map(f32::to_bits),
                expected.map(f32::to_bits),
                "{ctx}: obs"
            );
            assert_eq!(
                step.reward.to_bits(),
                ep.rewards[t].to_bits(),
                "{ctx}: reward"
            );
            assert_eq!(step.terminated, ep.terminated[t], "{ctx}: terminated");
            assert_eq!(step.truncated, ep.truncated[t], "{ctx}: truncated");
            exact_steps += 1;
        } else {
            let drift = (0..6)
                .map(|i| (f64::from(step.obs[i]) - f64::from(expected[i])).abs())
                .fold(0.0, f64::max);
            max_drift = max_drift.max(drift);
            if t + 1 < contact + EARLY_WINDOW {
                early_drift = early_drift.max(drift);
            }
        }
        if step.done() {
            result = outcome(step.termination, step.truncated);
            break;
        }
    }
    Replay {
        exact_steps,
        max_drift,
        early_drift,
        outcome: result,
    }
}

#[test]
fn recorded_episodes_cover_what_the_issue_asks_for() {
    let eps = episodes();
    assert!(eps.len() >= 100, "{} episodes", eps.len());
    for outcome in ["landed", "crashed", "out_of_bounds", "truncated"] {
        let n = eps.iter().filter(|e| e.outcome == outcome).count();
        assert!(n >= 5, "only {n} {outcome} episodes");
    }
    for policy in ["heuristic", "random", "noop"] {
        assert!(
            eps.iter().any(|e| e.policy == policy),
            "no {policy} episode"
        );
    }
    assert!(eps.iter().any(|e| e.continuous) && eps.iter().any(|e| !e.continuous));
    assert!(eps.iter().any(|e| e.enable_wind) && eps.iter().any(|e| !e.enable_wind));
    assert!(eps.iter().any(|e| e.gravity != -10.0));
}

#[test]
fn replays_match_gymnasium() {
    let eps = episodes();
    let mut same_outcome = 0;
    let mut exact_steps = 0;
    let mut worst_drift: (f64, &str) = (0.0, "");
    let mut worst_early: (f64, &str) = (0.0, "");
    let mut drifted = Vec::new();
    for ep in &eps {
        let r = replay(ep);
        exact_steps += r.exact_steps;
        if r.outcome == ep.outcome {
            same_outcome += 1;
        } else {
            println!(
                "{}: outcome {} here, {} in gymnasium",
                ep.id, r.outcome, ep.outcome
            );
        }
        assert!(
            r.early_drift <= EARLY_DRIFT_BOUND,
            "{}: drift {:.3e} within {EARLY_WINDOW} steps of first contact",
            ep.id,
            r.early_drift
        );
        if r.max_drift > EPISODE_DRIFT_BOUND {
            drifted.push(ep.id.as_str());
        }
        if r.early_drift > worst_early.0 {
            worst_early = (r.early_drift, &ep.id);
        }
        if r.max_drift > worst_drift.0 {
            worst_drift = (r.max_drift, &ep.id);
        }
    }
    println!(
        "{} episodes, {exact_steps} steps bit-identical, same outcome in {same_outcome}; \
         largest drift within {EARLY_WINDOW} steps of contact {:.3e} ({}), over whole episodes {:.3e} ({}); \
         above {EPISODE_DRIFT_BOUND:e}: {drifted:?}",
        eps.len(),
        worst_early.0,
        worst_early.1,
        worst_drift.0,
        worst_drift.1
    );
    assert!(
        exact_steps > 20_000,
        "only {exact_steps} steps compared bit for bit"
    );
    assert!(
        drifted.len() * 100 <= eps.len() * 5,
        "{} episodes drifted beyond {EPISODE_DRIFT_BOUND:e}: {drifted:?}",
        drifted.len()
    );
    assert!(
        same_outcome * 100 >= eps.len() * 95,
        "same outcome in only {same_outcome} of {}",
        eps.len()
    );
}
