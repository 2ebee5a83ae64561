//! The robot examples (paper sec. 5.2-5.3) solved by the direct method on coarse meshes,
//! against the refined values recorded in docs/robots.md (examples/robots_direct.rs,
//! N = 800 Hermite–Simpson intervals for the two-link TOCP, N = 200 for the ABB arm),
//! plus the models themselves (power balance of the file's dynamics) and the files.
#![cfg(feature = "ipopt")]

#[path = "robots_common/mod.rs"]
mod common;

use pontryagin::ocp::{FinalTime, Ocp};
use pontryagin::problem_file::{read_problem_file, Problem};

/// Case A unconstrained minimum time, N = 800, the files' eps = 1e-3 (docs/robots.md).
const TF_A: f64 = 1.254467869;
/// Case A with |q2'| <= 3, N = 800.
const TF_A_CONSTRAINED: f64 = 1.327283086;
/// ABB effort costs, N = 200: unconstrained and with |w_i| <= 100 deg/s.
const ABB_COST: f64 = 0.2731666;
const ABB_COST_CONSTRAINED: f64 = 0.2878623;

#[test]
fn case_a_unconstrained_coarse_meshes_agree_with_the_refined_time() {
    let ocp = common::load("two_link_tocp.toml");
    let s50 = common::solve(&ocp, 50, None);
    // measured error at N = 50: 1.4e-4 (the switching times fall between nodes)
    assert!((s50.final_time - TF_A).abs() < 2e-4, "N = 50: tf = {}", s50.final_time);
    let s100 = common::solve(&ocp, 100, Some(&s50));
    // measured scatter at N = 100..800: <= 9e-6 (N = 100: 8.5e-7)
    assert!((s100.final_time - TF_A).abs() < 1e-5, "N = 100: tf = {}", s100.final_time);
    // time-optimal: the torques are bang-bang, saturated except near the switches
    for (j, umax) in [(0, 25.0), (1, 9.0)] {
        let saturated = s100.controls.iter().filter(|u| u[j].abs() > 0.99 * umax).count();
        assert!(saturated as f64 > 0.85 * s100.controls.len() as f64, "u{} saturated at {saturated} points", j + 1);
    }
    // and unconstrained, the elbow exceeds 3 rad/s (so the constraint of the next test acts)
    assert!(common::peak_abs(&s100, 3) > 4.5);
}

#[test]
fn case_a_constrained_respects_the_speed_limit_and_takes_longer() {
    let ocp = common::load("two_link_tocp_constrained.toml");
    let s = common::solve(&ocp, 50, None);
    let w2 = common::state_index(&ocp, "w2");
    assert!(common::peak_abs(&s, w2) <= 3.0 + 1e-8, "peak |w2| = {}", common::peak_abs(&s, w2));
    // measured error at N = 50: 5.4e-5
    assert!((s.final_time - TF_A_CONSTRAINED).abs() < 1e-4, "tf = {}", s.final_time);
    assert!(s.final_time > TF_A + 0.07, "tf = {} vs unconstrained {TF_A}", s.final_time);
    // the limit is active: |w2| = 3 on an arc
    let on_limit = s.states.iter().filter(|x| x[w2].abs() > 3.0 - 1e-6).count();
    assert!(on_limit >= 5, "{on_limit} points on the limit");
}

