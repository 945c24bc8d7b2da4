//! Mass matrix `M(q)` of the leg model, eq. (2) with the misprints corrected.
//!
//! With `s_x = sin x`, `c_x = cos x`, `s+_ab = sin(a + b)`, `c-_bg = cos(beta - gamma)` and the
//! merged masses `m_0`, `m_bts`, `m_bt` (section 2.2), the symmetric 5x5 matrix is
//!
//! ```text
//! M11 = M22 = m_0,                 M12 = 0
//! M13 = (l_f m_0 - d_f m_f) s_alpha
//! M23 = (l_f m_0 - d_f m_f) c_alpha
//! M33 = J_f + l_f^2 m_0 - (2 l_f d_f - d_f^2) m_f
//! M14 = (d_s m_s - l_s m_bts) c_beta,    M24 = (d_s m_s - l_s m_bts) s_beta
//! M34 = l_f (d_s m_s - l_s m_bts) s+_alpha_beta
//! M44 = J_s + l_s^2 m_bts - (2 l_s d_s - d_s^2) m_s
//! M15 = (d_t m_t - l_t m_bt) c_gamma,    M25 = (d_t m_t - l_t m_bt) s_gamma
//! M35 = l_f (d_t m_t - l_t m_bt) s+_alpha_gamma
//! M45 = l_s (l_t m_bt - d_t m_t) c-_beta_gamma
//! M55 = J_t + l_t^2 m_bt - (2 l_t d_t - d_t^2) m_t
//! ```
//!
//! The paper prints `J^2` on the diagonal and `d_t m_bt` in `M45`; `docs/model.md` lists these
//! misprints, and the test in `model/tests/model/mass_matrix_derivation.rs` rederives `M` from the
//! kinematics (`sum m J_v^T J_v + J_w^T J J_w`) to confirm the corrected form.

use nalgebra::{Matrix5, Vector5};

use crate::body::Body;
use crate::trig::sin_cos;

/// The mass matrix `M(q)` (eq. 2, corrected), kg and kg m and kg m^2 by entry.
///
/// `M` depends on the angles only: `x_A` and `y_A` are cyclic. It is symmetric positive
/// definite for every valid [`Body`] and every pose.
// `#[inline]` on the functions `evaluate` calls: without it they may land in another codegen
// unit of this crate and not be inlined, which costs `evaluate` about 30 % (104 vs 136 ns,
// `cargo bench --bench impact_map`).
#[inline]
pub fn mass_matrix(body: &Body, q: &Vector5<f64>) -> Matrix5<f64> {
    mass_matrix_at(body, &angle_sin_cos(q))
}

/// `(sin, cos)` of `alpha`, `beta` and `gamma` ([`sin_cos`]).
#[inline]
pub(crate) fn angle_sin_cos(q: &Vector5<f64>) -> [(f64, f64); 3] {
    [sin_cos(q[2]), sin_cos(q[3]), sin_cos(q[4])]
}

/// [`mass_matrix`] from the angles' sines and cosines ([`angle_sin_cos`]), so that a caller
/// that also needs `sin alpha` and `cos alpha` computes them once.
#[inline]
pub(crate) fn mass_matrix_at(body: &Body, angles: &[(f64, f64); 3]) -> Matrix5<f64> {
    let k = Coefficients::of(body);
    let [(s_a, c_a), (s_b, c_b), (s_g, c_g)] = *angles;
    // sin(a + b) = s_a c_b + c_a s_b; cos(b - g) = c_b c_g + s_b s_g.
    let s_ab = s_a * c_b + c_a * s_b;
    let s_ag = s_a * c_g + c_a * s_g;
    let c_bg = c_b * c_g + s_b * s_g;

    let m11 = k.m11;
    let m13 = k.foot * s_a;
    let m23 = k.foot * c_a;
    let m33 = k.m33;
    let m14 = k.shank * c_b;
    let m24 = k.shank * s_b;
    let m34 = k.l_f_shank * s_ab;
    let m44 = k.m44;
    let m15 = k.thigh * c_g;
    let m25 = k.thigh * s_g;
    let m35 = k.l_f_thigh * s_ag;
    let m45 = k.l_s_thigh * c_bg;
    let m55 = k.m55;

    #[rustfmt::skip]
    let m = Matrix5::new(
        m11, 0.0, m13, m14, m15,
        0.0, m11, m23, m24, m25,
        m13, m23, m33, m34, m35,
        m14, m24, m34, m44, m45,
        m15, m25, m35, m45, m55,
    );
    m
}

/// The pose-independent factors of eq. (2) for one body: `M` is these times sines and cosines
/// of the angles. [`mass_matrix`] and the batched evaluation ([`crate::batch`]) both take them
/// from here, so they multiply the same numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Coefficients {
    /// `M11 = M22 = m_0`.
    pub m11: f64,
    /// `M33 = J_f + l_f^2 m_0 - (2 l_f d_f - d_f^2) m_f`.
    pub m33: f64,
    /// `M44 = J_s + l_s^2 m_bts - (2 l_s d_s - d_s^2) m_s`.
    pub m44: f64,
    /// `M55 = J_t + l_t^2 m_bt - (2 l_t d_t - d_t^2) m_t`.
    pub m55: f64,
    /// `l_f m_0 - d_f m_f` (`M13`, `M23`).
    pub foot: f64,
    /// `d_s m_s - l_s m_bts` (`M14`, `M24`).
    pub shank: f64,
    /// `d_t m_t - l_t m_bt` (`M15`, `M25`).
    pub thigh: f64,
    /// `l_f (d_s m_s - l_s m_bts)` (`M34`).
    pub l_f_shank: f64,
    /// `l_f (d_t m_t - l_t m_bt)` (`M35`).
    pub l_f_thigh: f64,
    /// `-l_s (d_t m_t - l_t m_bt)` (`M45`).
    pub l_s_thigh: f64,
}

