//! [`ModelOptions`]: which variant of the model a touchdown asks for, as it travels (JSON
//! lines, and the version-2 iceoryx2 payload). The model's own type is
//! `footstrike_model::ImpactOptions`; the defaults here are the paper's model.

use footstrike_model::{ImpactOptions, Joint, LegModel};
use serde::{Deserialize, Serialize};

/// A joint during the impact.
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointSetting {
    /// No impulsive moment (the paper).
    #[default]
    Free = 0,
    /// Locked for the impact: its relative angular velocity does not jump.
    Locked = 1,
}

/// Which segments the leg has.
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum LegSetting {
    /// Foot, shank, thigh and the body's point mass (the paper).
    #[default]
    #[serde(rename = "full")]
    Full = 0,
    /// Foot and shank only (the paper's reference \[14\]).
    #[serde(rename = "foot-shank")]
    FootShank = 1,
}

/// The model options of one touchdown; `Default` is the paper's model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelOptions {
    /// The ankle: `"free"` or `"locked"`.
    pub ankle: JointSetting,
    /// The knee: `"free"` or `"locked"`.
    pub knee: JointSetting,
    /// Coefficient of restitution `e` in `[0, 1]` (0: plastic, the paper).
    pub restitution: f64,
    /// Floor friction coefficient `mu >= 0`; absent: the contact never slips (the paper).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// `"full"` or `"foot-shank"`.
    pub leg: LegSetting,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions::PAPER
    }
}

impl ModelOptions {
    /// The paper's model.
    pub const PAPER: ModelOptions = ModelOptions {
        ankle: JointSetting::Free,
        knee: JointSetting::Free,
        restitution: 0.0,
        friction: None,
        leg: LegSetting::Full,
    };

    /// Whether these are the paper's options.
    pub fn is_paper(&self) -> bool {
        *self == ModelOptions::PAPER
    }
}

impl JointSetting {
    /// `"free"` or `"locked"`.
    pub fn name(self) -> &'static str {
        match self {
            JointSetting::Free => "free",
            JointSetting::Locked => "locked",
        }
    }

    /// Parses `"free"` or `"locked"`.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "free" => Some(JointSetting::Free),
            "locked" => Some(JointSetting::Locked),
            _ => None,
        }
    }
}

impl LegSetting {
    /// `"full"` or `"foot-shank"`.
    pub fn name(self) -> &'static str {
        match self {
            LegSetting::Full => "full",
            LegSetting::FootShank => "foot-shank",
        }
    }

    /// Parses `"full"` or `"foot-shank"`.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "full" => Some(LegSetting::Full),
            "foot-shank" => Some(LegSetting::FootShank),
            _ => None,
        }
    }
}

impl From<ModelOptions> for ImpactOptions {
    /// The model's options for the options a message or line asks for (the model checks the
    /// numbers).
    fn from(o: ModelOptions) -> ImpactOptions {
        let joint = |j: JointSetting| match j {
            JointSetting::Free => Joint::Free,
            JointSetting::Locked => Joint::Locked,
        };
        ImpactOptions {
            ankle: joint(o.ankle),
            knee: joint(o.knee),
            restitution: o.restitution,
            friction: o.friction,
            leg: match o.leg {
                LegSetting::Full => LegModel::Full,
                LegSetting::FootShank => LegModel::FootShank,
            },
        }
    }
}

impl From<ImpactOptions> for ModelOptions {
    /// The options as a message or line carries them.
    fn from(o: ImpactOptions) -> ModelOptions {
        let joint = |j: Joint| match j {
            Joint::Free => JointSetting::Free,
            Joint::Locked => JointSetting::Locked,
        };
        ModelOptions {
            ankle: joint(o.ankle),
            knee: joint(o.knee),
            restitution: o.restitution,
            friction: o.friction,
            leg: match o.leg {
                LegModel::Full => LegSetting::Full,
                LegModel::FootShank => LegSetting::FootShank,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_convert_both_ways() {
        let o = ModelOptions {
            ankle: JointSetting::Locked,
            knee: JointSetting::Free,
            restitution: 0.25,
            friction: Some(0.4),
            leg: LegSetting::FootShank,
        };
        let m = ImpactOptions::from(o);
        assert_eq!(m.ankle, Joint::Locked);
        assert_eq!(m.leg, LegModel::FootShank);
        assert_eq!(ModelOptions::from(m), o);
        assert!(ImpactOptions::from(ModelOptions::PAPER).is_paper());
    }
}
