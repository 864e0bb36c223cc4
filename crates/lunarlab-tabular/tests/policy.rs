//! Epsilon-greedy as the paper's equation and the documented tie rules;
//! the trained agent as a `lunarlab_env::Policy` that `lunarlab_eval`
//! evaluates.

use lunarlab_env::seeds::EVAL_SEED_BASE;
use lunarlab_env::{Action, LunarLander, LunarLanderConfig, Policy};
use lunarlab_eval::{evaluate, EvalConfig};
use lunarlab_rng::Generator;
use lunarlab_tabular::{
    epsilon_greedy, greedy, AgentPolicy, PaperTileCoder, Preset, QFunction, Resolution,
    TabularConfig, TabularLearner, TieBreak,
};

#[test]
fn the_greedy_action_gets_one_minus_eps_plus_eps_over_four() {
    let mut rng = Generator::from_seed(1);
    let values = [0.0, 1.0, -1.0, 0.5];
    let eps = 0.2;
    let n = 200_000;
    let mut counts = [0usize; 4];
    for _ in 0..n {
        counts[epsilon_greedy(&values, eps, TieBreak::Lowest, &mut rng).0] += 1;
    }
    let want = [eps / 4.0, 1.0 - eps + eps / 4.0, eps / 4.0, eps / 4.0];
    for u in 0..4 {
        let share = counts[u] as f64 / n as f64;
        // Four standard errors of a binomial share at n = 200,000.
        let tolerance = 4.0 * (want[u] * (1.0 - want[u]) / n as f64).sqrt();
        assert!(
            (share - want[u]).abs() < tolerance,
            "action {u}: {share} vs {}",
            want[u]
        );
    }
}

#[test]
fn ties_go_to_the_lowest_action_or_to_a_uniform_draw() {
    let mut rng = Generator::from_seed(2);
    assert_eq!(greedy(&[0.0; 4], TieBreak::Lowest, &mut rng), (0, true));
    assert_eq!(
        greedy(&[0.0, 3.0, 3.0, 1.0], TieBreak::Lowest, &mut rng),
        (1, true)
    );
    assert_eq!(
        greedy(&[0.0, 3.0, 2.0, 1.0], TieBreak::Lowest, &mut rng),
        (1, false)
    );
    let mut counts = [0usize; 4];
    for _ in 0..40_000 {
        let (u, tied) = greedy(&[0.0, 3.0, 3.0, 3.0], TieBreak::Random, &mut rng);
        assert!(tied);
        counts[u] += 1;
    }
    assert_eq!(counts[0], 0);
    for count in &counts[1..] {
        assert!(
            (*count as f64 / 40_000.0 - 1.0 / 3.0).abs() < 0.01,
            "{counts:?}"
        );
    }
    // Without a tie, random tie-breaking draws nothing from the stream.
    let before = rng.clone();
    greedy(&[0.0, 1.0, 2.0, 3.0], TieBreak::Random, &mut rng);
    assert_eq!(rng, before);
}

#[test]
fn an_untrained_greedy_agent_does_nothing_and_counts_every_step_as_a_tie() {
    // The paper's explanation of its Monte Carlo agent: zero-initialised
    // values tie, and the tie goes to action 0, "do nothing".
    let q = PaperTileCoder::new(1, Resolution::preset(Preset::Res1)).unwrap();
    let mut policy = AgentPolicy::new(&q, 0.0, TieBreak::Lowest, 0);
    let obs = [0.1, 1.2, 0.3, -0.4, 0.05, 0.0, 0.0, 0.0];
    for _ in 0..10 {
        assert_eq!(policy.act(&obs), Action::Discrete(0));
    }
    assert_eq!(policy.ties(), 10);
    let mut trained = q.clone();
    trained.update(&obs, 2, 1.0);
    let mut policy = AgentPolicy::new(&trained, 0.0, TieBreak::Lowest, 0);
    assert_eq!(policy.act(&obs), Action::Discrete(2));
    assert_eq!(policy.ties(), 0);
    assert_eq!(trained.values(&obs), [0.0, 0.0, 1.0, 0.0]);
}

#[test]
fn an_untrained_trainer_evaluates_through_lunarlab_eval_as_a_noop_pilot() {
    // The held-out evaluation of a fresh table: every greedy choice is a tie
    // won by action 0, so no engine ever fires.
    let config = TabularConfig {
        env: LunarLanderConfig {
            max_episode_steps: 200,
            ..LunarLanderConfig::default()
        },
        ..TabularConfig::default()
    };
    let trainer =
        TabularLearner::new(config.clone(), 0, LunarLander::new(config.env).unwrap()).unwrap();
    let mut policy = trainer.policy(0.0, trainer.run_seed());
    let eval = evaluate(
        &mut policy,
        &EvalConfig {
            episodes: 3,
            seed_base: EVAL_SEED_BASE,
            env: config.env,
        },
    )
    .unwrap();
    assert_eq!(eval.episodes.len(), 3);
    assert!(eval.episodes.iter().all(|e| e.fuel == 0 && e.length > 0));
    let steps: u64 = eval.episodes.iter().map(|e| u64::from(e.length)).sum();
    assert_eq!(policy.ties(), steps);
}
