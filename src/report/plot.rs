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
/// plotters' SVG backend writes whole units; every figure is drawn at this multiple of its
/// size and declared at its size with the larger `viewBox`, so that a curve's points sit
/// within 1/8 pixel of their place instead of 1/2 (smooth curves are not staircases).
pub(crate) const SUPERSAMPLE: u32 = 4;

#[cfg(feature = "plot")]
/// A length of the figure in drawing units (pixels times [`SUPERSAMPLE`]).
pub(crate) const fn px(v: u32) -> u32 {
    v * SUPERSAMPLE
}

#[cfg(feature = "plot")]
/// [`px`] for signed offsets.
pub(crate) const fn pxi(v: i32) -> i32 {
    v * SUPERSAMPLE as i32
}

#[cfg(feature = "plot")]
/// Rewrites the header of the SVG at `path`, drawn at `size` drawing units, to declare the
/// size in pixels (`size / SUPERSAMPLE`) and keep the drawing units as its `viewBox`.
pub(crate) fn declare_pixel_size(path: &Path, size: (u32, u32)) -> std::io::Result<()> {
    let text = std::fs::read_to_string(path)?;
    let from = format!("<svg width=\"{}\" height=\"{}\"", size.0, size.1);
    let to = format!("<svg width=\"{}\" height=\"{}\"", size.0 / SUPERSAMPLE, size.1 / SUPERSAMPLE);
    if !text.starts_with(&from) {
        return Err(std::io::Error::other(format!("unexpected SVG header in {}", path.display())));
    }
    std::fs::write(path, text.replacen(&from, &to, 1))
}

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
    let size = (px(PANEL_SIZE.0), px(TITLE_HEIGHT + n * PANEL_SIZE.1));
    {
        let root = SVGBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&e))?;
        let (head, body) = root.split_vertically(px(TITLE_HEIGHT));
        head.titled(title, ("sans-serif", px(22))).map_err(|e| draw_err(&e))?;
        let areas = body.split_evenly((panels.len().max(1), 1));
        let legend = shared_legend_width(panels.iter(), px(PANEL_SIZE.0));
        for (area, panel) in areas.iter().zip(panels) {
            draw_panel(area, panel, Some(legend)).map_err(|e| draw_err(&e))?;
        }
        root.present().map_err(|e| draw_err(&e))?;
    }
    declare_pixel_size(path, size).map_err(|e| draw_err(&e))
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
    let size = (px(cell.0 * to_u32(ncols)), px(TITLE_HEIGHT + legend_h + cell.1 * to_u32(nrows)));
    {
        let root = SVGBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&e))?;
        let (head, body) = root.split_vertically(px(TITLE_HEIGHT + legend_h));
        let (title, legend) = head.split_vertically(px(TITLE_HEIGHT));
        title.titled(&figure.title, ("sans-serif", px(22))).map_err(|e| draw_err(&e))?;
        if !figure.legend.is_empty() {
            let bounds = figure.rows.iter().flatten().any(|p| !p.bounds.is_empty());
            let mut entries: Vec<LegendEntry> =
                figure.legend.iter().enumerate().map(|(k, n)| LegendEntry { sample: Sample::Swatch(palette(k), series_width(k)), label: n.clone() }).collect();
            if bounds {
                entries.push(LegendEntry { sample: Sample::Dashed(BOUND_COLOUR), label: "bound".into() });
            }
            draw_legend_row(&legend, &entries).map_err(|e| draw_err(&e))?;
        }
        let areas = body.split_evenly((nrows, ncols));
        let legend = figure.legend.is_empty().then(|| shared_legend_width(figure.rows.iter().flatten(), px(cell.0)));
        for (r, row) in figure.rows.iter().enumerate() {
            for (c, panel) in row.iter().enumerate() {
                draw_panel(&areas[r * ncols + c], panel, legend).map_err(|e| draw_err(&e))?;
            }
        }
        root.present().map_err(|e| draw_err(&e))?;
    }
    declare_pixel_size(path, size).map_err(|e| draw_err(&e))
}

#[cfg(feature = "plot")]
/// How a legend entry shows its curve.
pub(crate) enum Sample {
    /// A filled bar of the curve's colour and width (pixels).
    Swatch(RGBColor, u32),
    /// A line of the curve's colour and width (pixels).
    Line(RGBColor, u32),
    /// A dashed thin line (a bound).
    Dashed(RGBColor),
}

#[cfg(feature = "plot")]
/// One entry of a legend.
pub(crate) struct LegendEntry {
    pub(crate) sample: Sample,
    pub(crate) label: String,
}

#[cfg(feature = "plot")]
/// Approximate width of one character of the 14 px sans-serif legend font, pixels.
const CHAR_WIDTH: i32 = 8;

