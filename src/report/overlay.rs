//! Overlays of several solutions in one figure (`pontryagin plot`): numeric CSV tables with
//! a time column (the `solution.csv` of `pontryagin solve`, the tables of
//! examples/robots_direct.rs with a column naming the solution of each row), columns picked
//! into a grid of panels, optionally scaled (rad/s -> deg/s), every solution in its own
//! colour in every panel, bounds dashed.
//!
//! The steps are separate so that each can be checked: [`read_series`] (files -> validated
//! [`Series`]), [`build_figure`] (series + [`OverlaySpec`] -> the scaled curves of a
//! [`Figure`]), `write_overlay` (both, then the SVG).

use std::collections::BTreeMap;
#[cfg(feature = "plot")]
use std::path::Path;
use std::path::PathBuf;

use super::csv::{read_csv_file, CsvReadError, CsvText};
#[cfg(feature = "plot")]
use super::plot::write_figure;
use super::plot::{Curve, CurveRole, Figure, Panel, PlotError};

/// Degrees per radian, the factor the scale keyword `deg` stands for.
pub const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// One input file and the name of its solution in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct OverlayInput {
    /// The CSV file.
    pub path: PathBuf,
    /// Its legend name (prefixed to the split values when the file holds several series).
    pub label: String,
}

/// A column's values are multiplied by `factor` and shown in `unit`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scale {
    /// Finite, non-zero multiplier, e.g. [`DEG_PER_RAD`].
    pub factor: f64,
    /// Unit of the scaled values, shown in the axis caption; `None` keeps the column name.
    pub unit: Option<String>,
}

/// Bounds of a column, in the plotted (scaled) units; drawn as dashed horizontal lines.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Bound {
    /// Lower bound, if any.
    pub lower: Option<f64>,
    /// Upper bound, if any.
    pub upper: Option<f64>,
}

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct OverlaySpec {
    /// The abscissa column (`t`); must be non-decreasing within each series (a multipoint
    /// solution repeats the time of an interface).
    pub x: String,
    /// A column of text naming the solution of each row: the rows of a file are split into
    /// one series per distinct value (in order of first appearance); a file without this
    /// column is one series, but at least one file must have it.
    pub split: Option<String>,
    /// Rows of the figure, each a list of columns, one panel per column. Empty: one row per
    /// column common to all series (except `x` and `split`).
    pub panels: Vec<Vec<String>>,
    /// Scales by column name (the abscissa too).
    pub scales: BTreeMap<String, Scale>,
    /// Bounds by column name.
    pub bounds: BTreeMap<String, Bound>,
    /// Figure title (empty: the series labels).
    pub title: String,
}

impl Default for OverlaySpec {
    fn default() -> Self {
        OverlaySpec {
            x: "t".into(),
            split: None,
            panels: Vec::new(),
            scales: BTreeMap::new(),
            bounds: BTreeMap::new(),
            title: String::new(),
        }
    }
}

/// One solution: the values of its columns, each as long as `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Name in the legend.
    pub label: String,
    /// The file it came from.
    pub source: String,
    /// The abscissa column's values (`OverlaySpec::x`), non-decreasing.
    pub x: Vec<f64>,
    /// Column names and values (the selected columns, or every numeric one).
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Series {
    /// The values of column `name`.
    #[must_use]
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice())
    }
}

/// What `write_overlay` drew.
#[derive(Debug, Clone, PartialEq)]
pub struct OverlaySummary {
    /// Panels per row.
    pub rows: Vec<Vec<String>>,
    /// Series labels and their number of points.
    pub series: Vec<(String, usize)>,
}

