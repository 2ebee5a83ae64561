//! Setup errors of the NLP layer (in every build) and the error of a build without IPOPT.

use pontryagin::test_models::Hs071;
use pontryagin::direct::{solve_nlp, DirectError, HessianMode, Nlp, NlpSettings, WarmStart};

#[cfg(not(feature = "ipopt"))]
#[test]
fn without_feature_solve_says_how_to_rebuild() {
    let err = solve_nlp(&Hs071, &NlpSettings::default()).unwrap_err();
    assert_eq!(err, DirectError::IpoptNotBuilt);
    assert!(err.to_string().contains("rebuild with --features ipopt"), "{err}");
}

/// HS071 with a wrong Hessian entry (above the diagonal) or bad bounds.
#[derive(Clone, Copy)]
struct Broken {
    upper_hessian: bool,
    bad_bounds: bool,
    no_hessian: bool,
}

impl Nlp for Broken {
    fn n_vars(&self) -> usize { 4 }
    fn n_cons(&self) -> usize { 2 }
    fn var_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        Hs071.var_bounds(lo, hi);
        if self.bad_bounds {
            lo[2] = 6.0;
        }
    }
    fn con_bounds(&self, lo: &mut [f64], hi: &mut [f64]) { Hs071.con_bounds(lo, hi) }
    fn initial_point(&self, x0: &mut [f64]) { Hs071.initial_point(x0) }
    fn objective(&self, x: &[f64]) -> f64 { Hs071.objective(x) }
    fn gradient(&self, x: &[f64], g: &mut [f64]) { Hs071.gradient(x, g) }
    fn constraints(&self, x: &[f64], g: &mut [f64]) { Hs071.constraints(x, g) }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> { Hs071.jacobian_structure() }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) { Hs071.jacobian_values(x, v) }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        if self.no_hessian {
            return None;
        }
        let mut s = Hs071.hessian_structure().unwrap();
        if self.upper_hessian {
            s[1] = (0, 1);
        }
        Some(s)
    }
}

#[test]
fn invalid_problems_are_setup_errors_naming_the_place() {
    let ok = Broken { upper_hessian: false, bad_bounds: false, no_hessian: false };
    let s = NlpSettings::default();
    let e = solve_nlp(&Broken { upper_hessian: true, ..ok }, &s).unwrap_err();
    assert!(matches!(e, DirectError::InvalidStructure { what: "Hessian", entry: 1, row: 0, col: 1, .. }), "{e}");
    let e = solve_nlp(&Broken { bad_bounds: true, ..ok }, &s).unwrap_err();
    assert_eq!(e, DirectError::InvalidBounds { what: "variable", index: 2, lo: 6.0, hi: 5.0 });
    let e = solve_nlp(&Broken { no_hessian: true, ..ok }, &s).unwrap_err();
    assert_eq!(e, DirectError::HessianNotProvided);
    // Without a Hessian, limited memory is allowed (and then only the build decides).
    let lm = NlpSettings { hessian: HessianMode::LimitedMemory, ..NlpSettings::default() };
    let r = solve_nlp(&Broken { no_hessian: true, ..ok }, &lm);
    assert!(cfg!(feature = "ipopt") == r.is_ok(), "{r:?}");
}

#[test]
fn invalid_settings_are_setup_errors() {
    let e = solve_nlp(&Hs071, &NlpSettings { tol: -1.0, ..NlpSettings::default() }).unwrap_err();
    assert!(matches!(e, DirectError::InvalidSetting { name: "tol", .. }), "{e}");
    let e = solve_nlp(&Hs071, &NlpSettings { print_level: 13, ..NlpSettings::default() }).unwrap_err();
    assert!(matches!(e, DirectError::InvalidSetting { name: "print_level", .. }), "{e}");
    let ws = WarmStart::new(vec![0.0; 3], vec![0.0; 4], vec![0.0; 4]);
    let e = solve_nlp(&Hs071, &NlpSettings { warm_start: Some(ws), ..NlpSettings::default() }).unwrap_err();
    assert_eq!(e, DirectError::DimensionMismatch { what: "warm-start lambda", expected: 2, found: 3 });
}
