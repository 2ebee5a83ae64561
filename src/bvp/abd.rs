//! Almost-block-diagonal (ABD) linear algebra for the collocation Newton matrix.
//!
//! Unknowns: the node values `x_0, ..., x_{M-1}` (each `n`) then the parameters `p` (`n_p`).
//! Equations: one block row `A_i x_k + B_i x_{k+1} + C_i p` (each `n x n`, `n x n`, `n x n_p`)
//! per interval `(k, k+1)` inside a region (interval index `i = k - region(k)`), in mesh
//! order, then the `n_bc = n R + n_p` boundary rows, which touch the region ends
//! `x_{s_r}` (= `ya[r]`), `x_{e_r}` (= `yb[r]`) and `p`. Two-point case, `M = 4`:
//!
//! ```text
//!          x0   x1   x2   x3   p
//!   i=0  [ A0   B0             C0 ]
//!   i=1  [      A1   B1        C1 ]
//!   i=2  [           A2   B2   C2 ]
//!   bc   [ Da             Db   Dp ]
//! ```
//!
//! With an interface after node 1 (regions {0,1} and {2,3}) there is no block row linking
//! `x1` and `x2`; the bc rows then touch `x0, x1, x2, x3` and `p`.
//!
//! Factorization: Gaussian elimination with partial (row) pivoting, column block by column
//! block (`x_0, x_1, ...`, then `p`). At step `k` the candidate rows are the rows left over
//! from step `k-1` (initially the bc rows) plus the block row of interval `(k, k+1)`; `n`
//! pivots are chosen among them, exactly as dense partial pivoting would (the other rows are
//! zero in column block `k`). Leftover rows are nonzero only in `x_{k+1}`, the region ends
//! beyond `k+1` and `p`, so each step costs `O((2n + n_p) n (2n + 2Rn + n_p))` and the whole
//! factorization `O(M n^3)` with `O(M n^2)` storage. This is a standard structured GEPP
//! (cf. Ascher, Mattheij and Russell, "Numerical Solution of BVPs for ODEs", sec. 7.3); the
//! code is ours.

use super::kernels::{axpy_lanes, dot, have_fma};

/// The block Newton matrix (see the module documentation for the layout).
#[derive(Debug, Clone, PartialEq)]
pub struct AbdMatrix {
    /// Components per node.
    pub n: usize,
    /// Number of unknown parameters `n_p` (the last `n_p` columns).
    pub n_p: usize,
    /// `region_start[r]` = first node of region `r`, `region_start[R]` = number of nodes `M`.
    pub region_start: Vec<usize>,
    /// `A_i`, row-major `n x n`, interval after interval (`M - R` blocks).
    pub a: Vec<f64>,
    /// `B_i`, same layout.
    pub b: Vec<f64>,
    /// `C_i`, row-major `n x n_p` per interval.
    pub c: Vec<f64>,
    /// `d bc / d ya`, row-major `n_bc x (R n)`.
    pub bc_ya: Vec<f64>,
    /// `d bc / d yb`, row-major `n_bc x (R n)`.
    pub bc_yb: Vec<f64>,
    /// `d bc / d p`, row-major `n_bc x n_p`.
    pub bc_p: Vec<f64>,
}

/// The factorization failed: a pivot in column `column` (global unknown index) was zero to
/// working precision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("singular Newton matrix (zero pivot in unknown {column})")]
pub struct SingularMatrix {
    /// Global unknown index of the zero pivot (`k * n + i` for node `k`, then the parameters).
    pub column: usize,
}

/// A pivot `|u_jj| <= PIVOT_RTOL * max|a_ij|` counts as zero. `64 eps` is a few rounding
/// errors of the largest entry (the usual LAPACK-style "exactly singular to working
/// precision" test, relaxed to catch rank deficiency that rounding hides). In the fused
/// factorization `max|a_ij|` is the smaller of the largest entry of the pivot's column and
/// of the pivot row (as formed, before elimination): invariant under row and column
/// scaling, so a block with a large gain elsewhere on the mesh (`h J` next to a stiff
/// node) says nothing about a pivot whose own row and column are of order 1.
pub const PIVOT_RTOL: f64 = 64.0 * f64::EPSILON;

impl AbdMatrix {
    /// A zero matrix with the structure of `region_start`.
    #[must_use]
    pub fn zeros(n: usize, n_p: usize, region_start: &[usize]) -> Self {
        let r = region_start.len() - 1;
        let m = region_start[r];
        let n_int = m - r;
        let n_bc = n * r + n_p;
        AbdMatrix {
            n,
            n_p,
            region_start: region_start.to_vec(),
            a: vec![0.0; n_int * n * n],
            b: vec![0.0; n_int * n * n],
            c: vec![0.0; n_int * n * n_p],
            bc_ya: vec![0.0; n_bc * r * n],
            bc_yb: vec![0.0; n_bc * r * n],
            bc_p: vec![0.0; n_bc * n_p],
        }
    }

    /// Reshapes `self` for a new structure, reusing its storage. The blocks `A_i`, `B_i`,
    /// `C_i` keep stale values (the assembly overwrites all of them); the bc blocks are zeroed.
    pub fn reshape(&mut self, n: usize, n_p: usize, region_start: &[usize]) {
        let r = region_start.len() - 1;
        let n_int = region_start[r] - r;
        let n_bc = n * r + n_p;
        self.n = n;
        self.n_p = n_p;
        self.region_start.clear();
        self.region_start.extend_from_slice(region_start);
        self.a.resize(n_int * n * n, 0.0);
        self.b.resize(n_int * n * n, 0.0);
        self.c.resize(n_int * n * n_p, 0.0);
        for (v, len) in [(&mut self.bc_ya, n_bc * r * n), (&mut self.bc_yb, n_bc * r * n), (&mut self.bc_p, n_bc * n_p)] {
            v.clear();
            v.resize(len, 0.0);
        }
    }

    /// Number of regions `R`.
    #[must_use]
    pub fn n_regions(&self) -> usize {
        self.region_start.len() - 1
    }

    /// Number of nodes `M`.
    #[must_use]
    pub fn n_nodes(&self) -> usize {
        self.region_start[self.n_regions()]
    }

    /// Number of intervals `M - R`.
    #[must_use]
    pub fn n_intervals(&self) -> usize {
        self.n_nodes() - self.n_regions()
    }

    /// Number of bc rows `n R + n_p`.
    #[must_use]
    pub fn n_bc(&self) -> usize {
        self.n * self.n_regions() + self.n_p
    }

