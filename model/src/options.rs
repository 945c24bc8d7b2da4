//! Model variants: which joints are locked for the impact, how elastic and how slippery the
//! contact is, and which segments the leg has.
//!
//! [`ImpactOptions::PAPER`] (the default) is the paper's model: free ankle and knee, a
//! perfectly plastic contact (assumption ii) that does not slip (assumption iii), the
//! five-DoF leg. Every other setting is a variant evaluated by [`crate::evaluate_with`]; the
//! paper's setting there gives exactly what [`crate::evaluate`] gives.

use crate::error::TouchdownError;

/// A joint during the impact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Joint {
    /// Free: no impulsive moment (the paper's assumption, muscles and tendons compliant).
    #[default]
    Free,
    /// Locked for the impact: the joint carries an impulsive moment, so its relative angular
    /// velocity is the same after the impact as before.
    Locked,
}

impl Joint {
    /// `"free"` or `"locked"`.
    pub fn name(self) -> &'static str {
        match self {
            Joint::Free => "free",
            Joint::Locked => "locked",
        }
    }

    /// Parses `"free"` or `"locked"`.
    pub fn from_name(name: &str) -> Option<Joint> {
        match name {
            "free" => Some(Joint::Free),
            "locked" => Some(Joint::Locked),
            _ => None,
        }
    }

    /// Whether the joint is locked.
    pub fn is_locked(self) -> bool {
        self == Joint::Locked
    }
}

/// Which segments the leg has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LegModel {
    /// The paper's leg: foot, shank, thigh and the body's point mass at the hip, five DoF.
    #[default]
    Full,
    /// The foot-shank model the paper compares with (its reference \[14\], Fig. 2 right): foot
    /// and shank only, joined at the ankle; the thigh and the body are not carried (their
    /// masses and the thigh's inertia are left out), so `q = [x_A, y_A, alpha, beta]` and the
    /// thigh angle `gamma` and its rate pass through the impact unchanged.
    FootShank,
}

impl LegModel {
    /// `"full"` or `"foot-shank"`.
    pub fn name(self) -> &'static str {
        match self {
            LegModel::Full => "full",
            LegModel::FootShank => "foot-shank",
        }
    }

    /// Parses `"full"` or `"foot-shank"`.
    pub fn from_name(name: &str) -> Option<LegModel> {
        match name {
            "full" => Some(LegModel::Full),
            "foot-shank" => Some(LegModel::FootShank),
            _ => None,
        }
    }
}

/// The model options of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactOptions {
    /// The ankle (foot-shank joint).
    pub ankle: Joint,
    /// The knee (shank-thigh joint). Ignored by [`LegModel::FootShank`], which has no thigh.
    pub knee: Joint,
    /// Coefficient of restitution `e` in `[0, 1]` on the normal contact impulse (Poisson's
    /// hypothesis: the restitution impulse is `e` times the compression impulse); 0 is the
    /// paper's perfectly plastic contact.
    pub restitution: f64,
    /// Coulomb friction coefficient of the floor, `mu >= 0`; `None` is the paper's contact
    /// that never slips.
    pub friction: Option<f64>,
    /// Which segments the leg has.
    pub leg: LegModel,
}

impl Default for ImpactOptions {
    fn default() -> Self {
        ImpactOptions::PAPER
    }
}

impl ImpactOptions {
    /// The paper's model.
    pub const PAPER: ImpactOptions = ImpactOptions {
        ankle: Joint::Free,
        knee: Joint::Free,
        restitution: 0.0,
        friction: None,
        leg: LegModel::Full,
    };

    /// The rigid leg: ankle and knee locked, everything else as the paper.
    pub const RIGID_LEG: ImpactOptions = ImpactOptions {
        ankle: Joint::Locked,
        knee: Joint::Locked,
        ..ImpactOptions::PAPER
    };

    /// Whether these are the paper's options.
    pub fn is_paper(&self) -> bool {
        *self == ImpactOptions::PAPER
    }

    /// Checks the numbers: `0 <= e <= 1`, `mu >= 0`, both finite.
    pub fn validate(&self) -> Result<(), TouchdownError> {
        let e = self.restitution;
        if !(e.is_finite() && (0.0..=1.0).contains(&e)) {
            return Err(TouchdownError::InvalidOption {
                name: "restitution",
                value: e,
                expected: "a number in [0, 1]",
            });
        }
        if let Some(mu) = self.friction
            && !(mu.is_finite() && mu >= 0.0)
        {
            return Err(TouchdownError::InvalidOption {
                name: "friction",
                value: mu,
                expected: "a finite number >= 0",
            });
        }
        Ok(())
    }

    /// The locked joints' rows of the joint-velocity constraint `J qdot` (see
    /// [`crate::general`]): ankle `alphadot + betadot`, knee `betadot - gammadot`. The knee of
    /// the foot-shank model is never locked (there is no thigh).
    pub(crate) fn locked_rows(&self) -> (bool, bool) {
        let knee = self.knee.is_locked() && self.leg == LegModel::Full;
        (self.ankle.is_locked(), knee)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_numbers_are_refused() {
        for j in [Joint::Free, Joint::Locked] {
            assert_eq!(Joint::from_name(j.name()), Some(j));
        }
        for l in [LegModel::Full, LegModel::FootShank] {
            assert_eq!(LegModel::from_name(l.name()), Some(l));
        }
        assert_eq!(Joint::from_name("stiff"), None);
        assert!(ImpactOptions::PAPER.is_paper());
        assert!(!ImpactOptions::RIGID_LEG.is_paper());
        for e in [-0.1, 1.5, f64::NAN] {
            let o = ImpactOptions {
                restitution: e,
                ..ImpactOptions::PAPER
            };
            assert!(matches!(
                o.validate(),
                Err(TouchdownError::InvalidOption {
                    name: "restitution",
                    ..
                })
            ));
        }
        for mu in [-1.0, f64::INFINITY] {
            let o = ImpactOptions {
                friction: Some(mu),
                ..ImpactOptions::PAPER
            };
            assert!(o.validate().is_err());
        }
        assert!(ImpactOptions::RIGID_LEG.validate().is_ok());
    }
}
