//! Embeds every training preset, `configs/<family>/<name>.toml`, into the
//! library, so `--preset NAME` works from any directory and every front end
//! (the command line, `reproduce`, scripts) sees the same presets.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    // Read when the script runs, not when it was compiled (`env!`): a target
    // folder copied from another checkout reuses the compiled script, which
    // would otherwise embed that checkout's presets.
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let configs = Path::new(&manifest).join("../../configs");
    let mut presets = Vec::new();
    for family in ["tabular", "dqn", "continuous"] {
        let dir = configs.join(family);
        println!("cargo:rerun-if-changed={}", dir.display());
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.extension().is_some_and(|e| e == "toml") {
                println!("cargo:rerun-if-changed={}", path.display());
                let name = path.file_stem().unwrap().to_string_lossy().into_owned();
                presets.push((family, name, path.canonicalize().unwrap()));
            }
        }
    }
    presets.sort();
    let mut code = String::from(
        "/// Every training preset: (family, name, TOML text).\npub const PRESETS: &[(&str, &str, &str)] = &[\n",
    );
    for (family, name, path) in &presets {
        writeln!(
            code,
            "    ({family:?}, {name:?}, include_str!({:?})),",
            path.display().to_string()
        )
        .unwrap();
    }
    code.push_str("];\n");
    let out = Path::new(&std::env::var("OUT_DIR").unwrap()).join("presets.rs");
    std::fs::write(out, code).unwrap();
}
