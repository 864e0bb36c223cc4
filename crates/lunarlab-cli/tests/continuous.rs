//! The continuous agents (SAC, TD3) through the command line: every preset
//! trains under `--protocol lunarlab` with other seeds than the report's,
//! its run evaluates on other test episodes, renders and plots; an
//! interrupted or killed run resumes bit for bit; bad input is refused
//! with the key, the value and the range.

mod common;

use std::path::Path;

use common::{fails, ok, paused};

fn path(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

/// Small networks and a short budget: the pipeline, not the learning.
const SMALL: [&str; 10] = [
    "--set",
    "hidden=[32, 32]",
    "--set",
    "batch_size=64",
    "--set",
    "stop.env_steps=2500",
    "--set",
    "validation.every_steps=1000",
    "--set",
    "validation.episodes=2",
];

#[test]
fn every_continuous_preset_trains_evaluates_renders_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    for preset in ["sac", "td3", "sac-guided"] {
        let out = path(dir.path(), preset);
        let mut args = [
            &["train", "--preset", preset, "--protocol", "lunarlab"][..],
            &["--seeds", "7..9", "--eval-episodes", "2", "--out", &out],
            &SMALL,
            &["--set", "learning_starts=500"],
        ]
        .concat();
        if preset == "sac-guided" {
            args.extend([
                "--set",
                "guide.pretrain_updates=20",
                "--set",
                "guide.demo_episodes=1",
            ]);
        }
        let text = ok(&args);
        assert!(text.contains("average score"), "{preset}: {text}");
        let validation =
            std::fs::read_to_string(dir.path().join(preset).join("seed-7/validation.csv")).unwrap();
        assert_eq!(
            validation.lines().next(),
            Some("episode,env_steps,score,success,played,steps"),
            "{preset}: the discrete agents' columns"
        );
        for file in [
            "seed-8/model.safetensors",
            "seed-8/best.safetensors",
            "seed-8/checkpoint.bin",
        ] {
            assert!(
                dir.path().join(preset).join(file).is_file(),
                "{preset}: {file}"
            );
        }
        let eval = ok(&["eval", &out, "--episodes", "2", "--seed-offset", "5000"]);
        assert!(
            eval.contains("across seeds, average score"),
            "{preset}: {eval}"
        );
    }
    let sac = path(dir.path(), "sac");
    let err = fails(&["eval", &sac, "--epsilon", "0.05"]);
    assert!(err.contains("evaluated greedily"), "{err}");
    let err = fails(&[
        "qsurface",
        &sac,
        "--run-seed",
        "7",
        "--out",
        &path(dir.path(), "q.png"),
    ]);
    assert!(
        err.contains("sac acts in a continuous action space"),
        "{err}"
    );

    let gif = path(dir.path(), "sac.gif");
    ok(&["render", &sac, "--run-seed", "8", "--gif", &gif]);
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
    let curves = path(dir.path(), "curves.png");
    ok(&[
        "plot",
        &sac,
        &path(dir.path(), "td3"),
        "--out",
        &curves,
        "--window",
        "2",
    ]);
    assert!(std::fs::read(&curves).unwrap().starts_with(b"\x89PNG"));
}

/// Ctrl-C (a checkpoint, then exit 130) and SIGKILL (only what was written
/// atomically survives) both resume to the uninterrupted run's bits.
#[test]
fn an_interrupted_or_killed_continuous_run_resumes_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    for (algo, signal) in [("sac", "INT"), ("td3", "KILL")] {
        let base = [
            &[
                "train",
                "--algo",
                algo,
                "--set",
                "episodes=12",
                "--set",
                "learning_starts=300",
            ][..],
            &["--checkpoint-every", "2", "--eval-episodes", "2"],
            &SMALL[..4],
        ]
        .concat();
        let whole = dir.path().join(format!("{algo}-whole"));
        ok(&[&base[..], &["--out", &whole.display().to_string()]].concat());
        let cut = dir.path().join(format!("{algo}-cut"));
        let child = paused(
            &[&base[..], &["--out", &cut.display().to_string()]].concat(),
            7,
        );
        child.signal(signal);
        let (status, stderr) = child.finish();
        match signal {
            "INT" => assert_eq!(status.code(), Some(130), "{stderr}"),
            _ => assert_eq!(status.code(), None, "killed by a signal"),
        }
        assert!(!cut.join("seed-0/result.json").exists());
        ok(&["train", "--resume", &cut.display().to_string()]);
        for file in [
            "seed-0/model.safetensors",
            "seed-0/checkpoint.bin",
            "seed-0/episodes.csv",
        ] {
            assert_eq!(
                std::fs::read(whole.join(file)).unwrap(),
                std::fs::read(cut.join(file)).unwrap(),
                "{algo}: {file} differs after SIG{signal} and resume"
            );
        }
    }
}

#[test]
fn bad_continuous_values_name_the_key_the_value_and_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let out = path(dir.path(), "bad");
    for (set, wanted) in [
        ("tau=2.0", "tau = 2"),
        ("sac.target_entropy=50.0", "sac.target_entropy = 50"),
        ("guide.bc_weight=0.4", "0 unless guide.demo_episodes > 0"),
        ("env.continuous=false", "env.continuous = false"),
        ("td3.policy_delay=0", "td3.policy_delay = 0"),
        ("epsilon_decay=0.9", "unknown field `epsilon_decay`"),
    ] {
        let err = fails(&["train", "--algo", "sac", "--set", set, "--out", &out]);
        assert!(err.contains(wanted), "--set {set}: {err}");
        assert!(!Path::new(&out).exists(), "--set {set} wrote {out}");
    }
    let err = fails(&["train", "--preset", "sac", "--algo", "dqn", "--out", &out]);
    assert!(err.contains("dqn") && err.contains("sac"), "{err}");
}
