//! Direct collocation of an [`Ocp`]: Hermite–Simpson (separated form) or trapezoidal
//! (Betts, "Practical Methods for Optimal Control", 2nd ed., SIAM 2010, sec. 4.6), with
//! exact sparse first and second derivatives from `expr`.
//!
//! Time is normalized, `t = t0 + tau (tf - t0)`, `tau` on a mesh `0 = tau_0 < ... < tau_N = 1`;
//! with `T = tf - t0` and `dt_k = (tau_{k+1} - tau_k) T` (so a free `tf` is one more
//! variable). Variables, point by point: `w_p = (x_p, u_p)` at the nodes and, for
//! Hermite–Simpson, at the interval midpoints (points `0, 1/2, 1, 3/2, ..., N`), then the
//! parameters `b`, then `tf` if free:
//! ```text
//!   [ x_0 u_0 | x_1/2 u_1/2 | x_1 u_1 | ... | x_N u_N | b | tf ]
//! ```
//! Constraint rows, in this order:
//! ```text
//!   per interval k (Hermite–Simpson, 2n rows):
//!     Simpson  zeta_k = x_{k+1} - x_k - dt_k/6 (f_k + 4 f_{k+1/2} + f_{k+1}) = 0
//!     Hermite  eta_k  = x_{k+1/2} - (x_k + x_{k+1})/2 - dt_k/8 (f_k - f_{k+1}) = 0
//!   per interval k (trapezoidal, n rows):  x_{k+1} - x_k - dt_k/2 (f_k + f_{k+1}) = 0
//!   per point p: mixed constraints h(x_p, u_p, b, t_p) <= 0 and state constraints
//!                g(x_p, b, t_p) <= 0 (the direct method imposes g itself; the model's
//!                indirect handling method, e.g. FDA, is not used here)
//!   integral constraints: sum_k (Simpson or trapezoidal quadrature of k) = k_f
//!   boundary equations psi(x_0, x_N, b, tf) = 0
//! ```
//! Control and parameter bounds and fixed boundary values are variable bounds. The
//! objective is `phi(x_N, b, tf)` plus the same quadrature of `L`.
//!
//! Each interval, each point and the boundary is one compiled block (`blocks.rs`); the Hessian of
//! the Lagrangian is assembled from the blocks' symbolic Hessians (`expr::hessian`).

use super::blocks::{Assembled, Block, Instance, Target};
use super::nlp::{solve_nlp, Nlp, NlpSettings, NlpSolution, NlpStatus};
use super::DirectError;
use crate::expr::Expr;
use crate::ocp::{BoundaryKind, Relation, 
    final_symbol_name, initial_symbol_name, EndCondition, FinalTime, Ocp, FINAL_TIME, HOMOTOPY,
    INITIAL_TIME, TIME,
};

/// The collocation scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Scheme {
    /// Hermite–Simpson, separated form (midpoint states and controls are variables);
    /// 4th order for smooth problems.
    #[default]
    HermiteSimpson,
    /// Trapezoidal rule at the nodes; 2nd order.
    Trapezoidal,
}

impl Scheme {
    /// Collocation points per interval, ends included.
    fn points_per_interval(self) -> usize {
        match self {
            Scheme::HermiteSimpson => 3,
            Scheme::Trapezoidal => 2,
        }
    }
    /// Position of each point inside an interval, as a fraction of it.
    fn offsets(self) -> &'static [f64] {
        match self {
            Scheme::HermiteSimpson => &[0.0, 0.5, 1.0],
            Scheme::Trapezoidal => &[0.0, 1.0],
        }
    }
    /// Defect rows per interval and state.
    fn defects_per_state(self) -> usize {
        match self {
            Scheme::HermiteSimpson => 2,
            Scheme::Trapezoidal => 1,
        }
    }
}

/// Settings of a direct solve.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DirectSettings {
    /// Collocation scheme.
    pub scheme: Scheme,
    /// Number of mesh intervals (uniform mesh).
    pub intervals: usize,
    /// The value of the homotopy parameter `c` in the model's expressions (1 = the real
    /// problem).
    pub homotopy: f64,
    /// NLP solver settings.
    pub nlp: NlpSettings,
}

impl Default for DirectSettings {
    fn default() -> Self {
        DirectSettings {
            scheme: Scheme::default(),
            intervals: 50,
            homotopy: 1.0,
            nlp: NlpSettings::default(),
        }
    }
}

