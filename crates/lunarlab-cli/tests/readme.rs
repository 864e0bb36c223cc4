//! The README's headline table is copied from the committed full
//! reproduction (`results/full/README.md`); this keeps the two in step.

use std::path::Path;

/// The numbers (like `-12.34`, `0.61`, `198.84`) in a line of text.
fn numbers(line: &str) -> Vec<String> {
    line.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter(|t| t.chars().any(|c| c.is_ascii_digit()) && t.contains('.'))
        .map(|t| t.trim_matches('.').to_string())
        .collect()
}

#[test]
fn readme_headline_numbers_come_from_the_committed_full_report() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let report = std::fs::read_to_string(root.join("results/full/README.md"))
        .expect("results/full/README.md is committed");
    let start = readme
        .find("<!-- headline: results/full/README.md -->")
        .expect("the README marks its headline table");
    let end = readme[start..]
        .find("<!-- /headline -->")
        .expect("the headline table's end marker")
        + start;
    let rows: Vec<&str> = readme[start..end]
        .lines()
        .filter(|l| l.starts_with('|') && !l.starts_with("| ---"))
        .skip(1)
        .collect();
    assert!(
        rows.len() >= 9,
        "the headline table has {} rows",
        rows.len()
    );
    for row in rows {
        let found = numbers(row);
        assert!(!found.is_empty(), "no numbers in {row}");
        for n in found {
            assert!(
                report.contains(&n),
                "{n} (in the README row {row:?}) is not in results/full/README.md"
            );
        }
    }
}

/// Every file the committed full report links or names (figures, strips,
/// GIFs, data) is committed beside it: no dead links.
#[test]
fn the_committed_full_report_links_only_committed_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results/full");
    for page in ["README.md", "index.html"] {
        let text = std::fs::read_to_string(root.join(page)).unwrap();
        let mut named = 0;
        for dir in ["data/", "figures/", "strips/", "gifs/"] {
            for (at, _) in text.match_indices(dir) {
                let name: String = text[at..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || "/._-".contains(*c))
                    .collect();
                let name = name.trim_end_matches('.');
                if name.len() > dir.len() {
                    named += 1;
                    assert!(
                        root.join(name).is_file(),
                        "{page} names {name}, which is not committed"
                    );
                }
            }
        }
        assert!(named > 20, "{page} names only {named} files");
    }
}

/// `1234567.0` as `1,234,567` (rounded half away from zero).
fn grouped(value: f64) -> String {
    let digits = format!("{}", value.round().abs() as u64);
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    if value.round() < 0.0 {
        out.insert(0, '-');
    }
    out
}

/// A measured cell of a results.json table: (value, interval).
fn measured(cell: &serde_json::Value) -> (f64, (f64, f64)) {
    let m = &cell["Measured"];
    let i = m["interval"].as_array().expect("an interval");
    (
        m["value"].as_f64().unwrap(),
        (i[0].as_f64().unwrap(), i[1].as_f64().unwrap()),
    )
}

/// What a README row of results/efficient/README.md's report table must
/// hold for the report's row `cells`, with `median` steps to 200: the
/// median, the mean steps with their interval, the test score, the
/// success and the crashes and hovers (as percentages), each as the report
/// rounds it. `Err` names the first one missing.
fn few_steps_row_matches(
    row: &str,
    cells: &[serde_json::Value],
    median: f64,
) -> Result<(), String> {
    let show = |(v, (lo, hi)): (f64, (f64, f64)), d: usize| format!("{v:.d$} [{lo:.d$}, {hi:.d$}]");
    let (steps, (lo, hi)) = measured(&cells[3]);
    let (bad, (bad_lo, bad_hi)) = measured(&cells[7]);
    let expected = [
        format!("| {} (", grouped(median)),
        format!("({} [{}, {}])", grouped(steps), grouped(lo), grouped(hi)),
        show(measured(&cells[5]), 1),
        show(measured(&cells[6]), 2),
        format!(
            "{:.1}% [{:.1}%, {:.1}%]",
            100.0 * bad,
            100.0 * bad_lo,
            100.0 * bad_hi
        ),
    ];
    match expected.iter().find(|e| !row.contains(e.as_str())) {
        Some(missing) => Err(format!("{missing:?} is not in the README row {row:?}")),
        None => Ok(()),
    }
}

