//! `pontryagin plot`: several CSV solutions overlaid in one grid of SVG panels. The SVG is
//! parsed back: one polyline per series per panel with one point per row, at pixel
//! positions proportional to the data; the scaled values of the library's figure; the
//! errors (file:line and column, no panic, no SVG).

// The binary these tests run needs the `cli` feature.
#![cfg(feature = "cli")]

mod cli_common;

use std::path::{Path, PathBuf};

use cli_common::{example, out_dir, run, stderr};
use pontryagin::report::overlay::{build_figure, parse_scale, read_series, OverlayInput, OverlaySpec, DEG_PER_RAD};
use pontryagin::report::CurveRole;

/// Stroke colours of the first two series (report::plot's palette) and of bounds.
const SERIES_0: &str = "#1F77B4";
const SERIES_1: &str = "#D62728";
const SERIES_2: &str = "#2CA02C";
const BOUND: &str = "#780000";

/// Writes `text` to `dir/name` and returns the path.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `t, q, w` with `n` rows of t = k/(n-1) * tf, q = a t, w = b t^2.
fn table(n: usize, tf: f64, a: f64, b: f64, extra: bool) -> String {
    let mut s = String::from(if extra { "t,q,w,extra\n" } else { "t,q,w\n" });
    for k in 0..n {
        let t = tf * k as f64 / (n - 1) as f64;
        s.push_str(&format!("{t},{},{}{}\n", a * t, b * t * t, if extra { ",7" } else { "" }));
    }
    s
}

