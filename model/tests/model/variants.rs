//! The model's variants (locked joints, restitution, friction-limited sliding, the foot-shank
//! leg) against their invariants, their limit cases and an independent derivation.

use footstrike_model::{
    Body, BodyParameters, ImpactOptions, Joint, LegModel, Touchdown, TouchdownError, evaluate,
    evaluate_with, foot_shank_mass_matrix, mass_matrix,
};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2, Vector5};
use proptest::prelude::*;

const ANKLE: [f64; 5] = [0.0, 0.0, 1.0, 1.0, 0.0];
const KNEE: [f64; 5] = [0.0, 0.0, 0.0, 1.0, -1.0];

fn touchdowns() -> impl Strategy<Value = Touchdown> {
    (
        -0.6f64..0.6,
        -0.6f64..0.6,
        -0.6f64..0.6,
        prop::array::uniform5(-4.0f64..4.0),
        0.0f64..=1.0,
    )
        .prop_map(|(alpha, beta, gamma, qdot, s)| {
            Touchdown::new([0.0, 0.0, alpha, beta, gamma], qdot, s)
        })
        .prop_filter("moving", |t| t.qdot.norm() > 1e-3)
}

fn joints() -> impl Strategy<Value = (Joint, Joint)> {
    prop_oneof![
        Just((Joint::Free, Joint::Free)),
        Just((Joint::Locked, Joint::Free)),
        Just((Joint::Free, Joint::Locked)),
        Just((Joint::Locked, Joint::Locked)),
    ]
}

fn locked_rows(o: &ImpactOptions) -> Vec<[f64; 5]> {
    let mut rows = Vec::new();
    if o.ankle == Joint::Locked {
        rows.push(ANKLE);
    }
    if o.knee == Joint::Locked && o.leg == LegModel::Full {
        rows.push(KNEE);
    }
    rows
}

/// Makes the locked joints' relative velocities zero (the joint is at rest when it locks).
fn at_rest(mut td: Touchdown, o: &ImpactOptions) -> Touchdown {
    if o.ankle == Joint::Locked {
        td.qdot[2] = -td.qdot[3];
    }
    if o.knee == Joint::Locked {
        td.qdot[4] = td.qdot[3];
        if o.ankle == Joint::Locked {
            td.qdot[2] = -td.qdot[3];
        }
    }
    td
}

