//! A reference path with motion for the first solve, where the straight line has none.
//!
//! [`Indirect::line_guess`] keeps a state with a free end constant at its fixed value
//! (e.g. a speed `v(0) = 0`, `v(tf)` free). Where the other states move only through it
//! (`x' = v cos(theta)`), their rows of the Newton matrix lose every control and costate
//! derivative there and the first Newton matrix is singular. [`Indirect::simulated_guess`]
//! simulates the dynamics forward from the initial state under a few constant controls in
//! the box, takes the one whose displacement of the fixed-end states points most nearly
//! where they must go, and blends the simulation linearly into the fixed final values:
//! `x_ref(t) = sim(t) + s (x_f - sim(tf))`, `s = (t - t0)/(tf - t0)`, on the states with a
//! fixed final value, `sim(t)` on the others. [`Indirect::drift_guess`] simulates under the
//! resting controls and keeps the path as it is, with where it ends.

use std::collections::HashMap;

use super::Indirect;
use crate::bvp::BvpGuess;
use crate::expr::{Expr, Tape};

/// Constant values tried per control with a two-sided box: the midpoints of this many equal
/// cells of the box (the middle one is the mid-box control when odd). An unbounded control
/// is held at 0.
const CONTROL_SAMPLES: usize = 5;
/// Most control vectors tried (the product of the per-control samples is cut here).
const MAX_CANDIDATES: usize = 25;
/// Classical Runge-Kutta steps per interval of the guess mesh.
const RK4_SUBSTEPS: usize = 8;

/// The pieces of a forward simulation of the transformed dynamics on the line-guess mesh.
struct Simulator {
    line: BvpGuess,
    tape: Tape,
    /// The tape's inputs `[t, x, u, b, constants, c]` (controls set per candidate).
    v: Vec<f64>,
    n: usize,
    /// The constant controls tried per control (see [`CONTROL_SAMPLES`]).
    samples: Vec<Vec<f64>>,
    /// The fixed final value of each state, if any.
    fixed_final: Vec<Option<f64>>,
}

impl Simulator {
    /// The states on the mesh under the constant controls `u` (`None` if not finite).
    fn run(&mut self, u: &[f64]) -> Option<Vec<f64>> {
        let n = self.n;
        self.v[1 + n..1 + n + u.len()].copy_from_slice(u);
        let x0: Vec<f64> = self.line.y[..n].to_vec();
        let mut scratch = self.tape.scratch();
        simulate(&self.tape, &mut scratch, &mut self.v, &self.line.mesh, &x0, n)
    }
}

impl Indirect {
    /// The simulator of the transformed problem on the mesh of [`Indirect::line_guess`].
    fn simulator(&self, nodes: usize) -> Option<Simulator> {
        let line = self.line_guess(nodes);
        let tr = &self.chain.transformed;
        let n = tr.states.len();
        if line.mesh.len() < 2 || n == 0 {
            return None;
        }
        // Tape of f(t, x, u) with parameters, constants and c as further inputs.
        let mut inputs: Vec<Expr> = vec![tr.time.clone()];
        inputs.extend(tr.states.iter().map(|s| s.symbol.clone()));
        inputs.extend(tr.controls.iter().map(|u| u.symbol.clone()));
        inputs.extend(tr.params.iter().map(|b| b.symbol.clone()));
        inputs.extend(tr.constants.iter().map(|(s, _)| s.clone()));
        inputs.push(tr.homotopy.clone());
        let tape = Tape::compile(&tr.dynamics, &inputs).ok()?;
        let nu = tr.controls.len();
        let mut v = vec![0.0; inputs.len()];
        for (k, b) in tr.params.iter().enumerate() {
            v[1 + n + nu + k] = b.guess;
        }
        let oc = 1 + n + nu + tr.params.len();
        for (k, (_, c)) in tr.constants.iter().enumerate() {
            v[oc + k] = *c;
        }
        v[oc + tr.constants.len()] = 1.0;
        let known: HashMap<&str, f64> = tr
            .constants
            .iter()
            .filter_map(|(s, c)| Some((s.as_symbol()?, *c)))
            .chain(tr.homotopy.as_symbol().map(|c| (c, 1.0)))
            .collect();
        let eval = |e: &Expr| e.eval(&|name: &str| known.get(name).copied()).ok().filter(|x| x.is_finite());
        let samples: Vec<Vec<f64>> = tr
            .controls
            .iter()
            .map(|u| match (u.lo.as_ref().and_then(eval), u.hi.as_ref().and_then(eval)) {
                (Some(lo), Some(hi)) if hi > lo => (0..CONTROL_SAMPLES)
                    .map(|k| lo + (hi - lo) * (k as f64 + 0.5) / CONTROL_SAMPLES as f64)
                    .collect(),
                (Some(lo), _) => vec![lo.max(0.0)],
                (_, Some(hi)) => vec![hi.min(0.0)],
                _ => vec![0.0],
            })
            .collect();
        let fixed_final: Vec<Option<f64>> = tr.states.iter().map(|s| s.terminal.value().and_then(eval)).collect();
        Some(Simulator { line, tape, v, n, samples, fixed_final })
    }

