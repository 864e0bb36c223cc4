//! `lunarlab reproduce --preset tiny` end to end: every table, figure and
//! file of the report exists and holds numbers computed in that run, a
//! second run reuses the finished runs and rebuilds the same report, and
//! `--report-only` renders it again from its data file alone, the same.

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

#[path = "../../lunarlab-paper/tests/support/report_files.rs"]
mod report_files;
use report_files::files_under;

fn lunarlab() -> Command {
    Command::cargo_bin("lunarlab").expect("the lunarlab binary is built")
}

/// Every agent flown for a strip and a GIF.
const FLOWN: [&str; 17] = [
    "table1-q-learning",
    "table1-sarsa",
    "table1-monte-carlo",
    "dqn",
    "dqn-heuristic",
    "double-dqn",
    "double-dqn-paper",
    "double-dqn-heuristic",
    "clipped-dqn",
    "clipped-dqn-heuristic",
    "dqn-potential",
    "double-dqn-potential",
    "clipped-dqn-potential",
    "lunarlab-dqn",
    "lunarlab-dqn-heuristic-tuned",
    "lunarlab-dqn-hurl",
    "gym-heuristic",
];

/// (section id, captions of its tables with their row counts).
const TABLES: [(&str, &str, usize); 17] = [
    ("table-1", "Table 1: evaluation results", 10),
    ("table-1", "Table 1, extended", 4),
    ("seeds", "rliable style", 15),
    ("sample-efficiency", "Sample efficiency", 12),
    ("lunarlab-protocol", "under both protocols", 14),
    ("lunarlab-protocol", "Ablation", 2),
    ("lunarlab-protocol", "Tile-coded agents", 3),
    ("heuristic-tested", "Learning speed", 5),
    ("heuristic-tested", "Heuristic sweep", 18),
    ("tile-coding", "different tile coding", 5),
    ("epsilon", "different epsilon", 3),
    ("other-experiments", "The paper's other experiments", 7),
    ("behaviour", "How they fly", 12),
    ("figure-2", "Figure 2's runs", 2),
    ("few-steps", "Learning to land in few steps", 6),
    ("continuous", "Continuous control", 4),
    ("claims", "", 0),
];

fn run_tiny(out: &Path) -> (String, String) {
    let output = lunarlab()
        .args(["reproduce", "--preset", "tiny", "--jobs", "2", "--out"])
        .arg(out)
        .output()
        .expect("lunarlab runs");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "reproduce failed: {stderr}");
    (String::from_utf8_lossy(&output.stdout).into_owned(), stderr)
}

fn assert_png(path: &Path) {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is not a PNG",
        path.display()
    );
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert!(
        width >= 100 && height >= 100,
        "{} is {width}x{height}",
        path.display()
    );
}

fn assert_gif(path: &Path) {
    let file = fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut decoder = gif::DecodeOptions::new()
        .read_info(file)
        .expect("a readable GIF");
    let mut frames = 0;
    while decoder
        .read_next_frame()
        .expect("a readable frame")
        .is_some()
    {
        frames += 1;
    }
    assert!(frames >= 2, "{} has {frames} frames", path.display());
}

/// Every table block of the report's JSON, with its section id.
fn tables(report: &Value) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    for section in report["sections"].as_array().unwrap() {
        for block in section["blocks"].as_array().unwrap() {
            if let Some(table) = block.get("Table") {
                out.push((section["id"].as_str().unwrap().to_string(), table.clone()));
            }
        }
    }
    out
}

/// The mean over seeds of the per-seed mean score of `agent` at epsilon 0,
/// recomputed from the raw evaluation CSV.
fn mean_score_from_csv(csv: &str, agent: &str) -> f64 {
    let mut per_seed: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f[0] == agent && f[2] == "0" {
            per_seed
                .entry(f[1].to_string())
                .or_default()
                .push(f[5].parse().unwrap());
        }
    }
    assert!(!per_seed.is_empty(), "no evaluation rows for {agent}");
    let means: Vec<f64> = per_seed
        .values()
        .map(|v| v.iter().sum::<f64>() / v.len() as f64)
        .collect();
    means.iter().sum::<f64>() / means.len() as f64
}

#[test]
fn tiny_reproduction_writes_every_table_figure_and_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let (stdout, stderr) = run_tiny(&out);
    assert!(stderr.contains("stage times:"), "{stderr}");
    for stage in [
        "tile-coded agents",
        "deep agents (batch 64)",
        "Figure 2 (batch 1024)",
        "lunarlab protocol: learning to land in few steps",
        "lunarlab protocol: continuous control",
        "continuous heuristic",
        "epsilon table",
        "report",
    ] {
        assert!(
            stderr.contains(stage),
            "no time for stage {stage}: {stderr}"
        );
    }
    assert!(stdout.contains("index.html"), "{stdout}");

    for file in [
        "figures/figure1.png",
        "figures/figure2.png",
        "figures/heuristics-dqn.png",
        "figures/heuristics-double-dqn.png",
        "figures/heuristics-clipped-dqn.png",
        "figures/qsurface-heuristic-dqn.png",
        "figures/validation-dqn.png",
        "figures/validation-few-steps.png",
        "figures/validation-continuous.png",
    ] {
        assert_png(&out.join(file));
    }
    for id in FLOWN {
        assert_png(&out.join(format!("strips/{id}.png")));
        assert_gif(&out.join(format!("gifs/{id}.gif")));
    }

    let shown = assert_tables_and_claims(&out);
    assert_documents(&out, shown);
    assert_raw_data(&out);
    assert_rebuilt_the_same(&out);
    assert_rendered_again(&out);
}

