//! The ground-contact constraint `phi(q, s)` and its Jacobian `Phi_q`, eq. (3), (4) and (11).
//!
//! At touchdown the contact point `O = A + (1 - s) l_f u_f` is pinned to the ground at the
//! origin (no slip, assumption iii):
//!
//! ```text
//! phi(q, s) = [ x_A - (1 - s) l_f cos alpha ]   [ phi_t ]   (tangential, x)
//!             [ y_A + (1 - s) l_f sin alpha ] = [ phi_n ]   (normal, y)
//!
//! Phi_q = d phi / d q = [ 1  0  (1 - s) l_f sin alpha  0  0 ]   (Phi_t)
//!                       [ 0  1  (1 - s) l_f cos alpha  0  0 ]   (Phi_n)
//! ```

use nalgebra::{Matrix2x5, Vector2, Vector5};

use crate::body::Body;
use crate::trig::sin_cos;

/// Row of `Phi_q` (and of `phi`, and of the impulse) in the tangential direction, `x`.
pub const TANGENTIAL: usize = 0;
/// Row of `Phi_q` (and of `phi`, and of the impulse) in the normal direction, `y`.
pub const NORMAL: usize = 1;

/// The constraint vector `phi(q, s)` of eq. (3), metres: the position of the contact point O.
/// It is zero when O is at the origin.
pub fn constraint(body: &Body, q: &Vector5<f64>, strike_index: f64) -> Vector2<f64> {
    let r = (1.0 - strike_index) * body.params().l_f;
    let (s_a, c_a) = sin_cos(q[2]);
    Vector2::new(q[0] - r * c_a, q[1] + r * s_a)
}

/// The constraint Jacobian `Phi_q = d phi / d q` of eq. (4); row [`TANGENTIAL`] then row
/// [`NORMAL`] (eq. 11).
#[inline]
pub fn constraint_jacobian(body: &Body, q: &Vector5<f64>, strike_index: f64) -> Matrix2x5<f64> {
    constraint_jacobian_at(body, sin_cos(q[2]), strike_index)
}

/// [`constraint_jacobian`] from `(sin alpha, cos alpha)`.
#[inline]
pub(crate) fn constraint_jacobian_at(
    body: &Body,
    (s_a, c_a): (f64, f64),
    strike_index: f64,
) -> Matrix2x5<f64> {
    let r = (1.0 - strike_index) * body.params().l_f;
    #[rustfmt::skip]
    let jac = Matrix2x5::new(
        1.0, 0.0, r * s_a, 0.0, 0.0,
        0.0, 1.0, r * c_a, 0.0, 0.0,
    );
    jac
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::contact_point;

    #[test]
    fn constraint_is_the_contact_point() {
        let body = Body::table_1();
        let q = Vector5::new(0.21, 0.03, 0.4, 0.2, 0.1);
        for s in [0.0, 0.3, 1.0] {
            assert!((constraint(&body, &q, s) - contact_point(&body, &q, s)).norm() < 1e-15);
        }
    }

    #[test]
    fn jacobian_matches_central_differences_of_the_constraint() {
        let body = Body::table_1();
        let q = Vector5::new(0.21, 0.03, 0.4, 0.2, 0.1);
        let s = 0.37;
        let jac = constraint_jacobian(&body, &q, s);
        let h = 1e-6;
        for j in 0..5 {
            let mut qp = q;
            let mut qm = q;
            qp[j] += h;
            qm[j] -= h;
            let col = (constraint(&body, &qp, s) - constraint(&body, &qm, s)) / (2.0 * h);
            assert!((col - jac.column(j)).norm() < 1e-9, "column {j}");
        }
    }
}
