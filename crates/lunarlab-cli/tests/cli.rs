//! End-to-end tests of the `lunarlab` binary: what a user sees on stdout,
//! stderr and disk when running `lunarlab rollout` and `lunarlab render`.

use std::fs;
use std::io::Read;
use std::path::Path;
use std::process::Stdio;

use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;

/// Keys of every line after the reset line, in the order they are printed.
const STEP_KEYS: [&str; 6] = ["t", "action", "obs", "reward", "terminated", "truncated"];

fn lunarlab() -> Command {
    Command::cargo_bin("lunarlab").expect("the lunarlab binary is built")
}

/// Runs `lunarlab ARGS`, requires success and returns stdout.
fn stdout_of(args: &[&str]) -> String {
    let out = lunarlab().args(args).output().expect("lunarlab runs");
    assert!(
        out.status.success(),
        "lunarlab {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}

/// Runs `lunarlab ARGS`, requires a non-zero exit without a panic, and
/// returns stderr.
fn stderr_of_failure(args: &[&str]) -> String {
    let out = lunarlab().args(args).output().expect("lunarlab runs");
    let stderr = String::from_utf8(out.stderr).expect("stderr is UTF-8");
    assert!(
        !out.status.success(),
        "lunarlab {args:?} should fail; stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_ne!(out.status.code(), Some(101), "exit code 101 is a panic");
    assert!(
        !stderr.contains("panicked"),
        "lunarlab {args:?} panicked: {stderr}"
    );
    assert!(
        stderr.starts_with("error: "),
        "lunarlab {args:?}: stderr should start with `error: `: {stderr}"
    );
    stderr
}

/// Asserts that `stderr` contains every one of `needles`.
fn assert_mentions(stderr: &str, needles: &[&str]) {
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "stderr should mention {needle:?}: {stderr}"
        );
    }
}

/// One printed line of a rollout, parsed, with the raw `obs` tokens kept.
struct Line {
    value: Value,
    obs_tokens: Vec<String>,
}

impl Line {
    fn t(&self) -> u64 {
        self.value["t"].as_u64().expect("t is an unsigned integer")
    }

    fn obs(&self) -> [f32; 8] {
        let mut obs = [0.0; 8];
        for (o, token) in obs.iter_mut().zip(&self.obs_tokens) {
            *o = token.parse().expect("obs token parses as f32");
        }
        obs
    }

    fn reward(&self) -> f64 {
        self.value["reward"].as_f64().expect("reward is a number")
    }

    fn flag(&self, key: &str) -> bool {
        self.value[key].as_bool().expect("flag is a boolean")
    }

    fn done(&self) -> bool {
        self.flag("terminated") || self.flag("truncated")
    }
}

/// Keys of a flat JSON object in the order they appear in `text` (our lines
/// hold no strings, so every `"` starts or ends a key).
fn keys_in_order(text: &str) -> Vec<&str> {
    text.split('"').skip(1).step_by(2).collect()
}

/// Parses a rollout's stdout, checking the parts of the format that the
/// parsed JSON value no longer shows: key order and the obs text.
fn parse_rollout(stdout: &str) -> Vec<Line> {
    assert!(stdout.ends_with('\n'), "output ends with a newline");
    stdout
        .lines()
        .enumerate()
        .map(|(i, text)| {
            let value: Value = serde_json::from_str(text)
                .unwrap_or_else(|e| panic!("line {i} is not JSON ({e}): {text}"));
            let keys = keys_in_order(text);
            if i == 0 {
                assert_eq!(keys, ["t", "obs"], "line 0: {text}");
            } else {
                assert_eq!(keys, STEP_KEYS, "line {i}: {text}");
            }
            let start = text.find("\"obs\":[").expect("obs key") + "\"obs\":[".len();
            let len = text[start..].find(']').expect("obs array ends");
            let obs_tokens: Vec<String> = text[start..start + len]
                .split(',')
                .map(str::to_owned)
                .collect();
            assert_eq!(obs_tokens.len(), 8, "line {i}: 8 obs numbers: {text}");
            Line { value, obs_tokens }
        })
        .collect()
}

/// Checks that every obs token is the shortest text that reads back as its
/// f32: the same decimal value Rust's own shortest f32 formatting gives
/// (not, say, the longer text of the f32 widened to f64).
fn assert_shortest_f32(lines: &[Line]) {
    for line in lines {
        for token in &line.obs_tokens {
            let v: f32 = token.parse().expect("obs token parses as f32");
            assert!(v.is_finite(), "obs {token} is finite");
            let ours: f64 = format!("{v}").parse().expect("Rust's f32 text parses");
            let printed: f64 = token.parse().expect("obs token parses as f64");
            assert_eq!(
                printed.to_bits(),
                ours.to_bits(),
                "t={}: obs {token} is not the shortest text of {v}",
                line.t()
            );
        }
    }
}

/// Checks t = 0, 1, 2, ...; the episode ends on the last line only.
fn assert_episode_shape(lines: &[Line]) {
    assert!(lines.len() >= 2, "at least the reset line and one step");
    for (i, line) in lines.iter().enumerate() {
        assert_eq!(line.t(), i as u64, "t counts lines");
    }
    let (last, steps) = lines[1..].split_last().expect("steps");
    for line in steps {
        assert!(!line.done(), "t={} ends the episode early", line.t());
    }
    assert!(last.done(), "the last line has terminated or truncated");
}

#[test]
fn rollout_prints_reset_line_then_steps() {
    let stdout = stdout_of(&["rollout", "--seed", "0", "--policy", "heuristic"]);
    let first = stdout.lines().next().expect("line 0");
    assert!(first.starts_with("{\"t\":0,\"obs\":["), "line 0: {first}");
    assert!(first.ends_with("]}"), "line 0: {first}");
    let lines = parse_rollout(&stdout);
    assert_episode_shape(&lines);
    assert_shortest_f32(&lines);
    for line in &lines[1..] {
        let action = line.value["action"].as_u64().expect("discrete action");
        assert!(action <= 3, "action {action}");
        assert!(line.value["reward"].is_f64(), "reward is a float");
    }
    assert_eq!(lines.len(), 153, "seed 0's heuristic episode is 152 steps");
    let last = lines.last().expect("last line");
    assert!(last.flag("terminated") && !last.flag("truncated"));
}

#[test]
fn continuous_actions_print_as_pairs() {
    for policy in ["heuristic", "random", "noop"] {
        let stdout = stdout_of(&["rollout", "--continuous", "--policy", policy]);
        let lines = parse_rollout(&stdout);
        assert_episode_shape(&lines);
        assert_shortest_f32(&lines);
        for line in &lines[1..] {
            let pair = line.value["action"]
                .as_array()
                .unwrap_or_else(|| panic!("{policy}: action is an array"));
            assert_eq!(pair.len(), 2, "{policy}: action {pair:?}");
            for a in pair {
                let a = a.as_f64().expect("action component is a number");
                assert!(a.is_finite(), "{policy}: action {pair:?}");
            }
        }
    }
}

/// One episode of fixtures/gymnasium/episodes.jsonl.gz, as recorded by
/// tools/record_gymnasium.py.
fn recorded_episode(id: &str) -> Value {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/gymnasium/episodes.jsonl.gz");
    let file = fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut text = String::new();
    flate2::read::GzDecoder::new(file)
        .read_to_string(&mut text)
        .expect("fixture decompresses");
    text.lines()
        .map(|line| serde_json::from_str::<Value>(line).expect("fixture line is JSON"))
        .find(|ep| ep["id"] == id)
        .unwrap_or_else(|| panic!("episode {id} is in the fixture"))
}

fn recorded_actions(ep: &Value) -> Vec<u64> {
    ep["actions"]
        .as_array()
        .expect("actions")
        .iter()
        .map(|a| a.as_u64().expect("discrete action"))
        .collect()
}

fn printed_actions(lines: &[Line]) -> Vec<u64> {
    lines[1..]
        .iter()
        .map(|l| l.value["action"].as_u64().expect("discrete action"))
        .collect()
}

/// Compares a rollout with gymnasium's recording: bit-identical obs before
/// first contact, the same return, the same ending.
fn assert_matches_recording(lines: &[Line], ep: &Value) {
    let recorded_obs = ep["obs"].as_array().expect("obs");
    let contact = ep["first_contact_step"]
        .as_u64()
        .expect("the episode touches down");
    assert_eq!(lines.len(), recorded_obs.len(), "episode length");
    for line in lines.iter().take_while(|l| l.t() < contact) {
        let expected: Vec<u32> = recorded_obs[line.t() as usize]
            .as_array()
            .expect("obs row")
            .iter()
            .map(|x| (x.as_f64().expect("obs number") as f32).to_bits())
            .collect();
        let got: Vec<u32> = line.obs().iter().map(|x| x.to_bits()).collect();
        assert_eq!(
            got,
            expected,
            "obs at t={} (first contact at {contact})",
            line.t()
        );
    }
    let printed: f64 = lines[1..].iter().map(Line::reward).sum();
    let recorded: f64 = ep["rewards"]
        .as_array()
        .expect("rewards")
        .iter()
        .map(|r| r.as_f64().expect("reward"))
        .sum();
    assert!(
        (printed - recorded).abs() < 1e-6,
        "return {printed} vs gymnasium's {recorded}"
    );
    let last = lines.last().expect("last line");
    let n = lines.len() - 2;
    assert_eq!(last.flag("terminated"), ep["terminated"][n] == true);
    assert_eq!(last.flag("truncated"), ep["truncated"][n] == true);
}

#[test]
fn replaying_gymnasium_actions_reproduces_gymnasium() {
    let ep = recorded_episode("heuristic-000");
    assert_eq!(ep["seed"], 0);
    let actions = recorded_actions(&ep);
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("actions.txt");
    let text: String = actions.iter().map(|a| format!("{a}\n")).collect();
    fs::write(&file, format!("# heuristic-000 from gymnasium\n\n{text}")).expect("write actions");
    let file = file.to_str().expect("UTF-8 temp path");

    let lines = parse_rollout(&stdout_of(&["rollout", "--seed", "0", "--actions", file]));
    assert_eq!(
        printed_actions(&lines),
        actions,
        "replayed actions are printed"
    );
    assert_matches_recording(&lines, &ep);
}

#[test]
fn heuristic_policy_flies_like_gymnasiums() {
    let ep = recorded_episode("heuristic-000");
    let lines = parse_rollout(&stdout_of(&[
        "rollout",
        "--seed",
        "0",
        "--policy",
        "heuristic",
    ]));
    assert_eq!(printed_actions(&lines), recorded_actions(&ep));
    assert_matches_recording(&lines, &ep);
}

#[test]
fn random_policy_is_deterministic_and_follows_policy_seed() {
    let run = |extra: &[&str]| {
        let mut args = vec!["rollout", "--seed", "3", "--policy", "random"];
        args.extend_from_slice(extra);
        stdout_of(&args)
    };
    let first = run(&[]);
    assert_episode_shape(&parse_rollout(&first));
    assert_eq!(run(&[]), first, "same seed, same episode");
    assert_eq!(
        run(&["--policy-seed", "1000003"]),
        first,
        "the default policy seed is seed + 1000000"
    );
    let a = run(&["--policy-seed", "1"]);
    let b = run(&["--policy-seed", "2"]);
    assert_eq!(
        run(&["--policy-seed", "1"]),
        a,
        "same policy seed, same episode"
    );
    assert_ne!(a, b, "policy seeds 1 and 2 fly differently");
    assert_ne!(a, first);
    // Only the actions differ: the reset observation comes from --seed.
    assert_eq!(a.lines().next(), b.lines().next());
}

#[test]
fn noop_with_max_steps_is_truncated() {
    let lines = parse_rollout(&stdout_of(&[
        "rollout",
        "--policy",
        "noop",
        "--max-steps",
        "5",
    ]));
    assert_episode_shape(&lines);
    assert_eq!(lines.len(), 6);
    let last = lines.last().expect("last line");
    assert_eq!(last.t(), 5);
    assert!(last.flag("truncated") && !last.flag("terminated"));
    assert_eq!(printed_actions(&lines), [0; 5]);
}

#[test]
fn short_actions_file_stops_when_it_runs_out() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("pairs.txt");
    fs::write(&file, "0.5 -0.25\n  1 0  \n# comment\n-1 1\n").expect("write actions");
    let file = file.to_str().expect("UTF-8 temp path");
    let stdout = stdout_of(&["rollout", "--continuous", "--actions", file]);
    let lines = parse_rollout(&stdout);
    assert_eq!(lines.len(), 4, "reset line and three steps");
    let actions: Vec<&Value> = lines[1..].iter().map(|l| &l.value["action"]).collect();
    assert_eq!(
        actions,
        [
            &serde_json::json!([0.5, -0.25]),
            &serde_json::json!([1.0, 0.0]),
            &serde_json::json!([-1.0, 1.0])
        ]
    );
    assert!(!lines[3].done(), "the episode is cut short, not ended");
}

