//! End-to-end tests of training and what comes after it, driving the real
//! binary: every algorithm trains a few episodes; eval, render, plot and
//! qsurface read the run; Ctrl-C and `--resume` give the same final weights
//! as an uninterrupted run; bad input fails cleanly and touches nothing.

use std::path::{Path, PathBuf};

mod common;
use common::{fails, lunarlab, ok, paused};

fn path(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

#[test]
fn every_algorithm_trains_and_its_run_can_be_evaluated_rendered_and_plotted() {
    let dir = tempfile::tempdir().unwrap();
    let short = [
        ("q-learning", "episodes=4"),
        ("sarsa", "episodes=4"),
        ("mc-first-visit", "episodes=4"),
        ("mc-every-visit", "episodes=4"),
        ("dqn", "episodes=4"),
        ("double-dqn", "episodes=4"),
        ("clipped-dqn", "episodes=4"),
    ];
    for (algo, budget) in short {
        let out = path(dir.path(), algo);
        let text = ok(&[
            "train",
            "--algo",
            algo,
            "--set",
            budget,
            "--seeds",
            "0..2",
            "--eval-episodes",
            "3",
            "--out",
            &out,
        ]);
        assert!(text.contains("average score"), "{text}");
        for file in [
            "run.toml",
            "config.toml",
            "summary.json",
            "seed-0/episodes.csv",
            "seed-1/episodes.jsonl",
            "seed-1/checkpoint.bin",
            "seed-0/result.json",
        ] {
            assert!(
                dir.path().join(algo).join(file).is_file(),
                "{algo}: {file} missing"
            );
        }
        let csv =
            std::fs::read_to_string(dir.path().join(algo).join("seed-0/episodes.csv")).unwrap();
        assert_eq!(csv.lines().count(), 5, "{algo}: header + 4 episodes");
    }
    assert!(dir.path().join("dqn/seed-0/model.safetensors").is_file());

    every_run_reads_back(dir.path());
}

/// `eval`, `render`, `plot` and `qsurface` on the runs the test trained.
fn every_run_reads_back(dir: &Path) {
    let eval = ok(&["eval", &path(dir, "dqn"), "--episodes", "3"]);
    let err = fails(&["eval", &path(dir, "dqn"), "--epsilon", "0.05"]);
    assert!(err.contains("greedily"), "{err}");
    assert!(eval.contains("across seeds, average score"), "{eval}");
    assert!(dir.join("dqn/eval.json").is_file());
    ok(&[
        "eval",
        &path(dir, "q-learning"),
        "--episodes",
        "2",
        "--epsilon",
        "0.05",
    ]);

    let gif = path(dir, "agent.gif");
    let strip = path(dir, "agent.png");
    ok(&[
        "render",
        &path(dir, "sarsa"),
        "--run-seed",
        "1",
        "--gif",
        &gif,
        "--strip",
        &strip,
    ]);
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));

    let curves = path(dir, "curves.png");
    ok(&[
        "plot",
        &path(dir, "dqn"),
        &path(dir, "q-learning"),
        "--out",
        &curves,
        "--window",
        "2",
    ]);
    assert!(std::fs::read(&curves).unwrap().starts_with(b"\x89PNG"));
    let q = path(dir, "q.png");
    let q_csv = path(dir, "q.csv");
    ok(&["qsurface", &path(dir, "dqn"), "--out", &q, "--csv", &q_csv]);
    assert_eq!(
        std::fs::read_to_string(&q_csv).unwrap().lines().count(),
        1 + 21 * 21
    );
}

/// A seed's training log as written.
fn log(run: &Path) -> String {
    std::fs::read_to_string(run.join("seed-0/episodes.csv")).unwrap()
}

