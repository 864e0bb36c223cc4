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
