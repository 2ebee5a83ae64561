//! The hash-consed expression DAG: nodes, the global interner and the simplifying
//! constructors.
//!
//! Every [`Expr`] is an `Arc` to an interned node. The interner maps the *structure* of a
//! node (its operator, the ids of its children, the bits of a constant, the name of a
//! symbol) to a `Weak` reference, so structurally equal expressions are the same
//! allocation and equality is a pointer comparison. A node removes its own entry when it
//! is dropped, so long runs (continuation creating new constants at every step) do not
//! leak.
//!
//! All constructors go through the smart constructors below, which apply the trivial
//! simplifications listed in [`Expr`]'s documentation. Because a node exists only if its
//! smart constructor returned it unchanged, rebuilding a node from its own children gives
//! back the same node; this is what makes `parse(print(e)) == e` hold.

use std::collections::HashMap;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock, Weak};

use super::table::TableFn;

/// A function of one argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func1 {
    /// Square root (NaN for negative arguments).
    Sqrt,
    /// Natural exponential.
    Exp,
    /// Natural logarithm (NaN for negative arguments, -inf at 0).
    Ln,
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Arc tangent, values in (-pi/2, pi/2).
    Atan,
    /// Hyperbolic sine.
    Sinh,
    /// Hyperbolic cosine.
    Cosh,
    /// Hyperbolic tangent.
    Tanh,
    /// Absolute value; derivative `sign(x)` (0 at the kink).
    Abs,
    /// Sign: -1, 0 or 1 (NaN for NaN); derivative 0.
    Sign,
}

impl Func1 {
    /// All unary functions, for the parser's table.
    pub const ALL: [Func1; 12] = [
        Func1::Sqrt,
        Func1::Exp,
        Func1::Ln,
        Func1::Sin,
        Func1::Cos,
        Func1::Tan,
        Func1::Atan,
        Func1::Sinh,
        Func1::Cosh,
        Func1::Tanh,
        Func1::Abs,
        Func1::Sign,
    ];

    /// The name used in plain text (and by the parser).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Func1::Sqrt => "sqrt",
            Func1::Exp => "exp",
            Func1::Ln => "ln",
            Func1::Sin => "sin",
            Func1::Cos => "cos",
            Func1::Tan => "tan",
            Func1::Atan => "atan",
            Func1::Sinh => "sinh",
            Func1::Cosh => "cosh",
            Func1::Tanh => "tanh",
            Func1::Abs => "abs",
            Func1::Sign => "sign",
        }
    }

    /// IEEE evaluation.
    #[inline]
    #[must_use]
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func1::Sqrt => x.sqrt(),
            Func1::Exp => x.exp(),
            Func1::Ln => x.ln(),
            Func1::Sin => x.sin(),
            Func1::Cos => x.cos(),
            Func1::Tan => x.tan(),
            Func1::Atan => x.atan(),
            Func1::Sinh => x.sinh(),
            Func1::Cosh => x.cosh(),
            Func1::Tanh => x.tanh(),
            Func1::Abs => x.abs(),
            Func1::Sign => sign(x),
        }
    }
}

/// `sign(x)`: -1 for x < 0, 0 for x == 0 (either zero), 1 for x > 0, NaN for NaN.
#[inline]
#[must_use]
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x * 0.0 // 0 for ±0, NaN for NaN
    }
}

/// A function of two arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func2 {
    /// `atan2(y, x)`, the angle of the point (x, y), in (-pi, pi].
    Atan2,
    /// `min(a, b)`; derivative: that of `a` where `a <= b`, else that of `b`.
    Min,
    /// `max(a, b)`; derivative: that of `a` where `a >= b`, else that of `b`.
    Max,
}

impl Func2 {
    /// All binary functions, for the parser's table.
    pub const ALL: [Func2; 3] = [Func2::Atan2, Func2::Min, Func2::Max];

