//! Invariants of the impact map (model-notes.md, "Quantities the service reports"), checked
//! over random poses, velocities, strike indices and valid bodies, and against independent
//! computations: explicit inverses of eq. (10) and (12), and the KKT system of the impulsive
//! dynamics (eq. 6 with the constraint) solved by a dynamic LU decomposition.
//!
//! Also: every kind of invalid input gives an `Err`, never a panic or a non-finite number.

use footstrike_model::{
    Body, ImpactMap, ImpactReport, ParameterError, Touchdown, TouchdownError, TouchdownField,
    constraint_jacobian, evaluate, mass_matrix,
};
use footstrike_testkit::strategies::{
    BodyRanges, any_body, body_parameters, pose, strike_index, touchdown, velocity,
};
use nalgebra::{DMatrix, DVector, Matrix2, Matrix2x5, Matrix5, Vector2, Vector5};
use proptest::prelude::*;

// ---------------------------------------------------------------------------------------------
// Independent reference computations (explicit inverses, LU).

struct Reference {
    m: Matrix5<f64>,
    phi: Matrix2x5<f64>,
    m_inv: Matrix5<f64>,
    a_inv: Matrix2<f64>,
    p_c: Matrix5<f64>,
}

fn reference(body: &Body, td: &Touchdown) -> Reference {
    let m = mass_matrix(body, &td.q);
    let phi = constraint_jacobian(body, &td.q, td.strike_index);
    let m_inv = m.try_inverse().expect("M invertible");
    let a = phi * m_inv * phi.transpose();
    let a_inv = a.try_inverse().expect("Phi M^-1 Phi^T invertible");
    let pseudo = m_inv * phi.transpose() * a_inv; // eq. (10)
    Reference {
        m,
        phi,
        m_inv,
        a_inv,
        p_c: pseudo * phi,
    }
}

/// `[[M, -Phi^T], [Phi, 0]] [qdot+; Lambda] = [M qdot-; 0]`: the impact equation (6) with the
/// contact impulse `Phi^T Lambda` and the post-impact constraint `Phi qdot+ = 0`.
fn kkt_solve(
    m: &Matrix5<f64>,
    phi: &Matrix2x5<f64>,
    qdot: &Vector5<f64>,
) -> (Vector5<f64>, Vector2<f64>) {
    let mut k = DMatrix::<f64>::zeros(7, 7);
    let mut rhs = DVector::<f64>::zeros(7);
    let mq = m * qdot;
    for i in 0..5 {
        for j in 0..5 {
            k[(i, j)] = m[(i, j)];
        }
        for c in 0..2 {
            k[(i, 5 + c)] = -phi[(c, i)];
            k[(5 + c, i)] = phi[(c, i)];
        }
        rhs[i] = mq[i];
    }
    let x = k.lu().solve(&rhs).expect("KKT system nonsingular");
    (Vector5::from_fn(|i, _| x[i]), Vector2::new(x[5], x[6]))
}

/// `|a - b| <= tol * scale` with a helpful message.
fn close(a: f64, b: f64, tol: f64, scale: f64, what: &str) -> Result<(), TestCaseError> {
    prop_assert!(
        (a - b).abs() <= tol * scale,
        "{what}: {a:e} vs {b:e} (|diff| {:e} > {:e})",
        (a - b).abs(),
        tol * scale
    );
    Ok(())
}

fn eval_ok(body: &Body, td: &Touchdown) -> Result<ImpactReport, TestCaseError> {
    evaluate(body, td).map_err(|e| TestCaseError::fail(format!("valid touchdown rejected: {e}")))
}

