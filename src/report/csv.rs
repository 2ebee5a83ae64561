//! Numeric tables as CSV (header row, then one row per point), written and read with the
//! `csv` crate ([`Table::write_to`], [`read_csv_file`]: header and text cells with their
//! line numbers).
//!
//! Numbers are written with Rust's shortest round-trip formatting (`{:?}` for f64, which
//! switches to exponent notation for very small and large magnitudes), so reading them
//! back gives the same f64; non-finite values are written as `NaN`, `inf`, `-inf`. Column
//! names containing `,`, `"` or a line break are quoted (RFC 4180).

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

/// A numeric table with named columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The header: one name per column.
    pub columns: Vec<String>,
    /// Row-major values; every row has `columns.len()` entries.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table with these columns.
    #[must_use]
    pub fn new(columns: Vec<String>) -> Self {
        Table { columns, rows: Vec::new() }
    }

    /// Appends a row (its length must match the columns; checked when writing).
    pub fn push(&mut self, row: Vec<f64>) {
        self.rows.push(row);
    }

    /// Writes the table as CSV: the header, then each row with `{:?}` formatting (the csv
    /// crate's own f64 serializer formats with `ryu`, whose text differs from `{:?}`).
    ///
    /// # Errors
    /// The writer's I/O error, or [`io::ErrorKind::InvalidInput`] for a row whose length
    /// differs from the header's.
    pub fn write_to(&self, w: impl Write) -> io::Result<()> {
        let mut out = csv::WriterBuilder::new().from_writer(w);
        out.write_record(&self.columns)?;
        let mut record = csv::ByteRecord::with_capacity(32 * self.columns.len(), self.columns.len());
        let mut cell = String::new();
        for (i, row) in self.rows.iter().enumerate() {
            // Checked here rather than by csv's own length check: its error names no row.
            if row.len() != self.columns.len() {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!("row {i} has {} values for {} columns", row.len(), self.columns.len()),
                ));
            }
            record.clear();
            for v in row {
                cell.clear();
                write!(cell, "{v:?}").expect("formatting into a String cannot fail");
                record.push_field(cell.as_bytes());
            }
            out.write_byte_record(&record)?;
        }
        out.flush()
    }

    /// Writes the table to a file (created or truncated).
    ///
    /// # Errors
    /// As [`Table::write_to`], and the error of creating the file.
    pub fn write_file(&self, path: impl AsRef<Path>) -> io::Result<()> {
        self.write_to(std::fs::File::create(path)?)
    }
}

/// A CSV file as text: the header's column names and the data rows, each with its 1-based
/// line number in the file (for messages of the form `file:line`).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvText {
    /// The header's cells, trimmed.
    pub columns: Vec<String>,
    /// `(line, cells)`; every row has `columns.len()` cells.
    pub rows: Vec<(usize, Vec<String>)>,
}

/// Errors of [`read_csv_file`] / [`parse_csv`]; `path` is the file as given.
#[derive(Debug, thiserror::Error)]
pub enum CsvReadError {
    /// The file cannot be read (`reason`: the OS error as text, so that the message
    /// carries it once whether or not a caller prints error sources).
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The file as given.
        path: String,
        /// The error as text.
        reason: String,
    },
    /// No header line: the file is empty or blank.
    #[error("{path}: empty file (no header line)")]
    Empty {
        /// The file as given.
        path: String,
    },
    /// A row with a different number of fields than the header.
    #[error("{path}:{line}: {found} fields, but the header has {expected} columns")]
    Ragged {
        /// The file as given.
        path: String,
        /// 1-based line of the row.
        line: usize,
        /// Fields in the row.
        found: usize,
        /// Columns of the header.
        expected: usize,
    },
    /// A quoted field not closed on its line (a table has one record per line).
    #[error("{path}:{line}: unterminated quoted field")]
    Quote {
        /// The file as given.
        path: String,
        /// 1-based line where the field opens.
        line: usize,
    },
}

