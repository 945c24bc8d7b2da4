//! The generalised impact map: locked joints, restitution, friction-limited sliding and the
//! foot-shank leg, with the paper's model (eq. 6-13) as its special case.
//!
//! **Locked joints.** A joint locked for the impact carries an impulsive moment so that its
//! relative angular velocity does not jump. With the segments' angular velocities `-alphadot`
//! (foot), `betadot` (shank), `gammadot` (thigh) (`docs/model.md`), a locked ankle keeps
//! `alphadot + betadot` and a locked knee keeps `betadot - gammadot`: rows
//! `j_ankle = [0, 0, 1, 1, 0]` and `j_knee = [0, 0, 0, 1, -1]` of `J`, with
//!
//! ```text
//! M (qdot+ - qdot-) = Phi^T Lambda + J^T mu,     J (qdot+ - qdot-) = 0
//! ```
//!
//! `mu` are the joint impulses (N m s). Eliminating them leaves the contact with the
//! constrained inverse mass `W = M^-1 - M^-1 J^T (J M^-1 J^T)^-1 J M^-1` (`J W = 0`, `W M W = W`;
//! computed one locked row at a time, `W <- W - W j j^T W / (j^T W j)`), so every formula of
//! the paper holds with `W` in place of `M^-1`:
//!
//! ```text
//! A = Phi W Phi^T,  S = A^-1,  Lambda_c = -S Phi qdot-,  qdot+ = qdot- + W Phi^T Lambda
//! m_e = S_nn,  mu_c = |A_nt / A_nn|  (eq. 12),  M_e = Phi^T S Phi,  P_c = W Phi^T S Phi
//! ```
//!
//! `m_e` keeps the paper's meaning: twice the energy the plastic, sticking impact absorbs for a
//! pre-impact velocity of `ydot_A = -1 m/s` alone. In general `T_c = T - T+`; the energy
//! balance is `T+ - T = 1/2 (qdot+ + qdot-)^T (Phi^T Lambda + J^T mu)`, so the joint impulse
//! does work `mu . J qdot-` when a locked joint was turning before the impact: `T+ <= T` holds
//! for locked joints at rest relative to each other (and always for free ones).
//!
//! **Restitution** (Poisson's hypothesis). Compression ends with the plastic impulse
//! `Lambda_c`; restitution adds the normal impulse `e Lambda_c,n` with the tangential impulse
//! `k e Lambda_c,n`, `k = -A_tn / A_tt`, that keeps the contact from slipping. The restitution
//! phase gains at most `e^2` times the compression's loss (the tangential choice minimises
//! `Lambda^T A Lambda` at fixed normal impulse), so `T+ <= T`.
//!
//! **Friction.** `friction_needed = |Lambda_t / Lambda_n|` of the sticking impulse (unlike
//! `mu_c` it depends on the velocities). With a floor coefficient `mu`, a touchdown whose need
//! is within `mu` (and, with restitution, whose restitution phase can stick, `|k| <= mu`) gets
//! the sticking result exactly; otherwise the contact slides during the impact by Coulomb's
//! law ([`crate::friction`]).
//!
//! **Foot-shank leg.** [`LegModel::FootShank`] keeps the foot and the shank of the paper's leg
//! and leaves out the thigh and the body: its mass matrix is eq. (2) with `m_b = m_t = J_t = 0`
//! on `[x_A, y_A, alpha, beta]`; `gamma` is not a coordinate of it, so `gammadot` passes
//! through unchanged and is not counted in `T`.

use nalgebra::{Matrix2, RowVector5, Vector2};

use crate::body::Body;
use crate::contact::{NORMAL, TANGENTIAL, constraint_jacobian};
use crate::error::TouchdownError;
use crate::friction::sliding_impact;
use crate::impact::{ImpactReport, Touchdown, evaluate, overflow};
use crate::mass_matrix::{foot_shank_mass_matrix, kinetic_energy, mass_matrix};
use crate::options::{ImpactOptions, LegModel};

/// What a variant of the model says about one touchdown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VariantReport {
    /// The paper's quantities for this variant: `qdot_plus`, `T`, `T+`, `T_c = T - T+`,
    /// `T_c/T`, `M_e`, `m_e`, `mu_c`, the total contact impulse and `P_c` (see the module
    /// docs for their meaning with locked joints).
    pub report: ImpactReport,
    /// `|Lambda_t / Lambda_n|` of the sticking impulse: the least floor friction with which the
    /// foot sticks at these velocities. `None` when the sticking impulse does not press the
    /// foot on the ground (`Lambda_n <= 0`): no friction is enough.
    pub friction_needed: Option<f64>,
    /// Impulsive moments of the locked joints `[ankle, knee]`, N m s; 0 where free.
    pub joint_impulse: Vector2<f64>,
    /// Whether the contact slid during the impact.
    pub slid: bool,
    /// Tangential velocity of the contact point after the impact, m/s; 0 when it stuck.
    pub slip_velocity: f64,
}

