//! Both writers on a report with every kind of block and cell, written into
//! a temporary folder with a real PNG and a stand-in GIF.

use std::path::Path;

use base64::Engine as _;
use lunarlab_report::html::{render_html, write_html};
use lunarlab_report::markdown::{render_markdown, write_markdown};
use lunarlab_report::{
    Block, Cell, Claim, Figure, Measured, Report, ReportError, Section, Table, Verdict,
};

/// A valid 1x1 RGBA PNG.
const PNG: [u8; 70] = [
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
    0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00, 0x00, 0x1f, 0x15, 0xc4,
    0x89, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x44, 0x41, 0x54, 0x78, 0xda, 0x63, 0x64, 0x60, 0xf8, 0x5f,
    0x0f, 0x00, 0x02, 0x87, 0x01, 0x80, 0xeb, 0x47, 0xba, 0x92, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45,
    0x4e, 0x44, 0xae, 0x42, 0x60, 0x82,
];

const MEANING: &str = "the paper&#39;s value lies outside our 95% interval";

fn measured(value: f64, interval: Option<(f64, f64)>, paper: Option<f64>) -> Cell {
    Cell::Measured(Measured {
        value,
        interval,
        paper,
        decimals: 1,
    })
}

/// A table with text, measured, number, NaN and empty cells.
fn table() -> Table {
    Table {
        caption: "Returns by agent".into(),
        basis: "5 seeds, 100 episodes each, bootstrap 95% CI".into(),
        columns: vec!["Agent".into(), "Return".into(), "Steps".into()],
        rows: vec![
            vec![
                Cell::Text("DQN | shaped".into()),
                measured(210.04, Some((200.0, 220.0)), Some(250.0)),
                Cell::Number {
                    value: 312.0,
                    decimals: 0,
                },
            ],
            vec![
                Cell::Text("Q-learning".into()),
                measured(-95.0, Some((-120.0, -80.0)), Some(-100.0)),
                Cell::Number {
                    value: f64::NAN,
                    decimals: 2,
                },
            ],
            vec![
                Cell::Text("Random".into()),
                measured(-180.0, None, None),
                Cell::Empty,
            ],
        ],
        notes: vec!["IQM across seeds.".into()],
    }
}

/// A claim of each verdict.
fn claims() -> Vec<Claim> {
    vec![
        Claim {
            claim: "Shaping helps".into(),
            source: "Results".into(),
            verdict: Verdict::Held,
            evidence: "210 vs 150".into(),
        },
        Claim {
            claim: "DQN is faster".into(),
            source: "Discussion".into(),
            verdict: Verdict::Weak,
            evidence: "intervals overlap".into(),
        },
        Claim {
            claim: "Q-learning lands".into(),
            source: "Abstract".into(),
            verdict: Verdict::NotHeld,
            evidence: "-95 < 200".into(),
        },
    ]
}

fn report() -> Report {
    Report {
        title: "Lunar Lander reproduction".into(),
        facts: vec!["preset: smoke".into(), "seeds: 0-4".into()],
        sections: vec![
            Section {
                id: "overview".into(),
                title: "Overview".into(),
                blocks: vec![
                    Block::Paragraph("Plain <b>text</b> & \"quotes\" 'too'.".into()),
                    Block::Table(table()),
                ],
            },
            Section {
                id: "figures".into(),
                title: "Figures".into(),
                blocks: vec![
                    Block::Figure(Figure {
                        path: "plots/curve.png".into(),
                        caption: "Learning curves".into(),
                        link: None,
                    }),
                    Block::Gallery(vec![
                        Figure {
                            path: "plots/curve.png".into(),
                            caption: "DQN frames".into(),
                            link: Some("gifs/dqn.gif".into()),
                        },
                        Figure {
                            path: "gifs/dqn.gif".into(),
                            caption: "DQN landing".into(),
                            link: None,
                        },
                    ]),
                ],
            },
            Section {
                id: "claims".into(),
                title: "Claims".into(),
                blocks: vec![Block::Claims(claims())],
            },
        ],
    }
}

fn folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for (path, bytes) in [
        ("plots/curve.png", &PNG[..]),
        ("gifs/dqn.gif", b"GIF89a not really"),
    ] {
        let path = dir.path().join(path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, bytes).unwrap();
    }
    dir
}

#[test]
fn html_embeds_pngs_and_links_gifs() {
    let dir = folder();
    let html = render_html(&report(), dir.path()).unwrap();
    let data = base64::engine::general_purpose::STANDARD.encode(PNG);
    assert!(html.contains(&format!("src=\"data:image/png;base64,{data}\"")));
    assert!(html.contains("<img src=\"gifs/dqn.gif\" alt=\"DQN landing\">"));
    assert!(html.contains("<a href=\"gifs/dqn.gif\">GIF</a>"));
    assert!(!html.contains("plots/curve.png"));
    assert!(!html.contains("<script"));
}

#[test]
fn html_flags_only_the_differing_cell() {
    let html = render_html(&report(), folder().path()).unwrap();
    let marker = format!("<span class=\"marker\" title=\"{MEANING}\">≠</span>");
    assert_eq!(html.matches(&marker).count(), 1);
    assert_eq!(html.matches("class=\"num measured differs\"").count(), 1);
    let flagged = html.split("class=\"num measured differs\"").nth(1).unwrap();
    let flagged = &flagged[..flagged.find("</td>").unwrap()];
    assert!(flagged.contains("210.0"));
    assert!(flagged.contains("[200.0, 220.0]"));
    assert!(flagged.contains("paper: 250.0"));
    assert!(html.contains("paper: -100.0"));
    assert_eq!(html.matches("<p class=\"legend\">").count(), 1);
}

