//! The layering of ARCHITECTURE.md, enforced on the source: every `crate::<layer>` (and,
//! in the binary, `pontryagin::<layer>`) path in `src/**/*.rs` must name a layer that the
//! file's own layer may know. Relative paths (`super::`, `self::`) stay inside a layer and
//! are not checked; comments are skipped (a doc link is not an import).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Which earlier layers a layer may know.
enum Knows {
    /// Every layer listed before it.
    Before,
    /// Only these (each listed before it).
    Only(&'static [&'static str]),
}

/// The layers, lowest first; a module may import only the layers its entry allows.
const LAYERS: &[(&str, Knows)] = &[
    // expr: symbolic expressions, differentiation, printing, simplification, tapes; knows nothing else
    ("expr", Knows::Only(&[])),
    // ocp: the optimal-control model and the reader of OCP files, built on expr
    ("ocp", Knows::Before),
    // bvp: the two-point BVP solver; knows nothing of optimal control (nor of expr)
    ("bvp", Knows::Only(&[])),
    // problem_file: BVP files (a model implementing bvp::BvpProblem) and the reader of either kind
    ("problem_file", Knows::Before),
    // homotopy: continuation; knows only bvp::solve and its own Family trait
    ("homotopy", Knows::Only(&["bvp"])),
    // indirect: OCP -> BVP (transformation chain, conditions, control law), run by homotopy
    ("indirect", Knows::Before),
    // direct: direct transcription of the same Ocp + IPOPT (verification)
    ("direct", Knows::Before),
    // sweep: families of problems solved in parallel, each from its neighbour's solution
    ("sweep", Knows::Before),
    // test_models: the paper's problems as values, for tests (#[doc(hidden)])
    ("test_models", Knows::Before),
    // report: output records, CSV/JSON writers, SVG plots
    ("report", Knows::Before),
    // compare: the analyses that run several solvers on one problem (compare, verify)
    ("compare", Knows::Before),
    // cli: the command line (src/cli/, src/main.rs) over the library
    ("cli", Knows::Before),
];

/// Fixtures that the tests of any layer may name (their own imports are checked).
const FIXTURES: &[&str] = &["test_models"];

/// Single names a layer may use from a later one: (file, text on the line). `homotopy` uses
/// the model's stage spacing `ocp::Spacing` (a plain enum: one vocabulary for the file's
/// stages and the step control), and nothing else of `ocp`.
const ALLOWED: &[(&str, &str)] = &[("src/homotopy/mod.rs", "pub use crate::ocp::Spacing;")];

/// The sources checked: this crate's `src/`, or the `src/` of the checkout named by the
/// environment variable `LAYERING_ROOT` (to check another branch without building it).
fn src_dir() -> PathBuf {
    let root = std::env::var_os("LAYERING_ROOT").map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from);
    root.join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
}

/// The layer of a file (path from the crate root): its top-level module (`src/<m>/..` or
/// `src/<m>.rs`); `main.rs` is the CLI; `lib.rs` (which only declares the modules) has none.
fn layer_of(rel: &Path) -> Option<String> {
    let first = rel.strip_prefix("src").ok()?.components().next()?.as_os_str().to_str()?.to_owned();
    match first.as_str() {
        "lib.rs" => None,
        "main.rs" => Some("cli".to_owned()),
        _ => Some(first.trim_end_matches(".rs").to_owned()),
    }
}

/// The line without a `//` comment (a `//` inside a string literal is kept).
fn code_of(line: &str) -> &str {
    let mut in_str = false;
    let bytes = line.as_bytes();
    for i in 0..bytes.len() {
        match bytes[i] {
            b'"' if i == 0 || bytes[i - 1] != b'\\' => in_str = !in_str,
            b'/' if !in_str && bytes.get(i + 1) == Some(&b'/') => return &line[..i],
            _ => {}
        }
    }
    line
}

/// The top-level modules a line names through `crate::` or `pontryagin::`, including
/// those of a group `crate::{a::X, b}`.
fn referenced(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    for root in ["crate::", "pontryagin::"] {
        let mut rest = code;
        while let Some(i) = rest.find(root) {
            let before = rest[..i].chars().next_back();
            let after = &rest[i + root.len()..];
            rest = after;
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue; // e.g. `my_crate::`
            }
            if let Some(group) = after.strip_prefix('{') {
                // top-level names of the group, up to its closing brace
                let mut depth = 0;
                let mut start = true;
                for (k, c) in group.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => break,
                        '}' => depth -= 1,
                        ',' if depth == 0 => start = true,
                        c if start && depth == 0 && (c.is_alphabetic() || c == '_') => {
                            let name: String =
                                group[k..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                            out.push(name);
                            start = false;
                        }
                        _ => {}
                    }
                }
            } else {
                let name: String = after.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                out.push(name);
            }
        }
    }
    out
}

fn position(name: &str) -> Option<usize> {
    LAYERS.iter().position(|(n, _)| *n == name)
}

/// Whether `layer` may import `target`.
fn may_know(layer: &str, target: &str) -> bool {
    let (Some(a), Some(b)) = (position(layer), position(target)) else { return false };
    if a == b {
        return true;
    }
    match &LAYERS[a].1 {
        Knows::Before => b < a,
        Knows::Only(list) => b < a && list.contains(&target),
    }
}

