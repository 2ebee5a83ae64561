//! A minimal CSV writer for numeric tables (header row, then one row per point), and a
//! reader of such files ([`read_csv_file`]: header and text cells with their line numbers).
//!
//! Numbers are written with Rust's shortest round-trip formatting (`{:?}` for f64, which
//! switches to exponent notation for very small and large magnitudes), so
//! reading them back gives the same f64; non-finite values are written as `NaN`, `inf`,
//! `-inf`. Column names containing `,` or `"` are quoted (RFC 4180).

use std::io::{self, Write};
use std::path::Path;

/// A numeric table with named columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names, the header row.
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

    /// Writes the table as CSV.
    pub fn write_to(&self, mut w: impl Write) -> io::Result<()> {
        let header: Vec<String> = self.columns.iter().map(|c| quote(c)).collect();
        writeln!(w, "{}", header.join(","))?;
        for (i, row) in self.rows.iter().enumerate() {
            if row.len() != self.columns.len() {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!("row {i} has {} values for {} columns", row.len(), self.columns.len()),
                ));
            }
            let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
            writeln!(w, "{}", cells.join(","))?;
        }
        Ok(())
    }

    /// Writes the table to a file.
    pub fn write_file(&self, path: impl AsRef<Path>) -> io::Result<()> {
        let f = std::fs::File::create(path)?;
        let mut w = io::BufWriter::new(f);
        self.write_to(&mut w)?;
        w.flush()
    }
}

/// A CSV file as text: the header's column names and the data rows, each with its 1-based
/// line number in the file (for messages of the form `file:line`).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvText {
    /// Column names from the header line, unquoted.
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
        /// The OS error, as text.
        reason: String,
    },
    /// The file has no non-blank line, so no header.
    #[error("{path}: empty file (no header line)")]
    Empty {
        /// The file as given.
        path: String,
    },
    /// A data row has a different number of fields than the header.
    #[error("{path}:{line}: {found} fields, but the header has {expected} columns")]
    Ragged {
        /// The file as given.
        path: String,
        /// 1-based line number of the row.
        line: usize,
        /// Fields in that row.
        found: usize,
        /// Columns of the header.
        expected: usize,
    },
    /// A quoted field is not closed before the end of its line.
    #[error("{path}:{line}: unterminated quoted field")]
    Quote {
        /// The file as given.
        path: String,
        /// 1-based line number of the field.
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

/// Parses CSV text: the first non-empty line is the header; empty lines are skipped; fields
/// are split at `,`, a field in double quotes may contain `,` and `""` (RFC 4180, without
/// line breaks inside fields); cells are trimmed. `path` only names the source in errors.
///
/// # Errors
/// [`CsvReadError::Empty`], [`CsvReadError::Ragged`], [`CsvReadError::Quote`].
pub fn parse_csv(text: &str, path: &str) -> Result<CsvText, CsvReadError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| !l.trim().is_empty());
    let Some((hline, header)) = lines.next() else {
        return Err(CsvReadError::Empty { path: path.to_owned() });
    };
    let split = |line: usize, l: &str| split_fields(l).ok_or_else(|| CsvReadError::Quote { path: path.to_owned(), line });
    let columns = split(hline, header)?;
    let mut rows = Vec::new();
    for (line, l) in lines {
        let cells = split(line, l)?;
        if cells.len() != columns.len() {
            return Err(CsvReadError::Ragged {
                path: path.to_owned(),
                line,
                found: cells.len(),
                expected: columns.len(),
            });
        }
        rows.push((line, cells));
    }
    Ok(CsvText { columns, rows })
}

/// The fields of one CSV line (trimmed, quotes removed); `None` for an unterminated quote.
fn split_fields(line: &str) -> Option<Vec<String>> {
    let mut fields = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(ch) = chars.next() {
        match (quoted, ch) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            (true, '"') => quoted = false,
            (false, '"') if cur.trim().is_empty() => {
                cur.clear();
                quoted = true;
            }
            (false, ',') => fields.push(std::mem::take(&mut cur).trim().to_owned()),
            _ => cur.push(ch),
        }
    }
    if quoted {
        return None;
    }
    fields.push(cur.trim().to_owned());
    Some(fields)
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_round_trips() {
        let mut t = Table::new(vec!["t".into(), "y,1".into()]);
        t.push(vec![0.0, 0.1]);
        t.push(vec![1.0 / 3.0, f64::NAN]);
        let mut out = Vec::new();
        t.write_to(&mut out).unwrap();
        let s = String::from_utf8(out).unwrap();
        assert_eq!(s, "t,\"y,1\"\n0.0,0.1\n0.3333333333333333,NaN\n");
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
        // An empty line between the rows: skipped, but the line numbers still count it.
        let text = String::from_utf8(out).unwrap().replace("-1.0\n", "-1.0\n\n");
        let back = parse_csv(&text, "x.csv").unwrap();
        assert_eq!(back.columns, vec!["t", "y,1", "mu[\"a\"]"]);
        assert_eq!(back.rows, vec![(2, vec!["0.0".into(), "0.5".into(), "-1.0".into()]), (4, vec!["1.0".into(), "2.5".into(), "3.0".into()])]);
    }

    #[test]
    fn read_errors_name_the_line() {
        let e = parse_csv("a,b\n1,2\n3\n", "f.csv").unwrap_err().to_string();
        assert_eq!(e, "f.csv:3: 1 fields, but the header has 2 columns");
        assert_eq!(parse_csv("\n\n", "f.csv").unwrap_err().to_string(), "f.csv: empty file (no header line)");
        assert!(parse_csv("a\n\"1\n", "f.csv").unwrap_err().to_string().starts_with("f.csv:2: unterminated"));
    }

    #[test]
    fn rejects_ragged_rows() {
        let mut t = Table::new(vec!["a".into()]);
        t.push(vec![1.0, 2.0]);
        assert!(t.write_to(Vec::new()).is_err());
    }
}