const TOL: f64 = 1e-9;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// M is symmetric positive definite (Cholesky succeeds and eigenvalues are positive).
    #[test]
    fn mass_matrix_is_spd(body in any_body(), q in pose(1.0)) {
        let m = mass_matrix(&body, &Vector5::from(q));
        prop_assert_eq!(m, m.transpose());
        prop_assert!(m.cholesky().is_some());
        let eig = m.symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0, "eigenvalues {}", eig);
    }

    /// Energy: `T - T+ = T_c`, `0 <= T_c/T <= 1`, `T = 1/2 qdot^T M qdot`, and
    /// `T_c = 1/2 qdot^T M_e qdot` with `M_e = P_c^T M P_c` and `m_e = (M_e)_22`.
    #[test]
    fn energy_balance((body, td) in touchdown()) {
        let r = eval_ok(&body, &td)?;
        let m = mass_matrix(&body, &td.q);
        let t = 0.5 * td.qdot.dot(&(m * td.qdot));
        close(r.kinetic_energy, t, 1e-13, t, "T")?;
        close(r.kinetic_energy - r.kinetic_energy_after, r.cmske, TOL, t, "T - T+ vs T_c")?;
        prop_assert!(r.cmske >= 0.0 && r.kinetic_energy_after >= 0.0);
        prop_assert!((0.0..=1.0).contains(&r.cmske_ratio), "T_c/T = {}", r.cmske_ratio);
        close(r.cmske_ratio, r.cmske / r.kinetic_energy, 1e-15, 1.0, "T_c/T")?;
        let me = &r.effective_mass_matrix;
        close(0.5 * td.qdot.dot(&(me * td.qdot)), r.cmske, TOL, t, "1/2 qdot^T M_e qdot vs T_c")?;
        let p_c = &r.constrained_projection;
        let me_ref = p_c.transpose() * m * p_c;
        prop_assert!((me - me_ref).norm() <= TOL * me_ref.norm().max(1.0));
        prop_assert_eq!(r.effective_mass, me[(1, 1)]);
        // T_c also equals -1/2 Lambda . (Phi qdot-), the work of the contact impulse.
        let phi = constraint_jacobian(&body, &td.q, td.strike_index);
        close(-0.5 * r.impulse.dot(&(phi * td.qdot)), r.cmske, TOL, t, "-1/2 Lambda.Phi qdot")?;
    }

    /// After the impact the contact point is at rest: `Phi_q qdot+ = 0`.
    #[test]
    fn post_impact_velocity_is_admissible((body, td) in touchdown()) {
        let r = eval_ok(&body, &td)?;
        let phi = constraint_jacobian(&body, &td.q, td.strike_index);
        let scale = phi.norm() * (td.qdot.norm() + r.qdot_plus.norm());
        prop_assert!((phi * r.qdot_plus).norm() <= TOL * scale, "Phi qdot+ = {}", phi * r.qdot_plus);
    }

    /// The projections: `P_c^2 = P_c`, `P_a + P_c = I` (so `P_a^2 = P_a`), `Phi P_c = Phi`,
    /// `Phi P_a = 0`, and the two are M-orthogonal: `P_c^T M P_a = 0`.
    #[test]
    fn projections((body, td) in touchdown()) {
        let map = ImpactMap::new(&body, &td.q, td.strike_index)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let p_c = map.constrained_projection;
        let p_a = Matrix5::identity() - p_c;
        let m = map.mass_matrix;
        let phi = map.constraint_jacobian;
        let n = p_c.norm().max(1.0);
        prop_assert!((p_c * p_c - p_c).norm() <= TOL * n * n, "P_c not idempotent");
        prop_assert!((p_a * p_a - p_a).norm() <= TOL * n * n, "P_a not idempotent");
        prop_assert!((phi * p_c - phi).norm() <= TOL * phi.norm() * n);
        prop_assert!((phi * p_a).norm() <= TOL * phi.norm() * n);
        prop_assert!((phi * map.pseudo_inverse - Matrix2::identity()).norm() <= TOL * n);
        let orth = p_c.transpose() * m * p_a;
        prop_assert!(orth.norm() <= TOL * m.norm() * n * n, "P_c^T M P_a = {}", orth);
        // The report's P_a qdot is qdot+ (eq. 7).
        let r = eval_ok(&body, &td)?;
        prop_assert!((p_a * td.qdot - r.qdot_plus).norm() <= TOL * n * td.qdot.norm());
        prop_assert_eq!(r.constrained_projection, p_c);
    }

    /// The impulse: `M (qdot+ - qdot-) = Phi^T Lambda` (eq. 6), and
    /// `Lambda = -(Phi M^-1 Phi^T)^-1 Phi qdot-` from explicit inverses.
    #[test]
    fn impulse((body, td) in touchdown()) {
        let r = eval_ok(&body, &td)?;
        let rf = reference(&body, &td);
        let lhs = rf.m * (r.qdot_plus - td.qdot);
        let rhs = rf.phi.transpose() * r.impulse;
        let scale = (rf.m * td.qdot).norm() + rf.m.norm() * r.qdot_plus.norm();
        prop_assert!((lhs - rhs).norm() <= TOL * scale, "M dqdot = {lhs}, Phi^T Lambda = {rhs}");
        let lambda = -(rf.a_inv * (rf.phi * td.qdot));
        prop_assert!((lambda - r.impulse).norm() <= 1e-8 * lambda.norm().max(scale), "Lambda {} vs {}", r.impulse, lambda);
    }

    /// `P_c` from the solves equals `M^-1 Phi^T (Phi M^-1 Phi^T)^-1 Phi` (eq. 9-10) from
    /// explicit inverses.
    #[test]
    fn projection_equals_explicit_inverse_formula((body, td) in touchdown()) {
        let map = ImpactMap::new(&body, &td.q, td.strike_index).unwrap();
        let rf = reference(&body, &td);
        let err = (map.constrained_projection - rf.p_c).norm();
        prop_assert!(err <= 1e-8 * rf.p_c.norm().max(1.0), "|P_c - P_c_ref| = {err:e}");
    }

    /// `mu_c` (eq. 12) equals `|Phi_n M^-1 Phi_t^T / Phi_n M^-1 Phi_n^T|` from an explicit
    /// inverse, and does not depend on the velocity.
    #[test]
    fn critical_friction((body, td) in touchdown(), other in velocity()) {
        let r = eval_ok(&body, &td)?;
        let rf = reference(&body, &td);
        let phi_t = rf.phi.row(0);
        let phi_n = rf.phi.row(1);
        let num = (phi_n * rf.m_inv * phi_t.transpose())[(0, 0)];
        let den = (phi_n * rf.m_inv * phi_n.transpose())[(0, 0)];
        let mu = (num / den).abs();
        close(r.critical_friction, mu, 1e-8, mu.max(1e-3), "mu_c")?;
        let r2 = eval_ok(&body, &Touchdown { qdot: Vector5::from(other), ..td })?;
        prop_assert_eq!(r.critical_friction, r2.critical_friction);
    }

    /// `qdot+` and `Lambda` equal an independent solve of the KKT system by dynamic LU.
    #[test]
    fn matches_the_kkt_system((body, td) in touchdown()) {
        let r = eval_ok(&body, &td)?;
        let m = mass_matrix(&body, &td.q);
        let phi = constraint_jacobian(&body, &td.q, td.strike_index);
        let (qdot_plus, lambda) = kkt_solve(&m, &phi, &td.qdot);
        let vscale = td.qdot.norm() + qdot_plus.norm();
        prop_assert!((qdot_plus - r.qdot_plus).norm() <= 1e-8 * vscale, "qdot+ {} vs KKT {}", r.qdot_plus, qdot_plus);
        let lscale = lambda.norm() + (m * td.qdot).norm();
        prop_assert!((lambda - r.impulse).norm() <= 1e-8 * lscale, "Lambda {} vs KKT {}", r.impulse, lambda);
    }

    /// Scaling the velocity by k scales qdot+ and Lambda by k and the energies by k^2, and
    /// leaves the ratio alone, from 1e-150 to 1e150 (no silent precision loss near the
    /// underflow or overflow limits).
    #[test]
    fn homogeneous_in_the_velocity((body, td) in touchdown(), e in -150i32..=150) {
        let k = 10f64.powi(e);
        let r = eval_ok(&body, &td)?;
        let rk = eval_ok(&body, &Touchdown { qdot: td.qdot * k, ..td })?;
        close(rk.cmske_ratio, r.cmske_ratio, 1e-12, 1.0, "T_c/T under scaling")?;
        close(rk.kinetic_energy / (k * k), r.kinetic_energy, 1e-12, r.kinetic_energy, "T / k^2")?;
        prop_assert!((rk.qdot_plus / k - r.qdot_plus).norm() <= 1e-12 * (r.qdot_plus.norm() + td.qdot.norm()));
        prop_assert!((rk.impulse / k - r.impulse).norm() <= 1e-12 * (r.impulse.norm() + 1.0));
    }

    /// `x_A` and `y_A` are cyclic: the toe's position changes nothing.
    #[test]
    fn toe_position_is_irrelevant((body, td) in touchdown(), x in -1e3..1e3f64, y in -1e3..1e3f64) {
        let r = eval_ok(&body, &td)?;
        let mut q = td.q;
        q[0] = x;
        q[1] = y;
        let r2 = eval_ok(&body, &Touchdown { q, ..td })?;
        prop_assert_eq!(r.qdot_plus, r2.qdot_plus);
        prop_assert_eq!(r.cmske, r2.cmske);
    }

    /// A velocity already admissible (`Phi qdot = 0`, here `P_a v`) is not changed: no
    /// impulse, no energy absorbed.
    #[test]
    fn admissible_velocity_passes_unchanged((body, td) in touchdown()) {
        let map = ImpactMap::new(&body, &td.q, td.strike_index).unwrap();
        let v = (Matrix5::identity() - map.constrained_projection) * td.qdot;
        prop_assume!(v.norm() > 1e-3 * td.qdot.norm());
        let r = eval_ok(&body, &Touchdown { qdot: v, ..td })?;
        prop_assert!((r.qdot_plus - v).norm() <= TOL * v.norm() * map.constrained_projection.norm().max(1.0));
        prop_assert!(r.cmske_ratio <= 1e-12, "T_c/T = {}", r.cmske_ratio);
        prop_assert!(r.impulse.norm() <= TOL * (map.mass_matrix * v).norm());
    }
}

