//! SVG plots of trajectories, in the style of the paper's figures: the final solution in a
//! strong colour, the intermediate homotopy solutions in light grey behind it, and
//! constraint bounds as dashed lines. `write_panels` stacks panels in one column;
//! `write_figure` lays them out in a grid under one legend (overlays of several
//! solutions, `pontryagin plot`).
//!
//! Plots are drawn with `plotters`' SVG backend (no font files needed: the SVG names a
//! generic font family and the viewer renders the text).

#[cfg(feature = "plot")]
use std::path::Path;

#[cfg(feature = "plot")]
use plotters::element::DashedPathElement;
#[cfg(feature = "plot")]
use plotters::prelude::*;

#[cfg(feature = "plot")]
/// Size of one panel in pixels (width, height).
const PANEL_SIZE: (u32, u32) = (900, 260);
#[cfg(feature = "plot")]
/// Size of one panel of a grid with more than one column, in pixels (width, height).
const GRID_CELL_SIZE: (u32, u32) = (540, 300);
#[cfg(feature = "plot")]
/// Height of the figure's title strip in pixels.
const TITLE_HEIGHT: u32 = 40;
#[cfg(feature = "plot")]
/// Height of the figure legend strip under the title, in pixels.
const LEGEND_HEIGHT: u32 = 30;
#[cfg(feature = "plot")]
/// Length of a line sample in the figure legend, pixels.
const LEGEND_SAMPLE: i32 = 28;
#[cfg(feature = "plot")]
/// Fraction of the data range added above and below so curves do not touch the frame.
const RANGE_PADDING: f64 = 0.06;
#[cfg(feature = "plot")]
/// Light grey of the intermediate homotopy solutions (the paper's "faintly gray lines").
const INTERMEDIATE_GREY: RGBColor = RGBColor(200, 200, 200);
#[cfg(feature = "plot")]
/// Colours of the final curves in a panel, in order.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];
#[cfg(feature = "plot")]
/// Stroke widths of [`CurveRole::Series`] curves 0, 1, 2 and later, pixels: decreasing, so
/// that where two solutions coincide (an indirect solution over its direct reference) the
/// earlier one still shows as a rim around the later one.
const SERIES_WIDTHS: [u32; 3] = [4, 3, 2];
#[cfg(feature = "plot")]
/// Colour of constraint bounds.
const BOUND_COLOUR: RGBColor = RGBColor(120, 0, 0);

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CurveRole {
    /// The answer: coloured, thick, named in the legend.
    Final,
    /// A converged homotopy step on the way: thin light grey, behind the final curves.
    Intermediate,
    /// A final curve in palette colour `k`: the `k`-th entry of a [`Figure`]'s legend
    /// (the same solution has the same colour in every panel).
    Series(usize),
}

/// One curve: points `(x[k], y[k])`; non-finite points are skipped.
#[derive(Debug, Clone)]
pub struct Curve {
    /// Abscissae, e.g. the time grid.
    pub x: Vec<f64>,
    /// Ordinates, `y.len() == x.len()`.
    pub y: Vec<f64>,
    /// Entry of the panel's own legend; empty for none.
    pub label: String,
    /// How the curve is drawn (colour, width, layer).
    pub role: CurveRole,
}

/// One panel: curves on common axes, with optional horizontal bounds (dashed).
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Caption above the panel.
    pub title: String,
    /// Caption of the horizontal axis, with its unit, e.g. `t [s]`.
    pub x_label: String,
    /// Caption of the vertical axis.
    pub y_label: String,
    /// The curves, drawn in order (later ones on top).
    pub curves: Vec<Curve>,
    /// Horizontal lines y = value, e.g. a state or control bound, with a label.
    pub bounds: Vec<(f64, String)>,
}

/// Panels in a grid under one title and one legend.
#[derive(Debug, Clone, Default)]
pub struct Figure {
    /// Caption above the whole grid.
    pub title: String,
    /// Rows of panels, top to bottom; a row shorter than the longest leaves its right cells
    /// empty.
    pub rows: Vec<Vec<Panel>>,
    /// The names of palette colours 0, 1, ... (curves with [`CurveRole::Series`]), drawn
    /// once under the title with a dashed "bound" sample when a panel has bounds; when
    /// non-empty, the panels draw no legend of their own.
    pub legend: Vec<String>,
}

