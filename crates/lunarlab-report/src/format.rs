//! How both writers spell numbers, measured cells, verdicts and links, so
//! the HTML page and the Markdown file always show the same digits and
//! words; the writers themselves only add layout.

use crate::files::is_gif;
use crate::{Block, Cell, Measured, Table, Verdict};

/// What a [`Cell::Empty`] shows: an en dash.
pub(crate) const EMPTY: &str = "–";

/// What a NaN or infinite number shows instead of Rust's "NaN" / "inf".
pub(crate) const NOT_A_NUMBER: &str = "n/a";

/// The flag after a measured cell whose paper value lies outside our interval.
pub(crate) const DIFFERS_MARKER: &str = "≠";

/// What [`DIFFERS_MARKER`] means, as a phrase (the HTML marker's tooltip).
pub(crate) const DIFFERS_MEANING: &str = "the paper's value lies outside our 95% interval";

/// The sentence under a table with paper values, explaining the marker.
pub(crate) fn differs_legend() -> String {
    format!("{DIFFERS_MARKER} marks a cell where {DIFFERS_MEANING}.")
}

/// `value` with `decimals` decimals, or "n/a" when it is not finite.
///
/// A negative number that rounds to zero loses its sign ("0.00", not
/// "-0.00"), since the sign would claim a direction the digits do not show.
pub(crate) fn format_number(value: f64, decimals: usize) -> String {
    if !value.is_finite() {
        return NOT_A_NUMBER.to_owned();
    }
    let text = format!("{value:.decimals$}");
    match text.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
        _ => text,
    }
}

/// The pieces of a [`Measured`] cell as text; each writer lays them out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct MeasuredText {
    /// Our estimate.
    pub value: String,
    /// Our interval as "[lo, hi]", if there is one.
    pub interval: Option<String>,
    /// The paper's value, if there is one.
    pub paper: Option<String>,
    /// Whether to show [`DIFFERS_MARKER`].
    pub differs: bool,
}

impl MeasuredText {
    /// Formats every number of `measured` with its decimals.
    pub(crate) fn new(measured: &Measured) -> MeasuredText {
        let decimals = measured.decimals;
        MeasuredText {
            value: format_number(measured.value, decimals),
            interval: measured.interval.map(|(lo, hi)| {
                format!(
                    "[{}, {}]",
                    format_number(lo, decimals),
                    format_number(hi, decimals)
                )
            }),
            paper: measured.paper.map(|p| format_number(p, decimals)),
            differs: measured.differs(),
        }
    }
}

/// The text of a cell that is one plain string: everything but
/// [`Cell::Measured`], which the writers lay out from [`MeasuredText`].
/// Text comes back unescaped.
pub(crate) fn plain_cell_text(cell: &Cell) -> Option<String> {
    match cell {
        Cell::Text(text) => Some(text.clone()),
        Cell::Number { value, decimals } => Some(format_number(*value, *decimals)),
        Cell::Empty => Some(EMPTY.to_owned()),
        Cell::Measured(_) => None,
    }
}

/// Whether a cell holds a number (and is right-aligned).
pub(crate) fn is_numeric(cell: &Cell) -> bool {
    matches!(cell, Cell::Number { .. } | Cell::Measured(_))
}

/// How many columns a table is laid out with: its headings, or its longest
/// row if a row is longer, so no cell is silently dropped.
pub(crate) fn table_width(table: &Table) -> usize {
    table
        .rows
        .iter()
        .map(Vec::len)
        .fold(table.columns.len(), usize::max)
}

/// For each of the [`table_width`] columns, whether it is numeric: it holds
/// at least one number and nothing but numbers and empty cells. Such
/// columns are right-aligned, heading and empty cells included.
pub(crate) fn numeric_columns(table: &Table) -> Vec<bool> {
    (0..table_width(table))
        .map(|column| {
            let cells = || table.rows.iter().filter_map(|row| row.get(column));
            cells().any(is_numeric) && cells().all(|c| is_numeric(c) || *c == Cell::Empty)
        })
        .collect()
}

/// Whether any measured cell of the table shows a paper value, so the
/// table needs the [`differs_legend`].
pub(crate) fn has_paper_values(table: &Table) -> bool {
    table
        .rows
        .iter()
        .flatten()
        .any(|cell| matches!(cell, Cell::Measured(m) if m.paper.is_some()))
}

