//! Differentiation, substitution, structural queries and the reference evaluator.
//!
//! Every traversal memoizes per node, so its cost is linear in the number of DAG nodes
//! (not in the size of the expanded tree), and shared subexpressions stay shared in the
//! results.

use std::collections::{BTreeSet, HashMap, HashSet};

use super::node::{select, signum, Expr, Func1, Func2, Node};

/// Error of the reference evaluator [`Expr::eval`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// The expression uses a symbol the lookup does not know.
    #[error("unbound symbol `{name}`")]
    UnboundSymbol {
        /// The symbol's name.
        name: String,
    },
}

impl Expr {
    /// The derivative `d self / d sym`, simplified, with shared subexpressions shared.
    ///
    /// Rules beyond the textbook ones (one-sided choices at kinks):
    /// `abs'(a) = sign(a) a'` (0 at a = 0); `min(a, b)' = select(b - a, a', b')` (the branch
    /// `a` where `a <= b`); `max(a, b)' = select(a - b, a', b')`;
    /// `select(c, t, f)' = select(c, t', f')`; `sign' = 0`.
    ///
    /// # Panics
    /// If `sym` is not a symbol (a programming error).
    #[must_use]
    pub fn diff(&self, sym: &Expr) -> Expr {
        assert!(sym.as_symbol().is_some(), "Expr::diff: `{sym}` is not a symbol");
        Differentiator { var: sym, memo: HashMap::new() }.d(self)
    }

    /// Simultaneous substitution of symbols: every occurrence of `pairs[k].0` (a symbol) is
    /// replaced by `pairs[k].1`; replacements are not themselves substituted again.
    #[must_use]
    pub fn substitute(&self, pairs: &[(Expr, Expr)]) -> Expr {
        let map: HashMap<Expr, Expr> = pairs.iter().cloned().collect();
        let mut memo = HashMap::new();
        substitute_rec(self, &map, &mut memo)
    }

    /// True if `sym` occurs in this expression.
    #[must_use]
    pub fn depends_on(&self, sym: &Expr) -> bool {
        fn rec(e: &Expr, sym: &Expr, seen: &mut HashSet<Expr>) -> bool {
            if e == sym {
                return true;
            }
            if !seen.insert(e.clone()) {
                return false;
            }
            e.node().children().into_iter().any(|c| rec(c, sym, seen))
        }
        rec(self, sym, &mut HashSet::new())
    }

    /// The names of the symbols occurring in this expression, sorted and unique.
    #[must_use]
    pub fn free_symbols(&self) -> Vec<String> {
        let mut names = BTreeSet::new();
        for e in self.postorder() {
            if let Some(s) = e.as_symbol() {
                names.insert(s.to_owned());
            }
        }
        names.into_iter().collect()
    }

    /// The distinct nodes reachable from `self`, children before parents.
    #[must_use]
    pub fn postorder(&self) -> Vec<Expr> {
        postorder(std::slice::from_ref(self))
    }

    /// Number of distinct DAG nodes (constants and symbols included).
    #[must_use]
    pub fn dag_size(&self) -> usize {
        self.postorder().len()
    }

    /// Number of nodes of the fully expanded tree (what the expression would cost without
    /// sharing), saturating at `u64::MAX`.
    #[must_use]
    pub fn tree_size(&self) -> u64 {
        tree_size(std::slice::from_ref(self))
    }