/// A direct solution in the user's variables, at every collocation point (nodes and, for
/// Hermite–Simpson, midpoints).
#[must_use]
#[derive(Debug, Clone, PartialEq)]
pub struct DirectSolution {
    /// How the NLP run ended.
    pub status: NlpStatus,
    /// The scheme used.
    pub scheme: Scheme,
    /// The cost `J` (the NLP objective).
    pub cost: f64,
    /// Physical time of each point.
    pub t: Vec<f64>,
    /// Whether each point is a mesh node (else an interval midpoint).
    pub is_node: Vec<bool>,
    /// `states[p][i]`.
    pub states: Vec<Vec<f64>>,
    /// `controls[p][j]`.
    pub controls: Vec<Vec<f64>>,
    /// Costate estimates `lambda[p][i]` from the defect multipliers: Hermite–Simpson
    /// `lambda(t_{k+1/2}) = -nu_k`, `lambda(t_k), lambda(t_{k+1}) = -nu_k -/+ (3/4) mu_k`
    /// (`nu`, `mu`: Simpson and Hermite defect multipliers; derivation at
    /// `Transcription::costates` in the source); second-order accurate.
    pub costates: Vec<Vec<f64>>,
    /// Path constraint multiplier estimates `mu[p][q]` (mixed constraints, then state
    /// constraints): the NLP multiplier divided by the point's quadrature weight.
    pub path_multipliers: Vec<Vec<f64>>,
    /// Parameter values `b`.
    pub parameters: Vec<f64>,
    /// Final time.
    pub final_time: f64,
    /// Largest constraint or bound violation of the NLP.
    pub max_violation: f64,
    /// The raw NLP solution (multipliers, statistics).
    pub nlp: NlpSolution,
}

/// Problem sizes and index maps of a transcription.
#[derive(Debug, Clone)]
struct Layout {
    scheme: Scheme,
    /// States, controls, parameters.
    n: usize,
    r: usize,
    n_b: usize,
    free_tf: bool,
    t0: f64,
    /// Fixed `tf`, or its guess.
    tf: f64,
    /// The mesh in `tau`.
    mesh: Vec<f64>,
    /// `tau` of every point.
    tau: Vec<f64>,
    /// Path constraints per point (mixed, then state).
    n_path: usize,
    n_mixed: usize,
    path_row0: usize,
    int_row0: usize,
    n_int: usize,
    psi_row0: usize,
    n_psi: usize,
}

impl Layout {
    fn intervals(&self) -> usize {
        self.mesh.len() - 1
    }
    fn n_points(&self) -> usize {
        self.tau.len()
    }
    /// Index of the first point of interval `k`.
    fn first_point(&self, k: usize) -> usize {
        k * (self.scheme.points_per_interval() - 1)
    }
    fn x(&self, p: usize, i: usize) -> usize {
        p * (self.n + self.r) + i
    }
    fn u(&self, p: usize, j: usize) -> usize {
        p * (self.n + self.r) + self.n + j
    }
    fn b(&self, k: usize) -> usize {
        self.n_points() * (self.n + self.r) + k
    }
    fn tf_index(&self) -> usize {
        self.b(self.n_b)
    }
    fn n_vars(&self) -> usize {
        self.b(self.n_b) + usize::from(self.free_tf)
    }
    fn defect_rows(&self) -> usize {
        self.n * self.scheme.defects_per_state()
    }
    /// Global indices of `b` and `tf` (if free), appended to each block's locals.
    fn shared_vars(&self) -> Vec<usize> {
        let mut v: Vec<usize> = (0..self.n_b).map(|k| self.b(k)).collect();
        if self.free_tf {
            v.push(self.tf_index());
        }
        v
    }
    /// Physical time of a `tau` for the final time `tf`.
    fn time(&self, tau: f64, tf: f64) -> f64 {
        self.t0 + tau * (tf - self.t0)
    }
}

/// A transcribed OCP: an [`Nlp`] plus the maps back to the user's variables.
pub struct Transcription {
    nlp: Assembled,
    layout: Layout,
    state_names: Vec<String>,
}

/// Local symbol names (a prefix no user identifier uses).
fn local_symbol(kind: &str, index: usize, point: usize) -> Expr {
    Expr::symbol(&format!("__direct_{kind}{index}_{point}"))
}

fn transcription_error(what: String) -> DirectError {
    DirectError::Transcription { what }
}

/// Builds the substitutions shared by all blocks: constants and `c` by their values,
/// `t0` by its value, and `tf` by its value when fixed.
fn common_substitutions(ocp: &Ocp, c: f64, layout: &Layout) -> Vec<(Expr, Expr)> {
    let mut pairs: Vec<(Expr, Expr)> = ocp
        .constants
        .iter()
        .map(|k| (Expr::symbol(&k.name), Expr::constant(k.value)))
        .collect();
    pairs.push((Expr::symbol(HOMOTOPY), Expr::constant(c)));
    pairs.push((Expr::symbol(INITIAL_TIME), Expr::constant(layout.t0)));
    if !layout.free_tf {
        pairs.push((Expr::symbol(FINAL_TIME), Expr::constant(layout.tf)));
    }
    pairs
}

/// The expression of `tf`: its symbol (a variable) when free, else its value.
fn tf_expr(layout: &Layout) -> Expr {
    if layout.free_tf {
        Expr::symbol(FINAL_TIME)
    } else {
        Expr::constant(layout.tf)
    }
}

/// The shared local variables `b` (the model's own symbols) and `tf` if free.
fn shared_symbols(ocp: &Ocp, layout: &Layout) -> Vec<Expr> {
    let mut z = ocp.parameter_symbols();
    if layout.free_tf {
        z.push(Expr::symbol(FINAL_TIME));
    }
    z
}