fn tol(scale: f64) -> f64 {
    1e-9 * (1.0 + scale)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// The paper's options give the paper's report, bit for bit.
    #[test]
    fn the_paper_options_are_the_paper(td in touchdowns()) {
        let body = Body::table_1();
        match (evaluate(&body, &td), evaluate_with(&body, &td, &ImpactOptions::PAPER)) {
            (Ok(a), Ok(b)) => {
                prop_assert_eq!(a, b.report);
                prop_assert_eq!(b.joint_impulse, Vector2::zeros());
                prop_assert!(!b.slid);
            }
            (Err(a), Err(b)) => prop_assert_eq!(a, b),
            (a, b) => prop_assert!(false, "{:?} vs {:?}", a, b),
        }
    }

    /// Locked joints: the contact is at rest after the impact, the locked joints' relative
    /// velocities did not jump, the impulse equation holds with the joint impulses, the work of
    /// the impulses is the energy change, and energy is lost when the locked joints were at
    /// rest relative to each other.
    #[test]
    fn locked_joints_keep_their_relative_velocity(
        td in touchdowns(), (ankle, knee) in joints(), rest in any::<bool>(),
    ) {
        let body = Body::table_1();
        let o = ImpactOptions { ankle, knee, ..ImpactOptions::PAPER };
        let td = if rest { at_rest(td, &o) } else { td };
        let Ok(r) = evaluate_with(&body, &td, &o) else { return Ok(()) };
        let m = mass_matrix(&body, &td.q);
        let phi = footstrike_model::constraint_jacobian(&body, &td.q, td.strike_index);
        let dq = r.report.qdot_plus - td.qdot;
        let v_plus = phi * r.report.qdot_plus;
        let scale = td.qdot.amax();
        prop_assert!(v_plus.amax() < tol(scale), "contact moves after: {v_plus:?}");
        let mut generalised = phi.transpose() * r.report.impulse;
        for (row, mu) in [(ANKLE, r.joint_impulse[0]), (KNEE, r.joint_impulse[1])] {
            generalised += Vector5::from(row) * mu;
        }
        for row in locked_rows(&o) {
            prop_assert!(Vector5::from(row).dot(&dq).abs() < tol(scale));
        }
        if ankle == Joint::Free { prop_assert_eq!(r.joint_impulse[0], 0.0); }
        if knee == Joint::Free { prop_assert_eq!(r.joint_impulse[1], 0.0); }
        let residual = m * dq - generalised;
        prop_assert!(residual.amax() < 1e-8 * (1.0 + generalised.amax()), "{residual:?}");
        let work = 0.5 * (r.report.qdot_plus + td.qdot).dot(&generalised);
        let de = r.report.kinetic_energy_after - r.report.kinetic_energy;
        prop_assert!((work - de).abs() < 1e-8 * (1.0 + r.report.kinetic_energy));
        prop_assert!((r.report.cmske + de).abs() < 1e-9 * (1.0 + r.report.kinetic_energy));
        if rest || o.is_paper() {
            prop_assert!(de <= tol(r.report.kinetic_energy), "energy gained: {de}");
        }
    }

    /// The locked-joint impact map equals an independent derivation in reduced coordinates:
    /// velocities in the null space of J, `qdot = N z`, mass `N^T M N`.
    #[test]
    fn locked_joints_equal_reduced_coordinates(td in touchdowns(), (ankle, knee) in joints()) {
        let body = Body::table_1();
        let o = ImpactOptions { ankle, knee, ..ImpactOptions::PAPER };
        let Ok(r) = evaluate_with(&body, &td, &o) else { return Ok(()) };
        // Null-space basis of the locked rows.
        let mut basis: Vec<[f64; 5]> = vec![
            [1.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 0.0],
        ];
        match (ankle, knee) {
            (Joint::Free, Joint::Free) => basis.extend([
                [0.0, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0, 1.0],
            ]),
            (Joint::Locked, Joint::Free) => basis.extend([
                [0.0, 0.0, -1.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0, 1.0],
            ]),
            (Joint::Free, Joint::Locked) => basis.extend([
                [0.0, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 1.0],
            ]),
            (Joint::Locked, Joint::Locked) => basis.push([0.0, 0.0, -1.0, 1.0, 1.0]),
        }
        let k = basis.len();
        let n = DMatrix::from_fn(5, k, |i, j| basis[j][i]);
        let m = DMatrix::from_fn(5, 5, |i, j| mass_matrix(&body, &td.q)[(i, j)]);
        let phi5 = footstrike_model::constraint_jacobian(&body, &td.q, td.strike_index);
        let phi = DMatrix::from_fn(2, 5, |i, j| phi5[(i, j)]);
        let mr = n.transpose() * &m * &n;
        let mr_inv = mr.clone().try_inverse().unwrap();
        let phir = &phi * &n;
        let a = &phir * &mr_inv * phir.transpose();
        let v = &phi * DVector::from_iterator(5, td.qdot.iter().copied());
        let lambda = -(a.clone().try_inverse().unwrap() * v);
        let dz = &mr_inv * phir.transpose() * &lambda;
        let dq = &n * dz;
        for i in 0..5 {
            let got = r.report.qdot_plus[i] - td.qdot[i];
            prop_assert!((got - dq[i]).abs() < 1e-8 * (1.0 + td.qdot.amax()), "{i}: {got} vs {}", dq[i]);
        }
        for i in 0..2 {
            prop_assert!((r.report.impulse[i] - lambda[i]).abs() < 1e-8 * (1.0 + lambda.amax()));
        }
        let s = a.try_inverse().unwrap();
        prop_assert!((r.report.effective_mass - s[(1, 1)]).abs() < 1e-9 * (1.0 + s[(1, 1)]));
    }

    /// Restitution never creates energy, leaves the contact separating without slip, and
    /// e = 0 is the plastic impact.
    #[test]
    fn restitution_never_creates_energy(
        td in touchdowns(), (ankle, knee) in joints(), e in 0.0f64..=1.0,
    ) {
        let body = Body::table_1();
        let o = ImpactOptions { ankle, knee, restitution: e, ..ImpactOptions::PAPER };
        let td = at_rest(td, &o);
        let Ok(r) = evaluate_with(&body, &td, &o) else { return Ok(()) };
        let t = r.report.kinetic_energy;
        prop_assert!(r.report.kinetic_energy_after <= t + tol(t), "{} > {}", r.report.kinetic_energy_after, t);
        let phi = footstrike_model::constraint_jacobian(&body, &td.q, td.strike_index);
        let v_minus = phi * td.qdot;
        let v_plus = phi * r.report.qdot_plus;
        let scale = td.qdot.amax();
        prop_assert!(v_plus[0].abs() < tol(scale));
        let plastic = evaluate_with(&body, &td, &ImpactOptions { restitution: 0.0, ..o }).unwrap();
        // The normal contact velocity after is e times the reversal of the plastic impulse's.
        let cn = plastic.report.impulse[1];
        if cn > 0.0 && v_minus[1] < 0.0 {
            prop_assert!(v_plus[1] >= -tol(scale));
        }
        let expect_n = (1.0 + e) * cn;
        prop_assert!((r.report.impulse[1] - expect_n).abs() < 1e-9 * (1.0 + cn.abs()));
    }

    /// Friction-limited: the impulse is in the friction cone, the contact does not penetrate,
    /// energy is not created, and within the cone the sticking result is returned exactly.
    #[test]
    fn friction_limited_impacts_respect_the_cone(
        td in touchdowns(), mu in 0.0f64..1.5, e in prop_oneof![Just(0.0), 0.0f64..=1.0],
        (ankle, knee) in joints(),
    ) {
        let body = Body::table_1();
        let o = ImpactOptions { ankle, knee, restitution: e, friction: Some(mu), ..ImpactOptions::PAPER };
        let td = at_rest(td, &o);
        let phi = footstrike_model::constraint_jacobian(&body, &td.q, td.strike_index);
        let v_minus = phi * td.qdot;
        let r = match evaluate_with(&body, &td, &o) {
            Ok(r) => r,
            Err(TouchdownError::SlidingDoesNotEnd { .. }) => return Ok(()),
            Err(_) => return Ok(()),
        };
        let p = r.report.impulse;
        let scale = td.qdot.amax();
        prop_assert!(p[0].abs() <= mu * p[1] + 1e-9 * (1.0 + p.amax()), "{p:?} mu {mu}");
        let v_plus = phi * r.report.qdot_plus;
        if v_minus[1] < 0.0 {
            prop_assert!(v_plus[1] >= -1e-9 * (1.0 + scale), "penetrates: {v_plus:?}");
        }
        let t = r.report.kinetic_energy;
        prop_assert!(r.report.kinetic_energy_after <= t + tol(t));
        prop_assert!((v_plus[0] - r.slip_velocity).abs() < 1e-9 * (1.0 + scale));
        let sticking = evaluate_with(&body, &td, &ImpactOptions { friction: None, ..o }).unwrap();
        if !r.slid && v_minus[1] < 0.0 {
            prop_assert_eq!(r.slip_velocity, 0.0);
        }
        if o.ankle == Joint::Free && o.knee == Joint::Free && e == 0.0
            && sticking.friction_needed.is_some_and(|f| f <= mu)
        {
            prop_assert_eq!(r.report, sticking.report);
            prop_assert_eq!(r.report, evaluate(&body, &td).unwrap());
        }
    }

    /// Continuity at the friction the impact needs: just below it the sliding impact ends
    /// where the sticking one does. This holds where the sticking impulse opposes the
    /// pre-impact slip of the contact point (`Lambda_t v_t- <= 0`, the braking of a running
    /// touchdown): Coulomb's sliding impulse at `mu = friction_needed` then runs along the
    /// sticking impulse and stops the contact exactly. Where it pushes along the slip (strong
    /// coupling of the directions), Coulomb's law cannot follow it and the two differ: that
    /// case is counted in `sliding_along_the_slip_is_rare_in_running_touchdowns`.
    #[test]
    fn sliding_meets_sticking_at_the_friction_needed(td in touchdowns(), (ankle, knee) in joints()) {
        let body = Body::table_1();
        let o = ImpactOptions { ankle, knee, ..ImpactOptions::PAPER };
        let td = at_rest(td, &o);
        let Ok(stick) = evaluate_with(&body, &td, &o) else { return Ok(()) };
        let Some(need) = stick.friction_needed else { return Ok(()) };
        let phi = footstrike_model::constraint_jacobian(&body, &td.q, td.strike_index);
        let v_minus = phi * td.qdot;
        // The sliding impact is defined for approaching contacts pressed by the impulse.
        prop_assume!(v_minus[1] < 0.0 && need > 1e-6);
        prop_assume!(stick.report.impulse[0] * v_minus[0] <= 0.0);
        // The largest change of qdot+ and the slip velocity from the sticking impact, at a
        // friction `gap` (relative) below the need.
        let jump = |gap: f64| {
            let below = ImpactOptions { friction: Some(need * (1.0 - gap)), ..o };
            evaluate_with(&body, &td, &below).ok().map(|slide| {
                let dq = (slide.report.qdot_plus - stick.report.qdot_plus).amax();
                (dq, slide.slip_velocity.abs())
            })
        };
        let Some((dq, slip)) = jump(1e-12) else { return Ok(()) };
        let scale = td.qdot.amax();
        let small = 1e-6 * (1.0 + scale);
        if dq < small && slip < small {
            return Ok(());
        }
        // Near a grazing touchdown (`v_n-` tiny beside `v_t-`) sliding barely slows the
        // approach, the end of compression moves far with the friction, and the map, though
        // continuous, is steep: the jump must then shrink with the gap, as a continuous
        // map's does (a real jump stays the same at any gap).
        let (dq_wide, slip_wide) = jump(1e-9).unwrap_or((0.0, 0.0));
        prop_assert!(
            dq < small.max(1e-2 * dq_wide) && slip < small.max(1e-2 * slip_wide),
            "qdot+ jumps by {dq} (slip {slip}) at a gap of 1e-12, by {dq_wide} (slip \
             {slip_wide}) at 1e-9: not shrinking with the gap"
        );
    }
}

