//! Shared helpers for the robot examples (two-link TOCP, ABB IRB 6400 three axes): load a
//! problem file, override a constant, solve directly (Hermite–Simpson + IPOPT) with an
//! optional warm start. Used by `tests/robots_direct.rs` and `examples/robots_direct.rs`
//! (through `#[path]`), so the test and the recorded numbers run the same code.
#![allow(dead_code)]

use std::path::PathBuf;

use pontryagin::direct::{DirectSolution, NlpSettings, NlpStatus, Scheme, Transcription};
use pontryagin::ocp::{FinalTime, Ocp};
use pontryagin::problem_file::{read_problem_file, Problem};

/// Path of a file in `examples/`.
#[must_use]
pub fn example_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples").join(file)
}

/// Reads `examples/<file>` as an OCP; panics with the rendered diagnostics otherwise.
#[must_use]
pub fn load(file: &str) -> Ocp {
    match read_problem_file(example_path(file)) {
        Ok(Problem::Ocp(ocp)) => *ocp,
        Ok(Problem::Bvp(_)) => panic!("{file} is a BVP file, expected an OCP"),
        Err(e) => panic!("{file} does not parse:\n{e}"),
    }
}

/// Sets the value of the declared constant `name`.
pub fn set_constant(ocp: &mut Ocp, name: &str, value: f64) {
    let k = ocp
        .constants
        .iter_mut()
        .find(|k| k.name == name)
        .unwrap_or_else(|| panic!("no constant `{name}` in {}", ocp.name));
    k.value = value;
}

/// NLP settings for the robot runs: tight tolerances (the final time is compared to
/// 1e-6 s), no bound relaxation (the speed limits are checked exactly).
#[must_use]
pub fn nlp_settings() -> NlpSettings {
    NlpSettings {
        tol: 1e-10,
        acceptable_tol: 1e-8,
        constr_viol_tol: 1e-9,
        bound_relax_factor: 0.0,
        ..NlpSettings::default()
    }
}

/// Solves `ocp` at c = 1 by Hermite–Simpson on `intervals` uniform intervals, starting
/// from `warm` (interpolated states, controls and its final time) if given, else from
/// the transcription's default guess. Panics unless IPOPT reports success.
pub fn solve(ocp: &Ocp, intervals: usize, warm: Option<&DirectSolution>) -> DirectSolution {
    solve_with(ocp, intervals, warm, &nlp_settings())
}

/// [`solve`] with explicit NLP settings.
pub fn solve_with(ocp: &Ocp, intervals: usize, warm: Option<&DirectSolution>, settings: &NlpSettings) -> DirectSolution {
    let mut ocp = ocp.clone();
    if let (Some(w), FinalTime::Free { guess, .. }) = (warm, &mut ocp.horizon.tf) {
        *guess = w.final_time;
    }
    let mut tr = Transcription::uniform(&ocp, intervals, Scheme::HermiteSimpson, 1.0)
        .unwrap_or_else(|e| panic!("{}: transcription failed: {e}", ocp.name));
    if let Some(w) = warm {
        // the guess is sampled in physical time; scale to the warm start's horizon
        tr.set_guess(&|t| (w.state_at(t), w.control_at(t))).expect("guess sizes");
    }
    let sol = tr
        .solve(settings)
        .unwrap_or_else(|e| panic!("{}: direct solve did not start: {e}", ocp.name));
    assert!(
        matches!(sol.status, NlpStatus::Solved | NlpStatus::SolvedAcceptable),
        "{} (N = {intervals}): IPOPT ended with {:?}",
        ocp.name,
        sol.status
    );
    sol
}

/// `max_p |x_i(t_p)|` over all collocation points.
#[must_use]
pub fn peak_abs(sol: &DirectSolution, state: usize) -> f64 {
    sol.states.iter().map(|x| x[state].abs()).fold(0.0, f64::max)
}

/// Index of the state called `name`.
#[must_use]
pub fn state_index(ocp: &Ocp, name: &str) -> usize {
    ocp.states
        .iter()
        .position(|s| s.name == name)
        .unwrap_or_else(|| panic!("no state `{name}` in {}", ocp.name))
}
