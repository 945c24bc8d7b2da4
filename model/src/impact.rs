//! The impact map: post-impact velocities, CMSKE, effective mass, critical friction and the
//! contact impulse, eq. (6)-(13).
//!
//! With `M = M(q)` (eq. 2) and `Phi = Phi_q(q, s)` (eq. 4), the touchdown is a perfectly
//! inelastic, no-slip, instantaneous impact (eq. 6): `M (qdot+ - qdot-) = Phi^T Lambda`. In the
//! paper's terms
//!
//! ```text
//! A      = Phi M^-1 Phi^T            (2x2 SPD, the inverse of the contact-space mass)
//! Phi^+  = M^-1 Phi^T A^-1           (eq. 10)
//! P_c    = Phi^+ Phi,  P_a = I - P_c (eq. 8-9)
//! qdot+  = P_a qdot-                 (eq. 7)
//! Lambda = -A^-1 Phi qdot-           (contact impulse, [tangential, normal], N s)
//! T      = 1/2 qdot-^T M qdot-,  T+ = 1/2 qdot+^T M qdot+
//! T_c    = 1/2 qdot-^T P_c^T M P_c qdot-   (CMSKE, eq. 13) = T - T+
//! M_e    = P_c^T M P_c,  m_e = (M_e)_22      (effective mass, section 3.3)
//! mu_c   = |A_nt / A_nn| = |Phi_n M^-1 Phi_t^T / Phi_n M^-1 Phi_n^T|   (eq. 12)
//! ```
//!
//! ## How it is computed: contact-point coordinates
//!
//! `Phi = [I_2 | c | 0 0]` with `c = (1 - s) l_f (sin alpha, cos alpha)` (eq. 4). Take the
//! contact point O instead of the toe as the first two coordinates,
//! `z = [x_O, y_O, alpha, beta, gamma]`, `qdot = G zdot` with `G = I - u e_3^T`,
//! `u = (c, 0, 0, 0)`. Then `Phi G = [I_2 | 0]`: the constraint fixes the first two `z`
//! coordinates (c) and leaves the three angles (f) free. With `M_z = G^T M G` in blocks
//! `[[M_cc, M_cf], [M_fc, M_ff]]` and `X = M_ff^-1 M_fc` (one `L D L^T` (Cholesky) solve of the
//! 3x3 SPD block, two right-hand sides), block elimination gives, without any explicit inverse:
//!
//! ```text
//! S     = A^-1 = M_cc - M_cf X      (contact-space mass, 2x2 SPD: Schur complement)
//! Phi^+ = G [I_2; -X]               (since Phi^+ = G M_z^-1 Phi_z^T A^-1)
//! Lambda = -S Phi qdot-,   P_c qdot- = Phi^+ Phi qdot-
//! T_c   = 1/2 (Phi qdot-)^T S (Phi qdot-),   M_e = P_c^T M P_c = Phi^T S Phi,  m_e = S_nn
//! ```
//!
//! `M` is SPD exactly when `M_ff` and `S` are (`M_z` is congruent to `M`), so the two
//! factorisations also check that. Everything is fixed-size and on the stack (no heap
//! allocation); `model/tests/model/impact_invariants.rs` checks every identity above against explicit
//! inverses and an LU solve of the KKT system.

use nalgebra::{Matrix2, Matrix2x5, Matrix5, Vector2, Vector5};

use crate::body::Body;
use crate::contact::{NORMAL, TANGENTIAL, constraint_jacobian_at};
use crate::error::{TouchdownError, TouchdownField};
use crate::mass_matrix::{angle_sin_cos, kinetic_energy, mass_matrix_at};

/// One touchdown: the pose, the pre-impact velocities and where the foot meets the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touchdown {
    /// Generalised coordinates `q = [x_A, y_A, alpha, beta, gamma]`: metres and radians.
    pub q: Vector5<f64>,
    /// Pre-impact generalised velocities `qdot-`: m/s and rad/s, in the order of `q`.
    pub qdot: Vector5<f64>,
    /// Strike index `s` in `[0, 1]`: 0 heel (O = B), 1 toe (O = A).
    pub strike_index: f64,
}