#[cfg(feature = "plot")]
/// Stroke width of series `k` ([`SERIES_WIDTHS`], the last for all later ones).
fn series_width(k: usize) -> u32 {
    SERIES_WIDTHS[k.min(SERIES_WIDTHS.len() - 1)]
}

#[cfg(feature = "plot")]
/// Colour `k` of the palette (cycling).
#[must_use]
pub fn palette(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// Errors while writing a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed (e.g. the file cannot be created).
    #[error("cannot draw plot {path}: {message}")]
    Draw {
        /// The SVG file as given.
        path: String,
        /// The backend's error, as text.
        message: String,
    },
    /// No panel of the plot has a finite point to draw.
    #[error("plot {path} has no finite data to draw")]
    Empty {
        /// The SVG file as given.
        path: String,
    },
}

#[cfg(feature = "plot")]
/// Writes `panels` stacked vertically into one SVG file at `path`, under `title`.
pub fn write_panels(path: &Path, title: &str, panels: &[Panel]) -> Result<(), PlotError> {
    let shown = path.display().to_string();
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: shown.clone(),
        message: e.to_string(),
    };
    if panels.iter().all(|p| data_range(p).is_none()) {
        return Err(PlotError::Empty { path: shown });
    }
    let n = u32::try_from(panels.len().max(1)).unwrap_or(1);
    let size = (PANEL_SIZE.0, TITLE_HEIGHT + n * PANEL_SIZE.1);
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let (head, body) = root.split_vertically(TITLE_HEIGHT);
    head.titled(title, ("sans-serif", 22)).map_err(|e| draw_err(&e))?;
    let areas = body.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel, true).map_err(|e| draw_err(&e))?;
    }
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}

#[cfg(feature = "plot")]
/// Writes `figure` into one SVG file at `path`: the title, the legend strip, then the rows
/// of panels (`PANEL_SIZE` each in a one-column figure, else `GRID_CELL_SIZE`).
///
/// # Errors
/// [`PlotError::Empty`] when no panel has a finite point, [`PlotError::Draw`].
pub fn write_figure(path: &Path, figure: &Figure) -> Result<(), PlotError> {
    let shown = path.display().to_string();
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: shown.clone(),
        message: e.to_string(),
    };
    if figure.rows.iter().flatten().all(|p| data_range(p).is_none()) {
        return Err(PlotError::Empty { path: shown });
    }
    let ncols = figure.rows.iter().map(Vec::len).max().unwrap_or(1).max(1);
    let nrows = figure.rows.len().max(1);
    let cell = if ncols == 1 { PANEL_SIZE } else { GRID_CELL_SIZE };
    let legend_h = if figure.legend.is_empty() { 0 } else { LEGEND_HEIGHT };
    let to_u32 = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    let size = (cell.0 * to_u32(ncols), TITLE_HEIGHT + legend_h + cell.1 * to_u32(nrows));
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let (head, body) = root.split_vertically(TITLE_HEIGHT + legend_h);
    let (title, legend) = head.split_vertically(TITLE_HEIGHT);
    title.titled(&figure.title, ("sans-serif", 22)).map_err(|e| draw_err(&e))?;
    if !figure.legend.is_empty() {
        let bounds = figure.rows.iter().flatten().any(|p| !p.bounds.is_empty());
        draw_figure_legend(&legend, &figure.legend, bounds).map_err(|e| draw_err(&e))?;
    }
    let areas = body.split_evenly((nrows, ncols));
    let own_legend = figure.legend.is_empty();
    for (r, row) in figure.rows.iter().enumerate() {
        for (c, panel) in row.iter().enumerate() {
            draw_panel(&areas[r * ncols + c], panel, own_legend).map_err(|e| draw_err(&e))?;
        }
    }
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}