#[test]
fn html_escapes_text_and_spells_out_missing_numbers() {
    let html = render_html(&report(), folder().path()).unwrap();
    assert!(html
        .contains("<p>Plain &lt;b&gt;text&lt;/b&gt; &amp; &quot;quotes&quot; &#39;too&#39;.</p>"));
    assert!(!html.contains("<b>"));
    assert!(html.contains("<td class=\"num\">n/a</td>"));
    assert!(!html.contains("NaN"));
    assert!(html.contains("<td class=\"num empty\">–</td>"));
    assert!(html.contains("<td class=\"num\">312</td>"));
}

#[test]
fn html_has_title_facts_contents_sections_and_badges() {
    let html = render_html(&report(), folder().path()).unwrap();
    assert!(html.contains("<h1>Lunar Lander reproduction</h1>"));
    assert!(html.contains("<li>preset: smoke</li>"));
    for id in ["overview", "figures", "claims"] {
        assert!(html.contains(&format!("<a href=\"#{id}\">")));
        assert!(html.contains(&format!("<section id=\"{id}\">")));
    }
    assert!(html.contains("<caption>Returns by agent<span class=\"basis\">5 seeds"));
    assert!(html.contains("<p class=\"note\">IQM across seeds.</p>"));
    assert!(html.contains("<span class=\"badge held\">held</span>"));
    assert!(html.contains("<span class=\"badge weak\">weak</span>"));
    assert!(html.contains("<span class=\"badge not-held\">not held</span>"));
    assert!(html.contains("<div class=\"gallery\">"));
}

#[test]
fn markdown_has_pipe_tables_figures_and_the_marker() {
    let md = render_markdown(&report());
    assert!(md.starts_with("# Lunar Lander reproduction\n\n- preset: smoke\n"));
    assert!(md.contains("1. [Overview](#overview)\n"));
    assert!(md.contains("<a id=\"claims\"></a>\n\n## Claims\n"));
    assert!(md.contains("**Returns by agent**\n\n*5 seeds, 100 episodes each, bootstrap 95% CI*"));
    assert!(md.contains("| Agent | Return | Steps |\n| --- | ---: | ---: |\n"));
    let table: Vec<&str> = md
        .lines()
        .skip_while(|line| !line.starts_with("| Agent"))
        .take_while(|line| line.starts_with('|'))
        .collect();
    assert_eq!(table.len(), 5, "heading, rule and three rows");
    for row in &table {
        // Four unescaped pipes make three columns.
        assert_eq!(row.replace("\\|", "").matches('|').count(), 4, "{row}");
    }
    assert!(md.contains("| DQN \\| shaped | 210.0 [200.0, 220.0]<br>paper 250.0 ≠ | 312 |"));
    assert!(md.contains("| -95.0 [-120.0, -80.0]<br>paper -100.0 | n/a |"));
    assert!(md.contains("| Random | -180.0 | – |"));
    assert_eq!(md.matches(" ≠ |").count(), 1);
    assert!(!md.contains("NaN"));
    assert!(md.contains("![Learning curves](plots/curve.png)\n\n*Learning curves*"));
    assert!(md.contains("[GIF](gifs/dqn.gif)"));
    assert!(md.contains("![DQN landing](gifs/dqn.gif)"));
    assert!(md.contains("Plain \\<b\\>text\\</b\\> & \"quotes\" 'too'."));
    assert!(md.contains("| Shaping helps | Results | ✅ held | 210 vs 150 |"));
    assert!(md.contains("⚠️ weak"));
    assert!(md.contains("❌ not held"));
}

#[test]
fn a_missing_figure_is_an_error_and_nothing_is_written() {
    let dir = folder();
    std::fs::remove_file(dir.path().join("gifs/dqn.gif")).unwrap();
    let report = report();
    for result in [
        write_html(&report, dir.path()),
        write_markdown(&report, dir.path(), "README.md"),
    ] {
        match result {
            Err(ReportError::MissingFigure { path, .. }) => {
                assert_eq!(path, dir.path().join("gifs/dqn.gif"));
            }
            other => panic!("expected a missing figure, got {other:?}"),
        }
    }
    assert!(!dir.path().join("index.html").exists());
    assert!(!dir.path().join("README.md").exists());
}

#[test]
fn a_missing_png_is_an_error() {
    let dir = folder();
    std::fs::remove_file(dir.path().join("plots/curve.png")).unwrap();
    assert!(matches!(
        render_html(&report(), dir.path()),
        Err(ReportError::MissingFigure { .. })
    ));
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap()
}

#[test]
fn writing_twice_gives_identical_bytes() {
    let dir = folder();
    let report = report();
    let html = write_html(&report, dir.path()).unwrap();
    let md = write_markdown(&report, dir.path(), "REPORT.md").unwrap();
    assert_eq!(html, dir.path().join("index.html"));
    assert_eq!(md, dir.path().join("REPORT.md"));
    let (first_html, first_md) = (read(&html), read(&md));
    write_html(&report, dir.path()).unwrap();
    write_markdown(&report, dir.path(), "REPORT.md").unwrap();
    assert_eq!(read(&html), first_html);
    assert_eq!(read(&md), first_md);
    assert_eq!(first_md, render_markdown(&report).into_bytes());
}

#[test]
fn an_unwritable_folder_is_a_write_error() {
    let dir = folder();
    let missing = dir.path().join("no-such-folder");
    let report = Report {
        title: "t".into(),
        facts: vec![],
        sections: vec![],
    };
    assert!(matches!(
        write_html(&report, &missing),
        Err(ReportError::Write { .. })
    ));
    assert!(matches!(
        write_markdown(&report, &missing, "x.md"),
        Err(ReportError::Write { .. })
    ));
}
