//! The impact map: post-impact velocities, CMSKE, effective mass, critical friction and the
//! contact impulse, eq. (6)-(13).
//!
//! With `M = M(q)` (eq. 2) and `Phi = Phi_q(q, s)` (eq. 4), the touchdown is a perfectly
//! inelastic, no-slip, instantaneous impact (eq. 6): `M (qdot+ - qdot-) = Phi^T Lambda`. Let
//!
//! ```text
//! W      = M^-1 Phi^T                (5x2, Cholesky solve with M)
//! A      = Phi M^-1 Phi^T = Phi W    (2x2 SPD, the inverse of the contact-space mass)
//! Phi^+  = W A^-1                    (eq. 10, Cholesky solve with A)
//! P_c    = Phi^+ Phi,  P_a = I - P_c (eq. 8-9)
//! qdot+  = P_a qdot-                 (eq. 7)
//! Lambda = -A^-1 Phi qdot-           (contact impulse, [tangential, normal], N s)
//! T      = 1/2 qdot-^T M qdot-,  T+ = 1/2 qdot+^T M qdot+
//! T_c    = 1/2 qdot-^T P_c^T M P_c qdot-   (CMSKE, eq. 13) = T - T+
//! M_e    = P_c^T M P_c,  m_e = (M_e)_22      (effective mass, section 3.3)
//! mu_c   = |A_nt / A_nn| = |Phi_n M^-1 Phi_t^T / Phi_n M^-1 Phi_n^T|   (eq. 12)
//! ```
//!
//! No explicit inverse is formed; everything is fixed-size and on the stack.

use nalgebra::{Matrix2, Matrix2x5, Matrix5, Vector2, Vector5};

use super::body::Body;
use super::contact::{NORMAL, TANGENTIAL, constraint_jacobian};
use super::error::{TouchdownError, TouchdownField};
use super::mass_matrix::{kinetic_energy, mass_matrix};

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
/// `P_c` and `A = Phi M^-1 Phi^T` (eq. 9-10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactMap {
    /// Mass matrix `M(q)`.
    pub mass_matrix: Matrix5<f64>,
    /// Constraint Jacobian `Phi_q`.
    pub constraint_jacobian: Matrix2x5<f64>,
    /// `A = Phi_q M^-1 Phi_q^T`, the inverse mass seen by the contact point.
    pub contact_compliance: Matrix2<f64>,
    /// Dynamically consistent pseudo-inverse `Phi^+ = M^-1 Phi^T A^-1` (eq. 10).
    pub pseudo_inverse: nalgebra::Matrix5x2<f64>,
    /// `P_c = Phi^+ Phi_q` (eq. 9).
    pub constrained_projection: Matrix5<f64>,
}

impl ImpactMap {
    /// Builds the impact map at pose `q` for strike index `strike_index` (assumed validated).
    pub fn new(body: &Body, q: &Vector5<f64>, strike_index: f64) -> Result<Self, TouchdownError> {
        let m = mass_matrix(body, q);
        let phi = constraint_jacobian(body, q, strike_index);
        let chol_m = m
            .cholesky()
            .ok_or(TouchdownError::NotPositiveDefinite("the mass matrix M"))?;
        let w = chol_m.solve(&phi.transpose()); // M^-1 Phi^T
        let a = phi * w; // Phi M^-1 Phi^T
        let chol_a = a
            .cholesky()
            .ok_or(TouchdownError::NotPositiveDefinite("Phi M^-1 Phi^T"))?;
        // Phi^+ = W A^-1 = (A^-1 W^T)^T since A is symmetric.
        let pseudo_inverse = chol_a.solve(&w.transpose()).transpose();
        Ok(ImpactMap {
            mass_matrix: m,
            constraint_jacobian: phi,
            contact_compliance: a,
            pseudo_inverse,
            constrained_projection: pseudo_inverse * phi,
        })
    }

    /// Critical friction coefficient `mu_c = |A_nt / A_nn|` (eq. 12).
    pub fn critical_friction(&self) -> f64 {
        let a = &self.contact_compliance;
        (a[(NORMAL, TANGENTIAL)] / a[(NORMAL, NORMAL)]).abs()
    }
}

/// Evaluates one touchdown: the single entry point shared by `footstrike eval`, the daemon and
/// the sweeps.
///
/// Errors: non-finite inputs, a strike index outside `[0, 1]`, zero pre-impact kinetic energy
/// (the ratio `T_c/T` is undefined), or inputs so large that the result overflows.
///
/// ```
/// use footstrike::model::{Body, Touchdown, evaluate};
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
        return Err(TouchdownError::Overflow {
            quantity: "the kinetic energy T",
        });
    }
    if t < f64::MIN_POSITIVE {
        return Err(TouchdownError::ZeroKineticEnergy);
    }

    let constrained_velocity = map.constrained_projection * qdot; // P_c qdot-
    let qdot_plus = qdot - constrained_velocity;
    let cmske = kinetic_energy(m, &constrained_velocity);
    let kinetic_energy_after = kinetic_energy(m, &qdot_plus);
    // Lambda = -A^-1 Phi qdot- = -(Phi^+)^T M qdot-, since (Phi^+)^T M = A^-1 Phi.
    let impulse = -(map.pseudo_inverse.transpose() * (m * qdot));
    let p_c = &map.constrained_projection;
    let effective_mass_matrix = p_c.transpose() * m * p_c;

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
        && report.cmske.is_finite()
        && report.impulse.iter().all(|x| x.is_finite())
        && report.critical_friction.is_finite())
    {
        return Err(TouchdownError::Overflow {
            quantity: "the impact result",
        });
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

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