/// What `--report-only` leaves as it is: the runs, the strips and GIFs
/// (they need trained weights), the stages' times and the data file itself.
fn kept_by_report_only(path: &Path) -> bool {
    ["runs", "strips", "gifs"]
        .iter()
        .any(|dir| path.starts_with(dir))
        || path == Path::new("timings.json")
        || path == Path::new("data/reproduction.json.gz")
}

/// `--report-only` on the report, with its runs moved away and every file
/// it rewrites deleted, writes each of them again byte for byte (the same
/// program: its commit line too).
fn assert_rendered_again(out: &Path) {
    let before = files_under(out);
    let rewritten: Vec<&PathBuf> = before
        .keys()
        .filter(|path| !kept_by_report_only(path))
        .collect();
    for path in [
        "README.md",
        "index.html",
        "results.json",
        "data/summary.csv",
        "figures/figure1.png",
    ] {
        assert!(rewritten.contains(&&PathBuf::from(path)), "{path}");
    }
    for path in &rewritten {
        fs::remove_file(out.join(path)).unwrap();
    }
    let aside = out.with_file_name("runs-aside");
    fs::rename(out.join("runs"), &aside).unwrap();
    let output = lunarlab()
        .args(["reproduce", "--report-only", "--out"])
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "--report-only failed: {stderr}");
    assert!(stderr.contains("strips, GIFs"), "{stderr}");
    fs::rename(&aside, out.join("runs")).unwrap();
    let after = files_under(out);
    for path in rewritten {
        let again = after
            .get(path)
            .unwrap_or_else(|| panic!("--report-only did not write {}", path.display()));
        assert!(
            again == &before[path],
            "{} differs when rendered again",
            path.display()
        );
    }
    assert_eq!(
        after.keys().collect::<Vec<_>>(),
        before.keys().collect::<Vec<_>>()
    );
}

#[test]
fn report_only_without_a_data_file_names_it_and_how_to_make_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = lunarlab()
        .args(["reproduce", "--report-only", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("data/reproduction.json.gz")
            && message.contains("lunarlab reproduce --out"),
        "{message}"
    );
}

