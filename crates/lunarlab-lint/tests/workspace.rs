//! No crate of the workspace has an import circle among its modules.

use std::path::Path;

#[test]
fn no_crate_has_an_import_circle() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut checked = 0;
    let mut found = Vec::new();
    for entry in std::fs::read_dir(&crates).unwrap() {
        let src = entry.unwrap().path().join("src");
        if !src.is_dir() {
            continue;
        }
        let graph = lunarlab_lint::module_graph(&src).unwrap();
        for circle in lunarlab_lint::circles(&graph) {
            found.push(format!("{}: {}", src.display(), circle.join(" <-> ")));
        }
        checked += 1;
    }
    assert!(
        checked >= 20,
        "only {checked} crates found under {}",
        crates.display()
    );
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
}
