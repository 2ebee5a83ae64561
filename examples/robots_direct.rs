//! Direct solutions (Hermite–Simpson collocation + IPOPT) of the robot examples: the numbers
//! recorded in docs/robots.md.
//!
//! ```text
//! cargo run --release --features ipopt --example robots_direct [-- OUT_DIR]
//! ```
//! Prints, for the two-link TOCP (paper sec. 5.2): case A's minimum time unconstrained and
//! with |q2'| <= 3 on a sequence of meshes; case B's D (secant iteration on
//! tf(D) = 1.08187 s, the paper's unconstrained time) and its constrained time; for the
//! ABB IRB 6400-class arm (sec. 5.3): the effort cost, peak joint speeds and torques
//! without and with the speed limit. Writes the stroboscopic SVGs (paper Fig. 15) and
//! the joint-angle tables to OUT_DIR (default `out/robots`).

#[path = "../tests/robots_common/mod.rs"]
mod common;

use std::path::PathBuf;

use pontryagin::direct::DirectSolution;
use pontryagin::ocp::Ocp;
use pontryagin::report::arm::{write_stroboscope, ArmMotion, StroboLayout};

/// The paper's unconstrained minimum time of the two-link TOCP, s (sec. 5.2.3).
const PAPER_TF: f64 = 1.08187;
/// The paper's constrained minimum time, s (sec. 5.2.4): 7.59 ms more.
const PAPER_TF_CONSTRAINED: f64 = 1.089468;
/// Mesh sequence of the two-link runs (uniform Hermite–Simpson intervals); each run is
/// warm-started from the previous one.
const MESHES: [usize; 5] = [50, 100, 200, 400, 800];
/// Mesh of the case-B secant iteration (the finest of MESHES: the bang-bang switching
/// times between nodes move tf by ~1e-6 s from mesh to mesh).
const SECANT_MESH: usize = 800;
/// Stop the secant iteration when |tf(D) - PAPER_TF| is below this, s.
const SECANT_TOL: f64 = 1e-9;
/// Iteration limit of the secant method.
const SECANT_MAX_ITER: usize = 20;
/// Meshes of the ABB runs.
const ABB_MESHES: [usize; 3] = [50, 100, 200];
/// Instants per motion in the stroboscopic plots (the paper's Fig. 15 shows about 15).
const STROBO_INSTANTS: usize = 15;
/// The elbow speed limit of the constrained two-link problem, rad/s (paper eq 63).
const W2_MAX: f64 = 3.0;

fn main() {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out/robots".into()));
    std::fs::create_dir_all(&out).expect("create the output directory");

    println!("== two-link TOCP, case A: (0,0) -> (pi/2, pi/2) ==");
    let a_unc = mesh_sequence(&common::load("two_link_tocp.toml"));
    let a_con = mesh_sequence(&common::load("two_link_tocp_constrained.toml"));
    let (tu, tc) = (a_unc.final_time, a_con.final_time);
    println!("case A: tf = {tu:.6} s, constrained {tc:.6} s, increase {:.3} ms", 1e3 * (tc - tu));
    strobo(&out, "two_link_case_a", "two-link TOCP, case A: (0, 0) -> (pi/2, pi/2)", &a_unc, &a_con);

    println!("\n== two-link TOCP, case B: (0,0) -> (D, D), tf(D) = {PAPER_TF} s ==");
    let b_file = common::load("two_link_tocp_b.toml");
    let (d, b_unc) = find_d(&b_file);
    let mut b_con_ocp = common::load("two_link_tocp_b_constrained.toml");
    common::set_constant(&mut b_con_ocp, "D", d);
    let mut b_unc_ocp = b_file.clone();
    common::set_constant(&mut b_unc_ocp, "D", d);
    let b_unc = refine(&b_unc_ocp, b_unc);
    let b_con = mesh_sequence(&b_con_ocp);
    let (tu, tc) = (b_unc.final_time, b_con.final_time);
    println!(
        "case B: D = {d:.9} rad ({:.4} deg); tf = {tu:.6} s, constrained {tc:.6} s, increase {:.3} ms \
         (paper: {PAPER_TF_CONSTRAINED} s, {:.2} ms)",
        d.to_degrees(),
        1e3 * (tc - tu),
        1e3 * (PAPER_TF_CONSTRAINED - PAPER_TF)
    );
    strobo(&out, "two_link_case_b", &format!("two-link TOCP, case B: (0, 0) -> (D, D), D = {d:.4} rad"), &b_unc, &b_con);

    println!("\n== ABB IRB 6400-class, 3 axes, effort-optimal, 0.8 s ==");
    let abb_unc = common::load("abb_irb6400.toml");
    let abb_con = common::load("abb_irb6400_constrained.toml");
    for n in ABB_MESHES {
        let su = common::solve(&abb_unc, n, None);
        let sc = common::solve(&abb_con, n, Some(&su));
        for (what, ocp, s) in [("unconstrained", &abb_unc, &su), ("|w| <= 100 deg/s", &abb_con, &sc)] {
            println!(
                "N = {n:3} {what:17} cost {:.7}  peak |w| = {} deg/s  peak |tau| = {} N m  (IPOPT {} it, {:.2} s)",
                s.cost,
                peaks(ocp, s, &["w1", "w2", "w3"], |v| v.to_degrees()),
                torque_peaks(ocp, s),
                s.nlp.stats.iterations,
                s.nlp.stats.wall_time_s
            );
        }
    }
}