    /// The name used in plain text (and by the parser).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Func2::Atan2 => "atan2",
            Func2::Min => "min",
            Func2::Max => "max",
        }
    }

    /// IEEE evaluation (`min`/`max` follow `f64::min`/`f64::max`: a NaN argument is ignored).
    #[inline]
    #[must_use]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Func2::Atan2 => a.atan2(b),
            Func2::Min => a.min(b),
            Func2::Max => a.max(b),
        }
    }
}

/// `select(c, t, f)`: `t` where `c >= 0`, else `f` (also `f` when `c` is NaN).
#[inline]
#[must_use]
pub(crate) fn select(c: f64, t: f64, f: f64) -> f64 {
    if c >= 0.0 {
        t
    } else {
        f
    }
}

/// One node of the DAG. Obtain it with [`Expr::node`]; build nodes only through the
/// constructors of [`Expr`] (which intern and simplify).
#[derive(Clone, Debug)]
pub enum Node {
    /// A constant (never -0.0; all NaNs are the same constant).
    Const(f64),
    /// A named symbol.
    Sym(Box<str>),
    /// `-a`
    Neg(Expr),
    /// `a + b`
    Add(Expr, Expr),
    /// `a - b`
    Sub(Expr, Expr),
    /// `a * b`
    Mul(Expr, Expr),
    /// `a / b`
    Div(Expr, Expr),
    /// `a^n`, integer exponent (never 0 or 1).
    Powi(Expr, i32),
    /// `a^b`, real exponent (`b` is never an integer-valued constant: that is `Powi`).
    Pow(Expr, Expr),
    /// `f(a)`
    Call1(Func1, Expr),
    /// `f(a, b)`
    Call2(Func2, Expr, Expr),
    /// `select(c, t, f)`: `t` where `c >= 0`, else `f`.
    Select(Expr, Expr, Expr),
    /// A tabulated function (or one of its derivatives) of one or two arguments.
    Table(Arc<TableFn>, Vec<Expr>),
}

