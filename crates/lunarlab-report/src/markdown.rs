//! The report as GitHub-flavoured Markdown, for reading in a repository
//! browser: the same sections, tables, figures and claims as the HTML page,
//! with figures referenced by relative path.

use std::path::{Path, PathBuf};

use crate::files::{check_link, existing_file};
use crate::format::{
    differs_legend, figures, has_paper_values, link_label, numeric_columns, plain_cell_text,
    table_width, url_path, verdict_label, MeasuredText, DIFFERS_MARKER,
};
use crate::{Block, Cell, Claim, Figure, Report, ReportError, Section, Table, Verdict};

/// Writes the report as `dir/file_name`, atomically, and returns the file's
/// path.
///
/// Every figure and figure link is checked first, like [`crate::html`]
/// does, so the Markdown never points at a picture that is not there:
/// a missing one is [`ReportError::MissingFigure`] and nothing is written.
/// A file that cannot be written is [`ReportError::Write`].
pub fn write_markdown(
    report: &Report,
    dir: &Path,
    file_name: &str,
) -> Result<PathBuf, ReportError> {
    for figure in figures(report) {
        existing_file(dir, &figure.path)?;
        check_link(dir, figure)?;
    }
    let text = render_markdown(report);
    let path = dir.join(file_name);
    lunarlab_io::write_atomic(&path, text.as_bytes()).map_err(|source| ReportError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// The Markdown [`write_markdown`] writes, as text; the same report always
/// gives the same text. Figure paths are taken as given (relative to the
/// folder the file will be in) and not checked.
pub fn render_markdown(report: &Report) -> String {
    let mut out = String::with_capacity(16 * 1024);
    out.push_str(&format!("# {}\n\n", escape_heading(&report.title)));
    if !report.facts.is_empty() {
        for fact in &report.facts {
            out.push_str(&format!("- {}\n", escape_line(fact)));
        }
        out.push('\n');
    }
    if !report.sections.is_empty() {
        out.push_str("## Contents\n\n");
        for (number, section) in report.sections.iter().enumerate() {
            out.push_str(&format!(
                "{}. [{}](#{})\n",
                number + 1,
                escape_inline(&section.title),
                url_path(&section.id)
            ));
        }
        out.push('\n');
    }
    for section in &report.sections {
        push_section(&mut out, section);
    }
    while out.ends_with("\n\n") {
        out.pop();
    }
    out
}

fn push_section(out: &mut String, section: &Section) {
    out.push_str(&format!(
        "<a id=\"{}\"></a>\n\n## {}\n\n",
        escape_attribute(&section.id),
        escape_heading(&section.title)
    ));
    for block in &section.blocks {
        match block {
            Block::Paragraph(text) => push_paragraph(out, &escape_block(text)),
            Block::Preformatted(text) => {
                let longest = text.split(|c| c != '`').map(str::len).max().unwrap_or(0);
                let fence = "`".repeat(longest.max(2) + 1);
                out.push_str(&format!("{fence}\n{}\n{fence}\n\n", text.trim_end()));
            }
            Block::Table(table) => push_table(out, table),
            Block::Figure(figure) => push_figure(out, figure),
            Block::Gallery(figures) => figures.iter().for_each(|f| push_figure(out, f)),
            Block::Claims(claims) => push_claims(out, claims),
        }
    }
}

/// Appends a paragraph and the blank line that ends it; an empty one is
/// left out, since it would only add blank lines.
fn push_paragraph(out: &mut String, markdown: &str) {
    if !markdown.is_empty() {
        out.push_str(markdown);
        out.push_str("\n\n");
    }
}

fn push_table(out: &mut String, table: &Table) {
    if !table.caption.trim().is_empty() {
        push_paragraph(out, &format!("**{}**", escape_inline(&table.caption)));
    }
    if !table.basis.trim().is_empty() {
        push_paragraph(out, &format!("*{}*", escape_inline(&table.basis)));
    }
    let width = table_width(table);
    if width > 0 {
        let headings: Vec<String> = (0..width)
            .map(|column| table.columns.get(column).map_or("", String::as_str))
            .map(escape_inline)
            .collect();
        push_row(out, &headings);
        let rule: Vec<String> = numeric_columns(table)
            .into_iter()
            .map(|numeric| if numeric { "---:" } else { "---" }.to_owned())
            .collect();
        push_row(out, &rule);
        for row in &table.rows {
            let cells: Vec<String> = (0..width)
                .map(|column| row.get(column).map(cell_markdown).unwrap_or_default())
                .collect();
            push_row(out, &cells);
        }
        out.push('\n');
    }
    for note in &table.notes {
        push_paragraph(out, &escape_block(note));
    }
    if has_paper_values(table) {
        push_paragraph(out, &format!("*{}*", escape_inline(&differs_legend())));
    }
}

/// One pipe-table row from cells already escaped for a table.
fn push_row(out: &mut String, cells: &[String]) {
    out.push('|');
    for cell in cells {
        out.push(' ');
        out.push_str(cell);
        out.push_str(" |");
    }
    out.push('\n');
}

fn cell_markdown(cell: &Cell) -> String {
    match cell {
        Cell::Measured(measured) => {
            let text = MeasuredText::new(measured);
            let mut out = text.value;
            if let Some(interval) = text.interval {
                out.push(' ');
                out.push_str(&interval);
            }
            if let Some(paper) = text.paper {
                out.push_str("<br>paper ");
                out.push_str(&paper);
            }
            if text.differs {
                out.push(' ');
                out.push_str(DIFFERS_MARKER);
            }
            out
        }
        _ => escape_inline(&plain_cell_text(cell).unwrap_or_default()),
    }
}

fn push_figure(out: &mut String, figure: &Figure) {
    let caption = escape_inline(&figure.caption);
    push_paragraph(out, &format!("![{caption}]({})", url_path(&figure.path)));
    if !caption.is_empty() {
        push_paragraph(out, &format!("*{caption}*"));
    }
    if let Some(link) = &figure.link {
        push_paragraph(
            out,
            &format!("[{}]({})", escape_inline(&link_label(link)), url_path(link)),
        );
    }
}

/// The verdict as an emoji and a word.
fn verdict_markdown(verdict: Verdict) -> String {
    let emoji = match verdict {
        Verdict::Held => "✅",
        Verdict::Weak => "⚠️",
        Verdict::NotHeld => "❌",
    };
    format!("{emoji} {}", verdict_label(verdict))
}

fn push_claims(out: &mut String, claims: &[Claim]) {
    push_row(
        out,
        &["Claim", "Where", "Verdict", "Evidence"].map(str::to_owned),
    );
    push_row(out, &["---"; 4].map(str::to_owned));
    for claim in claims {
        push_row(
            out,
            &[
                escape_inline(&claim.claim),
                escape_inline(&claim.source),
                verdict_markdown(claim.verdict),
                escape_inline(&claim.evidence),
            ],
        );
    }
    out.push('\n');
}

/// Plain text escaped so Markdown shows it as it is, on one line:
/// whitespace (line breaks included) collapses to single spaces, and the
/// characters that start emphasis, links, code, HTML, strikethrough, math
/// or table cells get a backslash, as does an `&` that would read as an
/// entity reference. Good wherever the text does not begin a line.
fn escape_inline(text: &str) -> String {
    let line = text.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut out = String::with_capacity(line.len());
    for (index, c) in line.char_indices() {
        match c {
            '\\' | '`' | '*' | '_' | '[' | ']' | '<' | '>' | '|' | '~' | '$' => {
                out.push('\\');
                out.push(c);
            }
            '&' if looks_like_entity(&line[index + 1..]) => out.push_str("\\&"),
            _ => out.push(c),
        }
    }
    out
}

/// Whether the text after an `&` would make it a character reference
/// (`&amp;`, `&#38;`): a run of letters, digits or `#` closed by `;`.
fn looks_like_entity(rest: &str) -> bool {
    let name = rest
        .bytes()
        .take_while(|b| b.is_ascii_alphanumeric() || *b == b'#')
        .count();
    name > 0 && rest.as_bytes().get(name) == Some(&b';')
}

/// Like [`escape_inline`], for text that begins a line (a paragraph, a
/// list item): a leading character that would start a heading, list or
/// rule is escaped too.
fn escape_line(text: &str) -> String {
    let line = escape_inline(text);
    let digits = line.bytes().take_while(u8::is_ascii_digit).count();
    match line.as_bytes().get(digits) {
        Some(b'#' | b'-' | b'+' | b'=') if digits == 0 => format!("\\{line}"),
        Some(b'.' | b')') if digits > 0 => format!("{}\\{}", &line[..digits], &line[digits..]),
        _ => line,
    }
}

/// A heading's text: like [`escape_inline`], and a closing run of `#`
/// (one standing alone or after a space) is escaped so Markdown does not
/// drop it as the heading's closing sequence.
fn escape_heading(text: &str) -> String {
    let line = escape_inline(text);
    let kept = line.trim_end_matches('#');
    if kept.len() < line.len() && (kept.is_empty() || kept.ends_with(' ')) {
        format!("{kept}\\{}", &line[kept.len()..])
    } else {
        line
    }
}

/// A paragraph of plain text: each line as [`escape_line`] makes it, blank
/// lines kept so paragraphs inside the text stay apart.
fn escape_block(text: &str) -> String {
    text.trim()
        .lines()
        .map(|line| {
            if line.trim().is_empty() {
                String::new()
            } else {
                escape_line(line)
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Text for a quoted HTML attribute in the Markdown (the anchors' ids).
fn escape_attribute(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inline_markup_is_escaped() {
        assert_eq!(
            escape_inline("a*b*_c_ [x](y) <b> |"),
            r"a\*b\*\_c\_ \[x\](y) \<b\> \|"
        );
        assert_eq!(escape_inline("Q & A &amp; B"), r"Q & A \&amp; B");
    }

    #[test]
    fn block_starts_are_escaped() {
        assert_eq!(escape_line("# not a heading"), r"\# not a heading");
        assert_eq!(escape_line("- not a list"), r"\- not a list");
        assert_eq!(escape_line("1. not a list"), r"1\. not a list");
        assert_eq!(escape_line("12 seeds"), "12 seeds");
        assert_eq!(escape_line("two\nlines"), "two lines");
        assert_eq!(escape_inline("-95 < 200"), r"-95 \< 200");
    }

    #[test]
    fn a_trailing_hash_in_a_heading_is_kept() {
        assert_eq!(escape_heading("Run #"), r"Run \#");
        assert_eq!(escape_heading("C# code"), "C# code");
        assert_eq!(escape_heading("#"), r"\#");
        assert_eq!(escape_heading("a#"), "a#");
    }

    #[test]
    fn paragraph_breaks_inside_text_survive() {
        assert_eq!(escape_block("one\n\n  - two  "), "one\n\n\\- two");
    }
}