    /// Order of the square system, `M n + n_p`.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.n_nodes() * self.n + self.n_p
    }

    /// Nonzero structure as `(row, col, value)` triplets in the global ordering of the
    /// module documentation (explicit zeros inside blocks included).
    #[must_use]
    pub fn triplets(&self) -> Vec<(usize, usize, f64)> {
        let (n, np) = (self.n, self.n_p);
        let rr = self.n_regions();
        let pcol = self.n_nodes() * n;
        let mut out = Vec::new();
        let mut i = 0;
        for r in 0..rr {
            for k in self.region_start[r]..self.region_start[r + 1] - 1 {
                for row in 0..n {
                    for col in 0..n {
                        out.push((i * n + row, k * n + col, self.a[(i * n + row) * n + col]));
                        out.push((i * n + row, (k + 1) * n + col, self.b[(i * n + row) * n + col]));
                    }
                    for col in 0..np {
                        out.push((i * n + row, pcol + col, self.c[(i * n + row) * np + col]));
                    }
                }
                i += 1;
            }
        }
        let row0 = self.n_intervals() * n;
        for m in 0..self.n_bc() {
            for r in 0..rr {
                let (s, e) = (self.region_start[r], self.region_start[r + 1] - 1);
                for j in 0..n {
                    out.push((row0 + m, s * n + j, self.bc_ya[m * rr * n + r * n + j]));
                    out.push((row0 + m, e * n + j, self.bc_yb[m * rr * n + r * n + j]));
                }
            }
            for k in 0..np {
                out.push((row0 + m, pcol + k, self.bc_p[m * np + k]));
            }
        }
        out
    }

    /// The matrix as a dense row-major `dim x dim` array (for tests and small problems).
    #[must_use]
    pub fn to_dense(&self) -> Vec<f64> {
        let d = self.dim();
        let mut out = vec![0.0; d * d];
        for (i, j, v) in self.triplets() {
            out[i * d + j] += v;
        }
        out
    }

    /// `y = J x` for a global vector `x` (length `dim`), in the global row ordering.
    #[must_use]
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.dim()];
        for (i, j, v) in self.triplets() {
            y[i] += v * x[j];
        }
        y
    }
}

/// Column layout of a working row at step `k`:
/// `[cur: n | next: n | pad | slot_0 .. slot_{2R-1}: n each | p: n_p | pad]`, where slot `2r`
/// holds the coefficients of `ya[r]` (node `s_r`) and slot `2r + 1` those of `yb[r]` (node
/// `e_r`) while that node is beyond `next`. The pads round `[cur | next]` and the whole row up
/// to multiples of [`LANES`] doubles, so that the row updates run in whole vectors from
/// aligned columns; pad columns, and the columns of slots whose node is not beyond `next`,
/// are zero in every working row.
#[derive(Debug, Clone)]
struct Layout {
    n: usize,
    n_p: usize,
    /// Nodes of the slots, ascending.
    slot_node: Vec<usize>,
}

/// Doubles per AVX2 vector; the working rows are padded and aligned to it.
const LANES: usize = 4;

/// `v` rounded up to a multiple of [`LANES`].
fn round_up(v: usize) -> usize {
    v.div_ceil(LANES) * LANES
}

impl Layout {
    /// First column after `[cur | next]` and its pad.
    fn tail_start(&self) -> usize {
        round_up(2 * self.n)
    }
    /// One past the last coefficient (`p` included).
    fn end(&self) -> usize {
        self.p_col() + self.n_p
    }
    fn stride(&self) -> usize {
        round_up(self.end())
    }
    fn slot_col(&self, s: usize) -> usize {
        self.tail_start() + s * self.n
    }
    fn p_col(&self) -> usize {
        self.tail_start() + self.slot_node.len() * self.n
    }
    /// First slot whose node is beyond `k + 1` (slots before it are dead at step `k`).
    fn first_live_slot(&self, k: usize) -> usize {
        self.slot_node.partition_point(|&s| s <= k + 1)
    }
}

/// One vector of the working rows (gives the rows their 32-byte alignment).
#[repr(C, align(32))]
#[derive(Debug, Clone, Copy, Default)]
struct Lanes([f64; LANES]);

/// The working rows of the elimination: buffers of `stride` doubles, addressed by index, so
/// that row interchanges and the hand-over of leftover rows to the next step move indices,
/// not rows. Freed buffers are reused by the rows entering later steps.
#[derive(Debug, Clone, Default)]
struct RowPool {
    buf: Vec<Lanes>,
    /// Doubles per row (a multiple of [`LANES`]).
    stride: usize,
    free: Vec<usize>,
}

impl RowPool {
    /// Empties the pool for rows of `stride` doubles (keeps the allocation).
    fn reset(&mut self, stride: usize) {
        debug_assert_eq!(stride % LANES, 0);
        self.buf.clear();
        self.free.clear();
        self.stride = stride;
    }
    /// A row buffer (contents unspecified).
    fn alloc(&mut self) -> usize {
        self.free.pop().unwrap_or_else(|| {
            let i = self.buf.len() * LANES / self.stride.max(1);
            self.buf.resize(self.buf.len() + self.stride / LANES, Lanes::default());
            i
        })
    }
    fn release(&mut self, i: usize) {
        self.free.push(i);
    }
    /// All rows as one slice, row `i` at `i * stride..(i + 1) * stride`.
    fn data(&mut self) -> &mut [f64] {
        let len = self.buf.len() * LANES;
        // SAFETY: `Lanes` is `repr(C)` around `[f64; LANES]` (size 8 LANES, no padding), so
        // the vector's storage is `len` initialized, contiguous f64 values, borrowed mutably
        // through `self` for the slice's lifetime.
        unsafe { std::slice::from_raw_parts_mut(self.buf.as_mut_ptr().cast::<f64>(), len) }
    }
}

/// The boundary-condition Jacobian blocks, row-major: `d bc / d ya` and `d bc / d yb`
/// (`n_bc x (R n)` each) and `d bc / d p` (`n_bc x n_p`), as in [`AbdMatrix`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct BcBlocks<'a> {
    pub ya: &'a [f64],
    pub yb: &'a [f64],
    pub p: &'a [f64],
}

/// The `n` working rows that receive the block row `[A_i | B_i | C_i]` of one interval.
pub(crate) struct IntervalRows<'a> {
    data: &'a mut [f64],
    idx: &'a [usize],
    stride: usize,
    n: usize,
    p_col: usize,
    n_p: usize,
}