    /// Slow reference evaluator (memoized over the DAG), IEEE semantics. `lookup` gives
    /// the value of each symbol.
    ///
    /// # Errors
    /// [`EvalError::UnboundSymbol`] if `lookup` returns `None` for a symbol that occurs.
    pub fn eval(&self, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<f64, EvalError> {
        let mut vals: HashMap<Expr, f64> = HashMap::new();
        for e in self.postorder() {
            let v = |x: &Expr| vals[x];
            let value = match e.node() {
                Node::Const(c) => *c,
                Node::Sym(s) => lookup(s).ok_or_else(|| EvalError::UnboundSymbol { name: s.to_string() })?,
                Node::Neg(a) => -v(a),
                Node::Add(a, b) => v(a) + v(b),
                Node::Sub(a, b) => v(a) - v(b),
                Node::Mul(a, b) => v(a) * v(b),
                Node::Div(a, b) => v(a) / v(b),
                Node::Powi(a, n) => v(a).powi(*n),
                Node::Pow(a, b) => v(a).powf(v(b)),
                Node::Call1(f, a) => f.apply(v(a)),
                Node::Call2(f, a, b) => f.apply(v(a), v(b)),
                Node::Select(c, t, f) => select(v(c), v(t), v(f)),
                Node::Table(f, args) => f.table.eval(&args.iter().map(v).collect::<Vec<_>>(), f.orders),
            };
            vals.insert(e, value);
        }
        Ok(vals[self])
    }
}

/// The distinct nodes reachable from `roots`, children before parents (iterative DFS, so
/// deep expressions do not overflow the stack).
#[must_use]
pub fn postorder(roots: &[Expr]) -> Vec<Expr> {
    let mut seen: HashSet<Expr> = HashSet::new();
    let mut order = Vec::new();
    // (node, children already pushed)
    let mut stack: Vec<(Expr, bool)> = roots.iter().rev().map(|r| (r.clone(), false)).collect();
    while let Some((e, expanded)) = stack.pop() {
        if expanded {
            order.push(e);
            continue;
        }
        if seen.contains(&e) {
            continue;
        }
        seen.insert(e.clone());
        stack.push((e.clone(), true));
        for c in e.node().children().into_iter().rev() {
            if !seen.contains(c) {
                stack.push((c.clone(), false));
            }
        }
    }
    order
}

/// Total size of the expanded trees of `roots` (sum over roots), saturating.
#[must_use]
pub fn tree_size(roots: &[Expr]) -> u64 {
    let mut size: HashMap<Expr, u64> = HashMap::new();
    for e in postorder(roots) {
        let s = e.node().children().into_iter().fold(1u64, |acc, c| acc.saturating_add(size[c]));
        size.insert(e, s);
    }
    roots.iter().fold(0u64, |acc, r| acc.saturating_add(size[r]))
}

/// Number of distinct DAG nodes reachable from `roots`.
#[must_use]
pub fn dag_size(roots: &[Expr]) -> usize {
    postorder(roots).len()
}

fn substitute_rec(e: &Expr, map: &HashMap<Expr, Expr>, memo: &mut HashMap<Expr, Expr>) -> Expr {
    if let Some(r) = map.get(e) {
        return r.clone();
    }
    if let Some(r) = memo.get(e) {
        return r.clone();
    }
    let mut s = |x: &Expr| substitute_rec(x, map, memo);
    let out = match e.node() {
        Node::Const(_) | Node::Sym(_) => e.clone(),
        Node::Neg(a) => -s(a),
        Node::Add(a, b) => s(a) + s(b),
        Node::Sub(a, b) => s(a) - s(b),
        Node::Mul(a, b) => s(a) * s(b),
        Node::Div(a, b) => s(a) / s(b),
        Node::Powi(a, n) => s(a).powi(*n),
        Node::Pow(a, b) => s(a).pow(&s(b)),
        Node::Call1(f, a) => Expr::call1(*f, &s(a)),
        Node::Call2(f, a, b) => {
            let (a, b) = (s(a), s(b));
            Expr::call2(*f, &a, &b)
        }
        Node::Select(c, t, f) => {
            let (c, t, f) = (s(c), s(t), s(f));
            Expr::select(&c, &t, &f)
        }
        Node::Table(f, args) => {
            let args: Vec<Expr> = args.iter().map(s).collect();
            Expr::table_call((**f).clone(), &args)
        }
    };
    memo.insert(e.clone(), out.clone());
    out
}

/// Forward symbolic differentiation w.r.t. one symbol, memoized per node.
struct Differentiator<'a> {
    var: &'a Expr,
    memo: HashMap<Expr, Expr>,
}