/// A grazing heel-to-toe touchdown (`v_n-` = -0.1 mm/s beside `v_t-` = -2.06 m/s): just
/// below the friction it needs, the sliding impact ends near the sticking one, and the
/// closer the friction, the nearer: the steep but continuous case of
/// `sliding_meets_sticking_at_the_friction_needed`.
#[test]
fn a_grazing_touchdown_slides_continuously_into_sticking() {
    let body = Body::table_1();
    let td = Touchdown::new(
        [0.0, 0.0, -0.5898886669033496, -0.4148193421311033, 0.0],
        [
            -2.0446208869125617,
            -0.027498777902813087,
            0.3555544259619346,
            0.0,
            0.0,
        ],
        0.6616441486368285,
    );
    let stick = evaluate_with(&body, &td, &ImpactOptions::PAPER).unwrap();
    let need = stick.friction_needed.unwrap();
    let jumps: Vec<f64> = [1e-9, 1e-12]
        .iter()
        .map(|gap| {
            let o = ImpactOptions {
                friction: Some(need * (1.0 - gap)),
                ..ImpactOptions::PAPER
            };
            let slide = evaluate_with(&body, &td, &o).unwrap();
            assert!(slide.slid);
            (slide.report.qdot_plus - stick.report.qdot_plus).amax()
        })
        .collect();
    // Steep: a relative gap of 1e-12 still moves qdot+ by micro-units...
    assert!(jumps[1] > 1e-7, "{jumps:?}");
    // ...and continuous: a thousand times nearer, at least a hundred times smaller.
    assert!(jumps[1] < 1e-2 * jumps[0], "{jumps:?}");
}

