//! Embeds every preset under `configs/<family>/<name>.toml` (and the
//! `reproduce` presets under `configs/reproduce/`) into the binary,
//! so `lunarlab train --preset NAME` works from any directory, and records
//! the git commit the binary was built from for run manifests.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    println!("cargo:rerun-if-changed={}", configs.display());
    let mut presets = Vec::new();
    for family in ["tabular", "dqn"] {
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
    let mut code = String::from("/// Every preset: (family, name, TOML text).\npub const PRESETS: &[(&str, &str, &str)] = &[\n");
    for (family, name, path) in &presets {
        writeln!(
            code,
            "    ({family:?}, {name:?}, include_str!({:?})),",
            path.display().to_string()
        )
        .unwrap();
    }
    code.push_str("];\n");
    let reproduce = configs.join("reproduce");
    println!("cargo:rerun-if-changed={}", reproduce.display());
    let mut plans = Vec::new();
    if let Ok(entries) = std::fs::read_dir(&reproduce) {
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
    code.push_str("/// Every `reproduce` preset: (name, TOML text).\npub const REPRODUCE_PRESETS: &[(&str, &str)] = &[\n");
    for (name, path) in &plans {
        writeln!(
            code,
            "    ({name:?}, include_str!({:?})),",
            path.display().to_string()
        )
        .unwrap();
    }
    code.push_str("];\n");
    let out = Path::new(&std::env::var("OUT_DIR").unwrap()).join("presets.rs");
    std::fs::write(out, code).unwrap();

    let git = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output();
    let commit = match git {
        Ok(out) if out.status.success() => String::from_utf8_lossy(&out.stdout).trim().to_string(),
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=LUNARLAB_GIT_COMMIT={commit}");
    let git_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.git");
    if let Ok(head) = std::fs::read_to_string(git_dir.join("HEAD")) {
        println!("cargo:rerun-if-changed={}", git_dir.join("HEAD").display());
        if let Some(branch) = head.trim().strip_prefix("ref: ") {
            println!("cargo:rerun-if-changed={}", git_dir.join(branch).display());
        }
    }
}
