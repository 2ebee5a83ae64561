//! Small dense kernels shared by the collocation and the ABD solver. Hot loops are compiled
//! twice, for the baseline target and with AVX2+FMA, and chosen at run time (the crate is
//! built for generic x86-64, where `mul_add` would be a slow library call).

/// `y += a x` elementwise. `FMA = true` selects an AVX2+FMA loop and may only be used in
/// code that runs after [`have_fma`] returned true.
#[inline(always)]
pub(crate) fn axpy<const FMA: bool>(y: &mut [f64], x: &[f64], a: f64) {
    #[cfg(target_arch = "x86_64")]
    {
        if FMA {
            // SAFETY: by this function's contract the CPU has AVX2 and FMA.
            unsafe { axpy_avx(y, x, a) };
            return;
        }
    }
    y.iter_mut().zip(x).for_each(|(yi, xi)| *yi += a * xi);
}

/// AVX2+FMA `y += a x` over `min(len)` entries: 4 lanes at a time, then a scalar tail.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn axpy_avx(y: &mut [f64], x: &[f64], a: f64) {
    use std::arch::x86_64::{_mm256_fmadd_pd, _mm256_loadu_pd, _mm256_set1_pd, _mm256_storeu_pd};
    let len = y.len().min(x.len());
    let (yp, xp) = (y.as_mut_ptr(), x.as_ptr());
    let av = _mm256_set1_pd(a);
    let mut i = 0;
    // SAFETY: i + 4 <= len keeps every load and store inside both slices.
    unsafe {
        while i + 4 <= len {
            let v = _mm256_fmadd_pd(av, _mm256_loadu_pd(xp.add(i)), _mm256_loadu_pd(yp.add(i)));
            _mm256_storeu_pd(yp.add(i), v);
            i += 4;
        }
    }
    for j in i..len {
        y[j] = a.mul_add(x[j], y[j]);
    }
}

/// `y += a x` elementwise for slices whose common length is a multiple of 4 (whole AVX2
/// vectors, no scalar tail; the ABD working rows are padded to this). `FMA` as in [`axpy`];
/// with `FMA` each entry is `fma(a, x_i, y_i)`, the same value `axpy` gives.
#[inline(always)]
pub(crate) fn axpy_lanes<const FMA: bool>(y: &mut [f64], x: &[f64], a: f64) {
    debug_assert_eq!(y.len() % 4, 0);
    #[cfg(target_arch = "x86_64")]
    {
        if FMA {
            // SAFETY: by this function's contract the CPU has AVX2 and FMA.
            unsafe { axpy_lanes_avx(y, x, a) };
            return;
        }
    }
    y.iter_mut().zip(x).for_each(|(yi, xi)| *yi += a * xi);
}

/// AVX2+FMA `y += a x` over `min(len) / 4` whole vectors.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn axpy_lanes_avx(y: &mut [f64], x: &[f64], a: f64) {
    use std::arch::x86_64::{_mm256_fmadd_pd, _mm256_loadu_pd, _mm256_set1_pd, _mm256_storeu_pd};
    let len = y.len().min(x.len()) / 4 * 4;
    let (yp, xp) = (y.as_mut_ptr(), x.as_ptr());
    let av = _mm256_set1_pd(a);
    let mut i = 0;
    // SAFETY: i + 4 <= len keeps every load and store inside both slices.
    unsafe {
        while i < len {
            let v = _mm256_fmadd_pd(av, _mm256_loadu_pd(xp.add(i)), _mm256_loadu_pd(yp.add(i)));
            _mm256_storeu_pd(yp.add(i), v);
            i += 4;
        }
    }
}

/// `sum a_i b_i`, with four partial sums so that the loop vectorizes.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for q in 0..4 {
            acc[q] += x[q] * y[q];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// Whether the AVX2+FMA builds may run on this CPU.
#[inline]
pub(crate) fn have_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `out = a b` for row-major `a` (`n x n`) and `b` (`n x m`), `out` `n x m`.
pub(crate) fn matmul(a: &[f64], b: &[f64], n: usize, m: usize, out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        // Below 4 columns a vector lane is not filled: the plain loop is as fast.
        if m >= 4 && have_fma() {
            // SAFETY: the features enabled on `matmul_fma` were detected at run time.
            return unsafe { matmul_fma(a, b, n, m, out) };
        }
    }
    matmul_impl::<false>(a, b, n, m, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn matmul_fma(a: &[f64], b: &[f64], n: usize, m: usize, out: &mut [f64]) {
    matmul_impl::<true>(a, b, n, m, out);
}

#[inline(always)]
fn matmul_impl<const FMA: bool>(a: &[f64], b: &[f64], n: usize, m: usize, out: &mut [f64]) {
    out[..n * m].fill(0.0);
    for i in 0..n {
        let orow = &mut out[i * m..(i + 1) * m];
        for l in 0..n {
            let ail = a[i * n + l];
            if ail != 0.0 {
                axpy::<FMA>(orow, &b[l * m..(l + 1) * m], ail);
            }
        }
    }
}
