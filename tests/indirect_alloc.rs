//! The BVP callbacks of the indirect problem (control law, rhs, analytic Jacobian, BCs) do
//! not allocate per point: counted with a global allocator wrapper.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use pontryagin::bvp::BvpProblem;
use pontryagin::indirect::models::one_link;
use pontryagin::indirect::normal::SvicMethod;
use pontryagin::indirect::{Indirect, IndirectSettings};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Only allocations of the test's own thread count (the harness allocates in others).
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(std::cell::Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn callbacks_do_not_allocate() {
    let ind = Indirect::new(
        &one_link(Some(SvicMethod::Fda { dt: 1e-3.into() })),
        &IndirectSettings::default(),
    )
    .unwrap();
    let prob = &ind.bvp;
    let mut dy = [0.0; 4];
    let (mut jy, mut jp) = ([0.0; 16], [0.0; 0]);
    let (mut res, mut da, mut db) = ([0.0; 4], [0.0; 16], [0.0; 16]);
    // Points off and on the FDA bound (x2 near 0.4 with a large unconstrained u), and where
    // the FDA bound conflicts with u >= -10 (box yields).
    let points = [
        [0.1, 0.0, 0.0, 0.0],
        [0.3, 0.3999, 0.0, -4.0],
        [0.0, 0.5, 0.0, 0.0],
        [0.2, 0.1, 1.0, 30.0],
    ];
    prob.rhs(0.0, 0, &points[0], &[], &mut dy); // warm up
    COUNTING.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for (k, y) in points.iter().cycle().take(400).enumerate() {
        let t = k as f64 * 0.005;
        prob.rhs(t, 0, y, &[], &mut dy);
        assert!(prob.rhs_jac(t, 0, y, &[], &mut jy, &mut jp));
        prob.bc(y, y, &[], &mut res);
        assert!(prob.bc_jac(y, y, &[], &mut da, &mut db, &mut []));
        assert!(dy.iter().all(|v| v.is_finite()));
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(false));
    assert_eq!(
        after - before,
        0,
        "allocations during 400 points of rhs + rhs_jac + bc + bc_jac"
    );
}
