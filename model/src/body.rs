//! Body parameters of the leg model: Table 1 of Bencsik & Zelei.
//!
//! Four bodies: the point mass `m_b` at the hip H (trunk, arms, head and the other leg), the
//! thigh (t), the shank (s) and the foot (f). Each segment has a mass `m`, a moment of inertia
//! `J` about its centre of mass, a length `l` and the distance `d` of its centre of mass from
//! the segment's **proximal** end (hip for the thigh, knee for the shank, ankle for the foot).
//!
//! [`BodyParameters`] is the plain, serialisable set of thirteen numbers; [`Body`] is a
//! validated set with the merged masses of the paper precomputed
//! (`m_0 = m_b + m_t + m_s + m_f`, `m_bts = m_b + m_t + m_s`, `m_bt = m_b + m_t`). Every
//! evaluation takes a [`Body`], so an invalid body cannot reach the mechanics.

use crate::error::ParameterError;

/// The thirteen inertial and geometric values of Table 1, SI units (kg, kg m^2, m).
///
/// `Default` is Table 1 as printed: an average 24-year-old male of 73 kg and 1.731 m. Note that
/// Table 1's foot inertia `J_f = 0.456e-3 kg m^2` is not the homogeneous-rod value
/// `m_f l_f^2 / 12 = 6.26e-3 kg m^2` the text claims (`docs/model.md`, Table 1); it is used as printed.
///
/// Deserialising (TOML or JSON) starts from Table 1, so a file names only what it overrides;
/// unknown keys are rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct BodyParameters {
    /// Point mass at the hip (trunk, arms, head, other leg), kg.
    pub m_b: f64,
    /// Thigh mass, kg.
    pub m_t: f64,
    /// Shank mass, kg.
    pub m_s: f64,
    /// Foot mass, kg.
    pub m_f: f64,
    /// Thigh moment of inertia about its centre of mass, kg m^2.
    pub j_t: f64,
    /// Shank moment of inertia about its centre of mass, kg m^2.
    pub j_s: f64,
    /// Foot moment of inertia about its centre of mass, kg m^2.
    pub j_f: f64,
    /// Thigh length, knee K to hip H, m.
    pub l_t: f64,
    /// Shank length, ankle B to knee K, m.
    pub l_s: f64,
    /// Foot length, toe A to ankle B, m.
    pub l_f: f64,
    /// Thigh centre of mass measured from the hip H, m.
    pub d_t: f64,
    /// Shank centre of mass measured from the knee K, m.
    pub d_s: f64,
    /// Foot centre of mass measured from the ankle B, m.
    pub d_f: f64,
}

impl BodyParameters {
    /// Table 1 of the paper.
    pub const TABLE_1: BodyParameters = BodyParameters {
        m_b: 58.5,
        m_t: 10.3,
        m_s: 3.16,
        m_f: 1.00,
        j_t: 139e-3,
        j_s: 48.2e-3,
        j_f: 0.456e-3,
        l_t: 0.402,
        l_s: 0.428,
        l_f: 0.274,
        d_t: 0.164,
        d_s: 0.188,
        d_f: 0.032,
    };