/// Substitution placing the model at one collocation point: states and controls by local
/// symbols, `t` by `t_point`.
fn point_substitution(
    ocp: &Ocp,
    common: &[(Expr, Expr)],
    xs: &[Expr],
    us: &[Expr],
    t_point: Expr,
) -> Vec<(Expr, Expr)> {
    let mut pairs = common.to_vec();
    pairs.extend(ocp.state_symbols().into_iter().zip(xs.iter().cloned()));
    pairs.extend(ocp.control_symbols().into_iter().zip(us.iter().cloned()));
    pairs.push((Expr::symbol(TIME), t_point));
    pairs
}

/// The interval block: defects, the quadrature of `L` and of the integrands.
///
/// Locals `z = [x_0 u_0 x_1 u_1 (x_2 u_2) b (tf)]`, data `[tau_k, h_k]`; outputs
/// `[defects (n or 2n), cost, integrals]` with the formulas of the module documentation.
fn interval_block(ocp: &Ocp, common: &[(Expr, Expr)], layout: &Layout) -> Result<Block, DirectError> {
    let (n, r, s) = (layout.n, layout.r, layout.scheme.points_per_interval());
    let (tau, h) = (Expr::symbol("__direct_tau"), Expr::symbol("__direct_h"));
    let span = tf_expr(layout) - layout.t0;
    let dt = &h * &span;
    let mut z = Vec::new();
    let (mut f, mut l, mut k) = (Vec::new(), Vec::new(), Vec::new());
    let mut xs_all = Vec::new();
    for (j, &off) in layout.scheme.offsets().iter().enumerate().take(s) {
        let xs: Vec<Expr> = (0..n).map(|i| local_symbol("x", i, j)).collect();
        let us: Vec<Expr> = (0..r).map(|i| local_symbol("u", i, j)).collect();
        let t_j = layout.t0 + (&tau + off * &h) * &span;
        let sub = point_substitution(ocp, common, &xs, &us, t_j);
        f.push(ocp.dynamics.iter().map(|e| e.substitute(&sub)).collect::<Vec<_>>());
        l.push(ocp.running_cost.substitute(&sub));
        k.push(
            ocp.integral_constraints.iter().map(|ic| ic.integrand.substitute(&sub)).collect::<Vec<_>>(),
        );
        z.extend(xs.iter().cloned());
        z.extend(us);
        xs_all.push(xs);
    }
    z.extend(shared_symbols(ocp, layout));
    let mut out = Vec::new();
    match layout.scheme {
        Scheme::HermiteSimpson => {
            let simpson = |a: &Expr, m: &Expr, b: &Expr| &dt / 6.0 * (a + 4.0 * m + b);
            for i in 0..n {
                out.push(&xs_all[2][i] - &xs_all[0][i] - simpson(&f[0][i], &f[1][i], &f[2][i]));
            }
            for i in 0..n {
                out.push(
                    &xs_all[1][i]
                        - (&xs_all[0][i] + &xs_all[2][i]) / 2.0
                        - &dt / 8.0 * (&f[0][i] - &f[2][i]),
                );
            }
            out.push(simpson(&l[0], &l[1], &l[2]));
            for ((k0, k1), k2) in k[0].iter().zip(&k[1]).zip(&k[2]) {
                out.push(simpson(k0, k1, k2));
            }
        }
        Scheme::Trapezoidal => {
            let trap = |a: &Expr, b: &Expr| &dt / 2.0 * (a + b);
            for i in 0..n {
                out.push(&xs_all[1][i] - &xs_all[0][i] - trap(&f[0][i], &f[1][i]));
            }
            out.push(trap(&l[0], &l[1]));
            for (k0, k1) in k[0].iter().zip(&k[1]) {
                out.push(trap(k0, k1));
            }
        }
    }
    Block::compile("interval equations", &out, &z, &[tau, h])
}

/// The point block: `[h(x, u, b, t), g(x, b, t)]` with locals `[x u b (tf)]`, data `[tau]`.
fn point_block(ocp: &Ocp, common: &[(Expr, Expr)], layout: &Layout) -> Result<Block, DirectError> {
    let tau = Expr::symbol("__direct_tau");
    let xs: Vec<Expr> = (0..layout.n).map(|i| local_symbol("x", i, 0)).collect();
    let us: Vec<Expr> = (0..layout.r).map(|i| local_symbol("u", i, 0)).collect();
    let t = layout.t0 + &tau * (tf_expr(layout) - layout.t0);
    let sub = point_substitution(ocp, common, &xs, &us, t);
    let out: Vec<Expr> = ocp
        .mixed_constraints
        .iter()
        .map(|c| c.h.substitute(&sub))
        .chain(ocp.state_constraints.iter().map(|c| c.g.substitute(&sub)))
        .collect();
    let mut z = xs;
    z.extend(us);
    z.extend(shared_symbols(ocp, layout));
    Block::compile("path constraints", &out, &z, &[tau])
}

