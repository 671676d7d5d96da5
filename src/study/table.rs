//! Tables of a study: markdown with padded columns (they read well in a
//! terminal too), and the same cells as CSV for outside tools.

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

/// One cell: what markdown shows, and what CSV holds (plain numbers, no units).
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    pub shown: String,
    /// The CSV fields of the cell, one per CSV column of its column.
    pub fields: Vec<String>,
}

impl Cell {
    /// A cell shown and written as `text`.
    pub fn text(text: impl Into<String>) -> Cell {
        let text = text.into();
        Cell {
            fields: vec![text.clone()],
            shown: text,
        }
    }

    /// A number shown with `digits` decimals (or "–"), written in full (or empty).
    pub fn number(value: Option<f64>, digits: usize) -> Cell {
        Cell {
            shown: value.map_or("–".to_string(), |v| format!("{v:.digits$}")),
            fields: vec![value.map_or(String::new(), |v| v.to_string())],
        }
    }
}

impl From<String> for Cell {
    fn from(text: String) -> Cell {
        Cell::text(text)
    }
}

impl From<&str> for Cell {
    fn from(text: &str) -> Cell {
        Cell::text(text)
    }
}

/// A column: its markdown header, alignment and CSV headers (one, or several
/// for a cell of several numbers such as an interval).
#[derive(Clone, Debug)]
struct Column {
    name: String,
    align: Align,
    csv: Vec<String>,
}

/// A table being filled row by row.
#[derive(Clone, Debug, Default)]
pub struct Table {
    columns: Vec<Column>,
    rows: Vec<Vec<Cell>>,
}

impl Table {
    pub fn new() -> Table {
        Table::default()
    }

    /// Adds a column (before any row), one CSV column of the same name.
    pub fn column(self, name: impl Into<String>, align: Align) -> Table {
        let name = name.into();
        self.column_csv(name.clone(), align, [name])
    }

    /// Adds a column whose cells are written as the CSV columns `csv`.
    pub fn column_csv(
        mut self,
        name: impl Into<String>,
        align: Align,
        csv: impl IntoIterator<Item = impl Into<String>>,
    ) -> Table {
        self.columns.push(Column {
            name: name.into(),
            align,
            csv: csv.into_iter().map(Into::into).collect(),
        });
        self
    }

    /// Adds a row, one cell per column.
    pub fn row(&mut self, cells: Vec<impl Into<Cell>>) {
        let cells: Vec<Cell> = cells.into_iter().map(Into::into).collect();
        debug_assert_eq!(cells.len(), self.columns.len(), "one cell per column");
        debug_assert!(
            cells
                .iter()
                .zip(&self.columns)
                .all(|(c, col)| c.fields.len() == col.csv.len()),
            "one CSV field per CSV column"
        );
        self.rows.push(cells);
    }

    /// How many rows there are.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Keeps the first `rows` rows.
    pub fn truncate(&mut self, rows: usize) {
        self.rows.truncate(rows);
    }

    /// The table as markdown, one line per row, ending in a newline.
    pub fn render(&self) -> String {
        let header: Vec<String> = self.columns.iter().map(|c| markdown_text(&c.name)).collect();
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| r.iter().map(|c| markdown_text(&c.shown)).collect())
            .collect();
        let width = |i: usize| {
            rows.iter()
                .map(|r| r[i].chars().count())
                .chain([header[i].chars().count(), 3])
                .max()
                .unwrap_or(3)
        };
        let widths: Vec<usize> = (0..self.columns.len()).map(width).collect();
        let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
        let pad = |text: &str, i: usize| match self.columns[i].align {
            Align::Left => format!("{text:<w$}", w = widths[i]),
            Align::Right => format!("{text:>w$}", w = widths[i]),
        };
        let mut out = line(header.iter().enumerate().map(|(i, n)| pad(n, i)).collect());
        out += &line(
            self.columns
                .iter()
                .zip(&widths)
                .map(|(column, w)| match column.align {
                    Align::Left => "-".repeat(*w),
                    Align::Right => format!("{}:", "-".repeat(w - 1)),
                })
                .collect(),
        );
        for row in &rows {
            out += &line(row.iter().enumerate().map(|(i, c)| pad(c, i)).collect());
        }
        out
    }

    /// The table as CSV: a header row, then a row per row, the cells unescaped.
    pub fn csv(&self) -> Vec<u8> {
        let mut writer = csv::Writer::from_writer(Vec::new());
        let header = self.columns.iter().flat_map(|c| c.csv.iter());
        writer.write_record(header).expect("writing to memory");
        for row in &self.rows {
            writer
                .write_record(row.iter().flat_map(|c| c.fields.iter()))
                .expect("writing to memory");
        }
        writer.into_inner().expect("writing to memory")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_padded_and_aligned() {
        let mut table = Table::new().column("key", Align::Left).column("value", Align::Right);
        table.row(vec!["a".to_string(), "1.5".to_string()]);
        table.row(vec!["longer".to_string(), "10".to_string()]);
        assert_eq!(
            table.render(),
            "| key    | value |\n| ------ | ----: |\n| a      |   1.5 |\n| longer |    10 |\n"
        );
    }

    #[test]
    fn csv_holds_the_raw_fields_of_every_cell() {
        let mut table =
            Table::new()
                .column("name", Align::Left)
                .column_csv("rate", Align::Right, ["rate", "low", "high"]);
        table.row(vec![
            Cell::text("a|b"),
            Cell {
                shown: "50 % [10, 90]".to_string(),
                fields: vec!["0.5".into(), "0.1".into(), "0.9".into()],
            },
        ]);
        assert!(table.render().contains("a\\|b"));
        assert_eq!(
            String::from_utf8(table.csv()).unwrap(),
            "name,rate,low,high\na|b,0.5,0.1,0.9\n"
        );
        assert_eq!(Cell::number(None, 2).fields, [""]);
        assert_eq!(Cell::number(Some(1.0 / 3.0), 2).shown, "0.33");
    }
}