#[test]
fn reader_closing_the_pipe_is_not_an_error() {
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("lunarlab"))
        .args(["rollout", "--policy", "noop"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("lunarlab starts");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("lunarlab exits");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}: {stderr}", out.status);
    assert_eq!(stderr, "");
}

#[test]
fn missing_actions_file_names_the_path() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("no-such-actions.txt");
    let file = file.to_str().expect("UTF-8 temp path");
    let stderr = stderr_of_failure(&["rollout", "--actions", file]);
    assert_mentions(&stderr, &["actions file", file]);
}

#[test]
fn bad_actions_lines_name_file_and_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let cases: [(&str, bool, &str); 7] = [
        ("0\n7\n", false, "\"7\""),
        ("# x marks the spot\nx\n", false, "\"x\""),
        ("0\n1 2\n", false, "--continuous"),
        ("1\n0.5\n", false, "\"0.5\""),
        ("0 0\n0.5\n", true, "two floats"),
        ("0 0\nnan 0\n", true, "finite"),
        ("\n0 zero\n", true, "\"zero\" is not a number"),
    ];
    for (i, (text, continuous, reason)) in cases.into_iter().enumerate() {
        let file = dir.path().join(format!("bad-{i}.txt"));
        fs::write(&file, text).expect("write actions");
        let file = file.to_str().expect("UTF-8 temp path");
        let mut args = vec!["rollout", "--actions", file];
        if continuous {
            args.push("--continuous");
        }
        let stderr = stderr_of_failure(&args);
        assert_mentions(&stderr, &[&format!("{file}:2:"), reason]);
    }
}

