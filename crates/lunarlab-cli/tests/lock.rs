//! One seed, one trainer, through the real binary: a second `lunarlab
//! train` of a seed that a live process trains is refused with that
//! process's pid (or, with `--wait`, waits for it), a lock left by a killed
//! one blocks nothing; `eval` and `render` refuse a finished seed's damaged
//! weights, naming the file and both checksums.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::Stdio;

use lunarlab_io::FileLock;

mod common;
use common::{fails, lunarlab, ok, paused};

fn text(path: &Path) -> &str {
    path.to_str().expect("UTF-8 temp path")
}

/// A small finished q-learning run of seed 0 at `out`.
fn small_run(out: &Path) {
    ok(&[
        "train",
        "--algo",
        "q-learning",
        "--set",
        "episodes=6",
        "--set",
        "env.max_episode_steps=50",
        "--eval-episodes",
        "2",
        "--out",
        text(out),
        "--force",
    ]);
}

#[test]
fn a_seed_a_live_process_trains_is_refused_with_its_pid_and_a_killed_ones_lock_blocks_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    // Paused after its first episode, it holds the seed until it is killed.
    let first = paused(
        &[
            "train",
            "--algo",
            "q-learning",
            "--set",
            "episodes=4",
            "--eval-episodes",
            "2",
            "--out",
            text(&out),
        ],
        1,
    );
    let lock = out.join("seed-0/train.lock");
    let named = format!("pid {}\n", first.child.id());
    assert!(
        std::fs::read_to_string(&lock).is_ok_and(|t| t.starts_with(&named)),
        "{} does not name the paused trainer",
        lock.display()
    );

    let err = fails(&["train", "--resume", text(&out)]);
    let expected = format!(
        "error: seed 0 of {} is being trained by process {} on host ",
        out.display(),
        first.child.id()
    );
    assert!(err.starts_with(&expected), "{err}");
    assert!(
        err.contains(&format!(
            "(lock {}); wait for it, or pass --wait",
            lock.display()
        )),
        "{err}"
    );
    let err = fails(&[
        "train",
        "--algo",
        "q-learning",
        "--out",
        text(&out),
        "--force",
    ]);
    assert!(
        err.contains(&format!("cannot replace {}", out.display()))
            && err.contains(&format!("process {}", first.child.id())),
        "{err}"
    );

    // SIGKILL: the lock file still names the dead process, but the OS let
    // go of its lock, so the folder can be trained again.
    first.signal("KILL");
    first.finish();
    assert!(std::fs::read_to_string(&lock).unwrap().starts_with(&named));
    small_run(&out);
    assert!(out.join("seed-0/result.json").is_file());
    assert_eq!(std::fs::read_to_string(&lock).unwrap(), "");
}

#[test]
fn train_wait_waits_for_the_holder_and_then_trains() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    small_run(&out);
    let result = out.join("seed-0/result.json");
    std::fs::remove_file(&result).unwrap();
    // This test process holds the seed, as another trainer would.
    let held = FileLock::try_acquire(out.join("seed-0/train.lock"))
        .unwrap()
        .unwrap();
    let me = format!("process {}", std::process::id());
    let err = fails(&["train", "--resume", text(&out)]);
    assert!(err.contains(&me), "{err}");
    assert!(!result.exists());

    let mut waiting = lunarlab()
        .args(["train", "--resume", text(&out), "--wait"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(waiting.stderr.take().unwrap());
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        assert_ne!(
            stderr.read_line(&mut line).unwrap(),
            0,
            "it ended without waiting:\n{seen}"
        );
        seen.push_str(&line);
        if line.contains("waiting for it") {
            assert!(line.contains(&me), "{line}");
            break;
        }
    }
    assert!(!result.exists(), "it trained a held seed");
    drop(held);
    let status = waiting.wait().unwrap();
    assert!(status.success(), "{seen}");
    assert!(result.is_file());
}

/// The sha256 `result.json` of seed 0 records for `file`.
fn recorded_sha256(out: &Path, file: &str) -> String {
    let text = std::fs::read_to_string(out.join("seed-0/result.json")).unwrap();
    let result: serde_json::Value = serde_json::from_str(&text).unwrap();
    result["exports"][file]["sha256"]
        .as_str()
        .unwrap_or_else(|| panic!("no checksum of {file} in {text:.300}"))
        .to_string()
}

#[test]
fn eval_and_render_refuse_a_truncated_model() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dqn");
    ok(&[
        "train",
        "--algo",
        "dqn",
        "--set",
        "episodes=3",
        "--set",
        "env.max_episode_steps=50",
        "--eval-episodes",
        "2",
        "--out",
        text(&out),
    ]);
    ok(&["eval", text(&out), "--episodes", "1"]);
    let model = out.join("seed-0/model.safetensors");
    let sha256 = recorded_sha256(&out, "model.safetensors");
    let bytes = std::fs::read(&model).unwrap();
    let half = bytes.len() / 2;
    std::fs::write(&model, &bytes[..half]).unwrap();

    let gif = dir.path().join("agent.gif");
    for args in [
        vec!["eval", text(&out), "--episodes", "1"],
        vec!["render", text(&out), "--gif", text(&gif)],
    ] {
        let err = fails(&args);
        let expected = format!(
            "error: {} is damaged: its seed's result.json records {} bytes with sha256 {sha256}, but the file has {half} bytes with sha256 ",
            model.display(),
            bytes.len()
        );
        assert!(err.starts_with(&expected), "{args:?}: {err}");
        let found = err[expected.len()..].split(';').next().unwrap();
        assert!(
            found.len() == 64 && found.bytes().all(|b| b.is_ascii_hexdigit()) && found != sha256,
            "{args:?}: {err}"
        );
    }
    assert!(!gif.exists());
    std::fs::write(&model, &bytes).unwrap();
    ok(&["render", text(&out), "--gif", text(&gif)]);
}

#[test]
fn a_tabular_runs_damaged_table_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("q");
    small_run(&out);
    let checkpoint = out.join("seed-0/checkpoint.bin");
    let sha256 = recorded_sha256(&out, "checkpoint.bin");
    let mut bytes = std::fs::read(&checkpoint).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x40;
    std::fs::write(&checkpoint, &bytes).unwrap();
    let err = fails(&["eval", text(&out), "--episodes", "1"]);
    assert!(
        err.starts_with(&format!("error: {} is damaged", checkpoint.display()))
            && err.contains(&sha256),
        "{err}"
    );
}