impl Node {
    /// The children, in order.
    #[must_use]
    pub fn children(&self) -> Vec<&Expr> {
        match self {
            Node::Const(_) | Node::Sym(_) => vec![],
            Node::Neg(a) | Node::Powi(a, _) | Node::Call1(_, a) => vec![a],
            Node::Add(a, b)
            | Node::Sub(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Pow(a, b)
            | Node::Call2(_, a, b) => vec![a, b],
            Node::Select(c, t, f) => vec![c, t, f],
            Node::Table(_, args) => args.iter().collect(),
        }
    }

    /// The interner key: the operator with the ids of the children.
    fn key(&self) -> Key {
        match self {
            Node::Const(v) => Key::Const(v.to_bits()),
            Node::Sym(s) => Key::Sym(s.clone()),
            Node::Neg(a) => Key::Op(0, [a.id(), 0, 0]),
            Node::Add(a, b) => Key::Op(1, [a.id(), b.id(), 0]),
            Node::Sub(a, b) => Key::Op(2, [a.id(), b.id(), 0]),
            Node::Mul(a, b) => Key::Op(3, [a.id(), b.id(), 0]),
            Node::Div(a, b) => Key::Op(4, [a.id(), b.id(), 0]),
            Node::Pow(a, b) => Key::Op(5, [a.id(), b.id(), 0]),
            Node::Select(c, t, f) => Key::Op(6, [c.id(), t.id(), f.id()]),
            Node::Powi(a, n) => Key::Op(7, [a.id(), *n as u32 as u64, 0]),
            Node::Call1(f, a) => Key::Op(16 + *f as u8, [a.id(), 0, 0]),
            Node::Call2(f, a, b) => Key::Op(64 + *f as u8, [a.id(), b.id(), 0]),
            Node::Table(f, args) => Key::Table(
                f.table.id(),
                f.orders,
                [args.first().map_or(0, Expr::id), args.get(1).map_or(0, Expr::id)],
            ),
        }
    }
}

/// Structural identity of a node, children by id.
#[derive(Clone, PartialEq, Eq, Hash)]
enum Key {
    Const(u64),
    Sym(Box<str>),
    Op(u8, [u64; 3]),
    /// Table id, derivative orders, argument ids.
    Table(u64, [u8; 2], [u64; 2]),
}

struct Inner {
    id: u64,
    node: Node,
}

type Interner = Mutex<HashMap<Key, Weak<Inner>>>;

fn interner() -> &'static Interner {
    static INTERNER: OnceLock<Interner> = OnceLock::new();
    INTERNER.get_or_init(|| Mutex::new(HashMap::new()))
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

impl Drop for Inner {
    fn drop(&mut self) {
        // Remove our entry unless a live equal node has replaced it meanwhile. The children
        // are dropped after this returns, outside the lock.
        let key = self.node.key();
        let mut map = interner().lock().unwrap_or_else(|e| e.into_inner());
        if map.get(&key).is_some_and(|w| w.strong_count() == 0) {
            map.remove(&key);
        }
    }
}

/// A symbolic expression: a cheap-to-clone handle to a hash-consed DAG node.
///
/// Structurally equal expressions are the same node, so `==` and `Hash` are O(1) (by
/// identity). Display prints plain text that [`parse`](crate::expr::parse) reads back to
/// the same node; [`Expr::to_latex`] prints LaTeX.
///
/// The constructors simplify the trivial cases: constant folding of every operation on
/// constants, `x + 0`, `0 + x`, `x - 0`, `0 - x = -x`, `x - x = 0`, `0 * x = 0`, `1 * x`,
/// `-1 * x = -x`, `x / 1`, `x / -1 = -x`, `0 / x = 0`, `--x = x`, `a + (-b) = a - b`,
/// `(-a) + b = b - a`, `a - (-b) = a + b`, negations pulled out of products and quotients
/// (`a (-b) = -(ab)`, `(-a) / b = -(a / b)`, `(-a)(-b) = ab`) and into constant
/// coefficients (`-(c x) = (-c) x`), `c1 (c2 x) = (c1 c2) x` for constants `c1, c2`,
/// `x^0 = 1`, `x^1 = x`,
/// `(x^m)^n = x^(mn)`, integer-valued real exponents become integer powers,
/// `min(x, x) = x`, `select(c, t, t) = t`. (`0 * x = 0` and `x - x = 0` are the usual
/// symbolic conventions and ignore that `x` might be infinite or NaN.)
#[derive(Clone)]
pub struct Expr(Arc<Inner>);

impl PartialEq for Expr {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}
impl Eq for Expr {}
impl Hash for Expr {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.0.id.hash(state);
    }
}
impl fmt::Debug for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Expr({self})")
    }
}

/// Look up or create the node.
fn intern(node: Node) -> Expr {
    let key = node.key();
    let mut map = interner().lock().unwrap_or_else(|e| e.into_inner());
    if let Some(existing) = map.get(&key).and_then(Weak::upgrade) {
        drop(map);
        return Expr(existing); // `node` (holding child handles) is dropped after unlocking
    }
    let id = NEXT_ID.fetch_add(1, Ordering::Relaxed);
    let arc = Arc::new(Inner { id, node });
    map.insert(key, Arc::downgrade(&arc));
    Expr(arc)
}

/// Normalize a constant: -0.0 becomes 0.0 and every NaN the canonical NaN.
fn normalize(v: f64) -> f64 {
    if v == 0.0 {
        0.0
    } else if v.is_nan() {
        f64::NAN
    } else {
        v
    }
}

impl Expr {
    /// A constant (`-0.0` is stored as `0.0`; all NaNs are one constant).
    #[must_use]
    pub fn constant(v: f64) -> Expr {
        intern(Node::Const(normalize(v)))
    }

    /// The constant 0.
    #[must_use]
    pub fn zero() -> Expr {
        Expr::constant(0.0)
    }

