//! The committed full report links only committed files. Its numbers, and
//! every other quoted result, are checked in their row and column by
//! `tests/numbers.rs`.

use std::path::Path;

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
