//! The mesh, residual control of the continuous extension, refinement and coarsening.

use super::collocation::{Collocation, Counters, NonFiniteAt};
use super::solution::hermite_weights;
use super::{BvpProblem, BvpSettings, EvalSource};

/// Node times split into regions. `region_start[r]` is the first node of region `r`,
/// `region_start[R] = M`; interface times appear twice (last node of region `r`, first node
/// of region `r + 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Node times `t_0 <= ... <= t_{M-1}` (equal only at an interface).
    pub t: Vec<f64>,
    /// `region_start[r]` is the first node of region `r` (`R + 1` entries).
    pub region_start: Vec<usize>,
}

impl Mesh {
    /// Number of nodes `M`.
    #[must_use]
    pub fn n_nodes(&self) -> usize {
        self.t.len()
    }
    /// Number of regions `R`.
    #[must_use]
    pub fn n_regions(&self) -> usize {
        self.region_start.len() - 1
    }
    /// Number of intervals `M - R`.
    #[must_use]
    pub fn n_intervals(&self) -> usize {
        self.n_nodes() - self.n_regions()
    }
    /// The intervals as `(interval index i, left node k, region r)` with `i = k - r`.
    pub fn intervals(&self) -> Intervals<'_> {
        Intervals::new(&self.region_start)
    }
    /// [`BvpSettings::jump_floor`] on this mesh's span `[t_0, t_{M-1}]`.
    #[must_use]
    pub fn jump_floor(&self, settings: &BvpSettings) -> f64 {
        settings.jump_floor(self.t[0], self.t[self.n_nodes() - 1])
    }
    /// Interval widths `h_i`.
    #[must_use]
    pub fn widths(&self) -> Vec<f64> {
        self.intervals().map(|(_, k, _)| self.t[k + 1] - self.t[k]).collect()
    }
}

/// Iterator of [`Mesh::intervals`]: a plain cursor over the regions (a `flat_map` over
/// ranges did not compile to a simple loop in the hot loops that use it).
#[derive(Debug, Clone)]
pub struct Intervals<'a> {
    region_start: &'a [usize],
    /// Current region `r`, next left node `k`, and the region's last node `end`.
    r: usize,
    k: usize,
    end: usize,
}

impl<'a> Intervals<'a> {
    fn new(region_start: &'a [usize]) -> Self {
        let end = region_start.get(1).map_or(0, |e| e.saturating_sub(1));
        Intervals { region_start, r: 0, k: region_start.first().copied().unwrap_or(0), end }
    }
}

impl Iterator for Intervals<'_> {
    type Item = (usize, usize, usize);
    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if self.k < self.end {
                let item = (self.k - self.r, self.k, self.r);
                self.k += 1;
                return Some(item);
            }
            self.r += 1;
            if self.r + 1 >= self.region_start.len() {
                return None;
            }
            self.k = self.region_start[self.r];
            self.end = self.region_start[self.r + 1].saturating_sub(1);
        }
    }
}

/// Interior points of 5-point Gauss-Lobatto quadrature on `[0, 1]`: `1/2 -+ sqrt(3/7)/2`
/// (and the midpoint), with weights `49/180`, `49/180`, `16/45` (the end points, weight
/// `1/20` each, carry a zero residual: `S'(t_k) = F(t_k, y_k)` by construction).
/// Kierzenka and Shampine 2001 sec. 3; scipy's `solve_bvp` uses the same rule.
const LOBATTO_OFFSET: f64 = 0.327_326_835_353_988_9; // sqrt(3/7)/2
const LOBATTO_W_SIDE: f64 = 49.0 / 180.0;
const LOBATTO_W_MID: f64 = 16.0 / 45.0;