/// The boundary block: `[phi, psi_1, ...]` with locals `[x(t0) x(tf) b (tf)]` (the
/// model's `x_0` / `x_f` symbols); `phi`'s state symbols mean `x(tf)`.
fn boundary_block(ocp: &Ocp, common: &[(Expr, Expr)], layout: &Layout) -> Result<Block, DirectError> {
    let x0: Vec<Expr> = ocp.states.iter().map(|s| Expr::symbol(&initial_symbol_name(&s.name))).collect();
    let xf: Vec<Expr> = ocp.states.iter().map(|s| Expr::symbol(&final_symbol_name(&s.name))).collect();
    let mut sub = common.to_vec();
    sub.extend(ocp.state_symbols().into_iter().zip(xf.iter().cloned()));
    sub.push((Expr::symbol(TIME), tf_expr(layout)));
    let out: Vec<Expr> = std::iter::once(ocp.terminal_cost.substitute(&sub))
        .chain(ocp.boundary_equations.iter().map(|b| b.psi.substitute(&sub)))
        .collect();
    let mut z = x0;
    z.extend(xf);
    z.extend(shared_symbols(ocp, layout));
    Block::compile("boundary conditions", &out, &z, &[])
}

/// Evaluates a model value (bound, fixed boundary value) at the homotopy value `c`.
fn value(ocp: &Ocp, e: &Expr, c: f64, what: impl FnOnce() -> String) -> Result<f64, DirectError> {
    ocp.eval_value(e, c).map_err(|err| transcription_error(format!("{}: {err}", what())))
}

/// Checks a mesh in `tau`: at least two points, strictly increasing from 0 to 1.
fn check_mesh(mesh: &[f64]) -> Result<(), DirectError> {
    let ok = mesh.len() >= 2
        && mesh[0] == 0.0
        && mesh[mesh.len() - 1] == 1.0
        && mesh.windows(2).all(|w| w[1] > w[0]);
    if ok {
        Ok(())
    } else {
        Err(transcription_error(format!(
            "the mesh must increase strictly from 0 to 1 with at least 2 points, got {mesh:?}"
        )))
    }
}

impl Transcription {
    /// Transcribes `ocp` on a uniform mesh of `intervals` intervals.
    pub fn uniform(ocp: &Ocp, intervals: usize, scheme: Scheme, c: f64) -> Result<Self, DirectError> {
        if intervals == 0 {
            return Err(transcription_error("the mesh needs at least one interval".into()));
        }
        let mesh: Vec<f64> = (0..=intervals).map(|k| k as f64 / intervals as f64).collect();
        Self::new(ocp, &mesh, scheme, c)
    }

    /// Transcribes `ocp` on the mesh `0 = tau_0 < ... < tau_N = 1` of normalized time, with
    /// the homotopy parameter at `c`.
    pub fn new(ocp: &Ocp, mesh: &[f64], scheme: Scheme, c: f64) -> Result<Self, DirectError> {
        check_mesh(mesh)?;
        let (free_tf, tf) = match ocp.horizon.tf {
            FinalTime::Fixed(v) => (false, v),
            FinalTime::Free { guess, .. } => (true, guess),
        };
        let mut tau = Vec::new();
        for w in mesh.windows(2) {
            for &off in &scheme.offsets()[..scheme.points_per_interval() - 1] {
                tau.push(w[0] + off * (w[1] - w[0]));
            }
        }
        tau.push(1.0);
        let n_mixed = ocp.mixed_constraints.len();
        let n_path = n_mixed + ocp.state_constraints.len();
        let mut layout = Layout {
            scheme,
            n: ocp.states.len(),
            r: ocp.controls.len(),
            n_b: ocp.parameters.len(),
            free_tf,
            t0: ocp.horizon.t0,
            tf,
            mesh: mesh.to_vec(),
            tau,
            n_path,
            n_mixed,
            path_row0: 0,
            int_row0: 0,
            n_int: ocp.integral_constraints.len(),
            psi_row0: 0,
            n_psi: ocp.boundary_equations.len(),
        };
        layout.path_row0 = layout.intervals() * layout.defect_rows();
        layout.int_row0 = layout.path_row0 + layout.n_points() * n_path;
        layout.psi_row0 = layout.int_row0 + layout.n_int;
        let m = layout.psi_row0 + layout.n_psi;

        let common = common_substitutions(ocp, c, &layout);
        let mut blocks = vec![interval_block(ocp, &common, &layout)?];
        let mut instances = Vec::new();
        Self::place_intervals(&layout, &mut instances);
        if n_path > 0 {
            blocks.push(point_block(ocp, &common, &layout)?);
            Self::place_points(&layout, blocks.len() - 1, &mut instances);
        }
        blocks.push(boundary_block(ocp, &common, &layout)?);
        Self::place_boundary(&layout, blocks.len() - 1, &mut instances);

        let mut nlp = Assembled::new(blocks, instances, layout.n_vars(), m);
        Self::set_bounds(ocp, c, &layout, &mut nlp)?;
        let mut tr = Transcription {
            nlp,
            layout,
            state_names: ocp.states.iter().map(|s| s.name.clone()).collect(),
        };
        tr.default_guess(ocp, c)?;
        Ok(tr)
    }

