//! A small hand-written FFI to IPOPT's C interface (`coin/IpStdCInterface.h`, IPOPT 3.11,
//! Debian package `coinor-libipopt-dev`) and the callbacks that connect it to [`Nlp`].
//!
//! Safety rules kept here: every callback catches panics (`catch_unwind`) and returns
//! `FALSE`, so nothing unwinds into C; a non-finite model value also returns `FALSE`, which
//! makes IPOPT backtrack. All calls into IPOPT are serialized by a global lock because the
//! sequential MUMPS inside Debian's IPOPT keeps Fortran state that is not thread-safe.

use std::ffi::{c_char, c_int, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;
use std::time::Instant;

use super::nlp::{
    max_violation, AlgorithmMode, IterationInfo, Nlp, NlpObserver, NlpSettings, NlpSolution,
    NlpStats, NlpStatus, ObserverAction, Prepared,
};
use super::DirectError;

// ---- the C interface (types as in IpStdCInterface.h) -------------------------------------

/// `typedef int Index;`
type Index = c_int;
/// `typedef double Number;`
type Number = f64;
/// `typedef int Bool;`
type Bool = c_int;
/// `typedef void * UserDataPtr;`
type UserDataPtr = *mut c_void;
/// `typedef struct IpoptProblemInfo* IpoptProblem;`
type IpoptProblem = *mut c_void;

const TRUE: Bool = 1;
const FALSE: Bool = 0;

type EvalFCb = extern "C" fn(Index, *mut Number, Bool, *mut Number, UserDataPtr) -> Bool;
type EvalGradFCb = extern "C" fn(Index, *mut Number, Bool, *mut Number, UserDataPtr) -> Bool;
type EvalGCb = extern "C" fn(Index, *mut Number, Bool, Index, *mut Number, UserDataPtr) -> Bool;
type EvalJacGCb = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Index,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    UserDataPtr,
) -> Bool;
type EvalHCb = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Number,
    Index,
    *mut Number,
    Bool,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    UserDataPtr,
) -> Bool;
type IntermediateCb = extern "C" fn(
    Index,  // alg_mod: 0 regular, 1 restoration
    Index,  // iter_count
    Number, // obj_value
    Number, // inf_pr
    Number, // inf_du
    Number, // mu
    Number, // d_norm
    Number, // regularization_size
    Number, // alpha_du
    Number, // alpha_pr
    Index,  // ls_trials
    UserDataPtr,
) -> Bool;

#[link(name = "ipopt")]
extern "C" {
    fn CreateIpoptProblem(
        n: Index,
        x_l: *mut Number,
        x_u: *mut Number,
        m: Index,
        g_l: *mut Number,
        g_u: *mut Number,
        nele_jac: Index,
        nele_hess: Index,
        index_style: Index,
        eval_f: EvalFCb,
        eval_g: EvalGCb,
        eval_grad_f: EvalGradFCb,
        eval_jac_g: EvalJacGCb,
        eval_h: EvalHCb,
    ) -> IpoptProblem;
    fn FreeIpoptProblem(problem: IpoptProblem);
    fn AddIpoptStrOption(problem: IpoptProblem, keyword: *mut c_char, val: *mut c_char) -> Bool;
    fn AddIpoptNumOption(problem: IpoptProblem, keyword: *mut c_char, val: Number) -> Bool;
    fn AddIpoptIntOption(problem: IpoptProblem, keyword: *mut c_char, val: c_int) -> Bool;
    fn SetIntermediateCallback(problem: IpoptProblem, cb: IntermediateCb) -> Bool;
    /// Returns `enum ApplicationReturnStatus` (an int in the C ABI).
    fn IpoptSolve(
        problem: IpoptProblem,
        x: *mut Number,
        g: *mut Number,
        obj_val: *mut Number,
        mult_g: *mut Number,
        mult_x_l: *mut Number,
        mult_x_u: *mut Number,
        user_data: UserDataPtr,
    ) -> c_int;
}

/// `index_style` 0 = C-style (0-based) triplet indices.
const C_STYLE_INDEX: Index = 0;

/// IPOPT treats bounds at or beyond `nlp_lower_bound_inf` = -1e19 / `nlp_upper_bound_inf`
/// = 1e19 (its defaults) as infinite; infinite Rust bounds are passed as these values.
const IPOPT_INFINITY: f64 = 1e19;

/// Serializes IPOPT solves (MUMPS is not thread-safe, see the module docs).
static IPOPT_LOCK: Mutex<()> = Mutex::new(());

// ---- the callback context ----------------------------------------------------------------