impl Differentiator<'_> {
    fn d(&mut self, e: &Expr) -> Expr {
        if let Some(r) = self.memo.get(e) {
            return r.clone();
        }
        let out = self.rule(e);
        self.memo.insert(e.clone(), out.clone());
        out
    }

    /// One differentiation rule; `e` is the node itself (reused in `exp`, `sqrt`, `/` ...).
    fn rule(&mut self, e: &Expr) -> Expr {
        match e.node() {
            Node::Const(_) => Expr::zero(),
            Node::Sym(_) => Expr::constant(if e == self.var { 1.0 } else { 0.0 }),
            Node::Neg(a) => -self.d(a),
            Node::Add(a, b) => self.d(a) + self.d(b),
            Node::Sub(a, b) => self.d(a) - self.d(b),
            // (ab)' = a' b + a b'
            Node::Mul(a, b) => self.d(a) * b + a * self.d(b),
            // (a/b)' = (a' - (a/b) b') / b
            Node::Div(a, b) => (self.d(a) - e * self.d(b)) / b,
            // (a^n)' = n a^(n-1) a'
            Node::Powi(a, n) => {
                let da = self.d(a);
                if da.is_const(0.0) {
                    return da;
                }
                f64::from(*n) * a.powi(n - 1) * da
            }
            Node::Pow(a, b) => {
                let (da, db) = (self.d(a), self.d(b));
                match b.as_constant() {
                    // (a^p)' = p a^(p-1) a'
                    Some(p) => p * a.powf(p - 1.0) * da,
                    // (a^b)' = a^b (b' ln a + b a' / a)
                    None => e * (db * super::node::ln(a) + b * da / a),
                }
            }
            Node::Call1(f, a) => {
                let da = self.d(a);
                if da.is_const(0.0) {
                    return da;
                }
                call1_derivative(*f, a, e) * da
            }
            Node::Call2(f, a, b) => {
                let (da, db) = (self.d(a), self.d(b));
                match f {
                    // atan2(y, x)' = (x y' - y x') / (x^2 + y^2)
                    Func2::Atan2 => (b * &da - a * &db) / (b.powi(2) + a.powi(2)),
                    Func2::Min => Expr::select(&(b - a), &da, &db),
                    Func2::Max => Expr::select(&(a - b), &da, &db),
                }
            }
            Node::Select(c, t, f) => {
                let (dt, df) = (self.d(t), self.d(f));
                Expr::select(c, &dt, &df)
            }
            // (T(a, b))' = T_x(a, b) a' + T_y(a, b) b'
            Node::Table(f, args) => args
                .iter()
                .enumerate()
                .map(|(k, a)| {
                    let da = self.d(a);
                    if da.is_const(0.0) {
                        da
                    } else {
                        Expr::table_call(f.derivative(k), args) * da
                    }
                })
                .sum(),
        }
    }
}

/// `f'(a)` given `e = f(a)`.
fn call1_derivative(f: Func1, a: &Expr, e: &Expr) -> Expr {
    match f {
        Func1::Sqrt => 0.5 / e,
        Func1::Exp => e.clone(),
        Func1::Ln => 1.0 / a,
        Func1::Sin => super::node::cos(a),
        Func1::Cos => -super::node::sin(a),
        Func1::Tan => 1.0 + e.powi(2),
        Func1::Atan => 1.0 / (1.0 + a.powi(2)),
        Func1::Sinh => super::node::cosh(a),
        Func1::Cosh => super::node::sinh(a),
        Func1::Tanh => 1.0 - e.powi(2),
        Func1::Abs => signum(a),
        Func1::Sign => Expr::zero(),
    }
}

/// `[d e / d vars[j]]_j`.
#[must_use]
pub fn gradient(e: &Expr, vars: &[Expr]) -> Vec<Expr> {
    vars.iter().map(|v| e.diff(v)).collect()
}

/// `J[i][j] = d es[i] / d vars[j]`. One memo per variable is shared by all outputs, so
/// subexpressions common to several outputs are differentiated once.
///
/// # Panics
/// If an entry of `vars` is not a symbol.
#[must_use]
pub fn jacobian(es: &[Expr], vars: &[Expr]) -> Vec<Vec<Expr>> {
    let mut cols: Vec<Vec<Expr>> = Vec::with_capacity(vars.len());
    for v in vars {
        assert!(v.as_symbol().is_some(), "jacobian: `{v}` is not a symbol");
        let mut d = Differentiator { var: v, memo: HashMap::new() };
        cols.push(es.iter().map(|e| d.d(e)).collect());
    }
    (0..es.len()).map(|i| cols.iter().map(|c| c[i].clone()).collect()).collect()
}

/// `H[i][j] = d^2 e / d vars[i] d vars[j]`, symmetric by construction (the upper triangle
/// is computed and mirrored, so `H[i][j]` and `H[j][i]` are the same node).
#[must_use]
pub fn hessian(e: &Expr, vars: &[Expr]) -> Vec<Vec<Expr>> {
    let g = gradient(e, vars);
    let n = vars.len();
    let mut h = vec![vec![Expr::zero(); n]; n];
    for i in 0..n {
        for j in i..n {
            let hij = g[i].diff(&vars[j]);
            h[j][i] = hij.clone();
            h[i][j] = hij;
        }
    }
    h
}
