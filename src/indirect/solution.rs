//! Mapping a BVP solution back to the user's problem: physical time, states, controls,
//! costates, multipliers, `H(t)`, the cost by quadrature, parameters, constraint
//! violations on a fine grid and the arcs where each constraint is active.

use super::conditions::Conditions;
use super::error::IndirectError;
use super::normal::sym_name;
use super::law::Row;
use super::problem::SolveView;
use super::steps::{Chain, StepRecord};
use super::Indirect;
use crate::bvp::{BvpSolution, BvpStats, BvpStatus};
use crate::expr::{Expr, Tape, TapeScratch};

/// The kind of a reported constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintKind {
    /// `u_i >= lo`.
    ControlLower,
    /// `u_i <= hi`.
    ControlUpper,
    /// A user mixed constraint `h <= 0`.
    Mixed,
    /// A state constraint `g <= 0` (checked in its original form, not the FDA form; a
    /// penalty constraint too).
    State,
    /// An integral constraint (violation = |int k dt - k_f|, or the excess over a bound).
    Integral,
}

/// Violation and activity of one constraint of the user's problem.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintReport {
    /// Name (e.g. `u <= 10`, or the constraint's name).
    pub name: String,
    /// Kind.
    pub kind: ConstraintKind,
    /// `max(0, max over the fine grid of the constraint function)` (integral: abs error).
    pub max_violation: f64,
    /// Maximal value of the constraint function on the fine grid (`g - bound` form; may be
    /// negative when never active).
    pub max_value: f64,
    /// Time intervals (physical) where the constraint is active.
    pub active_arcs: Vec<(f64, f64)>,
}

