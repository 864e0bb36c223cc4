//! Running the real `lunarlab` binary from the end-to-end tests.

use std::process::{Command, Output};

use assert_cmd::cargo::CommandCargoExt;

/// The binary cargo built for these tests.
pub fn lunarlab() -> Command {
    Command::cargo_bin("lunarlab").expect("the lunarlab binary is built")
}

/// Runs `lunarlab args` to its end.
pub fn run(args: &[&str]) -> Output {
    lunarlab().args(args).output().expect("lunarlab runs")
}

/// Runs `lunarlab args`, which must succeed; its stdout then its stderr.
pub fn ok(args: &[&str]) -> String {
    let out = run(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "lunarlab {args:?} failed:\n{stderr}");
    String::from_utf8_lossy(&out.stdout).into_owned() + &stderr
}

/// Runs `lunarlab args`, which must fail with an error and no panic; its
/// stderr from the error on (what it printed before failing is dropped).
pub fn fails(args: &[&str]) -> String {
    let out = run(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "lunarlab {args:?} should have failed"
    );
    assert!(
        !stderr.contains("panicked"),
        "lunarlab {args:?} panicked:\n{stderr}"
    );
    let at = stderr
        .find("error: ")
        .unwrap_or_else(|| panic!("lunarlab {args:?}: {stderr}"));
    stderr[at..].to_string()
}
