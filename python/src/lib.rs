//! `pontryagin._native`: the extension module under the Python package `pontryagin`
//! (python/pontryagin/__init__.py wraps it). Problems arrive as the text of a problem file
//! (the Python layer reads a path, or turns a dict into JSON); results leave as plain
//! Python values (dicts, lists, floats, strings), which the Python layer turns into numpy
//! arrays and its `Solution` type, so that they pickle (Dask moves them between processes).
//! Every solve runs with the GIL released; errors are Python exceptions carrying the
//! library's located message (`file:line:column`, the variable, the time `t`).

use std::path::Path;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use pontryagin::bvp::{self, BvpGuess, BvpSettings};
use pontryagin::indirect::derive::{derive_report_ocp, DeriveOptions, Family};
use pontryagin::indirect::{solve_ocp, solve_ocp_from, solve_scop, OcpGuess, OcpSolution};
use pontryagin::ocp::{GuessSpec, Ocp, SettingsOverlay};
use pontryagin::problem_file::{parse_problem_with_solver, BvpFile, Problem, ProblemFile};
use pontryagin::report::guess::read_guess_csv;
use pontryagin::report::solve::{scop_summary, SolveSummary};
use pontryagin::report::sweep::SweepRow;
use pontryagin::report::BvpSummary;
use pontryagin::sweep::{self as sweeps, SweepAxis, SweepOptions, SweepPoint};
use pontryagin::{ScheduleChoice, SolveSettings};

pyo3::create_exception!(_native, ProblemError, PyValueError, "A problem that cannot be read or set up; the message names the place (file:line:column, the variable).");
pyo3::create_exception!(_native, SolverError, pyo3::exceptions::PyRuntimeError, "The solver could not start or run (invalid settings, a guess that does not fit).");

/// A Rust error as a `ProblemError` with its message.
fn problem_err(e: impl std::fmt::Display) -> PyErr {
    ProblemError::new_err(e.to_string())
}

/// A problem's text as TOML: the text itself, or (`format == "json"`) a JSON object of the
/// same shape written as TOML (the Python layer sends a dict that way): each top-level
/// table as `[name]` (an array of tables as `[[name]]` blocks), everything below it inline,
/// as the problem files are written by hand. (The `toml` crate's writer puts nested
/// tables under dotted headers, whose keys the file reader cannot borrow.)
fn toml_text(text: &str, format: &str) -> PyResult<String> {
    if format != "json" {
        return Ok(text.to_owned());
    }
    let value: serde_json::Value = serde_json::from_str(text).map_err(problem_err)?;
    let serde_json::Value::Object(top) = value else {
        return Err(problem_err("the problem dict must map table names to tables"));
    };
    let mut out = String::new();
    let mut path = Vec::new();
    // Top-level values first (they belong before any header), then the tables.
    for (k, v) in &top {
        if !matches!(v, serde_json::Value::Object(_)) && !is_table_array(v) {
            path.push(k.clone());
            out.push_str(&format!("{} = {}\n", toml_key(k), inline(v, &mut path)?));
            path.pop();
        }
    }
    for (k, v) in &top {
        path.push(k.clone());
        match v {
            serde_json::Value::Object(m) => {
                out.push_str(&format!("\n[{}]\n", toml_key(k)));
                write_entries(&mut out, m, &mut path)?;
            }
            serde_json::Value::Array(items) if is_table_array(v) => {
                for (i, item) in items.iter().enumerate() {
                    out.push_str(&format!("\n[[{}]]\n", toml_key(k)));
                    path.push(i.to_string());
                    if let serde_json::Value::Object(m) = item {
                        write_entries(&mut out, m, &mut path)?;
                    }
                    path.pop();
                }
            }
            _ => {}
        }
        path.pop();
    }
    Ok(out)
}

/// A non-empty array of objects (written as `[[name]]` blocks at the top level).
fn is_table_array(v: &serde_json::Value) -> bool {
    matches!(v, serde_json::Value::Array(a) if !a.is_empty() && a.iter().all(serde_json::Value::is_object))
}

/// `key = value` lines of a table's entries, the values inline.
fn write_entries(out: &mut String, m: &serde_json::Map<String, serde_json::Value>, path: &mut Vec<String>) -> PyResult<()> {
    for (k, v) in m {
        path.push(k.clone());
        out.push_str(&format!("{} = {}\n", toml_key(k), inline(v, path)?));
        path.pop();
    }
    Ok(())
}