/// Errors of the overlay: every one names the file (and line and column where there is one).
#[derive(Debug, thiserror::Error)]
pub enum OverlayError {
    /// An input file cannot be read or is not a well-formed CSV table.
    #[error(transparent)]
    Csv(#[from] CsvReadError),
    /// The list of input files is empty.
    #[error("nothing to plot: no input file")]
    NoInput,
    /// A requested column (abscissa, split, panel) is not in a file.
    #[error("{path}: no column `{column}` (the file has: {available})")]
    MissingColumn {
        /// The file as given.
        path: String,
        /// The column asked for.
        column: String,
        /// The file's columns, comma separated.
        available: String,
    },
    /// A cell of a plotted column does not parse as a number.
    #[error("{path}:{line}: column `{column}`: `{cell}` is not a number{hint}")]
    NotNumber {
        /// The file as given.
        path: String,
        /// 1-based line number in the file.
        line: usize,
        /// The column name.
        column: String,
        /// The cell's text.
        cell: String,
        /// A suggestion appended to the message (`--split` when none was given), or empty.
        hint: String,
    },
    /// A cell is NaN or infinite.
    #[error("{path}:{line}: column `{column}` is {cell} (only finite values can be drawn)")]
    NotFinite {
        /// The file as given.
        path: String,
        /// 1-based line number in the file.
        line: usize,
        /// The column name.
        column: String,
        /// The cell's text.
        cell: String,
    },
    /// The abscissa decreases within a series.
    #[error("{path}:{line}: `{column}` decreases ({value} after {previous}); the rows must be in time order")]
    Decreasing {
        /// The file as given.
        path: String,
        /// 1-based line number in the file.
        line: usize,
        /// The abscissa column.
        column: String,
        /// The value on this line.
        value: f64,
        /// The value on the series' previous row.
        previous: f64,
    },
    /// A series has fewer than 2 rows.
    #[error("{path}: series `{label}` has {rows} row(s); at least 2 are needed to draw a line")]
    TooFewRows {
        /// The file as given.
        path: String,
        /// The series' legend name.
        label: String,
        /// Its number of rows.
        rows: usize,
    },
    /// No panels were given and the series share no column besides the abscissa.
    #[error("the inputs have no column in common besides `{x}` (columns: {columns})")]
    NoCommonColumn {
        /// The abscissa column.
        x: String,
        /// The columns of the inputs, listed.
        columns: String,
    },
    /// A `--scale` or `--bounds` entry names a column that no panel plots.
    #[error("--{option} names column `{column}`, which is not plotted (plotted: {plotted})")]
    UnusedName {
        /// `"scale"` or `"bounds"`.
        option: &'static str,
        /// The column named.
        column: String,
        /// The plotted columns, comma separated.
        plotted: String,
    },
    /// A row of `OverlaySpec::panels` is empty.
    #[error("--panels: empty list of columns")]
    EmptyPanel,
    /// The figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Parses `NAMES=FACTOR[:UNIT]` (`--scale`): `NAMES` comma separated, `FACTOR` a finite
/// non-zero number or `deg` ([`DEG_PER_RAD`]), e.g. `w1,w2,w3=deg:deg/s` or `u1=8000:N m`.
///
/// # Errors
/// A message naming the argument.
pub fn parse_scale(arg: &str) -> Result<Vec<(String, Scale)>, String> {
    let (names, rest) = split_names(arg, "NAMES=FACTOR[:UNIT]")?;
    let (factor, unit) = match rest.split_once(':') {
        Some((f, u)) => (f.trim(), Some(u.trim().to_owned()).filter(|u| !u.is_empty())),
        None => (rest.trim(), None),
    };
    let factor = if factor == "deg" {
        DEG_PER_RAD
    } else {
        factor
            .parse::<f64>()
            .ok()
            .filter(|f| f.is_finite() && *f != 0.0)
            .ok_or_else(|| format!("`{arg}`: the factor `{factor}` is not a finite non-zero number or `deg`"))?
    };
    Ok(names.into_iter().map(|n| (n, Scale { factor, unit: unit.clone() })).collect())
}

/// Parses `NAMES=LO:HI` (`--bounds`): `NAMES` comma separated, either side may be empty
/// (`w2=:3` is an upper bound only), values in the plotted units, `LO < HI`.
///
/// # Errors
/// A message naming the argument.
pub fn parse_bound(arg: &str) -> Result<Vec<(String, Bound)>, String> {
    let (names, rest) = split_names(arg, "NAMES=LO:HI")?;
    let Some((lo, hi)) = rest.split_once(':') else {
        return Err(format!("`{arg}`: expected NAMES=LO:HI (e.g. w1=-100:100, or w2=:3 for an upper bound only)"));
    };
    let value = |s: &str| -> Result<Option<f64>, String> {
        let s = s.trim();
        if s.is_empty() {
            return Ok(None);
        }
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .map(Some)
            .ok_or_else(|| format!("`{arg}`: `{s}` is not a finite number"))
    };
    let bound = Bound { lower: value(lo)?, upper: value(hi)? };
    match (bound.lower, bound.upper) {
        (None, None) => return Err(format!("`{arg}`: neither a lower nor an upper bound")),
        (Some(l), Some(h)) if l >= h => return Err(format!("`{arg}`: the lower bound {l} is not below the upper {h}")),
        _ => {}
    }
    Ok(names.into_iter().map(|n| (n, bound)).collect())
}

/// `a,b=rest` -> (["a", "b"], "rest").
fn split_names<'a>(arg: &'a str, form: &str) -> Result<(Vec<String>, &'a str), String> {
    let Some((names, rest)) = arg.split_once('=') else {
        return Err(format!("`{arg}`: expected {form}"));
    };
    let names: Vec<String> = names.split(',').map(|n| n.trim().to_owned()).collect();
    if names.iter().any(String::is_empty) {
        return Err(format!("`{arg}`: empty column name before `=` (expected {form})"));
    }
    Ok((names, rest))
}

/// Reads every input into series (one per file, or one per value of the `split` column),
/// keeping the columns that `spec.panels` names (all of them, for the default layout).
///
/// Checks, each error naming `file:line` and the column: every needed column exists (the
/// `split` column in at least one file), every
/// cell of a needed column is a finite number, `x` never decreases within a series, and a
/// series has at least two rows.
///
/// # Errors
/// [`OverlayError`].
pub fn read_series(inputs: &[OverlayInput], spec: &OverlaySpec) -> Result<Vec<Series>, OverlayError> {
    if inputs.is_empty() {
        return Err(OverlayError::NoInput);
    }
    let mut out = Vec::new();
    let mut split_found = false;
    for input in inputs {
        let path = input.path.display().to_string();
        let csv = read_csv_file(&input.path)?;
        split_found |= spec.split.as_ref().is_some_and(|name| csv.columns.contains(name));
        out.extend(series_of_file(&csv, &path, input, spec, inputs.len() > 1)?);
    }
    if let (Some(name), false) = (&spec.split, split_found) {
        let first = &inputs[0];
        let csv = read_csv_file(&first.path)?;
        return Err(OverlayError::MissingColumn {
            path: first.path.display().to_string(),
            column: name.clone(),
            available: csv.columns.join(", "),
        });
    }
    Ok(out)
}

/// The series of one file (see [`read_series`]).
fn series_of_file(
    csv: &CsvText,
    path: &str,
    input: &OverlayInput,
    spec: &OverlaySpec,
    several_files: bool,
) -> Result<Vec<Series>, OverlayError> {
    let index = |name: &str| {
        csv.columns.iter().position(|c| c == name).ok_or_else(|| OverlayError::MissingColumn {
            path: path.to_owned(),
            column: name.to_owned(),
            available: csv.columns.join(", "),
        })
    };
    let xi = index(&spec.x)?;
    // A file without the split column is one series (e.g. an indirect solution.csv beside
    // a direct table of two solutions); read_series checks that some file has it.
    let si = spec.split.as_deref().and_then(|name| csv.columns.iter().position(|c| c == name));
    let wanted: Vec<usize> = if spec.panels.is_empty() {
        (0..csv.columns.len()).filter(|&i| i != xi && Some(i) != si).collect()
    } else {
        let mut w: Vec<usize> = Vec::new();
        for name in spec.panels.iter().flatten() {
            let i = index(name)?;
            if !w.contains(&i) {
                w.push(i);
            }
        }
        w
    };
    let hint = if spec.split.is_none() {
        " (a column of solution names? pass --split COLUMN)"
    } else {
        ""
    };
    let number = |line: usize, col: usize, cell: &str| -> Result<f64, OverlayError> {
        let column = csv.columns[col].clone();
        let v: f64 = cell.parse().map_err(|_| OverlayError::NotNumber {
            path: path.to_owned(),
            line,
            column: column.clone(),
            cell: cell.to_owned(),
            hint: hint.to_owned(),
        })?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(OverlayError::NotFinite { path: path.to_owned(), line, column, cell: cell.to_owned() })
        }
    };
    // (value of the split column, series).
    let mut groups: Vec<(String, Series)> = Vec::new();
    for (line, cells) in &csv.rows {
        let name = si.map_or_else(String::new, |i| cells[i].clone());
        let x = number(*line, xi, &cells[xi])?;
        let k = match groups.iter().position(|g| g.0 == name) {
            Some(k) => k,
            None => {
                let label = match (si.is_some(), several_files) {
                    (false, _) => input.label.clone(),
                    (true, false) => name.clone(),
                    (true, true) => format!("{}: {name}", input.label),
                };
                let columns = wanted.iter().map(|&i| (csv.columns[i].clone(), Vec::new())).collect();
                groups.push((name, Series { label, source: path.to_owned(), x: Vec::new(), columns }));
                groups.len() - 1
            }
        };
        let s = &mut groups[k].1;
        if let Some(&previous) = s.x.last() {
            if x < previous {
                return Err(OverlayError::Decreasing {
                    path: path.to_owned(),
                    line: *line,
                    column: spec.x.clone(),
                    value: x,
                    previous,
                });
            }
        }
        s.x.push(x);
        for (slot, &i) in s.columns.iter_mut().zip(&wanted) {
            slot.1.push(number(*line, i, &cells[i])?);
        }
    }
    if groups.is_empty() {
        return Err(OverlayError::TooFewRows { path: path.to_owned(), label: input.label.clone(), rows: 0 });
    }
    groups
        .into_iter()
        .map(|(_, s)| {
            if s.x.len() < 2 {
                Err(OverlayError::TooFewRows { path: path.to_owned(), label: s.label.clone(), rows: s.x.len() })
            } else {
                Ok(s)
            }
        })
        .collect()
}

