//! Step 5: Pontryagin's necessary conditions of a transformed problem (no integrals, fixed
//! horizon, no state constraints), as symbolic expressions.
//!
//! ```text
//!   H   = L + lambda^T f                                    (eq 8 without mu)
//!   Lag = H + mu^T h            (stationarity: Lag_u = 0, eq 11; mu >= 0, mu h = 0, eq 12)
//!   lambda' = -(H_x + w mu^T h_x),   m' = -(H_b + w mu^T h_b)           (eqs 9, 13)
//! ```
//! with `w = c` (the paper's homotopy factor on the multiplier terms, eqs 38-40) or `w = 1`.
//! Boundary conditions per state: fixed value, or transversality
//! `lambda_i(tf) = phi_{x_i} + sum_k nu_k psi_k,x_i` (terminal equations) and
//! `lambda_i(t0) = -sum_k nu_k psi_k,x_i` (initial equations); `m(t0) = 0`,
//! `m(tf) = phi_b + sum_k nu_k psi_k,b` (for a bounded `b` its projected form, see
//! `param_stationarity`); and `psi_k = 0`.

use super::normal::{sym_name, BoundaryKind, EndCondition, End, NormalOcp, ParamBound};
use crate::expr::{hessian, max, min, sat, Expr};

/// Whether the multiplier terms of the costate equations carry the homotopy factor `c`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MultiplierHomotopy {
    /// `lambda' = -(H_x + s mu^T h_x)` with the problem's own `multiplier_scale` `s`
    /// (1 unless the problem declares one).
    #[default]
    None,
    /// `lambda' = -(H_x + c mu^T h_x)` (paper eqs 38-40), overriding the problem's scale: at
    /// `c = 0` the constraints act on the control only, an easier auxiliary problem.
    FactorC,
}

/// The symbols of the BVP and the order of the tape input vector
/// `V = [t, x, lambda, m, b, nu, u, mu, constants, c]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The independent variable (scaled time `tau` in `[0, 1]` when the chain scaled time).
    pub t: Expr,
    /// States `x` of the transformed problem (`n` of them, including states the chain added).
    pub x: Vec<Expr>,
    /// Costates `lambda_{x_i}`, one per state, with `lambda' = -(H_x + w mu^T h_x)`.
    pub lambda: Vec<Expr>,
    /// Parameter costates `m_{b_k}`, one per parameter, with `m' = -(H_b + w mu^T h_b)`.
    pub m: Vec<Expr>,
    /// Unknown parameters `b` of the transformed problem (`n_b` of them).
    pub b: Vec<Expr>,
    /// Multipliers `nu_1..nu_{n_nu}` of the boundary equations `psi = 0` (BVP parameters).
    pub nu: Vec<Expr>,
    /// Controls `u`, which the control law gives as functions of `(t, x, lambda, b)`.
    pub u: Vec<Expr>,
    /// Multipliers `mu_1..` of the mixed constraints `h <= 0` (`mu >= 0`, `mu h = 0`).
    pub mu: Vec<Expr>,
    /// Named constants, kept as symbols so that a continuation can vary them.
    pub constants: Vec<Expr>,
    /// The homotopy parameter `c`.
    pub c: Expr,
}

