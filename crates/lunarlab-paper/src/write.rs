//! Writing the report: its pages, its data as CSV (the training log
//! gzip-compressed) and `results.json`.

use std::path::{Path, PathBuf};

use lunarlab_report::{html, markdown};

use crate::data::{evaluation_csv, summary_csv, training_csv, validation_csv};
use crate::files::write_file;
use crate::model::Reproduction;
use crate::report::build;
use crate::{ours, sweep, PaperError};

/// `bytes` gzip-compressed (deterministically: no file name or time in
/// the header), so the training log of a full run is small enough to
/// commit beside the report that links it.
fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write as _;
    let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    encoder.write_all(bytes).expect("writing to memory");
    encoder.finish().expect("writing to memory")
}

/// Writes `index.html`, `README.md`, `results.json` and the CSVs into
/// `out` (the figures must be drawn already: see [`crate::curve_figures`],
/// [`crate::flights`], [`crate::Q_SURFACE_PNG`]) and returns their paths.
pub fn write(r: &Reproduction, out: &Path) -> Result<Vec<PathBuf>, PaperError> {
    r.check()?;
    let report = build(r);
    let mut written = vec![
        write_file(
            out,
            "data/training-episodes.csv.gz",
            &gzip(training_csv(r).as_bytes()),
        )?,
        write_file(
            out,
            "data/validation-checks.csv",
            validation_csv(r).as_bytes(),
        )?,
        write_file(
            out,
            "data/evaluation-episodes.csv",
            evaluation_csv(r).as_bytes(),
        )?,
        write_file(out, "data/summary.csv", summary_csv(&report).as_bytes())?,
        write_file(
            out,
            "results.json",
            serde_json::to_string_pretty(&report)?.as_bytes(),
        )?,
    ];
    if let Some(choice) = ours::sweep_choice(r) {
        written.push(write_file(
            out,
            sweep::CHOSEN_FILE,
            choice.to_toml().as_bytes(),
        )?);
    }
    written.push(markdown::write_markdown(&report, out, "README.md")?);
    written.push(html::write_html(&report, out)?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use lunarlab_eval::{Evaluation, PaperMetrics};
    use lunarlab_train::Protocol;

    use super::{write, PaperError, Reproduction};
    use crate::plan::Plan;

    #[test]
    fn an_incomplete_reproduction_is_refused_before_anything_is_written() {
        let nothing = Evaluation {
            episodes: Vec::new(),
            metrics: PaperMetrics::from_episodes(&[]),
        };
        let plan = Plan::from_toml(
            "seeds = 1\neval_episodes = 1\ntabular_sets = []\ndeep_sets = []\nfigure2_seeds = 1\nfigure2_sets = []",
            "test",
            None,
        )
        .unwrap();
        let r = Reproduction {
            preset: "test".into(),
            plan_text: String::new(),
            description: String::new(),
            plan,
            seeds_override: None,
            protocols: vec![Protocol::Paper],
            machine: String::new(),
            built_by: String::new(),
            outcomes: Vec::new(),
            epsilon: Vec::new(),
            gym: nothing,
            gym_continuous: None,
            q_surface: None,
            behaviour: Vec::new(),
        };
        let dir = std::env::temp_dir().join("lunarlab-paper-incomplete-test");
        let err = write(&r, &dir).unwrap_err();
        assert!(matches!(err, PaperError::Incomplete(_)), "{err}");
        assert!(err.to_string().contains("table1-q-learning"), "{err}");
        assert!(!dir.join("index.html").exists());
    }
}