/// The rows of panels: `spec.panels`, or one row per column every series has (in the
/// order of the first series).
///
/// # Errors
/// [`OverlayError::NoCommonColumn`], [`OverlayError::EmptyPanel`].
pub(crate) fn panel_rows(series: &[Series], spec: &OverlaySpec) -> Result<Vec<Vec<String>>, OverlayError> {
    if !spec.panels.is_empty() {
        if spec.panels.iter().any(Vec::is_empty) {
            return Err(OverlayError::EmptyPanel);
        }
        return Ok(spec.panels.clone());
    }
    let first = series.first().ok_or(OverlayError::NoInput)?;
    let common: Vec<Vec<String>> = first
        .columns
        .iter()
        .map(|(n, _)| n)
        .filter(|n| series.iter().all(|s| s.column(n).is_some()))
        .map(|n| vec![n.clone()])
        .collect();
    if common.is_empty() {
        let columns: Vec<String> = series.iter().flat_map(|s| s.columns.iter().map(|c| c.0.clone())).collect();
        return Err(OverlayError::NoCommonColumn { x: spec.x.clone(), columns: columns.join(", ") });
    }
    Ok(common)
}

/// `name` or `name [unit]`.
fn with_unit(name: &str, scale: Option<&Scale>) -> String {
    match scale.and_then(|s| s.unit.as_deref()) {
        Some(u) => format!("{name} [{u}]"),
        None => name.to_owned(),
    }
}