/// What the callbacks see through `user_data`.
struct Context<'a, 'o> {
    nlp: &'a dyn Nlp,
    n: usize,
    m: usize,
    jac: &'a [(usize, usize)],
    hess: &'a [(usize, usize)],
    observer: Option<&'o mut (dyn NlpObserver + 'o)>,
    stats: NlpStats,
}

/// A slice from a C pointer; empty for `len == 0` or a null pointer.
///
/// # Safety
/// `p` must point to `len` valid values (IPOPT guarantees this for its arrays).
unsafe fn slice<'a>(p: *const Number, len: usize) -> &'a [Number] {
    if len == 0 || p.is_null() {
        &[]
    } else {
        std::slice::from_raw_parts(p, len)
    }
}

/// A mutable slice from a C pointer; empty for `len == 0` or a null pointer.
///
/// # Safety
/// As [`slice`], and no other reference to the memory may exist.
unsafe fn slice_mut<'a, T>(p: *mut T, len: usize) -> &'a mut [T] {
    if len == 0 || p.is_null() {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(p, len)
    }
}

/// Runs `body` on the context, catching panics; `FALSE` on panic or if `body` reports a
/// non-finite value (then the failure is counted).
fn guarded(user_data: UserDataPtr, body: impl FnOnce(&mut Context) -> bool) -> Bool {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: user_data is the &mut Context passed to IpoptSolve, alive during the solve,
        // and IPOPT calls the callbacks one at a time from the solving thread.
        let ctx = unsafe { &mut *(user_data as *mut Context) };
        let ok = body(ctx);
        if !ok {
            ctx.stats.n_eval_failures += 1;
        }
        ok
    }));
    match result {
        Ok(true) => TRUE,
        Ok(false) => FALSE,
        Err(_) => {
            // The context may be mid-update; counting the failure is still safe.
            // SAFETY: as above.
            let ctx = unsafe { &mut *(user_data as *mut Context) };
            ctx.stats.n_eval_failures += 1;
            FALSE
        }
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

extern "C" fn eval_f(_n: Index, x: *mut Number, _new_x: Bool, obj: *mut Number, ud: UserDataPtr) -> Bool {
    guarded(ud, |ctx| {
        ctx.stats.n_eval_f += 1;
        // SAFETY: IPOPT passes n values in x and one in obj.
        let x = unsafe { slice(x, ctx.n) };
        let f = ctx.nlp.objective(x);
        unsafe { *obj = f };
        f.is_finite()
    })
}

extern "C" fn eval_grad_f(_n: Index, x: *mut Number, _new_x: Bool, grad: *mut Number, ud: UserDataPtr) -> Bool {
    guarded(ud, |ctx| {
        ctx.stats.n_eval_grad_f += 1;
        // SAFETY: n values in x and grad.
        let (x, grad) = unsafe { (slice(x, ctx.n), slice_mut(grad, ctx.n)) };
        ctx.nlp.gradient(x, grad);
        all_finite(grad)
    })
}

extern "C" fn eval_g(_n: Index, x: *mut Number, _new_x: Bool, _m: Index, g: *mut Number, ud: UserDataPtr) -> Bool {
    guarded(ud, |ctx| {
        ctx.stats.n_eval_g += 1;
        // SAFETY: n values in x, m in g.
        let (x, g) = unsafe { (slice(x, ctx.n), slice_mut(g, ctx.m)) };
        ctx.nlp.constraints(x, g);
        all_finite(g)
    })
}

/// Writes a triplet structure into IPOPT's `iRow`, `jCol` arrays.
fn write_structure(entries: &[(usize, usize)], i_row: *mut Index, j_col: *mut Index) {
    // SAFETY: IPOPT allocates nele entries for both arrays (nele = entries.len()).
    let (rows, cols) = unsafe { (slice_mut(i_row, entries.len()), slice_mut(j_col, entries.len())) };
    for ((r, c), &(i, j)) in rows.iter_mut().zip(cols.iter_mut()).zip(entries) {
        // Fits: prepare() checked the dimensions against i32::MAX.
        *r = i as Index;
        *c = j as Index;
    }
}

#[allow(clippy::too_many_arguments)]
extern "C" fn eval_jac_g(
    _n: Index,
    x: *mut Number,
    _new_x: Bool,
    _m: Index,
    _nele: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |ctx| {
        if values.is_null() {
            write_structure(ctx.jac, i_row, j_col);
            return true;
        }
        ctx.stats.n_eval_jac_g += 1;
        // SAFETY: n values in x, nele in values.
        let (x, vals) = unsafe { (slice(x, ctx.n), slice_mut(values, ctx.jac.len())) };
        ctx.nlp.jacobian_values(x, vals);
        all_finite(vals)
    })
}