    fn place_intervals(layout: &Layout, instances: &mut Vec<Instance>) {
        let (n, r) = (layout.n, layout.r);
        for k in 0..layout.intervals() {
            let p0 = layout.first_point(k);
            let mut vars = Vec::new();
            for j in 0..layout.scheme.points_per_interval() {
                vars.extend((0..n).map(|i| layout.x(p0 + j, i)));
                vars.extend((0..r).map(|i| layout.u(p0 + j, i)));
            }
            vars.extend(layout.shared_vars());
            let mut targets: Vec<Target> =
                (0..layout.defect_rows()).map(|i| Target::Row(k * layout.defect_rows() + i)).collect();
            targets.push(Target::Objective);
            targets.extend((0..layout.n_int).map(|q| Target::Row(layout.int_row0 + q)));
            instances.push(Instance {
                block: 0,
                vars,
                data: vec![layout.mesh[k], layout.mesh[k + 1] - layout.mesh[k]],
                targets,
            });
        }
    }

    fn place_points(layout: &Layout, block: usize, instances: &mut Vec<Instance>) {
        for p in 0..layout.n_points() {
            let mut vars: Vec<usize> = (0..layout.n).map(|i| layout.x(p, i)).collect();
            vars.extend((0..layout.r).map(|i| layout.u(p, i)));
            vars.extend(layout.shared_vars());
            let row0 = layout.path_row0 + p * layout.n_path;
            instances.push(Instance {
                block,
                vars,
                data: vec![layout.tau[p]],
                targets: (0..layout.n_path).map(|q| Target::Row(row0 + q)).collect(),
            });
        }
    }

    fn place_boundary(layout: &Layout, block: usize, instances: &mut Vec<Instance>) {
        let last = layout.n_points() - 1;
        let mut vars: Vec<usize> = (0..layout.n).map(|i| layout.x(0, i)).collect();
        vars.extend((0..layout.n).map(|i| layout.x(last, i)));
        vars.extend(layout.shared_vars());
        let mut targets = vec![Target::Objective];
        targets.extend((0..layout.n_psi).map(|q| Target::Row(layout.psi_row0 + q)));
        instances.push(Instance { block, vars, data: vec![], targets });
    }

    /// Variable bounds (controls at every point, parameters, `tf`, fixed boundary values)
    /// and constraint bounds (defects and `psi` = 0 or <= 0, path <= 0, integrals `=`, `<=` or `>=` `k_f`).
    fn set_bounds(ocp: &Ocp, c: f64, layout: &Layout, nlp: &mut Assembled) -> Result<(), DirectError> {
        for (j, ctl) in ocp.controls.iter().enumerate() {
            let lo = match &ctl.lower {
                Some(e) => value(ocp, e, c, || format!("lower bound of control {}", ctl.name))?,
                None => f64::NEG_INFINITY,
            };
            let hi = match &ctl.upper {
                Some(e) => value(ocp, e, c, || format!("upper bound of control {}", ctl.name))?,
                None => f64::INFINITY,
            };
            for p in 0..layout.n_points() {
                nlp.x_l[layout.u(p, j)] = lo;
                nlp.x_u[layout.u(p, j)] = hi;
            }
        }
        for (k, par) in ocp.parameters.iter().enumerate() {
            if let Some(e) = &par.lower {
                nlp.x_l[layout.b(k)] = value(ocp, e, c, || format!("lower bound of parameter {}", par.name))?;
            }
            if let Some(e) = &par.upper {
                nlp.x_u[layout.b(k)] = value(ocp, e, c, || format!("upper bound of parameter {}", par.name))?;
            }
        }
        if let FinalTime::Free { lower, upper, .. } = ocp.horizon.tf {
            // tf > t0 keeps the time scaling T = tf - t0 positive.
            nlp.x_l[layout.tf_index()] = lower.unwrap_or(layout.t0).max(layout.t0);
            nlp.x_u[layout.tf_index()] = upper.unwrap_or(f64::INFINITY);
        }
        let last = layout.n_points() - 1;
        for (i, st) in ocp.states.iter().enumerate() {
            for (cond, p, end) in [(&st.initial, 0, "initial"), (&st.terminal, last, "terminal")] {
                if let EndCondition::Fixed(e) = cond {
                    let v = value(ocp, e, c, || format!("{end} value of state {}", st.name))?;
                    nlp.x_l[layout.x(p, i)] = v;
                    nlp.x_u[layout.x(p, i)] = v;
                }
            }
        }
        // Defects and psi: [0, 0] (the default); path constraints: (-inf, 0].
        for row in layout.path_row0..layout.int_row0 {
            nlp.g_l[row] = f64::NEG_INFINITY;
        }
        for (q, ic) in ocp.integral_constraints.iter().enumerate() {
            let v = value(ocp, &ic.value, c, || format!("value of integral constraint {}", ic.name))?;
            let (lo, hi) = match ic.relation {
                Relation::Equal => (v, v),
                Relation::AtMost => (f64::NEG_INFINITY, v),
                Relation::AtLeast => (v, f64::INFINITY),
            };
            nlp.g_l[layout.int_row0 + q] = lo;
            nlp.g_u[layout.int_row0 + q] = hi;
        }
        for (q, bc) in ocp.boundary_equations.iter().enumerate() {
            if bc.kind == BoundaryKind::Inequality {
                nlp.g_l[layout.psi_row0 + q] = f64::NEG_INFINITY;
            }
        }
        Ok(())
    }