/// A bare key where TOML allows one, else a quoted key.
fn toml_key(k: &str) -> String {
    if !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        k.to_owned()
    } else {
        serde_json::Value::String(k.to_owned()).to_string()
    }
}

/// A value as inline TOML; `None` (JSON null) is an error naming its key path.
fn inline(v: &serde_json::Value, path: &mut Vec<String>) -> PyResult<String> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => return Err(problem_err(format!("the problem dict has None at `{}`; leave the key out instead", path.join(".")))),
        Value::Bool(b) => b.to_string(),
        // A JSON string is a TOML basic string, but for DEL, which TOML wants escaped.
        Value::String(_) => v.to_string().replace('\u{7f}', "\\u007F"),
        Value::Number(n) => {
            let t = n.to_string();
            // a float keeps a decimal point or exponent (TOML tells integers from floats)
            if n.is_f64() && !t.contains(['.', 'e', 'E']) { format!("{t}.0") } else { t }
        }
        Value::Array(items) => {
            let mut parts = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                path.push(i.to_string());
                parts.push(inline(item, path)?);
                path.pop();
            }
            format!("[{}]", parts.join(", "))
        }
        // The Python layer's spelling of a non-finite float, which JSON cannot carry.
        Value::Object(m) if m.len() == 1 && m.contains_key("$float") => match m["$float"].as_str() {
            Some(f @ ("nan" | "inf" | "-inf")) => f.to_owned(),
            _ => return Err(problem_err(format!("a bad non-finite value at `{}`", path.join(".")))),
        },
        Value::Object(m) => {
            let mut parts = Vec::with_capacity(m.len());
            for (k, item) in m {
                path.push(k.clone());
                parts.push(format!("{} = {}", toml_key(k), inline(item, path)?));
                path.pop();
            }
            format!("{{ {} }}", parts.join(", "))
        }
    })
}

/// Reads a problem file's text (`name` is used in error locations; a `[guess]` file is
/// found relative to `base`).
fn read(name: &str, text: &str, format: &str, base: Option<&str>) -> PyResult<ProblemFile> {
    let text = toml_text(text, format)?;
    let mut f = parse_problem_with_solver(name, &text, &SolveSettings::check_overlay).map_err(problem_err)?;
    if let Some(base) = base {
        f.guess = f.guess.map(|g| g.relative_to(Path::new(base)));
    }
    Ok(f)
}

/// The optimal control problem of a file, or a `ProblemError` for a plain BVP file.
fn read_ocp(name: &str, text: &str, format: &str, base: Option<&str>) -> PyResult<(Ocp, SettingsOverlay, Option<GuessSpec>)> {
    let f = read(name, text, format, base)?;
    match f.problem {
        Problem::Ocp(o) => Ok((*o, f.solver, f.guess)),
        Problem::Bvp(_) => Err(ProblemError::new_err(format!("{name} is a plain BVP ([bvp]); solve it with pontryagin.solve_bvp"))),
    }
}