/// The rows of the locked joints: ankle keeps `alphadot + betadot`, knee `betadot - gammadot`.
pub const ANKLE_ROW: [f64; 5] = [0.0, 0.0, 1.0, 1.0, 0.0];
/// See [`ANKLE_ROW`].
pub const KNEE_ROW: [f64; 5] = [0.0, 0.0, 0.0, 1.0, -1.0];

/// Evaluates one touchdown with a variant of the model. With [`ImpactOptions::PAPER`] the
/// report is exactly [`evaluate`]'s; so it is whenever the variant reduces to the paper's case
/// (free joints, full leg, plastic contact, and a floor friction at least the need).
pub fn evaluate_with(
    body: &Body,
    touchdown: &Touchdown,
    options: &ImpactOptions,
) -> Result<VariantReport, TouchdownError> {
    options.validate()?;
    if starts_from_the_paper(options) {
        let report = evaluate(body, touchdown)?;
        return with_paper_report(body, touchdown, options, report);
    }
    touchdown.validate()?;
    let (ankle, knee) = options.locked_rows();
    general(body, touchdown, options, ankle, knee)
}

/// Whether [`evaluate_with`] starts from the paper's report ([`evaluate`]): free joints, the
/// full leg and a plastic contact (`e = 0`), whatever the friction.
pub(crate) fn starts_from_the_paper(options: &ImpactOptions) -> bool {
    let (ankle, knee) = options.locked_rows();
    !ankle && !knee && options.leg == LegModel::Full && options.restitution == 0.0
}

/// The rest of [`evaluate_with`] for options that [`starts_from_the_paper`], given
/// `report = evaluate(body, touchdown)`: the sticking impulse's friction need
/// `|Lambda_t / Lambda_n|`, and the paper's result when the floor's friction covers it;
/// otherwise the sliding impact of the general map.
///
/// Inlined (the batch calls it for every touchdown, and only a few fields of the report are
/// read by most callers); the sliding impact is out of line.
#[inline]
pub(crate) fn with_paper_report(
    body: &Body,
    touchdown: &Touchdown,
    options: &ImpactOptions,
    report: ImpactReport,
) -> Result<VariantReport, TouchdownError> {
    let need = friction_ratio(&report.impulse);
    let sticks = match options.friction {
        None => true,
        Some(mu) => need.is_some_and(|f| f <= mu),
    };
    if sticks {
        return Ok(VariantReport {
            report,
            friction_needed: need,
            joint_impulse: Vector2::zeros(),
            slid: false,
            slip_velocity: 0.0,
        });
    }
    slides(body, touchdown, options)
}

/// The sliding impact of [`with_paper_report`]: the general map with the touchdown's friction.
#[cold]
#[inline(never)]
fn slides(
    body: &Body,
    touchdown: &Touchdown,
    options: &ImpactOptions,
) -> Result<VariantReport, TouchdownError> {
    touchdown.validate()?;
    let (ankle, knee) = options.locked_rows();
    general(body, touchdown, options, ankle, knee)
}

#[inline]
fn friction_ratio(impulse: &Vector2<f64>) -> Option<f64> {
    let n = impulse[NORMAL];
    (n > 0.0).then(|| (impulse[TANGENTIAL] / n).abs())
}

/// `x > 0`, false for NaN.
fn positive(x: f64) -> bool {
    x > 0.0
}

fn not_pd(what: &'static str) -> TouchdownError {
    TouchdownError::NotPositiveDefinite(what)
}