/// Relative rms residual of the cubic extension `S` on every interval:
///
/// ```text
///   rho_i = sqrt( sum_q w_q |(S'(t_q) - F(t_q, S(t_q))) / (1 + |F(t_q, S(t_q))|)|_2^2 )
/// ```
///
/// with the Lobatto points `t_q` and weights above (normalized to sum 1 over the interval,
/// so `rho_i` is an rms over time; `|.|_2` over components, division componentwise).
pub fn rms_residuals(
    problem: &dyn BvpProblem,
    mesh: &Mesh,
    x: &[f64],
    col: &Collocation,
    cnt: &mut Counters,
) -> Result<Vec<f64>, NonFiniteAt> {
    let n = problem.n_states();
    let mm = mesh.n_nodes();
    let p = &x[mm * n..];
    let mut out = Vec::with_capacity(mesh.n_intervals());
    let mut s = vec![0.0; n];
    let mut ds = vec![0.0; n];
    let mut fq = vec![0.0; n];
    for (i, k, r) in mesh.intervals() {
        let h = mesh.t[k + 1] - mesh.t[k];
        let (y0, y1) = (&x[k * n..(k + 1) * n], &x[(k + 1) * n..(k + 2) * n]);
        let (f0, f1) = (&col.f[k * n..(k + 1) * n], &col.f[(k + 1) * n..(k + 2) * n]);
        let mut acc = 0.0;
        // Midpoint: S = y_m, F = f_m already known.
        {
            let w = hermite_weights(0.5, h, true);
            let fm = &col.f_mid[i * n..(i + 1) * n];
            let mut e = 0.0;
            for j in 0..n {
                let d = w[0] * y0[j] + w[1] * f0[j] + w[2] * y1[j] + w[3] * f1[j];
                let rel = (d - fm[j]) / (1.0 + fm[j].abs());
                e += rel * rel;
            }
            acc += LOBATTO_W_MID * e;
        }
        for sq in [0.5 - LOBATTO_OFFSET, 0.5 + LOBATTO_OFFSET] {
            let w = hermite_weights(sq, h, false);
            let wd = hermite_weights(sq, h, true);
            for j in 0..n {
                s[j] = w[0] * y0[j] + w[1] * f0[j] + w[2] * y1[j] + w[3] * f1[j];
                ds[j] = wd[0] * y0[j] + wd[1] * f0[j] + wd[2] * y1[j] + wd[3] * f1[j];
            }
            let tq = mesh.t[k] + sq * h;
            problem.rhs(tq, r, &s, p, &mut fq);
            cnt.rhs += 1;
            if let Some(c) = fq.iter().position(|v| !v.is_finite()) {
                return Err(NonFiniteAt { t: tq, component: c, source: EvalSource::Rhs });
            }
            let mut e = 0.0;
            for j in 0..n {
                let rel = (ds[j] - fq[j]) / (1.0 + fq[j].abs());
                e += rel * rel;
            }
            acc += LOBATTO_W_SIDE * e;
        }
        out.push(acc.sqrt());
    }
    Ok(out)
}

/// The residuals `rho` as the mesh decisions (stop, refine, coarsen) see them, and the
/// jumps. An interval counts as meeting `tol` (its entry becomes `min(rho_i, tol)`) when
/// - its residual is below its round-off level: `S'` at the Lobatto points combines the end
///   values with weights of size `1.5 / h_i`, so it carries an error of about
///   `ROUNDOFF_FLOOR eps (|y_i,j| + |y_i+1,j|) / h_i` whatever the solution; relative to
///   `1 + |f_m,ij|`, the largest over `j` is the level below which refinement cannot reduce
///   `rho_i` (reached on intervals of about `1e-9` where `|y|` is O(1)), plus
///   `ROUNDOFF_FLOOR eps s_ij` with `s` the rounding scale of `F` (`rounding`, see
///   [`super::newton::converged`]; empty: 0); or
/// - it is no wider than `settings.jump_floor(a, b)` (see [`BvpSettings::jump_width`]);
///   if its residual (above the round-off level) exceeds `tol` there, its midpoint is a
///   jump of the right-hand side, returned in the second vector.
#[must_use]
pub fn resolved_residuals(
    mesh: &Mesh,
    n: usize,
    x: &[f64],
    col: &Collocation,
    rho: &[f64],
    settings: &BvpSettings,
    rounding: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let (tol, floor) = (settings.tol, mesh.jump_floor(settings));
    let ulp = super::newton::ROUNDOFF_FLOOR * f64::EPSILON;
    let rounding = if rounding.len() == mesh.n_nodes() * n { rounding } else { &[] };
    let mut out = rho.to_vec();
    let mut jumps = Vec::new();
    for (i, k, _) in mesh.intervals() {
        let h = mesh.t[k + 1] - mesh.t[k];
        let level = (0..n).fold(0.0_f64, |m, j| {
            let size = x[k * n + j].abs() + x[(k + 1) * n + j].abs();
            let gain = rounding.get(k * n + j).map_or(0.0, |&a| a.max(rounding[(k + 1) * n + j]));
            m.max(ulp * (size / h + gain) / (1.0 + col.f_mid[i * n + j].abs()))
        });
        if out[i] > level && out[i] > tol && h <= floor {
            jumps.push(0.5 * (mesh.t[k] + mesh.t[k + 1]));
        }
        if out[i] <= level || h <= floor {
            out[i] = out[i].min(tol);
        }
    }
    (out, jumps)
}