/// Generates [`overlay_from`], the keyword settings of `solve` and `sweep`, one per knob
/// of `pontryagin::solver_knobs!` (the keys of a file's `[solver]` table).
macro_rules! overlay_reader {
    ($( $(#[doc = $doc:literal])* $key:ident : $ty:ty => $($t0:ident $(. $tn:ident)*),+ ; )*) => {
        /// The settings in `kwargs` (the `[solver]` keys); an unknown key is a `TypeError`
        /// naming it and the known ones, a value of the wrong type a `TypeError` naming
        /// its key.
        fn overlay_from(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<SettingsOverlay> {
            let mut o = SettingsOverlay::default();
            let Some(kwargs) = kwargs else { return Ok(o) };
            for (k, v) in kwargs.iter() {
                let key: String = k.extract()?;
                match key.as_str() {
                    $( stringify!($key) => {
                        o.$key = Some(v.extract::<$ty>().map_err(|_| PyTypeError::new_err(format!(
                            "setting `{}` must be {}, got {}", key, kind_of(stringify!($ty)), v.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                        )))?);
                    } )*
                    _ => {
                        let hint = pontryagin::ocp::suggest::suggest(&key, SettingsOverlay::KEYS.iter().copied())
                            .map_or_else(String::new, |s| format!("; did you mean `{s}`?"));
                        return Err(PyTypeError::new_err(format!(
                            "unknown setting `{key}`{hint} (the settings are the [solver] keys: {})", SettingsOverlay::KEYS.join(", ")
                        )));
                    }
                }
            }
            Ok(o)
        }
    };
}

pontryagin::solver_knobs!(overlay_reader);

/// A knob's type in words.
fn kind_of(ty: &str) -> &'static str {
    match ty {
        "f64" => "a number",
        "usize" => "a whole number >= 0",
        _ => "a value of another type",
    }
}

/// Python's pending signal (Ctrl-C: `KeyboardInterrupt`) checked between continuation
/// steps; the first one stops the run and is raised after it.
#[derive(Default)]
struct Signals {
    raised: std::sync::Mutex<Option<PyErr>>,
}

impl pontryagin::SolveObserver for Signals {
    fn interrupted(&self) -> bool {
        let mut slot = self.raised.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if slot.is_none() {
            *slot = Python::attach(|py| py.check_signals().err());
        }
        slot.is_some()
    }
}

impl Signals {
    /// The signal's exception, if one stopped the run.
    fn take(self) -> Option<PyErr> {
        self.raised.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// The settings of a run: defaults, the file's `[solver]`, the keywords, in increasing
/// precedence; an invalid combination is a `ValueError` naming the keys.
fn settings(kwargs: Option<&Bound<'_, PyDict>>, file: &SettingsOverlay) -> PyResult<SolveSettings> {
    let s = SolveSettings::default().overlaid(&overlay_from(kwargs)?.or(file));
    s.validate().map_err(|e| PyValueError::new_err(format!("invalid solver settings (keywords over the file's [solver]): {e}")))?;
    Ok(s)
}

/// The schedule named `name` (checked against the file), or the problem's default.
fn schedule(ocp: &Ocp, name: Option<&str>) -> PyResult<ScheduleChoice> {
    if let Some(n) = name {
        if ocp.homotopy.schedule(n).is_none() {
            let known: Vec<&str> = ocp.homotopy.schedules.iter().map(|s| s.name.as_str()).collect();
            return Err(PyValueError::new_err(format!("no homotopy schedule named `{n}` (the problem has: {})", if known.is_empty() { "none".into() } else { known.join(", ") })));
        }
    }
    Ok(ScheduleChoice::from_flag(name))
}

/// What every solve needs from its arguments: the problem, the settings (keywords over the
/// file's `[solver]`), the schedule, and the file's `[guess]`.
struct Prepared {
    ocp: Ocp,
    settings: SolveSettings,
    schedule: ScheduleChoice,
    file_guess: Option<GuessSpec>,
}

/// Reads the problem and checks the keywords and the schedule against it.
fn prepare(name: &str, text: &str, format: &str, base: Option<&str>, schedule_name: Option<&str>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Prepared> {
    let (ocp, file_solver, file_guess) = read_ocp(name, text, format, base)?;
    let settings = settings(kwargs, &file_solver)?;
    let schedule = schedule(&ocp, schedule_name)?;
    Ok(Prepared { ocp, settings, schedule, file_guess })
}

/// Rows of `rows` as columns: `out[i][k] = rows[k][i]` (the layout of scipy's `y`).
fn columns(rows: &[Vec<f64>], n: usize) -> Vec<Vec<f64>> {
    (0..n).map(|i| rows.iter().map(|r| r.get(i).copied().unwrap_or(f64::NAN)).collect()).collect()
}

/// A solution as a dict of plain values (the Python `Solution` reads it), with the
/// summary.json of its run.
fn solution_dict<'py>(py: Python<'py>, sol: &OcpSolution, summary: &SolveSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (ns, nu) = (sol.state_names.len(), sol.control_names.len());
    d.set_item("t", &sol.t)?;
    d.set_item("x", columns(&sol.states, ns))?;
    d.set_item("u", columns(&sol.controls, nu))?;
    d.set_item("costates", columns(&sol.costates, ns))?;
    d.set_item("rates", columns(&sol.rates, 2 * ns))?;
    d.set_item("multipliers", columns(&sol.multipliers, sol.multiplier_names.len()))?;
    d.set_item("H", &sol.hamiltonian)?;
    d.set_item("state_names", &sol.state_names)?;
    d.set_item("control_names", &sol.control_names)?;
    d.set_item("multiplier_names", &sol.multiplier_names)?;
    d.set_item("summary_json", serde_json::to_string(summary).map_err(problem_err)?)?;
    Ok(d)
}

/// A guess from a dict of the Python `Solution` (`t`, `x`, `costates`, `u` by the
/// names in it, `parameters`, `boundary_multipliers`).
fn guess_from_dict(d: &Bound<'_, PyDict>) -> PyResult<OcpGuess> {
    let get = |k: &str| d.get_item(k).ok().flatten();
    let t: Vec<f64> = get("t").ok_or_else(|| PyValueError::new_err("a guess needs `t`"))?.extract()?;
    let mut g = OcpGuess { t, columns: Vec::new(), parameters: Vec::new(), boundary_multipliers: Vec::new(), source: "a Python solution".into() };
    let names = |k: &str| -> PyResult<Vec<String>> { get(k).map_or_else(|| Ok(Vec::new()), |v| v.extract()) };
    let (states, controls) = (names("state_names")?, names("control_names")?);
    for (key, prefix, names) in [("x", "", &states), ("costates", "lambda_", &states), ("u", "", &controls)] {
        if let Some(v) = get(key) {
            let cols: Vec<Vec<f64>> = v.extract()?;
            for (n, c) in names.iter().zip(cols) {
                if c.len() != g.t.len() {
                    return Err(PyValueError::new_err(format!("guess column `{prefix}{n}` has {} values for {} times", c.len(), g.t.len())));
                }
                g.columns.push((format!("{prefix}{n}"), c));
            }
        }
    }
    for (key, out) in [("parameters", &mut g.parameters), ("boundary_multipliers", &mut g.boundary_multipliers)] {
        if let Some(v) = get(key) {
            let m: std::collections::BTreeMap<String, f64> = v.extract()?;
            out.extend(m);
        }
    }
    Ok(g)
}

/// The guess a solve starts from: the keyword (a dict of a `Solution`, or a CSV path),
/// else the file's `[guess]`.
fn guess_of(ocp: &Ocp, given: Option<&Bound<'_, PyAny>>, file: Option<GuessSpec>) -> PyResult<Option<OcpGuess>> {
    if let Some(g) = given {
        if let Ok(d) = g.cast::<PyDict>() {
            return guess_from_dict(d).map(Some);
        }
        let path: std::path::PathBuf = g.extract().map_err(|_| PyTypeError::new_err("guess must be a Solution, or the path of a CSV table"))?;
        return read_guess_csv(&path).map(Some).map_err(|e| SolverError::new_err(format!("guess: {e}")));
    }
    match file {
        Some(GuessSpec::Table { path }) => read_guess_csv(&path).map(Some).map_err(|e| SolverError::new_err(format!("[guess] {e}"))),
        Some(GuessSpec::Formulas { nodes, values }) => OcpGuess::from_formulas(ocp, nodes, &values).map(Some).map_err(|e| SolverError::new_err(e.to_string())),
        None => Ok(None),
    }
}

/// Solves an optimal control problem; returns the solution dict (see `solution_dict`).
#[pyfunction]
#[pyo3(signature = (name, text, format, base, schedule_name=None, guess=None, **kwargs))]
#[allow(clippy::too_many_arguments)] // the problem's source, and the solve's keywords
fn solve<'py>(
    py: Python<'py>,
    name: &str,
    text: &str,
    format: &str,
    base: Option<&str>,
    schedule_name: Option<&str>,
    guess: Option<&Bound<'py, PyAny>>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let Prepared { ocp, settings, schedule, file_guess } = prepare(name, text, format, base, schedule_name, kwargs)?;
    if ocp.state_constraints.iter().any(|s| s.method == pontryagin::StateConstraintMethod::Scop) {
        // SCOP, as `pontryagin solve` runs it (a guess does not apply).
        let start = std::time::Instant::now();
        let scop = py.detach(|| solve_scop(&ocp, &settings, &schedule)).map_err(|e| SolverError::new_err(format!("{name}: {e}")))?;
        let (run, summary) = scop_summary(&ocp, &scop, settings.scop.tol, start.elapsed().as_secs_f64()).map_err(|e| SolverError::new_err(format!("{name}: {e}")))?;
        let Some(sol) = run.solution.as_ref() else { return Err(SolverError::new_err(format!("{name}: SCOP returned no solution"))) };
        return solution_dict(py, sol, &summary);
    }
    let guess = guess_of(&ocp, guess, file_guess)?;
    let start = std::time::Instant::now();
    let mut signals = Signals::default();
    let run = py.detach(|| match &guess {
        Some(g) => solve_ocp_from(&ocp, &settings, &schedule, g, Some(&mut signals)),
        None => solve_ocp(&ocp, &settings, &schedule, Some(&mut signals)),
    });
    if let Some(e) = signals.take() {
        return Err(e);
    }
    let run = run.map_err(|e| SolverError::new_err(format!("{name}: {e}")))?;
    let wall = start.elapsed().as_secs_f64();
    let Some(sol) = run.solution.as_ref() else {
        return Err(SolverError::new_err(format!("{name}: no continuation step converged: {}", pontryagin::report::solve::no_solution_reason(&run.status, &ocp))));
    };
    solution_dict(py, sol, &SolveSummary::new(&ocp, &run, sol, wall))
}

/// scipy's status code of a BVP status: 0 converged, 1 the node limit, 2 a singular
/// Jacobian, 3 anything else (scipy: "the solver was unable to satisfy the tolerance").
fn scipy_status(s: &bvp::BvpStatus) -> u8 {
    match s {
        bvp::BvpStatus::Converged => 0,
        bvp::BvpStatus::MaxNodes => 1,
        bvp::BvpStatus::SingularJacobian => 2,
        _ => 3,
    }
}

/// Solves a plain BVP file; `mesh`, `y` (one row per variable) and `p` replace the file's
/// guess where given, `tol`, `bc_tol`, `max_nodes` its settings.
#[pyfunction]
#[pyo3(signature = (name, text, mesh=None, y=None, p=None, tol=None, bc_tol=None, max_nodes=None))]
#[allow(clippy::too_many_arguments)] // scipy's solve_bvp arguments
fn solve_bvp<'py>(
    py: Python<'py>,
    name: &str,
    text: &str,
    mesh: Option<Vec<f64>>,
    y: Option<Vec<Vec<f64>>>,
    p: Option<Vec<f64>>,
    tol: Option<f64>,
    bc_tol: Option<f64>,
    max_nodes: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let f = read(name, text, "toml", None)?;
    let BvpFile { model, settings } = match f.problem {
        Problem::Bvp(b) => *b,
        Problem::Ocp(_) => return Err(ProblemError::new_err(format!("{name} is an optimal control problem ([ocp]); solve it with pontryagin.solve"))),
    };
    let mut s: BvpSettings = settings;
    if let Some(t) = tol {
        s.tol = t;
        s.bc_tol = t;
    }
    if let Some(t) = bc_tol {
        s.bc_tol = t;
    }
    if let Some(m) = max_nodes {
        s.max_nodes = m;
    }
    let mut guess: BvpGuess = model.initial_guess();
    let n = model.variables.len();
    if let Some(mesh) = mesh {
        let [a, b] = model.interval;
        let near = |u: f64, v: f64| (u - v).abs() <= 1e-12 * (1.0 + v.abs());
        if mesh.len() < 2 || !near(mesh[0], a) || !near(mesh[mesh.len() - 1], b) {
            return Err(PyValueError::new_err(format!(
                "solve_bvp: the mesh x must run over the file's interval [{a}, {b}] (it runs from {} to {})",
                mesh.first().copied().unwrap_or(f64::NAN),
                mesh.last().copied().unwrap_or(f64::NAN)
            )));
        }
        let y = y.ok_or_else(|| PyValueError::new_err("solve_bvp: a mesh `x` needs its guess `y` (one row per variable)"))?;
        if y.len() != n || y.iter().any(|r| r.len() != mesh.len()) {
            return Err(PyValueError::new_err(format!("solve_bvp: y must have shape ({n}, {}), one row per variable ({})", mesh.len(), model.variables.join(", "))));
        }
        let flat: Vec<f64> = (0..mesh.len()).flat_map(|k| y.iter().map(move |r| r[k])).collect();
        guess = BvpGuess::new(mesh, flat, guess.p.clone());
    }
    if let Some(p) = p {
        if p.len() != model.parameters.len() {
            return Err(PyValueError::new_err(format!("solve_bvp: p has {} values for {} parameters ({})", p.len(), model.parameters.len(), model.parameters.join(", "))));
        }
        guess = guess.with_params(&p);
    }
    // The model holds its scratch in a RefCell: moved into the detached closure and back.
    let (sol, model) = py.detach(move || (bvp::solve(&model, &guess, &s, None), model));
    let sol = sol.map_err(|e| SolverError::new_err(format!("{name}: cannot start the solver: {e}")))?;
    let d = PyDict::new(py);
    let m = sol.mesh.len();
    let by_var = |flat: &[f64]| -> Vec<Vec<f64>> { (0..n).map(|i| (0..m).map(|k| flat[k * n + i]).collect()).collect() };
    d.set_item("x", &sol.mesh)?;
    d.set_item("y", by_var(&sol.y))?;
    d.set_item("yp", by_var(&sol.yp))?;
    d.set_item("p", &sol.p)?;
    d.set_item("rms_residuals", &sol.rms_residual)?;
    d.set_item("status", scipy_status(&sol.status))?;
    let summary = BvpSummary::new(&model.name, &sol, &model.variables, &model.parameters);
    d.set_item("message", &summary.message)?;
    // scipy's niter counts the meshes solved (refinement iterations), not Newton steps.
    d.set_item("niter", sol.stats.mesh_refinements + 1)?;
    d.set_item("newton_iterations", sol.stats.newton_iterations)?;
    d.set_item("success", sol.status.is_converged())?;
    d.set_item("variables", &model.variables)?;
    d.set_item("parameters", &model.parameters)?;
    d.set_item("summary_json", serde_json::to_string(&summary).map_err(problem_err)?)?;
    Ok(d)
}

/// The derived necessary conditions as text (or a LaTeX fragment).
#[pyfunction]
#[pyo3(signature = (name, text, format, latex=false, homotopy=false))]
fn derive(name: &str, text: &str, format: &str, latex: bool, homotopy: bool) -> PyResult<String> {
    let (ocp, _, _) = read_ocp(name, text, format, None)?;
    let options = DeriveOptions { family: if homotopy { Family::Homotopy } else { Family::Target }, ..DeriveOptions::default() };
    let report = derive_report_ocp(&ocp, options).map_err(|e| problem_err(format!("{name}: {e}")))?;
    Ok(if latex { report.to_latex() } else { report.to_string() })
}

/// Checks a sweep's problem, keywords, schedule and axes without solving (what `sweep`
/// checks first; the Dask path runs it before it submits any task).
#[pyfunction]
#[pyo3(signature = (name, text, format, base, axes, schedule_name=None, **kwargs))]
fn check_sweep(name: &str, text: &str, format: &str, base: Option<&str>, axes: Vec<(String, Vec<f64>)>, schedule_name: Option<&str>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    let Prepared { ocp, .. } = prepare(name, text, format, base, schedule_name, kwargs)?;
    let axes: Vec<SweepAxis> = axes.into_iter().map(|(name, values)| SweepAxis { name, values }).collect();
    sweeps::targets(&ocp, &axes).map(|_| ()).map_err(problem_err)
}

/// The grid's points in solving order (`pontryagin::sweep::snake_order`).
#[pyfunction]
fn sweep_order(sizes: Vec<usize>) -> Vec<usize> {
    sweeps::snake_order(&sizes)
}

/// Set when Python has a pending signal: the sweep's workers start no further point.
#[derive(Default)]
struct StopFlag(std::sync::atomic::AtomicBool);

impl sweeps::SweepObserver for StopFlag {
    fn interrupted(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::SeqCst)
    }
}

/// Polling interval of the signal check while a sweep runs.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// Runs `work` on a thread of its own while this (Python's) thread, without the GIL
/// between checks, looks for a pending signal every [`SIGNAL_POLL`]: Python signals reach
/// only its main thread, never the sweep's workers. On one (Ctrl-C) it sets `stop`, so
/// that no further point starts, waits for the points under way, and returns the signal's
/// exception.
fn watch_signals<T: Send>(py: Python<'_>, stop: &StopFlag, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    let mut raised = None;
    let out = py.detach(|| {
        std::thread::scope(|s| {
            let handle = s.spawn(work);
            while !handle.is_finished() {
                std::thread::sleep(SIGNAL_POLL);
                if raised.is_none() {
                    raised = Python::attach(|py| py.check_signals().err());
                    if raised.is_some() {
                        stop.0.store(true, std::sync::atomic::Ordering::SeqCst);
                    }
                }
            }
            handle.join()
        })
    });
    match (raised, out) {
        (Some(e), _) => Err(e),
        (None, Ok(v)) => Ok(v),
        (None, Err(_)) => Err(SolverError::new_err("internal error: the sweep's thread panicked (a bug; please report it)")),
    }
}

/// A point of a sweep as `(row dict, solution dict or None)`.
fn point_result<'py>(py: Python<'py>, ocp: &Ocp, targets: &[sweeps::SweepTarget], names: &[String], p: &SweepPoint) -> PyResult<(Bound<'py, PyDict>, Option<Bound<'py, PyDict>>)> {
    // The row's status uses the point's own problem (its bounds at the point's values).
    let own = sweeps::apply(ocp, targets, &p.values).unwrap_or_else(|_| ocp.clone());
    let row = SweepRow::new(&own, names, p);
    let json = serde_json::to_string(&row).map_err(problem_err)?;
    let row = py.import("json")?.call_method1("loads", (json,))?.cast_into::<PyDict>()?;
    let sol = match p.run().and_then(|r| r.solution.as_ref().map(|s| (r, s))) {
        Some((run, s)) => Some(solution_dict(py, s, &SolveSummary::new(&own, run, s, p.wall_time_s))?),
        None => None,
    };
    Ok((row, sol))
}