/// Reads a CSV file (see [`parse_csv`]).
///
/// # Errors
/// [`CsvReadError`].
pub fn read_csv_file(path: &Path) -> Result<CsvText, CsvReadError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CsvReadError::Io { path: shown.clone(), reason: e.to_string() })?;
    parse_csv(&text, &shown)
}

/// Parses CSV text: the first non-blank line is the header; blank lines are skipped; fields
/// are split at `,`, a field in double quotes (from its first character on) may contain `,`
/// and `""` (RFC 4180, without line breaks inside fields); cells are trimmed. `path` only names the source in errors.
///
/// # Errors
/// [`CsvReadError::Empty`], [`CsvReadError::Ragged`], [`CsvReadError::Quote`].
pub fn parse_csv(text: &str, path: &str) -> Result<CsvText, CsvReadError> {
    // A UTF-8 byte order mark (spreadsheet exports write one) is no part of the first cell.
    let text = text.strip_prefix('\u{FEFF}').unwrap_or(text);
    // Untrimmed, so that a line break inside a field stays visible (see `cells`).
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::None)
        .from_reader(text.as_bytes());
    let mut header: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut lines = LineCounter::default();
    loop {
        match reader.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            // Input from a &str has no I/O or UTF-8 error; anything else is reported as is.
            Err(e) => return Err(CsvReadError::Io { path: path.to_owned(), reason: e.to_string() }),
        }
        let line = lines.line_at(text, record.position().map_or(0, |p| usize::try_from(p.byte()).unwrap_or(usize::MAX)));
        let Some(cells) = cells(&record) else {
            return Err(CsvReadError::Quote { path: path.to_owned(), line });
        };
        // csv skips empty lines itself but reads a line of spaces as one empty field.
        if cells.len() == 1 && cells[0].is_empty() {
            continue;
        }
        match &header {
            None => header = Some(cells),
            Some(columns) if cells.len() != columns.len() => {
                return Err(CsvReadError::Ragged {
                    path: path.to_owned(),
                    line,
                    found: cells.len(),
                    expected: columns.len(),
                });
            }
            Some(_) => rows.push((line, cells)),
        }
    }
    let Some(columns) = header else {
        return Err(CsvReadError::Empty { path: path.to_owned() });
    };
    Ok(CsvText { columns, rows })
}

/// 1-based line numbers of records from csv's byte offsets, by hand: csv's own
/// `Position::line` misses the empty lines before a file's first record and after CRLF
/// line ends. The offset csv gives is the end of the record before, so the record itself
/// starts after the line ends that follow it.
#[derive(Debug, Default)]
struct LineCounter {
    /// A byte offset already counted, and the number of `\n` before it.
    offset: usize,
    newlines: usize,
}

impl LineCounter {
    /// The line of the record whose position csv gives as `byte` (offsets must not
    /// decrease from call to call).
    fn line_at(&mut self, text: &str, byte: usize) -> usize {
        let bytes = text.as_bytes();
        let mut start = byte.min(bytes.len());
        while start < bytes.len() && matches!(bytes[start], b'\r' | b'\n') {
            start += 1;
        }
        let from = self.offset.min(start);
        self.newlines += bytes[from..start].iter().filter(|&&b| b == b'\n').count();
        self.offset = start;
        self.newlines + 1
    }
}

