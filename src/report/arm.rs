//! Stroboscopic SVG of a planar serial arm (the paper's Fig. 15): the links drawn as
//! segments at evenly spaced instants of each motion, early instants light and late ones
//! dark, with the joints as dots and the tip's path as a thin line. Several motions (e.g.
//! unconstrained and constrained) are drawn side by side on equal axes, or overlaid.
//!
//! Kinematics: joint angles are relative, link `i` points along the cumulative angle
//! `phi_i = q_1 + ... + q_i` (from the x axis), so with link lengths `l_i`
//! ```text
//!   p_0 = (0, 0),   p_i = p_{i-1} + l_i (cos phi_i, sin phi_i).
//! ```
//! Same conventions as [`super::plot`]: `plotters`' SVG backend, generic font family.

use std::path::Path;

use plotters::prelude::*;

use super::plot::{declare_pixel_size, draw_legend_column, legend_column_width, px, LegendEntry, PlotError, Sample};

/// Size of one panel in pixels (square, so that equal axes need no distortion).
const PANEL_PIXELS: u32 = 560;
/// Height of the figure's title strip in pixels.
const TITLE_HEIGHT: u32 = 40;
/// Stroke width of a link (also identifies link segments in the SVG, see the test).
pub(crate) const LINK_STROKE: u32 = 3;
/// Stroke width of a legend line (differs from LINK_STROKE so links stay countable).
const LEGEND_STROKE: u32 = 4;
/// Stroke width of the tip path.
const TIP_STROKE: u32 = 1;
/// Radius of a joint dot in pixels.
const JOINT_RADIUS: u32 = 3;
/// Opacity of the first instant; the last is fully opaque, the ones between linear in
/// time (the motion reads from light to dark).
const FIRST_OPACITY: f64 = 0.25;
/// Fraction of the workspace extent added around the drawing.
const EXTENT_PADDING: f64 = 0.08;
/// Colours of the motions, in order (as [`super::plot`]'s palette: blue, red, green).
const MOTION_COLOURS: [RGBColor; 3] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44)];

/// One motion of the arm: joint angles `angles[k][i]` (rad, relative) at times `t[k]`.
#[derive(Debug, Clone)]
pub struct ArmMotion {
    /// Legend / panel title, e.g. "unconstrained, tf = 1.2545 s".
    pub label: String,
    /// Sample times, increasing.
    pub t: Vec<f64>,
    /// `angles[k]` = the joint angles at `t[k]`, one per link.
    pub angles: Vec<Vec<f64>>,
}

/// How several motions share the figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StroboLayout {
    /// One panel per motion, left to right, on the same axes.
    #[default]
    SideBySide,
    /// All motions in one panel, one colour each.
    Overlay,
}

/// What was drawn (for tests and captions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[must_use]
pub struct StroboSummary {
    /// Link segments drawn: motions x instants x links.
    pub segments: usize,
    /// Instants drawn per motion.
    pub instants: usize,
}

/// Joint positions `p_0 .. p_n` of a planar arm (module formula).
#[must_use]
pub(crate) fn joint_positions(link_lengths: &[f64], angles: &[f64]) -> Vec<(f64, f64)> {
    let mut p = vec![(0.0, 0.0)];
    let (mut x, mut y, mut phi) = (0.0, 0.0, 0.0);
    for (l, q) in link_lengths.iter().zip(angles) {
        phi += q;
        x += l * phi.cos();
        y += l * phi.sin();
        p.push((x, y));
    }
    p
}

