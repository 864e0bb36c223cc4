//! The report as data: sections of paragraphs, tables, figures and claims.
//! The reproduce command fills it from computed results; the writers in
//! [`crate::html`] and [`crate::markdown`] only lay it out, so both files
//! always say the same thing.

use serde::Serialize;

/// A whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Page title.
    pub title: String,
    /// Lines shown under the title (command, preset, seeds, machine,
    /// commit), each a short "key: value" sentence.
    pub facts: Vec<String>,
    /// The sections, in order; each gets an anchor and a table-of-contents entry.
    pub sections: Vec<Section>,
}

/// One section of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Section {
    /// Anchor id (lowercase, dashes), unique in the report.
    pub id: String,
    /// Heading.
    pub title: String,
    /// Its content, in order.
    pub blocks: Vec<Block>,
}

/// A piece of a section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Block {
    /// A paragraph of plain text (escaped by the writers; no markup).
    Paragraph(String),
    /// Text shown as it is, in a monospaced block (e.g. a configuration file).
    Preformatted(String),
    /// A table.
    Table(Table),
    /// A picture file beside the report.
    Figure(Figure),
    /// Several pictures side by side (e.g. frame strips of every agent).
    Gallery(Vec<Figure>),
    /// The paper's claims with a verdict each.
    Claims(Vec<Claim>),
}

/// A table whose numeric cells can carry the paper's value and our interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    /// Caption above the table.
    pub caption: String,
    /// What stands behind the numbers: seeds, episodes, interval method.
    pub basis: String,
    /// Column headings.
    pub columns: Vec<String>,
    /// Rows of cells, each as long as `columns`.
    pub rows: Vec<Vec<Cell>>,
    /// Notes under the table.
    pub notes: Vec<String>,
}

/// One table cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Cell {
    /// Text, e.g. a row label.
    Text(String),
    /// A plain number shown with `decimals` decimals.
    Number {
        /// The value.
        value: f64,
        /// Decimals shown.
        decimals: usize,
    },
    /// A measured value with its 95% interval, beside the paper's value
    /// when the paper has one.
    Measured(Measured),
    /// Nothing to show (e.g. the paper has no such row); rendered as "–".
    Empty,
}

/// A measured number, its interval and the paper's figure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Measured {
    /// Our estimate (mean or IQM across seeds).
    pub value: f64,
    /// Our 95% interval, if there is one (one seed has none).
    pub interval: Option<(f64, f64)>,
    /// The paper's published value, if any.
    pub paper: Option<f64>,
    /// Decimals shown.
    pub decimals: usize,
}

impl Measured {
    /// Whether the paper's value lies outside our interval: the flag the
    /// report shows. Without an interval or a paper value, nothing is flagged.
    pub fn differs(&self) -> bool {
        match (self.paper, self.interval) {
            (Some(p), Some((lo, hi))) => p < lo || p > hi,
            _ => false,
        }
    }
}

/// A picture (PNG or GIF) beside the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// Path relative to the report folder, with `/` separators.
    pub path: String,
    /// Caption under the picture.
    pub caption: String,
    /// A second file to link under the picture (e.g. the GIF of a strip).
    pub link: Option<String>,
}

/// Whether a claim of the paper held in our measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Our numbers support it beyond the intervals.
    Held,
    /// Our numbers point the same way but within the intervals' overlap.
    Weak,
    /// Our numbers say otherwise.
    NotHeld,
}

/// One of the paper's claims, checked against our numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// The claim, in the paper's words or close to them.
    pub claim: String,
    /// Where the paper makes it (e.g. "Quantitative Analysis").
    pub source: String,
    /// What our numbers say.
    pub verdict: Verdict,
    /// The numbers behind the verdict, as a sentence.
    pub evidence: String,
}
