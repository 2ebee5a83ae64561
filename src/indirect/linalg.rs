//! Tiny dense linear algebra for the pointwise control law (dimension <= ~20): LU with
//! partial pivoting and a Cholesky test of positive definiteness. No allocation.

/// Relative pivot size below which a matrix counts as singular:
/// `|pivot| <= SINGULAR_REL * max |a_ij|` (about 1e4 machine epsilons).
pub const SINGULAR_REL: f64 = 1e-12;

/// In-place LU factorization with partial pivoting of the `d x d` row-major matrix `a`
/// (`P A = L U`, unit-lower `L` below the diagonal, `U` on and above). Returns false if a
/// pivot is below `SINGULAR_REL * max|a|`.
pub fn lu_factor(a: &mut [f64], d: usize, piv: &mut [usize]) -> bool {
    let scale = a[..d * d].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if !(scale.is_finite()) || scale == 0.0 {
        return false;
    }
    for k in 0..d {
        let mut p = k;
        let mut best = a[k * d + k].abs();
        for i in k + 1..d {
            let v = a[i * d + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        piv[k] = p;
        if best <= SINGULAR_REL * scale {
            return false;
        }
        if p != k {
            for j in 0..d {
                a.swap(k * d + j, p * d + j);
            }
        }
        let pivot = a[k * d + k];
        for i in k + 1..d {
            let f = a[i * d + k] / pivot;
            a[i * d + k] = f;
            if f != 0.0 {
                for j in k + 1..d {
                    a[i * d + j] -= f * a[k * d + j];
                }
            }
        }
    }
    true
}

/// Solves `A x = b` in place (`b` becomes `x`) with the factors of [`lu_factor`].
pub fn lu_solve(a: &[f64], d: usize, piv: &[usize], b: &mut [f64]) {
    for (k, &p) in piv.iter().enumerate().take(d) {
        b.swap(k, p);
    }
    for i in 0..d {
        let mut s = b[i];
        for j in 0..i {
            s -= a[i * d + j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..d).rev() {
        let mut s = b[i];
        for j in i + 1..d {
            s -= a[i * d + j] * b[j];
        }
        b[i] = s / a[i * d + i];
    }
}

/// Relative pivot below which a symmetric matrix is not counted as positive definite:
/// `pivot <= PD_REL * max(|diag|)`.
pub const PD_REL: f64 = 1e-13;

/// Cholesky test of the symmetric `d x d` matrix `a` (copied into `work`). Returns
/// `Ok(())` if positive definite, else `Err(smallest pivot)`.
pub fn positive_definite(a: &[f64], d: usize, work: &mut [f64]) -> Result<(), f64> {
    work[..d * d].copy_from_slice(&a[..d * d]);
    let dmax = (0..d).fold(0.0_f64, |m, i| m.max(a[i * d + i].abs()));
    for j in 0..d {
        let mut s = work[j * d + j];
        for k in 0..j {
            s -= work[j * d + k] * work[j * d + k];
        }
        if dmax == 0.0 || s.is_nan() || s <= PD_REL * dmax {
            return Err(s);
        }
        let l = s.sqrt();
        work[j * d + j] = l;
        for i in j + 1..d {
            let mut v = work[i * d + j];
            for k in 0..j {
                v -= work[i * d + k] * work[j * d + k];
            }
            work[i * d + j] = v / l;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_permuted_system() {
        // A = [[0, 2, 1], [1, 1, 0], [2, 0, 3]], x = [1, -1, 2] -> b = [0, 0, 8].
        let mut a = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 2.0, 0.0, 3.0];
        let mut piv = [0; 3];
        assert!(lu_factor(&mut a, 3, &mut piv));
        let mut b = [0.0, 0.0, 8.0];
        lu_solve(&a, 3, &piv, &mut b);
        for (v, e) in b.iter().zip([1.0, -1.0, 2.0]) {
            assert!((v - e).abs() < 1e-14);
        }
    }

    #[test]
    fn lu_detects_singular_kkt() {
        // Two constraints on one control: [[1, a, -1], [a, 0, 0], [-1, 0, 0]] is singular.
        let mut a = [1.0, 0.5, -1.0, 0.5, 0.0, 0.0, -1.0, 0.0, 0.0];
        let mut piv = [0; 3];
        assert!(!lu_factor(&mut a, 3, &mut piv));
    }

    #[test]
    fn cholesky_test() {
        let mut w = [0.0; 4];
        assert!(positive_definite(&[2.0, 1.0, 1.0, 2.0], 2, &mut w).is_ok());
        assert!(positive_definite(&[1.0, 2.0, 2.0, 1.0], 2, &mut w).is_err());
        assert!(positive_definite(&[0.0], 1, &mut w).is_err());
    }
}