/// The temporary files left in a seed folder.
fn leftovers(seed_dir: &Path) -> Vec<String> {
    std::fs::read_dir(seed_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

#[test]
fn ctrl_c_checkpoints_and_resume_matches_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "train",
        "--algo",
        "dqn",
        "--heuristic",
        "vanishing",
        "--set",
        "episodes=40",
        "--checkpoint-every",
        "2",
        "--eval-episodes",
        "2",
    ];
    let whole = dir.path().join("whole");
    ok(&[&base[..], &["--out", &whole.display().to_string()]].concat());

    // Paused after episode 21, it cannot finish before the signal lands.
    let cut = dir.path().join("cut");
    let child = paused(
        &[&base[..], &["--out", &cut.display().to_string()]].concat(),
        21,
    );
    child.signal("INT");
    let (status, stderr) = child.finish();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("lunarlab train --resume"), "{stderr}");
    assert!(!cut.join("seed-0/result.json").exists());
    assert_eq!(log(&cut).lines().count(), 1 + 21, "header and 21 episodes");
    ok(&["train", "--resume", &cut.display().to_string()]);
    assert_eq!(
        std::fs::read(whole.join("seed-0/model.safetensors")).unwrap(),
        std::fs::read(cut.join("seed-0/model.safetensors")).unwrap(),
        "resumed weights differ from the uninterrupted run's"
    );
    assert_eq!(leftovers(&cut.join("seed-0")), Vec::<String>::new());
    assert_eq!(log(&whole), log(&cut));
}

#[test]
fn a_crashed_tabular_run_resumes_from_its_checkpoint_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "train",
        "--algo",
        "sarsa",
        "--set",
        "episodes=1500",
        "--checkpoint-every",
        "50",
        "--eval-episodes",
        "2",
    ];
    let whole = dir.path().join("whole");
    ok(&[&base[..], &["--out", &whole.display().to_string()]].concat());

    // SIGKILL: no handler runs, as in a power cut; only the atomic
    // checkpoints and logs written so far survive. Paused after episode
    // 730, it is killed there, never after it finished.
    let cut = dir.path().join("cut");
    let child = paused(
        &[&base[..], &["--out", &cut.display().to_string()]].concat(),
        730,
    );
    child.signal("KILL");
    let (status, _) = child.finish();
    assert_eq!(status.code(), None, "killed by a signal");
    assert!(!cut.join("seed-0/result.json").exists());
    assert_eq!(
        log(&cut).lines().count(),
        1 + 730,
        "header and 730 episodes"
    );
    ok(&["train", "--resume", &cut.display().to_string()]);
    for file in [
        "seed-0/checkpoint.bin",
        "seed-0/episodes.jsonl",
        "seed-0/episodes.csv",
    ] {
        assert_eq!(
            std::fs::read(whole.join(file)).unwrap(),
            std::fs::read(cut.join(file)).unwrap(),
            "{file} differs after crash and resume"
        );
    }
    assert_eq!(leftovers(&cut.join("seed-0")), Vec::<String>::new());
}

#[test]
fn resume_refuses_a_checkpoint_of_another_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    ok(&[
        "train",
        "--algo",
        "sarsa",
        "--set",
        "episodes=10",
        "--eval-episodes",
        "2",
        "--out",
        &run.display().to_string(),
    ]);
    std::fs::remove_file(run.join("seed-0/result.json")).unwrap();
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    std::fs::write(
        run.join("config.toml"),
        config.replace("\nepisodes = 10\n", "\nepisodes = 20\n"),
    )
    .unwrap();
    let err = fails(&["train", "--resume", &run.display().to_string()]);
    assert!(err.contains("another configuration"), "{err}");
}

/// A tiny finished run to refuse things against.
fn tiny_run(dir: &Path) -> (PathBuf, String) {
    let run = dir.join("run");
    let run_s = run.display().to_string();
    ok(&[
        "train",
        "--algo",
        "q-learning",
        "--set",
        "episodes=3",
        "--eval-episodes",
        "2",
        "--out",
        &run_s,
    ]);
    (run, run_s)
}

