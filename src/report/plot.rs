//! SVG plots of trajectories, in the style of the paper's figures: the final solution in a
//! strong colour, the intermediate homotopy solutions in light grey behind it, and
//! constraint bounds as dashed lines.
//!
//! Plots are drawn with `plotters`' SVG backend (no font files needed: the SVG names a
//! generic font family and the viewer renders the text).

use std::path::Path;

use plotters::prelude::*;

/// Size of one panel in pixels (width, height).
const PANEL_SIZE: (u32, u32) = (900, 260);
/// Height of the figure's title strip in pixels.
const TITLE_HEIGHT: u32 = 40;
/// Fraction of the data range added above and below so curves do not touch the frame.
const RANGE_PADDING: f64 = 0.06;
/// Light grey of the intermediate homotopy solutions (the paper's "faintly gray lines").
const INTERMEDIATE_GREY: RGBColor = RGBColor(200, 200, 200);
/// Colours of the final curves in a panel, in order.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];
/// Colour of constraint bounds.
const BOUND_COLOUR: RGBColor = RGBColor(120, 0, 0);

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CurveRole {
    /// The answer: coloured, thick, named in the legend.
    Final,
    /// A converged homotopy step on the way: thin light grey, behind the final curves.
    Intermediate,
}

/// One curve: points (x[k], y[k]); non-finite points are skipped.
#[derive(Debug, Clone)]
pub struct Curve {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub label: String,
    pub role: CurveRole,
}

/// One panel: curves on common axes, with optional horizontal bounds (dashed).
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
    /// Horizontal lines y = value, e.g. a state or control bound, with a label.
    pub bounds: Vec<(f64, String)>,
}

/// Errors while writing a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("cannot draw plot {path}: {message}")]
    Draw { path: String, message: String },
    #[error("plot {path} has no finite data to draw")]
    Empty { path: String },
}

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
        draw_panel(area, panel).map_err(|e| draw_err(&e))?;
    }
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// Draws one panel: grey intermediates first, then bounds, then the final curves.
fn draw_panel(area: &Area<'_>, panel: &Panel) -> Result<(), Box<dyn std::error::Error>> {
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
    let finals = panel.curves.iter().filter(|c| c.role == CurveRole::Final);
    for (k, curve) in finals.enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let style = colour.stroke_width(2);
        chart
            .draw_series(LineSeries::new(finite_points(curve), style))?
            .label(curve.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        any_label |= !curve.label.is_empty();
    }
    if any_label {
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

#[cfg(test)]
mod tests {
    use super::*;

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
