//! Tabulated functions of one or two arguments: natural cubic splines (C2), and their
//! tensor product on a grid, usable in formulas by name (`CD(mach)`) and differentiated
//! exactly: the derivative of a table call is a call of the same table with a derivative
//! order raised ([`TableFn`]), evaluated from the same spline.
//!
//! Written here, not taken from a crate: the expression layer needs every partial
//! derivative up to order 3 per argument of a C2 interpolant inside compiled tapes; the
//! spline crates checked (`splines`: Catmull-Rom and Bezier keys, C1; `interp`: linear)
//! give neither natural cubic splines nor their derivatives.
//!
//! The spline (de Boor, "A Practical Guide to Splines", 1978, ch. IV; Press et al.,
//! "Numerical Recipes", 3rd ed. 2007, sec. 3.3): on `[x_i, x_{i+1}]`, `h = x_{i+1} - x_i`,
//! `A = (x_{i+1} - s)/h`, `B = 1 - A`,
//! `S = A y_i + B y_{i+1} + ((A^3 - A) M_i + (B^3 - B) M_{i+1}) h^2 / 6`, with the second
//! derivatives `M` from the tridiagonal system of C2 continuity and `M_0 = M_n = 0`
//! (natural ends). A point outside `[x_0, x_n]` evaluates to NaN and is recorded
//! ([`take_range_error`]), so that a solve names the table, the argument and the range.

use std::cell::RefCell;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Relative slack of the range test (rounding at the ends of the data).
const RANGE_SLACK: f64 = 1e-12;

/// A tabulated function: 1-D `y(x)` or 2-D `z(x, y)` on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The name formulas call it by.
    pub name: String,
    id: u64,
    data: Data,
}

#[derive(Debug, Clone, PartialEq)]
enum Data {
    /// Knots, values, second derivatives.
    One { x: Vec<f64>, y: Vec<f64>, m: Vec<f64> },
    /// Grid `x` (rows), `y` (columns), values `z[i][j]` at `(x_i, y_j)`, and each row's
    /// second derivatives in `y`.
    Two { x: Vec<f64>, y: Vec<f64>, z: Vec<Vec<f64>>, my: Vec<Vec<f64>> },
}

/// Errors of building a table (what is wrong with the data).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("table `{name}`: {reason}")]
pub struct TableError {
    /// The table.
    pub name: String,
    /// What is wrong.
    pub reason: String,
}

/// A table evaluated outside its range (recorded by the evaluation, which gives NaN).
#[derive(Debug, Clone, PartialEq)]
pub struct TableRangeError {
    /// The table.
    pub table: String,
    /// Which argument (0 or 1).
    pub argument: usize,
    /// The value.
    pub value: f64,
    /// The range of that argument.
    pub range: (f64, f64),
}

impl fmt::Display for TableRangeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the table `{}` was evaluated at argument {} = {}, outside its data range [{}, {}]",
            self.table,
            self.argument + 1,
            self.value,
            self.range.0,
            self.range.1
        )
    }
}

static NEXT_TABLE: AtomicU64 = AtomicU64::new(1);
thread_local! {
    // Per thread: a solve runs on one thread, and solves on other threads (a sweep) must
    // not see each other's out-of-range calls.
    static RANGE_ERROR: RefCell<Option<TableRangeError>> = const { RefCell::new(None) };
}

/// The first out-of-range evaluation on this thread since the last call, if any (and
/// clears it).
pub fn take_range_error() -> Option<TableRangeError> {
    RANGE_ERROR.with(|slot| slot.borrow_mut().take())
}

fn record(table: &str, argument: usize, value: f64, range: (f64, f64)) {
    RANGE_ERROR.with(|slot| {
        let mut slot = slot.borrow_mut();
        if slot.is_none() {
            *slot = Some(TableRangeError { table: table.to_owned(), argument, value, range });
        }
    });
}

/// Checks knots: at least 2, finite, strictly increasing.
fn check_knots(name: &str, what: &str, x: &[f64]) -> Result<(), TableError> {
    let err = |reason: String| Err(TableError { name: name.to_owned(), reason });
    if x.len() < 2 {
        return err(format!("`{what}` needs at least 2 points, found {}", x.len()));
    }
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        return err(format!("`{what}`[{k}] = {} is not finite", x[k]));
    }
    if let Some(k) = (1..x.len()).find(|&k| x[k] <= x[k - 1]) {
        return err(format!("`{what}` must increase strictly: {what}[{k}] = {} after {}", x[k], x[k - 1]));
    }
    Ok(())
}

