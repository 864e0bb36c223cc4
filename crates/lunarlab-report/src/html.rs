//! The report as one self-contained HTML page: inline CSS, no script, no
//! external resources. PNG figures are embedded as data URIs so the page
//! can be mailed or archived alone; GIFs are linked by relative path and
//! must stay beside it.

use std::path::{Path, PathBuf};

use base64::Engine as _;

use crate::files::{check_link, existing_file, is_gif, read_figure};
use crate::format::{
    differs_legend, has_paper_values, is_numeric, link_label, numeric_columns, plain_cell_text,
    url_path, verdict_label, MeasuredText, DIFFERS_MARKER, DIFFERS_MEANING,
};
use crate::{Block, Cell, Claim, Figure, Report, ReportError, Section, Table, Verdict};

/// The page's style sheet: a plain documentation look that also prints well.
const CSS: &str = r#"
:root { --fg: #1f2328; --muted: #59636e; --border: #d1d9e0; --zebra: #f6f8fa; --head: #eef1f4; --accent: #0969da; }
* { box-sizing: border-box; }
body { margin: 0; background: #fff; color: var(--fg); font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, "Noto Sans", sans-serif; font-size: 16px; line-height: 1.55; }
main { max-width: 1100px; margin: 0 auto; padding: 2rem 1.5rem 4rem; }
h1 { font-size: 2rem; line-height: 1.25; margin: 0 0 .75rem; }
h2 { font-size: 1.5rem; line-height: 1.3; margin: 2.5rem 0 1rem; padding-bottom: .3rem; border-bottom: 1px solid var(--border); }
p { margin: 0 0 1rem; }
pre { margin: 0 0 1rem; padding: .75rem 1rem; background: var(--zebra); border: 1px solid var(--border); border-radius: 6px; font-size: .85rem; overflow-x: auto; }
a { color: var(--accent); }
ul.facts { margin: 0 0 1.5rem; padding-left: 1.25rem; color: var(--muted); font-size: .9rem; }
nav.toc { margin: 0 0 2rem; padding: .75rem 1.25rem; border: 1px solid var(--border); border-radius: 6px; background: var(--zebra); }
nav.toc h2 { margin: 0 0 .25rem; padding: 0; border: 0; font-size: 1rem; }
nav.toc ol { margin: 0; padding-left: 1.5rem; }
.table-wrap { overflow-x: auto; margin: 1.5rem 0 .5rem; }
table { border-collapse: collapse; font-size: .92rem; }
table.claims { width: 100%; }
caption { caption-side: top; text-align: left; font-weight: 600; padding-bottom: .4rem; }
caption .basis { display: block; font-weight: 400; font-size: .82rem; color: var(--muted); }
th, td { border: 1px solid var(--border); padding: .35rem .65rem; text-align: left; vertical-align: top; }
thead th { background: var(--head); font-weight: 600; }
tbody tr:nth-child(even) { background: var(--zebra); }
th.num, td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.empty { color: var(--muted); }
td.differs { background: #fff4d6; }
.interval, .paper { color: var(--muted); font-size: .85em; }
.marker { margin-left: .3em; color: #9a6700; font-weight: 700; cursor: help; }
p.note, p.legend { margin: .25rem 0; font-size: .85rem; color: var(--muted); }
p.legend .marker { margin: 0 .2em 0 0; }
figure { margin: 1.5rem 0; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid var(--border); }
figcaption { margin-top: .4rem; font-size: .9rem; color: var(--muted); }
figcaption a { display: block; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(min(100%, 24rem), 1fr)); gap: 1rem 1.5rem; margin: 1.5rem 0; }
.gallery figure { margin: 0; }
.badge { display: inline-block; padding: .05rem .55rem; border: 1px solid; border-radius: 999px; font-size: .8rem; font-weight: 600; white-space: nowrap; }
.badge.held { background: #dafbe1; color: #116329; border-color: #4ac26b; }
.badge.weak { background: #fff8c5; color: #7d4e00; border-color: #d4a72c; }
.badge.not-held { background: #ffebe9; color: #a40e26; border-color: #ff8182; }
@media print {
  body { font-size: 11pt; }
  main { max-width: none; padding: 0; }
  a { color: inherit; }
  nav.toc { background: none; }
  .table-wrap { overflow: visible; }
  figure, tr, .badge { break-inside: avoid; }
  h2 { break-after: avoid; }
  * { -webkit-print-color-adjust: exact; print-color-adjust: exact; }
}
"#;

/// Writes the report as `dir/index.html`, atomically so a reader never sees
/// half a page, and returns the file's path. Figures are read from `dir`.
///
/// Fails with [`ReportError::MissingFigure`] if a figure or a figure's link
/// is not in `dir` (nothing is written then), and with
/// [`ReportError::Write`] if the file cannot be written.
pub fn write_html(report: &Report, dir: &Path) -> Result<PathBuf, ReportError> {
    let html = render_html(report, dir)?;
    let path = dir.join("index.html");
    lunarlab_io::write_atomic(&path, html.as_bytes()).map_err(|source| ReportError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// The page [`write_html`] writes, as text: the same report always gives
/// the same bytes. Figures are read from `dir` (PNGs to embed them, the
/// rest to check they exist); a missing one is [`ReportError::MissingFigure`].
pub fn render_html(report: &Report, dir: &Path) -> Result<String, ReportError> {
    let mut out = String::with_capacity(32 * 1024);
    out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    out.push_str(&format!("<title>{}</title>\n", escape(&report.title)));
    out.push_str(&format!("<style>{CSS}</style>\n</head>\n<body>\n<main>\n"));
    out.push_str(&format!("<header>\n<h1>{}</h1>\n", escape(&report.title)));
    if !report.facts.is_empty() {
        out.push_str("<ul class=\"facts\">\n");
        for fact in &report.facts {
            out.push_str(&format!("<li>{}</li>\n", escape(fact)));
        }
        out.push_str("</ul>\n");
    }
    out.push_str("</header>\n");
    if !report.sections.is_empty() {
        out.push_str("<nav class=\"toc\">\n<h2>Contents</h2>\n<ol>\n");
        for section in &report.sections {
            out.push_str(&format!(
                "<li><a href=\"#{}\">{}</a></li>\n",
                escape(&url_path(&section.id)),
                escape(&section.title)
            ));
        }
        out.push_str("</ol>\n</nav>\n");
    }
    for section in &report.sections {
        push_section(&mut out, section, dir)?;
    }
    out.push_str("</main>\n</body>\n</html>\n");
    Ok(out)
}

/// `text` with the five characters that mean something in HTML (`&`, `<`,
/// `>`, `"`, `'`) replaced by references; safe in text and in quoted
/// attribute values alike.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

fn push_section(out: &mut String, section: &Section, dir: &Path) -> Result<(), ReportError> {
    out.push_str(&format!(
        "<section id=\"{}\">\n<h2>{}</h2>\n",
        escape(&section.id),
        escape(&section.title)
    ));
    for block in &section.blocks {
        match block {
            Block::Paragraph(text) => out.push_str(&format!("<p>{}</p>\n", escape(text))),
            Block::Preformatted(text) => out.push_str(&format!("<pre>{}</pre>\n", escape(text))),
            Block::Table(table) => push_table(out, table),
            Block::Figure(figure) => push_figure(out, figure, dir)?,
            Block::Gallery(figures) => {
                out.push_str("<div class=\"gallery\">\n");
                for figure in figures {
                    push_figure(out, figure, dir)?;
                }
                out.push_str("</div>\n");
            }
            Block::Claims(claims) => push_claims(out, claims),
        }
    }
    out.push_str("</section>\n");
    Ok(())
}

fn push_table(out: &mut String, table: &Table) {
    // One entry per laid-out column (`table_width` of them).
    let numeric = numeric_columns(table);
    out.push_str("<div class=\"table-wrap\">\n<table>\n");
    if !table.caption.is_empty() || !table.basis.is_empty() {
        out.push_str(&format!("<caption>{}", escape(&table.caption)));
        if !table.basis.is_empty() {
            out.push_str(&format!(
                "<span class=\"basis\">{}</span>",
                escape(&table.basis)
            ));
        }
        out.push_str("</caption>\n");
    }
    out.push_str("<thead>\n<tr>");
    for (column, &is_numeric) in numeric.iter().enumerate() {
        let heading = table.columns.get(column).map_or("", String::as_str);
        out.push_str(&format!(
            "<th scope=\"col\"{}>{}</th>",
            class_attr(is_numeric.then_some("num")),
            escape(heading)
        ));
    }
    out.push_str("</tr>\n</thead>\n<tbody>\n");
    for row in &table.rows {
        out.push_str("<tr>");
        for (column, &is_numeric) in numeric.iter().enumerate() {
            match row.get(column) {
                Some(cell) => push_cell(out, cell, is_numeric),
                None => out.push_str("<td></td>"),
            }
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody>\n</table>\n</div>\n");
    for note in &table.notes {
        out.push_str(&format!("<p class=\"note\">{}</p>\n", escape(note)));
    }
    if has_paper_values(table) {
        out.push_str(&format!(
            "<p class=\"legend\">{}</p>\n",
            escape(&differs_legend())
        ));
    }
}

/// ` class="..."` for the given class, or nothing.
fn class_attr(class: Option<&str>) -> String {
    class.map_or_else(String::new, |c| format!(" class=\"{c}\""))
}

fn push_cell(out: &mut String, cell: &Cell, numeric_column: bool) {
    if let Cell::Measured(measured) = cell {
        let text = MeasuredText::new(measured);
        let class = if text.differs {
            "num measured differs"
        } else {
            "num measured"
        };
        out.push_str(&format!(
            "<td class=\"{class}\"><span class=\"value\">{}</span>",
            escape(&text.value)
        ));
        if let Some(interval) = &text.interval {
            out.push_str(&format!(
                " <span class=\"interval\">{}</span>",
                escape(interval)
            ));
        }
        if let Some(paper) = &text.paper {
            out.push_str(&format!(
                "<br><span class=\"paper\">paper: {}</span>",
                escape(paper)
            ));
        }
        if text.differs {
            out.push_str(&format!(
                "<span class=\"marker\" title=\"{}\">{DIFFERS_MARKER}</span>",
                escape(DIFFERS_MEANING)
            ));
        }
        out.push_str("</td>");
        return;
    }
    let class = match cell {
        Cell::Empty if numeric_column => Some("num empty"),
        Cell::Empty => Some("empty"),
        _ if is_numeric(cell) => Some("num"),
        _ => None,
    };
    let text = plain_cell_text(cell).unwrap_or_default();
    out.push_str(&format!("<td{}>{}</td>", class_attr(class), escape(&text)));
}

/// The MIME type of a figure embedded as a data URI, or `None` for one that
/// is linked by path (GIFs, and files of a kind this page does not embed).
fn embedded_mime(path: &str) -> Option<&'static str> {
    if is_gif(path) {
        return None;
    }
    let ext = Path::new(path).extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "png" => Some("image/png"),
        "jpg" | "jpeg" => Some("image/jpeg"),
        "svg" => Some("image/svg+xml"),
        "webp" => Some("image/webp"),
        _ => None,
    }
}

fn push_figure(out: &mut String, figure: &Figure, dir: &Path) -> Result<(), ReportError> {
    let src = match embedded_mime(&figure.path) {
        Some(mime) => {
            let bytes = read_figure(dir, &figure.path)?;
            let data = base64::engine::general_purpose::STANDARD.encode(bytes);
            format!("data:{mime};base64,{data}")
        }
        None => {
            existing_file(dir, &figure.path)?;
            escape(&url_path(&figure.path))
        }
    };
    check_link(dir, figure)?;
    out.push_str(&format!(
        "<figure>\n<img src=\"{src}\" alt=\"{}\">\n<figcaption>{}",
        escape(&figure.caption),
        escape(&figure.caption)
    ));
    if let Some(link) = &figure.link {
        out.push_str(&format!(
            "<a href=\"{}\">{}</a>",
            escape(&url_path(link)),
            escape(&link_label(link))
        ));
    }
    out.push_str("</figcaption>\n</figure>\n");
    Ok(())
}

/// The CSS class of a verdict's badge.
fn verdict_class(verdict: Verdict) -> &'static str {
    match verdict {
        Verdict::Held => "held",
        Verdict::Weak => "weak",
        Verdict::NotHeld => "not-held",
    }
}

fn push_claims(out: &mut String, claims: &[Claim]) {
    out.push_str("<div class=\"table-wrap\">\n<table class=\"claims\">\n<thead>\n<tr>");
    for heading in ["Claim", "Where", "Verdict", "Evidence"] {
        out.push_str(&format!("<th scope=\"col\">{heading}</th>"));
    }
    out.push_str("</tr>\n</thead>\n<tbody>\n");
    for claim in claims {
        out.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td><span class=\"badge {}\">{}</span></td><td>{}</td></tr>\n",
            escape(&claim.claim),
            escape(&claim.source),
            verdict_class(claim.verdict),
            verdict_label(claim.verdict),
            escape(&claim.evidence)
        ));
    }
    out.push_str("</tbody>\n</table>\n</div>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_covers_the_five_special_characters() {
        assert_eq!(
            escape(r#"<a href="x">Tom & Jerry's</a>"#),
            "&lt;a href=&quot;x&quot;&gt;Tom &amp; Jerry&#39;s&lt;/a&gt;"
        );
    }

    #[test]
    fn only_known_still_image_kinds_are_embedded() {
        assert_eq!(embedded_mime("plots/a.PNG"), Some("image/png"));
        assert_eq!(embedded_mime("gifs/a.gif"), None);
        assert_eq!(embedded_mime("data/a.csv"), None);
        assert_eq!(embedded_mime("noext"), None);
    }
}