/// The polylines of an SVG: (stroke colour, points in pixels).
fn polylines(svg: &str) -> Vec<(String, Vec<(i64, i64)>)> {
    svg.split("<polyline").skip(1).map(|el| {
        let attr = |name: &str| {
            let key = format!("{name}=\"");
            let start = el.find(&key).unwrap() + key.len();
            el[start..start + el[start..].find('"').unwrap()].to_owned()
        };
        let points = attr("points")
            .split_whitespace()
            .map(|p| {
                let (x, y) = p.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect();
        (attr("stroke"), points)
    })
    .collect()
}

fn extent(points: &[(i64, i64)]) -> ((i64, i64), (i64, i64)) {
    let xs = points.iter().map(|p| p.0);
    let ys = points.iter().map(|p| p.1);
    ((xs.clone().min().unwrap(), xs.max().unwrap()), (ys.clone().min().unwrap(), ys.max().unwrap()))
}

#[test]
fn two_files_one_polyline_per_series_per_panel_with_proportional_extents() {
    let dir = out_dir("cli-plot", "two");
    // a: t in [0, 1], 11 rows, q = t, w = 2 t^2; b: t in [0, 2], 21 rows, q = -t, w = t^2.
    let a = write(&dir, "a.csv", &table(11, 1.0, 1.0, 2.0, false));
    let b = write(&dir, "b.csv", &table(21, 2.0, -1.0, 1.0, true));
    let svg_path = dir.join("fig");
    let mut args: Vec<std::ffi::OsString> = vec!["plot".into(), a.into(), b.into()];
    args.extend(["--labels", "first,second", "--panels", "q,w", "--bounds", "w=:3", "--out"].map(Into::into));
    args.push(svg_path.into());
    let out = run(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(printed.contains("2 panels in 1 rows") && printed.contains("first (11 points), second (21 points)"), "{printed}");
    let svg = std::fs::read_to_string(dir.join("fig.svg")).expect("`.svg` appended to --out");
    let lines = polylines(&svg);
    let of = |colour: &str| -> Vec<&Vec<(i64, i64)>> { lines.iter().filter(|l| l.0 == colour).map(|l| &l.1).collect() };
    let (s0, s1) = (of(SERIES_0), of(SERIES_1));
    assert_eq!(s0.len(), 2, "series 0: one polyline in each of the 2 panels");
    assert_eq!(s1.len(), 2, "series 1: one polyline in each of the 2 panels");
    assert!(s0.iter().all(|p| p.len() == 11) && s1.iter().all(|p| p.len() == 21));
    for panel in 0..2 {
        let ((ax0, ax1), (ay0, ay1)) = extent(s0[panel]);
        let ((bx0, bx1), (by0, by1)) = extent(s1[panel]);
        // Common x axis: a ends at t = 1, half of b's t = 2.
        assert_eq!(ax0, bx0, "both start at t = 0");
        let ratio = (ax1 - ax0) as f64 / (bx1 - bx0) as f64;
        assert!((ratio - 0.5).abs() < 0.01, "panel {panel}: x extent ratio {ratio}");
        // y: q: a spans [0, 1], b [-2, 0] (ratio 1/2); w: a [0, 2], b [0, 4] (ratio 1/2).
        let ratio = (ay1 - ay0) as f64 / (by1 - by0) as f64;
        assert!((ratio - 0.5).abs() < 0.02, "panel {panel}: y extent ratio {ratio}");
    }
    // q: a rises (pixel y decreases) from the start, b falls; they start at the same pixel.
    assert_eq!(s0[0][0], s1[0][0]);
    assert!(s0[0][10].1 < s0[0][0].1 && s1[0][20].1 > s1[0][0].1);
    // The bound w <= 3 of the second panel: dashes at the pixel row 3/4 of the way from
    // w = 0 (the common start) to w = 4 (b's end).
    let (y0, y4) = (s1[1][0].1 as f64, s1[1][20].1 as f64);
    let dash_rows: Vec<i64> = of(BOUND).iter().filter(|p| p.len() == 2 && p[0].1 == p[1].1).map(|p| p[0].1).collect();
    let expected = y0 + 0.75 * (y4 - y0);
    assert!(dash_rows.iter().any(|&y| (y as f64 - expected).abs() <= 1.5), "bound rows {dash_rows:?}, expected {expected}");
    assert!(svg.contains("first") && svg.contains("second") && svg.contains("bound"), "legend");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn library_figure_has_the_scaled_values() {
    let dir = out_dir("cli-plot", "lib");
    let a = write(&dir, "a.csv", &table(5, 1.0, 1.0, 2.0, false));
    let b = write(&dir, "b.csv", &table(9, 2.0, -1.0, 1.0, true));
    let inputs =
        [OverlayInput { path: a, label: "a".into() }, OverlayInput { path: b, label: "b".into() }];
    let mut spec = OverlaySpec::default();
    spec.scales.extend(parse_scale("w=deg:deg/s").unwrap());
    spec.scales.extend(parse_scale("t=1000:ms").unwrap());
    let series = read_series(&inputs, &spec).unwrap();
    assert_eq!(series.len(), 2);
    let fig = build_figure(&series, &spec).unwrap();
    // Default layout: one row per common column (`extra` is only in b).
    let titles: Vec<Vec<&str>> = fig.rows.iter().map(|r| r.iter().map(|p| p.title.as_str()).collect()).collect();
    assert_eq!(titles, vec![vec!["q"], vec!["w [deg/s]"]]);
    assert_eq!(fig.legend, vec!["a", "b"]);
    assert_eq!(fig.title, "a vs b");
    let w = &fig.rows[1][0];
    assert_eq!(w.x_label, "t [ms]");
    assert_eq!(w.y_label, "deg/s");
    assert_eq!(w.curves.len(), 2);
    assert_eq!(w.curves[1].role, CurveRole::Series(1));
    // b: t = 0 .. 2 s in 9 rows -> 0 .. 2000 ms; w = t^2 rad/s -> 4 * 180/pi deg/s at the end.
    assert_eq!(w.curves[1].x.len(), 9);
    assert_eq!(w.curves[1].x[8], 2000.0);
    assert!((w.curves[1].y[8] - 4.0 * DEG_PER_RAD).abs() < 1e-12);
    assert!((w.curves[0].y[4] - 2.0 * DEG_PER_RAD).abs() < 1e-12);
    assert_eq!(fig.rows[0][0].curves[1].y[8], -2.0, "q is not scaled");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn split_column_makes_one_series_per_solution() {
    // The layout of examples/robots_direct.rs's tables.
    let dir = out_dir("cli-plot", "split");
    let text = "solution,t,q1,u1\nunconstrained,0,0,1\nunconstrained,0.5,1,1\nunconstrained,1,2,-1\n\
                constrained,0,0,1\nconstrained,0.6,0.5,1\nconstrained,1.2,2,-1\n";
    let f = write(&dir, "case.csv", text);
    let svg = dir.join("s.svg");
    let out = run(["plot".as_ref(), f.as_os_str(), "--split".as_ref(), "solution".as_ref(), "--out".as_ref(), svg.as_os_str()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(printed.contains("2 panels in 2 rows; unconstrained (3 points), constrained (3 points)"), "{printed}");
    let lines = polylines(&std::fs::read_to_string(&svg).unwrap());
    assert_eq!(lines.iter().filter(|l| l.0 == SERIES_0 && l.1.len() == 3).count(), 2);
    assert_eq!(lines.iter().filter(|l| l.0 == SERIES_1 && l.1.len() == 3).count(), 2);
    // With a file that has no split column (an indirect solution.csv beside the table):
    // one more series, named by its file's label.
    let single = write(&dir, "single.csv", "t,q1,u1\n0,0,1\n0.4,1,1\n0.8,1.5,0\n1.1,2,-1\n");
    let out = run([
        "plot".as_ref(), f.as_os_str(), single.as_os_str(), "--split".as_ref(), "solution".as_ref(),
        "--labels".as_ref(), "direct,indirect".as_ref(), "--out".as_ref(), svg.as_os_str(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(
        printed.contains("direct: unconstrained (3 points), direct: constrained (3 points), indirect (4 points)"),
        "{printed}"
    );
    let lines = polylines(&std::fs::read_to_string(&svg).unwrap());
    assert_eq!(lines.iter().filter(|l| l.0 == SERIES_2 && l.1.len() == 4).count(), 2);
    let err = fails(&dir, &[single.to_str().unwrap(), "--split", "solution"]);
    assert!(err.contains("single.csv: no column `solution`"), "{err}");
    // Without --split the text column is an error that suggests it.
    let out = run(["plot".as_ref(), f.as_os_str(), "--out".as_ref(), dir.join("x.svg").as_os_str()]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("case.csv:2: column `solution`: `unconstrained` is not a number") && err.contains("--split"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_solve_output_plots_every_column_by_default() {
    let dir = out_dir("cli-plot", "solve");
    let out = run(["solve".as_ref(), "--quiet".as_ref(), "--out".as_ref(), dir.as_os_str(), example("one_link_unconstrained.toml").as_os_str()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = dir.join("solution.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let columns = text.lines().next().unwrap().split(',').count();
    let rows = text.lines().count() - 1;
    let svg = dir.join("all.svg");
    let out = run(["plot".as_ref(), csv.as_os_str(), csv.as_os_str(), "--out".as_ref(), svg.as_os_str()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let lines = polylines(&std::fs::read_to_string(&svg).unwrap());
    // Every column but t is a panel; both copies of the file draw one polyline in each.
    for colour in [SERIES_0, SERIES_1] {
        let n = lines.iter().filter(|l| l.0 == colour && l.1.len() == rows).count();
        assert_eq!(n, columns - 1, "{colour}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `plot` with `args` in `dir`; asserts failure without panic and without an SVG, and
/// returns stderr.
fn fails(dir: &Path, args: &[&str]) -> String {
    let svg = dir.join("never.svg");
    let mut all: Vec<std::ffi::OsString> = vec!["plot".into()];
    all.extend(args.iter().map(|a| a.into()));
    all.extend(["--out".into(), svg.clone().into_os_string()]);
    let out = run(&all);
    let err = stderr(&out);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!svg.exists(), "an SVG was written for {args:?}");
    err
}

#[test]
fn bad_inputs_are_errors_naming_file_line_and_column() {
    let dir = out_dir("cli-plot", "errors");
    let good = write(&dir, "good.csv", &table(4, 1.0, 1.0, 1.0, false));
    let g = good.to_str().unwrap();
    let p = |name: &str, text: &str| write(&dir, name, text).to_str().unwrap().to_owned();
    let missing = dir.join("nope.csv");
    let err = fails(&dir, &[missing.to_str().unwrap()]);
    assert!(err.contains("cannot read") && err.contains("nope.csv"), "{err}");
    let err = fails(&dir, &[g, "--panels", "q,zz"]);
    assert!(err.contains("good.csv: no column `zz` (the file has: t, q, w)"), "{err}");
    let back = p("back.csv", "t,q\n0,1\n0.5,2\n0.4,3\n");
    let err = fails(&dir, &[&back]);
    assert!(err.contains("back.csv:4: `t` decreases (0.4 after 0.5)"), "{err}");
    let nan = p("nan.csv", "t,q,w\n0,1,2\n1,NaN,3\n");
    let err = fails(&dir, &[&nan]);
    assert!(err.contains("nan.csv:3: column `q` is NaN"), "{err}");
    // A NaN in a column that is not plotted does not matter.
    let out = run(["plot", &nan, "--panels", "w", "--out", dir.join("w.svg").to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = p("text.csv", "t,q\n0,1\n1,x1\n");
    let err = fails(&dir, &[&text]);
    assert!(err.contains("text.csv:3: column `q`: `x1` is not a number"), "{err}");
    let ragged = p("ragged.csv", "t,q\n0,1\n1\n");
    assert!(fails(&dir, &[&ragged]).contains("ragged.csv:3: 1 fields, but the header has 2 columns"));
    let one = p("one.csv", "t,q\n0,1\n");
    assert!(fails(&dir, &[&one]).contains("has 1 row(s); at least 2"));
    assert!(fails(&dir, &[&p("empty.csv", "")]).contains("empty file"));
    // Options.
    assert!(fails(&dir, &[g, g, "--labels", "a"]).contains("--labels: 1 label(s) for 2 file(s)"));
    assert!(fails(&dir, &[g, "--scale", "q"]).contains("expected NAMES=FACTOR[:UNIT]"));
    assert!(fails(&dir, &[g, "--scale", "q=abc"]).contains("`abc` is not a finite non-zero number"));
    assert!(fails(&dir, &[g, "--bounds", "q=3:1"]).contains("not below"));
    assert!(fails(&dir, &[g, "--panels", "q", "--bounds", "w=-1:1"]).contains("--bounds names column `w`, which is not plotted (plotted: q)"));
    assert!(fails(&dir, &[g, "--scale", "q=2", "--scale", "q=3"]).contains("scaled twice"));
    assert!(fails(&dir, &[g, "--panels", "q,,w"]).contains("empty column name"));
    assert!(fails(&dir, &[g, "--x", "time"]).contains("no column `time`"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--out` naming a folder (existing, or with a trailing `/`) writes `plot.svg` in it, not
/// `DIR/.svg` or `DIR.svg`; no staging file is left next to it.
#[test]
fn out_as_a_folder_gets_the_default_file_name() {
    let dir = out_dir("cli-plot", "folder");
    let a = write(&dir, "a.csv", &table(11, 1.0, 1.0, 2.0, false));
    let existing = dir.join("existing");
    std::fs::create_dir_all(&existing).unwrap();
    let fresh = format!("{}/", dir.join("fresh").display());
    for (out, expect) in [(existing.display().to_string(), existing.join("plot.svg")), (fresh, dir.join("fresh").join("plot.svg"))] {
        let r = run(["plot".as_ref(), a.as_os_str(), "--out".as_ref(), out.as_ref()]);
        assert!(r.status.success(), "{}", stderr(&r));
        assert!(expect.is_file(), "{} missing", expect.display());
        let left: Vec<_> = std::fs::read_dir(expect.parent().unwrap()).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(left.len(), 1, "{left:?}");
    }
    assert!(!dir.join("existing.svg").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Width and height of a PNG file (its IHDR chunk), after checking its signature.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

/// The size an SVG declares (`<svg width="W" height="H"`).
fn svg_size(path: &Path) -> (u32, u32) {
    let svg = std::fs::read_to_string(path).unwrap();
    let attr = |name: &str| svg.split(&format!("{name}=\"")).nth(1).unwrap().split('"').next().unwrap().parse().unwrap();
    (attr("width"), attr("height"))
}

#[test]
fn png_copies_have_twice_the_declared_size_of_their_svgs() {
    let dir = out_dir("plot", "png");
    let a = write(&dir, "a.csv", &table(40, 2.0, 1.0, 0.5, false));
    let fig = dir.join("fig.svg");
    let o = run(["plot".as_ref(), a.as_os_str(), "--panels".as_ref(), "q,w".as_ref(), "--out".as_ref(), fig.as_os_str(), "--png".as_ref(), "--quiet".as_ref()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (w, h) = svg_size(&fig);
    assert_eq!(png_size(&fig.with_extension("png")), (2 * w, 2 * h));
    // Every figure of `solve` gets its PNG.
    let out = dir.join("solve");
    let o = cli_common::subcommand("solve", "one_link.toml", &out, &["--quiet", "--png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut svgs = 0;
    for entry in std::fs::read_dir(&out).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|x| x == "svg") {
            let (w, h) = svg_size(&p);
            assert_eq!(png_size(&p.with_extension("png")), (2 * w, 2 * h), "{}", p.display());
            svgs += 1;
        }
    }
    assert!(svgs >= 4, "{svgs} figures");
}
