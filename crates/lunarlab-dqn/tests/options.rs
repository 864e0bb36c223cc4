//! lunarlab's options beyond the paper (n-step returns, a dueling head,
//! prioritized replay, the controller as a guide): they resume bit for bit,
//! export readable weights, count the guide's steps, and refuse bad values.

use lunarlab_dqn::{
    load_weights, save_weights, DqnConfig, DqnLearner, GuideConfig, Head, PrioritizedConfig,
};
use lunarlab_env::{heuristic_action, Action, Env, LunarLander, Policy};
use lunarlab_episode::EpisodeLog;

mod common;
use common::{refusal, trainer};

/// Every option on, on a network small enough for a test.
fn everything_on() -> DqnConfig {
    DqnConfig {
        hidden: vec![16],
        batch_size: 16,
        replay_capacity: 400,
        episodes: 6,
        n_step: 3,
        dueling: true,
        prioritized: PrioritizedConfig {
            enabled: true,
            beta_steps: 2_000,
            ..PrioritizedConfig::default()
        },
        guide: GuideConfig {
            demo_episodes: 2,
            demo_decay_steps: 1_500,
            explore_prob: 0.5,
            explore_decay_steps: 1_500,
            jumpstart_steps: 40,
            jumpstart_stages: 2,
            jumpstart_threshold: -1e9,
            jumpstart_decay_steps: 3_000,
            ..GuideConfig::default()
        },
        env: lunarlab_env::LunarLanderConfig {
            max_episode_steps: 300,
            ..Default::default()
        },
        ..DqnConfig::default()
    }
}

/// Tells the trainer of a passed check after episode 3 (the jump-start
/// curriculum's input).
fn after(t: &mut DqnLearner<LunarLander>) {
    if t.episodes_done() == 3 {
        t.validated(0.0);
    }
}

/// Trains to `episodes`, calling [`after`] after each episode.
fn train_to(t: &mut DqnLearner<LunarLander>, episodes: u64) -> Vec<EpisodeLog> {
    common::train_to(t, episodes, after)
}

#[test]
fn every_option_resumes_bit_identically() {
    let (_, log) = common::assert_resumes_bit_identically(&everything_on(), 6, &[2, 4], after);
    assert!(log.iter().all(|l| l.loss.is_some_and(f64::is_finite)));
}

/// Every option and layer normalisation, on two hidden layers.
fn layer_normed() -> DqnConfig {
    DqnConfig {
        hidden: vec![16, 12],
        layer_norm: true,
        ..everything_on()
    }
}

#[test]
fn layer_norm_resumes_bit_identically() {
    let (whole, log) = common::assert_resumes_bit_identically(&layer_normed(), 6, &[3], after);
    assert!(whole.agent().online().layer_norm());
    assert!(log.iter().all(|l| l.loss.is_some_and(f64::is_finite)));
}

/// Exported layer-normalised weights, read back tensor by tensor and run
/// as the documentation says, give the agent's own action values.
#[test]
fn layer_norm_weights_export_as_documented() {
    let dir = tempfile::tempdir().unwrap();
    let config = DqnConfig {
        episodes: 1,
        dueling: false,
        ..layer_normed()
    };
    let mut t = trainer(&config, 2);
    train_to(&mut t, 1);
    let path = dir.path().join("model.safetensors");
    let mut agent = t.agent().clone();
    save_weights(agent.online(), Head::Plain, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let tensor = |name: &str| -> Vec<f64> {
        let t = st.tensor(name).unwrap();
        t.data()
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap())))
            .collect()
    };
    assert_eq!(st.tensor("layers.1.ln.weight").unwrap().shape(), [12]);
    assert_eq!(st.len(), 10, "no ln tensors on the output layer");
    let obs = [0.1f32, 1.2, -0.3, -0.4, 0.05, 0.0, 0.0, 0.0];
    let mut h: Vec<f64> = obs.iter().map(|&v| f64::from(v)).collect();
    for (i, width) in [16, 12, 4].into_iter().enumerate() {
        let (w, b) = (
            tensor(&format!("layers.{i}.weight")),
            tensor(&format!("layers.{i}.bias")),
        );
        let z: Vec<f64> = (0..width)
            .map(|j| {
                b[j] + h
                    .iter()
                    .enumerate()
                    .map(|(k, x)| x * w[k * width + j])
                    .sum::<f64>()
            })
            .collect();
        h = if i < 2 {
            let (g, beta) = (
                tensor(&format!("layers.{i}.ln.weight")),
                tensor(&format!("layers.{i}.ln.bias")),
            );
            let mean = z.iter().sum::<f64>() / width as f64;
            let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / width as f64;
            (0..width)
                .map(|j| (g[j] * (z[j] - mean) / (var + 1e-5).sqrt() + beta[j]).max(0.0))
                .collect()
        } else {
            z
        };
    }
    let q = agent.q_values(&obs);
    for k in 0..4 {
        assert!((h[k] - f64::from(q[k])).abs() < 1e-4, "{q:?} vs {h:?}");
    }
    let back = load_weights(&path, &config.layer_sizes(), Head::Plain).unwrap();
    assert!(back.layer_norm());
    assert_eq!(back.params(), agent.online().params());
}