/// The joint angles of `motion` at time `s`, linear between samples (clamped to the ends).
fn angles_at(motion: &ArmMotion, s: f64) -> Vec<f64> {
    let t = &motion.t;
    let k = t.partition_point(|&v| v <= s).clamp(1, t.len() - 1);
    let (t0, t1) = (t[k - 1], t[k]);
    let w = if t1 > t0 { ((s - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 0.0 };
    motion.angles[k - 1].iter().zip(&motion.angles[k]).map(|(a, b)| a + w * (b - a)).collect()
}

/// `instants` evenly spaced times from `t[0]` to `t[last]`, ends included.
fn instants_of(motion: &ArmMotion, instants: usize) -> Vec<f64> {
    let (a, b) = (motion.t[0], motion.t[motion.t.len() - 1]);
    (0..instants).map(|j| a + (b - a) * j as f64 / (instants - 1).max(1) as f64).collect()
}

/// Checks the inputs; the error names the motion and sample.
fn check(path: &str, link_lengths: &[f64], motions: &[ArmMotion], instants: usize) -> Result<(), PlotError> {
    let bad = |message: String| Err(PlotError::Draw { path: path.to_string(), message });
    if motions.is_empty() || link_lengths.is_empty() || instants == 0 {
        return Err(PlotError::Empty { path: path.to_string() });
    }
    for m in motions {
        if m.t.len() < 2 || m.t.len() != m.angles.len() {
            return bad(format!("motion `{}`: need >= 2 samples and one angle row per time", m.label));
        }
        if m.t.windows(2).any(|w| w[1].partial_cmp(&w[0]).is_none_or(|o| o == std::cmp::Ordering::Less)) {
            return bad(format!("motion `{}`: times must be increasing", m.label));
        }
        if let Some(k) = m.angles.iter().position(|a| a.len() != link_lengths.len() || a.iter().any(|v| !v.is_finite())) {
            return bad(format!(
                "motion `{}`, sample {k} (t = {}): expected {} finite joint angles",
                m.label,
                m.t[k],
                link_lengths.len()
            ));
        }
    }
    Ok(())
}

/// Writes the stroboscopic plot of `motions` of the arm with `link_lengths` (m) to `path`:
/// `instants` evenly spaced instants per motion (both ends included).
pub fn write_stroboscope(
    path: &Path,
    title: &str,
    link_lengths: &[f64],
    motions: &[ArmMotion],
    instants: usize,
    layout: StroboLayout,
) -> Result<StroboSummary, PlotError> {
    let shown = path.display().to_string();
    check(&shown, link_lengths, motions, instants)?;
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw { path: shown.clone(), message: e.to_string() };
    let reach: f64 = link_lengths.iter().map(|l| l.abs()).sum();
    let extent = workspace_extent(link_lengths, motions, reach);
    let panels = match layout {
        StroboLayout::SideBySide => motions.len(),
        StroboLayout::Overlay => 1,
    };
    // In quarter pixels (report::plot's SUPERSAMPLE); an overlay's legend in a column
    // beside the square panel, off the drawing.
    let entries: Vec<LegendEntry> = match layout {
        StroboLayout::Overlay if motions.len() > 1 => motions
            .iter()
            .enumerate()
            .filter(|(_, m)| !m.label.is_empty())
            .map(|(k, m)| LegendEntry { sample: Sample::Line(MOTION_COLOURS[k % MOTION_COLOURS.len()], LEGEND_STROKE), label: m.label.clone() })
            .collect(),
        _ => Vec::new(),
    };
    let legend_w = if entries.is_empty() { 0 } else { legend_column_width(&entries, px(2 * PANEL_PIXELS)) };
    let size = (px(PANEL_PIXELS * u32::try_from(panels).unwrap_or(1)) + legend_w, px(TITLE_HEIGHT + PANEL_PIXELS));
    let mut segments = 0;
    {
        let root = SVGBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&e))?;
        let (head, body) = root.split_vertically(px(TITLE_HEIGHT));
        head.titled(title, ("sans-serif", px(22))).map_err(|e| draw_err(&e))?;
        let (body, legend) = body.split_horizontally(size.0 - legend_w);
        let areas = body.split_evenly((1, panels));
        match layout {
            StroboLayout::SideBySide => {
                for (k, (area, m)) in areas.iter().zip(motions).enumerate() {
                    segments += draw_panel(area, &m.label, extent, link_lengths, &[(k, m)], instants).map_err(|e| draw_err(&e))?;
                }
            }
            StroboLayout::Overlay => {
                let all: Vec<(usize, &ArmMotion)> = motions.iter().enumerate().collect();
                segments += draw_panel(&areas[0], "", extent, link_lengths, &all, instants).map_err(|e| draw_err(&e))?;
            }
        }
        if !entries.is_empty() {
            draw_legend_column(&legend, &entries).map_err(|e| draw_err(&e))?;
        }
        root.present().map_err(|e| draw_err(&e))?;
    }
    declare_pixel_size(path, size).map_err(|e| draw_err(&e))?;
    Ok(StroboSummary { segments, instants })
}

