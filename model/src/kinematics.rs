//! Forward kinematics of the planar leg: joint and centre-of-mass positions from `q`.
//!
//! Conventions (`docs/model.md`, Fig. 4 of the paper): `x` forward, `y` up,
//! `q = [x_A, y_A, alpha, beta, gamma]` (eq. 1). A is the toe; the foot runs from A back to the
//! ankle B along `u_f = (-cos alpha, sin alpha)`, the shank from B to the knee K along
//! `u_s = (-sin beta, cos beta)`, the thigh from K to the hip H along
//! `u_t = (-sin gamma, cos gamma)`:
//!
//! ```text
//! B = A + l_f u_f,   K = B + l_s u_s,   H = K + l_t u_t
//! ```
//!
//! Centres of mass are measured from the proximal end of each segment (Table 1):
//! foot `B - d_f u_f`, shank `K - d_s u_s`, thigh `H - d_t u_t`; the point mass `m_b` is at H.
//! The contact point for strike index `s` is `O = A + (1 - s) l_f u_f` (eq. 3).

use nalgebra::{Vector2, Vector5};

use crate::body::Body;
use crate::trig::sin_cos;

/// Unit vector from toe A to ankle B: `u_f = (-cos alpha, sin alpha)`.
pub fn foot_axis(alpha: f64) -> Vector2<f64> {
    let (s, c) = sin_cos(alpha);
    Vector2::new(-c, s)
}

/// Unit vector from ankle B to knee K (`beta`) or knee K to hip H (`gamma`):
/// `u = (-sin angle, cos angle)`.
pub fn leg_axis(angle: f64) -> Vector2<f64> {
    let (s, c) = sin_cos(angle);
    Vector2::new(-s, c)
}

/// Positions in the sagittal plane of every landmark of the model, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmarks {
    /// Toe, the distal end of the foot (`q[0..2]`).
    pub toe: Vector2<f64>,
    /// Ankle B.
    pub ankle: Vector2<f64>,
    /// Knee K.
    pub knee: Vector2<f64>,
    /// Hip H, where the point mass `m_b` sits.
    pub hip: Vector2<f64>,
    /// Foot centre of mass, `B - d_f u_f`.
    pub foot_com: Vector2<f64>,
    /// Shank centre of mass, `K - d_s u_s`.
    pub shank_com: Vector2<f64>,
    /// Thigh centre of mass, `H - d_t u_t`.
    pub thigh_com: Vector2<f64>,
}

impl Landmarks {
    /// Forward kinematics of pose `q` for `body`.
    pub fn new(body: &Body, q: &Vector5<f64>) -> Self {
        let p = body.params();
        let u_f = foot_axis(q[2]);
        let u_s = leg_axis(q[3]);
        let u_t = leg_axis(q[4]);
        let toe = Vector2::new(q[0], q[1]);
        let ankle = toe + p.l_f * u_f;
        let knee = ankle + p.l_s * u_s;
        let hip = knee + p.l_t * u_t;
        Landmarks {
            toe,
            ankle,
            knee,
            hip,
            foot_com: ankle - p.d_f * u_f,
            shank_com: knee - p.d_s * u_s,
            thigh_com: hip - p.d_t * u_t,
        }
    }

    /// Centre of mass of the whole body (the four masses), metres.
    pub fn centre_of_mass(&self, body: &Body) -> Vector2<f64> {
        let p = body.params();
        (p.m_f * self.foot_com + p.m_s * self.shank_com + p.m_t * self.thigh_com + p.m_b * self.hip)
            / body.m_0
    }
}

/// Contact point O for strike index `s`: `O = A + (1 - s) l_f u_f` (eq. 3); `s = 0` is the heel
/// (O = B), `s = 1` the toe (O = A).
pub fn contact_point(body: &Body, q: &Vector5<f64>, strike_index: f64) -> Vector2<f64> {
    Vector2::new(q[0], q[1]) + (1.0 - strike_index) * body.params().l_f * foot_axis(q[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upright_pose_stacks_the_segments() {
        let body = Body::table_1();
        let p = *body.params();
        let lm = Landmarks::new(&body, &Vector5::new(0.1, 0.0, 0.0, 0.0, 0.0));
        assert_eq!(lm.ankle, Vector2::new(0.1 - p.l_f, 0.0));
        assert!((lm.knee - Vector2::new(0.1 - p.l_f, p.l_s)).norm() < 1e-15);
        assert!((lm.hip - Vector2::new(0.1 - p.l_f, p.l_s + p.l_t)).norm() < 1e-15);
        assert!((lm.thigh_com.y - (p.l_s + p.l_t - p.d_t)).abs() < 1e-15);
        assert!((lm.shank_com.y - (p.l_s - p.d_s)).abs() < 1e-15);
        assert!((lm.foot_com.x - (0.1 - p.l_f + p.d_f)).abs() < 1e-15);
    }

    #[test]
    fn positive_beta_puts_the_knee_behind_the_ankle() {
        let body = Body::table_1();
        let lm = Landmarks::new(&body, &Vector5::new(0.0, 0.0, 0.0, 0.3, 0.3));
        assert!(lm.knee.x < lm.ankle.x && lm.hip.x < lm.knee.x);
        let lifted = Landmarks::new(&body, &Vector5::new(0.0, 0.0, 0.2, 0.0, 0.0));
        assert!(lifted.ankle.y > lifted.toe.y, "alpha > 0 lifts the ankle");
    }

    #[test]
    fn segment_lengths_are_preserved() {
        let body = Body::table_1();
        let p = *body.params();
        let lm = Landmarks::new(&body, &Vector5::new(0.3, -0.2, 0.7, -1.1, 2.0));
        assert!(((lm.ankle - lm.toe).norm() - p.l_f).abs() < 1e-14);
        assert!(((lm.knee - lm.ankle).norm() - p.l_s).abs() < 1e-14);
        assert!(((lm.hip - lm.knee).norm() - p.l_t).abs() < 1e-14);
    }

    #[test]
    fn contact_point_runs_from_heel_to_toe() {
        let body = Body::table_1();
        let q = Vector5::new(0.2, 0.05, 0.3, 0.1, 0.2);
        let lm = Landmarks::new(&body, &q);
        assert!((contact_point(&body, &q, 0.0) - lm.ankle).norm() < 1e-15);
        assert!((contact_point(&body, &q, 1.0) - lm.toe).norm() < 1e-15);
    }
}