#[allow(clippy::too_many_arguments)]
extern "C" fn eval_h(
    _n: Index,
    x: *mut Number,
    _new_x: Bool,
    obj_factor: Number,
    _m: Index,
    lambda: *mut Number,
    _new_lambda: Bool,
    _nele: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |ctx| {
        if values.is_null() {
            write_structure(ctx.hess, i_row, j_col);
            return true;
        }
        ctx.stats.n_eval_h += 1;
        // SAFETY: n values in x, m in lambda, nele in values.
        let (x, lambda, vals) =
            unsafe { (slice(x, ctx.n), slice(lambda, ctx.m), slice_mut(values, ctx.hess.len())) };
        ctx.nlp.hessian_values(x, obj_factor, lambda, vals);
        all_finite(vals)
    })
}

#[allow(clippy::too_many_arguments)]
extern "C" fn intermediate(
    alg_mod: Index,
    iter_count: Index,
    obj_value: Number,
    inf_pr: Number,
    inf_du: Number,
    mu: Number,
    d_norm: Number,
    regularization_size: Number,
    alpha_du: Number,
    alpha_pr: Number,
    ls_trials: Index,
    ud: UserDataPtr,
) -> Bool {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: as in `guarded`.
        let ctx = unsafe { &mut *(ud as *mut Context) };
        ctx.stats.iterations = iter_count.max(0) as usize;
        let Some(observer) = ctx.observer.as_deref_mut() else {
            return true;
        };
        let info = IterationInfo {
            mode: if alg_mod == 1 { AlgorithmMode::Restoration } else { AlgorithmMode::Regular },
            iteration: iter_count.max(0) as usize,
            objective: obj_value,
            inf_pr,
            inf_du,
            mu,
            step_norm: d_norm,
            regularization: regularization_size,
            alpha_du,
            alpha_pr,
            ls_trials: ls_trials.max(0) as usize,
        };
        observer.iteration(&info) == ObserverAction::Continue
    }));
    match result {
        Ok(true) => TRUE,
        // A panicking observer stops the run rather than unwinding into C.
        _ => FALSE,
    }
}

// ---- options and the solve ---------------------------------------------------------------

/// An IPOPT option value.
enum OptValue<'a> {
    Str(&'a str),
    Num(f64),
    Int(i32),
}

/// Sets one option; IPOPT returns FALSE for an unknown keyword or an invalid value.
fn set_option(problem: IpoptProblem, name: &str, value: OptValue) -> Result<(), DirectError> {
    let rejected = |v: String| DirectError::OptionRejected { name: name.to_string(), value: v };
    let key = CString::new(name).map_err(|_| rejected(String::new()))?;
    // SAFETY: problem is a live IpoptProblem; IPOPT copies the strings (the C signature is
    // non-const but the strings are not modified).
    let ok = unsafe {
        match &value {
            OptValue::Str(s) => {
                let v = CString::new(*s).map_err(|_| rejected(s.to_string()))?;
                AddIpoptStrOption(problem, key.as_ptr() as *mut c_char, v.as_ptr() as *mut c_char)
            }
            OptValue::Num(v) => AddIpoptNumOption(problem, key.as_ptr() as *mut c_char, *v),
            OptValue::Int(v) => AddIpoptIntOption(problem, key.as_ptr() as *mut c_char, *v),
        }
    };
    if ok == TRUE {
        Ok(())
    } else {
        Err(rejected(match value {
            OptValue::Str(s) => s.to_string(),
            OptValue::Num(v) => v.to_string(),
            OptValue::Int(v) => v.to_string(),
        }))
    }
}

/// Maps the settings to IPOPT options.
fn set_options(problem: IpoptProblem, s: &NlpSettings) -> Result<(), DirectError> {
    use OptValue::{Int, Num, Str};
    set_option(problem, "sb", Str("yes"))?; // suppress the banner
    set_option(problem, "print_level", Int(i32::from(s.print_level)))?;
    set_option(problem, "tol", Num(s.tol))?;
    set_option(problem, "acceptable_tol", Num(s.acceptable_tol))?;
    set_option(problem, "constr_viol_tol", Num(s.constr_viol_tol))?;
    set_option(problem, "bound_relax_factor", Num(s.bound_relax_factor))?;
    set_option(problem, "max_iter", Int(s.max_iter as i32))?; // validated to fit
    set_option(problem, "max_cpu_time", Num(s.max_cpu_time_s))?;
    set_option(problem, "mu_strategy", Str(s.mu_strategy.ipopt_value()))?;
    set_option(problem, "hessian_approximation", Str(s.hessian.ipopt_value()))?;
    if let Some(ws) = &s.warm_start {
        set_option(problem, "warm_start_init_point", Str("yes"))?;
        set_option(problem, "warm_start_bound_push", Num(ws.bound_push))?;
        set_option(problem, "warm_start_mult_bound_push", Num(ws.mult_bound_push))?;
        set_option(problem, "mu_init", Num(ws.mu_init))?;
    }
    Ok(())
}