impl IntervalRows<'_> {
    /// Row `r` of the block row: `([A_i row r | B_i row r], C_i row r)`, to be written in
    /// full (the rest of the working row is zero).
    pub(crate) fn row(&mut self, r: usize) -> (&mut [f64], &mut [f64]) {
        let row = &mut self.data[self.idx[r] * self.stride..(self.idx[r] + 1) * self.stride];
        let (ab, rest) = row.split_at_mut(self.p_col);
        (&mut ab[..2 * self.n], &mut rest[..self.n_p])
    }
}

/// Where the factorization gets the interval block rows from: copied from an
/// [`AbdMatrix`], or formed on the fly from the model (the collocation Newton matrix,
/// assembled interval by interval into the working rows, so that no block is stored).
pub(crate) trait BlockSource {
    type Error;
    /// Writes the block row of interval `i` (left node `k`, region `r`) into `rows` and
    /// returns the largest magnitude written. Called once per interval, in mesh order.
    fn fill(&mut self, i: usize, k: usize, r: usize, rows: &mut IntervalRows<'_>) -> Result<f64, Self::Error>;
}

/// [`BlockSource`] of a stored [`AbdMatrix`].
struct StoredBlocks<'a>(&'a AbdMatrix);

impl BlockSource for StoredBlocks<'_> {
    type Error = std::convert::Infallible;
    fn fill(&mut self, i: usize, _k: usize, _r: usize, rows: &mut IntervalRows<'_>) -> Result<f64, Self::Error> {
        let (mat, n, np) = (self.0, self.0.n, self.0.n_p);
        for row in 0..n {
            let (ab, p) = rows.row(row);
            ab[..n].copy_from_slice(&mat.a[(i * n + row) * n..(i * n + row + 1) * n]);
            ab[n..].copy_from_slice(&mat.b[(i * n + row) * n..(i * n + row + 1) * n]);
            p.copy_from_slice(&mat.c[(i * n + row) * np..(i * n + row + 1) * np]);
        }
        Ok(0.0) // the magnitude is taken over the whole matrix beforehand
    }
}

/// Data of one elimination step (column block `k`). Its arrays live in [`AbdFactor`]'s
/// flat buffers at the given offsets.
#[derive(Debug, Clone, Copy)]
struct Step {
    /// Number of candidate rows.
    m: usize,
    /// Offset of the `n` row interchanges: at column `j`, row `j` was swapped with row
    /// `ipiv[j] >= j`.
    ipiv: usize,
    /// Offset of the panel, `m x n` row-major after elimination: `U` on and above the
    /// diagonal of the first `n` rows, the multipliers `L` below it (LAPACK `getrf` storage).
    panel: usize,
    /// Offset of the trailing part of the `n` pivot rows, `n x w`: `[next | stored slots |
    /// p]`, where the stored slots are the live slots in which some pivot row is nonzero
    /// (`slots` lists them) and `p` is there when some pivot row is nonzero beyond `next`.
    upper: usize,
    /// Width of the stored trailing part.
    w: usize,
    /// The stored slots: `slot_list[slots.0..slots.1]` (ascending).
    slots: (usize, usize),
    /// Whether the `p` part is stored.
    has_tail: bool,
}

/// LU factors of an [`AbdMatrix`], for any number of right-hand sides.
#[derive(Debug, Clone)]
pub struct AbdFactor {
    layout: Layout,
    region_start: Vec<usize>,
    steps: Vec<Step>,
    ipivs: Vec<usize>,
    panels: Vec<f64>,
    uppers: Vec<f64>,
    /// The stored slots of all steps (see [`Step::slots`]).
    slot_list: Vec<usize>,
    /// bc rows in the order in which they enter the elimination.
    bc_order: Vec<usize>,
    /// `bc_enter[k]..bc_enter[k + 1]` indexes the rows of `bc_order` entering at step `k`
    /// (`k = M` is the final parameter step).
    bc_enter: Vec<usize>,
    /// The `n_p x n_p` final block: interchanges and LU (row-major).
    last_ipiv: Vec<usize>,
    last_lu: Vec<f64>,
    /// Working rows of the elimination and the candidate list (kept for reuse).
    pool: RowPool,
    cand: Vec<usize>,
    /// `|pivot|` of every column, for the deferred singularity test.
    pivots: Vec<f64>,
    /// `max|entry|` of every node column (`k n + j`), for the deferred singularity test;
    /// then the smaller of that and the pivot row's `max|entry|`.
    col_max: Vec<f64>,
    /// `max|entry|` of the row in each pool slot, as formed.
    row_max: Vec<f64>,
    /// `max|entry|` of every bc row.
    bc_row_max: Vec<f64>,
}

/// `max_i |v_i|` (0 for an empty slice), in a form that vectorizes.
pub(crate) fn max_abs(v: &[f64]) -> f64 {
    let mut acc = [0.0_f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for q in 0..4 {
            let a = c[q].abs();
            acc[q] = if a > acc[q] { a } else { acc[q] };
        }
    }
    let mut m = acc[0].max(acc[1]).max(acc[2].max(acc[3]));
    for x in rest {
        m = m.max(x.abs());
    }
    m
}

/// The first column whose pivot magnitude is NaN or at most `tiny`.
fn first_small_pivot(pivots: &[f64], tiny: f64) -> Option<usize> {
    pivots.iter().position(|&v| v.is_nan() || v <= tiny)
}

impl AbdFactor {
    /// Factors `mat`; `Err` if a pivot is zero to working precision ([`PIVOT_RTOL`]).
    ///
    /// A bc row enters the elimination at the first node it touches (a row of separated
    /// conditions at `b` only enters at the last step), which keeps the candidate set at
    /// `n + (rows touching earlier nodes)` and the work at `O(M n^3)` with a small constant.
    pub fn new(mat: &AbdMatrix) -> Result<Self, SingularMatrix> {
        let mut f = AbdFactor::empty();
        f.refactor(mat)?;
        Ok(f)
    }