#[test]
fn an_existing_run_or_folder_is_refused_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let (run, run_s) = tiny_run(dir.path());
    let manifest = std::fs::read(run.join("run.toml")).unwrap();
    let again = ["train", "--algo", "q-learning", "--set", "episodes=3"];
    let err = fails(&[&again[..], &["--out", &run_s]].concat());
    assert!(err.contains("--force"), "{err}");
    assert_eq!(
        std::fs::read(run.join("run.toml")).unwrap(),
        manifest,
        "refusing must not touch the run"
    );
    // A folder that is not a run is never deleted without --force.
    let other = dir.path().join("notes");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("keep.txt"), "mine").unwrap();
    let other_s = other.display().to_string();
    let err = fails(&[
        "train",
        "--algo",
        "sarsa",
        "--set",
        "episodes=1",
        "--out",
        &other_s,
    ]);
    assert!(err.contains("--force"), "{err}");
    assert_eq!(
        std::fs::read_to_string(other.join("keep.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn bad_configurations_and_seeds_are_refused_before_any_file() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &[&str]); 8] = [
        (
            &["--preset", "no-such-preset"],
            &["unknown preset", "lunarlab presets"],
        ),
        (
            &["--algo", "dqn", "--set", "learning_rat=0.1"],
            &["learning_rat"],
        ),
        (
            &["--algo", "dqn", "--set", "learning_rate=5"],
            &["learning_rate"],
        ),
        (&["--algo", "dqn", "--set", "nokey"], &["key=value"]),
        (&["--algo", "warp-drive"], &["warp-drive"]),
        (&["--algo", "sarsa", "--seeds", "3,3"], &["twice"]),
        (&["--algo", "sarsa", "--seeds", "0..99999999999"], &["2^32"]),
        (&["--algo", "sarsa", "--set", "episodes=0"], &["episodes"]),
    ];
    for (k, (args, wanted)) in cases.iter().enumerate() {
        let out = path(dir.path(), &format!("refused-{k}"));
        let err = fails(&[&["train"][..], args, &["--out", &out]].concat());
        assert!(wanted.iter().all(|w| err.contains(w)), "{args:?}: {err}");
        assert!(!Path::new(&out).exists(), "{args:?} left {out} behind");
    }
}

#[test]
fn a_missing_run_or_a_damaged_checkpoint_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let (run, run_s) = tiny_run(dir.path());
    let err = fails(&["eval", &path(dir.path(), "missing-run")]);
    assert!(
        err.contains("missing-run") && err.contains("run.toml"),
        "{err}"
    );
    let checkpoint = run.join("seed-0/checkpoint.bin");
    let bytes = std::fs::read(&checkpoint).unwrap();
    std::fs::write(&checkpoint, &bytes[..bytes.len() / 2]).unwrap();
    let err = fails(&["eval", &run_s]);
    assert!(err.contains("checkpoint.bin"), "{err}");
    std::fs::write(&checkpoint, b"not a checkpoint at all").unwrap();
    let err = fails(&["eval", &run_s]);
    assert!(err.contains("checkpoint.bin"), "{err}");
    assert_eq!(
        std::fs::read(&checkpoint).unwrap(),
        b"not a checkpoint at all"
    );
}

#[test]
fn presets_list_every_paper_configuration() {
    let text = ok(&["presets"]);
    for name in [
        "table1-q-learning",
        "table1-sarsa",
        "table1-monte-carlo",
        "tiles-t2-res1",
        "tiles-t8-res2",
        "dqn",
        "dqn-heuristic",
        "double-dqn",
        "clipped-dqn-heuristic",
        "fig2-dqn-b1024",
        "fig2-dqn-heuristic-b1024",
    ] {
        assert!(
            text.lines()
                .any(|l| l.split_whitespace().next() == Some(name)),
            "{name} missing:\n{text}"
        );
    }
    let _ = PathBuf::new();
}

#[test]
fn every_agent_trains_in_the_environment_its_config_names() {
    let dir = tempfile::tempdir().unwrap();
    for algo in ["q-learning", "dqn"] {
        let mut logs = Vec::new();
        for (name, wind) in [
            ("calm", "env.enable_wind=false"),
            ("windy", "env.enable_wind=true"),
        ] {
            let out = path(dir.path(), &format!("{algo}-{name}"));
            ok(&[
                "train",
                "--algo",
                algo,
                "--set",
                "episodes=2",
                "--set",
                wind,
                "--set",
                "env.wind_power=15",
                "--set",
                "env.gravity=-8",
                "--eval-episodes",
                "2",
                "--out",
                &out,
            ]);
            let config = std::fs::read_to_string(Path::new(&out).join("config.toml")).unwrap();
            assert!(
                config.contains("wind_power = 15.0") && config.contains("gravity = -8.0"),
                "{config}"
            );
            logs.push(log(Path::new(&out)));
        }
        assert_ne!(logs[0], logs[1], "{algo}: wind changed nothing");
    }
}