/// The solution in the user's variables.
#[derive(Debug, Clone, PartialEq)]
pub struct OcpSolution {
    /// How the BVP run ended.
    pub status: BvpStatus,
    /// The homotopy parameter of this solution.
    pub c: f64,
    /// Names of the user's states, in declaration order (the columns of `states`,
    /// `costates`).
    pub state_names: Vec<String>,
    /// Names of the controls, in declaration order (the columns of `controls`).
    pub control_names: Vec<String>,
    /// Names of the user's parameters, in declaration order (the entries of `parameters`).
    pub param_names: Vec<String>,
    /// Names of the multipliers (control-bound rows, then mixed constraints incl. converted
    /// state constraints).
    pub multiplier_names: Vec<String>,
    /// Physical time at the BVP mesh nodes.
    pub t: Vec<f64>,
    /// `states[k][i]`: state `i` at node `k` (the user's states only).
    pub states: Vec<Vec<f64>>,
    /// `controls[k][i]`.
    pub controls: Vec<Vec<f64>>,
    /// `costates[k][i]` (physical time: the same as in scaled time).
    pub costates: Vec<Vec<f64>>,
    /// `rates[k]`: the derivatives in physical time of the states, then of the costates, at
    /// node `k`, as the collocation's continuous extension has them (the BVP's `y'` over
    /// the time scale `T`). With `states` and `costates` they define the dense output
    /// [`OcpSolution::eval`].
    pub rates: Vec<Vec<f64>>,
    /// `multipliers[k][j]` in physical time (`mu / T` under time scaling).
    pub multipliers: Vec<Vec<f64>>,
    /// `H(t)` in physical time.
    pub hamiltonian: Vec<f64>,
    /// The problem's cost `J = phi + int L dt`, by composite Simpson on the fine grid. With
    /// penalty state constraints (eq 33) `L` is the problem's own running cost, without the
    /// penalty terms the continuation added (see `penalty_integral`).
    pub cost: f64,
    /// With penalty state constraints: `P = int sum_j exp(g_j / (1 - c + eps_j)) dt` (eq 33)
    /// on the same fine grid, so that `cost + P` is the penalized cost the BVP minimized
    /// ([`OcpSolution::penalized_cost`]). `None` without penalty constraints.
    pub penalty_integral: Option<f64>,
    /// With the solver's control regularization (DESIGN 7.1): `R = int eps sum_i ((u_i -
    /// m_i)/r_i)^2 dt` on the same fine grid, left out of `cost` (the BVP minimized
    /// `cost + R`, [`OcpSolution::regularized_cost`]). `None` without it.
    pub regularization_integral: Option<f64>,
    /// Physical initial time `t0` (the first mesh node).
    pub initial_time: f64,
    /// Physical final time `tf` (the last mesh node; the solved value when `tf` is free).
    pub final_time: f64,
    /// The user's parameters.
    pub parameters: Vec<f64>,
    /// Every constraint: violation and active arcs.
    pub constraints: Vec<ConstraintReport>,
    /// Largest absolute boundary-condition residual of the BVP solution.
    pub bc_residual: f64,
    /// Largest relative rms collocation residual over the BVP mesh intervals.
    pub max_residual: f64,
    /// Physical times where the BVP's right-hand side jumps ([`BvpSolution::jumps`]: an
    /// interval narrower than the jump floor kept a residual above `tol`): the control law's
    /// multipliers change discontinuously there, at a change of active set through a
    /// degenerate point (e.g. a state constraint's FDA row entered or left with every
    /// control at a bound). Empty for a law that is continuous along the solution.
    pub jumps: Vec<f64>,
    /// Fine-grid points at which the control law failed (NaN there; 0 for a good solution).
    pub failed_points: usize,
    /// BVP work counters (Newton iterations, factorizations, evaluations, refinements, time).
    pub stats: BvpStats,
    /// Number of nodes of the final BVP mesh (the length of `t`).
    pub nodes: usize,
    /// The first-order certificate ([`super::certificate`]): computed for the final
    /// solution of a run that reached its end, `None` for the steps on the way.
    pub certificate: Option<super::certificate::Certificate>,
    /// The multiplier `nu` of every boundary condition (with the transversality conditions
    /// `lambda(tf) = d(phi + nu^T psi)/dx(tf)`, `lambda(t0) = -d(nu^T psi)/dx(t0)`), including
    /// the rows an integral inequality adds: `nu >= 0` for an inequality, 0 where inactive.
    pub boundary_multipliers: Vec<BoundaryMultiplier>,
}

/// The multiplier of one boundary condition `psi = 0` or `psi <= 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryMultiplier {
    /// The condition's name (an integral inequality's: the constraint's name).
    pub name: String,
    /// Equation or inequality.
    pub kind: crate::ocp::BoundaryKind,
    /// `nu`.
    pub value: f64,
}

impl OcpSolution {
    /// The report of the constraint called `name`.
    #[must_use]
    pub fn constraint(&self, name: &str) -> Option<&ConstraintReport> {
        self.constraints.iter().find(|c| c.name == name)
    }

    /// The penalized cost `J + P` the continuation minimized (eq 33: `L` with the penalty
    /// terms); `None` without penalty constraints.
    #[must_use]
    pub fn penalized_cost(&self) -> Option<f64> {
        self.penalty_integral.map(|p| self.cost + p)
    }

    /// The regularized cost `J + R` the BVP minimized (with the solver's control
    /// regularization); `None` without it.
    #[must_use]
    pub fn regularized_cost(&self) -> Option<f64> {
        self.regularization_integral.map(|r| self.cost + r)
    }

    /// Physical time per BVP time of `bvp`, the BVP this solution maps back: `T` under the
    /// chain's time scaling, else 1 (also 1 where either span is not positive and finite).
    #[must_use]
    pub fn time_scale(&self, bvp: &BvpSolution) -> f64 {
        let span = bvp.mesh.last().copied().unwrap_or(1.0) - bvp.mesh.first().copied().unwrap_or(0.0);
        let physical = self.final_time - self.initial_time;
        if span > 0.0 && physical.is_finite() && physical > 0.0 {
            physical / span
        } else {
            1.0
        }
    }