/// The foot-shank mass matrix is the full leg's with the body and thigh taken away: it is the
/// limit of eq. (2) (itself derived independently in the mass-matrix test) as `m_b`, `m_t`
/// and `J_t` go to zero.
#[test]
fn the_foot_shank_mass_matrix_is_the_full_one_without_thigh_and_body() {
    let tiny = 1e-9;
    let full = BodyParameters {
        m_b: tiny,
        m_t: tiny,
        j_t: tiny,
        ..BodyParameters::TABLE_1
    };
    let light = Body::new(full).unwrap();
    let body = Body::table_1();
    for (k, q) in [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [0.1, -0.2, 0.3, 0.25, -0.4],
        [0.0, 0.0, -0.5, -0.3, 0.6],
    ]
    .iter()
    .enumerate()
    {
        let q = Vector5::from(*q);
        let fs = foot_shank_mass_matrix(&body, &q);
        let m = mass_matrix(&light, &q);
        for i in 0..4 {
            for j in 0..4 {
                assert!(
                    (fs[(i, j)] - m[(i, j)]).abs() < 1e-6,
                    "pose {k}: ({i}, {j}) {} vs {}",
                    fs[(i, j)],
                    m[(i, j)]
                );
            }
        }
        assert_eq!(fs[(4, 4)], 1.0);
        for i in 0..4 {
            assert_eq!((fs[(i, 4)], fs[(4, i)]), (0.0, 0.0));
        }
    }
}