/// An interval whose residual exceeds `tol` gets one node in its middle if the residual is
/// below `TWO_NODE_FACTOR * tol`, else two nodes at its thirds (Kierzenka and Shampine
/// 2001; scipy's `solve_bvp` documents the same rule with factor 100).
pub const TWO_NODE_FACTOR: f64 = 100.0;

/// Where a node of a refined mesh comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeOrigin {
    /// Node `k` of the old mesh.
    Old(usize),
    /// The midpoint `t_k + h/2` of old interval `i` (a single inserted node), where the
    /// collocation already evaluated the model.
    Mid(usize),
    /// Any other inserted node.
    New,
}

/// The new mesh and what changed.
#[derive(Debug, Clone, PartialEq)]
pub struct Refinement {
    /// The new mesh.
    pub mesh: Mesh,
    /// Old intervals that received one node (the midpoint).
    pub refined_once: usize,
    /// Old intervals that received two nodes (at their thirds).
    pub refined_twice: usize,
    /// Old nodes removed by coarsening.
    pub removed: usize,
    /// Origin of every new node (`mesh.t.len()` entries).
    pub origin: Vec<NodeOrigin>,
}

/// Builds the next mesh from the residuals `rho` (one per interval):
/// - `rho_i > tol`: insert 1 node (`rho_i < TWO_NODE_FACTOR tol`) or 2 nodes;
/// - if `settings.coarsen`: an interior node of a region whose two neighbouring intervals
///   both have `rho < coarsen_fraction * tol` (and neither is refined) is removed; removed
///   nodes never neighbour each other, so a merged interval is at most two old ones.
///
/// `rho` as [`resolved_residuals`] gives it (narrow and round-off intervals at most `tol`,
/// so they are never refined). Region ends (and so interfaces) are kept.
#[must_use]
pub fn refine(mesh: &Mesh, rho: &[f64], settings: &BvpSettings) -> Refinement {
    let tol = settings.tol;
    let low = settings.coarsen_fraction * tol;
    let mut t = Vec::with_capacity(mesh.n_nodes() * 2);
    let mut origin = Vec::with_capacity(mesh.n_nodes() * 2);
    let mut region_start = Vec::with_capacity(mesh.region_start.len());
    let (mut once, mut twice, mut removed) = (0, 0, 0);
    for r in 0..mesh.n_regions() {
        region_start.push(t.len());
        let (s, e) = (mesh.region_start[r], mesh.region_start[r + 1] - 1);
        let mut skip_next_node = false;
        for k in s..e {
            let i = k - r;
            // Node k (left end of interval i) unless removed.
            if !skip_next_node {
                t.push(mesh.t[k]);
                origin.push(NodeOrigin::Old(k));
            }
            skip_next_node = false;
            let h = mesh.t[k + 1] - mesh.t[k];
            if rho[i] > tol {
                if rho[i] < TWO_NODE_FACTOR * tol {
                    // The same expression as the collocation midpoint (collocation.rs).
                    t.push(mesh.t[k] + 0.5 * h);
                    origin.push(NodeOrigin::Mid(i));
                    once += 1;
                } else {
                    t.push(mesh.t[k] + h / 3.0);
                    t.push(mesh.t[k] + 2.0 * h / 3.0);
                    origin.extend([NodeOrigin::New; 2]);
                    twice += 1;
                }
            } else if settings.coarsen
                && k + 1 < e
                && rho[i] < low
                && rho[i + 1] < low
                && removed_allowed(&t, mesh.t[k])
            {
                // Remove node k + 1: intervals i and i + 1 merge.
                skip_next_node = true;
                removed += 1;
            }
        }
        t.push(mesh.t[e]);
        origin.push(NodeOrigin::Old(e));
    }
    region_start.push(t.len());
    Refinement { mesh: Mesh { t, region_start }, refined_once: once, refined_twice: twice, removed, origin }
}