#[test]
fn demonstration_episodes_are_the_controllers_and_count_as_env_steps() {
    let config = everything_on();
    let mut t = trainer(&config, 7);
    let rows = train_to(&mut t, 3);
    let mut env = LunarLander::new(config.env).unwrap();
    let mut controller = ControllerPolicy;
    for row in &rows[..2] {
        let (score, length) = fly(&mut env, &mut controller, row.seed);
        assert_eq!(
            (row.score, row.length),
            (score, length),
            "episode {}",
            row.episode
        );
    }
    let demos = t.demos().unwrap();
    assert_eq!(demos.len() as u32, rows[0].length + rows[1].length);
    assert_eq!(
        rows[2].env_steps,
        rows.iter().map(|r| u64::from(r.length)).sum::<u64>()
    );
    // The jump-start horizon: 40 at first, 20 after the check passed
    // after episode 3 (the deadline's cap is above 20 until 1,500 steps;
    // three episodes are at most 900), 0 after the second.
    assert!(rows[2].env_steps <= 900);
    assert_eq!(t.guided_steps(), 20);
    t.validated(0.0);
    assert_eq!(t.guided_steps(), 0, "the last stage is 0");
    t.validated(0.0);
    assert_eq!(t.guided_steps(), 0);
}

struct ControllerPolicy;

impl Policy for ControllerPolicy {
    fn act(&mut self, obs: &lunarlab_env::Observation) -> Action {
        heuristic_action(obs, false)
    }
}

fn fly(env: &mut LunarLander, policy: &mut dyn Policy, seed: u64) -> (f64, u32) {
    let mut obs = Env::reset(env, Some(seed));
    let (mut score, mut length) = (0.0, 0);
    loop {
        let step = Env::step(env, policy.act(&obs)).unwrap();
        score += step.reward;
        length += 1;
        if step.done() {
            return (score, length);
        }
        obs = step.obs;
    }
}

#[test]
fn the_jumpstart_horizon_falls_to_zero_on_its_deadline_without_checks() {
    let g = GuideConfig {
        jumpstart_steps: 100,
        jumpstart_stages: 4,
        jumpstart_decay_steps: 1_000,
        ..GuideConfig::default()
    };
    assert_eq!(g.jumpstart_at(0, 0), 100);
    assert_eq!(g.jumpstart_at(1, 0), 75);
    assert_eq!(g.jumpstart_at(0, 500), 50);
    assert_eq!(g.jumpstart_at(0, 1_000), 0);
    assert_eq!(g.demo_ratio_at(50_000), 0.25);
    assert_eq!(g.demo_ratio_at(200_000), 0.0);
}

#[test]
fn the_margin_fades_on_its_own_schedule_when_it_has_one() {
    let g = GuideConfig {
        margin_weight: 2.0,
        demo_decay_steps: 1_000,
        ..GuideConfig::default()
    };
    // 0: the share's schedule.
    assert_eq!(g.margin_weight_at(500), 1.0);
    assert_eq!(g.margin_weight_at(1_000), 0.0);
    let own = GuideConfig {
        margin_decay_steps: 4_000,
        ..g
    };
    assert_eq!(own.margin_weight_at(1_000), 1.5);
    assert_eq!(own.margin_weight_at(4_000), 0.0);
    assert_eq!(own.demo_ratio_at(500), 0.25);
    let refused = refusal("[guide]\nmargin_decay_steps = 100000001\n");
    assert!(
        refused.contains("guide.margin_decay_steps = 100000001")
            && refused.contains("0 (the share's schedule) to 100000000"),
        "{refused}"
    );
}