/// The figure: one panel per column of each row of `spec.panels` (empty: one row per
/// column every series has, in the order of the first series), in each panel one curve
/// per series (`x * scale(x)`, `column * scale(column)`, colour = the series' index, so a
/// solution has one colour throughout), the column's bounds dashed; the legend names the
/// series.
///
/// # Errors
/// [`OverlayError::UnusedName`] for a scale or bound of a column that is not plotted,
/// [`OverlayError::NoCommonColumn`], [`OverlayError::EmptyPanel`].
pub fn build_figure(series: &[Series], spec: &OverlaySpec) -> Result<Figure, OverlayError> {
    let rows = panel_rows(series, spec)?;
    let plotted: Vec<&String> = rows.iter().flatten().collect();
    let plotted_list = || plotted.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ");
    for name in spec.scales.keys() {
        if name != &spec.x && !plotted.contains(&name) {
            return Err(OverlayError::UnusedName { option: "scale", column: name.clone(), plotted: plotted_list() });
        }
    }
    for name in spec.bounds.keys() {
        if !plotted.contains(&name) {
            return Err(OverlayError::UnusedName { option: "bounds", column: name.clone(), plotted: plotted_list() });
        }
    }
    let factor = |name: &str| spec.scales.get(name).map_or(1.0, |s| s.factor);
    let fx = factor(&spec.x);
    let x_label = with_unit(&spec.x, spec.scales.get(&spec.x));
    let panel = |name: &String| -> Panel {
        let scale = spec.scales.get(name);
        let f = factor(name);
        let curves = series
            .iter()
            .enumerate()
            .filter_map(|(k, s)| {
                let y = s.column(name)?;
                Some(Curve {
                    x: s.x.iter().map(|v| v * fx).collect(),
                    y: y.iter().map(|v| v * f).collect(),
                    label: s.label.clone(),
                    role: CurveRole::Series(k),
                })
            })
            .collect();
        let b = spec.bounds.get(name).copied().unwrap_or_default();
        let bounds = [(b.lower, ">="), (b.upper, "<=")]
            .into_iter()
            .filter_map(|(v, rel)| v.map(|v| (v, format!("{name} {rel} {v}"))))
            .collect();
        Panel {
            title: with_unit(name, scale),
            x_label: x_label.clone(),
            y_label: scale.and_then(|s| s.unit.clone()).unwrap_or_else(|| name.clone()),
            curves,
            bounds,
        }
    };
    let title = if spec.title.is_empty() {
        series.iter().map(|s| s.label.as_str()).collect::<Vec<_>>().join(" vs ")
    } else {
        spec.title.clone()
    };
    Ok(Figure {
        title,
        rows: rows.iter().map(|r| r.iter().map(panel).collect()).collect(),
        legend: series.iter().map(|s| s.label.clone()).collect(),
    })
}