#[test]
fn abb_unconstrained_exceeds_100_deg_per_s_and_constrained_stays_within() {
    let unc = common::load("abb_irb6400.toml");
    let con = common::load("abb_irb6400_constrained.toml");
    let su = common::solve(&unc, 50, None);
    let sc = common::solve(&con, 50, Some(&su));
    let limit = 100f64.to_radians();
    let w: Vec<usize> = ["w1", "w2", "w3"].iter().map(|n| common::state_index(&con, n)).collect();
    assert!(common::peak_abs(&su, w[0]) > 1.2 * limit, "unconstrained peak w1 = {}", common::peak_abs(&su, w[0]));
    for &i in &w {
        assert!(common::peak_abs(&sc, i) <= limit + 1e-8, "constrained peak {} = {}", con.states[i].name, common::peak_abs(&sc, i));
    }
    // costs on N = 50 against N = 200 (measured differences < 1e-7)
    assert!((su.cost - ABB_COST).abs() < 1e-6, "cost {}", su.cost);
    assert!((sc.cost - ABB_COST_CONSTRAINED).abs() < 1e-6, "cost {}", sc.cost);
    // the end configuration is reached at rest
    let last = sc.states.last().unwrap();
    assert!((last[0] - 30f64.to_radians()).abs() < 1e-9 && last[w[0]].abs() < 1e-9);
}

/// Evaluates the file's dynamics at a point (c = 1, declared constants).
fn dynamics_at(ocp: &Ocp, x: &[f64], u: &[f64]) -> Vec<f64> {
    let lookup = |name: &str| {
        if let Some(i) = ocp.states.iter().position(|s| s.name == name) {
            return Some(x[i]);
        }
        if let Some(j) = ocp.controls.iter().position(|s| s.name == name) {
            return Some(u[j]);
        }
        if name == "c" {
            return Some(1.0);
        }
        ocp.constant_value(name)
    };
    ocp.dynamics.iter().map(|f| f.eval(&lookup).unwrap()).collect()
}

/// A deterministic pseudo-random sequence in [-1, 1] (64-bit LCG, Knuth's MMIX constants).
fn lcg(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// Two-link: the file's dynamics obey the power balance d/dt (1/2 w^T M(q) w) = u^T w
/// (horizontal plane) with M from Table I under docs/robots.md's assumptions, and
/// M w' = u at rest (which fixes M itself).
#[test]
fn two_link_dynamics_obey_the_power_balance() {
    let ocp = common::load("two_link_tocp.toml");
    let (a, b, k) = (4.959939, 0.815, 1.35); // docs/robots.md: a, b, k from Table I
    let mass = |q2: f64| [[a + b + 2.0 * k * q2.cos(), b + k * q2.cos()], [b + k * q2.cos(), b]];
    let mut seed = 7;
    for _ in 0..50 {
        let x: Vec<f64> = (0..4).map(|i| lcg(&mut seed) * if i < 2 { 3.0 } else { 5.0 }).collect();
        let u = [25.0 * lcg(&mut seed), 9.0 * lcg(&mut seed)];
        let f = dynamics_at(&ocp, &x, &u);
        let (m, w, acc) = (mass(x[1]), [x[2], x[3]], [f[2], f[3]]);
        let dm12 = -k * x[1].sin() * x[3]; // d/dt M12 = (1/2) d/dt M11
        let mdot = [[2.0 * dm12, dm12], [dm12, 0.0]];
        let quad = |p: &[[f64; 2]; 2], v: &[f64; 2], z: &[f64; 2]| {
            (0..2).map(|i| (0..2).map(|j| v[i] * p[i][j] * z[j]).sum::<f64>()).sum::<f64>()
        };
        let power = quad(&m, &w, &acc) + 0.5 * quad(&mdot, &w, &w);
        let input = u[0] * w[0] + u[1] * w[1];
        assert!((power - input).abs() < 1e-9 * (1.0 + input.abs()), "{power} vs {input} at {x:?}");
        let f0 = dynamics_at(&ocp, &[x[0], x[1], 0.0, 0.0], &u);
        for i in 0..2 {
            let mu = m[i][0] * f0[2] + m[i][1] * f0[3];
            assert!((mu - u[i]).abs() < 1e-10 * 25.0);
        }
    }
}

/// ABB: the file's dynamics obey d/dt (T + V) = tau^T w, with T = 1/2 w^T M(q) w and the
/// potential V of docs/robots.md, where d/dt is taken along the file's own vector field
/// by a central difference in time (so M, C and G are all checked against one another).
#[test]
fn abb_dynamics_obey_the_energy_balance() {
    let ocp = common::load("abb_irb6400.toml");
    let k = |n: &str| ocp.constant_value(n).unwrap();
    let (j1, m2, m3, mp, l2, l3, g) = (k("J1"), k("m2"), k("m3"), k("mp"), k("L2"), k("L3"), k("g"));
    let tmax = [k("tau1max"), k("tau2max"), k("tau3max")];
    let (al, be, ga) = ((m2 / 3.0 + m3 + mp) * l2 * l2, (m3 / 3.0 + mp) * l3 * l3, (m3 / 2.0 + mp) * l2 * l3);
    let energy = |x: &[f64]| {
        let (c2, c23, c3) = (x[1].cos(), (x[1] + x[2]).cos(), x[2].cos());
        let m11 = j1 + al * c2 * c2 + 2.0 * ga * c2 * c23 + be * c23 * c23;
        let (m22, m23, m33) = (al + be + 2.0 * ga * c3, be + ga * c3, be);
        let t = 0.5 * (m11 * x[3] * x[3] + m22 * x[4] * x[4] + 2.0 * m23 * x[4] * x[5] + m33 * x[5] * x[5]);
        let v = g * ((m2 / 2.0 + m3 + mp) * l2 * x[1].sin() + (m3 / 2.0 + mp) * l3 * (x[1] + x[2]).sin());
        t + v
    };
    let mut seed = 11;
    for _ in 0..30 {
        let x: Vec<f64> = (0..6).map(|i| lcg(&mut seed) * if i < 3 { 3.0 } else { 2.0 }).collect();
        let u = [lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)];
        let f = dynamics_at(&ocp, &x, &u);
        // central difference of E along the straight line x + s f (first order in s is exact
        // for dE/dt; h = 1e-5 gives ~1e-8 relative error)
        let h = 1e-5;
        let shifted = |s: f64| x.iter().zip(&f).map(|(xi, fi)| xi + s * fi).collect::<Vec<f64>>();
        let de = (energy(&shifted(h)) - energy(&shifted(-h))) / (2.0 * h);
        let input: f64 = (0..3).map(|i| tmax[i] * u[i] * x[3 + i]).sum();
        assert!((de - input).abs() < 1e-6 * (1.0 + input.abs()), "dE/dt = {de} vs tau.w = {input} at {x:?}");
    }
}

