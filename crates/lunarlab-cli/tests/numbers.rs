//! The numbers `README.md`, `docs/*.md` and `results/**/README.md` quote
//! from runs and benchmarks are the committed results', in their row and
//! column, to the places written: each is marked with the file and key it
//! comes from (`tests/sources/mod.rs` has the markers' rules).

mod sources;

use sources::{check, written_numbers, Found, Source, Sources};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The documents whose markers are checked, each with the fewest numbers
/// its markers must check (so that a lost marker is noticed).
const DOCUMENTS: &[(&str, usize)] = &[
    ("README.md", 213),
    ("docs/protocols.md", 48),
    ("docs/reproduce.md", 8),
    ("docs/performance.md", 136),
    ("results/README.md", 0),
    ("results/full/README.md", 0),
    ("results/efficient/README.md", 188),
    ("results/continuous/README.md", 157),
    ("results/fade/README.md", 217),
    ("results/guide/README.md", 126),
    ("results/validation/README.md", 27),
];

fn read(doc: &str) -> String {
    std::fs::read_to_string(root().join(doc)).unwrap_or_else(|e| panic!("{doc}: {e}"))
}

/// Every marked number of every document is its source's.
#[test]
fn every_marked_number_is_its_source() {
    let mut sources = Sources::new(&root());
    let mut errors = Vec::new();
    for (doc, fewest) in DOCUMENTS {
        let checked = check(&mut sources, doc, &read(doc));
        errors.extend(checked.errors);
        if checked.numbers < *fewest {
            let n = checked.numbers;
            errors.push(format!(
                "{doc}: its markers check {n} numbers, fewer than {fewest}"
            ));
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

/// Every number equal to `old` in a loaded source becomes `new`.
fn replace(source: &mut Source, old: f64, new: f64) -> usize {
    fn walk(v: &mut serde_json::Value, old: f64, new: f64) -> usize {
        match v {
            serde_json::Value::Number(n) if n.as_f64() == Some(old) => {
                *v = serde_json::json!(new);
                1
            }
            serde_json::Value::Array(a) => a.iter_mut().map(|x| walk(x, old, new)).sum(),
            serde_json::Value::Object(o) => o.values_mut().map(|x| walk(x, old, new)).sum(),
            _ => 0,
        }
    }
    match source {
        Source::Json(v) => walk(v, old, new),
        Source::Csv(_, rows) => {
            let cells = rows.iter_mut().flatten();
            let hits = cells.filter(|c| c.parse::<f64>().ok() == Some(old));
            hits.map(|c| *c = new.to_string()).count()
        }
    }
}

/// `doc` checks, and fails once the value `key` holds in `file` moves by
/// `delta` (on a copy of the loaded sources).
fn fails_when_changed(doc: &str, file: &str, key: &str, delta: f64) {
    let text = read(doc);
    let mut sources = Sources::new(&root());
    let before = check(&mut sources, doc, &text);
    assert!(before.errors.is_empty(), "{doc}: {:?}", before.errors);
    let Ok(Found::Numbers(v)) = sources.resolve(file, key) else {
        panic!("{file} {key} holds no number");
    };
    let mut changed = sources.clone();
    let hits = replace(changed.load(file).unwrap(), v[0], v[0] + delta);
    assert!(hits > 0, "{file} {key}: {} was not replaced", v[0]);
    let after = check(&mut changed, doc, &text);
    assert!(
        after.errors.iter().any(|e| e.contains(file)),
        "{doc}: {file} {key} changed from {} to {}, and every check passes",
        v[0],
        v[0] + delta
    );
}

#[test]
fn a_changed_table_cell_fails_the_readme() {
    let key = "Table 1 under both protocols/DQN/lunarlab protocol: score/value";
    fails_when_changed("README.md", "results/full/results.json", key, 0.1);
    let key = "Table 1 under both protocols/SARSA/Paper protocol: success/value";
    fails_when_changed("README.md", "results/full/results.json", key, 0.01);
}

#[test]
fn a_changed_json_value_fails_its_documents() {
    let file = "results/continuous/results.json";
    fails_when_changed(
        "results/continuous/README.md",
        file,
        "strong-slow/windows/4/1",
        0.1,
    );
    let file = "results/efficient/results.json";
    fails_when_changed("README.md", file, "dqn-efficient/to200_median/0", 2.0);
}

/// The few-steps table's medians are recomputed from the report's
/// validation checks: moving one row's first checks to 200 fails it.
#[test]
fn a_changed_validation_check_fails_the_few_steps_table() {
    let doc = "results/efficient/README.md";
    let file = "results/efficient/report/data/validation-checks.csv";
    let text = read(doc);
    let mut sources = Sources::new(&root());
    assert!(check(&mut sources, doc, &text).errors.is_empty());
    let Source::Csv(header, rows) = sources.load(file).unwrap() else {
        panic!("{file} is a CSV");
    };
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let (experiment, steps) = (col("experiment"), col("env_steps"));
    for row in rows
        .iter_mut()
        .filter(|r| r[experiment] == "efficient-dqn-guided")
    {
        row[steps] = (row[steps].parse::<f64>().unwrap() + 2500.0).to_string();
    }
    let errors = check(&mut sources, doc, &text).errors;
    assert!(
        errors
            .iter()
            .any(|e| e.contains(file) || e.contains("dqn-guided")),
        "{file}: dqn-guided's checks moved by 2,500 env steps, and every check passes"
    );
}

/// A written number holds the values that round to it, and no others.
#[test]
fn written_numbers_keep_their_rounding() {
    let w = written_numbers("71,555 (55k) 4.5% 10^4 k1 2^40 -1.5 [0.10, 7.5k] 2.48x v3 0..9");
    let texts: Vec<&str> = w.iter().map(|w| w.text.as_str()).collect();
    assert_eq!(
        texts,
        ["71,555", "55k", "4.5%", "-1.5", "0.10", "7.5k", "2.48", "0"]
    );
    assert!(w[0].holds(71554.5) && w[0].holds(71555.4) && !w[0].holds(71556.0));
    assert!(w[1].holds(54_600.0) && !w[1].holds(55_600.0));
    assert!(w[2].holds(0.045) && w[2].holds(0.0454) && !w[2].holds(4.5));
    assert!(w[3].holds(-1.54) && !w[3].holds(-1.56));
    assert!(w[4].holds(0.1) && !w[4].holds(0.106));
    assert!(w[5].holds(7500.0) && !w[5].holds(7600.0));
}

/// In a checked stretch, a number neither marked nor listed as a
/// non-result is an error; a marked one and a listed budget are not.
#[test]
fn an_unmarked_number_in_a_checked_stretch_fails() {
    let key = "results/full/results.json Table 1 under both protocols/DQN/lunarlab protocol: score";
    let open = "<!-- every number checked -->";
    let close = "<!-- /every number checked -->";
    let unmarked = format!("{open}A budget of 500,000 env steps: 239.3.{close}");
    let marked = format!(
        "{open}A budget of 500,000 env steps: <!-- from: {key} -->239.3 [230.7, 245.7].{close}"
    );
    let mut sources = Sources::new(&root());
    let errors = check(&mut sources, "unmarked.md", &unmarked).errors;
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("239.3"), "{errors:?}");
    let checked = check(&mut sources, "marked.md", &marked);
    assert!(checked.errors.is_empty(), "{:?}", checked.errors);
    assert_eq!(checked.numbers, 3);
}

/// `mean COLUMN` and `sum COLUMN` aggregate the rows the filters keep.
#[test]
fn a_csv_key_means_and_sums_the_filtered_rows() {
    let mut sources = Sources::new(&root());
    let header = ["run", "score"].map(String::from).to_vec();
    let rows = [("a", "1.5"), ("a", "2.5"), ("b", "10")]
        .map(|(r, s)| vec![r.to_string(), s.to_string()])
        .to_vec();
    sources
        .files
        .insert("t.csv".into(), Source::Csv(header, rows));
    let numbers = |key: &str| sources.clone().resolve("t.csv", key);
    assert_eq!(numbers("run=a/mean score"), Ok(Found::Numbers(vec![2.0])));
    assert_eq!(numbers("run=a/sum score"), Ok(Found::Numbers(vec![4.0])));
    assert_eq!(numbers("sum score"), Ok(Found::Numbers(vec![14.0])));
    assert!(numbers("run=c/mean score").is_err());
    assert!(numbers("mean run").is_err());
}