    /// The dense output at physical time `t`: the states, then the costates, by the cubic
    /// Hermite interpolant through the node values and [`OcpSolution::rates`] (the
    /// collocation's own continuous extension, C1 between jumps). At a repeated node (an
    /// interface of a multi-region mesh) the right side's cubic is used; outside
    /// `[t0, tf]` the end cubic is extrapolated. `None` with fewer than two nodes or
    /// without rates.
    #[must_use]
    pub fn eval(&self, t: f64) -> Option<Vec<f64>> {
        let k = self.interval(t)?;
        let (a, b) = (self.t[k], self.t[k + 1]);
        let h = b - a;
        let w = crate::bvp::hermite_weights((t - a) / h, h, false);
        let (y0, y1) = (self.states[k].iter().chain(&self.costates[k]), self.states[k + 1].iter().chain(&self.costates[k + 1]));
        let out = y0.zip(y1).zip(self.rates[k].iter().zip(&self.rates[k + 1])).map(|((y0, y1), (f0, f1))| w[0] * y0 + w[1] * f0 + w[2] * y1 + w[3] * f1);
        Some(out.collect())
    }

    /// The controls at physical time `t`, linear between nodes (a control may have kinks
    /// where a bound or constraint becomes active, which a cubic would overshoot); outside
    /// `[t0, tf]` the end value. `None` with fewer than two nodes.
    #[must_use]
    pub fn eval_controls(&self, t: f64) -> Option<Vec<f64>> {
        let k = self.interval(t)?;
        let (a, b) = (self.t[k], self.t[k + 1]);
        let s = ((t - a) / (b - a)).clamp(0.0, 1.0);
        Some(self.controls[k].iter().zip(&self.controls[k + 1]).map(|(u0, u1)| u0 + s * (u1 - u0)).collect())
    }

    /// The node interval `[t_k, t_k+1]` of positive length holding `t` (the last one that
    /// starts at or before `t`; the first or last interval outside the nodes).
    fn interval(&self, t: f64) -> Option<usize> {
        let m = self.t.len();
        if m < 2 || self.rates.len() != m || !t.is_finite() {
            return None;
        }
        let mut k = self.t.partition_point(|&s| s <= t).saturating_sub(1).min(m - 2);
        // A zero-length interval (a repeated interface node): the next one, else the previous.
        while k + 2 < m && self.t[k + 1] <= self.t[k] {
            k += 1;
        }
        while k > 0 && self.t[k + 1] <= self.t[k] {
            k -= 1;
        }
        (self.t[k + 1] > self.t[k]).then_some(k)
    }

    /// Largest violation over all constraints.
    #[must_use]
    pub fn max_violation(&self) -> f64 {
        self.constraints
            .iter()
            .fold(0.0, |m, c| m.max(c.max_violation))
    }
}

/// Tape of the user's quantities as functions of the BVP inputs `V`:
/// `[t_phys, T, L, phi, H, b_user.., g.., h_user.., k.., penalty term.., penalty g..,
/// regularization term?]` (`L` with the penalty and regularization terms, as the BVP has it).
#[derive(Debug, Clone)]
pub(crate) struct OutputTapes {
    tape: Tape,
    n_b: usize,
    n_g: usize,
    n_h: usize,
    n_k: usize,
    n_pen: usize,
    /// Whether the last output is the control regularization term.
    has_reg: bool,
    /// Values `k_f` of the integral constraints.
    k_values: Vec<f64>,
}