// ---------------------------------------------------------------------------------------------
// Invalid input: an Err, never a panic, never a non-finite number.

fn bad_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(-f64::NAN),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// NaN or infinity in any component of q or qdot: `NotFinite` naming that field and index.
    #[test]
    fn non_finite_coordinates_are_rejected(
        (body, td) in touchdown(), bad in bad_float(), in_q in any::<bool>(), index in 0usize..5,
    ) {
        let mut td = td;
        if in_q { td.q[index] = bad } else { td.qdot[index] = bad }
        let err = evaluate(&body, &td).unwrap_err();
        let field = if in_q { TouchdownField::Q } else { TouchdownField::Qdot };
        match &err {
            &TouchdownError::NotFinite { field: f, index: i, value } => {
                prop_assert_eq!(f, field);
                prop_assert_eq!(i, index);
                prop_assert!(!value.is_finite());
            }
            other => prop_assert!(false, "expected NotFinite, got {other:?}"),
        }
        let msg = err.to_string();
        prop_assert!(msg.contains(&format!("{}[{index}]", field.name())), "{msg}");
    }

    /// A non-finite strike index, or one outside [0, 1].
    #[test]
    fn bad_strike_index_is_rejected(
        (body, td) in touchdown(),
        s in prop_oneof![bad_float(), -1e300..-1e-12f64, (1.0 + 1e-12)..1e300f64, Just(-0.0 - 1e-300), Just(1.0 + f64::EPSILON)],
    ) {
        let td = Touchdown { strike_index: s, ..td };
        match evaluate(&body, &td) {
            Err(TouchdownError::StrikeIndexNotFinite(v)) => prop_assert!(!s.is_finite() && v.to_bits() == s.to_bits()),
            Err(TouchdownError::StrikeIndexOutOfRange(v)) => {
                prop_assert!(s.is_finite() && !(0.0..=1.0).contains(&s));
                prop_assert_eq!(v, s);
            }
            other => prop_assert!(false, "strike index {s} gave {other:?}"),
        }
    }

    /// Zero velocity: `ZeroKineticEnergy`, also when tiny enough that T underflows to zero.
    #[test]
    fn zero_velocity_is_rejected(body in any_body(), q in pose(1.0), s in strike_index(), tiny in prop_oneof![Just(0.0), Just(-0.0), Just(1e-170), Just(f64::MIN_POSITIVE), Just(5e-324)]) {
        let td = Touchdown::new(q, [tiny, -tiny, tiny, 0.0, -tiny], s);
        prop_assert_eq!(evaluate(&body, &td), Err(TouchdownError::ZeroKineticEnergy));
    }

    /// Huge (finite) inputs: either a finite, consistent result or `Overflow`; never a panic or
    /// a NaN/inf in an `Ok` report.
    #[test]
    fn huge_inputs_overflow_cleanly(
        (body, td) in touchdown(), e in 100i32..=308, index in 0usize..10, sign in prop_oneof![Just(1.0), Just(-1.0)],
    ) {
        let mut td = td;
        let big = sign * 10f64.powi(e) * 1.7;
        if index < 5 { td.q[index] = big } else { td.qdot[index - 5] = big }
        match evaluate(&body, &td) {
            Ok(r) => {
                let all = r.qdot_plus.iter().chain(r.impulse.iter()).chain(r.effective_mass_matrix.iter())
                    .chain([r.kinetic_energy, r.kinetic_energy_after, r.cmske, r.cmske_ratio, r.effective_mass, r.critical_friction].iter())
                    .all(|x| x.is_finite());
                prop_assert!(all, "non-finite value in an Ok report: {r:?}");
                prop_assert!((0.0..=1.0).contains(&r.cmske_ratio));
            }
            Err(TouchdownError::Overflow { .. }) => prop_assert!(index >= 5, "q alone cannot overflow: M is bounded"),
            Err(other) => prop_assert!(false, "unexpected error {other:?}"),
        }
    }

    /// Invalid bodies never become a `Body`: any parameter NaN/inf/zero/negative, or a centre
    /// of mass at or beyond its segment's end. The error names the parameter.
    #[test]
    fn invalid_bodies_are_rejected(p in body_parameters(BodyRanges::TYPICAL), which in 0usize..16, bad in prop_oneof![bad_float(), Just(0.0), Just(-0.0), -1e3..0.0f64]) {
        let mut p = p;
        let expected: &str = match which {
            0 => { p.m_b = bad; "m_b" }
            1 => { p.m_t = bad; "m_t" }
            2 => { p.m_s = bad; "m_s" }
            3 => { p.m_f = bad; "m_f" }
            4 => { p.j_t = bad; "j_t" }
            5 => { p.j_s = bad; "j_s" }
            6 => { p.j_f = bad; "j_f" }
            7 => { p.l_t = bad; "l_t" }
            8 => { p.l_s = bad; "l_s" }
            9 => { p.l_f = bad; "l_f" }
            10 => { p.d_t = bad; "d_t" }
            11 => { p.d_s = bad; "d_s" }
            12 => { p.d_f = bad; "d_f" }
            13 => { p.d_t = p.l_t; "d_t" }
            14 => { p.d_s = p.l_s * 1.01; "d_s" }
            _ => { p.d_f = p.l_f + 1.0; "d_f" }
        };
        let err: ParameterError = Body::new(p).unwrap_err();
        prop_assert_eq!(err.parameter(), Some(expected));
        prop_assert!(err.to_string().contains(expected));
        prop_assert!(p.validate().is_err());
    }
}

