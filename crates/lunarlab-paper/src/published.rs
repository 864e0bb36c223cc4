//! The paper's published numbers, every row of its three tables, keyed by
//! the experiment (`plan::EXPERIMENTS`) that reproduces the row (the
//! epsilon table's rows by `epsilon-E`). The one copy in the workspace.

use serde::Serialize;

/// Which of the paper's tables a row is from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum PaperTable {
    /// "Evaluation results for different reinforcement learning algorithms."
    Algorithms,
    /// "Evaluation results for different tile coding."
    TileCoding,
    /// "Evaluation results for different epsilon."
    Epsilon,
}

/// A row of one of the paper's tables: its four published metrics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperRow {
    /// Which table.
    pub table: PaperTable,
    /// The row's label in that table.
    pub row: &'static str,
    /// Average fuel consumption.
    pub fuel: f64,
    /// Average terminal score.
    pub terminal: f64,
    /// Average score.
    pub score: f64,
    /// Probability of success.
    pub success: f64,
}

const fn row(
    table: PaperTable,
    row: &'static str,
    [fuel, terminal, score, success]: [f64; 4],
) -> PaperRow {
    PaperRow {
        table,
        row,
        fuel,
        terminal,
        score,
        success,
    }
}

use PaperTable::{Algorithms, Epsilon, TileCoding};

/// Every published row, as (preset name, row), in the paper's order.
pub const PAPER_ROWS: [(&str, PaperRow); 17] = [
    (
        "table1-q-learning",
        row(Algorithms, "Q Learning", [271.90, -11.98, 65.09, 0.26]),
    ),
    (
        "table1-sarsa",
        row(Algorithms, "SARSA", [331.02, -19.16, 25.41, 0.10]),
    ),
    (
        "table1-monte-carlo",
        row(Algorithms, "Monte Carlo", [0.72, -100.00, -133.92, 0.00]),
    ),
    ("dqn", row(Algorithms, "DQN", [354.8, 82.02, 198.84, 0.63])),
    (
        "dqn-heuristic",
        row(Algorithms, "DQN+Heuristic", [201.34, 99.0, 258.23, 0.99]),
    ),
    (
        "double-dqn",
        row(Algorithms, "Double DQN", [141.6, 11.99, 104.82, 0.5]),
    ),
    (
        "double-dqn-heuristic",
        row(
            Algorithms,
            "Double DQN+Heuristic",
            [218.08, 77.0, 228.52, 0.86],
        ),
    ),
    (
        "clipped-dqn",
        row(Algorithms, "Clipped DQN", [206.09, 97.0, 254.4, 0.98]),
    ),
    (
        "clipped-dqn-heuristic",
        row(
            Algorithms,
            "Clipped DQN+Heuristic",
            [259.7, 98.0, 248.33, 0.9],
        ),
    ),
    (
        "tiles-t2-res1",
        row(TileCoding, "T=2, res1", [785.46, -11.04, -145.39, 0.00]),
    ),
    (
        "tiles-t2-res2",
        row(TileCoding, "T=2, res2", [519.93, -53.98, -43.45, 0.01]),
    ),
    (
        "tiles-t2-res3",
        row(TileCoding, "T=2, res3", [274.39, -91.11, -64.27, 0.02]),
    ),
    (
        "tiles-t4-res2",
        row(TileCoding, "T=4, res2", [484.53, -31.98, -10.98, 0.05]),
    ),
    (
        "tiles-t8-res2",
        row(TileCoding, "T=8, res2", [808.85, 2.93, -54.05, 0.00]),
    ),
    (
        "epsilon-0.00",
        row(Epsilon, "epsilon=0.00", [294.47, -31.96, 43.30, 0.15]),
    ),
    (
        "epsilon-0.01",
        row(Epsilon, "epsilon=0.01", [320.97, -26.90, 19.64, 0.07]),
    ),
    (
        "epsilon-0.05",
        row(Epsilon, "epsilon=0.05", [290.89, -41.98, -13.38, 0.16]),
    ),
];

/// The paper's row for a preset name, if it has one.
pub fn paper_row(name: &str) -> Option<PaperRow> {
    PAPER_ROWS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, row)| *row)
}

#[cfg(test)]
mod tests {
    use super::{paper_row, Algorithms, Epsilon, TileCoding, PAPER_ROWS};

    #[test]
    fn the_three_tables_have_the_papers_row_counts() {
        let count = |t| PAPER_ROWS.iter().filter(|(_, r)| r.table == t).count();
        assert_eq!(count(Algorithms), 9);
        assert_eq!(count(TileCoding), 5);
        assert_eq!(count(Epsilon), 3);
        assert_eq!(paper_row("dqn-heuristic").unwrap().score, 258.23);
        assert!(paper_row("nope").is_none());
    }
}