/// A node may be removed after `t_k` only if `t_k` itself is still in the new mesh (so no
/// two consecutive nodes disappear).
fn removed_allowed(new_t: &[f64], tk: f64) -> bool {
    new_t.last() == Some(&tk)
}

/// Model values on a new mesh that are already known from the old one (see
/// [`carry_over`]): `F` at the nodes (`f`, node-major, where `node_known`) and `f_m` of the
/// intervals (`f_mid`, where `mid_known`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct KnownValues {
    /// `F` at the new nodes, node-major (`M n`); meaningful where `node_known`.
    pub f: Vec<f64>,
    /// Per new node: `f` holds its carried-over `F`.
    pub node_known: Vec<bool>,
    /// `f_m` of the new intervals (`(M - R) n`); meaningful where `mid_known`.
    pub f_mid: Vec<f64>,
    /// Per new interval: `f_mid` holds its carried-over `f_m`.
    pub mid_known: Vec<bool>,
}

/// [`interpolate`] onto the refined mesh, plus the model values it makes reusable: at an
/// old node the value is the old node value (bit for bit) and `F` is the old `f_k`; at a
/// midpoint-inserted node the value is set to the collocation midpoint `y_m` (the cubic's
/// value there, up to rounding) so that `F` is the old `f_m`; an interval of the new mesh
/// that is an unchanged old interval keeps its `f_m` (same ends, same values). `col` holds
/// the model at `x` on `old`.
#[must_use]
pub fn carry_over(old: &Mesh, n: usize, x: &[f64], col: &Collocation, refined: &Refinement) -> (Vec<f64>, KnownValues) {
    let new = &refined.mesh;
    let mut xn = interpolate(old, n, x, &col.f, new);
    let mm = new.n_nodes();
    let mut known = KnownValues {
        f: vec![0.0; mm * n],
        node_known: vec![false; mm],
        f_mid: vec![0.0; new.n_intervals() * n],
        mid_known: vec![false; new.n_intervals()],
    };
    for (q, o) in refined.origin.iter().enumerate() {
        let (src_y, src_f) = match *o {
            NodeOrigin::Old(k) => (&x[k * n..(k + 1) * n], &col.f[k * n..(k + 1) * n]),
            NodeOrigin::Mid(i) => (&col.y_mid[i * n..(i + 1) * n], &col.f_mid[i * n..(i + 1) * n]),
            NodeOrigin::New => continue,
        };
        xn[q * n..(q + 1) * n].copy_from_slice(src_y);
        known.f[q * n..(q + 1) * n].copy_from_slice(src_f);
        known.node_known[q] = true;
    }
    for (i, q, r) in new.intervals() {
        if let (NodeOrigin::Old(k0), NodeOrigin::Old(k1)) = (refined.origin[q], refined.origin[q + 1]) {
            // Same region in both meshes (regions are kept), so old interval k0 - r.
            if k1 == k0 + 1 {
                let io = k0 - r;
                known.f_mid[i * n..(i + 1) * n].copy_from_slice(&col.f_mid[io * n..(io + 1) * n]);
                known.mid_known[i] = true;
            }
        }
    }
    (xn, known)
}

/// Values of the current iterate's cubic extension at the nodes of `new` (same regions).
/// `x = [y (M n), p]`, `f` the node derivatives; returns `[y_new, p]`.
#[must_use]
pub fn interpolate(old: &Mesh, n: usize, x: &[f64], f: &[f64], new: &Mesh) -> Vec<f64> {
    let mm = old.n_nodes();
    let p = &x[mm * n..];
    let mut out = Vec::with_capacity(new.n_nodes() * n + p.len());
    for r in 0..new.n_regions() {
        let lo = old.region_start[r];
        let hi = old.region_start[r + 1] - 1;
        let mut k = lo;
        for q in new.region_start[r]..new.region_start[r + 1] {
            let tq = new.t[q];
            while k + 1 < hi && old.t[k + 1] <= tq {
                k += 1;
            }
            let h = old.t[k + 1] - old.t[k];
            let s = (tq - old.t[k]) / h;
            let w = hermite_weights(s, h, false);
            for j in 0..n {
                out.push(
                    w[0] * x[k * n + j] + w[1] * f[k * n + j] + w[2] * x[(k + 1) * n + j] + w[3] * f[(k + 1) * n + j],
                );
            }
        }
    }
    out.extend_from_slice(p);
    out
}