/// The smallest and largest strike indices are accepted; -0.0 counts as 0.
#[test]
fn strike_index_bounds_are_inclusive() {
    let body = Body::table_1();
    for s in [0.0, -0.0, 1.0, f64::MIN_POSITIVE, 1.0 - f64::EPSILON] {
        let td = Touchdown::new([0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.0], s);
        assert!(evaluate(&body, &td).is_ok(), "s = {s:e}");
    }
}

/// A velocity entirely in the constrained space (`qdot = P_c v`) loses all its energy:
/// `T_c/T = 1` and `T+ = 0`, and the ratio does not step outside [0, 1] by rounding.
#[test]
fn fully_constrained_velocity_is_absorbed() {
    let body = Body::table_1();
    let mut worst: f64 = 0.0;
    for (i, s) in [0.0, 0.25, 0.5, 1.0].into_iter().enumerate() {
        for beta in [-0.3, 0.0, 0.2, 0.5] {
            let q = Vector5::new(0.0, 0.0, 0.1 * i as f64, beta, 0.7 * beta);
            let map = ImpactMap::new(&body, &q, s).unwrap();
            let v = map.constrained_projection * Vector5::new(1.0, -2.0, 3.0, -0.5, 0.25);
            let r = evaluate(
                &body,
                &Touchdown {
                    q,
                    qdot: v,
                    strike_index: s,
                },
            )
            .unwrap();
            assert!(
                (0.0..=1.0).contains(&r.cmske_ratio),
                "T_c/T = {:e}",
                r.cmske_ratio
            );
            worst = worst.max((1.0 - r.cmske_ratio).abs());
            assert!(r.kinetic_energy_after <= 1e-12 * r.kinetic_energy);
            assert!(r.qdot_plus.norm() <= 1e-10 * v.norm());
        }
    }
    assert!(worst <= 1e-12, "1 - T_c/T = {worst:e}");
}