/// Clamps infinite bounds to IPOPT's infinity.
fn ipopt_bounds(v: &[f64]) -> Vec<f64> {
    v.iter().map(|b| b.clamp(-IPOPT_INFINITY, IPOPT_INFINITY)).collect()
}

/// Owns an `IpoptProblem` and frees it on drop.
struct ProblemHandle(IpoptProblem);

impl Drop for ProblemHandle {
    fn drop(&mut self) {
        // SAFETY: created by CreateIpoptProblem, freed once.
        unsafe { FreeIpoptProblem(self.0) }
    }
}

/// Solves the prepared NLP with IPOPT.
pub(crate) fn solve(
    nlp: &dyn Nlp,
    settings: &NlpSettings,
    p: &Prepared,
    observer: Option<&mut dyn NlpObserver>,
) -> Result<NlpSolution, DirectError> {
    let _lock = IPOPT_LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let (mut x_l, mut x_u) = (ipopt_bounds(&p.x_l), ipopt_bounds(&p.x_u));
    let (mut g_l, mut g_u) = (ipopt_bounds(&p.g_l), ipopt_bounds(&p.g_u));
    // SAFETY: the bound arrays have n and m entries and are copied by IPOPT; the callbacks
    // have the exact C signatures.
    let raw = unsafe {
        CreateIpoptProblem(
            p.n as Index,
            x_l.as_mut_ptr(),
            x_u.as_mut_ptr(),
            p.m as Index,
            g_l.as_mut_ptr(),
            g_u.as_mut_ptr(),
            p.jac.len() as Index,
            p.hess.len() as Index,
            C_STYLE_INDEX,
            eval_f,
            eval_g,
            eval_grad_f,
            eval_jac_g,
            eval_h,
        )
    };
    if raw.is_null() {
        return Err(DirectError::CreateFailed { n: p.n, m: p.m });
    }
    let problem = ProblemHandle(raw);
    set_options(problem.0, settings)?;
    // SAFETY: live problem, callback with the exact signature.
    unsafe { SetIntermediateCallback(problem.0, intermediate) };

    let mut x = p.x0.clone();
    let mut g_out = vec![0.0; p.m];
    let mut obj = f64::NAN;
    let (mut lambda, mut z_l, mut z_u) = match &settings.warm_start {
        Some(ws) => (ws.lambda.clone(), ws.z_l.clone(), ws.z_u.clone()),
        None => (vec![0.0; p.m], vec![0.0; p.n], vec![0.0; p.n]),
    };
    let mut ctx = Context {
        nlp,
        n: p.n,
        m: p.m,
        jac: &p.jac,
        hess: &p.hess,
        observer,
        stats: NlpStats::default(),
    };
    let start = Instant::now();
    // SAFETY: all arrays have their documented lengths (x, z_l, z_u: n; g, lambda: m) and
    // outlive the call; ctx outlives the call and is only accessed through user_data.
    let code = unsafe {
        IpoptSolve(
            problem.0,
            x.as_mut_ptr(),
            g_out.as_mut_ptr(),
            &mut obj,
            lambda.as_mut_ptr(),
            z_l.as_mut_ptr(),
            z_u.as_mut_ptr(),
            &mut ctx as *mut Context as UserDataPtr,
        )
    };
    let mut stats = ctx.stats;
    stats.wall_time_s = start.elapsed().as_secs_f64();
    drop(problem);
    // Re-evaluate g at the returned x: on early failures IPOPT may not have filled it.
    let g_ok = catch_unwind(AssertUnwindSafe(|| {
        let mut fresh = vec![0.0; p.m];
        nlp.constraints(&x, &mut fresh);
        fresh
    }));
    let g = g_ok.unwrap_or_else(|_| vec![f64::NAN; p.m]);
    let max_violation = max_violation(&g, &p.g_l, &p.g_u).max(max_violation(&x, &p.x_l, &p.x_u));
    Ok(NlpSolution {
        status: NlpStatus::from_code(code),
        x,
        g,
        lambda,
        z_l,
        z_u,
        objective: obj,
        max_violation,
        stats,
    })
}