/// The crate root's re-exports (`pub use layer::{A, B};` in src/lib.rs), name -> layer, so
/// that `crate::Solver` counts as an import of `indirect`.
fn root_reexports(files: &[(String, String)]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let Some((_, lib)) = files.iter().find(|(rel, _)| rel == "src/lib.rs") else { return out };
    for stmt in lib.split(';') {
        let stmt = stmt.trim();
        let Some(rest) = stmt.strip_prefix("pub use ") else { continue };
        let Some((layer, names)) = rest.split_once("::") else { continue };
        let names = names.trim_start_matches('{').trim_end_matches('}');
        for name in names.split(',') {
            let name = name.trim().rsplit("::").next().unwrap_or("").trim();
            if !name.is_empty() {
                out.push((name.to_owned(), layer.trim().to_owned()));
            }
        }
    }
    out
}

/// Whether `code` opens a `crate::{` / `pontryagin::{` group that it does not close.
fn opens_group(code: &str) -> bool {
    let opened = ["crate::{", "pontryagin::{"].iter().any(|r| code.contains(r));
    opened && code.matches('{').count() > code.matches('}').count()
}

/// The imports that run against the order, as `file:line: layer -> target: text`. A
/// `use crate::{..}` group over several lines is read as one statement, reported at its
/// first line.
fn violations(files: &[(String, String)]) -> Vec<String> {
    let roots = root_reexports(files);
    let mut bad = Vec::new();
    for (rel, text) in files {
        let Some(layer) = layer_of(Path::new(rel)) else { continue };
        let lines: Vec<&str> = text.lines().collect();
        let mut n = 0;
        while n < lines.len() {
            let first = n;
            let mut code = code_of(lines[n]).to_owned();
            if opens_group(&code) {
                while code.matches('{').count() > code.matches('}').count() && n + 1 < lines.len() {
                    n += 1;
                    code.push(' ');
                    code.push_str(code_of(lines[n]));
                }
            }
            n += 1;
            for name in referenced(&code) {
                let target = roots.iter().find(|(r, _)| *r == name).map_or(name, |(_, l)| l.clone());
                if position(&target).is_none() || may_know(&layer, &target) || FIXTURES.contains(&target.as_str()) {
                    continue; // not a layer (e.g. `crate::Error`), or allowed
                }
                if ALLOWED.iter().any(|(f, t)| f == rel && code.contains(t)) {
                    continue;
                }
                bad.push(format!("{rel}:{}: {layer} imports {target}: {}", first + 1, lines[first].trim()));
            }
        }
    }
    bad
}

fn sources() -> Vec<(String, String)> {
    let src = src_dir();
    let mut paths = Vec::new();
    rust_files(&src, &mut paths);
    paths
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(src.parent().expect("src has a parent")).expect("under src");
            let rel = rel.to_string_lossy().replace('\\', "/");
            (rel, std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        })
        .collect()
}

#[test]
fn no_import_runs_back_up_a_layer() {
    let bad = violations(&sources());
    assert!(bad.is_empty(), "imports against the layer order of ARCHITECTURE.md:\n{}", bad.join("\n"));
}

#[test]
fn every_top_level_module_has_a_layer() {
    let mut modules = BTreeSet::new();
    for entry in std::fs::read_dir(src_dir()).expect("src/") {
        let path = entry.expect("an entry").path();
        let name = path.file_name().and_then(|n| n.to_str()).expect("a name").to_owned();
        if name == "lib.rs" || name == "main.rs" {
            continue;
        }
        if path.is_dir() || name.ends_with(".rs") {
            modules.insert(name.trim_end_matches(".rs").to_owned());
        }
    }
    let missing: Vec<&String> = modules.iter().filter(|m| position(m).is_none()).collect();
    assert!(missing.is_empty(), "modules without a place in LAYERS: {missing:?}");
}

/// The checker itself: a made-up file of each kind of reference.
#[test]
fn the_checker_finds_each_kind_of_reference() {
    let files = vec![
        ("src/ocp/x.rs".to_owned(), "use crate::bvp::BvpProblem;\n".to_owned()),
        ("src/bvp/y.rs".to_owned(), "use crate::{bvp::Mesh, ocp::Ocp};\n// crate::indirect in a comment\n".to_owned()),
        ("src/homotopy/z.rs".to_owned(), "fn f(_: &crate::expr::Expr) {}\nuse crate::bvp::solve;\n".to_owned()),
        ("src/indirect/w.rs".to_owned(), "use crate::{homotopy, ocp::{Ocp, Horizon}};\n".to_owned()),
        ("src/main.rs".to_owned(), "use pontryagin::report::write_json;\n".to_owned()),
        ("src/expr/v.rs".to_owned(), "use crate::{\n    expr::Expr,\n    ocp::Ocp,\n};\n".to_owned()),
        ("src/bvp/u.rs".to_owned(), "use crate::Solver;\n".to_owned()),
        ("src/lib.rs".to_owned(), "pub use indirect::{ScheduleChoice, Solver};\n".to_owned()),
    ];
    let bad = violations(&files);
    assert_eq!(
        bad,
        vec![
            "src/ocp/x.rs:1: ocp imports bvp: use crate::bvp::BvpProblem;",
            "src/bvp/y.rs:1: bvp imports ocp: use crate::{bvp::Mesh, ocp::Ocp};",
            "src/homotopy/z.rs:1: homotopy imports expr: fn f(_: &crate::expr::Expr) {}",
            "src/expr/v.rs:1: expr imports ocp: use crate::{",
            "src/bvp/u.rs:1: bvp imports indirect: use crate::Solver;",
        ]
    );
}