/// The natural spline's second derivatives at the knots (Thomas algorithm on the
/// tridiagonal C2 system, `M_0 = M_n = 0`).
fn second_derivatives(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Rows i = 1..n-2: h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = r_i.
    let mut diag = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    for i in 1..n - 1 {
        let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
        diag[i] = 2.0 * (h0 + h1);
        rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
    }
    for i in 2..n - 1 {
        let w = (x[i] - x[i - 1]) / diag[i - 1];
        diag[i] -= w * (x[i] - x[i - 1]);
        rhs[i] -= w * rhs[i - 1];
    }
    for i in (1..n - 1).rev() {
        let upper = if i + 1 < n - 1 { (x[i + 1] - x[i]) * m[i + 1] } else { 0.0 };
        m[i] = (rhs[i] - upper) / diag[i];
    }
    m
}

/// The spline through `(x, y)` with second derivatives `m`, or its derivative of `order`
/// (0 to 3; above 3 it is 0), at `s` inside the knots.
fn spline(x: &[f64], y: &[f64], m: &[f64], s: f64, order: u8) -> f64 {
    let i = x.partition_point(|&k| k <= s).clamp(1, x.len() - 1) - 1;
    let h = x[i + 1] - x[i];
    let a = (x[i + 1] - s) / h;
    let b = 1.0 - a;
    match order {
        0 => a * y[i] + b * y[i + 1] + ((a * a * a - a) * m[i] + (b * b * b - b) * m[i + 1]) * h * h / 6.0,
        1 => (y[i + 1] - y[i]) / h - (3.0 * a * a - 1.0) / 6.0 * h * m[i] + (3.0 * b * b - 1.0) / 6.0 * h * m[i + 1],
        2 => a * m[i] + b * m[i + 1],
        3 => (m[i + 1] - m[i]) / h,
        _ => 0.0,
    }
}

impl Table {
    /// A 1-D table `y(x)`.
    ///
    /// # Errors
    /// [`TableError`] for fewer than 2 points, unequal lengths, non-finite values or knots
    /// that do not increase.
    pub fn one(name: &str, x: Vec<f64>, y: Vec<f64>) -> Result<Self, TableError> {
        check_knots(name, "x", &x)?;
        if y.len() != x.len() {
            return Err(TableError { name: name.into(), reason: format!("`y` has {} values for {} points of `x`", y.len(), x.len()) });
        }
        if let Some(k) = y.iter().position(|v| !v.is_finite()) {
            return Err(TableError { name: name.into(), reason: format!("`y`[{k}] = {} is not finite", y[k]) });
        }
        let m = second_derivatives(&x, &y);
        Ok(Table { name: name.into(), id: NEXT_TABLE.fetch_add(1, Ordering::Relaxed), data: Data::One { x, y, m } })
    }

    /// A 2-D table `z(x, y)` with `z[i][j]` at `(x_i, y_j)`.
    ///
    /// # Errors
    /// [`TableError`] as [`Table::one`], for a `z` that is not `x.len()` rows of `y.len()`.
    pub fn two(name: &str, x: Vec<f64>, y: Vec<f64>, z: Vec<Vec<f64>>) -> Result<Self, TableError> {
        check_knots(name, "x", &x)?;
        check_knots(name, "y", &y)?;
        let err = |reason: String| Err(TableError { name: name.into(), reason });
        if z.len() != x.len() {
            return err(format!("`z` has {} rows for {} points of `x`", z.len(), x.len()));
        }
        for (i, row) in z.iter().enumerate() {
            if row.len() != y.len() {
                return err(format!("`z`[{i}] has {} values for {} points of `y`", row.len(), y.len()));
            }
            if let Some(j) = row.iter().position(|v| !v.is_finite()) {
                return err(format!("`z`[{i}][{j}] = {} is not finite", row[j]));
            }
        }
        let my = z.iter().map(|row| second_derivatives(&y, row)).collect();
        Ok(Table { name: name.into(), id: NEXT_TABLE.fetch_add(1, Ordering::Relaxed), data: Data::Two { x, y, z, my } })
    }

    /// Number of arguments (1 or 2).
    #[must_use]
    pub fn arity(&self) -> usize {
        match self.data {
            Data::One { .. } => 1,
            Data::Two { .. } => 2,
        }
    }

    /// The range of argument `k`.
    #[must_use]
    pub fn range(&self, k: usize) -> (f64, f64) {
        let knots = match (&self.data, k) {
            (Data::One { x, .. } | Data::Two { x, .. }, 0) => x,
            (Data::Two { y, .. }, _) | (Data::One { x: y, .. }, _) => y,
        };
        (knots[0], knots[knots.len() - 1])
    }

    /// A unique id (the interner's key).
    pub(crate) fn id(&self) -> u64 {
        self.id
    }