impl Layout {
    /// All symbols in the order of `V`.
    #[must_use]
    pub fn inputs(&self) -> Vec<Expr> {
        let mut v = vec![self.t.clone()];
        for s in [
            &self.x,
            &self.lambda,
            &self.m,
            &self.b,
            &self.nu,
            &self.u,
            &self.mu,
            &self.constants,
        ] {
            v.extend(s.iter().cloned());
        }
        v.push(self.c.clone());
        v
    }
    /// `n` states.
    #[must_use]
    pub fn n(&self) -> usize {
        self.x.len()
    }
    /// BVP dimension `2n + n_b`.
    #[must_use]
    pub fn ny(&self) -> usize {
        2 * self.x.len() + self.b.len()
    }
    /// BVP parameters `n_b + n_nu`.
    #[must_use]
    pub fn np(&self) -> usize {
        self.b.len() + self.nu.len()
    }
    /// Offset of `x` in `V` (1, after `t`).
    #[must_use]
    pub fn off_x(&self) -> usize {
        1
    }
    /// Offset of `lambda` in `V`: `1 + n`.
    #[must_use]
    pub fn off_lambda(&self) -> usize {
        1 + self.x.len()
    }
    /// Offset of `m` in `V`: `1 + 2n`.
    #[must_use]
    pub fn off_m(&self) -> usize {
        1 + 2 * self.x.len()
    }
    /// Offset of `b` in `V`, after `m`.
    #[must_use]
    pub fn off_b(&self) -> usize {
        self.off_m() + self.m.len()
    }
    /// Offset of `nu` in `V`, after `b`.
    #[must_use]
    pub fn off_nu(&self) -> usize {
        self.off_b() + self.b.len()
    }
    /// Offset of `u` in `V`, after `nu`.
    #[must_use]
    pub fn off_u(&self) -> usize {
        self.off_nu() + self.nu.len()
    }
    /// Offset of `mu` in `V`, after `u`.
    #[must_use]
    pub fn off_mu(&self) -> usize {
        self.off_u() + self.u.len()
    }
    /// Offset of the constants in `V`, after `mu`.
    #[must_use]
    pub fn off_const(&self) -> usize {
        self.off_mu() + self.mu.len()
    }
    /// Offset of `c` in `V`: the last entry, after the constants.
    #[must_use]
    pub fn off_c(&self) -> usize {
        self.off_const() + self.constants.len()
    }
    /// Length of `V`.
    #[must_use]
    pub fn len(&self) -> usize {
        self.off_c() + 1
    }
    /// Never empty (always has `t` and `c`).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }
    /// `z = (x, lambda, b)`: the variables the control law depends on.
    #[must_use]
    pub fn z(&self) -> Vec<Expr> {
        let mut v = self.x.clone();
        v.extend(self.lambda.iter().cloned());
        v.extend(self.b.iter().cloned());
        v
    }
}

/// One boundary condition with its meaning (for `derive` and diagnostics).
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryCondition {
    /// Human-readable description, e.g. `x1(t0) = 0` or `lambda_x2(tf) = phi_x2`.
    pub label: String,
    /// Residual in the BC symbols (see [`Conditions::bc_inputs`]).
    pub residual: Expr,
}

/// The derived conditions (all expressions over [`Layout::inputs`], BCs over `bc_inputs`).
#[derive(Debug, Clone, PartialEq)]
pub struct Conditions {
    /// The symbols.
    pub layout: Layout,
    /// Names of the mixed constraints (`mu` order).
    pub constraint_names: Vec<String>,
    /// Names of the transformed problem's states, in `x` order (before the BVP adds the
    /// costates).
    pub state_names: Vec<String>,
    /// Names of the controls, in `u` order.
    pub control_names: Vec<String>,
    /// Names of the transformed problem's parameters, in `b` order.
    pub param_names: Vec<String>,
    /// Control boxes `(lo, hi)`, `lo <= u_j <= hi`, in `u` order: expressions of constants
    /// and `c` (`None`: unbounded on that side).
    pub boxes: Vec<(Option<Expr>, Option<Expr>)>,
    /// `H = L + lambda^T f`.
    pub hamiltonian: Expr,
    /// `Lag = H + mu^T h` (stationarity).
    pub lagrangian: Expr,
    /// `h` (mixed constraints).
    pub h: Vec<Expr>,
    /// Softness `rho_k >= 0` of each mixed row (a mixed constraint's softness, [`crate::ocp::MixedConstraint::softness`]).
    pub softness: Vec<Expr>,
    /// `F = (f, -(H_x + w mu^T h_x), -(H_b + w mu^T h_b))`.
    pub rhs: Vec<Expr>,
    /// `Lag_u`.
    pub lag_u: Vec<Expr>,
    /// `Lag_uu` (row-major rows).
    pub lag_uu: Vec<Vec<Expr>>,
    /// Boundary conditions (`2n + 2 n_b + n_nu` of them).
    pub bcs: Vec<BoundaryCondition>,
    /// Symbols of `ya = [x(t0), lambda(t0), m(t0)]` in the BCs (`x1_t0`, ...; `2n + n_b`).
    pub bc_ya: Vec<Expr>,
    /// Symbols of `yb = [x(tf), lambda(tf), m(tf)]` in the BCs (`x1_tf`, ...; `2n + n_b`).
    pub bc_yb: Vec<Expr>,
    /// Start of the interval of the independent variable (0 under time scaling).
    pub t0: f64,
    /// End of the interval of the independent variable (1 under time scaling).
    pub tf: f64,
    /// The multiplier homotopy used.
    pub multiplier_homotopy: MultiplierHomotopy,
}