/// The exported dueling weights, read back tensor by tensor and combined
/// as the documentation says (`Q = V + A - mean(A)`), give the agent's own
/// action values: what a plain numpy forward pass computes.
#[test]
fn dueling_weights_export_as_documented() {
    let dir = tempfile::tempdir().unwrap();
    let config = DqnConfig {
        episodes: 1,
        ..everything_on()
    };
    let mut t = trainer(&config, 2);
    train_to(&mut t, 1);
    let path = dir.path().join("model.safetensors");
    let agent = t.agent();
    save_weights(agent.online(), Head::Dueling, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let tensor = |name: &str| -> Vec<f32> {
        st.tensor(name)
            .unwrap()
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let mut names = st.names();
    names.sort();
    assert_eq!(
        names,
        [
            "advantage.bias",
            "advantage.weight",
            "layers.0.bias",
            "layers.0.weight",
            "value.bias",
            "value.weight"
        ]
    );
    let obs = [0.1f32, 1.2, -0.3, -0.4, 0.05, 0.0, 0.0, 0.0];
    let (w0, b0) = (tensor("layers.0.weight"), tensor("layers.0.bias"));
    let hidden: Vec<f64> = (0..16)
        .map(|j| {
            let z = f64::from(b0[j])
                + (0..8)
                    .map(|i| f64::from(obs[i]) * f64::from(w0[i * 16 + j]))
                    .sum::<f64>();
            z.max(0.0)
        })
        .collect();
    let linear = |w: &[f32], b: &[f32], outs: usize, k: usize| {
        f64::from(b[k])
            + (0..16)
                .map(|i| hidden[i] * f64::from(w[i * outs + k]))
                .sum::<f64>()
    };
    let (vw, vb, aw, ab) = (
        tensor("value.weight"),
        tensor("value.bias"),
        tensor("advantage.weight"),
        tensor("advantage.bias"),
    );
    let v = linear(&vw, &vb, 1, 0);
    let a: Vec<f64> = (0..4).map(|k| linear(&aw, &ab, 4, k)).collect();
    let mean = a.iter().sum::<f64>() / 4.0;
    let mut agent = agent.clone();
    let q = agent.q_values(&obs);
    for k in 0..4 {
        assert!((v + a[k] - mean - f64::from(q[k])).abs() < 1e-4, "{q:?}");
    }
    let back = load_weights(&path, &config.layer_sizes(), Head::Dueling).unwrap();
    assert_eq!(back.params(), agent.online().params());
    let err = load_weights(&path, &config.layer_sizes(), Head::Plain)
        .unwrap_err()
        .to_string();
    assert!(err.contains("Plain"), "{err}");
}

#[test]
fn bad_values_name_the_key_the_value_and_the_range() {
    for (text, key, value) in [
        ("n_step = 0", "n_step", "0"),
        ("n_step = 21", "n_step", "21"),
        (
            "n_step = 3\n[heuristic]\nmode = \"vanishing\"",
            "n_step",
            "3",
        ),
        ("[prioritized]\nalpha = 1.5", "prioritized.alpha", "1.5"),
        (
            "[prioritized]\nbeta_steps = 0",
            "prioritized.beta_steps",
            "0",
        ),
        ("[guide]\ndemo_ratio = 2.0", "guide.demo_ratio", "2"),
        ("[guide]\nexplore_prob = -0.1", "guide.explore_prob", "-0.1"),
        (
            "[guide]\njumpstart_steps = 200000",
            "guide.jumpstart_steps",
            "200000",
        ),
        (
            "[guide]\njumpstart_stages = 0",
            "guide.jumpstart_stages",
            "0",
        ),
    ] {
        let err = refusal(text);
        assert!(
            err.contains(&format!("{key} = {value}")) && err.contains("allowed"),
            "{text:?}: {err}"
        );
    }
    let err = refusal("[guide]\ndemo_episode = 3");
    assert!(err.contains("demo_episode"), "{err}");
}

#[test]
fn options_off_leave_the_written_configuration_as_it_was() {
    let toml = DqnConfig::default().to_toml();
    for key in [
        "n_step =",
        "dueling =",
        "layer_norm =",
        "[prioritized]",
        "[guide]",
    ] {
        assert!(
            !toml.lines().any(|l| l.starts_with(key)),
            "{key} in\n{toml}"
        );
    }
    for on in [everything_on(), layer_normed()] {
        assert_eq!(DqnConfig::from_toml_str(&on.to_toml()).unwrap(), on);
    }
}