#[cfg(feature = "plot")]
/// The legend strip of a figure: a filled swatch and the name of each palette colour, then
/// a dashed sample for "bound" if `bounds`; centred.
fn draw_figure_legend(area: &Area<'_>, names: &[String], bounds: bool) -> Result<(), Box<dyn std::error::Error>> {
    /// Approximate width of one character of the 14 px sans-serif legend font, pixels.
    const CHAR_WIDTH: i32 = 8;
    const GAP: i32 = 24;
    let mut entries: Vec<(Option<(RGBColor, i32)>, &str)> = names
        .iter()
        .enumerate()
        .map(|(k, n)| (Some((palette(k), i32::try_from(series_width(k)).unwrap_or(2))), n.as_str()))
        .collect();
    if bounds {
        entries.push((None, "bound"));
    }
    let width = |label: &str| LEGEND_SAMPLE + 6 + CHAR_WIDTH * i32::try_from(label.chars().count()).unwrap_or(0);
    let total: i32 = entries.iter().map(|(_, l)| width(l) + GAP).sum::<i32>() - GAP;
    let (w, h) = area.dim_in_pixel();
    let mut x = ((i32::try_from(w).unwrap_or(0) - total) / 2).max(8);
    let y = i32::try_from(h).unwrap_or(0) / 2;
    for (colour, label) in entries {
        match colour {
            Some((c, w)) => {
                let half = (w / 2).max(1);
                area.draw(&Rectangle::new([(x, y - half), (x + LEGEND_SAMPLE, y + half)], c.filled()))?;
            }
            None => {
                let style = BOUND_COLOUR.stroke_width(1);
                area.draw(&DashedPathElement::new(vec![(x, y), (x + LEGEND_SAMPLE, y)], 6, 4, style))?;
            }
        }
        area.draw(&Text::new(
            label.to_owned(),
            (x + LEGEND_SAMPLE + 6, y - 7),
            ("sans-serif", 14).into_font().color(&BLACK),
        ))?;
        x += width(label) + GAP;
    }
    Ok(())
}

#[cfg(feature = "plot")]
type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