impl Touchdown {
    /// A touchdown from plain arrays (the order of `q`).
    pub fn new(q: [f64; 5], qdot: [f64; 5], strike_index: f64) -> Self {
        Touchdown {
            q: Vector5::from(q),
            qdot: Vector5::from(qdot),
            strike_index,
        }
    }

    /// Checks that every value is finite and the strike index lies in `[0, 1]`.
    #[inline]
    pub fn validate(&self) -> Result<(), TouchdownError> {
        if !self.strike_index.is_finite() {
            return Err(TouchdownError::StrikeIndexNotFinite(self.strike_index));
        }
        if !(0.0..=1.0).contains(&self.strike_index) {
            return Err(TouchdownError::StrikeIndexOutOfRange(self.strike_index));
        }
        for (field, v) in [
            (TouchdownField::Q, &self.q),
            (TouchdownField::Qdot, &self.qdot),
        ] {
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(TouchdownError::NotFinite {
                    field,
                    index,
                    value: v[index],
                });
            }
        }
        Ok(())
    }
}

/// Everything the model says about one touchdown. SI units throughout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactReport {
    /// Post-impact generalised velocities `qdot+ = P_a qdot-` (eq. 7), m/s and rad/s.
    pub qdot_plus: Vector5<f64>,
    /// Pre-impact kinetic energy `T`, J.
    pub kinetic_energy: f64,
    /// Post-impact kinetic energy `T+`, J.
    pub kinetic_energy_after: f64,
    /// Constrained motion space kinetic energy (CMSKE) `T_c` (eq. 13), J: the energy the
    /// impact absorbs, `T - T+`.
    pub cmske: f64,
    /// `T_c / T`, dimensionless, in `[0, 1]`.
    pub cmske_ratio: f64,
    /// Effective mass matrix `M_e = P_c^T M P_c`.
    pub effective_mass_matrix: Matrix5<f64>,
    /// The paper's effective mass `m_e = (M_e)_22`, the `y_A` diagonal entry, kg.
    pub effective_mass: f64,
    /// Critical friction coefficient `mu_c` (eq. 12): the least Coulomb coefficient for which
    /// the foot does not slip. Depends on the pose and strike index only.
    pub critical_friction: f64,
    /// Contact impulse `Lambda = [tangential, normal]`, N s, with
    /// `M (qdot+ - qdot-) = Phi_q^T Lambda`.
    pub impulse: Vector2<f64>,
    /// Projection onto the constrained motion space, `P_c = Phi^+ Phi_q` (eq. 9).
    pub constrained_projection: Matrix5<f64>,
}

impl ImpactReport {
    /// The ratio `|Lambda_t / Lambda_n|` this touchdown's impulse actually needs from friction,
    /// or `None` when the normal impulse is zero. Unlike `mu_c` it depends on the velocities.
    pub fn impulse_friction_ratio(&self) -> Option<f64> {
        let n = self.impulse[NORMAL];
        (n != 0.0).then(|| (self.impulse[TANGENTIAL] / n).abs())
    }
}

/// The touchdown-independent part of the impact map at one pose: `M`, `Phi_q`, `Phi^+`,
/// `P_c`, `A = Phi M^-1 Phi^T` and its inverse (eq. 9-10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactMap {
    /// Mass matrix `M(q)`.
    pub mass_matrix: Matrix5<f64>,
    /// Constraint Jacobian `Phi_q`.
    pub constraint_jacobian: Matrix2x5<f64>,
    /// `A = Phi_q M^-1 Phi_q^T`, the inverse mass seen by the contact point.
    pub contact_compliance: Matrix2<f64>,
    /// `S = A^-1`, the mass seen by the contact point (kg), `[tangential, normal]` rows.
    pub contact_mass: Matrix2<f64>,
    /// Dynamically consistent pseudo-inverse `Phi^+ = M^-1 Phi^T A^-1` (eq. 10).
    pub pseudo_inverse: nalgebra::Matrix5x2<f64>,
    /// `P_c = Phi^+ Phi_q` (eq. 9).
    pub constrained_projection: Matrix5<f64>,
}

