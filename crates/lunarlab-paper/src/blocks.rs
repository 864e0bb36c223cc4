//! The blocks the report's sections are made of, for every module that
//! builds one.

use lunarlab_report::{Block, Figure, Section};

/// A figure of the image at `path` (relative to the report).
pub(crate) fn figure(path: &str, caption: String) -> Block {
    Block::Figure(Figure {
        path: path.into(),
        caption,
        link: None,
    })
}

/// A paragraph.
pub(crate) fn paragraph(text: impl Into<String>) -> Block {
    Block::Paragraph(text.into())
}

/// A section, `id` its anchor.
pub(crate) fn section(id: &str, title: &str, blocks: Vec<Block>) -> Section {
    Section {
        id: id.into(),
        title: title.into(),
        blocks,
    }
}