    /// The default starting point: each state linear between its fixed end values (constant
    /// if only one end is fixed, 0 if none), controls 0 moved into their bounds, parameters
    /// and `tf` at their guesses.
    fn default_guess(&mut self, ocp: &Ocp, c: f64) -> Result<(), DirectError> {
        let mut ends = Vec::new();
        for st in &ocp.states {
            let a = st.initial.value().map(|e| value(ocp, e, c, || format!("initial value of {}", st.name)));
            let b = st.terminal.value().map(|e| value(ocp, e, c, || format!("terminal value of {}", st.name)));
            let (a, b) = (a.transpose()?, b.transpose()?);
            ends.push(match (a, b) {
                (Some(a), Some(b)) => (a, b),
                (Some(a), None) => (a, a),
                (None, Some(b)) => (b, b),
                (None, None) => (0.0, 0.0),
            });
        }
        let l = &self.layout;
        let nlp = &mut self.nlp;
        for p in 0..l.n_points() {
            for (i, &(a, b)) in ends.iter().enumerate() {
                nlp.x0[l.x(p, i)] = a + (b - a) * l.tau[p];
            }
            for j in 0..l.r {
                let k = l.u(p, j);
                nlp.x0[k] = 0.0_f64.clamp(nlp.x_l[k], nlp.x_u[k]);
            }
        }
        for (k, par) in ocp.parameters.iter().enumerate() {
            nlp.x0[l.b(k)] = par.guess.clamp(nlp.x_l[l.b(k)], nlp.x_u[l.b(k)]);
        }
        if l.free_tf {
            nlp.x0[l.tf_index()] = l.tf;
        }
        Ok(())
    }

    /// Replaces the starting states and controls by `guess(t) = (x, u)` at every point
    /// (physical time, with `tf` at its guess); e.g. an indirect solution to verify.
    pub fn set_guess(&mut self, guess: &dyn Fn(f64) -> (Vec<f64>, Vec<f64>)) -> Result<(), DirectError> {
        let l = &self.layout;
        for p in 0..l.n_points() {
            let t = l.time(l.tau[p], l.tf);
            let (x, u) = guess(t);
            if x.len() != l.n || u.len() != l.r {
                return Err(DirectError::DimensionMismatch {
                    what: "guess (states + controls)",
                    expected: l.n + l.r,
                    found: x.len() + u.len(),
                });
            }
            for (i, xi) in x.into_iter().enumerate() {
                self.nlp.x0[l.x(p, i)] = xi;
            }
            for (j, uj) in u.into_iter().enumerate() {
                self.nlp.x0[l.u(p, j)] = uj;
            }
        }
        Ok(())
    }

    /// The NLP (for [`solve_nlp`], derivative checks, benchmarks).
    #[must_use]
    pub fn nlp(&self) -> &dyn Nlp {
        &self.nlp
    }

    /// Number of collocation points (nodes and midpoints).
    #[must_use]
    pub fn n_points(&self) -> usize {
        self.layout.n_points()
    }

    /// Names of the states, in order.
    #[must_use]
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// Solves the NLP and maps the result back.
    pub fn solve(&self, settings: &NlpSettings) -> Result<DirectSolution, DirectError> {
        let sol = solve_nlp(&self.nlp, settings)?;
        Ok(self.extract(sol))
    }

    /// Maps an NLP solution to states, controls, costates and multipliers per point.
    pub fn extract(&self, sol: NlpSolution) -> DirectSolution {
        let l = &self.layout;
        let tf = if l.free_tf { sol.x[l.tf_index()] } else { l.tf };
        let points = 0..l.n_points();
        let states = points.clone().map(|p| (0..l.n).map(|i| sol.x[l.x(p, i)]).collect()).collect();
        let controls = points.clone().map(|p| (0..l.r).map(|j| sol.x[l.u(p, j)]).collect()).collect();
        let stride = l.scheme.points_per_interval() - 1;
        DirectSolution {
            status: sol.status,
            scheme: l.scheme,
            cost: sol.objective,
            t: l.tau.iter().map(|&tau| l.time(tau, tf)).collect(),
            is_node: points.map(|p| p % stride == 0).collect(),
            states,
            controls,
            costates: self.costates(&sol.lambda),
            path_multipliers: self.path_multipliers(&sol.lambda, tf),
            parameters: (0..l.n_b).map(|k| sol.x[l.b(k)]).collect(),
            final_time: tf,
            max_violation: sol.max_violation,
            nlp: sol,
        }
    }