impl OutputTapes {
    pub(crate) fn new(chain: &Chain, cond: &Conditions) -> Result<Self, IndirectError> {
        let orig = &chain.original;
        let l = &cond.layout;
        // Original symbols -> expressions of the BVP layout, one substitution per step, in
        // the order the steps were applied.
        let mut subs: Vec<(Expr, Expr)> = Vec::new();
        let mut duration = Expr::one();
        for rec in &chain.records {
            match rec {
                StepRecord::ParamSubstitution {
                    original, value, ..
                } => subs.push((original.clone(), value.clone())),
                StepRecord::TimeScaling {
                    t0, duration: d, ..
                } => {
                    duration = d.clone();
                    subs.push((orig.time.clone(), *t0 + d * &l.t));
                    // a free tf inside the equations (steps::scale_time)
                    subs.push((crate::ocp::final_time(), *t0 + d));
                }
                _ => {}
            }
        }
        let s = |e: &Expr| {
            subs.iter().fold(e.clone(), |acc, pair| {
                acc.substitute(std::slice::from_ref(pair))
            })
        };
        let duration = s(&duration);
        let mut out = vec![
            s(&orig.time),
            duration.clone(),
            s(&orig.running_cost),
            s(&orig.terminal_cost),
        ];
        out.push(cond.hamiltonian.clone() / &duration);
        out.extend(orig.params.iter().map(|p| s(&p.symbol)));
        out.extend(orig.state_constraints.iter().map(|g| s(&g.g)));
        out.extend(orig.mixed.iter().map(|h| s(&h.h)));
        out.extend(orig.integrals.iter().map(|k| s(&k.k)));
        out.extend(orig.penalties.iter().map(|q| s(&q.term)));
        out.extend(orig.penalties.iter().map(|q| s(&q.g)));
        out.extend(orig.regularization.iter().map(&s));
        let tape = Tape::compile(&out, &l.inputs()).map_err(|source| IndirectError::Compile {
            what: "the output quantities",
            source,
        })?;
        let lookup = |name: &str| -> Option<f64> {
            orig.constants
                .iter()
                .find(|(s, _)| s.as_symbol() == Some(name))
                .map(|(_, v)| *v)
        };
        let mut k_values = Vec::new();
        for k in &orig.integrals {
            let v = k
                .value
                .eval(&|n| {
                    if n == sym_name(&orig.homotopy) {
                        Some(1.0)
                    } else {
                        lookup(n)
                    }
                })
                .map_err(|e| IndirectError::Eval {
                    what: format!("the value of integral constraint `{}`", k.name),
                    reason: e.to_string(),
                })?;
            k_values.push(v);
        }
        Ok(OutputTapes {
            tape,
            n_b: orig.params.len(),
            n_g: orig.state_constraints.len(),
            n_h: orig.mixed.len(),
            n_k: orig.integrals.len(),
            n_pen: orig.penalties.len(),
            has_reg: orig.regularization.is_some(),
            k_values,
        })
    }
}

