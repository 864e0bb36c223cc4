//! Writing the report: its pages, its data as CSV (the training log
//! gzip-compressed), `results.json`, and the reproduction itself as the
//! data file the report can be rendered again from ([`crate::DATA_FILE`]).

use std::path::{Path, PathBuf};

use lunarlab_report::{html, markdown};

use crate::data::{evaluation_csv, summary_csv, training_csv, validation_csv};
use crate::files::{gzip, write_file};
use crate::model::Reproduction;
use crate::report::build;
use crate::{ours, sweep, PaperError};

/// Writes `index.html`, `README.md`, `results.json`, the CSVs and the
/// data file ([`crate::DATA_FILE`]) into `out` (the figures must be drawn
/// already: see [`crate::curve_figures`], [`crate::flights`],
/// [`crate::Q_SURFACE_PNG`]) and returns their paths.
pub fn write(r: &Reproduction, out: &Path) -> Result<Vec<PathBuf>, PaperError> {
    r.check()?;
    let data = crate::stored::write_data(r, out)?;
    let mut written = write_report(r, out)?;
    written.insert(0, data);
    Ok(written)
}

/// Writes the report of a checked `r` into `out`: everything [`write()`]
/// does but the data file.
fn write_report(r: &Reproduction, out: &Path) -> Result<Vec<PathBuf>, PaperError> {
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

/// The program as the report names it: "lunarlab 0.1.0, commit abc".
pub fn built_by((version, commit): &(String, String)) -> String {
    format!("lunarlab {version}, commit {commit}")
}

/// Renders the report in `out` again from its data file
/// ([`crate::DATA_FILE`]), without training: the charts, the Q-surface,
/// the pages, `results.json` and the CSVs, as [`write()`] wrote them. The
/// strips and GIFs, which need the trained weights, and `timings.json` are
/// left as they are. The report names `built_by` as its program, with the
/// data's own when that differs. Returns the files written.
pub fn render_again(out: &Path, built_by: &str) -> Result<Vec<PathBuf>, PaperError> {
    let mut r = crate::stored::read_data(out)?;
    r.check()?;
    if r.built_by != built_by {
        r.built_by = format!("{built_by}, from the data of {}", r.built_by);
    }
    crate::draw_charts(&r, out)?;
    write_report(&r, out)
}

#[cfg(test)]
mod tests {
    use lunarlab_eval::{Evaluation, PaperMetrics};
    use lunarlab_train::Protocol;

    use super::{write, PaperError, Reproduction};
    use crate::plan::Plan;
    use crate::sweep::SweepChoice;

    /// A reproduction of a one-line plan with nothing trained.
    fn nothing_trained() -> Reproduction {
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
        Reproduction {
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
            recorded_sweep: None,
        }
    }

    #[test]
    fn the_sweep_record_is_the_datas_own_when_it_has_one() {
        let mut r = nothing_trained();
        let built_in = SweepChoice::recorded().unwrap();
        assert_eq!(r.sweep_record(), Some(built_in.clone()));
        let mut own = built_in;
        own.built_by = "lunarlab 0.0.1, commit 0123456789ab".into();
        r.recorded_sweep = Some(own.clone());
        assert_eq!(r.sweep_record(), Some(own));
    }

    #[test]
    fn an_incomplete_reproduction_is_refused_before_anything_is_written() {
        let r = nothing_trained();
        let dir = std::env::temp_dir().join("lunarlab-paper-incomplete-test");
        let err = write(&r, &dir).unwrap_err();
        assert!(matches!(err, PaperError::Incomplete(_)), "{err}");
        assert!(err.to_string().contains("table1-q-learning"), "{err}");
        assert!(!dir.join("index.html").exists());
    }
}
