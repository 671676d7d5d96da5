//! A report being put together: markdown blocks, tables (each also a CSV
//! file) and figures (PNG files), in order. Nothing is written until the whole
//! report is built, so that bad input leaves no file behind.

use crate::study::table::{Table, markdown_text};

/// One part of a report.
enum Block {
    Markdown(String),
    /// A table shown in full (or its first `shown` rows) and written to `file` as CSV.
    Table {
        file: String,
        table: Table,
        shown: Option<usize>,
    },
    /// A figure shown with its caption and written to `file`.
    Figure {
        file: String,
        caption: String,
        png: Vec<u8>,
    },
}

/// The report's parts in order and the notes at its end.
#[derive(Default)]
pub struct Document {
    blocks: Vec<Block>,
    pub notes: Vec<String>,
}

impl Document {
    pub fn new() -> Document {
        Document::default()
    }

    /// Markdown text as it is (headings, paragraphs).
    pub fn text(&mut self, markdown: impl Into<String>) {
        self.blocks.push(Block::Markdown(markdown.into()));
    }

    /// A table, also written as CSV to `file`.
    pub fn table(&mut self, file: impl Into<String>, table: Table) {
        self.table_shown(file, table, None);
    }

    /// A table of which markdown shows the first `shown` rows (CSV: all of them).
    pub fn table_shown(&mut self, file: impl Into<String>, table: Table, shown: Option<usize>) {
        self.blocks.push(Block::Table {
            file: file.into(),
            table,
            shown,
        });
    }

    /// A figure, written as PNG to `file`.
    pub fn figure(&mut self, file: impl Into<String>, caption: impl Into<String>, png: Vec<u8>) {
        self.blocks.push(Block::Figure {
            file: file.into(),
            caption: caption.into(),
            png,
        });
    }

    pub fn note(&mut self, note: impl Into<String>) {
        self.notes.push(note.into());
    }

    /// The report as markdown.
    pub fn markdown(&self) -> String {
        let mut md = String::new();
        for block in &self.blocks {
            match block {
                Block::Markdown(text) => md += text,
                Block::Table { file, table, shown } => {
                    let mut table = table.clone();
                    let total = table.len();
                    if let Some(shown) = shown.filter(|s| *s < total) {
                        table.truncate(shown);
                        md += &table.render();
                        md += &format!("\n{shown} of {total} rows shown; all in [{file}]({file}).\n\n");
                    } else {
                        md += &table.render();
                        md += &format!("\nCSV: [{file}]({file})\n\n");
                    }
                }
                Block::Figure { file, caption, .. } => md += &format!("![{}]({file})\n\n", markdown_text(caption)),
            }
        }
        if !self.notes.is_empty() {
            md += "\n## Notes\n\n";
            for note in &self.notes {
                md += &format!("- {note}\n");
            }
        }
        md
    }

    /// Every file of the report but the markdown: (name, contents).
    pub fn files(&self) -> impl Iterator<Item = (&str, std::borrow::Cow<'_, [u8]>)> {
        self.blocks.iter().filter_map(|block| match block {
            Block::Markdown(_) => None,
            Block::Table { file, table, .. } => Some((file.as_str(), std::borrow::Cow::Owned(table.csv()))),
            Block::Figure { file, png, .. } => Some((file.as_str(), std::borrow::Cow::Borrowed(png.as_slice()))),
        })
    }
}