    /// The simulated reference path of the module documentation, on the mesh of
    /// [`Indirect::line_guess`] with its costates and parameters; `None` when no candidate
    /// control moves the fixed-end states or the simulation is not finite.
    #[must_use]
    pub fn simulated_guess(&self, nodes: usize) -> Option<BvpGuess> {
        let mut sim = self.simulator(nodes)?;
        let (n, m) = (sim.n, sim.line.mesh.len());
        let ny = sim.line.y.len() / m;
        let nu = sim.samples.len();
        let x0: Vec<f64> = sim.line.y[..n].to_vec();
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut digit = vec![0_usize; nu];
        for _ in 0..MAX_CANDIDATES {
            let u: Vec<f64> = digit.iter().enumerate().map(|(i, d)| sim.samples[i][*d]).collect();
            if let Some(path) = sim.run(&u) {
                // Cosine between the simulated and the required displacement of the
                // fixed-end states (free of the scale a tf guess sets).
                let (mut dot, mut ns, mut nr) = (0.0, 0.0, 0.0);
                for (i, xf) in sim.fixed_final.iter().enumerate() {
                    if let Some(xf) = xf {
                        let s = path[(m - 1) * n + i] - x0[i];
                        let r = xf - x0[i];
                        dot += s * r;
                        ns += s * s;
                        nr += r * r;
                    }
                }
                let score = dot / (ns * nr).sqrt();
                if score.is_finite() && best.as_ref().is_none_or(|(b, _)| score > *b) {
                    best = Some((score, path));
                }
            }
            // Next control vector (mixed radix).
            let mut i = 0;
            while i < nu {
                digit[i] += 1;
                if digit[i] < sim.samples[i].len() {
                    break;
                }
                digit[i] = 0;
                i += 1;
            }
            if i == nu {
                break;
            }
        }
        let (_, path) = best?;
        let (a, b) = (sim.line.mesh[0], sim.line.mesh[m - 1]);
        let mut y = sim.line.y.clone();
        for (k, &t) in sim.line.mesh.iter().enumerate() {
            let s = if b > a { (t - a) / (b - a) } else { 0.0 };
            for i in 0..n.min(ny) {
                let end = sim.fixed_final[i].map_or(0.0, |xf| xf - path[(m - 1) * n + i]);
                y[k * ny + i] = path[k * n + i] + s * end;
            }
        }
        Some(BvpGuess::new(sim.line.mesh, y, sim.line.p))
    }

    /// The drift path: the dynamics from the initial state under the resting controls (0, or
    /// the nearer bound where 0 is outside the box), with costates 0, on the mesh of
    /// [`Indirect::line_guess`]; and where it ends, per state of the transformed problem
    /// (`None` when the simulation is not finite). With the fixed final values moved to
    /// those ends it solves the problem exactly when the running cost is minimal at rest
    /// (a minimum-effort cost), which makes it the `c = 0` end of a continuation of the
    /// final values (paper eq 18).
    #[must_use]
    pub fn drift_guess(&self, nodes: usize) -> Option<(BvpGuess, Vec<f64>)> {
        let mut sim = self.simulator(nodes)?;
        let tr = &self.chain.transformed;
        let known: HashMap<&str, f64> = tr.constants.iter().filter_map(|(s, c)| Some((s.as_symbol()?, *c))).collect();
        let eval = |e: &Expr| e.eval(&|name: &str| known.get(name).copied()).ok().filter(|x| x.is_finite());
        let rest: Vec<f64> = tr
            .controls
            .iter()
            .map(|u| {
                let lo = u.lo.as_ref().and_then(eval).unwrap_or(f64::NEG_INFINITY);
                let hi = u.hi.as_ref().and_then(eval).unwrap_or(f64::INFINITY);
                0.0_f64.clamp(lo, hi.max(lo))
            })
            .collect();
        let path = sim.run(&rest)?;
        let (n, m) = (sim.n, sim.line.mesh.len());
        let ny = sim.line.y.len() / m;
        let mut y = sim.line.y.clone();
        for k in 0..m {
            y[k * ny..k * ny + n].copy_from_slice(&path[k * n..(k + 1) * n]);
        }
        let ends = path[(m - 1) * n..].to_vec();
        Some((BvpGuess::new(sim.line.mesh, y, sim.line.p), ends))
    }
}

/// The states on `mesh` (node-major, `n` per node) of `x' = f(t, x, u)` from `x0` by the
/// classical Runge-Kutta method, the controls and constants already in `v`; `None` if not
/// finite.
fn simulate(tape: &Tape, scratch: &mut crate::expr::TapeScratch, v: &mut [f64], mesh: &[f64], x0: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut f = |t: f64, x: &[f64], out: &mut [f64]| {
        v[0] = t;
        v[1..=n].copy_from_slice(x);
        tape.eval(v, out, scratch);
    };
    let mut path = Vec::with_capacity(mesh.len() * n);
    path.extend_from_slice(x0);
    let mut x = x0.to_vec();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for w in mesh.windows(2) {
        let h = (w[1] - w[0]) / RK4_SUBSTEPS as f64;
        for q in 0..RK4_SUBSTEPS {
            let t = w[0] + h * q as f64;
            f(t, &x, &mut k1);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * h * k1[i];
            }
            f(t + 0.5 * h, &tmp, &mut k2);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * h * k2[i];
            }
            f(t + 0.5 * h, &tmp, &mut k3);
            for i in 0..n {
                tmp[i] = x[i] + h * k3[i];
            }
            f(t + h, &tmp, &mut k4);
            for i in 0..n {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        if x.iter().any(|xi| !xi.is_finite()) {
            return None;
        }
        path.extend_from_slice(&x);
    }
    Some(path)
}