    /// Costate estimates at every point from the defect multipliers.
    ///
    /// With IPOPT's Lagrangian `J + nu^T zeta + eta-multipliers^T eta` and the defects in
    /// integrated form (not divided by `h`), stationarity in the states is a discrete
    /// adjoint equation. For Hermite–Simpson, `d/dx_{k+1/2}` gives
    /// `mu_k = (2 dt_k / 3) (f_x^T nu_k - L_x - h_x^T rho / w)` and the node conditions are
    /// consistent, to O(dt), with
    /// ```text
    ///   lambda(t_{k+1/2}) = -nu_k,      lambda'(t_{k+1/2}) = 3 mu_k / (2 dt_k),
    ///   lambda(t_k)       = -nu_k - (3/4) mu_k,   lambda(t_{k+1}) = -nu_k + (3/4) mu_k,
    /// ```
    /// (a Taylor step of `dt_k/2` from the midpoint); interior nodes average their two
    /// intervals' values. For the trapezoidal rule `-nu_k` estimates `lambda` at the interval
    /// centre; nodes take the average of neighbouring intervals, the two ends a linear
    /// extrapolation. (Were the defects divided by `dt_k`, every multiplier would carry an
    /// extra factor `dt_k`.) The sign follows from IPOPT's convention `L = f + lambda^T g`.
    #[allow(clippy::needless_range_loop)] // index formulas read like the derivation
    fn costates(&self, lambda: &[f64]) -> Vec<Vec<f64>> {
        let l = &self.layout;
        let (n, nk) = (l.n, l.intervals());
        let rows = l.defect_rows();
        let nu = |k: usize, i: usize| lambda[k * rows + i];
        let mut out = vec![vec![0.0; n]; l.n_points()];
        match l.scheme {
            Scheme::HermiteSimpson => {
                let mu = |k: usize, i: usize| lambda[k * rows + n + i];
                for i in 0..n {
                    for k in 0..nk {
                        out[2 * k + 1][i] = -nu(k, i);
                    }
                    out[0][i] = -nu(0, i) - 0.75 * mu(0, i);
                    out[2 * nk][i] = -nu(nk - 1, i) + 0.75 * mu(nk - 1, i);
                    for k in 1..nk {
                        let left = -nu(k - 1, i) + 0.75 * mu(k - 1, i);
                        let right = -nu(k, i) - 0.75 * mu(k, i);
                        out[2 * k][i] = 0.5 * (left + right);
                    }
                }
            }
            Scheme::Trapezoidal => {
                let centre = |k: usize| 0.5 * (l.mesh[k] + l.mesh[k + 1]);
                for i in 0..n {
                    for k in 1..nk {
                        out[k][i] = -0.5 * (nu(k - 1, i) + nu(k, i));
                    }
                    if nk == 1 {
                        out[0][i] = -nu(0, i);
                        out[1][i] = -nu(0, i);
                        continue;
                    }
                    let extrapolate = |ka: usize, kb: usize, tau: f64| {
                        let (ta, tb) = (centre(ka), centre(kb));
                        -nu(ka, i) + (-nu(kb, i) + nu(ka, i)) * (tau - ta) / (tb - ta)
                    };
                    out[0][i] = extrapolate(0, 1, 0.0);
                    out[nk][i] = extrapolate(nk - 2, nk - 1, 1.0);
                }
            }
        }
        out
    }

    /// Path multiplier estimates `rho_{p,q} / w_p`, with `w_p` the quadrature weight of
    /// point `p` in physical time (Simpson: `dt/6` per adjacent interval at a node,
    /// `4 dt/6` at a midpoint; trapezoidal: `dt/2` per adjacent interval).
    fn path_multipliers(&self, lambda: &[f64], tf: f64) -> Vec<Vec<f64>> {
        let l = &self.layout;
        let span = tf - l.t0;
        let mut w = vec![0.0; l.n_points()];
        for k in 0..l.intervals() {
            let dt = (l.mesh[k + 1] - l.mesh[k]) * span;
            let p0 = l.first_point(k);
            match l.scheme {
                Scheme::HermiteSimpson => {
                    w[p0] += dt / 6.0;
                    w[p0 + 1] += 4.0 * dt / 6.0;
                    w[p0 + 2] += dt / 6.0;
                }
                Scheme::Trapezoidal => {
                    w[p0] += dt / 2.0;
                    w[p0 + 1] += dt / 2.0;
                }
            }
        }
        (0..l.n_points())
            .map(|p| (0..l.n_path).map(|q| lambda[l.path_row0 + p * l.n_path + q] / w[p]).collect())
            .collect()
    }