#[cfg(feature = "plot")]
/// Draws the sample of `entry` from `(x, y)` to the right, [`LEGEND_SAMPLE`] long.
fn draw_sample(area: &Area<'_>, entry: &LegendEntry, (x, y): (i32, i32)) -> Result<(), Box<dyn std::error::Error>> {
    let end = x + pxi(LEGEND_SAMPLE);
    match entry.sample {
        Sample::Swatch(c, w) => {
            let half = (pxi(i32::try_from(w).unwrap_or(2)) / 2).max(1);
            area.draw(&Rectangle::new([(x, y - half), (end, y + half)], c.filled()))?;
        }
        Sample::Line(c, w) => area.draw(&PathElement::new(vec![(x, y), (end, y)], c.stroke_width(px(w))))?,
        Sample::Dashed(c) => area.draw(&DashedPathElement::new(vec![(x, y), (end, y)], pxi(6), pxi(4), c.stroke_width(px(1))))?,
    }
    area.draw(&Text::new(entry.label.clone(), (end + pxi(6), y - pxi(7)), ("sans-serif", px(14)).into_font().color(&BLACK)))?;
    Ok(())
}

#[cfg(feature = "plot")]
/// A legend strip: the entries side by side, centred (a figure's legend under its title).
fn draw_legend_row(area: &Area<'_>, entries: &[LegendEntry]) -> Result<(), Box<dyn std::error::Error>> {
    const GAP: i32 = 24;
    let width = |label: &str| pxi(LEGEND_SAMPLE + 6 + CHAR_WIDTH * i32::try_from(label.chars().count()).unwrap_or(0));
    let total: i32 = entries.iter().map(|e| width(&e.label) + pxi(GAP)).sum::<i32>() - pxi(GAP);
    let (w, h) = area.dim_in_pixel();
    let mut x = ((i32::try_from(w).unwrap_or(0) - total) / 2).max(pxi(8));
    let y = i32::try_from(h).unwrap_or(0) / 2;
    for e in entries {
        draw_sample(area, e, (x, y))?;
        x += width(&e.label) + pxi(GAP);
    }
    Ok(())
}

#[cfg(feature = "plot")]
/// Width of a panel's legend column for `entries`, pixels: the longest label and its
/// sample, at most 40 % of the panel.
pub(crate) fn legend_column_width(entries: &[LegendEntry], panel_width: u32) -> u32 {
    let longest = entries.iter().map(|e| e.label.chars().count()).max().unwrap_or(0);
    let w = u32::try_from(LEGEND_SAMPLE + 20 + CHAR_WIDTH * i32::try_from(longest).unwrap_or(0)).unwrap_or(0);
    px(w).min(panel_width * 2 / 5)
}

#[cfg(feature = "plot")]
/// A panel's legend: the entries one under another at the top of its own column, beside
/// the plot (never over the data).
pub(crate) fn draw_legend_column(area: &Area<'_>, entries: &[LegendEntry]) -> Result<(), Box<dyn std::error::Error>> {
    let mut y = pxi(40);
    for e in entries {
        draw_sample(area, e, (pxi(6), y))?;
        y += pxi(20);
    }
    Ok(())
}

#[cfg(feature = "plot")]
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

#[cfg(feature = "plot")]
/// The stroke colour and width (pixels) of each final curve of `panel`, in order, with
/// `None` for intermediates: [`CurveRole::Series`] by its palette entry, [`CurveRole::Final`]
/// by its rank among the panel's finals.
fn final_styles(panel: &Panel) -> Vec<Option<(RGBColor, u32)>> {
    let mut k_final = 0;
    panel
        .curves
        .iter()
        .map(|c| match c.role {
            CurveRole::Intermediate => None,
            CurveRole::Series(k) => Some((palette(k), series_width(k))),
            CurveRole::Final => {
                k_final += 1;
                Some((palette(k_final - 1), 2))
            }
        })
        .collect()
}

#[cfg(feature = "plot")]
/// The grid, axes, ticks and labels of every chart of the crate, in drawing units.
pub(crate) fn mesh_style<'m, 'a, 'b, X, Y, DB>(mesh: &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>) -> &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>
where
    X: plotters::coord::ranged1d::Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    DB: DrawingBackend,
{
    mesh.light_line_style(RGBColor(240, 240, 240).stroke_width(px(1)))
        .bold_line_style(RGBColor(220, 220, 220).stroke_width(px(1)))
        .axis_style(BLACK.stroke_width(px(1)))
        .set_all_tick_mark_size(px(5))
        .label_style(("sans-serif", px(13)))
        .axis_desc_style(("sans-serif", px(14)))
}

