//! Markdown tables with padded columns: they read well in a terminal too.

/// Text as it may stand in a markdown line or table cell: control characters
/// escaped (`\n`), `|` escaped, and backticks made quotes, so that no name or
/// value breaks a heading, a table row or inline code.
pub fn markdown_text(text: &str) -> String {
    crate::error::escaped(text).replace('|', "\\|").replace('`', "'")
}

/// How a column's cells line up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    Left,
    Right,
}

/// A table being filled row by row.
#[derive(Clone, Debug, Default)]
pub struct Table {
    columns: Vec<(String, Align)>,
    rows: Vec<Vec<String>>,
}

impl Table {
    pub fn new() -> Table {
        Table::default()
    }

    /// Adds a column (before any row).
    pub fn column(mut self, name: impl Into<String>, align: Align) -> Table {
        self.columns.push((markdown_text(&name.into()), align));
        self
    }

    /// Adds a row, one cell per column.
    pub fn row(&mut self, cells: Vec<String>) {
        debug_assert_eq!(cells.len(), self.columns.len(), "one cell per column");
        self.rows.push(cells.iter().map(|c| markdown_text(c)).collect());
    }

    /// The table as markdown, one line per row, ending in a newline.
    pub fn render(&self) -> String {
        let width = |i: usize| {
            self.rows
                .iter()
                .map(|r| r[i].chars().count())
                .chain([self.columns[i].0.chars().count(), 3])
                .max()
                .unwrap_or(3)
        };
        let widths: Vec<usize> = (0..self.columns.len()).map(width).collect();
        let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
        let pad = |text: &str, i: usize| match self.columns[i].1 {
            Align::Left => format!("{text:<w$}", w = widths[i]),
            Align::Right => format!("{text:>w$}", w = widths[i]),
        };
        let mut out = line(self.columns.iter().enumerate().map(|(i, (n, _))| pad(n, i)).collect());
        out += &line(
            self.columns
                .iter()
                .zip(&widths)
                .map(|((_, align), w)| match align {
                    Align::Left => "-".repeat(*w),
                    Align::Right => format!("{}:", "-".repeat(w - 1)),
                })
                .collect(),
        );
        for row in &self.rows {
            out += &line(row.iter().enumerate().map(|(i, c)| pad(c, i)).collect());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_padded_and_aligned() {
        let mut table = Table::new().column("key", Align::Left).column("value", Align::Right);
        table.row(vec!["a".into(), "1.5".into()]);
        table.row(vec!["longer".into(), "10".into()]);
        assert_eq!(
            table.render(),
            "| key    | value |\n| ------ | ----: |\n| a      |   1.5 |\n| longer |    10 |\n"
        );
    }
}