/// The square drawing range ((x0, x1), (y0, y1)) containing every sampled joint position
/// and the base, padded by EXTENT_PADDING of the reach.
fn workspace_extent(link_lengths: &[f64], motions: &[ArmMotion], reach: f64) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for m in motions {
        for a in &m.angles {
            for (x, y) in joint_positions(link_lengths, a) {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    let half = 0.5 * (x1 - x0).max(y1 - y0) + EXTENT_PADDING * reach;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    ((cx - half, cx + half), (cy - half, cy + half))
}

/// A tick label with two decimals and no "-0.00".
fn tick_label(v: f64) -> String {
    let s = format!("{v:.2}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// Draws the motions `(colour index, motion)` into one panel; returns the link segments drawn.
fn draw_panel(
    area: &Area<'_>,
    caption: &str,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    link_lengths: &[f64],
    motions: &[(usize, &ArmMotion)],
    instants: usize,
) -> Result<usize, Box<dyn std::error::Error>> {
    let mut chart = ChartBuilder::on(area)
        .margin(px(14))
        .caption(caption, ("sans-serif", px(16)))
        .x_label_area_size(px(36))
        .y_label_area_size(px(52))
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let mut mesh = chart.configure_mesh();
    super::plot::mesh_style(&mut mesh).x_desc("x (m)").y_desc("y (m)");
    mesh.x_label_formatter(&|v| tick_label(*v)).y_label_formatter(&|v| tick_label(*v)).draw()?;
    let mut segments = 0;
    for &(k, m) in motions {
        let colour = MOTION_COLOURS[k % MOTION_COLOURS.len()];
        // tip path, from every sample
        let tip: Vec<(f64, f64)> =
            m.angles.iter().filter_map(|a| joint_positions(link_lengths, a).last().copied()).collect();
        chart.draw_series(LineSeries::new(tip, colour.mix(0.6).stroke_width(px(TIP_STROKE))))?;
        let times = instants_of(m, instants);
        for (j, s) in times.iter().enumerate() {
            let alpha = FIRST_OPACITY + (1.0 - FIRST_OPACITY) * j as f64 / (instants - 1).max(1) as f64;
            let p = joint_positions(link_lengths, &angles_at(m, *s));
            for w in p.windows(2) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![w[0], w[1]],
                    colour.mix(alpha).stroke_width(px(LINK_STROKE)),
                )))?;
                segments += 1;
            }
            chart.draw_series(p[1..].iter().map(|&q| Circle::new(q, px(JOINT_RADIUS), colour.mix(alpha).filled())))?;
        }
    }
    // the base: a black square at the origin
    chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), px(JOINT_RADIUS + 2), BLACK.filled())))?;
    Ok(segments)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-link rest-to-rest-like motion from (0, 0) to (a, a) over [0, tf].
    fn motion(label: &str, tf: f64, a: f64) -> ArmMotion {
        let t: Vec<f64> = (0..41).map(|k| tf * k as f64 / 40.0).collect();
        let angles = t.iter().map(|s| vec![a * s / tf, a * s / tf]).collect();
        ArmMotion { label: label.into(), t, angles }
    }

    #[test]
    fn joint_positions_follow_cumulative_angles() {
        let p = joint_positions(&[0.4, 0.25], &[std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2]);
        assert!((p[1].0).abs() < 1e-15 && (p[1].1 - 0.4).abs() < 1e-15);
        assert!((p[2].0 + 0.25).abs() < 1e-15 && (p[2].1 - 0.4).abs() < 1e-15);
    }

    #[test]
    fn writes_one_segment_per_link_instant_and_motion() {
        let dir = std::env::temp_dir().join(format!("pontryagin-arm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let motions = [motion("unconstrained", 1.25, 1.5), motion("constrained", 1.33, 1.5)];
        for (layout, name) in [(StroboLayout::SideBySide, "side.svg"), (StroboLayout::Overlay, "over.svg")] {
            let path = dir.join(name);
            let s = write_stroboscope(&path, "two-link", &[0.4, 0.25], &motions, 15, layout).unwrap();
            assert_eq!(s.segments, 2 * 15 * 2);
            let svg = std::fs::read_to_string(&path).unwrap();
            // link segments are the two-point polylines of width LINK_STROKE
            let links = svg
                .lines()
                .filter(|l| l.contains("<polyline") && l.contains(&format!("stroke-width=\"{}\"", px(LINK_STROKE))))
                .filter(|l| {
                    let points = l.split("points=\"").nth(1).and_then(|p| p.split('"').next());
                    points.is_some_and(|p| p.split_whitespace().count() == 2)
                })
                .count();
            assert_eq!(links, 60, "{name}");
            // joint dots: one per link end per instant, plus the base
            assert!(svg.matches("<circle").count() > 2 * 15 * 2);
        }
    }

    #[test]
    fn bad_input_is_an_error_naming_the_sample() {
        let mut m = motion("m", 1.0, 1.0);
        m.angles[3] = vec![0.0];
        let path = std::env::temp_dir().join("pontryagin-arm-bad.svg");
        let e = write_stroboscope(&path, "x", &[0.4, 0.25], &[m], 5, StroboLayout::Overlay).unwrap_err();
        assert!(e.to_string().contains("sample 3"), "{e}");
        assert!(matches!(
            write_stroboscope(&path, "x", &[0.4], &[], 5, StroboLayout::Overlay),
            Err(PlotError::Empty { .. })
        ));
    }
}