#[test]
fn out_of_range_environment_flags_are_refused() {
    let cases: [(&[&str], &[&str]); 7] = [
        (
            &["--gravity", "0.5"],
            &["--gravity", "gravity = 0.5", "between -12 and 0"],
        ),
        (
            &["--gravity", "-12"],
            &["--gravity", "gravity = -12", "between -12 and 0"],
        ),
        (&["--gravity", "nan"], &["--gravity", "between -12 and 0"]),
        (&["--wind", "25"], &["--wind", "25", "between 0 and 20"]),
        (&["--wind", "-1"], &["--wind", "-1", "between 0 and 20"]),
        (
            &["--turbulence", "3"],
            &["--turbulence", "3", "between 0 and 2"],
        ),
        (&["--max-steps", "0"], &["--max-steps", "at least 1"]),
    ];
    for (flags, needles) in cases {
        let mut args = vec!["rollout"];
        args.extend_from_slice(flags);
        assert_mentions(&stderr_of_failure(&args), needles);
    }
}

#[test]
fn bad_command_lines_are_refused() {
    let stderr = stderr_of_failure(&["rollout", "--policy", "foo"]);
    assert_mentions(&stderr, &["foo", "--policy", "heuristic, random, noop"]);

    let stderr = stderr_of_failure(&["rollout", "--policy", "random", "--actions", "a.txt"]);
    assert_mentions(&stderr, &["--actions", "--policy", "cannot be used with"]);

    let stderr = stderr_of_failure(&["render", "--every", "0", "--gif", "x.gif"]);
    assert_mentions(&stderr, &["--every", "0"]);

    let stderr = stderr_of_failure(&["rollout", "--policy", "heuristic", "--policy-seed", "3"]);
    assert_mentions(&stderr, &["--policy-seed", "--policy random"]);
}