    /// `d^(o_1 + o_2) T / dx^o_1 dy^o_2` at `args`; NaN (recorded) outside the range.
    #[must_use]
    pub fn eval(&self, args: &[f64], orders: [u8; 2]) -> f64 {
        for (k, &a) in args.iter().enumerate().take(self.arity()) {
            let (lo, hi) = self.range(k);
            let slack = RANGE_SLACK * (hi - lo);
            if !(a >= lo - slack && a <= hi + slack) {
                if !a.is_nan() {
                    record(&self.name, k, a, (lo, hi));
                }
                return f64::NAN;
            }
        }
        match &self.data {
            Data::One { x, y, m } => spline(x, y, m, args[0], orders[0]),
            Data::Two { x, y, z, my } => {
                // Each row's spline in y at args[1], then the spline in x through them.
                let w: Vec<f64> = z.iter().zip(my).map(|(row, mr)| spline(y, row, mr, args[1], orders[1])).collect();
                let mw = second_derivatives(x, &w);
                spline(x, &w, &mw, args[0], orders[0])
            }
        }
    }
}

/// A table with the derivative orders of a call: `d^(o_1 + o_2) T / dx^o_1 dy^o_2`.
#[derive(Debug, Clone, PartialEq)]
pub struct TableFn {
    /// The table.
    pub table: Arc<Table>,
    /// Derivative order per argument.
    pub orders: [u8; 2],
}

impl TableFn {
    /// The printed name: `T`, or `T_x`, `T_xx`, `T_xy`... for derivatives (`x`, `y` the
    /// first and second argument).
    #[must_use]
    pub fn display_name(&self) -> String {
        let mut s = self.table.name.clone();
        if self.orders != [0, 0] {
            s.push('_');
            s.extend(std::iter::repeat_n('x', self.orders[0] as usize));
            s.extend(std::iter::repeat_n('y', self.orders[1] as usize));
        }
        s
    }

    /// The same table with the order of argument `k` raised by one.
    #[must_use]
    pub fn derivative(&self, k: usize) -> TableFn {
        let mut orders = self.orders;
        orders[k] = orders[k].saturating_add(1);
        TableFn { table: self.table.clone(), orders }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spline_reproduces_a_line_and_samples_sine_to_its_interpolation_error() {
        // A line is reproduced exactly (M = 0), with its slope and zero curvature.
        let t = Table::one("l", vec![0.0, 1.0, 3.0, 4.0], vec![1.0, 3.0, 7.0, 9.0]).unwrap();
        assert!((t.eval(&[2.5], [0, 0]) - 6.0).abs() < 1e-14);
        assert!((t.eval(&[2.5], [1, 0]) - 2.0).abs() < 1e-14);
        assert!(t.eval(&[2.5], [2, 0]).abs() < 1e-14);
        // sin on 41 points: the natural spline's error is O(h^4) inside (h = pi/40).
        let x: Vec<f64> = (0..=40).map(|k| f64::from(k) * std::f64::consts::PI / 40.0).collect();
        let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
        let s = Table::one("s", x, y).unwrap();
        assert!((s.eval(&[1.0], [0, 0]) - 1.0_f64.sin()).abs() < 1e-6);
        assert!((s.eval(&[1.0], [1, 0]) - 1.0_f64.cos()).abs() < 1e-4);
        assert!(s.eval(&[4.0], [0, 0]).is_nan());
        let e = take_range_error().unwrap();
        assert_eq!((e.table.as_str(), e.argument, e.value), ("s", 0, 4.0));
    }

    #[test]
    fn a_grid_table_reproduces_a_bilinear_function_and_its_mixed_derivative() {
        let x = vec![0.0, 1.0, 2.0];
        let y = vec![0.0, 0.5, 1.0, 2.0];
        let f = |a: f64, b: f64| 1.0 + 2.0 * a - b + 3.0 * a * b;
        let z = x.iter().map(|&a| y.iter().map(|&b| f(a, b)).collect()).collect();
        let t = Table::two("t", x, y, z).unwrap();
        assert!((t.eval(&[1.5, 0.7], [0, 0]) - f(1.5, 0.7)).abs() < 1e-13);
        assert!((t.eval(&[1.5, 0.7], [1, 1]) - 3.0).abs() < 1e-12);
        assert!((t.eval(&[1.5, 0.7], [0, 1]) - (-1.0 + 3.0 * 1.5)).abs() < 1e-12);
        let bad = Table::two("b", vec![0.0, 1.0], vec![0.0, 1.0], vec![vec![0.0, 1.0]]).unwrap_err();
        assert!(bad.to_string().contains("`z` has 1 rows for 2 points"), "{bad}");
        let bad = Table::one("c", vec![0.0, 0.0], vec![1.0, 2.0]).unwrap_err();
        assert!(bad.to_string().contains("must increase strictly"), "{bad}");
    }
}
