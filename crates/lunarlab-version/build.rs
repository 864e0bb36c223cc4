//! Records the git commit lunarlab was built from, for run manifests and
//! the report.

use std::path::Path;

fn main() {
    // Read when the script runs, not when it was compiled (`env!`): a target
    // folder copied from another checkout reuses the compiled script.
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let git = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(&manifest)
        .output();
    let commit = match git {
        Ok(out) if out.status.success() => String::from_utf8_lossy(&out.stdout).trim().to_string(),
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=LUNARLAB_GIT_COMMIT={commit}");
    let git_dir = Path::new(&manifest).join("../../.git");
    if let Ok(head) = std::fs::read_to_string(git_dir.join("HEAD")) {
        println!("cargo:rerun-if-changed={}", git_dir.join("HEAD").display());
        if let Some(branch) = head.trim().strip_prefix("ref: ") {
            println!("cargo:rerun-if-changed={}", git_dir.join(branch).display());
        }
    }
}