/// results/efficient/README.md's table of the report's rows is the
/// committed report's numbers, in their row and column; the medians are
/// recomputed from the report's validation checks.
#[test]
fn the_few_steps_table_is_the_committed_efficient_report() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results/efficient");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("report/results.json")).unwrap())
            .unwrap();
    let table = report["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["id"] == "few-steps")
        .and_then(|s| {
            s["blocks"]
                .as_array()
                .unwrap()
                .iter()
                .find_map(|b| b.get("Table"))
        })
        .expect("the report's few-steps table");
    // First check scoring 200, per experiment and seed.
    let checks = std::fs::read_to_string(root.join("report/data/validation-checks.csv")).unwrap();
    let mut lines = checks.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (experiment, seed, steps, score) = (
        col("experiment"),
        col("seed"),
        col("env_steps"),
        col("score"),
    );
    let mut first = std::collections::BTreeMap::<(String, u64), f64>::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if f[score].parse::<f64>().unwrap() >= 200.0 {
            first
                .entry((f[experiment].to_string(), f[seed].parse().unwrap()))
                .or_insert(f[steps].parse().unwrap());
        }
    }
    let mut checked = 0;
    for (id, label) in [
        ("efficient-dqn-strong", "dqn-strong"),
        ("efficient-dqn-efficient", "dqn-efficient"),
        ("efficient-dqn-guided", "dqn-guided"),
        ("efficient-dqn-guided-efficient", "dqn-guided-efficient"),
    ] {
        let cells = table["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_array().unwrap())
            .find(|r| r[0]["Text"] == label)
            .unwrap_or_else(|| panic!("no report row {label}"));
        let mut reached: Vec<f64> = first
            .iter()
            .filter(|((e, _), _)| e == id)
            .map(|(_, s)| *s)
            .collect();
        assert_eq!(reached.len(), 10, "{id}: every seed reaches 200");
        reached.sort_by(f64::total_cmp);
        let median = (reached[4] + reached[5]) / 2.0;
        let row = readme
            .lines()
            .find(|l| l.starts_with(&format!("| {label} |")) && l.contains(" ("))
            .unwrap_or_else(|| panic!("no README row {label}"));
        few_steps_row_matches(row, cells, median).unwrap();
        // A changed value is caught.
        let mut changed = cells.clone();
        changed[5]["Measured"]["value"] =
            serde_json::json!(cells[5]["Measured"]["value"].as_f64().unwrap() + 0.2);
        assert!(
            few_steps_row_matches(row, &changed, median).is_err(),
            "{label}"
        );
        assert!(
            few_steps_row_matches(row, cells, median + 2.0).is_err(),
            "{label}"
        );
        checked += 1;
    }
    assert_eq!(checked, 4);
}

/// The README row of `variant` in results/continuous/README.md's sweep
/// table must hold each window of its results.json entry (mean [low,
/// high], one decimal) in order, and its lowest point after 200; `Err`
/// names the first cell missing.
fn sweep_row_matches(row: &str, entry: &serde_json::Value) -> Result<(), String> {
    let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
    let windows = entry["windows"].as_array().ok_or("no windows")?;
    for (k, w) in windows.iter().enumerate() {
        let w: Vec<f64> = w
            .as_array()
            .ok_or("a window without a value")?
            .iter()
            .filter_map(|v| v.as_f64())
            .collect();
        let expected = format!("{:.1} [{:.1}, {:.1}]", w[0], w[1], w[2]);
        if cells.get(2 + k) != Some(&expected.as_str()) {
            return Err(format!(
                "window {k}: {expected:?} is not the cell {:?}",
                cells.get(2 + k)
            ));
        }
    }
    let lowest = format!(
        "{:.1} ({}k)",
        entry["lowest_after"].as_f64().ok_or("no lowest point")?,
        entry["lowest_at"].as_f64().ok_or("no lowest point")? / 1000.0
    );
    match cells.last() == Some(&lowest.as_str()) {
        true => Ok(()),
        false => Err(format!("{lowest:?} is not the last cell of {row:?}")),
    }
}

/// results/continuous/README.md's sweep table is its results.json, every
/// window of every variant in its row and column; a changed value fails.
#[test]
fn the_continuous_sweep_table_is_its_results_json() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results/continuous");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let data: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("results.json")).unwrap()).unwrap();
    let variants = data.as_object().unwrap();
    assert!(variants.len() >= 5, "{} variants", variants.len());
    for (variant, entry) in variants {
        let row = readme
            .lines()
            .find(|l| l.starts_with(&format!("| {variant} | ")) && l.contains(" ["))
            .unwrap_or_else(|| panic!("no README row for {variant}"));
        sweep_row_matches(row, entry).unwrap_or_else(|e| panic!("{variant}: {e}"));
        let mut changed = entry.clone();
        changed["windows"][0][0] =
            serde_json::json!(changed["windows"][0][0].as_f64().unwrap() + 0.1);
        assert!(
            sweep_row_matches(row, &changed).is_err(),
            "{variant}: a changed value passes"
        );
    }
}
