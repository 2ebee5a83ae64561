//! The toy continuation family shared by the homotopy tests (tests/homotopy_step_control.rs,
//! tests/indirect_homotopy.rs): a BVP with a known answer for every c, unsolvable above a
//! threshold.

use pontryagin::bvp::{BvpGuess, BvpObserver, BvpProblem, BvpSettings, BvpSetupError};
use pontryagin::homotopy::{solve_problem, Family, FamilySolution};

/// y1' = y2, y2' = 0, y1(0) = 0, y1(1) = c: the solution y1 = c t, y2 = c is linear in c.
/// The right-hand side is NaN for c > `fail_above` (an unsolvable member); the family's
/// diagnostic is `toy fails at c = <c>`.
pub struct Toy {
    pub c: f64,
    pub fail_above: f64,
}

impl BvpProblem for Toy {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = if self.c > self.fail_above { f64::NAN } else { 0.0 };
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        res[0] = ya[0];
        res[1] = yb[0] - self.c;
    }
}

impl Family for Toy {
    fn set_c(&mut self, c: f64) {
        self.c = c;
    }
    fn solve(
        &self,
        guess: &BvpGuess,
        settings: &BvpSettings,
        observer: Option<&mut dyn BvpObserver>,
    ) -> Result<FamilySolution, BvpSetupError> {
        let mut out = solve_problem(self, guess, settings, observer)?;
        out.diagnostic = Some(format!("toy fails at c = {}", self.c));
        Ok(out)
    }
}
