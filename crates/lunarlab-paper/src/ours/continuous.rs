//! The report's "Continuous control" section (lunarlab's, beyond the
//! paper): SAC and TD3 on LunarLanderContinuous-v3 with RL Zoo's tuned
//! hyperparameters, and SAC guided by the continuous landing controller, a
//! teacher that fades, beside that controller on the same episodes.

use super::study::Study;

const SAC: &str = "continuous-sac";
const TD3: &str = "continuous-td3";
const GUIDED: &str = "continuous-sac-guided";

/// The section.
pub(super) const CONTINUOUS: Study = Study {
    id: "continuous",
    title: "Continuous control",
    intro: "Beyond the paper: the continuous lander (gymnasium's LunarLanderContinuous-v3, the same env bit for \
            bit until first contact) flown by SAC and TD3 with RL Zoo's tuned hyperparameters (rl-baselines3-zoo \
            hyperparams/sac.yml and td3.yml: [400, 300] networks, one update per env step after 10,000 random \
            steps), and sac-guided: SAC taught by the continuous landing controller, which flies its first 5 \
            episodes into a buffer of their own (their env steps counted). The agent pretrains on them, then takes \
            a share of each batch from them and clones the controller's actions where its critic prefers them \
            (the Q-filter), with a weight on TD3+BC's scale; share and weight fade to 0.",
    rows: &[SAC, TD3, GUIDED],
    curves: &[SAC, TD3, GUIDED],
    png: "figures/validation-continuous.png",
    figure_title: "Continuous control: greedy validation score (lunarlab protocol)",
    caption: "Greedy validation score against env steps (the controller's included): line = mean across seeds of \
              each seed's latest check on a grid of 2,500 env steps; band = lowest to highest seed; each score \
              floored at -300 first. Dotted: published figures for this task. SLM-Lab's CrossQ crosses a training \
              average of 200 near 150,000 frames (SLM-Lab v5 benchmark); RL Zoo's SAC scores 260.4 after 500,000 \
              steps and its TD3 207.5 after 300,000 (rl-baselines3-zoo benchmark.md, one run each; neither \
              publishes a curve).",
    shown_steps: 500_000,
    published: &[
        (150_000.0, "CrossQ, training mean 200 near 150k (SLM-Lab)"),
        (300_000.0, "TD3 207.5 at 300k (RL Zoo)"),
        (500_000.0, "SAC 260.4 at 500k (RL Zoo)"),
    ],
    table_caption: "Continuous control: env steps to 200 and the final agent",
    chosen: "sac and td3 are RL Zoo's values; sac-guided's guidance was chosen on training seeds 100 and up and \
             validation episodes only (scripts/continuous-guide-sweep.sh, results/continuous/README.md).",
    teacher_label: "gymnasium's continuous landing controller (the teacher)",
    teacher: |r| r.gym_continuous.as_ref(),
    fewer: &[(GUIDED, SAC)],
    guided: GUIDED,
    unguided: SAC,
    category: "ours (continuous control)",
};