    /// The parameters as `(name, value)` pairs, in the order of Table 1's columns.
    pub fn named_values(&self) -> [(&'static str, f64); 13] {
        [
            ("m_b", self.m_b),
            ("m_t", self.m_t),
            ("m_s", self.m_s),
            ("m_f", self.m_f),
            ("j_t", self.j_t),
            ("j_s", self.j_s),
            ("j_f", self.j_f),
            ("l_t", self.l_t),
            ("l_s", self.l_s),
            ("l_f", self.l_f),
            ("d_t", self.d_t),
            ("d_s", self.d_s),
            ("d_f", self.d_f),
        ]
    }

    /// The values in the order of [`BodyParameters::named_values`].
    pub fn values(&self) -> [f64; 13] {
        self.named_values().map(|(_, v)| v)
    }

    /// The parameters from their values in the order of [`BodyParameters::named_values`]
    /// (not validated: [`BodyParameters::validate`] checks them).
    pub fn from_values(v: [f64; 13]) -> Self {
        let [
            m_b,
            m_t,
            m_s,
            m_f,
            j_t,
            j_s,
            j_f,
            l_t,
            l_s,
            l_f,
            d_t,
            d_s,
            d_f,
        ] = v;
        BodyParameters {
            m_b,
            m_t,
            m_s,
            m_f,
            j_t,
            j_s,
            j_f,
            l_t,
            l_s,
            l_f,
            d_t,
            d_s,
            d_f,
        }
    }

    /// Checks that the parameters describe a physical body: every value finite and strictly
    /// positive, and every centre of mass strictly inside its segment (`0 < d < l`).
    ///
    /// The first offending parameter is reported by name with its value.
    pub fn validate(&self) -> Result<(), ParameterError> {
        for (name, value) in self.named_values() {
            if !value.is_finite() {
                return Err(ParameterError::NotFinite { name, value });
            }
            if value <= 0.0 {
                return Err(ParameterError::NotPositive { name, value });
            }
        }
        for (d_name, d, l_name, l) in [
            ("d_t", self.d_t, "l_t", self.l_t),
            ("d_s", self.d_s, "l_s", self.l_s),
            ("d_f", self.d_f, "l_f", self.l_f),
        ] {
            if d >= l {
                return Err(ParameterError::CentreOfMassOutsideSegment {
                    name: d_name,
                    value: d,
                    length_name: l_name,
                    length: l,
                });
            }
        }
        Ok(())
    }

    /// Parses a TOML document of overrides (feature `toml`) on top of Table 1 and validates the result.
    ///
    /// ```
    /// use footstrike_model::BodyParameters;
    /// let p = BodyParameters::from_toml_str("m_b = 60.0\nl_f = 0.26").unwrap();
    /// assert_eq!(p.m_b, 60.0);
    /// assert_eq!(p.m_t, BodyParameters::TABLE_1.m_t);
    /// ```
    #[cfg(feature = "toml")]
    pub fn from_toml_str(text: &str) -> Result<Self, ParameterError> {
        let params: BodyParameters =
            toml::from_str(text).map_err(|e| ParameterError::Toml(e.to_string()))?;
        params.validate()?;
        Ok(params)
    }

    /// Height of the subject Table 1 describes (section 2.2), m.
    pub const TABLE_1_HEIGHT: f64 = 1.731;

    /// Table 1 scaled to a subject of `mass` (kg) and `height` (m) by geometric similarity.
    ///
    /// With `k_m = mass / m_0` (`m_0 = 72.96 kg`) and `k_l = height / 1.731 m`: every mass is
    /// multiplied by `k_m`, every length `l` and centre-of-mass distance `d` by `k_l`, every
    /// moment of inertia (`J ~ m l^2`) by `k_m k_l^2`. The total mass is then `mass` and the
    /// segment proportions stay those of Table 1. Errors name `mass` or `height` when either
    /// is not a finite positive number.
    pub fn scaled_to(mass: f64, height: f64) -> Result<Self, ParameterError> {
        for (name, value) in [("mass", mass), ("height", height)] {
            if !value.is_finite() {
                return Err(ParameterError::NotFinite { name, value });
            }
            if value <= 0.0 {
                return Err(ParameterError::NotPositive { name, value });
            }
        }
        let t = Self::TABLE_1;
        let km = mass / t.total_mass();
        let kl = height / Self::TABLE_1_HEIGHT;
        let kj = km * kl * kl;
        let p = BodyParameters {
            m_b: t.m_b * km,
            m_t: t.m_t * km,
            m_s: t.m_s * km,
            m_f: t.m_f * km,
            j_t: t.j_t * kj,
            j_s: t.j_s * kj,
            j_f: t.j_f * kj,
            l_t: t.l_t * kl,
            l_s: t.l_s * kl,
            l_f: t.l_f * kl,
            d_t: t.d_t * kl,
            d_s: t.d_s * kl,
            d_f: t.d_f * kl,
        };
        p.validate()?;
        Ok(p)
    }

    /// Total mass `m_0 = m_b + m_t + m_s + m_f`, kg (72.96 kg for Table 1).
    pub fn total_mass(&self) -> f64 {
        self.m_b + self.m_t + self.m_s + self.m_f
    }
}

impl Default for BodyParameters {
    fn default() -> Self {
        Self::TABLE_1
    }
}

/// A validated body with the paper's merged masses precomputed (section 2.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    params: BodyParameters,
    /// `m_0 = m_b + m_t + m_s + m_f`.
    pub(crate) m_0: f64,
    /// `m_bts = m_b + m_t + m_s`.
    pub(crate) m_bts: f64,
    /// `m_bt = m_b + m_t`.
    pub(crate) m_bt: f64,
}

impl Body {
    /// Validates `params` (see [`BodyParameters::validate`]) and precomputes merged masses.
    pub fn new(params: BodyParameters) -> Result<Self, ParameterError> {
        params.validate()?;
        let m_bt = params.m_b + params.m_t;
        let m_bts = m_bt + params.m_s;
        let m_0 = m_bts + params.m_f;
        Ok(Body {
            params,
            m_0,
            m_bts,
            m_bt,
        })
    }

    /// The body of Table 1.
    pub fn table_1() -> Self {
        Body::new(BodyParameters::TABLE_1).expect("Table 1 is a valid body")
    }

    /// The parameters this body was built from.
    pub fn params(&self) -> &BodyParameters {
        &self.params
    }
}

impl Default for Body {
    fn default() -> Self {
        Body::table_1()
    }
}

