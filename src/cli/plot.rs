//! `pontryagin plot FILE... [--labels A,B] [--panels COLS]... [--scale NAMES=F[:UNIT]]...
//! [--bounds NAMES=LO:HI]... [--split COLUMN] [--x NAME] [--title T] [--out FILE.svg]`:
//! several solutions (CSV tables with a time column) overlaid in one grid of SVG panels,
//! each `--panels` a row with one panel per column (see `pontryagin::report::overlay`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use super::stream::outln;

use pontryagin::report::overlay::{parse_bound, parse_scale, write_overlay, OverlayInput, OverlaySpec};

/// Output file when `--out` is not given.
pub const DEFAULT_OUT: &str = "out/plot.svg";

/// Options of `pontryagin plot` (as given on the command line).
#[derive(Debug, Clone)]
pub struct PlotOptions {
    pub files: Vec<PathBuf>,
    pub labels: Vec<String>,
    /// Each entry one row of panels: comma-separated column names.
    pub panels: Vec<String>,
    pub x: String,
    pub split: Option<String>,
    pub scales: Vec<String>,
    pub bounds: Vec<String>,
    pub title: Option<String>,
    pub out: Option<PathBuf>,
    pub quiet: bool,
    /// Also a PNG of each figure (`--png`).
    pub png: bool,
}

/// The legend names: `labels` if given (one per file), else each file's stem, or its
/// folder's name where two files have the same stem (`out/abb/solution.csv` -> `abb`), or
/// the whole path where that is still ambiguous.
fn labels(files: &[PathBuf], labels: &[String]) -> Result<Vec<String>> {
    if !labels.is_empty() {
        if labels.len() != files.len() {
            anyhow::bail!("--labels: {} label(s) for {} file(s)", labels.len(), files.len());
        }
        return Ok(labels.to_vec());
    }
    let stem = |p: &Path| p.file_stem().map_or_else(|| p.display().to_string(), |s| s.to_string_lossy().into_owned());
    let folder = |p: &Path| {
        p.parent()
            .and_then(Path::file_name)
            .map_or_else(|| p.display().to_string(), |s| s.to_string_lossy().into_owned())
    };
    let unique = |names: &[String]| names.iter().enumerate().all(|(i, n)| !names[..i].contains(n));
    let stems: Vec<String> = files.iter().map(|p| stem(p)).collect();
    if unique(&stems) {
        return Ok(stems);
    }
    let folders: Vec<String> = files.iter().map(|p| folder(p)).collect();
    if unique(&folders) {
        return Ok(folders);
    }
    Ok(files.iter().map(|p| p.display().to_string()).collect())
}

/// `--out` with `.svg` appended when it has another or no extension.
fn out_path(out: Option<&Path>) -> PathBuf {
    let p = out.map_or_else(|| PathBuf::from(DEFAULT_OUT), Path::to_path_buf);
    // A folder (existing, or written with a trailing `/`) gets the default file name in it.
    let is_dir = p.is_dir() || p.as_os_str().to_string_lossy().ends_with(std::path::MAIN_SEPARATOR);
    if is_dir {
        return p.join(Path::new(DEFAULT_OUT).file_name().unwrap_or_default());
    }
    if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg")) {
        p
    } else {
        let mut s = p.into_os_string();
        s.push(".svg");
        PathBuf::from(s)
    }
}

/// The overlay specification from the options.
fn spec(opts: &PlotOptions) -> Result<OverlaySpec> {
    let mut scales = BTreeMap::new();
    for arg in &opts.scales {
        for (name, s) in parse_scale(arg).map_err(|e| anyhow::anyhow!("--scale {e}"))? {
            if scales.insert(name.clone(), s).is_some() {
                anyhow::bail!("--scale: column `{name}` is scaled twice");
            }
        }
    }
    let mut bounds = BTreeMap::new();
    for arg in &opts.bounds {
        for (name, b) in parse_bound(arg).map_err(|e| anyhow::anyhow!("--bounds {e}"))? {
            if bounds.insert(name.clone(), b).is_some() {
                anyhow::bail!("--bounds: column `{name}` has bounds twice");
            }
        }
    }
    let mut panels = Vec::new();
    for row in &opts.panels {
        let cols: Vec<String> = row.split(',').map(|c| c.trim().to_owned()).collect();
        if cols.iter().any(String::is_empty) {
            anyhow::bail!("--panels `{row}`: empty column name (expected e.g. --panels q1,q2,q3)");
        }
        panels.push(cols);
    }
    Ok(OverlaySpec {
        x: opts.x.clone(),
        split: opts.split.clone(),
        panels,
        scales,
        bounds,
        title: opts.title.clone().unwrap_or_default(),
    })
}

/// Reads the files, writes the SVG, prints what it drew.
pub fn run(opts: &PlotOptions) -> Result<ExitCode> {
    let spec = spec(opts)?;
    let names = labels(&opts.files, &opts.labels)?;
    let inputs: Vec<OverlayInput> =
        opts.files.iter().zip(names).map(|(path, label)| OverlayInput { path: path.clone(), label }).collect();
    let out = out_path(opts.out.as_deref());
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    // Drawn next to its place and renamed in: a reader never sees a half-written figure.
    let name = out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let staged = out.with_file_name(format!(".{name}.tmp-{}.svg", std::process::id()));
    let summary = match write_overlay(&staged, &inputs, &spec) {
        Ok(s) => s,
        Err(e) => {
            let _ = std::fs::remove_file(&staged);
            return Err(e.into());
        }
    };
    if opts.png {
        let (staged_png, png) = (staged.with_extension("png"), out.with_extension("png"));
        if let Err(e) = pontryagin::report::png::svg_to_png(&staged, &staged_png) {
            let _ = std::fs::remove_file(&staged);
            return Err(e.into());
        }
        std::fs::rename(&staged_png, &png).with_context(|| format!("cannot write {}", png.display()))?;
    }
    std::fs::rename(&staged, &out).with_context(|| format!("cannot write {}", out.display()))?;
    if !opts.quiet {
        let panels: usize = summary.rows.iter().map(Vec::len).sum();
        let series: Vec<String> = summary.series.iter().map(|(l, n)| format!("{l} ({n} points)")).collect();
        let png = if opts.png { format!(" and {}", out.with_extension("png").display()) } else { String::new() };
        outln!("wrote {}{png}: {panels} panels in {} rows; {}", out.display(), summary.rows.len(), series.join(", "))?;
    }
    Ok(ExitCode::SUCCESS)
}