/// The report as data: every table has its rows, every cell a number;
/// Table 1's DQN score is the one the raw held-out episodes give (returned).
fn assert_tables_and_claims(out: &Path) -> f64 {
    let report: Value =
        serde_json::from_str(&fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let found = tables(&report);
    for (section, caption, rows) in TABLES.iter().filter(|t| t.2 > 0) {
        let (_, table) = found
            .iter()
            .find(|(s, t)| s == section && t["caption"].as_str().unwrap().contains(caption))
            .unwrap_or_else(|| panic!("no table {caption:?} in section {section}"));
        let body = table["rows"].as_array().unwrap();
        assert_eq!(body.len(), *rows, "{caption}");
        let width = table["columns"].as_array().unwrap().len();
        for row in body {
            let cells = row.as_array().unwrap();
            assert_eq!(cells.len(), width, "{caption}");
            for cell in cells {
                if let Some(m) = cell.get("Measured") {
                    assert!(
                        m["value"].as_f64().unwrap().is_finite(),
                        "{caption}: {cell}"
                    );
                }
            }
        }
        assert!(
            table["basis"].as_str().unwrap().contains("seed"),
            "{caption}"
        );
    }
    let claims = report["sections"][0]["blocks"][1]["Claims"]
        .as_array()
        .expect("the claims block");
    assert!(claims.len() >= 27, "{} claims", claims.len());
    for c in claims {
        assert!(!c["evidence"].as_str().unwrap().is_empty());
    }

    // Table 1's DQN score is the one the raw held-out episodes give.
    let csv = fs::read_to_string(out.join("data/evaluation-episodes.csv")).unwrap();
    let table_1 = &found[0].1;
    let dqn_row = table_1["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r[0]["Text"] == "DQN")
        .unwrap();
    let shown = dqn_row[3]["Measured"]["value"].as_f64().unwrap();
    let recomputed = mean_score_from_csv(&csv, "dqn");
    assert!((shown - recomputed).abs() < 1e-9, "{shown} vs {recomputed}");
    assert_eq!(dqn_row[3]["Measured"]["paper"].as_f64(), Some(198.84));
    shown
}

/// The same numbers in both documents, no NaN, the figures embedded.
fn assert_documents(out: &Path, shown: f64) {
    let readme = fs::read_to_string(out.join("README.md")).unwrap();
    let html = fs::read_to_string(out.join("index.html")).unwrap();
    let formatted = format!("{shown:.2}");
    assert!(readme.contains(&formatted) && html.contains(&formatted));
    // No NaN in the text (the embedded PNGs' base64 may spell it by chance).
    let html_text: String = html
        .split("data:image/png;base64,")
        .enumerate()
        .map(|(i, part)| {
            if i == 0 {
                part
            } else {
                part.split_once('"').map_or("", |p| p.1)
            }
        })
        .collect();
    for page in [&readme, &html_text] {
        assert!(!page.contains("NaN"));
    }
    assert!(html.matches("data:image/png;base64,").count() >= 6 + FLOWN.len());
    assert!(html.contains("gifs/dqn-heuristic.gif"));
}

/// The raw data: a line per training episode of every seed, every check,
/// every table cell.
fn assert_raw_data(out: &Path) {
    let mut training = String::new();
    let gz = fs::File::open(out.join("data/training-episodes.csv.gz")).unwrap();
    std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(gz), &mut training).unwrap();
    assert!(training.lines().count() > 19 * 2 * 3);
    assert!(training.contains("\nlunarlab-dqn-hurl,"));
    let checks = fs::read_to_string(out.join("data/validation-checks.csv")).unwrap();
    assert!(checks.contains("\nlunarlab-dqn,0,2,"), "{checks}");
    let summary = fs::read_to_string(out.join("data/summary.csv")).unwrap();
    assert!(summary.lines().count() > 9 * 4);
    let timings = fs::read_to_string(out.join("timings.json")).unwrap();
    assert!(
        timings.contains("\"every sitting (1), this one included\""),
        "{timings}"
    );
    // The data keeps the sweep record its swept rows were checked against.
    let data = lunarlab_paper::read_data(out).unwrap();
    assert_eq!(
        data.recorded_sweep,
        Some(lunarlab_paper::sweep::SweepChoice::recorded().unwrap())
    );
}

/// Again: the runs are reused and the page is rebuilt the same, bit for
/// bit; the times of the run that trained stay. Another budget into the
/// same folder is refused, naming the way out.
fn assert_rebuilt_the_same(out: &Path) {
    let before = fs::read(out.join("index.html")).unwrap();
    let timings = fs::read(out.join("timings.json")).unwrap();
    let (_, stderr) = run_tiny(out);
    assert!(!stderr.contains("done: 4 episodes"), "retrained: {stderr}");
    assert_eq!(fs::read(out.join("index.html")).unwrap(), before);
    assert_eq!(fs::read(out.join("timings.json")).unwrap(), timings);

    let refused = lunarlab()
        .args(["reproduce", "--preset", "quick", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("--force"), "{message}");
}

#[test]
fn unknown_reproduce_preset_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = lunarlab()
        .args(["reproduce", "--preset", "huge", "--out"])
        .arg(dir.path().join("r"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("quick") && message.contains("full"),
        "{message}"
    );
}

/// Episodes after which the interrupted reproduction's seeds pause.
const PAUSE: usize = 2;

#[test]
fn ctrl_c_stops_a_reproduction_with_checkpoints_and_the_command_to_resume() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    // Every seed pauses after its episode 2 until the signal: the
    // reproduction cannot end before it lands.
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("lunarlab"))
        .args(["reproduce", "--preset", "quick", "--jobs", "2", "--out"])
        .arg(&out)
        .env("LUNARLAB_PAUSE_AFTER_EPISODES", PAUSE.to_string())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The longest seeds start first, whichever they are: wait for any
    // paused one (its checkpoint written after its log of 2 episodes).
    let checkpoint = || {
        fs::read_dir(out.join("runs"))
            .ok()?
            .flatten()
            .find_map(|run| {
                let checkpoint = run.path().join("seed-0/checkpoint.bin");
                let log = fs::read_to_string(run.path().join("seed-0/episodes.jsonl"));
                let paused = log.is_ok_and(|t| t.lines().count() == PAUSE);
                (paused && checkpoint.exists()).then_some(checkpoint)
            })
    };
    let started = std::time::Instant::now();
    while checkpoint().is_none() {
        assert!(
            started.elapsed() < std::time::Duration::from_secs(300),
            "no seed paused"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let done = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("run the same command again"), "{stderr}");
    assert!(stderr.contains("reproduce --preset quick"), "{stderr}");
    assert!(!out.join("index.html").exists());
    let checkpoint = checkpoint().expect("the checkpoint is kept");
    assert!(!checkpoint.with_file_name("result.json").exists());
    // The sitting's time is kept for the timings of the run that resumes it.
    let sittings = fs::read_to_string(out.join("runs/sittings.json")).unwrap();
    let sittings: serde_json::Value = serde_json::from_str(&sittings).unwrap();
    assert_eq!(sittings.as_array().map(Vec::len), Some(1), "{sittings}");
    assert_eq!(sittings[0]["finished"], false, "{sittings}");
    assert!(sittings[0]["seconds"].as_f64().unwrap() > 0.0, "{sittings}");
}