#[cfg(feature = "plot")]
/// Draws one panel: grey intermediates first, then bounds, then the final curves; its own
/// legend (upper right) if `own_legend` and some curve or bound has a label.
fn draw_panel(area: &Area<'_>, panel: &Panel, own_legend: bool) -> Result<(), Box<dyn std::error::Error>> {
    let Some(((x0, x1), (y0, y1))) = data_range(panel) else {
        return Ok(());
    };
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(&panel.title, ("sans-serif", 16))
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .light_line_style(RGBColor(240, 240, 240))
        .label_style(("sans-serif", 13))
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()?;
    for curve in panel.curves.iter().filter(|c| c.role == CurveRole::Intermediate) {
        chart.draw_series(LineSeries::new(finite_points(curve), INTERMEDIATE_GREY.stroke_width(1)))?;
    }
    let mut any_label = false;
    for (value, label) in &panel.bounds {
        let style = BOUND_COLOUR.stroke_width(1);
        chart
            .draw_series(DashedLineSeries::new(vec![(x0, *value), (x1, *value)], 6, 4, style))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        any_label |= !label.is_empty();
    }
    let mut k_final = 0;
    for curve in &panel.curves {
        let (colour, width) = match curve.role {
            CurveRole::Intermediate => continue,
            CurveRole::Series(k) => (palette(k), series_width(k)),
            CurveRole::Final => {
                k_final += 1;
                (palette(k_final - 1), 2)
            }
        };
        let style = colour.stroke_width(width);
        chart
            .draw_series(LineSeries::new(finite_points(curve), style))?
            .label(curve.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        any_label |= !curve.label.is_empty();
    }
    if any_label && own_legend {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

#[cfg(feature = "plot")]
/// A tick label: `v` with at most [`TICK_DIGITS`] significant digits, without trailing zeros
/// (`8000`, `0.25`, `-1.5e-5`); exponent form outside 1e-3 ..= 1e6.
fn tick_label(v: f64) -> String {
    /// Significant digits of tick labels (ticks are round numbers; 4 digits show 1.254 s).
    const TICK_DIGITS: usize = 4;
    if v == 0.0 || !v.is_finite() {
        return if v.is_finite() { "0".into() } else { format!("{v}") };
    }
    let mag = v.abs().log10().floor();
    if !(-3.0..=6.0).contains(&mag) {
        let s = format!("{v:.*e}", TICK_DIGITS - 1);
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        return format!("{}e{exp}", mantissa.trim_end_matches('0').trim_end_matches('.'));
    }
    let decimals = usize::try_from((TICK_DIGITS as i64 - 1 - mag as i64).max(0)).unwrap_or(0);
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_owned() } else { s };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

#[cfg(feature = "plot")]
/// The finite points of a curve, in order.
fn finite_points(curve: &Curve) -> Vec<(f64, f64)> {
    curve
        .x
        .iter()
        .zip(&curve.y)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect()
}

#[cfg(feature = "plot")]
/// ((x_min, x_max), (y_min, y_max)) over all finite points and bounds, padded by
/// RANGE_PADDING on y; None when the panel has no finite point.
fn data_range(panel: &Panel) -> Option<((f64, f64), (f64, f64))> {
    let points: Vec<(f64, f64)> = panel.curves.iter().flat_map(finite_points).collect();
    if points.is_empty() {
        return None;
    }
    let fold = |f: fn(&(f64, f64)) -> f64| {
        points.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    let (x0, x1) = widen(fold(|p| p.0), 0.0);
    let (mut y0, mut y1) = fold(|p| p.1);
    for (b, _) in &panel.bounds {
        if b.is_finite() {
            y0 = y0.min(*b);
            y1 = y1.max(*b);
        }
    }
    Some(((x0, x1), widen((y0, y1), RANGE_PADDING)))
}

#[cfg(feature = "plot")]
/// Pads (lo, hi) by `fraction` of its width; a degenerate range becomes lo-1 .. hi+1
/// scaled to the magnitude, so that the axis is never empty.
fn widen((lo, hi): (f64, f64), fraction: f64) -> (f64, f64) {
    let width = hi - lo;
    if width <= f64::EPSILON * lo.abs().max(hi.abs()).max(1.0) {
        let pad = lo.abs().max(1.0) * 0.1;
        return (lo - pad, hi + pad);
    }
    (lo - fraction * width, hi + fraction * width)
}

#[cfg(all(test, feature = "plot"))]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(8000.0), "8000");
        assert_eq!(tick_label(-100.0), "-100");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(1.254467), "1.254");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(-1e-17), "-1e-17");
        assert_eq!(tick_label(2.5e-5), "2.5e-5");
    }

    #[test]
    fn widen_pads_and_never_collapses() {
        assert_eq!(widen((0.0, 10.0), 0.1), (-1.0, 11.0));
        let (lo, hi) = widen((2.0, 2.0), 0.1);
        assert!(lo < 2.0 && hi > 2.0);
    }

    #[test]
    fn writes_an_svg_with_final_grey_and_bound() {
        let dir = std::env::temp_dir().join(format!("pontryagin-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t: Vec<f64> = (0..50).map(|k| k as f64 / 49.0).collect();
        let curve = |s: f64, role| Curve {
            x: t.clone(),
            y: t.iter().map(|v| s * v * v).collect(),
            label: if role == CurveRole::Final { "x2".into() } else { String::new() },
            role,
        };
        let panel = Panel {
            title: "x2".into(),
            x_label: "t (s)".into(),
            y_label: "rad/s".into(),
            curves: vec![curve(0.5, CurveRole::Intermediate), curve(1.0, CurveRole::Final)],
            bounds: vec![(0.4, "x2 <= 0.4".into())],
        };
        let path = dir.join("p.svg");
        write_panels(&path, "test", &[panel.clone(), panel]).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("x2 &lt;= 0.4") || svg.contains("x2 <= 0.4"));
        assert!(svg.contains("rgb(200,200,200)") || svg.contains("#C8C8C8"));
        let empty = Panel::default();
        assert!(matches!(write_panels(&dir.join("e.svg"), "e", &[empty]), Err(PlotError::Empty { .. })));
    }
}