    /// The defect residuals of a point `x` of the NLP, max over all rows (a check that a
    /// given trajectory satisfies the collocation equations).
    #[must_use]
    pub fn max_defect(&self, x: &[f64]) -> f64 {
        let mut g = vec![0.0; self.nlp.m];
        self.nlp.constraints(x, &mut g);
        g[..self.layout.path_row0].iter().fold(0.0, |a, v| a.max(v.abs()))
    }

    /// Cost contributions per interval at `x` (for diagnostics).
    #[must_use]
    pub fn interval_costs(&self, x: &[f64]) -> Vec<f64> {
        let rows = self.layout.defect_rows();
        let nk = self.layout.intervals();
        let all = self.nlp.instance_values(x);
        all.iter().take(nk).map(|v| v[rows]).collect()
    }

    /// Number of mixed constraints among the path constraints (they come first).
    #[must_use]
    pub fn n_mixed(&self) -> usize {
        self.layout.n_mixed
    }
}

/// Transcribes `ocp` on a uniform mesh and solves it.
pub fn solve_direct(ocp: &Ocp, settings: &DirectSettings) -> Result<DirectSolution, DirectError> {
    let tr = Transcription::uniform(ocp, settings.intervals, settings.scheme, settings.homotopy)?;
    tr.solve(&settings.nlp)
}

/// Sub-panels per mesh interval of the composite Simpson rule in
/// [`DirectSolution::trajectory_sq_error`] (4 panels: the interpolant is sampled at
/// eighths of each interval).
const SQ_ERROR_PANELS: usize = 4;

impl DirectSolution {
    /// Index of the mesh interval containing `t` (clamped to the horizon) and its first point.
    fn interval_of(&self, t: f64) -> usize {
        let stride = match self.scheme {
            Scheme::HermiteSimpson => 2,
            Scheme::Trapezoidal => 1,
        };
        let intervals = (self.t.len() - 1) / stride;
        let nodes = |k: usize| self.t[k * stride];
        // First interval whose right node is >= t (binary search on the nodes).
        let (mut lo, mut hi) = (0, intervals - 1);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if nodes(mid + 1) < t {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo * stride
    }

    /// Interpolates point values `v[p][i]` at `t`: Hermite–Simpson uses the quadratic
    /// through the node, midpoint and node values of the interval (third-order accurate;
    /// the control of the separated form is this quadratic, Betts 2010 sec. 4.6.6),
    /// trapezoidal the straight line between the nodes. `t` is clamped to the horizon.
    fn interpolate(&self, v: &[Vec<f64>], t: f64) -> Vec<f64> {
        let p = self.interval_of(t);
        match self.scheme {
            Scheme::HermiteSimpson => {
                let (ta, tb) = (self.t[p], self.t[p + 2]);
                let s = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
                // Lagrange basis on s = 0, 1/2, 1.
                let (wa, wm, wb) = ((2.0 * s - 1.0) * (s - 1.0), 4.0 * s * (1.0 - s), s * (2.0 * s - 1.0));
                (0..v[p].len()).map(|i| wa * v[p][i] + wm * v[p + 1][i] + wb * v[p + 2][i]).collect()
            }
            Scheme::Trapezoidal => {
                let (ta, tb) = (self.t[p], self.t[p + 1]);
                let s = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
                (0..v[p].len()).map(|i| (1.0 - s) * v[p][i] + s * v[p + 1][i]).collect()
            }
        }
    }

    /// The states at time `t` (see `interpolate` for the interpolant).
    #[must_use]
    pub fn state_at(&self, t: f64) -> Vec<f64> {
        self.interpolate(&self.states, t)
    }

    /// The controls at time `t`.
    #[must_use]
    pub fn control_at(&self, t: f64) -> Vec<f64> {
        self.interpolate(&self.controls, t)
    }

    /// The costate estimates at time `t`.
    #[must_use]
    pub fn costate_at(&self, t: f64) -> Vec<f64> {
        self.interpolate(&self.costates, t)
    }

    /// `int_{t0}^{tf} |x(t) - other(t)|^2 dt` (the paper's Fig. 7 measure), with `x` the
    /// interpolated direct states, by the composite Simpson rule on
    /// `SQ_ERROR_PANELS` = 4 panels per mesh interval.
    #[must_use]
    pub fn trajectory_sq_error(&self, other: &dyn Fn(f64) -> Vec<f64>) -> f64 {
        let sq = |t: f64| -> f64 {
            let (a, b) = (self.state_at(t), other(t));
            a.iter().zip(&b).map(|(x, y)| (x - y) * (x - y)).sum()
        };
        let nodes: Vec<f64> = self.t.iter().zip(&self.is_node).filter(|(_, &n)| n).map(|(&t, _)| t).collect();
        let mut total = 0.0;
        for w in nodes.windows(2) {
            let h = (w[1] - w[0]) / SQ_ERROR_PANELS as f64;
            for j in 0..SQ_ERROR_PANELS {
                let a = w[0] + j as f64 * h;
                total += h / 6.0 * (sq(a) + 4.0 * sq(a + 0.5 * h) + sq(a + h));
            }
        }
        total
    }
}