#[test]
fn render_needs_an_output() {
    let stderr = stderr_of_failure(&["render", "--seed", "0"]);
    assert_mentions(&stderr, &["nothing to write", "--gif", "--strip"]);
}

#[test]
fn render_into_a_missing_directory_names_the_path() {
    let path = "/nonexistent-dir/x.gif";
    let stderr = stderr_of_failure(&["render", "--gif", path]);
    assert_mentions(&stderr, &[path, "No such file or directory"]);
    assert_eq!(
        stderr.matches("No such file or directory").count(),
        1,
        "the OS error is said once: {stderr}"
    );
    assert!(!Path::new(path).exists());
    assert!(!Path::new("/nonexistent-dir").exists());
}

#[test]
fn failed_render_leaves_nothing_behind() {
    let dir = tempfile::tempdir().expect("temp dir");
    let gif = dir.path().join("x.gif");
    let strip = dir.path().join("x.png");
    let stderr = stderr_of_failure(&[
        "render",
        "--gravity",
        "1",
        "--gif",
        gif.to_str().expect("UTF-8 temp path"),
        "--strip",
        strip.to_str().expect("UTF-8 temp path"),
    ]);
    assert_mentions(&stderr, &["--gravity"]);
    assert_eq!(dir_entries(dir.path()), Vec::<String>::new());
}