    /// A factorization of nothing, to be filled by [`AbdFactor::refactor`].
    #[must_use]
    pub fn empty() -> Self {
        AbdFactor {
            layout: Layout { n: 0, n_p: 0, slot_node: Vec::new() },
            region_start: Vec::new(),
            steps: Vec::new(),
            ipivs: Vec::new(),
            panels: Vec::new(),
            uppers: Vec::new(),
            slot_list: Vec::new(),
            bc_order: Vec::new(),
            bc_enter: Vec::new(),
            last_ipiv: Vec::new(),
            last_lu: Vec::new(),
            pool: RowPool::default(),
            cand: Vec::new(),
            pivots: Vec::new(),
            col_max: Vec::new(),
            row_max: Vec::new(),
            bc_row_max: Vec::new(),
        }
    }

    /// Factors `mat` into `self`, reusing the storage of a previous factorization (Newton
    /// iterations on one mesh allocate nothing). On `Err` the contents are unusable.
    pub fn refactor(&mut self, mat: &AbdMatrix) -> Result<(), SingularMatrix> {
        let amax = [&mat.a, &mat.b, &mat.c, &mat.bc_ya, &mat.bc_yb, &mat.bc_p]
            .iter()
            .map(|v| max_abs(v))
            .fold(0.0_f64, f64::max);
        let bc = BcBlocks { ya: &mat.bc_ya, yb: &mat.bc_yb, p: &mat.bc_p };
        match self.factor_with(mat.n, mat.n_p, &mat.region_start, bc, Some(PIVOT_RTOL * amax), &mut StoredBlocks(mat)) {
            Ok(r) => r,
            Err(never) => match never {},
        }
    }

    /// The factorization driver: the bc rows from `bc`, the interval block rows from `src`,
    /// each interval's rows formed just before its elimination step (so they are still in
    /// L1 when eliminated). With `tiny = Some(t)` a pivot `<= t` stops the factorization at
    /// once; with `None` the threshold `PIVOT_RTOL * max|entry|` is only known at the end
    /// (the source reports the magnitudes as it goes), and the pivots are tested then (the
    /// first small one in elimination order is reported, as with `Some`).
    pub(crate) fn factor_with<S: BlockSource>(
        &mut self,
        n: usize,
        np: usize,
        region_start: &[usize],
        bc: BcBlocks<'_>,
        tiny: Option<f64>,
        src: &mut S,
    ) -> Result<Result<(), SingularMatrix>, S::Error> {
        let rr = region_start.len() - 1;
        let mm = region_start[rr];
        let mut slot_node = std::mem::take(&mut self.layout.slot_node);
        slot_node.clear();
        for r in 0..rr {
            slot_node.push(region_start[r]);
            slot_node.push(region_start[r + 1] - 1);
        }
        self.layout = Layout { n, n_p: np, slot_node };
        self.region_start.clear();
        self.region_start.extend_from_slice(region_start);
        let layout = &self.layout;
        let stride = layout.stride();
        let mut amax = max_abs(bc.ya).max(max_abs(bc.yb)).max(max_abs(bc.p));

        // Entry step of every bc row: its first node with a nonzero coefficient.
        let n_bc = n * rr + np;
        let bc_coeffs = |m: usize, slot: usize| -> &[f64] {
            let (r, src) = (slot / 2, if slot.is_multiple_of(2) { bc.ya } else { bc.yb });
            &src[m * rr * n + r * n..m * rr * n + (r + 1) * n]
        };
        let entry: Vec<usize> = (0..n_bc)
            .map(|m| {
                (0..2 * rr)
                    .filter(|&s| bc_coeffs(m, s).iter().any(|&v| v != 0.0))
                    .map(|s| layout.slot_node[s])
                    .min()
                    .unwrap_or(mm)
            })
            .collect();
        let bc_order = &mut self.bc_order;
        bc_order.clear();
        bc_order.extend(0..n_bc);
        bc_order.sort_by_key(|&m| (entry[m], m));
        let bc_enter = &mut self.bc_enter;
        bc_enter.clear();
        bc_enter.resize(mm + 2, 0);
        for &e in &entry {
            bc_enter[e + 1] += 1;
        }
        for k in 0..=mm {
            bc_enter[k + 1] += bc_enter[k];
        }

        let (pool, cand, pivots) = (&mut self.pool, &mut self.cand, &mut self.pivots);
        let (col_max, row_max, bc_row_max) = (&mut self.col_max, &mut self.row_max, &mut self.bc_row_max);
        col_max.clear();
        col_max.resize(mm * n, 0.0);
        row_max.clear();
        bc_row_max.clear();
        bc_row_max.resize(n_bc, 0.0);
        for (m, rm) in bc_row_max.iter_mut().enumerate() {
            for sl in 0..2 * rr {
                let node = layout.slot_node[sl];
                for (j, v) in bc_coeffs(m, sl).iter().enumerate() {
                    col_max[node * n + j] = col_max[node * n + j].max(v.abs());
                    *rm = rm.max(v.abs());
                }
            }
            *rm = rm.max(max_abs(&bc.p[m * np..(m + 1) * np]));
        }
        let set_row_max = |row_max: &mut Vec<f64>, b: usize, v: f64| {
            if row_max.len() <= b {
                row_max.resize(b + 1, 0.0);
            }
            row_max[b] = v;
        };
        pool.reset(stride);
        cand.clear();
        pivots.clear();
        let (steps, ipivs, panels, uppers) = (&mut self.steps, &mut self.ipivs, &mut self.panels, &mut self.uppers);
        let slot_list = &mut self.slot_list;
        steps.clear();
        ipivs.clear();
        panels.clear();
        uppers.clear();
        slot_list.clear();
        // Upper bounds (at most n_bc + n candidate rows per step): no regrowth while filling.
        panels.reserve(mm * (n_bc + n) * n);
        uppers.reserve(mm * n * stride);
        ipivs.reserve(mm * n);
        steps.reserve(mm);
        pivots.reserve(mm * n);
        // Writes bc row `m` as seen at step `k` (coefficients of nodes k, k+1 in cur/next).
        let write_bc = |row: &mut [f64], m: usize, k: usize| {
            row.fill(0.0);
            for s in 0..2 * rr {
                let node = layout.slot_node[s];
                let c0 = if node == k {
                    0
                } else if node == k + 1 {
                    n
                } else if node > k + 1 {
                    layout.slot_col(s)
                } else {
                    continue; // zero by the choice of the entry step
                };
                for (dst, src) in row[c0..c0 + n].iter_mut().zip(bc_coeffs(m, s)) {
                    *dst += src;
                }
            }
            let pc = layout.p_col();
            row[pc..pc + np].copy_from_slice(&bc.p[m * np..(m + 1) * np]);
        };
        // The first small pivot so far, against the threshold known so far (for a structural
        // failure, when the factorization cannot go on).
        let early = |pivots: &[f64], amax: f64, fallback: usize| {
            let t = tiny.unwrap_or(PIVOT_RTOL * amax);
            SingularMatrix { column: first_small_pivot(pivots, t).unwrap_or(fallback) }
        };
        let mut r = 0;
        for k in 0..mm {
            for &m in &bc_order[bc_enter[k]..bc_enter[k + 1]] {
                let b = pool.alloc();
                write_bc(&mut pool.data()[b * stride..(b + 1) * stride], m, k);
                set_row_max(row_max, b, bc_row_max[m]);
                cand.push(b);
            }
            while k >= region_start[r + 1] {
                r += 1;
            }
            // Block row of interval (k, k+1) if inside region r.
            if k + 1 < region_start[r + 1] {
                let first = cand.len();
                for _ in 0..n {
                    let b = pool.alloc();
                    pool.data()[b * stride + 2 * n..(b + 1) * stride].fill(0.0);
                    cand.push(b);
                }
                let mut rows =
                    IntervalRows { data: pool.data(), idx: &cand[first..], stride, n, p_col: layout.p_col(), n_p: np };
                amax = amax.max(src.fill(k - r, k, r, &mut rows)?);
                // Column and row magnitudes of the block just formed (branch-free maxima, as
                // in `max_abs`, so that the loops vectorize).
                let data = pool.data();
                let p_col = layout.p_col();
                let cm = &mut col_max[k * n..(k + 2) * n];
                for &b in &cand[first..] {
                    let row = &data[b * stride..b * stride + 2 * n];
                    for (c, v) in cm.iter_mut().zip(row) {
                        let a = v.abs();
                        *c = if a > *c { a } else { *c };
                    }
                    let rm = max_abs(row).max(max_abs(&data[b * stride + p_col..b * stride + p_col + np]));
                    set_row_max(row_max, b, rm);
                }
            }
            if cand.len() < n {
                return Ok(Err(early(pivots, amax, k * n + cand.len())));
            }
            let live = layout.first_live_slot(k);
            let out = (&mut *ipivs, &mut *panels, &mut *uppers, &mut *pivots, &mut *slot_list);
            match eliminate(layout, pool.data(), cand, live, tiny, out) {
                Ok(step) => steps.push(step),
                Err(j) => return Ok(Err(SingularMatrix { column: k * n + j })),
            }
            // `cand[j]` is now the pivot row of column `k n + j`.
            for j in 0..n {
                col_max[k * n + j] = col_max[k * n + j].min(row_max[cand[j]]);
            }
            // The pivot rows are stored: free them; the leftover rows move on to step k + 1.
            for &b in &cand[..n] {
                pool.release(b);
            }
            cand.drain(..n);
            shift_slots_into(layout, pool.data(), cand, k);
        }
        for &m in &bc_order[bc_enter[mm]..bc_enter[mm + 1]] {
            let b = pool.alloc();
            write_bc(&mut pool.data()[b * stride..(b + 1) * stride], m, mm);
            cand.push(b);
        }
        let small = match tiny {
            Some(t) => first_small_pivot(pivots, t),
            None => pivots.iter().zip(col_max.iter()).position(|(&v, &m)| v.is_nan() || v <= PIVOT_RTOL * m),
        };
        if let Some(column) = small {
            return Ok(Err(SingularMatrix { column }));
        }
        let tiny = tiny.unwrap_or(PIVOT_RTOL * amax);
        // Final block: the p columns of the n_p remaining rows.
        if cand.len() != np {
            return Ok(Err(SingularMatrix { column: mm * n }));
        }
        let pc = layout.p_col();
        let mut pblock = std::mem::take(&mut self.last_lu);
        pblock.clear();
        let data = pool.data();
        for &b in cand.iter() {
            pblock.extend_from_slice(&data[b * stride + pc..b * stride + pc + np]);
        }
        let last = factor_dense(&mut pblock, np, tiny);
        self.last_lu = pblock;
        match last {
            Ok(ipiv) => {
                self.last_ipiv = ipiv;
                Ok(Ok(()))
            }
            Err(j) => Ok(Err(SingularMatrix { column: mm * n + j })),
        }
    }

