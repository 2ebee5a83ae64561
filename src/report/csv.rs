//! A minimal CSV writer for numeric tables (header row, then one row per point).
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
    fn rejects_ragged_rows() {
        let mut t = Table::new(vec!["a".into()]);
        t.push(vec![1.0, 2.0]);
        assert!(t.write_to(Vec::new()).is_err());
    }
}