    /// The constant 1.
    #[must_use]
    pub fn one() -> Expr {
        Expr::constant(1.0)
    }

    /// A named symbol; the same name gives the same node. The plain-text printer writes the
    /// name verbatim, so for a parse round trip use identifiers `[A-Za-z_][A-Za-z0-9_]*`
    /// other than `inf` and `nan`.
    #[must_use]
    pub fn symbol(name: &str) -> Expr {
        intern(Node::Sym(name.into()))
    }

    /// The node behind this handle.
    #[must_use]
    pub fn node(&self) -> &Node {
        &self.0.node
    }

    /// A process-unique id of the node (creation order).
    #[must_use]
    pub fn id(&self) -> u64 {
        self.0.id
    }

    /// The value if this is a constant.
    #[must_use]
    pub fn as_constant(&self) -> Option<f64> {
        match self.node() {
            Node::Const(v) => Some(*v),
            _ => None,
        }
    }

    /// The name if this is a symbol.
    #[must_use]
    pub fn as_symbol(&self) -> Option<&str> {
        match self.node() {
            Node::Sym(s) => Some(s),
            _ => None,
        }
    }

    /// True if this is the constant `v` (compared by value).
    #[must_use]
    pub fn is_const(&self, v: f64) -> bool {
        self.as_constant() == Some(v)
    }

    /// `-a`, simplified.
    #[must_use]
    pub(crate) fn neg_(a: &Expr) -> Expr {
        match a.node() {
            Node::Const(v) => Expr::constant(-v),
            Node::Neg(x) => x.clone(),
            // -(c x) = (-c) x
            Node::Mul(k, x) if k.as_constant().is_some() => Expr::mul_(&Expr::neg_(k), x),
            _ => intern(Node::Neg(a.clone())),
        }
    }

    /// `a + b`, simplified.
    #[must_use]
    pub(crate) fn add_(a: &Expr, b: &Expr) -> Expr {
        match (a.as_constant(), b.as_constant()) {
            (Some(x), Some(y)) => Expr::constant(x + y),
            (Some(0.0), _) => b.clone(),
            (_, Some(0.0)) => a.clone(),
            _ => match (a.node(), b.node()) {
                (_, Node::Neg(nb)) => Expr::sub_(a, nb),
                (Node::Neg(na), _) => Expr::sub_(b, na),
                _ => intern(Node::Add(a.clone(), b.clone())),
            },
        }
    }

    /// `a - b`, simplified.
    #[must_use]
    pub(crate) fn sub_(a: &Expr, b: &Expr) -> Expr {
        match (a.as_constant(), b.as_constant()) {
            (Some(x), Some(y)) => Expr::constant(x - y),
            (Some(0.0), _) => Expr::neg_(b),
            (_, Some(0.0)) => a.clone(),
            _ if a == b => Expr::zero(),
            _ => match b.node() {
                Node::Neg(nb) => Expr::add_(a, nb),
                _ => intern(Node::Sub(a.clone(), b.clone())),
            },
        }
    }

    /// `a * b`, simplified.
    #[must_use]
    pub(crate) fn mul_(a: &Expr, b: &Expr) -> Expr {
        match (a.as_constant(), b.as_constant()) {
            (Some(x), Some(y)) => Expr::constant(x * y),
            (Some(0.0), _) => Expr::zero(),
            (_, Some(0.0)) => Expr::zero(),
            (Some(1.0), _) => b.clone(),
            (_, Some(1.0)) => a.clone(),
            (Some(-1.0), _) => Expr::neg_(b),
            (_, Some(-1.0)) => Expr::neg_(a),
            _ => match (a.node(), b.node()) {
                (Node::Neg(na), Node::Neg(nb)) => Expr::mul_(na, nb),
                (Node::Neg(na), _) => Expr::neg_(&Expr::mul_(na, b)),
                (_, Node::Neg(nb)) => Expr::neg_(&Expr::mul_(a, nb)),
                // c1 * (c2 * x) = (c1 c2) * x
                (Node::Const(c1), Node::Mul(k, x)) => match k.as_constant() {
                    Some(c2) => Expr::mul_(&Expr::constant(c1 * c2), x),
                    None => intern(Node::Mul(a.clone(), b.clone())),
                },
                _ => intern(Node::Mul(a.clone(), b.clone())),
            },
        }
    }