    /// Solves `J x = rhs` in place. `rhs` is in the global row order (collocation rows
    /// interval by interval, then bc rows); on return it holds `x` in the global unknown
    /// order (node values, then `p`).
    pub fn solve_in_place(&self, rhs: &mut [f64]) {
        let lay = &self.layout;
        let (n, np) = (lay.n, lay.n_p);
        let rr = self.region_start.len() - 1;
        let mm = self.region_start[rr];
        let n_int = mm - rr;
        let bc0 = n_int * n;
        // Forward: replay the row operations on the right-hand side. `act` holds the active
        // rows from `lo` on; the eliminated pivot values go to `z`.
        let mut act: Vec<f64> = Vec::with_capacity(self.bc_order.len() + 2 * n);
        let mut z = vec![0.0; mm * n];
        let mut r = 0;
        // The active rows are act[lo..]; eliminated entries are dropped by moving `lo`, and
        // the dead prefix is removed now and then (amortized O(1) per entry).
        let mut lo = 0;
        for (k, st) in self.steps.iter().enumerate() {
            if lo > 64 {
                act.drain(..lo);
                lo = 0;
            }
            for &m in &self.bc_order[self.bc_enter[k]..self.bc_enter[k + 1]] {
                act.push(rhs[bc0 + m]);
            }
            while k >= self.region_start[r + 1] {
                r += 1;
            }
            if k + 1 < self.region_start[r + 1] {
                let i = k - r;
                act.extend_from_slice(&rhs[i * n..(i + 1) * n]);
            }
            let ipiv = &self.ipivs[st.ipiv..st.ipiv + n];
            forward(ipiv, &self.panels[st.panel..st.panel + st.m * n], n, &mut act[lo..]);
            z[k * n..(k + 1) * n].copy_from_slice(&act[lo..lo + n]);
            lo += n;
        }
        act.drain(..lo);
        for &m in &self.bc_order[self.bc_enter[mm]..self.bc_enter[mm + 1]] {
            act.push(rhs[bc0 + m]);
        }
        forward(&self.last_ipiv, &self.last_lu, np, &mut act);
        // Backward.
        let x = rhs;
        let pstart = mm * n;
        backward_dense(&self.last_lu, np, &mut act);
        x[pstart..pstart + np].copy_from_slice(&act[..np]);
        let mut v = vec![0.0; n];
        for k in (0..mm).rev() {
            let st = &self.steps[k];
            v.copy_from_slice(&z[k * n..(k + 1) * n]);
            let upper = &self.uppers[st.upper..st.upper + n * st.w];
            // Subtract U_trailing * [x_{k+1} | live slot nodes | p].
            for (row, vr) in v.iter_mut().enumerate() {
                let u = &upper[row * st.w..(row + 1) * st.w];
                let mut s = 0.0;
                if k + 1 < mm {
                    s += dot(&u[..n], &x[(k + 1) * n..(k + 2) * n]);
                }
                if st.has_tail {
                    let mut c = n;
                    for &slot in &self.slot_list[st.slots.0..st.slots.1] {
                        let node = lay.slot_node[slot];
                        s += dot(&u[c..c + n], &x[node * n..(node + 1) * n]);
                        c += n;
                    }
                    s += dot(&u[c..c + np], &x[pstart..pstart + np]);
                }
                *vr -= s;
            }
            // Solve U_kk x_k = v (upper triangle of the panel's first n rows).
            let panel = &self.panels[st.panel..st.panel + n * n];
            for row in (0..n).rev() {
                let prow = &panel[row * n..(row + 1) * n];
                let s = dot(&prow[row + 1..], &v[row + 1..]);
                v[row] = (v[row] - s) / prow[row];
            }
            x[k * n..(k + 1) * n].copy_from_slice(&v);
        }
    }
}