/// The foot-shank leg ignores the thigh's motion and feels a much smaller mass at the heel.
#[test]
fn the_foot_shank_leg_feels_only_foot_and_shank() {
    let body = Body::table_1();
    let p = BodyParameters::TABLE_1;
    let fs = ImpactOptions {
        leg: LegModel::FootShank,
        ..ImpactOptions::PAPER
    };
    let mut td = Touchdown::new([0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.7], 0.0);
    let r = evaluate_with(&body, &td, &fs).unwrap();
    assert_eq!(r.report.qdot_plus[4], 0.7, "gammadot passes through");
    assert!(r.report.effective_mass < p.m_s + p.m_f);
    assert!((r.report.kinetic_energy - 0.5 * (p.m_s + p.m_f)).abs() < 1e-12);
    td.qdot[4] = 0.0;
    let paper = evaluate(&body, &td).unwrap();
    assert!(paper.effective_mass > 10.0 * r.report.effective_mass);
}

/// Locking joints can only stiffen the leg: the effective mass grows from free to locked
/// ankle to the rigid leg (a constrained system is never lighter at the contact).
#[test]
fn locking_joints_never_lowers_the_effective_mass() {
    let body = Body::table_1();
    for s in [0.0, 0.3, 0.6, 1.0] {
        for beta in [-0.2, 0.0, 0.26] {
            let td = Touchdown::new([0.0, 0.0, 0.0, beta, beta], [0.0, -1.0, 0.0, 0.0, 0.0], s);
            let m = |o: ImpactOptions| evaluate_with(&body, &td, &o).unwrap().report.effective_mass;
            let free = m(ImpactOptions::PAPER);
            let ankle = m(ImpactOptions {
                ankle: Joint::Locked,
                ..ImpactOptions::PAPER
            });
            let rigid = m(ImpactOptions::RIGID_LEG);
            assert!(free <= ankle * (1.0 + 1e-12), "s {s} beta {beta}");
            assert!(ankle <= rigid * (1.0 + 1e-12), "s {s} beta {beta}");
            // m_e = twice the absorbed energy at ydot_A = -1 m/s (plastic, sticking).
            let r = evaluate_with(&body, &td, &ImpactOptions::RIGID_LEG).unwrap();
            assert!((2.0 * r.report.cmske - r.report.effective_mass).abs() < 1e-9 * rigid);
        }
    }
}

/// Bad options are refused with errors naming them.
#[test]
fn bad_options_are_named() {
    let body = Body::table_1();
    let td = Touchdown::new([0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.0], 0.5);
    let e = evaluate_with(
        &body,
        &td,
        &ImpactOptions {
            restitution: 2.0,
            ..ImpactOptions::PAPER
        },
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "restitution = 2.0 must be a number in [0, 1]"
    );
    let e = evaluate_with(
        &body,
        &td,
        &ImpactOptions {
            friction: Some(-0.1),
            ..ImpactOptions::PAPER
        },
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "friction = -0.1 must be a finite number >= 0"
    );
    let _ = Matrix2::<f64>::identity();
}

/// How often the sticking impulse pushes along the pre-impact slip (where Coulomb's sliding
/// impact is not continuous with the sticking one at the friction needed) over running
/// touchdowns: forward speeds 2-6 m/s, downward 0.5-1.5 m/s, shank and thigh within +-20
/// degrees, every strike index. The count is printed; the test fails if it is not rare.
#[test]
fn sliding_along_the_slip_is_rare_in_running_touchdowns() {
    let body = Body::table_1();
    let (mut along, mut total) = (0u32, 0u32);
    for vx in [2.0, 4.0, 6.0] {
        for vy in [-0.5, -1.0, -1.5] {
            for beta in [-0.35, -0.17, 0.0, 0.17, 0.35] {
                for gamma in [-0.35, 0.0, 0.35] {
                    for alpha in [-0.2, 0.0, 0.2, 0.4] {
                        for s in [0.0, 0.25, 0.5, 0.75, 1.0] {
                            let td = Touchdown::new(
                                [0.0, 0.0, alpha, beta, gamma],
                                [vx, vy, 0.0, 0.0, 0.0],
                                s,
                            );
                            let r = evaluate(&body, &td).unwrap();
                            let phi = footstrike_model::constraint_jacobian(&body, &td.q, s);
                            let v = phi * td.qdot;
                            total += 1;
                            if r.impulse[0] * v[0] > 0.0 {
                                along += 1;
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!("sticking impulse along the slip: {along} of {total} running touchdowns");
    assert!(
        f64::from(along) < 0.05 * f64::from(total),
        "{along} of {total}"
    );
}
