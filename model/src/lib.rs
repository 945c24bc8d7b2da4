//! The touchdown impact model of Bencsik & Zelei, "Running Form Analysis Based on Impact
//! Dynamics – A Minimally Complex Mechanical Model" (Periodica Polytechnica Mechanical
//! Engineering).
//!
//! A planar 5-DoF leg (foot, shank, thigh and a point mass for the rest of the body) with
//! generalised coordinates `q = [x_A, y_A, alpha, beta, gamma]` (eq. 1). At touchdown the ground
//! contact at strike index `s` is an instantly arising constraint; the impact map projects the
//! pre-impact velocities onto the admissible motion space.
//!
//! Pure mechanics: no I/O, no allocation per evaluation. One concept per module:
//! [`body`] (Table 1), [`kinematics`], [`mass_matrix`] (eq. 2), [`contact`] (eq. 3-4, 11),
//! [`impact`] (eq. 6-13), with [`trig`] for the sines and cosines; [`batch`] evaluates many
//! touchdowns four at a time, bit for bit as [`evaluate`] does each. The variants of the model
//! (locked joints, restitution, friction-limited sliding, the foot-shank leg) are [`options`],
//! evaluated by [`general`] with [`friction`]; the paper's model is their special case.
//!
//! [`mass_matrix`]: mod@mass_matrix

pub mod batch;
pub mod body;
pub mod contact;
pub mod error;
pub mod friction;
pub mod general;
pub mod impact;
pub mod kinematics;
mod lanes;
pub mod mass_matrix;
pub mod options;
pub mod trig;

#[doc(hidden)]
pub use batch::{
    CodePath, evaluate_each_via, evaluate_each_with_via, evaluate_fours_with_via,
    evaluate_rows_with_via,
};
pub use batch::{
    FourReports, Handed, RowsError, TouchdownRows, evaluate_fours_with, evaluate_rows_with,
};
pub use batch::{evaluate_each, evaluate_each_with, evaluate_many, evaluate_many_with};
pub use body::{Body, BodyParameters};
pub use contact::{constraint, constraint_jacobian};
pub use error::{COORDINATE_NAMES, ParameterError, TouchdownError, TouchdownField};
pub use general::{VariantReport, evaluate_with};
pub use impact::{ImpactMap, ImpactReport, Touchdown, evaluate};
pub use kinematics::Landmarks;
pub use mass_matrix::{foot_shank_mass_matrix, kinetic_energy, mass_matrix};
pub use options::{ImpactOptions, Joint, LegModel};

/// Foot strike pattern from the strike index (paper section 2.1, after Souza \[13\]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StrikePattern {
    /// Rearfoot (heel) strike, `0 <= s < 1/3`.
    Rearfoot,
    /// Midfoot strike, `1/3 <= s < 2/3`.
    Midfoot,
    /// Forefoot strike, `2/3 <= s <= 1`.
    Forefoot,
}

impl StrikePattern {
    /// Classifies a strike index in `[0, 1]` (the paper's bounds 0.33 and 0.66 read as thirds).
    pub fn from_strike_index(s: f64) -> Self {
        if s < 1.0 / 3.0 {
            StrikePattern::Rearfoot
        } else if s < 2.0 / 3.0 {
            StrikePattern::Midfoot
        } else {
            StrikePattern::Forefoot
        }
    }

    /// The usual abbreviation: `RFS`, `MFS` or `FFS`.
    pub fn abbreviation(self) -> &'static str {
        match self {
            StrikePattern::Rearfoot => "RFS",
            StrikePattern::Midfoot => "MFS",
            StrikePattern::Forefoot => "FFS",
        }
    }
}