impl ImpactMap {
    /// Builds the impact map at pose `q` for strike index `strike_index` (assumed validated),
    /// in contact-point coordinates (see the module documentation).
    ///
    /// Errors with [`TouchdownError::NotPositiveDefinite`] when `M` (its angle block `M_ff`)
    /// or `A` (through `S = A^-1`) is not numerically positive definite.
    #[inline]
    pub fn new(body: &Body, q: &Vector5<f64>, strike_index: f64) -> Result<Self, TouchdownError> {
        // One sin_cos per angle, shared by M and Phi.
        let angles = angle_sin_cos(q);
        let m = mass_matrix_at(body, &angles);
        let phi = constraint_jacobian_at(body, angles[0], strike_index);
        let (c0, c1) = (phi[(0, 2)], phi[(1, 2)]);

        // M_z = G^T M G differs from M only in row/column 2 (alpha): with v = M u,
        // M_z[i][2] = M[i][2] - v_i (i != 2), M_z[2][2] = M[2][2] - 2 v_2 + u.v.
        let v = |i: usize| c0 * m[(i, 0)] + c1 * m[(i, 1)];
        let (v0, v1, v2) = (v(0), v(1), v(2));
        // Free block M_ff (alpha, beta, gamma), lower triangle.
        let f00 = m[(2, 2)] - 2.0 * v2 + c0 * v0 + c1 * v1;
        let f10 = m[(3, 2)] - v(3);
        let f20 = m[(4, 2)] - v(4);
        let (f11, f21, f22) = (m[(3, 3)], m[(4, 3)], m[(4, 4)]);
        // Coupling M_fc: rows alpha, beta, gamma; columns x_O, y_O.
        let coupling = [
            [m[(0, 2)] - v0, m[(1, 2)] - v1],
            [m[(0, 3)], m[(1, 3)]],
            [m[(0, 4)], m[(1, 4)]],
        ];

        // M_ff = L D L^T (L unit lower triangular): three divisions, no square roots, and
        // every later step multiplies by the reciprocal pivots.
        let not_pd = TouchdownError::NotPositiveDefinite("the mass matrix M");
        let d0 = f00;
        if !positive(d0) {
            return Err(not_pd);
        }
        let r0 = 1.0 / d0;
        let l10 = f10 * r0;
        let l20 = f20 * r0;
        let d1 = f11 - l10 * f10;
        if !positive(d1) {
            return Err(not_pd);
        }
        let r1 = 1.0 / d1;
        let e21 = f21 - l20 * f10; // l21 d1
        let l21 = e21 * r1;
        let d2 = f22 - l20 * f20 - l21 * e21;
        if !positive(d2) {
            return Err(not_pd);
        }
        let r2 = 1.0 / d2;

        // X = M_ff^-1 M_fc, one column at a time: L y = b, then L^T x = D^-1 y.
        let mut x = [[0.0; 2]; 3];
        for k in 0..2 {
            let y0 = coupling[0][k];
            let y1 = coupling[1][k] - l10 * y0;
            let y2 = coupling[2][k] - l20 * y0 - l21 * y1;
            let x2 = y2 * r2;
            let x1 = y1 * r1 - l21 * x2;
            let x0 = y0 * r0 - l10 * x1 - l20 * x2;
            x[0][k] = x0;
            x[1][k] = x1;
            x[2][k] = x2;
        }

        // S = M_cc - M_cf X (symmetric; M_cc is the toe/contact translation block of M).
        let cx = |a: usize, b: usize| (0..3).map(|r| coupling[r][a] * x[r][b]).sum::<f64>();
        let s00 = m[(0, 0)] - cx(0, 0);
        let s01 = m[(0, 1)] - cx(0, 1);
        let s11 = m[(1, 1)] - cx(1, 1);
        let det = s00 * s11 - s01 * s01;
        if !(positive(s00) && positive(det)) {
            return Err(TouchdownError::NotPositiveDefinite("Phi M^-1 Phi^T"));
        }
        let contact_mass = Matrix2::new(s00, s01, s01, s11);
        let contact_compliance = Matrix2::new(s11, -s01, -s01, s00) / det;

        // Phi^+ = G [I_2; -X]: rows 2-4 are -X, rows 0-1 are I_2 + c X_alpha.
        #[rustfmt::skip]
        let pseudo_inverse = nalgebra::Matrix5x2::new(
            1.0 + c0 * x[0][0], c0 * x[0][1],
            c1 * x[0][0],       1.0 + c1 * x[0][1],
            -x[0][0],           -x[0][1],
            -x[1][0],           -x[1][1],
            -x[2][0],           -x[2][1],
        );
        // P_c = Phi^+ Phi = [Phi^+ | Phi^+ c | 0 0].
        let mut constrained_projection = Matrix5::zeros();
        for r in 0..5 {
            let (p0, p1) = (pseudo_inverse[(r, 0)], pseudo_inverse[(r, 1)]);
            constrained_projection[(r, 0)] = p0;
            constrained_projection[(r, 1)] = p1;
            constrained_projection[(r, 2)] = p0 * c0 + p1 * c1;
        }
        Ok(ImpactMap {
            mass_matrix: m,
            constraint_jacobian: phi,
            contact_compliance,
            contact_mass,
            pseudo_inverse,
            constrained_projection,
        })
    }

