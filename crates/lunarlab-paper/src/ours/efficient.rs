//! The report's "Learning to land in few steps" section (lunarlab's, beyond
//! the paper): the data-efficient presets against the baselines they are
//! built on, all checked every few thousand env steps, with the controller
//! that teaches the guided one and the policy cloned from its
//! demonstrations as the baselines that tell learning from copying.

use super::study::Study;

const STRONG: &str = "efficient-dqn-strong";
const EFFICIENT: &str = "efficient-dqn-efficient";
const GUIDED: &str = "efficient-dqn-guided";
const GUIDED_EFFICIENT: &str = "efficient-dqn-guided-efficient";

/// The section.
pub(super) const FEW_STEPS: Study = Study {
    id: "few-steps",
    title: "Learning to land in few steps",
    intro: "Beyond the paper: lunarlab's fast update spent on data efficiency. dqn-efficient is dqn-strong with 4 \
            updates per env step from the 1,000th, epsilon linear to its floor over the first 20,000 env steps, a \
            soft target update with tau 0.005 and a shrink-and-perturb reset every 20,000 updates; no controller. \
            dqn-guided-efficient adds the controller's demonstrations: 10 of its episodes in replay (their env \
            steps counted), 20,000 pretraining updates on them alone with DQfD's large-margin loss before its \
            first env step, their share of each batch falling from a half to none by 100,000 env steps. The \
            cloned row stops after the demonstrations and the pretraining: what copying alone gives.",
    rows: &[STRONG, EFFICIENT, GUIDED, GUIDED_EFFICIENT, "efficient-dqn-cloned"],
    curves: &[STRONG, EFFICIENT, GUIDED, GUIDED_EFFICIENT],
    png: "figures/validation-few-steps.png",
    figure_title: "Learning to land in few steps: greedy validation score (lunarlab protocol)",
    caption: "Greedy validation score against env steps over the first 150,000 (the controller's included): \
              line = mean across seeds of each seed's latest check on a grid of 2,500 env steps; band = lowest to \
              highest seed; each score floored at -300 first (a raced check's partial mean can reach about -2,000). Dotted: the fewest env steps to an evaluation average of 200 published for this task, \
              with and without demonstrations (DI-engine's documentation, the SQL policy page's table; one run \
              each).",
    shown_steps: 150_000,
    published: &[
        (
            31_376.0,
            "SQIL with demos, 31,376 (DI-engine docs, SQL policy page)",
        ),
        (35_856.0, "SQIL, 2nd run, 35,856"),
        (83_016.0, "DQN, 83,016 (DI-engine docs, SQL policy page)"),
    ],
    table_caption: "Learning to land in few steps: env steps to 200 and the final agent",
    chosen: "The presets' constants were chosen on training seeds 100 and up and validation episodes only \
             (results/efficient/README.md).",
    teacher_label: "gymnasium's landing controller (the teacher)",
    teacher: |r| Some(&r.gym),
    fewer: &[(EFFICIENT, STRONG), (GUIDED_EFFICIENT, GUIDED)],
    guided: GUIDED_EFFICIENT,
    unguided: EFFICIENT,
    category: "ours (learning to land in few steps)",
};
