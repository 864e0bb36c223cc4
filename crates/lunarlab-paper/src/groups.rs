//! Which experiments make which of the paper's tables and figures.

/// The experiment whose Q-values the report pictures (its seed 0).
pub const Q_SURFACE_OF: &str = "dqn-heuristic";
/// The experiment the epsilon table evaluates again.
pub const EPSILON_OF: &str = "table1-q-learning";

/// The rows of Table 1, in the paper's order, with the paper's own Double
/// DQN (its Algorithm 2) beside the standard one.
pub(crate) const TABLE_1: [&str; 10] = [
    "table1-q-learning",
    "table1-sarsa",
    "table1-monte-carlo",
    "dqn",
    "dqn-heuristic",
    "double-dqn",
    "double-dqn-paper",
    "double-dqn-heuristic",
    "clipped-dqn",
    "clipped-dqn-heuristic",
];
/// The potential-based rows beyond the paper.
pub(crate) const POTENTIAL: [&str; 3] = [
    "dqn-potential",
    "double-dqn-potential",
    "clipped-dqn-potential",
];
/// The tile-coding table's rows.
pub(crate) const TILES: [&str; 5] = [
    "tiles-t2-res1",
    "tiles-t2-res2",
    "tiles-t2-res3",
    "tiles-t4-res2",
    "tiles-t8-res2",
];
/// Figure 2's runs.
pub(crate) const FIGURE_2: [&str; 2] = ["fig2-dqn-b1024", "fig2-dqn-heuristic-b1024"];
/// The rows of the paper's other experiments (its text's batch sizes,
/// learning rates, first-visit Monte Carlo and the heuristic on the
/// classical methods) that no table of the paper shows.
pub(crate) const OTHER_EXPERIMENTS: [&str; 7] = [
    "dqn-batch-128",
    "dqn-lr-1e-4",
    "dqn-lr-1e-3",
    "mc-first-visit",
    "q-learning-heuristic",
    "sarsa-heuristic",
    "monte-carlo-heuristic",
];
/// The experiments whose flights the qualitative claims measure: the
/// tile-coding table's and Table 1's deep agents.
pub fn behaviour_of() -> Vec<&'static str> {
    ids_of(&[&TILES, &TABLE_1[3..]])
}

/// The experiment ids of several groups above, in order.
pub fn ids_of(groups: &[&[&'static str]]) -> Vec<&'static str> {
    groups.iter().flat_map(|g| g.iter().copied()).collect()
}

#[cfg(test)]
mod tests {
    use lunarlab_train::Protocol;

    use super::{ids_of, FIGURE_2, OTHER_EXPERIMENTS, POTENTIAL, TABLE_1, TILES};
    use crate::plan::{Stage, EXPERIMENTS};

    #[test]
    fn every_experiment_is_drawn_or_tabled_once() {
        let mut ids = ids_of(&[&TABLE_1, &POTENTIAL, &TILES, &FIGURE_2, &OTHER_EXPERIMENTS]);
        ids.sort_unstable();
        let mut all: Vec<&str> = EXPERIMENTS
            .iter()
            .filter(|e| e.stage.part() == Protocol::Paper)
            .map(|e| e.id)
            .collect();
        all.sort_unstable();
        assert_eq!(ids, all);
        let mut unique: Vec<&str> = EXPERIMENTS.iter().map(|e| e.id).collect();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), EXPERIMENTS.len());
        assert!(EXPERIMENTS
            .iter()
            .filter(|e| e.stage != Stage::Tabular)
            .all(|e| !e.id.starts_with("tiles")));
    }
}