    /// Critical friction coefficient `mu_c = |A_nt / A_nn|` (eq. 12).
    #[inline]
    pub fn critical_friction(&self) -> f64 {
        let a = &self.contact_compliance;
        (a[(NORMAL, TANGENTIAL)] / a[(NORMAL, NORMAL)]).abs()
    }
}

/// `x > 0`, false for NaN: the pivot test of the factorisations.
#[inline]
fn positive(x: f64) -> bool {
    x > 0.0
}

/// Evaluates one touchdown: the single entry point shared by `footstrike eval`, the daemon and
/// the sweeps.
///
/// Errors: non-finite inputs, a strike index outside `[0, 1]`, zero pre-impact kinetic energy
/// (the ratio `T_c/T` is undefined), or inputs so large that the result overflows.
///
/// ```
/// use footstrike_model::{Body, Touchdown, evaluate};
/// // Extended knee, horizontal foot, heel strike, straight down at 1 m/s (Fig. 5).
/// let td = Touchdown::new([0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.0], 0.0);
/// let report = evaluate(&Body::table_1(), &td).unwrap();
/// assert!(report.cmske_ratio > 0.95);
/// ```
pub fn evaluate(body: &Body, touchdown: &Touchdown) -> Result<ImpactReport, TouchdownError> {
    touchdown.validate()?;
    let map = ImpactMap::new(body, &touchdown.q, touchdown.strike_index)?;
    let m = &map.mass_matrix;
    let qdot = &touchdown.qdot;

    let t = kinetic_energy(m, qdot);
    if !t.is_finite() {
        return Err(overflow("the kinetic energy T", qdot));
    }
    if t < f64::MIN_POSITIVE {
        return Err(TouchdownError::ZeroKineticEnergy);
    }

    let phi = &map.constraint_jacobian;
    let s = &map.contact_mass;
    let g = phi * qdot; // velocity of the contact point before the impact
    let s_g = s * g;
    // Lambda = -A^-1 Phi qdot- = -S Phi qdot-.
    let impulse = -s_g;
    let constrained_velocity = map.pseudo_inverse * g; // P_c qdot- = Phi^+ Phi qdot-
    let qdot_plus = qdot - constrained_velocity;
    // T_c = 1/2 qdot-^T P_c^T M P_c qdot- = 1/2 g^T S g. 0 <= T_c <= T holds exactly (P_c is an
    // M-orthogonal projection); clamping removes rounding excursions of a few ulps that would
    // otherwise put T_c/T just above 1 when the velocity lies (almost) entirely in the
    // constrained space.
    let cmske = (0.5 * g.dot(&s_g)).clamp(0.0, t);
    let kinetic_energy_after = kinetic_energy(m, &qdot_plus).max(0.0);
    // M_e = P_c^T M P_c = Phi^T A^-1 Phi = Phi^T S Phi.
    let effective_mass_matrix = phi.transpose() * s * phi;

    let report = ImpactReport {
        qdot_plus,
        kinetic_energy: t,
        kinetic_energy_after,
        cmske,
        cmske_ratio: cmske / t,
        effective_mass_matrix,
        effective_mass: effective_mass_matrix[(1, 1)],
        critical_friction: map.critical_friction(),
        impulse,
        constrained_projection: map.constrained_projection,
    };
    if !(report.qdot_plus.iter().all(|x| x.is_finite())
        && report.kinetic_energy_after.is_finite()
        && report.cmske.is_finite()
        && report.impulse.iter().all(|x| x.is_finite())
        && report.critical_friction.is_finite())
    {
        return Err(overflow("the impact result", qdot));
    }
    Ok(report)
}