    /// `a / b`, simplified.
    #[must_use]
    pub(crate) fn div_(a: &Expr, b: &Expr) -> Expr {
        match (a.as_constant(), b.as_constant()) {
            (Some(x), Some(y)) => Expr::constant(x / y),
            (_, Some(1.0)) => a.clone(),
            (_, Some(-1.0)) => Expr::neg_(a),
            (Some(0.0), _) => Expr::zero(),
            _ => match (a.node(), b.node()) {
                (Node::Neg(na), Node::Neg(nb)) => Expr::div_(na, nb),
                (Node::Neg(na), _) => Expr::neg_(&Expr::div_(na, b)),
                (_, Node::Neg(nb)) => Expr::neg_(&Expr::div_(a, nb)),
                _ => intern(Node::Div(a.clone(), b.clone())),
            },
        }
    }

    /// `self^n`, simplified (`x^0 = 1`, `x^1 = x`, `(x^m)^n = x^(mn)` when it does not
    /// overflow, constants folded).
    #[must_use]
    pub fn powi(&self, n: i32) -> Expr {
        match self.node() {
            _ if n == 0 => Expr::one(),
            _ if n == 1 => self.clone(),
            Node::Const(v) => Expr::constant(v.powi(n)),
            Node::Powi(x, m) => match m.checked_mul(n) {
                Some(mn) => x.powi(mn),
                None => intern(Node::Powi(self.clone(), n)),
            },
            _ => intern(Node::Powi(self.clone(), n)),
        }
    }

    /// `self^p` for a real exponent (an integer-valued `p` gives [`Expr::powi`]).
    #[must_use]
    pub fn powf(&self, p: f64) -> Expr {
        self.pow(&Expr::constant(p))
    }

    /// `self^b`, simplified (integer-valued constant exponents give [`Expr::powi`]).
    #[must_use]
    pub fn pow(&self, b: &Expr) -> Expr {
        if let Some(p) = b.as_constant() {
            if p.fract() == 0.0 && p.abs() <= f64::from(i32::MAX) {
                return self.powi(p as i32);
            }
            if let Some(x) = self.as_constant() {
                return Expr::constant(x.powf(p));
            }
        }
        intern(Node::Pow(self.clone(), b.clone()))
    }

    /// `f(a)`, constants folded.
    #[must_use]
    pub fn call1(f: Func1, a: &Expr) -> Expr {
        match a.as_constant() {
            Some(v) => Expr::constant(f.apply(v)),
            None => intern(Node::Call1(f, a.clone())),
        }
    }

    /// `f(a, b)`, constants folded; `min(x, x) = max(x, x) = x`.
    #[must_use]
    pub fn call2(f: Func2, a: &Expr, b: &Expr) -> Expr {
        match (a.as_constant(), b.as_constant()) {
            (Some(x), Some(y)) => Expr::constant(f.apply(x, y)),
            _ if a == b && f != Func2::Atan2 => a.clone(),
            _ => intern(Node::Call2(f, a.clone(), b.clone())),
        }
    }

    /// The call `f(args)` of a tabulated function (`args.len()` = its arity): a constant
    /// where every argument is a constant inside the range, 0 for a derivative of order
    /// above 3 in an argument (the spline is cubic).
    #[must_use]
    pub fn table_call(f: TableFn, args: &[Expr]) -> Expr {
        if f.orders.iter().any(|&o| o > 3) {
            return Expr::zero();
        }
        let values: Option<Vec<f64>> = args.iter().map(Expr::as_constant).collect();
        if let Some(v) = values.filter(|v| v.iter().enumerate().all(|(k, &a)| {
            let (lo, hi) = f.table.range(k);
            a >= lo && a <= hi
        })) {
            return Expr::constant(f.table.eval(&v, f.orders));
        }
        intern(Node::Table(Arc::new(f), args.to_vec()))
    }