/// Solves `ocp` on every mesh of MESHES, each warm-started from the previous, and prints
/// N, tf, the cost, peak |w1|, |w2|; returns the finest solution.
fn mesh_sequence(ocp: &Ocp) -> DirectSolution {
    let mut last: Option<DirectSolution> = None;
    for n in MESHES {
        let s = common::solve(ocp, n, last.as_ref());
        report_two_link(ocp, n, &s);
        last = Some(s);
    }
    last.expect("MESHES is not empty")
}

/// Continues a solution on a coarser mesh through the finer meshes of MESHES.
fn refine(ocp: &Ocp, start: DirectSolution) -> DirectSolution {
    let mut last = start;
    for n in MESHES.into_iter().filter(|&n| n > SECANT_MESH) {
        last = common::solve(ocp, n, Some(&last));
        report_two_link(ocp, n, &last);
    }
    last
}

fn report_two_link(ocp: &Ocp, n: usize, s: &DirectSolution) {
    let w2 = common::peak_abs(s, common::state_index(ocp, "w2"));
    println!(
        "  {:28} N = {n:3}: tf = {:.9} s  peak |w1|, |w2| = {} rad/s{}  (IPOPT {} it, {:.2} s)",
        ocp.name,
        s.final_time,
        peaks(ocp, s, &["w1", "w2"], |v| v),
        if w2 <= W2_MAX + 1e-9 { "" } else { " (> 3)" },
        s.nlp.stats.iterations,
        s.nlp.stats.wall_time_s
    );
}

/// Secant iteration on `tf(D) - PAPER_TF = 0` (mesh SECANT_MESH), returns D and the
/// solution there.
fn find_d(ocp: &Ocp) -> (f64, DirectSolution) {
    let mut ocp = ocp.clone();
    let mut tf_of = |d: f64, warm: Option<&DirectSolution>| {
        common::set_constant(&mut ocp, "D", d);
        let s = common::solve(&ocp, SECANT_MESH, warm);
        println!("  secant: D = {d:.12}  tf = {:.12}", s.final_time);
        s
    };
    let (mut d0, mut d1) = (1.0, 1.2);
    let mut s0 = tf_of(d0, None);
    let mut s1 = tf_of(d1, Some(&s0));
    for _ in 0..SECANT_MAX_ITER {
        let (f0, f1) = (s0.final_time - PAPER_TF, s1.final_time - PAPER_TF);
        if f1.abs() < SECANT_TOL {
            break;
        }
        let d2 = d1 - f1 * (d1 - d0) / (f1 - f0);
        let s2 = tf_of(d2, Some(&s1));
        (d0, s0, d1, s1) = (d1, s1, d2, s2);
    }
    (d1, s1)
}

/// "a, b, c" of the peaks of the named states, mapped by `unit`.
fn peaks(ocp: &Ocp, s: &DirectSolution, names: &[&str], unit: fn(f64) -> f64) -> String {
    let v: Vec<String> =
        names.iter().map(|n| format!("{:.4}", unit(common::peak_abs(s, common::state_index(ocp, n))))).collect();
    v.join(", ")
}

/// Peak |tau_i| = tau_imax max |u_i| (the ABB controls are normalized torques).
fn torque_peaks(ocp: &Ocp, s: &DirectSolution) -> String {
    let v: Vec<String> = (0..ocp.controls.len())
        .map(|j| {
            let scale = ocp.constant_value(&format!("tau{}max", j + 1)).unwrap_or(1.0);
            let peak = s.controls.iter().map(|u| u[j].abs()).fold(0.0, f64::max);
            format!("{:.0}", scale * peak)
        })
        .collect();
    v.join(", ")
}

/// The joint angles of a two-link solution as an arm motion.
fn motion(label: String, s: &DirectSolution) -> ArmMotion {
    ArmMotion { label, t: s.t.clone(), angles: s.states.iter().map(|x| vec![x[0], x[1]]).collect() }
}

/// Writes `<name>.svg` (side by side), `<name>_overlay.svg` and `<name>.csv` (t, q1, q2 of
/// both solutions) into `out`.
fn strobo(out: &std::path::Path, name: &str, title: &str, unc: &DirectSolution, con: &DirectSolution) {
    let links = [0.4, 0.25];
    let motions = [
        motion(format!("unconstrained, tf = {:.4} s", unc.final_time), unc),
        motion(format!("|q2'| <= 3 rad/s, tf = {:.4} s", con.final_time), con),
    ];
    for (layout, suffix) in [(StroboLayout::SideBySide, ""), (StroboLayout::Overlay, "_overlay")] {
        let path = out.join(format!("{name}{suffix}.svg"));
        let summary = write_stroboscope(&path, title, &links, &motions, STROBO_INSTANTS, layout).expect("write the SVG");
        println!("  wrote {} ({} link segments)", path.display(), summary.segments);
    }
    let mut csv = String::from("solution,t,q1,q2,w1,w2,u1,u2\n");
    for (label, s) in [("unconstrained", unc), ("constrained", con)] {
        for ((t, x), u) in s.t.iter().zip(&s.states).zip(&s.controls) {
            csv.push_str(&format!("{label},{t},{},{},{},{},{},{}\n", x[0], x[1], x[2], x[3], u[0], u[1]));
        }
    }
    let path = out.join(format!("{name}.csv"));
    std::fs::write(&path, csv).expect("write the CSV");
}
