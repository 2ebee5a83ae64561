//! Shock layer `eps y'' + t y' = 0`, `y(-1) = -1`, `y(1) = 1`, eps = 1e-4, solved with the
//! BVP core and compared with the closed form `y = erf(t/sqrt(2 eps)) / erf(1/sqrt(2 eps))`.
//!
//! Run: `cargo run --release --example bvp_shock`

use pontryagin::bvp::models::{max_node_error, ShockLayer};
use pontryagin::bvp::{solve, BvpGuess, BvpSettings};

fn main() {
    let eps = 1e-4;
    let model = ShockLayer { eps, analytic: true };
    let guess = BvpGuess::from_fn(&model, -1.0, 1.0, 21, &[], |t, _, y| {
        y[0] = t;
        y[1] = 1.0;
    });
    let settings = BvpSettings::default().with_tol(1e-3);
    let sol = match solve(&model, &guess, &settings, None) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("setup error: {e}");
            std::process::exit(2);
        }
    };
    let st = &sol.stats;
    println!("shock layer eps = {eps:e} on [-1, 1], tol = {:e}", settings.tol);
    println!("status            {:?}", sol.status);
    println!("nodes             {}", sol.n_nodes());
    println!("max rms residual  {:.3e}", sol.max_residual);
    println!("bc residual       {:.3e}", sol.bc_residual);
    println!("max |y - exact|   {:.3e} (at the nodes)", max_node_error(&model, &sol));
    println!("y'(0)             {:.6} (exact {:.6})", sol.eval(0.0)[1], {
        let s = 1.0 / (2.0 * eps).sqrt();
        2.0 / std::f64::consts::PI.sqrt() * s / pontryagin::bvp::models::erf(s)
    });
    println!(
        "work              {} Newton iterations, {} factorizations, {} rhs evaluations, {} refinements",
        st.newton_iterations, st.jacobian_factorizations, st.rhs_evaluations, st.mesh_refinements
    );
    println!("wall time         {:.3} ms", st.wall_time.as_secs_f64() * 1e3);
    if !sol.status.is_converged() {
        std::process::exit(1);
    }
}
