//! Embeds the `reproduce` presets, `configs/reproduce/<name>.toml`, so
//! `lunarlab reproduce --preset NAME` works from any directory.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    // Read when the script runs, not when it was compiled (`env!`): a target
    // folder copied from another checkout reuses the compiled script, which
    // would otherwise embed that checkout's presets.
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let dir = Path::new(&manifest).join("../../configs/reproduce");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut plans = Vec::new();
    if let Ok(entries) = std::fs::read_dir(&dir) {
        for entry in entries.flatten() {
            let path = entry.path();
            if path.extension().is_some_and(|e| e == "toml") {
                println!("cargo:rerun-if-changed={}", path.display());
                let name = path.file_stem().unwrap().to_string_lossy().into_owned();
                plans.push((name, path.canonicalize().unwrap()));
            }
        }
    }
    plans.sort();
    let mut code = String::from(
        "/// Every `reproduce` preset: (name, TOML text).\npub const REPRODUCE_PRESETS: &[(&str, &str)] = &[\n",
    );
    for (name, path) in &plans {
        writeln!(
            code,
            "    ({name:?}, include_str!({:?})),",
            path.display().to_string()
        )
        .unwrap();
    }
    code.push_str("];\n");
    let out = Path::new(&std::env::var("OUT_DIR").unwrap()).join("plans.rs");
    std::fs::write(out, code).unwrap();
}