#[test]
fn seeds_are_checked_before_any_file_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = path(dir.path(), "big");
    let err = fails(&[
        "train",
        "--algo",
        "dqn",
        "--seeds",
        "4294967296",
        "--out",
        &out,
    ]);
    assert!(err.contains("4294967296") && err.contains("2^32"), "{err}");
    let err = fails(&["train", "--algo", "sarsa", "--seeds", "0..x", "--out", &out]);
    assert!(err.contains("--seeds"), "{err}");
    assert!(!Path::new(&out).exists());
}

#[test]
fn a_run_folder_of_the_old_format_is_refused_with_the_command_that_retrains_it() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("old");
    std::fs::create_dir_all(run.join("seed-0")).unwrap();
    // What lunarlab wrote before the training seam: no `format`, DQN keys
    // `target_rule` and `max_episodes`.
    std::fs::write(
        run.join("run.toml"),
        "algo = \"dqn\"\nheuristic = \"off\"\npreset = \"dqn\"\nseeds = [0, 1]\n\
         lunarlab_version = \"0.1.0\"\ngit_commit = \"abc\"\ncommand = []\n",
    )
    .unwrap();
    std::fs::write(
        run.join("config.toml"),
        "target_rule = \"dqn\"\nmax_episodes = 2000\n",
    )
    .unwrap();
    let run_s = run.display().to_string();
    for command in [
        &["eval", &run_s][..],
        &["train", "--resume", &run_s],
        &["render", &run_s, "--gif", "x.gif"],
    ] {
        let err = fails(command);
        assert!(
            err.contains("older lunarlab") && err.contains("format 1"),
            "{err}"
        );
        assert!(
            err.contains(&format!(
                "lunarlab train --preset dqn --seeds 0,1 --out '{run_s}' --force"
            )),
            "{err}"
        );
    }
}

/// Every kernel path this CPU runs trains the same bits (forced with
/// `LUNARLAB_KERNELS`; on an AVX-512 machine this runs the AVX2 and the
/// portable paths too), on the paper's DQN, on lunarlab's options that
/// have kernels of their own to cross (dueling, two update threads from batch
/// 128) and on SAC and TD3 (their gradients into the action, two threads).
/// A path the CPU lacks is refused with a message saying so.
#[test]
fn every_kernel_path_trains_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let continuous: &[&str] = &[
        "episodes=6",
        "hidden=[64, 64]",
        "batch_size=128",
        "learning_starts=200",
    ];
    let cases: [(&str, &[&str]); 4] = [
        ("dqn", &["episodes=3"]),
        (
            "double-dqn",
            &["episodes=4", "batch_size=128", "dueling=true", "n_step=3"],
        ),
        // The squashing, log-probabilities and noise too (libm's functions).
        ("sac", continuous),
        ("td3", continuous),
    ];
    for (algo, sets) in cases {
        let mut trained: Vec<(String, Vec<u8>, Vec<u8>)> = Vec::new();
        for kernels in ["avx512", "avx2", "portable"] {
            let out = dir.path().join(format!("{algo}-{kernels}"));
            let mut args = vec![
                "train",
                "--algo",
                algo,
                "--seeds",
                "0..1",
                "--eval-episodes",
                "2",
            ];
            for set in sets {
                args.extend(["--set", set]);
            }
            let out_text = out.display().to_string();
            args.extend(["--out", &out_text]);
            let run = lunarlab()
                .args(&args)
                .env("LUNARLAB_KERNELS", kernels)
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&run.stderr);
            if !run.status.success() {
                assert!(
                    stderr.contains("LUNARLAB_KERNELS = \"")
                        && stderr.contains("this CPU cannot run it"),
                    "{algo} on {kernels}: {stderr}"
                );
                continue;
            }
            let read = |file: &str| std::fs::read(out.join("seed-0").join(file)).unwrap();
            trained.push((
                kernels.into(),
                read("checkpoint.bin"),
                read("model.safetensors"),
            ));
        }
        assert!(trained.iter().any(|(k, ..)| k == "portable"));
        for (kernels, checkpoint, model) in &trained[1..] {
            let (first, first_checkpoint, first_model) = &trained[0];
            assert!(
                checkpoint == first_checkpoint && model == first_model,
                "{algo}: the {kernels} path trained other bits than {first}"
            );
        }
    }
    let bad = lunarlab()
        .args(["presets"])
        .env("LUNARLAB_KERNELS", "sse9")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success(), "{stderr}");
    assert!(
        stderr.contains("LUNARLAB_KERNELS = \"sse9\": unknown; allowed: avx512, avx2, portable"),
        "{stderr}"
    );
}