    /// `select(c, t, f)`: `t` where `c >= 0`, else `f`; a constant `c` picks its branch,
    /// `select(c, t, t) = t`.
    #[must_use]
    pub fn select(c: &Expr, t: &Expr, f: &Expr) -> Expr {
        if let Some(v) = c.as_constant() {
            return if select(v, 1.0, 0.0) == 1.0 { t.clone() } else { f.clone() };
        }
        if t == f {
            return t.clone();
        }
        intern(Node::Select(c.clone(), t.clone(), f.clone()))
    }
}

impl From<f64> for Expr {
    fn from(v: f64) -> Expr {
        Expr::constant(v)
    }
}

impl From<&Expr> for Expr {
    fn from(e: &Expr) -> Expr {
        e.clone()
    }
}

macro_rules! binop {
    ($trait:ident, $method:ident, $ctor:ident) => {
        impl std::ops::$trait<Expr> for Expr {
            type Output = Expr;
            fn $method(self, rhs: Expr) -> Expr {
                Expr::$ctor(&self, &rhs)
            }
        }
        impl std::ops::$trait<&Expr> for Expr {
            type Output = Expr;
            fn $method(self, rhs: &Expr) -> Expr {
                Expr::$ctor(&self, rhs)
            }
        }
        impl std::ops::$trait<Expr> for &Expr {
            type Output = Expr;
            fn $method(self, rhs: Expr) -> Expr {
                Expr::$ctor(self, &rhs)
            }
        }
        impl std::ops::$trait<&Expr> for &Expr {
            type Output = Expr;
            fn $method(self, rhs: &Expr) -> Expr {
                Expr::$ctor(self, rhs)
            }
        }
        impl std::ops::$trait<f64> for Expr {
            type Output = Expr;
            fn $method(self, rhs: f64) -> Expr {
                Expr::$ctor(&self, &Expr::constant(rhs))
            }
        }
        impl std::ops::$trait<f64> for &Expr {
            type Output = Expr;
            fn $method(self, rhs: f64) -> Expr {
                Expr::$ctor(self, &Expr::constant(rhs))
            }
        }
        impl std::ops::$trait<Expr> for f64 {
            type Output = Expr;
            fn $method(self, rhs: Expr) -> Expr {
                Expr::$ctor(&Expr::constant(self), &rhs)
            }
        }
        impl std::ops::$trait<&Expr> for f64 {
            type Output = Expr;
            fn $method(self, rhs: &Expr) -> Expr {
                Expr::$ctor(&Expr::constant(self), rhs)
            }
        }
    };
}

binop!(Add, add, add_);
binop!(Sub, sub, sub_);
binop!(Mul, mul, mul_);
binop!(Div, div, div_);

impl std::ops::Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        Expr::neg_(&self)
    }
}
impl std::ops::Neg for &Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        Expr::neg_(self)
    }
}

/// Combine `items` pairwise, `((t0 op t1) op (t2 op t3)) op ...`, so that the result has
/// depth `ceil(log2 n)` instead of `n` (deep chains cost stack in the recursive passes:
/// see the module documentation); `empty` for no items.
fn balanced(mut items: Vec<Expr>, empty: Expr, op: fn(&Expr, &Expr) -> Expr) -> Expr {
    if items.is_empty() {
        return empty;
    }
    while items.len() > 1 {
        let mut next = Vec::with_capacity(items.len().div_ceil(2));
        let mut it = items.chunks_exact(2);
        for pair in &mut it {
            next.push(op(&pair[0], &pair[1]));
        }
        next.extend(it.remainder().iter().cloned());
        items = next;
    }
    items.pop().unwrap_or(empty)
}