/// Contiguous runs of `true` in `flags` at times `ts`, as `(start, end)`.
fn arcs(ts: &[f64], flags: &[bool]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for (i, &f) in flags.iter().enumerate() {
        match (f, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((ts[s], ts[i - 1]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((ts[s], ts[ts.len() - 1]));
    }
    out
}

/// Everything evaluated at one point of the BVP solution.
struct PointEval {
    ok: bool,
    out: Vec<f64>,
    u: Vec<f64>,
    mu: Vec<f64>,
    active: Vec<usize>,
}

fn eval_point(
    ind: &Indirect,
    view: &SolveView<'_>,
    t: f64,
    y: &[f64],
    p: &[f64],
    buf: &mut Vec<f64>,
    scratch: &mut TapeScratch,
) -> PointEval {
    let n_out = ind.outputs.tape.n_outputs();
    match view.point(t, y, p) {
        Ok(ps) => {
            buf.resize(n_out, 0.0);
            ind.outputs.tape.eval(&ps.inputs, buf, scratch);
            PointEval {
                ok: true,
                out: buf.clone(),
                u: ps.u,
                mu: ps.mu_rows,
                active: ps.active,
            }
        }
        Err(_) => PointEval {
            ok: false,
            out: vec![f64::NAN; n_out],
            u: vec![f64::NAN; ind.bvp.conditions.layout.u.len()],
            mu: vec![f64::NAN; ind.bvp.rows().len()],
            active: Vec::new(),
        },
    }
}

/// See [`Indirect::solution`].
pub(crate) fn map_back(ind: &Indirect, sol: &BvpSolution) -> OcpSolution {
    let cond = &ind.bvp.conditions;
    let orig = &ind.chain.original;
    let l = &cond.layout;
    let n_user = orig.states.len();
    let n = l.n();
    let p = &sol.p;
    let ot = &ind.outputs;
    let (o_b, o_g) = (5, 5 + ot.n_b);
    let o_h = o_g + ot.n_g;
    let o_k = o_h + ot.n_h;
    let (o_p, o_pg) = (o_k + ot.n_k, o_k + ot.n_k + ot.n_pen);
    let mut buf = Vec::new();
    let mut scratch = ot.tape.scratch();
    let view = ind.bvp.solve_view();
    // Node values.
    let mut t = Vec::new();
    let mut states = Vec::new();
    let mut controls = Vec::new();
    let mut costates = Vec::new();
    let mut rates = Vec::new();
    let mut multipliers = Vec::new();
    let mut hamiltonian = Vec::new();
    for k in 0..sol.n_nodes() {
        let y = sol.y_at(k);
        let pe = eval_point(ind, &view, sol.mesh[k], y, p, &mut buf, &mut scratch);
        let big_t = pe.out[1];
        // Where the control law failed the outputs are NaN; the time is known anyway.
        t.push(if pe.ok { pe.out[0] } else { physical_time(&ind.chain, sol.mesh[k], p) });
        states.push(y[..n_user].to_vec());
        costates.push(y[n..n + n_user].to_vec());
        let yp = &sol.yp[k * sol.n..(k + 1) * sol.n];
        rates.push(yp[..n_user].iter().chain(&yp[n..n + n_user]).map(|r| r / big_t).collect());
        controls.push(pe.u.clone());
        multipliers.push(pe.mu.iter().map(|m| m / big_t).collect());
        hamiltonian.push(pe.out[4]);
    }
    // Fine grid: every mesh interval split into `sub` parts (Simpson).
    let sub = ind.settings.fine_grid_per_interval.max(2).div_ceil(2) * 2;
    let mut ft = Vec::new();
    let mut fine: Vec<PointEval> = Vec::new();
    let mut weights = Vec::new();
    let mut yv = vec![0.0; sol.n];
    view.reset_warm_start();
    for r in 0..sol.n_regions() {
        let (lo, hi) = (sol.region_start[r], sol.region_start[r + 1] - 1);
        for k in lo..hi {
            let (a, b) = (sol.mesh[k], sol.mesh[k + 1]);
            let h = (b - a) / sub as f64;
            for j in 0..=sub {
                if j == 0 && k > lo {
                    // Shared node: add the Simpson end weight to the previous point.
                    *weights.last_mut().unwrap() += h / 3.0;
                    continue;
                }
                let s = a + j as f64 * h;
                sol.eval_in_region(s, r, &mut yv, false);
                fine.push(eval_point(ind, &view, s, &yv, p, &mut buf, &mut scratch));
                ft.push(s);
                let w = if j == 0 || j == sub {
                    1.0
                } else if j % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                weights.push(w * h / 3.0);
            }
        }
    }
    let failed_points = fine.iter().filter(|e| !e.ok).count();
    let tphys: Vec<f64> = fine.iter().map(|e| e.out[0]).collect();
    // Cost: int L dt = int L T dtau; phi at the end. The penalty terms (part of the BVP's
    // L) are integrated alike and taken out of J.
    let mut integral = 0.0;
    let mut penalty = 0.0;
    let mut reg = 0.0;
    let o_r = o_pg + ot.n_pen;
    let mut kint = vec![0.0; ot.n_k];
    for (e, w) in fine.iter().zip(&weights) {
        integral += w * e.out[2] * e.out[1];
        for (q, v) in kint.iter_mut().enumerate() {
            *v += w * e.out[o_k + q] * e.out[1];
        }
        for q in 0..ot.n_pen {
            penalty += w * e.out[o_p + q] * e.out[1];
        }
        if ot.has_reg {
            reg += w * e.out[o_r] * e.out[1];
        }
    }
    let last = fine.last();
    let phi = last.map_or(f64::NAN, |e| e.out[3]);
    let cost = phi + (integral - penalty - reg);
    let penalty_integral = (ot.n_pen > 0).then_some(penalty);
    let regularization_integral = ot.has_reg.then_some(reg);
    let parameters: Vec<f64> = last.map_or(vec![], |e| e.out[o_b..o_b + ot.n_b].to_vec());
    let (initial_time, final_time) = (
        t.first().copied().unwrap_or(f64::NAN),
        t.last().copied().unwrap_or(f64::NAN),
    );
    // Constraint reports.
    let mut constraints = Vec::new();
    let max_of = |vals: &mut dyn Iterator<Item = f64>| vals.fold(f64::NEG_INFINITY, f64::max);
    let bounds = ind.bvp.row_bounds();
    for (j, row) in ind.bvp.rows().iter().enumerate() {
        let bound = bounds[j];
        let (name, kind, vals): (String, ConstraintKind, Vec<f64>) = match *row {
            Row::Lower { control } => (
                format!("{} >= {bound}", cond.control_names[control]),
                ConstraintKind::ControlLower,
                fine.iter().map(|e| bound - e.u[control]).collect(),
            ),
            Row::Upper { control } => (
                format!("{} <= {bound}", cond.control_names[control]),
                ConstraintKind::ControlUpper,
                fine.iter().map(|e| e.u[control] - bound).collect(),
            ),
            Row::Mixed { index } if index < ot.n_h => (
                orig.mixed[index].name.clone(),
                ConstraintKind::Mixed,
                fine.iter().map(|e| e.out[o_h + index]).collect(),
            ),
            Row::Mixed { .. } => continue,
        };
        let flags: Vec<bool> = fine.iter().map(|e| e.active.contains(&j)).collect();
        let max_value = max_of(&mut vals.iter().copied());
        constraints.push(ConstraintReport {
            name,
            kind,
            max_violation: max_value.max(0.0),
            max_value,
            active_arcs: arcs(&tphys, &flags),
        });
    }
    // State constraints, then the penalty ones (no multiplier row): `g` at output `o`,
    // active where the converted row is in the active set or `g >= -active_tol`.
    let converted = orig.state_constraints.iter().enumerate().map(|(q, sc)| {
        let row = ind.chain.records.iter().find_map(|r| match r {
            StepRecord::StateToMixed { svic, mixed, .. } if *svic == q => ind
                .bvp
                .rows()
                .iter()
                .position(|row| *row == Row::Mixed { index: *mixed }),
            _ => None,
        });
        (&sc.name, o_g + q, row)
    });
    let penalized = orig.penalties.iter().enumerate().map(|(q, pen)| (&pen.name, o_pg + q, None));
    for (name, o, row) in converted.chain(penalized) {
        let vals: Vec<f64> = fine.iter().map(|e| e.out[o]).collect();
        let flags: Vec<bool> = fine
            .iter()
            .zip(&vals)
            .map(|(e, &g)| {
                row.is_some_and(|j| e.active.contains(&j)) || g >= -ind.settings.active_tol
            })
            .collect();
        let max_value = max_of(&mut vals.iter().copied());
        constraints.push(ConstraintReport {
            name: name.clone(),
            kind: ConstraintKind::State,
            max_violation: max_value.max(0.0),
            max_value,
            active_arcs: arcs(&tphys, &flags),
        });
    }
    for (q, k) in orig.integrals.iter().enumerate() {
        let excess = k.relation.excess(kint[q], ot.k_values[q]);
        constraints.push(ConstraintReport {
            name: k.name.clone(),
            kind: ConstraintKind::Integral,
            max_violation: excess.max(0.0),
            max_value: excess,
            active_arcs: Vec::new(),
        });
    }
    let mut multiplier_names: Vec<String> = Vec::new();
    for (row, bound) in ind.bvp.rows().iter().zip(&bounds) {
        multiplier_names.push(match *row {
            Row::Lower { control } => {
                format!("mu[{} >= {bound}]", cond.control_names[control])
            }
            Row::Upper { control } => {
                format!("mu[{} <= {bound}]", cond.control_names[control])
            }
            Row::Mixed { index } => format!("mu[{}]", cond.constraint_names[index]),
        });
    }
    let jumps = physical_times(&sol.mesh, &t, &sol.jumps);
    let nu0 = p.len().saturating_sub(l.nu.len());
    let boundary_multipliers = ind
        .chain
        .transformed
        .boundary_equations
        .iter()
        .zip(p.iter().skip(nu0))
        .map(|(e, &value)| BoundaryMultiplier {
            name: e.name.clone(),
            kind: e.kind,
            value,
        })
        .collect();
    OcpSolution {
        status: sol.status,
        c: ind.bvp.c(),
        state_names: orig.states.iter().map(|s| sym_name(&s.symbol)).collect(),
        control_names: cond.control_names.clone(),
        param_names: orig.params.iter().map(|b| sym_name(&b.symbol)).collect(),
        multiplier_names,
        t,
        states,
        controls,
        costates,
        rates,
        multipliers,
        hamiltonian,
        cost,
        penalty_integral,
        regularization_integral,
        initial_time,
        final_time,
        parameters,
        constraints,
        bc_residual: sol.bc_residual,
        max_residual: sol.max_residual,
        jumps,
        failed_points,
        stats: sol.stats.clone(),
        nodes: sol.n_nodes(),
        certificate: None,
        boundary_multipliers,
    }
}

/// The physical time of the BVP time `tau` with the BVP parameters `p`: `tau` itself, or
/// `t0 + tau T` under the chain's time scaling (`T` through eq 29's substitution where
/// bounded); NaN where `T` does not evaluate.
fn physical_time(chain: &Chain, tau: f64, p: &[f64]) -> f64 {
    let Some((t0, param)) = chain.records.iter().find_map(|r| match r {
        StepRecord::TimeScaling { t0, param, .. } => Some((*t0, *param)),
        _ => None,
    }) else {
        return tau;
    };
    let Some(&raw) = p.get(param) else { return f64::NAN };
    let duration = chain.records.iter().find_map(|r| match r {
        StepRecord::ParamSubstitution { index, value, .. } if *index == param => {
            let free = chain.transformed.params.get(param).map(|b| sym_name(&b.symbol));
            value.eval(&|name: &str| (Some(name) == free.as_deref()).then_some(raw)).ok()
        }
        _ => None,
    });
    t0 + tau * duration.unwrap_or(raw)
}

/// The physical times of the BVP times `at`, by linear interpolation of the node times
/// `t_phys` (physical) over `mesh` (BVP time): exact for the affine time scaling
/// `t = t0 + tau T` of a free final time, and the identity otherwise.
fn physical_times(mesh: &[f64], t_phys: &[f64], at: &[f64]) -> Vec<f64> {
    at.iter()
        .map(|&s| {
            let k = mesh.partition_point(|&m| m <= s).clamp(1, mesh.len() - 1) - 1;
            let h = mesh[k + 1] - mesh[k];
            if h > 0.0 {
                t_phys[k] + (s - mesh[k]) / h * (t_phys[k + 1] - t_phys[k])
            } else {
                t_phys[k]
            }
        })
        .collect()
}