#[test]
fn robot_example_files_parse_and_validate() {
    let dir = common::example_path("");
    let mut robots = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if !(name.starts_with("two_link") || name.starts_with("abb")) || !name.ends_with(".toml") {
            continue;
        }
        let Problem::Ocp(ocp) = read_problem_file(&path).unwrap_or_else(|e| panic!("{name}:\n{e}")) else {
            panic!("{name} is not an OCP file");
        };
        ocp.validate().unwrap_or_else(|e| panic!("{name}: {e:?}"));
        let constrained = name.contains("constrained");
        if name.starts_with("two_link") {
            assert_eq!((ocp.states.len(), ocp.controls.len()), (4, 2), "{name}");
            assert!(matches!(ocp.horizon.tf, FinalTime::Free { .. }), "{name}: tf must be free");
            assert_eq!(ocp.state_constraints.len(), if constrained { 2 } else { 0 }, "{name}");
        } else {
            assert_eq!((ocp.states.len(), ocp.controls.len()), (6, 3), "{name}");
            assert_eq!(ocp.horizon.tf, FinalTime::Fixed(0.8), "{name}");
            assert_eq!(ocp.state_constraints.len(), if constrained { 6 } else { 0 }, "{name}");
        }
        robots += 1;
    }
    assert_eq!(robots, 6, "two_link_tocp{{,_constrained,_b,_b_constrained}}, abb_irb6400{{,_constrained}}");
}