#[cfg(feature = "plot")]
/// Reads the inputs, builds the figure and writes it as SVG to `path`.
///
/// # Errors
/// [`OverlayError`].
pub fn write_overlay(path: &Path, inputs: &[OverlayInput], spec: &OverlaySpec) -> Result<OverlaySummary, OverlayError> {
    let series = read_series(inputs, spec)?;
    let figure = build_figure(&series, spec)?;
    write_figure(path, &figure)?;
    Ok(OverlaySummary {
        rows: panel_rows(&series, spec)?,
        series: series.iter().map(|s| (s.label.clone(), s.x.len())).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_and_bound_arguments() {
        let s = parse_scale("w1,w2=deg:deg/s").unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].0, "w2");
        assert_eq!(s[0].1, Scale { factor: DEG_PER_RAD, unit: Some("deg/s".into()) });
        assert_eq!(parse_scale("u1=8000").unwrap()[0].1, Scale { factor: 8000.0, unit: None });
        assert!(parse_scale("u1=0:N").unwrap_err().contains("not a finite non-zero number"));
        assert!(parse_scale("u1").unwrap_err().contains("expected NAMES=FACTOR"));
        assert!(parse_scale(",u1=2").unwrap_err().contains("empty column name"));
        assert_eq!(parse_bound("w2=:3").unwrap()[0].1, Bound { lower: None, upper: Some(3.0) });
        assert_eq!(parse_bound("a,b=-1:1").unwrap()[1], ("b".into(), Bound { lower: Some(-1.0), upper: Some(1.0) }));
        assert!(parse_bound("a=2:1").unwrap_err().contains("not below"));
        assert!(parse_bound("a=:").unwrap_err().contains("neither"));
        assert!(parse_bound("a=3").unwrap_err().contains("expected NAMES=LO:HI"));
        assert!(parse_bound("a=x:1").unwrap_err().contains("`x` is not a finite number"));
    }
}