/// The `(row, solution)` list of solved sweep points over the names `names`.
fn point_results<'py>(py: Python<'py>, ocp: &Ocp, names: &[String], points: &[SweepPoint]) -> PyResult<Bound<'py, PyList>> {
    let targets: Vec<_> = names.iter().map(|n| sweeps::target(ocp, n)).collect::<Result<_, _>>().map_err(problem_err)?;
    let out = PyList::empty(py);
    for p in points {
        out.append(point_result(py, ocp, &targets, names, p)?)?;
    }
    Ok(out)
}

/// Solves a sweep on `workers` threads (0: one per core); returns the list of
/// `(row, solution)` by grid index and the wall time.
#[pyfunction]
#[pyo3(signature = (name, text, format, base, axes, workers=0, warm_start=true, schedule_name=None, **kwargs))]
#[allow(clippy::too_many_arguments)] // the problem, the grid and the solve's keywords
fn sweep<'py>(
    py: Python<'py>,
    name: &str,
    text: &str,
    format: &str,
    base: Option<&str>,
    axes: Vec<(String, Vec<f64>)>,
    workers: usize,
    warm_start: bool,
    schedule_name: Option<&str>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyList>, usize, f64)> {
    let Prepared { ocp, settings, schedule, .. } = prepare(name, text, format, base, schedule_name, kwargs)?;
    let axes: Vec<SweepAxis> = axes.into_iter().map(|(name, values)| SweepAxis { name, values }).collect();
    let options = SweepOptions { workers, warm_start };
    let stop = StopFlag::default();
    let result = watch_signals(py, &stop, || sweeps::sweep(&ocp, &settings, &schedule, &axes, &options, Some(&stop)))?.map_err(problem_err)?;
    let names: Vec<String> = axes.iter().map(|a| a.name.clone()).collect();
    Ok((point_results(py, &ocp, &names, &result.points)?, result.workers, result.wall_time_s))
}

