//! Every committed report under `results/` that has its data file
//! (`data/reproduction.json.gz`) renders again, in a copy, into exactly the
//! files committed: its pages, `results.json`, charts and CSVs, byte for
//! byte (its strips, GIFs and `timings.json` are left as they are by
//! rendering again, so they compare equal too).

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

#[path = "support/report_files.rs"]
mod report_files;
use report_files::files_under;

/// The report folders under `results/` that must have a data file, and
/// are checked. A folder of `results/` with a data file is checked whether
/// listed or not.
const REPORTS: &[&str] = &["efficient/report", "full", "guide/report"];

/// The repository's `results/`.
fn results() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results")
}

/// The folders to check: [`REPORTS`], and every folder of `results/` with
/// a data file.
fn reports_to_check() -> Vec<String> {
    let mut names: Vec<String> = REPORTS.iter().map(|n| n.to_string()).collect();
    for entry in fs::read_dir(results()).unwrap().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.path().join(lunarlab_paper::DATA_FILE).exists() && !names.contains(&name) {
            names.push(name);
        }
    }
    names.sort();
    names
}

/// The program that rendered the committed report in `dir`: its README's
/// "Built by" line, up to the data's own program when it names one (a
/// report rendered again by `--report-only`), else `data_built_by`.
fn renderer(dir: &Path, data_built_by: &str) -> String {
    let readme = fs::read_to_string(dir.join("README.md")).unwrap_or_default();
    readme
        .lines()
        .find_map(|line| line.strip_prefix("- Built by "))
        .map(|line| line.split(", from the data of ").next().unwrap_or(line))
        .map_or_else(|| data_built_by.to_string(), str::to_string)
}

/// Renders the committed report `name` again in a copy and returns the
/// files that differ from the committed ones, or are new or missing.
fn rendered_again_differs(name: &str) -> Vec<String> {
    let committed = results().join(name);
    let files = files_under(&committed);
    let copy = tempfile::tempdir().unwrap();
    for (path, bytes) in &files {
        let to = copy.path().join(path);
        fs::create_dir_all(to.parent().unwrap()).unwrap();
        fs::write(to, bytes).unwrap();
    }
    // As the program that rendered it, so the report's commit line stays.
    let data =
        lunarlab_paper::read_data(copy.path()).unwrap_or_else(|e| panic!("results/{name}: {e}"));
    assert!(
        data.plan.lunarlab.is_none() || data.recorded_sweep.is_some(),
        "results/{name}: its data holds no sweep record, so its report would change with {}",
        lunarlab_paper::sweep::RECORDED_PATH
    );
    let built_by = renderer(&committed, &data.built_by);
    lunarlab_paper::render_again(copy.path(), &built_by)
        .unwrap_or_else(|e| panic!("results/{name}: {e}"));
    let again = files_under(copy.path());
    let paths: BTreeSet<&PathBuf> = files.keys().chain(again.keys()).collect();
    paths
        .into_iter()
        .filter(|path| files.get(*path) != again.get(*path))
        .map(|path| format!("results/{name}/{}", path.display()))
        .collect()
}

#[test]
fn every_committed_report_with_its_data_renders_again_the_same() {
    for name in REPORTS {
        let data = results().join(name).join(lunarlab_paper::DATA_FILE);
        assert!(
            data.exists(),
            "results/{name} is listed but has no {}: make it again with lunarlab reproduce --out results/{name} (with its preset)",
            lunarlab_paper::DATA_FILE
        );
    }
    let checked = reports_to_check();
    eprintln!(
        "committed reports rendered again: {}",
        if checked.is_empty() {
            "none (no folder of results/ has its data file yet)".to_string()
        } else {
            checked.join(", ")
        }
    );
    let differ: Vec<String> = checked
        .iter()
        .flat_map(|name| rendered_again_differs(name))
        .collect();
    assert!(
        differ.is_empty(),
        "rendered again, these files differ from the committed ones: {}",
        differ.join(", ")
    );
}