impl std::iter::Sum for Expr {
    /// Balanced sum (pairwise, depth log2 n; `0` for an empty iterator).
    fn sum<I: Iterator<Item = Expr>>(iter: I) -> Expr {
        balanced(iter.collect(), Expr::zero(), Expr::add_)
    }
}

impl std::iter::Product for Expr {
    /// Balanced product (pairwise, depth log2 n; `1` for an empty iterator).
    fn product<I: Iterator<Item = Expr>>(iter: I) -> Expr {
        balanced(iter.collect(), Expr::one(), Expr::mul_)
    }
}

macro_rules! func1 {
    ($name:ident, $f:ident, $doc:literal) => {
        #[doc = $doc]
        #[must_use]
        pub fn $name(x: impl Into<Expr>) -> Expr {
            Expr::call1(Func1::$f, &x.into())
        }
    };
}

func1!(sqrt, Sqrt, "`sqrt(x)`");
func1!(exp, Exp, "`exp(x)`");
func1!(ln, Ln, "`ln(x)`, the natural logarithm");
func1!(sin, Sin, "`sin(x)`");
func1!(cos, Cos, "`cos(x)`");
func1!(tan, Tan, "`tan(x)`");
func1!(atan, Atan, "`atan(x)`");
func1!(sinh, Sinh, "`sinh(x)`");
func1!(cosh, Cosh, "`cosh(x)`");
func1!(tanh, Tanh, "`tanh(x)`");
func1!(abs, Abs, "`abs(x)` = |x|; derivative `sign(x)` (0 at x = 0)");
func1!(signum, Sign, "`sign(x)` in {-1, 0, 1}; derivative 0");

/// `atan2(y, x)`: the angle of the point (x, y).
#[must_use]
pub fn atan2(y: impl Into<Expr>, x: impl Into<Expr>) -> Expr {
    Expr::call2(Func2::Atan2, &y.into(), &x.into())
}

/// `min(a, b)`; its derivative is that of `a` where `a <= b`, else that of `b`
/// (`select(b - a, a', b')`).
#[must_use]
pub fn min(a: impl Into<Expr>, b: impl Into<Expr>) -> Expr {
    Expr::call2(Func2::Min, &a.into(), &b.into())
}

/// `max(a, b)`; its derivative is that of `a` where `a >= b`, else that of `b`
/// (`select(a - b, a', b')`).
#[must_use]
pub fn max(a: impl Into<Expr>, b: impl Into<Expr>) -> Expr {
    Expr::call2(Func2::Max, &a.into(), &b.into())
}

/// `select(c, t, f)`: `t` where `c >= 0`, else `f`. Differentiated branch-wise
/// (`c` is treated as locally constant).
#[must_use]
pub fn select_nonneg(c: impl Into<Expr>, t: impl Into<Expr>, f: impl Into<Expr>) -> Expr {
    Expr::select(&c.into(), &t.into(), &f.into())
}

/// Saturation `sat(x, lo, hi) = min(max(x, lo), hi)` (for `lo <= hi`).
#[must_use]
pub fn sat(x: impl Into<Expr>, lo: impl Into<Expr>, hi: impl Into<Expr>) -> Expr {
    min(max(x, lo), hi)
}

/// A C1 step from 0 to 1 of the given width, centred at `x = 0`: with
/// `s = sat(x / width + 1/2, 0, 1)`, `smooth_step(x, width) = s^2 (3 - 2 s)`
/// (the cubic Hermite "smoothstep"). It is 0 for `x <= -width/2`, 1 for `x >= width/2`,
/// 1/2 at 0, and its derivative `6 s (1 - s) / width` is continuous.
#[must_use]
pub fn smooth_step(x: impl Into<Expr>, width: impl Into<Expr>) -> Expr {
    let s = sat(x.into() / width.into() + 0.5, 0.0, 1.0);
    s.powi(2) * (3.0 - 2.0 * &s)
}