impl TryFrom<BodyParameters> for Body {
    type Error = ParameterError;
    fn try_from(params: BodyParameters) -> Result<Self, Self::Error> {
        Body::new(params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_1_total_mass_is_72_96_kg() {
        assert!((BodyParameters::TABLE_1.total_mass() - 72.96).abs() < 1e-12);
        let body = Body::table_1();
        assert!((body.m_0 - 72.96).abs() < 1e-12);
        assert!((body.m_bts - 71.96).abs() < 1e-12);
        assert!((body.m_bt - 68.8).abs() < 1e-12);
    }

    #[test]
    fn thigh_and_shank_inertias_are_homogeneous_rods() {
        // The paper's claim holds for thigh and shank to the printed precision (3 digits).
        let p = BodyParameters::TABLE_1;
        let rod = |m: f64, l: f64| m * l * l / 12.0;
        assert!((rod(p.m_t, p.l_t) - p.j_t).abs() / p.j_t < 0.01);
        assert!((rod(p.m_s, p.l_s) - p.j_s).abs() / p.j_s < 0.01);
        // ...and not for the foot (`docs/model.md`): the rod value is over ten times larger.
        assert!(rod(p.m_f, p.l_f) > 10.0 * p.j_f);
    }

    #[test]
    fn every_parameter_must_be_positive_and_finite() {
        for i in 0..13 {
            for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut p = BodyParameters::TABLE_1;
                let name = p.named_values()[i].0;
                set(&mut p, name, bad);
                let err = Body::new(p).unwrap_err();
                let msg = err.to_string();
                assert!(msg.contains(name), "{msg} should name {name}");
                assert_eq!(err.parameter(), Some(name));
            }
        }
    }

    #[test]
    fn centre_of_mass_must_lie_inside_the_segment() {
        for (d, l) in [("d_t", "l_t"), ("d_s", "l_s"), ("d_f", "l_f")] {
            let mut p = BodyParameters::TABLE_1;
            let length = p.named_values().iter().find(|(n, _)| *n == l).unwrap().1;
            set(&mut p, d, length);
            let msg = Body::new(p).unwrap_err().to_string();
            assert!(msg.contains(d) && msg.contains(l), "{msg}");
            set(&mut p, d, length * 1.5);
            assert!(Body::new(p).is_err());
        }
    }

    #[cfg(feature = "toml")]
    #[test]
    fn toml_overrides_start_from_table_1() {
        let p = BodyParameters::from_toml_str("m_b = 61.5\nj_f = 6.26e-3\n").unwrap();
        assert_eq!(p.m_b, 61.5);
        assert_eq!(p.j_f, 6.26e-3);
        assert_eq!(p.l_t, BodyParameters::TABLE_1.l_t);
        assert_eq!(
            BodyParameters::from_toml_str("").unwrap(),
            BodyParameters::TABLE_1
        );
    }

    #[cfg(feature = "toml")]
    #[test]
    fn toml_errors_are_reported() {
        let unknown = BodyParameters::from_toml_str("m_x = 1.0").unwrap_err();
        assert!(unknown.to_string().contains("m_x"), "{unknown}");
        let wrong_type = BodyParameters::from_toml_str("m_b = \"heavy\"").unwrap_err();
        assert!(wrong_type.to_string().contains("m_b"), "{wrong_type}");
        let invalid = BodyParameters::from_toml_str("d_f = 0.3").unwrap_err();
        assert!(invalid.to_string().contains("d_f"), "{invalid}");
        let malformed = BodyParameters::from_toml_str("m_b = ").unwrap_err();
        assert!(matches!(malformed, ParameterError::Toml(_)));
    }

    #[test]
    fn scaling_keeps_proportions_and_reaches_the_subject_mass() {
        let same = BodyParameters::scaled_to(72.96, BodyParameters::TABLE_1_HEIGHT).unwrap();
        for ((n, a), (_, b)) in same
            .named_values()
            .iter()
            .zip(BodyParameters::TABLE_1.named_values())
        {
            assert!((a - b).abs() <= 1e-12 * b, "{n}: {a} vs {b}");
        }
        let p = BodyParameters::scaled_to(60.0, 1.60).unwrap();
        assert!((p.total_mass() - 60.0).abs() < 1e-12);
        let kl = 1.60 / BodyParameters::TABLE_1_HEIGHT;
        assert!((p.l_s / BodyParameters::TABLE_1.l_s - kl).abs() < 1e-12);
        // J ~ m l^2: the thigh stays a homogeneous rod.
        assert!((p.j_t / (p.m_t * p.l_t * p.l_t) - 139e-3 / (10.3 * 0.402 * 0.402)).abs() < 1e-12);
        for (m, h, name) in [
            (0.0, 1.7, "mass"),
            (70.0, f64::NAN, "height"),
            (-1.0, 1.7, "mass"),
        ] {
            let e = BodyParameters::scaled_to(m, h).unwrap_err();
            assert_eq!(e.parameter(), Some(name), "{e}");
        }
    }

    fn set(p: &mut BodyParameters, name: &str, value: f64) {
        let field = match name {
            "m_b" => &mut p.m_b,
            "m_t" => &mut p.m_t,
            "m_s" => &mut p.m_s,
            "m_f" => &mut p.m_f,
            "j_t" => &mut p.j_t,
            "j_s" => &mut p.j_s,
            "j_f" => &mut p.j_f,
            "l_t" => &mut p.l_t,
            "l_s" => &mut p.l_s,
            "l_f" => &mut p.l_f,
            "d_t" => &mut p.d_t,
            "d_s" => &mut p.d_s,
            "d_f" => &mut p.d_f,
            _ => unreachable!("unknown parameter {name}"),
        };
        *field = value;
    }
}