/// Every scalar of the one event file in `dir` as (tag, step, value), in
/// file order, without the wall-clock ones (`time/`), which differ from
/// run to run.
fn scalars_in(dir: &Path) -> Vec<(String, i64, f32)> {
    let files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "one event file in {}", dir.display());
    let name = files[0].file_name().unwrap().to_string_lossy().into_owned();
    assert!(name.starts_with("events.out.tfevents."), "{name}");
    let events = lunarlab_tensorboard::read_events(&std::fs::read(&files[0]).unwrap()).unwrap();
    assert_eq!(
        events[0].file_version.as_deref(),
        Some(lunarlab_tensorboard::FILE_VERSION)
    );
    let mut scalars = lunarlab_tensorboard::scalars(&events);
    scalars.retain(|(tag, _, _)| !tag.starts_with("time/"));
    scalars
}

/// The arguments as `ok` and `paused` take them.
fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

/// Trains the same DQN run whole and stopped by `signal` after episode 7
/// (SIGKILL: no handler runs; then stray bytes, a torn record, are left at
/// the event file's end as a crash mid-write would), resumes the stopped one, and
/// checks that both event files hold the same scalars, each step once.
fn resumed_scalars_match(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "train",
        "--algo",
        "dqn",
        "--set",
        "episodes=14",
        "--set",
        "validation.every=4",
        "--set",
        "validation.episodes=2",
        "--checkpoint-every",
        "5",
        "--eval-episodes",
        "2",
    ];
    let run = |name: &str| {
        let (out, tb) = (
            path(dir.path(), name),
            path(dir.path(), &format!("tb-{name}")),
        );
        [&base[..], &["--out", &out, "--tensorboard", &tb]]
            .concat()
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<String>>()
    };
    let whole = run("whole");
    ok(&strs(&whole));
    let cut = run("cut");
    let child = paused(&strs(&cut), 7);
    child.signal(signal);
    let (status, stderr) = child.finish();
    let tb = dir.path().join("tb-cut/seed-0");
    if signal == "KILL" {
        assert_eq!(status.code(), None, "killed by a signal");
        let file = std::fs::read_dir(&tb)
            .unwrap()
            .next()
            .unwrap()
            .unwrap()
            .path();
        let mut bytes = std::fs::read(&file).unwrap();
        let tail = bytes[bytes.len() - 30..].to_vec();
        bytes.extend_from_slice(&tail);
        std::fs::write(&file, bytes).unwrap();
    } else {
        assert_eq!(status.code(), Some(130), "{stderr}");
    }
    ok(&["train", "--resume", &path(dir.path(), "cut")]);
    let (whole, cut) = (
        scalars_in(&dir.path().join("tb-whole/seed-0")),
        scalars_in(&tb),
    );
    assert_eq!(cut, whole);
    let mut once: Vec<(&str, i64)> = cut.iter().map(|(t, s, _)| (t.as_str(), *s)).collect();
    let count = once.len();
    once.sort_unstable();
    once.dedup();
    assert_eq!(once.len(), count, "a (tag, step) written twice");
    for tag in ["episode/return", "episode/length", "episode/epsilon"] {
        assert_eq!(cut.iter().filter(|(t, _, _)| t == tag).count(), 14, "{tag}");
    }
    let checks = cut.iter().filter(|(t, _, _)| t == "validation/score");
    assert_eq!(checks.count(), 4, "checks after episodes 4, 8, 12 and 14");
}

#[test]
fn tensorboard_scalars_resume_after_ctrl_c_with_every_step_once() {
    resumed_scalars_match("INT");
}

#[test]
fn tensorboard_scalars_resume_after_sigkill_with_every_step_once() {
    resumed_scalars_match("KILL");
}