/// One worker's share of a sweep (`pontryagin::sweep::solve_points`): `points` as
/// `(grid index, values)` in order, each from the last converged one.
#[pyfunction]
#[pyo3(signature = (name, text, format, base, names, points, warm_start=true, worker=0, schedule_name=None, **kwargs))]
#[allow(clippy::too_many_arguments)] // the problem, the points and the solve's keywords
fn solve_points<'py>(
    py: Python<'py>,
    name: &str,
    text: &str,
    format: &str,
    base: Option<&str>,
    names: Vec<String>,
    points: Vec<(usize, Vec<f64>)>,
    warm_start: bool,
    worker: usize,
    schedule_name: Option<&str>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyList>> {
    let Prepared { ocp, settings, schedule, .. } = prepare(name, text, format, base, schedule_name, kwargs)?;
    let stop = StopFlag::default();
    let solved = watch_signals(py, &stop, || sweeps::solve_points(&ocp, &settings, &schedule, &names, &points, warm_start, worker, Some(&stop)))?.map_err(problem_err)?;
    point_results(py, &ocp, &names, &solved)
}

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ProblemError", m.py().get_type::<ProblemError>())?;
    m.add("SolverError", m.py().get_type::<SolverError>())?;
    m.add("SETTINGS", SettingsOverlay::KEYS.to_vec())?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(solve_bvp, m)?)?;
    m.add_function(wrap_pyfunction!(derive, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_order, m)?)?;
    m.add_function(wrap_pyfunction!(check_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(solve_points, m)?)?;
    Ok(())
}