fn general(
    body: &Body,
    touchdown: &Touchdown,
    options: &ImpactOptions,
    ankle: bool,
    knee: bool,
) -> Result<VariantReport, TouchdownError> {
    let q = &touchdown.q;
    let mut qdot = touchdown.qdot;
    let m = match options.leg {
        LegModel::Full => mass_matrix(body, q),
        LegModel::FootShank => {
            qdot[4] = 0.0; // gamma is not a coordinate of the foot-shank leg
            foot_shank_mass_matrix(body, q)
        }
    };
    let t = kinetic_energy(&m, &qdot);
    if !t.is_finite() {
        return Err(overflow("the kinetic energy T", &qdot));
    }
    if t < f64::MIN_POSITIVE {
        return Err(TouchdownError::ZeroKineticEnergy);
    }

    // W: M^-1 conditioned on the locked rows.
    let mut w = m.cholesky().ok_or(not_pd("the mass matrix M"))?.inverse();
    let locked = [
        (ankle, RowVector5::from(ANKLE_ROW)),
        (knee, RowVector5::from(KNEE_ROW)),
    ];
    for (_, j) in locked.iter().filter(|(on, _)| *on) {
        let wj = w * j.transpose();
        let denom = (j * wj)[(0, 0)];
        if !positive(denom) {
            return Err(not_pd("J M^-1 J^T"));
        }
        w -= wj * wj.transpose() / denom;
    }

    let phi = constraint_jacobian(body, q, touchdown.strike_index);
    let a = phi * w * phi.transpose();
    let a = (a + a.transpose()) * 0.5;
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    if !(positive(a[(0, 0)]) && positive(det)) {
        return Err(not_pd("Phi W Phi^T"));
    }
    let s = Matrix2::new(a[(1, 1)], -a[(0, 1)], -a[(1, 0)], a[(0, 0)]) / det;
    let v = phi * qdot;
    let e = options.restitution;

    // The sticking impulse: plastic compression, then Poisson restitution without slip.
    let compression = -(s * v);
    let k = -a[(TANGENTIAL, NORMAL)] / a[(TANGENTIAL, TANGENTIAL)];
    let cn = compression[NORMAL];
    let sticking = compression + Vector2::new(k * e * cn, e * cn);
    let friction_needed = friction_ratio(&sticking);
    let sticks = match options.friction {
        None => true,
        Some(mu) => friction_needed.is_some_and(|f| f <= mu) && (e == 0.0 || k.abs() <= mu),
    };
    let (impulse, slid, slip_velocity) = if sticks {
        (sticking, false, 0.0)
    } else {
        let mu = options.friction.unwrap_or(f64::INFINITY);
        let r = sliding_impact(&a, &v, mu, e)?;
        (r.impulse, r.slid, r.slip_velocity)
    };

    let to_qdot = w * phi.transpose(); // qdot jump per unit contact impulse
    let mut qdot_plus = qdot + to_qdot * impulse;
    let kinetic_energy_after = kinetic_energy(&m, &qdot_plus);
    let cmske = t - kinetic_energy_after;

    // Joint impulses from M dq = Phi^T Lambda + J^T mu: J J^T mu = J (M dq - Phi^T Lambda).
    let residual = m * (qdot_plus - qdot) - phi.transpose() * impulse;
    let rhs = |j: &RowVector5<f64>| (j * residual)[(0, 0)];
    let (ja, jk) = (&locked[0].1, &locked[1].1);
    let joint_impulse = match (ankle, knee) {
        (false, false) => Vector2::zeros(),
        (true, false) => Vector2::new(rhs(ja) / ja.dot(ja), 0.0),
        (false, true) => Vector2::new(0.0, rhs(jk) / jk.dot(jk)),
        (true, true) => {
            let jjt = Matrix2::new(ja.dot(ja), ja.dot(jk), jk.dot(ja), jk.dot(jk));
            jjt.lu()
                .solve(&Vector2::new(rhs(ja), rhs(jk)))
                .ok_or(not_pd("J J^T"))?
        }
    };

    if options.leg == LegModel::FootShank {
        qdot_plus[4] = touchdown.qdot[4];
    }
    let effective_mass_matrix = phi.transpose() * s * phi;
    let report = ImpactReport {
        qdot_plus,
        kinetic_energy: t,
        kinetic_energy_after,
        cmske,
        cmske_ratio: cmske / t,
        effective_mass_matrix,
        effective_mass: s[(NORMAL, NORMAL)],
        critical_friction: (a[(NORMAL, TANGENTIAL)] / a[(NORMAL, NORMAL)]).abs(),
        impulse,
        constrained_projection: to_qdot * s * phi,
    };
    let finite = report.qdot_plus.iter().all(|x| x.is_finite())
        && report.kinetic_energy_after.is_finite()
        && report.cmske.is_finite()
        && report.impulse.iter().all(|x| x.is_finite())
        && joint_impulse.iter().all(|x| x.is_finite())
        && slip_velocity.is_finite();
    if !finite {
        return Err(overflow("the impact result", &touchdown.qdot));
    }
    Ok(VariantReport {
        report,
        friction_needed,
        joint_impulse,
        slid,
        slip_velocity,
    })
}