#[cfg(feature = "plot")]
/// The legend entries of a panel: its labelled bounds, then its labelled final curves.
fn legend_entries(panel: &Panel) -> Vec<LegendEntry> {
    let mut entries: Vec<LegendEntry> = panel
        .bounds
        .iter()
        .filter(|(_, l)| !l.is_empty())
        .map(|(_, l)| LegendEntry { sample: Sample::Dashed(BOUND_COLOUR), label: l.clone() })
        .collect();
    for (curve, style) in panel.curves.iter().zip(final_styles(panel)) {
        if let (Some((c, w)), false) = (style, curve.label.is_empty()) {
            entries.push(LegendEntry { sample: Sample::Line(c, w), label: curve.label.clone() });
        }
    }
    entries
}

#[cfg(feature = "plot")]
/// The legend column of panels `panels` drawn `width` units wide: the widest any of them
/// needs (the same for all, so that their plots line up); 0 when none has a legend.
fn shared_legend_width<'a>(panels: impl Iterator<Item = &'a Panel>, width: u32) -> u32 {
    panels.map(legend_entries).filter(|e| !e.is_empty()).map(|e| legend_column_width(&e, width)).max().unwrap_or(0)
}

#[cfg(feature = "plot")]
/// Draws one panel: grey intermediates first, then bounds, then the final curves; with
/// `legend_width`, its legend in a column that wide to the right of the plot (never over
/// the data).
fn draw_panel(area: &Area<'_>, panel: &Panel, legend_width: Option<u32>) -> Result<(), Box<dyn std::error::Error>> {
    let Some(((x0, x1), (y0, y1))) = data_range(panel) else {
        return Ok(());
    };
    let styles = final_styles(panel);
    let entries = legend_entries(panel);
    let (plot_area, legend_area) = match legend_width {
        Some(lw) if lw > 0 => {
            let (w, _) = area.dim_in_pixel();
            let (p, l) = area.split_horizontally(w.saturating_sub(lw));
            (p, Some(l))
        }
        _ => (area.clone(), None),
    };
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(px(12))
        .caption(&panel.title, ("sans-serif", px(16)))
        .x_label_area_size(px(36))
        .y_label_area_size(px(64))
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let mut mesh = chart.configure_mesh();
    mesh_style(&mut mesh).x_desc(panel.x_label.as_str()).y_desc(panel.y_label.as_str());
    mesh.x_label_formatter(&|v| tick_label(*v)).y_label_formatter(&|v| tick_label(*v)).draw()?;
    for curve in panel.curves.iter().filter(|c| c.role == CurveRole::Intermediate) {
        chart.draw_series(LineSeries::new(finite_points(curve), INTERMEDIATE_GREY.stroke_width(px(1))))?;
    }
    for (value, _) in &panel.bounds {
        let style = BOUND_COLOUR.stroke_width(px(1));
        chart.draw_series(DashedLineSeries::new(vec![(x0, *value), (x1, *value)], pxi(6), pxi(4), style))?;
    }
    for (curve, style) in panel.curves.iter().zip(&styles) {
        if let Some((colour, width)) = style {
            chart.draw_series(LineSeries::new(finite_points(curve), colour.stroke_width(px(*width))))?;
        }
    }
    if let Some(l) = legend_area {
        draw_legend_column(&l, &entries)?;
    }
    Ok(())
}

#[cfg(feature = "plot")]
/// A tick label: `v` with at most [`TICK_DIGITS`] significant digits, without trailing zeros
/// (`8000`, `0.25`, `-1.5e-5`); exponent form outside 1e-3 ..= 1e6.
pub(crate) fn tick_label(v: f64) -> String {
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
        // Declared in pixels, drawn in quarter pixels.
        assert!(svg.starts_with("<svg width=\"900\" height=\"560\" viewBox=\"0 0 3600 2240\""), "{}", &svg[..80]);
        // The legend sits right of every curve's point (not on the data).
        let blue = svg.split("<polyline").filter(|l| l.contains("stroke=\"#1F77B4\"")).flat_map(|l| {
            let pts = l.split("points=\"").nth(1).unwrap().split('"').next().unwrap().to_owned();
            pts.split_whitespace().map(|p| p.split(',').next().unwrap().parse::<f64>().unwrap()).collect::<Vec<_>>()
        });
        let right = blue.fold(0.0f64, f64::max);
        let label_x: f64 = svg.split("<text x=\"").filter(|t| t.contains("x2 &lt;= 0.4")).map(|t| t.split('"').next().unwrap().parse().unwrap()).next().unwrap();
        assert!(right > 2000.0 && label_x > right, "legend at x = {label_x}, data up to {right}");
        assert!(svg.contains("rgb(200,200,200)") || svg.contains("#C8C8C8"));
        let empty = Panel::default();
        assert!(matches!(write_panels(&dir.join("e.svg"), "e", &[empty]), Err(PlotError::Empty { .. })));
    }
}