/// Names of the files in `dir`, sorted.
fn dir_entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .expect("read dir")
        .map(|e| {
            e.expect("dir entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    names
}

/// Frame count, size and per-frame delays (centiseconds) of a GIF file.
fn gif_frames(path: &Path) -> (usize, (u16, u16), Vec<u16>) {
    let file = fs::File::open(path).expect("open GIF");
    let mut decoder = gif::DecodeOptions::new()
        .read_info(file)
        .expect("GIF header decodes");
    let size = (decoder.width(), decoder.height());
    let mut delays = Vec::new();
    while let Some(frame) = decoder.read_next_frame().expect("GIF frame decodes") {
        delays.push(frame.delay);
    }
    (delays.len(), size, delays)
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let word = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
    (word(16), word(20))
}

#[test]
fn render_writes_gif_and_strip_deterministically_and_atomically() {
    let dir = tempfile::tempdir().expect("temp dir");
    let gif = dir.path().join("a.gif");
    let strip = dir.path().join("s.png");
    fs::write(&gif, "old gif").expect("write marker");
    fs::write(&strip, "old png").expect("write marker");
    let render = || -> (Vec<u8>, Vec<u8>) {
        lunarlab()
            .current_dir(dir.path())
            .args([
                "render", "--seed", "0", "--gif", "a.gif", "--strip", "s.png",
            ])
            .args(["--every", "40"])
            .assert()
            .success()
            .stderr(predicate::str::contains("wrote a.gif (153 frames)"))
            .stderr(predicate::str::contains("wrote s.png (5 frames)"))
            .stderr(predicate::str::contains("episode: 152 steps"));
        assert_eq!(
            dir_entries(dir.path()),
            ["a.gif", "s.png"],
            "no temporary files are left"
        );
        (
            fs::read(&gif).expect("read GIF"),
            fs::read(&strip).expect("read PNG"),
        )
    };

    let (gif_bytes, png_bytes) = render();
    assert!(
        gif_bytes.starts_with(b"GIF89a"),
        "the marker was replaced by a GIF"
    );
    assert!(gif_bytes.len() > 10_000, "{} bytes", gif_bytes.len());
    let (frames, size, delays) = gif_frames(&gif);
    assert_eq!(frames, 153, "152 steps and the reset frame");
    assert_eq!(size, (600, 400));
    assert!(delays.iter().all(|&d| d == 2), "50 frames per second");
    // Frames 0, 40, 80, 120 and the last (152), four to a row, at half size.
    assert_eq!(
        png_size(&png_bytes),
        (4 * 300 + 5 * 4, 2 * (18 + 200) + 3 * 4)
    );

    let (gif_again, png_again) = render();
    assert!(
        gif_again == gif_bytes,
        "the GIF is byte-identical on a re-run"
    );
    assert!(
        png_again == png_bytes,
        "the PNG is byte-identical on a re-run"
    );
}

#[test]
fn help_shows_examples() {
    for sub in ["rollout", "render"] {
        lunarlab()
            .args([sub, "--help"])
            .assert()
            .success()
            .stdout(predicate::str::contains("Examples:"))
            .stdout(predicate::str::contains(format!("lunarlab {sub} --seed")));
    }
    lunarlab()
        .arg("--help")
        .assert()
        .success()
        .stdout(predicate::str::contains("rollout").and(predicate::str::contains("render")));
}