/// Moves coefficients between columns when the step advances from `k` to `k + 1`, in the
/// leftover rows `rows` (pool indices): the old `next` block becomes `cur`, and the slot of
/// node `k + 2`, if any, becomes the new `next` (its columns are zeroed).
fn shift_slots_into(lay: &Layout, data: &mut [f64], rows: &[usize], k: usize) {
    let (n, stride) = (lay.n, lay.stride());
    // At most two slots (the end of one region, the start of the next) hold node k + 2.
    let mut incoming = [usize::MAX; 2];
    let mut n_in = 0;
    for (s, &node) in lay.slot_node.iter().enumerate() {
        if node == k + 2 && n_in < 2 {
            incoming[n_in] = s;
            n_in += 1;
        }
    }
    for &b in rows {
        let row = &mut data[b * stride..(b + 1) * stride];
        row.copy_within(n..2 * n, 0);
        row[n..2 * n].fill(0.0);
        for &s in &incoming[..n_in] {
            let c0 = lay.slot_col(s);
            for j in 0..n {
                row[n + j] += row[c0 + j];
                row[c0 + j] = 0.0;
            }
        }
    }
}

/// Output buffers of [`eliminate`]: interchanges, panels, trailing rows, pivot magnitudes,
/// stored slots.
type StepBuffers<'a> =
    (&'a mut Vec<usize>, &'a mut Vec<f64>, &'a mut Vec<f64>, &'a mut Vec<f64>, &'a mut Vec<usize>);

/// Partial LU with row pivoting of the first `n` columns of the candidate rows `cand` (pool
/// indices into `data`, in candidate order; interchanges swap the indices), updating the
/// live trailing columns `[next | live slots | p]` (`next` only when the pivot row has a
/// nonzero there, the slots and `p` likewise). Appends the factors to the buffers and
/// returns the step record; with `tiny = Some(t)` a pivot `<= t` (or NaN) returns its local
/// column, with `None` every pivot magnitude is appended to the pivot buffer instead.
///
/// The multipliers go straight to the step's panel (swapped along with the rows, LAPACK
/// `getf2` storage), so the eliminated columns of a working row are dead at once; the row
/// updates therefore start at the aligned column at or before `j + 1` and run in whole
/// vectors (the dead and the pad columns they also touch are never read again; pad and dead
/// slot columns stay zero, as the pivot row is zero there). Dispatches at run time to an
/// AVX2+FMA build.
fn eliminate(
    lay: &Layout,
    data: &mut [f64],
    cand: &mut [usize],
    live: usize,
    tiny: Option<f64>,
    out: StepBuffers<'_>,
) -> Result<Step, usize> {
    #[cfg(target_arch = "x86_64")]
    {
        if have_fma() {
            // SAFETY: the features enabled on `eliminate_avx2` were detected at run time.
            return unsafe { eliminate_avx2(lay, data, cand, live, tiny, out) };
        }
    }
    eliminate_impl::<false>(lay, data, cand, live, tiny, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn eliminate_avx2(
    lay: &Layout,
    data: &mut [f64],
    cand: &mut [usize],
    live: usize,
    tiny: Option<f64>,
    out: StepBuffers<'_>,
) -> Result<Step, usize> {
    eliminate_impl::<true>(lay, data, cand, live, tiny, out)
}

/// Rows `a != b` of `data` (`stride` doubles each): `(row a mutable, row b)`.
#[inline(always)]
fn row_pair(data: &mut [f64], a: usize, b: usize, stride: usize) -> (&mut [f64], &[f64]) {
    if a < b {
        let (lo, hi) = data.split_at_mut(b * stride);
        (&mut lo[a * stride..(a + 1) * stride], &hi[..stride])
    } else {
        let (lo, hi) = data.split_at_mut(a * stride);
        (&mut hi[..stride], &lo[b * stride..(b + 1) * stride])
    }
}

#[inline(always)]
fn eliminate_impl<const FMA: bool>(
    lay: &Layout,
    data: &mut [f64],
    cand: &mut [usize],
    live: usize,
    tiny: Option<f64>,
    out: StepBuffers<'_>,
) -> Result<Step, usize> {
    let (ipivs, panels, uppers, pivots, slot_list) = out;
    let (n, stride, m) = (lay.n, lay.stride(), cand.len());
    let t0 = lay.tail_start();
    let tail0 = lay.slot_col(live); // live slots and p are contiguous from here
    let tail_lo = tail0 / LANES * LANES;
    let end = lay.end();
    let cur_hi = round_up(n);
    let ipiv0 = ipivs.len();
    let panel = panels.len();
    panels.resize(panel + m * n, 0.0);
    let pan = &mut panels[panel..];
    let mut any_tail = false;
    for j in 0..n {
        // Pivot search in column j.
        let mut piv = j;
        let mut best = data[cand[j] * stride + j].abs();
        for i in j + 1..m {
            let v = data[cand[i] * stride + j].abs();
            if v > best {
                best = v;
                piv = i;
            }
        }
        match tiny {
            Some(t) if best.is_nan() || best <= t => {
                ipivs.truncate(ipiv0);
                panels.truncate(panel);
                return Err(j);
            }
            Some(_) => {}
            None => pivots.push(best),
        }
        ipivs.push(piv);
        if piv != j {
            cand.swap(j, piv);
            for c in 0..j {
                pan.swap(j * n + c, piv * n + c);
            }
        }
        let pb = cand[j];
        let prow = &data[pb * stride..(pb + 1) * stride];
        pan[j * n + j..(j + 1) * n].copy_from_slice(&prow[j..n]);
        // Multipliers by the reciprocal pivot, as LAPACK's getf2 (one division per column).
        let inv_d = 1.0 / prow[j];
        let next_nz = prow[n..2 * n].iter().any(|&v| v != 0.0);
        let tail_nz = prow[tail0..end].iter().any(|&v| v != 0.0);
        any_tail |= tail_nz;
        let lo = (j + 1) / LANES * LANES;
        let hi = if next_nz { t0 } else { cur_hi };
        for i in j + 1..m {
            let rb = cand[i];
            let v = data[rb * stride + j];
            if v == 0.0 {
                pan[i * n + j] = v;
                continue;
            }
            let l = v * inv_d;
            pan[i * n + j] = l;
            let (row, prow) = row_pair(data, rb, pb, stride);
            axpy_lanes::<FMA>(&mut row[lo..hi], &prow[lo..hi], -l);
            if tail_nz {
                axpy_lanes::<FMA>(&mut row[tail_lo..], &prow[tail_lo..], -l);
            }
        }
    }
    // Pivot rows after row j's elimination never change, so `any_tail` covers them all. Of
    // the live slots only those in which a pivot row is nonzero are stored (a slot of a
    // region end whose conditions have not entered yet is zero in every pivot row: its
    // products in the back substitution would all be zero).
    let upper = uppers.len();
    let first_slot = slot_list.len();
    if any_tail {
        for s in live..lay.slot_node.len() {
            let c0 = lay.slot_col(s);
            if cand[..n].iter().any(|&b| data[b * stride + c0..b * stride + c0 + n].iter().any(|&v| v != 0.0)) {
                slot_list.push(s);
            }
        }
    }
    let stored = &slot_list[first_slot..];
    let w = if any_tail { n + stored.len() * n + lay.n_p } else { n };
    let pc = lay.p_col();
    for &b in &cand[..n] {
        let row = &data[b * stride..(b + 1) * stride];
        uppers.extend_from_slice(&row[n..2 * n]);
        if any_tail {
            for &s in stored {
                let c0 = lay.slot_col(s);
                uppers.extend_from_slice(&row[c0..c0 + n]);
            }
            uppers.extend_from_slice(&row[pc..end]);
        }
    }
    Ok(Step { m, ipiv: ipiv0, panel, upper, w, slots: (first_slot, slot_list.len()), has_tail: any_tail })
}
/// Dense LU with partial pivoting of an `np x np` row-major block, in place; returns the
/// interchanges or the column of a zero pivot.
fn factor_dense(a: &mut [f64], np: usize, tiny: f64) -> Result<Vec<usize>, usize> {
    let mut ipiv = Vec::with_capacity(np);
    for j in 0..np {
        let mut piv = j;
        for i in j + 1..np {
            if a[i * np + j].abs() > a[piv * np + j].abs() {
                piv = i;
            }
        }
        let pv = a[piv * np + j].abs();
        if pv.is_nan() || pv <= tiny {
            return Err(j);
        }
        ipiv.push(piv);
        if piv != j {
            for c in 0..np {
                a.swap(j * np + c, piv * np + c);
            }
        }
        for i in j + 1..np {
            let l = a[i * np + j] / a[j * np + j];
            a[i * np + j] = l;
            for c in j + 1..np {
                a[i * np + c] -= l * a[j * np + c];
            }
        }
    }
    Ok(ipiv)
}

/// Applies the interchanges `ipiv` and the unit lower multipliers of `panel` (`m x nc`,
/// `m = act.len()`) to the active right-hand side: `act <- L^-1 P act`, row by row
/// (`act_i -= sum_{j < min(i, nc)} l_ij act_j`, contiguous in the row-major panel).
fn forward(ipiv: &[usize], panel: &[f64], nc: usize, act: &mut [f64]) {
    // P b first (the multipliers are stored in final row positions, as LAPACK does), then L.
    for (j, &p) in ipiv.iter().enumerate() {
        act.swap(j, p);
    }
    for i in 1..act.len() {
        let c = i.min(nc);
        let s = dot(&panel[i * nc..i * nc + c], &act[..c]);
        act[i] -= s;
    }
}

/// Back substitution with the `nc x nc` upper triangle of a dense LU.
fn backward_dense(lu: &[f64], nc: usize, v: &mut [f64]) {
    for row in (0..nc).rev() {
        let s = dot(&lu[row * nc + row + 1..(row + 1) * nc], &v[row + 1..nc]);
        v[row] = (v[row] - s) / lu[row * nc + row];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [-1, 1) (splitmix64).
    pub(crate) fn rng(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn random(n: usize, np: usize, region_start: &[usize], seed: u64) -> AbdMatrix {
        let mut s = seed;
        let mut m = AbdMatrix::zeros(n, np, region_start);
        for v in [&mut m.a, &mut m.b, &mut m.c, &mut m.bc_ya, &mut m.bc_yb, &mut m.bc_p] {
            for x in v.iter_mut() {
                *x = rng(&mut s);
            }
        }
        // B_i close to the identity, as in collocation (well conditioned).
        for i in 0..m.n_intervals() {
            for j in 0..n {
                m.b[i * n * n + j * n + j] += 3.0;
                m.a[i * n * n + j * n + j] -= 3.0;
            }
        }
        m
    }

    fn dense_solve(a: &[f64], b: &[f64]) -> Vec<f64> {
        let d = b.len();
        let mut a = a.to_vec();
        let mut x = b.to_vec();
        for j in 0..d {
            let piv = (j..d).max_by(|&p, &q| a[p * d + j].abs().total_cmp(&a[q * d + j].abs())).unwrap();
            for c in 0..d {
                a.swap(j * d + c, piv * d + c);
            }
            x.swap(j, piv);
            for i in j + 1..d {
                let l = a[i * d + j] / a[j * d + j];
                for c in j..d {
                    a[i * d + c] -= l * a[j * d + c];
                }
                x[i] -= l * x[j];
            }
        }
        for j in (0..d).rev() {
            let s: f64 = (j + 1..d).map(|c| a[j * d + c] * x[c]).sum();
            x[j] = (x[j] - s) / a[j * d + j];
        }
        x
    }

    /// Factors `m`, solves a pseudo-random right-hand side `b` (from `seed`) and checks the
    /// solution `x` against dense LU to `rtol` (relative, plus 1); returns the factors, `b`, `x`.
    fn solve_against_dense(m: &AbdMatrix, seed: u64, rtol: f64) -> (AbdFactor, Vec<f64>, Vec<f64>) {
        let mut s = seed + 100;
        let b: Vec<f64> = (0..m.dim()).map(|_| rng(&mut s)).collect();
        let xd = dense_solve(&m.to_dense(), &b);
        let f = AbdFactor::new(m).expect("nonsingular");
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        for (j, (v, e)) in x.iter().zip(&xd).enumerate() {
            assert!((v - e).abs() < rtol * (1.0 + e.abs()), "n={} np={} j={j}: {v} vs {e}", m.n, m.n_p);
        }
        (f, b, x)
    }

    #[test]
    fn abd_matches_dense_lu_two_point_and_multipoint() {
        for (n, np, rs, seed) in [
            (1, 0, vec![0, 5], 1u64),
            (2, 1, vec![0, 6], 2),
            (3, 2, vec![0, 2], 3),
            (2, 0, vec![0, 3, 7], 4),
            (3, 1, vec![0, 2, 4, 9], 5),
            // Wider blocks, as in the n = 20 benchmark systems (vector loops with and without
            // a scalar tail).
            (8, 0, vec![0, 6], 6),
            (10, 2, vec![0, 5], 8),
            (20, 0, vec![0, 9], 9),
            (9, 1, vec![0, 3, 8], 10),
        ] {
            let m = random(n, np, &rs, seed);
            let (_, b, x) = solve_against_dense(&m, seed, 1e-10);
            let d = m.dim();
            // And the residual.
            let r = m.mul_vec(&x);
            for j in 0..d {
                assert!((r[j] - b[j]).abs() < 1e-11, "residual {j}");
            }
        }
    }

    /// Separated conditions (each bc row touches one region end only) with parameters: the
    /// slots of the region ends that no entered row touches are zero in the pivot rows and
    /// are not stored (`Step::slots`); the solve must still match dense LU, and the stored
    /// trailing parts must be narrower than `[next | all live slots | p]`.
    #[test]
    fn abd_with_separated_conditions_skips_zero_slots() {
        for (n, np, rs, seed) in [(3, 1, vec![0, 7], 21u64), (4, 2, vec![0, 4, 9], 22), (8, 1, vec![0, 12], 23)] {
            let mut m = random(n, np, &rs, seed);
            let rr = rs.len() - 1;
            // Bc row q touches region end `q mod 2R` only (slot order: ya of region 0, yb of
            // region 0, ya of region 1, ...).
            for q in 0..m.n_bc() {
                let end = q % (2 * rr);
                for r in 0..rr {
                    for j in 0..n {
                        if end != 2 * r {
                            m.bc_ya[q * rr * n + r * n + j] = 0.0;
                        }
                        if end != 2 * r + 1 {
                            m.bc_yb[q * rr * n + r * n + j] = 0.0;
                        }
                    }
                }
            }
            let (f, _, _) = solve_against_dense(&m, seed, 1e-9);
            // Width with every live slot of step k stored.
            let full = |k: usize| n + (f.layout.slot_node.len() - f.layout.first_live_slot(k)) * n + np;
            let skipped = f.steps.iter().enumerate().filter(|(k, st)| st.has_tail && st.w < full(*k)).count();
            assert!(skipped > 0, "no step skipped a zero slot");
        }
    }

    /// One interval's rows scaled by 1e15 (a row scaling: the matrix stays as regular as it
    /// was): against the largest entry of the whole matrix (the stored path) the pivots of
    /// the other columns look like zeros; against their own columns (the fused path) they
    /// do not, and the solve matches dense LU of the scaled system.
    #[test]
    fn fused_pivot_test_is_relative_to_the_column() {
        let (n, rs) = (2, vec![0, 6]);
        let mut m = random(n, 0, &rs, 31);
        let big = 1e15;
        let nn = n * n;
        for v in [&mut m.a[..nn], &mut m.b[..nn]] {
            v.iter_mut().for_each(|x| *x *= big);
        }
        assert!(AbdFactor::new(&m).is_err(), "global threshold");
        let mut f = AbdFactor::empty();
        let bc = BcBlocks { ya: &m.bc_ya, yb: &m.bc_yb, p: &m.bc_p };
        let r = f.factor_with(n, 0, &rs, bc, None, &mut StoredBlocks(&m));
        assert!(matches!(r, Ok(Ok(()))), "column threshold: {r:?}");
        let mut s = 77;
        let b: Vec<f64> = (0..m.dim()).map(|_| rng(&mut s)).collect();
        let xd = dense_solve(&m.to_dense(), &b);
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        for (v, e) in x.iter().zip(&xd) {
            assert!((v - e).abs() < 1e-9 * (1.0 + e.abs()), "{v} vs {e}");
        }
        // A zero column is still singular in the fused path.
        let mut z = random(n, 0, &rs, 31);
        for i in 0..z.n_intervals() {
            z.a[i * nn] = 0.0;
            z.a[i * nn + n] = 0.0;
            z.b[i * nn] = 0.0;
            z.b[i * nn + n] = 0.0;
        }
        z.bc_ya.iter_mut().step_by(n).for_each(|x| *x = 0.0);
        z.bc_yb.iter_mut().step_by(n).for_each(|x| *x = 0.0);
        let bc = BcBlocks { ya: &z.bc_ya, yb: &z.bc_yb, p: &z.bc_p };
        let r = f.factor_with(n, 0, &rs, bc, None, &mut StoredBlocks(&z));
        assert!(matches!(r, Ok(Err(_))), "zero column: {r:?}");
    }

    #[test]
    fn abd_detects_singular_matrix() {
        let mut m = random(2, 0, &[0, 4], 7);
        // Zero bc rows: rank deficient.
        m.bc_ya.fill(0.0);
        m.bc_yb.fill(0.0);
        assert!(AbdFactor::new(&m).is_err());
    }
}
