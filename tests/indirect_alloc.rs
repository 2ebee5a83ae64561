//! The BVP callbacks of the indirect problem (control law, rhs, analytic Jacobian, BCs) do
//! not allocate per point: counted with a global allocator wrapper.

mod alloc_common;

use alloc_common::count_allocations;

use pontryagin::bvp::BvpProblem;
use pontryagin::test_models::one_link;
use pontryagin::ocp::StateConstraintMethod;
use pontryagin::indirect::{Indirect, SolveSettings};

#[test]
fn callbacks_do_not_allocate() {
    let ind = Indirect::from_ocp(
        &one_link(Some(StateConstraintMethod::fda(1e-3))),
        &SolveSettings::default(),
    )
    .unwrap();
    let prob = &ind.bvp.solve_view();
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
    let count = count_allocations(|| {
        for (k, y) in points.iter().cycle().take(400).enumerate() {
            let t = k as f64 * 0.005;
            prob.rhs(t, 0, y, &[], &mut dy);
            assert!(prob.rhs_jac(t, 0, y, &[], &mut jy, &mut jp));
            prob.bc(y, y, &[], &mut res);
            assert!(prob.bc_jac(y, y, &[], &mut da, &mut db, &mut []));
            assert!(dy.iter().all(|v| v.is_finite()));
        }
    });
    assert_eq!(
        count,
        0,
        "allocations during 400 points of rhs + rhs_jac + bc + bc_jac"
    );
}