/// The trimmed cells of one record; `None` when a field holds a line break: csv accepts
/// quoted fields across lines (RFC 4180) and reads an unterminated quote to the end of the
/// file, where a table has one record per line.
fn cells(record: &csv::StringRecord) -> Option<Vec<String>> {
    record.iter().map(|f| (!f.contains(['\n', '\r'])).then(|| f.trim().to_owned())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_round_trips() {
        let mut t = Table::new(vec!["t".into(), "y,1".into()]);
        t.push(vec![0.0, 0.1]);
        t.push(vec![1.0 / 3.0, f64::NAN]);
        t.push(vec![1e-7, f64::NEG_INFINITY]);
        t.push(vec![1e16, -2.5e300]);
        let mut out = Vec::new();
        t.write_to(&mut out).unwrap();
        let s = String::from_utf8(out).unwrap();
        assert_eq!(s, "t,\"y,1\"\n0.0,0.1\n0.3333333333333333,NaN\n1e-7,-inf\n1e16,-2.5e300\n");
        let back: f64 = s.lines().nth(2).unwrap().split(',').next().unwrap().parse().unwrap();
        assert_eq!(back, 1.0 / 3.0);
    }

    #[test]
    fn reads_back_what_it_writes_with_line_numbers() {
        let mut t = Table::new(vec!["t".into(), "y,1".into(), "mu[\"a\"]".into()]);
        t.push(vec![0.0, 0.5, -1.0]);
        t.push(vec![1.0, 2.5, 3.0]);
        let mut out = Vec::new();
        t.write_to(&mut out).unwrap();
        // An empty line and a blank one between the rows: skipped, but the line numbers
        // still count them.
        let text = String::from_utf8(out).unwrap().replace("-1.0\n", "-1.0\n\n  \n");
        let back = parse_csv(&text, "x.csv").unwrap();
        assert_eq!(back.columns, vec!["t", "y,1", "mu[\"a\"]"]);
        assert_eq!(
            back.rows,
            vec![(2, vec!["0.0".into(), "0.5".into(), "-1.0".into()]), (5, vec!["1.0".into(), "2.5".into(), "3.0".into()])]
        );
    }

    #[test]
    fn a_byte_order_mark_is_not_part_of_the_first_column() {
        let back = parse_csv("\u{FEFF}t,x\n0,1\n", "bom.csv").unwrap();
        assert_eq!(back.columns, vec!["t", "x"]);
        assert_eq!(back.rows, vec![(2, vec!["0".into(), "1".into()])]);
    }

    #[test]
    fn reads_trimmed_cells_and_crlf_lines() {
        let back = parse_csv("\n a ,\"b \"\"q\"\"\" \r\n1, 2\r\n", "f.csv").unwrap();
        assert_eq!(back.columns, vec!["a", "b \"q\""]);
        assert_eq!(back.rows, vec![(3, vec!["1".into(), "2".into()])]);
        let crlf = parse_csv("a,b\r\n\r\n1,2\r\n", "f.csv").unwrap();
        assert_eq!(crlf.rows, vec![(3, vec!["1".into(), "2".into()])]);
        assert_eq!(parse_csv("\n\na,b\n1,2\n3\n", "f.csv").unwrap_err().to_string(), "f.csv:5: 1 fields, but the header has 2 columns");
    }

    #[test]
    fn read_errors_name_the_line() {
        let e = parse_csv("a,b\n1,2\n3\n", "f.csv").unwrap_err().to_string();
        assert_eq!(e, "f.csv:3: 1 fields, but the header has 2 columns");
        assert_eq!(parse_csv("\n\n", "f.csv").unwrap_err().to_string(), "f.csv: empty file (no header line)");
        assert_eq!(parse_csv("", "f.csv").unwrap_err().to_string(), "f.csv: empty file (no header line)");
        assert_eq!(parse_csv("a\n\"1\n", "f.csv").unwrap_err().to_string(), "f.csv:2: unterminated quoted field");
        assert_eq!(parse_csv("a,b\n1,\"2\n3,4\n", "f.csv").unwrap_err().to_string(), "f.csv:2: unterminated quoted field");
    }

    #[test]
    fn rejects_ragged_rows() {
        let mut t = Table::new(vec!["a".into()]);
        t.push(vec![1.0, 2.0]);
        let e = t.write_to(Vec::new()).unwrap_err();
        assert_eq!(e.to_string(), "row 0 has 2 values for 1 columns");
    }
}
