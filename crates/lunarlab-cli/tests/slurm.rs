//! `--backend slurm` on a real Slurm: the single-node cluster of
//! `tools/slurm-local.sh`. Run by `bash tools/test-slurm.sh` (part of the
//! README's test command), which starts the cluster and sets `SLURM_CONF`;
//! ignored by a plain `cargo test`, which has no cluster.
//!
//! Each test compares what Slurm produced with a local run of the same
//! command, byte for byte.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use assert_cmd::cargo::CommandCargoExt;

/// How long a test waits for the cluster before it fails.
const PATIENCE: Duration = Duration::from_secs(600);

fn lunarlab() -> Command {
    Command::cargo_bin("lunarlab").expect("the lunarlab binary is built")
}

/// Runs `lunarlab args`, asserting success; returns stderr.
fn ok(args: &[&str]) -> String {
    let out = lunarlab().args(args).output().expect("lunarlab runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "lunarlab {args:?} failed:\n{stderr}");
    stderr
}

fn slurm(program: &str, args: &[&str]) -> String {
    let out = Command::new(program)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{program} is not installed ({e}): run tools/test-slurm.sh"));
    assert!(
        out.status.success(),
        "{program} {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn array_job(out: &Path) -> String {
    let text = std::fs::read_to_string(out.join("slurm/submission.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["array_job"]
        .as_str()
        .expect("an array was submitted")
        .to_string()
}

fn until(what: &str, mut done: impl FnMut() -> bool) {
    let started = Instant::now();
    while !done() {
        assert!(started.elapsed() < PATIENCE, "gave up waiting for {what}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

fn same_files(a: &Path, b: &Path, files: &[&str]) {
    for file in files {
        let (x, y) = (a.join(file), b.join(file));
        let (x, y) = (
            std::fs::read(&x).unwrap_or_else(|e| panic!("{}: {e}", x.display())),
            std::fs::read(&y).unwrap_or_else(|e| panic!("{}: {e}", y.display())),
        );
        assert!(
            x == y,
            "{file} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

fn temp() -> (tempfile::TempDir, PathBuf) {
    // Slurm's daemons and the tasks read the folders too: a plain /tmp path.
    let dir = tempfile::Builder::new()
        .prefix("lunarlab-slurm-test")
        .tempdir()
        .unwrap();
    let path = dir.path().to_path_buf();
    (dir, path)
}

#[test]
#[ignore = "needs the local Slurm cluster: bash tools/test-slurm.sh"]
fn tiny_reproduction_through_slurm_equals_the_local_one() {
    let (_keep, root) = temp();
    let (local, remote) = (root.join("local"), root.join("slurm"));
    ok(&[
        "reproduce",
        "--preset",
        "tiny",
        "--jobs",
        "2",
        "--out",
        local.to_str().unwrap(),
    ]);
    let submit = [
        "reproduce",
        "--preset",
        "tiny",
        "--out",
        remote.to_str().unwrap(),
        "--backend",
        "slurm",
    ];
    let stderr = ok(&[&submit[..], &["--wait"]].concat());
    assert!(stderr.contains("finishing job done"), "{stderr}");
    same_files(
        &local,
        &remote,
        &[
            "results.json",
            "data/summary.csv",
            "data/validation-checks.csv",
        ],
    );
    let status = lunarlab()
        .args(["reproduce", "--status", "--out", remote.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(
        stdout.contains(" 0 failed") && stdout.contains("finishing job done"),
        "{stdout}"
    );
    // Submitting again reruns nothing: every task is done. Its finishing
    // job would only rebuild the same report: it is cancelled.
    let again = ok(&submit);
    let (_, finish) = again
        .split_once("tasks are done; submitted job ")
        .unwrap_or_else(|| panic!("{again}"));
    slurm("scancel", &[finish.split_whitespace().next().unwrap()]);
}

/// A continuous agent's seeds as Slurm tasks train the local run's bits.
#[test]
#[ignore = "needs the local Slurm cluster: bash tools/test-slurm.sh"]
fn a_continuous_run_through_slurm_equals_the_local_one() {
    let (_keep, root) = temp();
    let (local, remote) = (root.join("local"), root.join("slurm"));
    let train = [
        "train",
        "--algo",
        "sac",
        "--set",
        "episodes=6",
        "--set",
        "hidden=[32, 32]",
        "--set",
        "batch_size=64",
        "--set",
        "learning_starts=300",
        "--eval-episodes",
        "2",
        "--seeds",
        "0,1",
    ];
    ok(&[&train[..], &["--out", local.to_str().unwrap()]].concat());
    ok(&[
        &train[..],
        &["--out", remote.to_str().unwrap(), "--backend", "slurm"],
    ]
    .concat());
    let stderr = ok(&["status", remote.to_str().unwrap(), "--wait"]);
    assert!(stderr.contains("2 done"), "{stderr}");
    same_files(
        &local,
        &remote,
        &[
            "summary.json",
            "seed-0/result.json",
            "seed-1/episodes.csv",
            "seed-0/checkpoint.bin",
            "seed-1/model.safetensors",
        ],
    );
}

/// Episodes after which the stopped tasks pause.
const PAUSE: usize = 10;

#[test]
#[ignore = "needs the local Slurm cluster: bash tools/test-slurm.sh"]
fn tasks_stopped_mid_training_requeue_and_end_as_a_local_run() {
    let (_keep, root) = temp();
    let (local, remote) = (root.join("local"), root.join("slurm"));
    let train = [
        "train",
        "--algo",
        "dqn",
        "--set",
        "episodes=30",
        "--set",
        "env.max_episode_steps=200",
        "--eval-episodes",
        "3",
        "--seeds",
        "0,1",
    ];
    ok(&[&train[..], &["--out", local.to_str().unwrap()]].concat());
    // The tasks inherit the hook that pauses each seed after its episode
    // 10, with its checkpoint written, until it is stopped: the stop always
    // lands mid-training. Resumed from episode 10, they never pause again.
    let submitted = lunarlab()
        .args(train)
        .args(["--out", remote.to_str().unwrap(), "--backend", "slurm"])
        .args(["--max-parallel", "2"])
        .env("LUNARLAB_PAUSE_AFTER_EPISODES", PAUSE.to_string())
        .output()
        .unwrap();
    assert!(
        submitted.status.success(),
        "{}",
        String::from_utf8_lossy(&submitted.stderr)
    );
    let job = array_job(&remote);
    until("both tasks to pause", || {
        (0..2).all(|s| lines(&remote.join(format!("seed-{s}/episodes.jsonl"))) == PAUSE)
    });
    // Seed 0: the signal a time limit gives; seed 1: an administrator's requeue.
    slurm(
        "scancel",
        &["--batch", "--signal=TERM", &format!("{job}_0")],
    );
    slurm("scontrol", &["requeue", &format!("{job}_1")]);
    let stderr = ok(&["status", remote.to_str().unwrap(), "--wait"]);
    assert!(stderr.contains("2 done"), "{stderr}");
    for seed in 0..2 {
        let log =
            std::fs::read_to_string(remote.join(format!("slurm/logs/task-{seed}.log"))).unwrap();
        assert!(
            log.contains("stopped at a checkpoint"),
            "seed {seed}:\n{log}"
        );
        assert!(
            log.contains("attempt 2"),
            "seed {seed} was not resumed:\n{log}"
        );
    }
    same_files(
        &local,
        &remote,
        &[
            "summary.json",
            "seed-0/result.json",
            "seed-1/result.json",
            "seed-0/episodes.csv",
            "seed-1/episodes.csv",
            "seed-0/checkpoint.bin",
            "seed-1/model.safetensors",
        ],
    );
}

#[test]
#[ignore = "needs the local Slurm cluster: bash tools/test-slurm.sh"]
fn a_failed_task_shows_in_status_and_fails_the_wait() {
    let (_keep, root) = temp();
    let out = root.join("broken");
    let out_str = out.to_str().unwrap();
    ok(&[
        "train",
        "--algo",
        "q-learning",
        "--set",
        "episodes=20",
        "--eval-episodes",
        "2",
        "--seeds",
        "0,1",
        "--out",
        out_str,
        "--backend",
        "slurm",
        "--sbatch-arg=--hold",
    ]);
    // Break the run folder while the jobs are held, then let them go.
    std::fs::write(out.join("config.toml"), "this is = not [a config").unwrap();
    let text = std::fs::read_to_string(out.join("slurm/submission.json")).unwrap();
    let submission: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in ["array_job", "finish_job"] {
        slurm("scontrol", &["release", submission[key].as_str().unwrap()]);
    }
    let waited = lunarlab()
        .args(["status", out_str, "--wait"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&waited.stderr);
    assert!(!waited.status.success(), "--wait must fail:\n{stderr}");
    assert!(
        stderr.contains("failed: task 0 (seed 0), exit 1, log"),
        "{stderr}"
    );
    let status = lunarlab().args(["status", out_str]).output().unwrap();
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(
        stdout.contains("failed") && stdout.contains("task-1.log"),
        "{stdout}"
    );
    let log = std::fs::read_to_string(out.join("slurm/logs/task-0.log")).unwrap();
    assert!(
        log.contains("config.toml"),
        "the log names the bad file:\n{log}"
    );
}