impl Coefficients {
    /// The factors of `body`.
    #[inline]
    pub fn of(body: &Body) -> Self {
        let p = body.params();
        let foot = p.l_f * body.m_0 - p.d_f * p.m_f;
        let shank = p.d_s * p.m_s - p.l_s * body.m_bts;
        let thigh = p.d_t * p.m_t - p.l_t * body.m_bt;
        Coefficients {
            m11: body.m_0,
            m33: p.j_f + p.l_f * p.l_f * body.m_0 - (2.0 * p.l_f * p.d_f - p.d_f * p.d_f) * p.m_f,
            m44: p.j_s + p.l_s * p.l_s * body.m_bts - (2.0 * p.l_s * p.d_s - p.d_s * p.d_s) * p.m_s,
            m55: p.j_t + p.l_t * p.l_t * body.m_bt - (2.0 * p.l_t * p.d_t - p.d_t * p.d_t) * p.m_t,
            foot,
            shank,
            thigh,
            l_f_shank: p.l_f * shank,
            l_f_thigh: p.l_f * thigh,
            l_s_thigh: -p.l_s * thigh,
        }
    }
}

/// The mass matrix of the foot-shank leg ([`crate::LegModel::FootShank`]): eq. (2) with the
/// body and the thigh left out (`m_b = m_t = J_t = 0`, so `m_0 = m_s + m_f`, `m_bts = m_s`,
/// `m_bt = 0`) on `[x_A, y_A, alpha, beta]`. `gamma` is not a coordinate of this leg: its row and
/// column are those of the identity, so the matrix stays invertible and `gammadot` couples to
/// nothing (callers zero it before taking a kinetic energy).
pub fn foot_shank_mass_matrix(body: &Body, q: &Vector5<f64>) -> Matrix5<f64> {
    let p = body.params();
    let (s_a, c_a) = sin_cos(q[2]);
    let (s_b, c_b) = sin_cos(q[3]);
    let s_ab = s_a * c_b + c_a * s_b;
    let m_0 = p.m_s + p.m_f;
    let m_bts = p.m_s;
    let foot = p.l_f * m_0 - p.d_f * p.m_f;
    let shank = p.d_s * p.m_s - p.l_s * m_bts;
    let m13 = foot * s_a;
    let m23 = foot * c_a;
    let m33 = p.j_f + p.l_f * p.l_f * m_0 - (2.0 * p.l_f * p.d_f - p.d_f * p.d_f) * p.m_f;
    let m14 = shank * c_b;
    let m24 = shank * s_b;
    let m34 = p.l_f * shank * s_ab;
    let m44 = p.j_s + p.l_s * p.l_s * m_bts - (2.0 * p.l_s * p.d_s - p.d_s * p.d_s) * p.m_s;
    #[rustfmt::skip]
    let m = Matrix5::new(
        m_0, 0.0, m13, m14, 0.0,
        0.0, m_0, m23, m24, 0.0,
        m13, m23, m33, m34, 0.0,
        m14, m24, m34, m44, 0.0,
        0.0, 0.0, 0.0, 0.0, 1.0,
    );
    m
}

/// Kinetic energy `T = 1/2 qdot^T M qdot`, joules.
#[inline]
pub fn kinetic_energy(m: &Matrix5<f64>, qdot: &Vector5<f64>) -> f64 {
    0.5 * qdot.dot(&(m * qdot))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_and_positive_definite() {
        let body = Body::table_1();
        for q in [
            Vector5::zeros(),
            Vector5::new(0.0, 0.0, 0.4, 0.3, 0.1),
            Vector5::new(1.0, -2.0, -1.2, 2.9, -3.0),
        ] {
            let m = mass_matrix(&body, &q);
            assert_eq!(m, m.transpose());
            let eig = m.symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{eig}");
        }
    }

    #[test]
    fn translation_block_is_total_mass() {
        let body = Body::table_1();
        let m = mass_matrix(&body, &Vector5::new(0.0, 0.0, 0.3, 0.2, 0.1));
        assert_eq!(m[(0, 0)], 72.96);
        assert_eq!(m[(1, 1)], 72.96);
        assert_eq!(m[(0, 1)], 0.0);
    }

    #[test]
    fn moving_the_whole_body_straight_down_gives_its_weight_times_speed_squared() {
        // qdot = [0, -1, 0, 0, 0]: every point moves at 1 m/s, T = m_0 / 2.
        let body = Body::table_1();
        let m = mass_matrix(&body, &Vector5::new(0.0, 0.0, 0.2, -0.1, 0.3));
        let t = kinetic_energy(&m, &Vector5::new(0.0, -1.0, 0.0, 0.0, 0.0));
        assert!((t - 72.96 / 2.0).abs() < 1e-12);
    }
}