/// The overflow error, naming the velocity component of largest magnitude.
pub(crate) fn overflow(quantity: &'static str, qdot: &Vector5<f64>) -> TouchdownError {
    let index = qdot.iamax();
    TouchdownError::Overflow {
        quantity,
        index,
        value: qdot[index],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::constraint_jacobian;
    use crate::mass_matrix::mass_matrix;

    fn deg(x: f64) -> f64 {
        x.to_radians()
    }

    #[test]
    fn energy_balance_and_constraint_hold() {
        let body = Body::table_1();
        let td = Touchdown::new(
            [0.0, 0.0, deg(10.0), deg(12.0), deg(20.0)],
            [4.0, -1.0, 2.0, -3.0, 1.0],
            0.4,
        );
        let r = evaluate(&body, &td).unwrap();
        assert!((r.kinetic_energy - r.kinetic_energy_after - r.cmske).abs() < 1e-10);
        let phi = constraint_jacobian(&body, &td.q, td.strike_index);
        assert!((phi * r.qdot_plus).norm() < 1e-12);
        let m = mass_matrix(&body, &td.q);
        let lhs = m * (r.qdot_plus - td.qdot);
        assert!((lhs - phi.transpose() * r.impulse).norm() < 1e-10);
    }

    #[test]
    fn vertical_drop_needs_no_friction_and_pushes_up() {
        let body = Body::table_1();
        let td = Touchdown::new([0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.0], 0.0);
        let r = evaluate(&body, &td).unwrap();
        assert!(r.impulse[NORMAL] > 0.0, "the ground pushes up");
        assert!((r.cmske - 0.5 * r.effective_mass).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_touchdowns() {
        let body = Body::table_1();
        let ok = Touchdown::new([0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.0], 0.5);
        let cases = [
            (
                Touchdown {
                    strike_index: 1.5,
                    ..ok
                },
                "strike_index = 1.5",
            ),
            (
                Touchdown {
                    strike_index: -0.1,
                    ..ok
                },
                "strike_index = -0.1",
            ),
            (
                Touchdown {
                    strike_index: f64::NAN,
                    ..ok
                },
                "strike_index = NaN",
            ),
            (
                Touchdown::new([0.0, 0.0, f64::NAN, 0.0, 0.0], ok.qdot.into(), 0.5),
                "q[2] (alpha) = NaN",
            ),
            (
                Touchdown::new(ok.q.into(), [0.0, f64::INFINITY, 0.0, 0.0, 0.0], 0.5),
                "qdot[1] (dy_A/dt) = inf",
            ),
            (
                Touchdown::new([0.0; 5], [0.0; 5], 0.5),
                "kinetic energy T is 0",
            ),
            (
                Touchdown::new([0.0; 5], [1e200, 0.0, 0.0, 0.0, 0.0], 0.5),
                "too large",
            ),
        ];
        for (td, expected) in cases {
            let msg = evaluate(&body, &td).unwrap_err().to_string();
            assert!(
                msg.contains(expected),
                "{msg:?} should contain {expected:?}"
            );
        }
    }
}