/// A velocity so large that `T` is still finite but `T+` overflows (the after-impact
/// velocities are larger than the pre-impact ones in some components): `Overflow`, never an
/// `Ok` report with `T+ = inf`; the batched path says the same.
#[test]
fn an_overflowing_kinetic_energy_after_impact_is_an_overflow_error() {
    let params = footstrike_model::BodyParameters {
        m_b: 43.11130443494229,
        m_t: 12.410075721974426,
        m_s: 1.0,
        m_f: 0.3,
        j_t: 0.001,
        j_s: 0.06337142245347654,
        j_f: 0.0001,
        l_t: 0.2,
        l_s: 0.2,
        l_f: 0.1,
        d_t: 0.01,
        d_s: 0.01,
        d_f: 0.005,
    };
    let body = Body::new(params).unwrap();
    let td = Touchdown::new(
        [0.0; 5],
        [0.0, 0.0, 1.7e154, 0.0, 18.711476941450968],
        0.683049431571276,
    );
    let m = mass_matrix(&body, &td.q);
    assert!(
        (td.qdot.dot(&(m * td.qdot)) * 0.5).is_finite(),
        "T itself is finite"
    );
    let e = evaluate(&body, &td);
    assert!(
        matches!(e, Err(TouchdownError::Overflow { index: 2, .. })),
        "{e:?}"
    );
    let tds = [td; 4];
    let mut out = vec![Err(TouchdownError::ZeroKineticEnergy); 4];
    footstrike_model::evaluate_many(&body, &tds, &mut out);
    assert!(out.iter().all(|r| *r == e), "{out:?}");
}