impl Conditions {
    /// Inputs of the BC tapes: `[ya, yb, b, nu, constants, c]`.
    #[must_use]
    pub fn bc_inputs(&self) -> Vec<Expr> {
        let l = &self.layout;
        let mut v = self.bc_ya.clone();
        v.extend(self.bc_yb.iter().cloned());
        v.extend(l.b.iter().cloned());
        v.extend(l.nu.iter().cloned());
        v.extend(l.constants.iter().cloned());
        v.push(l.c.clone());
        v
    }
}

/// `sum_k a_k b_k`.
fn dot(a: &[Expr], b: &[Expr]) -> Expr {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Derives the conditions of a transformed problem (see the module documentation).
///
/// # Panics
/// If the problem still has integrals, state constraints or a free horizon (run
/// [`super::steps::run_chain`] first; a programming error).
#[must_use]
pub(crate) fn derive_conditions(ocp: &NormalOcp, homotopy: MultiplierHomotopy) -> Conditions {
    assert!(
        ocp.integrals.is_empty() && ocp.state_constraints.is_empty(),
        "run the chain first"
    );
    let (t0, tf) = match ocp.horizon {
        super::normal::Horizon::Fixed { t0, tf } => (t0, tf),
        super::normal::Horizon::FreeFinal { .. } => panic!("run the chain first (free horizon)"),
    };
    let x = ocp.state_symbols();
    let u = ocp.control_symbols();
    let b = ocp.param_symbols();
    let lambda: Vec<Expr> = x
        .iter()
        .map(|s| Expr::symbol(&format!("lambda_{}", sym_name(s))))
        .collect();
    let m: Vec<Expr> = b
        .iter()
        .map(|s| Expr::symbol(&format!("m_{}", sym_name(s))))
        .collect();
    let mu: Vec<Expr> = (0..ocp.mixed.len())
        .map(|k| Expr::symbol(&format!("mu_{}", k + 1)))
        .collect();
    let nu: Vec<Expr> = (0..ocp.boundary_equations.len())
        .map(|k| Expr::symbol(&format!("nu_{}", k + 1)))
        .collect();
    let layout = Layout {
        t: ocp.time.clone(),
        x: x.clone(),
        lambda: lambda.clone(),
        m: m.clone(),
        b: b.clone(),
        nu: nu.clone(),
        u: u.clone(),
        mu: mu.clone(),
        constants: ocp.constants.iter().map(|(s, _)| s.clone()).collect(),
        c: ocp.homotopy.clone(),
    };
    let h: Vec<Expr> = ocp.mixed.iter().map(|m| m.h.clone()).collect();
    let hamiltonian = &ocp.running_cost + dot(&lambda, &ocp.dynamics);
    let mu_h = dot(&mu, &h);
    let lagrangian = &hamiltonian + &mu_h;
    let w = match homotopy {
        MultiplierHomotopy::None => ocp.multiplier_scale.clone(),
        MultiplierHomotopy::FactorC => ocp.homotopy.clone(),
    };
    let lag_costate = &hamiltonian + &w * &mu_h;
    let mut rhs = ocp.dynamics.clone();
    rhs.extend(x.iter().map(|xi| -lag_costate.diff(xi)));
    rhs.extend(b.iter().map(|bi| -lag_costate.diff(bi)));
    let lag_u: Vec<Expr> = u.iter().map(|ui| lagrangian.diff(ui)).collect();
    let lag_uu = hessian(&lagrangian, &u);
    // A bounded parameter enters every equation as `sat(b, lo, hi)`, after differentiation
    // (the values are those at the clamped point; a Newton iterate outside the bounds sees
    // the bound, e.g. no `p u` with `p = 0` where `p >= 0.5`). At a solution `b` is inside
    // (its projected row), so this changes nothing there.
    let clamp: Vec<(Expr, Expr)> =
        ocp.params.iter().filter_map(|p| Some((p.symbol.clone(), clamped(&p.symbol, p.bound)?))).collect();
    let cl = |e: Expr| if clamp.is_empty() { e } else { e.substitute(&clamp) };
    let (bc_ya, bc_yb, bcs) = boundary_conditions(ocp, &layout, t0, tf, &cl);
    let (hamiltonian, lagrangian) = (cl(hamiltonian), cl(lagrangian));
    let h: Vec<Expr> = h.into_iter().map(cl).collect();
    let rhs: Vec<Expr> = rhs.into_iter().map(cl).collect();
    let lag_u: Vec<Expr> = lag_u.into_iter().map(cl).collect();
    let lag_uu: Vec<Vec<Expr>> = lag_uu.into_iter().map(|r| r.into_iter().map(cl).collect()).collect();
    Conditions {
        layout,
        constraint_names: ocp.mixed.iter().map(|m| m.name.clone()).collect(),
        state_names: x.iter().map(sym_name).collect(),
        control_names: u.iter().map(sym_name).collect(),
        param_names: b.iter().map(sym_name).collect(),
        boxes: ocp.controls.iter().map(|c| (c.lo.clone().map(cl), c.hi.clone().map(cl))).collect(),
        hamiltonian,
        lagrangian,
        h,
        softness: ocp.mixed.iter().map(|m| cl(m.softness.clone())).collect(),
        rhs,
        lag_u,
        lag_uu,
        bcs,
        bc_ya,
        bc_yb,
        t0,
        tf,
        multiplier_homotopy: homotopy,
    }
}

/// `e` held in the bounds: `sat(e, lo, hi)`, `max(e, lo)` or `min(e, hi)` (the argument
/// first, so that at the bound the derivative is the argument's); `None` when unbounded.
fn clamped(e: &Expr, bound: ParamBound) -> Option<Expr> {
    match bound {
        ParamBound::None => None,
        ParamBound::Interval { lo, hi } => Some(sat(e, lo, hi)),
        ParamBound::Lower(lo) => Some(max(e, lo)),
        ParamBound::Upper(hi) => Some(min(e, hi)),
    }
}

/// The stationarity condition of parameter `b` (costate end value `m_f = m_b(tf)`, `d` the
/// derivative of `phi + nu^T psi` in `b`): `dJ/db = d - m_f` (as `m(t0) = 0`,
/// `m' = -H_b`). Unbounded: `m_f = d`. Bounded: the projected-gradient form
/// `b = sat(sat(b) - (d - m_f), lo, hi)` (the KKT conditions of `min J` over the bounds:
/// `dJ/db = 0` inside, `>= 0` at `lo`, `<= 0` at `hi`; Bertsekas, "Nonlinear Programming",
/// 1999, sec. 2.3), a semismooth row that Newton solves piecewise.
fn param_stationarity(name: &str, b: &Expr, m_f: &Expr, d: Expr, bound: ParamBound) -> BoundaryCondition {
    // `b` itself clamped inside the step: outside the bounds the row's derivative in `b`
    // is 1 (the equations see the clamped value, whose derivative there is 0).
    let Some(inner) = clamped(b, bound) else {
        return BoundaryCondition {
            label: format!("m_{name}(tf) = {d}"),
            residual: m_f - &d,
        };
    };
    let projected = clamped(&(inner - (&d - m_f)), bound).expect("bounded");
    let label = match bound {
        ParamBound::Interval { lo, hi } => format!("{name} = sat({name} - dJ/d{name}, {lo}, {hi})"),
        ParamBound::Lower(lo) => format!("{name} = max({name} - dJ/d{name}, {lo})"),
        ParamBound::Upper(hi) => format!("{name} = min({name} - dJ/d{name}, {hi})"),
        ParamBound::None => unreachable!("handled above"),
    };
    BoundaryCondition {
        label: format!("{label}, dJ/d{name} = {d} - m_{name}(tf)"),
        residual: b - projected,
    }
}

/// The row of a boundary inequality `psi <= 0` with multiplier `nu`: `min(nu, -psi) = 0`,
/// which holds exactly when `nu >= 0`, `psi <= 0` and `nu psi = 0` (the KKT conditions of
/// `phi + nu psi`); a semismooth row that Newton solves piecewise, as the projected
/// parameter row (Facchinei & Pang, "Finite-Dimensional Variational Inequalities and
/// Complementarity Problems", 2003, sec. 9.1, the min function).
fn complementarity(name: &str, nu: &Expr, psi: &Expr) -> BoundaryCondition {
    BoundaryCondition {
        label: format!("{name}: {psi} <= 0, {nu} >= 0, {nu} * ({psi}) = 0"),
        residual: min(nu.clone(), -psi),
    }
}

/// The boundary conditions and the symbols of `y(t0)`, `y(tf)`.
/// `cl` holds the bounded parameters in their bounds (every condition but a bounded
/// parameter's own row sees the clamped value).
fn boundary_conditions(
    ocp: &NormalOcp,
    l: &Layout,
    t0: f64,
    tf: f64,
    cl: &dyn Fn(Expr) -> Expr,
) -> (Vec<Expr>, Vec<Expr>, Vec<BoundaryCondition>) {
    let end_syms = |suffix: &str| -> Vec<Expr> {
        l.x.iter()
            .chain(&l.lambda)
            .chain(&l.m)
            .map(|s| Expr::symbol(&format!("{}_{suffix}", sym_name(s))))
            .collect()
    };
    let ya = end_syms("t0");
    let yb = end_syms("tf");
    let n = l.n();
    let nb = l.b.len();
    // Substitutions x -> x(t0) / x(tf), t -> t0 / tf.
    let to_end = |ys: &[Expr], t: f64| -> Vec<(Expr, Expr)> {
        let mut pairs: Vec<(Expr, Expr)> =
            l.x.iter().cloned().zip(ys[..n].iter().cloned()).collect();
        pairs.push((l.t.clone(), Expr::constant(t)));
        pairs
    };
    let at_a = to_end(&ya, t0);
    let at_b = to_end(&yb, tf);
    let phi = ocp.terminal_cost.clone();
    // nu^T psi at each end, in the plain state symbols.
    let nu_psi = |end: End| -> Expr {
        ocp.boundary_equations
            .iter()
            .zip(&l.nu)
            .filter(|(e, _)| e.at == end)
            .map(|(e, nu)| nu * &e.psi)
            .sum()
    };
    let psi_a = nu_psi(End::Initial);
    let psi_b = nu_psi(End::Terminal);
    let g_b = &phi + &psi_b; // phi + nu^T psi_f
    // Conditions linking both ends, in the boundary symbols x_0, x_f: their transversality
    // terms are d(nu^T psi)/dx_0 at t0 and d(nu^T psi)/dx_f at tf.
    let psi_ab = nu_psi(End::Both);
    let sym0: Vec<Expr> = l.x.iter().map(|s| Expr::symbol(&crate::ocp::initial_symbol_name(&sym_name(s)))).collect();
    let symf: Vec<Expr> = l.x.iter().map(|s| Expr::symbol(&crate::ocp::final_symbol_name(&sym_name(s)))).collect();
    let at_ab: Vec<(Expr, Expr)> = sym0
        .iter()
        .cloned()
        .zip(ya[..n].iter().cloned())
        .chain(symf.iter().cloned().zip(yb[..n].iter().cloned()))
        .chain([(l.t.clone(), Expr::constant(tf))])
        .collect();
    let mut bcs = Vec::new();
    for (i, st) in ocp.states.iter().enumerate() {
        let name = sym_name(&st.symbol);
        bcs.push(match &st.initial {
            EndCondition::Fixed(v) => BoundaryCondition {
                label: format!("{name}(t0) = {v}"),
                residual: &ya[i] - v.substitute(&at_a),
            },
            EndCondition::Free => {
                let d = psi_a.diff(&l.x[i]).substitute(&at_a) + psi_ab.diff(&sym0[i]).substitute(&at_ab);
                BoundaryCondition {
                    label: format!("lambda_{name}(t0) = {}", -&d),
                    residual: &ya[n + i] + d,
                }
            }
        });
        bcs.push(match &st.terminal {
            EndCondition::Fixed(v) => BoundaryCondition {
                label: format!("{name}(tf) = {v}"),
                residual: &yb[i] - v.substitute(&at_b),
            },
            EndCondition::Free => {
                let d = g_b.diff(&l.x[i]).substitute(&at_b) + psi_ab.diff(&symf[i]).substitute(&at_ab);
                BoundaryCondition {
                    label: format!("lambda_{name}(tf) = {d}"),
                    residual: &yb[n + i] - d,
                }
            }
        });
    }
    let all_psi_b = psi_a.substitute(&at_a) + g_b.substitute(&at_b) + psi_ab.substitute(&at_ab);
    for bc in &mut bcs {
        bc.residual = cl(bc.residual.clone());
    }
    for k in 0..nb {
        let name = sym_name(&l.b[k]);
        bcs.push(BoundaryCondition {
            label: format!("m_{name}(t0) = 0"),
            residual: ya[2 * n + k].clone(),
        });
        let d = cl(all_psi_b.diff(&l.b[k]));
        bcs.push(param_stationarity(&name, &l.b[k], &yb[2 * n + k], d, ocp.params[k].bound));
    }
    for (e, nu) in ocp.boundary_equations.iter().zip(&l.nu) {
        let sub = match e.at {
            End::Initial => &at_a,
            End::Terminal => &at_b,
            End::Both => &at_ab,
        };
        let r = cl(e.psi.substitute(sub));
        bcs.push(match e.kind {
            BoundaryKind::Equation => BoundaryCondition {
                label: format!("{}: {} = 0", e.name, r),
                residual: r,
            },
            BoundaryKind::Inequality => complementarity(&e.name, nu, &r),
        });
    }
    (ya, yb, bcs)
}