/// The verdict as a word.
pub(crate) fn verdict_label(verdict: Verdict) -> &'static str {
    match verdict {
        Verdict::Held => "held",
        Verdict::Weak => "weak",
        Verdict::NotHeld => "not held",
    }
}

/// The text of the link under a figure: "GIF" for an animation, else the
/// file's name.
pub(crate) fn link_label(link: &str) -> String {
    if is_gif(link) {
        "GIF".to_owned()
    } else {
        link.rsplit('/').next().unwrap_or(link).to_owned()
    }
}

/// A relative path (or anchor id) made safe to put in a URL: every byte
/// but unreserved characters and `/` is percent-encoded, so spaces,
/// parentheses or `#` in a file name neither break a Markdown link nor
/// change the meaning of an `href`.
pub(crate) fn url_path(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    for byte in path.bytes() {
        if byte.is_ascii_alphanumeric() || matches!(byte, b'-' | b'.' | b'_' | b'~' | b'/') {
            out.push(char::from(byte));
        } else {
            out.push_str(&format!("%{byte:02X}"));
        }
    }
    out
}

/// Every figure of the report, in order, gallery members included.
pub(crate) fn figures(report: &crate::Report) -> impl Iterator<Item = &crate::Figure> {
    report
        .sections
        .iter()
        .flat_map(|section| &section.blocks)
        .flat_map(|block| match block {
            Block::Figure(figure) => std::slice::from_ref(figure),
            Block::Gallery(figures) => figures.as_slice(),
            _ => &[],
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_to_their_decimals() {
        assert_eq!(format_number(1.23456, 2), "1.23");
        assert_eq!(format_number(-200.5, 0), "-200");
        assert_eq!(format_number(7.0, 1), "7.0");
    }

    #[test]
    fn non_finite_numbers_show_as_not_available() {
        assert_eq!(format_number(f64::NAN, 2), "n/a");
        assert_eq!(format_number(f64::INFINITY, 2), "n/a");
        assert_eq!(format_number(f64::NEG_INFINITY, 0), "n/a");
    }

    #[test]
    fn negative_values_rounding_to_zero_lose_their_sign() {
        assert_eq!(format_number(-0.001, 2), "0.00");
        assert_eq!(format_number(-0.0, 0), "0");
        assert_eq!(format_number(-0.006, 2), "-0.01");
    }

    #[test]
    fn measured_text_uses_the_same_decimals_throughout() {
        let text = MeasuredText::new(&Measured {
            value: 1.0,
            interval: Some((0.5, f64::NAN)),
            paper: Some(2.0),
            decimals: 1,
        });
        assert_eq!(text.value, "1.0");
        assert_eq!(text.interval.as_deref(), Some("[0.5, n/a]"));
        assert_eq!(text.paper.as_deref(), Some("2.0"));
        assert!(!text.differs);
    }

    #[test]
    fn numeric_columns_ignore_empty_cells_but_not_text() {
        let table = Table {
            caption: String::new(),
            basis: String::new(),
            columns: vec!["a".into(), "b".into(), "c".into()],
            rows: vec![
                vec![
                    Cell::Text("x".into()),
                    Cell::Empty,
                    Cell::Number {
                        value: 1.0,
                        decimals: 0,
                    },
                ],
                vec![
                    Cell::Empty,
                    Cell::Number {
                        value: 1.0,
                        decimals: 0,
                    },
                    Cell::Text("y".into()),
                ],
            ],
            notes: vec![],
        };
        assert_eq!(numeric_columns(&table), vec![false, true, false]);
    }

    #[test]
    fn url_paths_keep_slashes_and_encode_the_rest() {
        assert_eq!(url_path("gifs/a_b-1.gif"), "gifs/a_b-1.gif");
        assert_eq!(url_path("my plot (1).png"), "my%20plot%20%281%29.png");
        assert_eq!(url_path("é"), "%C3%A9");
    }

    #[test]
    fn link_labels_name_gifs_and_other_files() {
        assert_eq!(link_label("gifs/x.GIF"), "GIF");
        assert_eq!(link_label("data/curve.csv"), "curve.csv");
    }
}
