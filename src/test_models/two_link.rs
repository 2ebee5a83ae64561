//! The planar two-link manipulator in a horizontal plane (no gravity), the shared model of
//! the expr tests and benchmark: the dynamics built symbolically, and the same dynamics and
//! their Jacobian written by hand.
//!
//! Standard model (e.g. Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*,
//! sec. 7.4, with the payload added): link i has mass m_i, length l_i, centre of mass at
//! mid-link r_i = l_i / 2 and inertia I_i about its centre; a point payload m_p sits at the
//! tip of link 2 (lumped into link 2). With q = (q1, q2), w = q':
//!
//! ```text
//! a = I1 + m1 r1^2 + I2 + m2 (l1^2 + r2^2) + mp (l1^2 + l2^2)
//! b = m2 l1 r2 + mp l1 l2
//! d = I2 + m2 r2^2 + mp l2^2
//! M = [[a + 2 b cos q2, d + b cos q2], [d + b cos q2, d]]
//! C = [-b sin q2 (2 w1 w2 + w2^2), b sin q2 w1^2]
//! q'' = M^{-1} (u - C)
//! ```
//! State x = (q1, q2, w1, w2), control u = (u1, u2), f(x, u) = (w1, w2, q1'', q2'').

use crate::expr::{cos, sin, Expr};

/// Mass of link 1 (kg).
pub const M1: f64 = 29.58;
/// Mass of link 2 (kg).
pub const M2: f64 = 15.0;
/// Payload mass at the tip (kg).
pub const MP: f64 = 6.0;
/// Length of link 1 (m).
pub const L1: f64 = 0.4;
/// Length of link 2 (m).
pub const L2: f64 = 0.25;
/// Inertia of link 1 about its centre of mass (kg m^2).
pub const I1: f64 = 0.416739;
/// Inertia of link 2 about its centre of mass (kg m^2).
pub const I2: f64 = 0.205625;

/// The lumped coefficients (a, b, d) of the mass matrix (module doc).
#[must_use]
pub fn coefficients() -> (f64, f64, f64) {
    let (r1, r2) = (L1 / 2.0, L2 / 2.0);
    let a = I1 + M1 * r1 * r1 + I2 + M2 * (L1 * L1 + r2 * r2) + MP * (L1 * L1 + L2 * L2);
    let b = M2 * L1 * r2 + MP * L1 * L2;
    let d = I2 + M2 * r2 * r2 + MP * L2 * L2;
    (a, b, d)
}

/// The symbols x = (q1, q2, w1, w2) and u = (u1, u2).
#[must_use]
pub fn symbols() -> (Vec<Expr>, Vec<Expr>) {
    let x = ["q1", "q2", "w1", "w2"].map(Expr::symbol).to_vec();
    let u = ["u1", "u2"].map(Expr::symbol).to_vec();
    (x, u)
}

/// f(x, u) built symbolically in the form of the module doc (the form the hand-written
/// functions use).
#[must_use]
pub fn dynamics() -> Vec<Expr> {
    let (x, u) = symbols();
    let (q2, w1, w2) = (&x[1], &x[2], &x[3]);
    let (a, b, d) = coefficients();
    let c = cos(q2);
    let m11 = a + 2.0 * b * &c;
    let m12 = d + b * &c;
    let h = b * sin(q2);
    let r1 = &u[0] + &h * (2.0 * w1 * w2 + w2.powi(2));
    let r2 = &u[1] - &h * w1.powi(2);
    let det = &m11 * d - m12.powi(2);
    let qdd1 = (d * &r1 - &m12 * &r2) / &det;
    let qdd2 = (&m11 * &r2 - &m12 * &r1) / &det;
    vec![w1.clone(), w2.clone(), qdd1, qdd2]
}

/// f(x, u) by hand.
#[must_use]
#[inline]
pub fn hand_dynamics(x: &[f64; 4], u: &[f64; 2]) -> [f64; 4] {
    let (a, b, d) = coefficients();
    let (s, c) = x[1].sin_cos();
    let (w1, w2) = (x[2], x[3]);
    let m11 = a + 2.0 * b * c;
    let m12 = d + b * c;
    let h = b * s;
    let r1 = u[0] + h * (2.0 * w1 * w2 + w2 * w2);
    let r2 = u[1] - h * w1 * w1;
    let det = m11 * d - m12 * m12;
    [w1, w2, (d * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det]
}

/// The Jacobian `J[i][j] = d f_i / d z_j` with z = (q1, q2, w1, w2, u1, u2), by hand:
/// with n1 = d r1 - M12 r2, n2 = M11 r2 - M12 r1 and q''_i = n_i / det,
/// `d q''_i / dz = (n_i' - q''_i det') / det`.
#[must_use]
#[inline]
pub fn hand_jacobian(x: &[f64; 4], u: &[f64; 2]) -> [[f64; 6]; 4] {
    let (a, b, d) = coefficients();
    let (s, c) = x[1].sin_cos();
    let (w1, w2) = (x[2], x[3]);
    let m11 = a + 2.0 * b * c;
    let m12 = d + b * c;
    let h = b * s;
    let k = 2.0 * w1 * w2 + w2 * w2;
    let r1 = u[0] + h * k;
    let r2 = u[1] - h * w1 * w1;
    let det = m11 * d - m12 * m12;
    let inv = 1.0 / det;
    let qdd1 = (d * r1 - m12 * r2) * inv;
    let qdd2 = (m11 * r2 - m12 * r1) * inv;
    // Derivatives w.r.t. q2 (the only one moving M).
    let (dm11, dm12, dh) = (-2.0 * b * s, -b * s, b * c);
    let ddet = dm11 * d - 2.0 * m12 * dm12;
    let (dr1_q2, dr2_q2) = (dh * k, -dh * w1 * w1);
    let dn1_q2 = d * dr1_q2 - dm12 * r2 - m12 * dr2_q2;
    let dn2_q2 = dm11 * r2 + m11 * dr2_q2 - dm12 * r1 - m12 * dr1_q2;
    // Derivatives of (r1, r2) w.r.t. w1, w2, u1, u2 (M constant).
    let dr = [(h * 2.0 * w2, -2.0 * h * w1), (h * (2.0 * w1 + 2.0 * w2), 0.0), (1.0, 0.0), (0.0, 1.0)];
    let mut j = [[0.0; 6]; 4];
    j[0][2] = 1.0;
    j[1][3] = 1.0;
    j[2][1] = (dn1_q2 - qdd1 * ddet) * inv;
    j[3][1] = (dn2_q2 - qdd2 * ddet) * inv;
    for (col, (dr1, dr2)) in dr.iter().enumerate() {
        j[2][col + 2] = (d * dr1 - m12 * dr2) * inv;
        j[3][col + 2] = (m11 * dr2 - m12 * dr1) * inv;
    }
    j
}
