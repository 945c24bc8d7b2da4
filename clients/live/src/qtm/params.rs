//! The parameters a client reads before streaming (`GetParameters General 3D Force`), as the
//! XML QTM sends: `<QTM_Parameters_Ver_1.24>` with `<General><Frequency>` (the capture rate,
//! Hz), `<The_3D>` (`<AxisUpwards>`, `<Labels>` count and one `<Label><Name>` per marker, in
//! the order of the 3D component's markers) and `<Force>` (`<Unit_Length>`, `<Unit_Force>`
//! and one `<Plate>` per plate with `<Plate_ID>`, `<Name>`, `<Frequency>`). What else QTM sends
//! (colours, bones, channels, calibration matrices, plate corners) is ignored.

use crate::qtm::command::Version;

/// One force plate.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateParams {
    /// `Plate_ID`: the id in the force component.
    pub id: u32,
    /// Its name.
    pub name: String,
    /// Its sampling rate, Hz.
    pub frequency_hz: f64,
}

/// The parameters of a capture.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    /// Capture (marker frame) rate, Hz.
    pub frequency_hz: f64,
    /// `AxisUpwards` (`+Z`, ...), when sent.
    pub axis_upwards: Option<String>,
    /// The 3D labels, in the order of the 3D component.
    pub labels: Vec<String>,
    /// Length unit of the force plates' application points (QTM: `mm`).
    pub force_length_unit: String,
    /// The force plates, in the order of the force component.
    pub plates: Vec<PlateParams>,
}

/// Why a parameters document cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamsError {
    /// Not XML.
    #[error("not XML: {0}")]
    Xml(String),
    /// An element the client needs is missing.
    #[error("no <{0}> in the parameters")]
    Missing(&'static str),
    /// A value that cannot be read.
    #[error("<{element}> = {value:?} is not {expected}")]
    Value {
        /// The element.
        element: &'static str,
        /// Its text.
        value: String,
        /// What it should be.
        expected: &'static str,
    },
    /// `Labels` says one count, the `Label` elements another.
    #[error("<Labels> says {said} markers, {found} <Label> elements follow")]
    LabelCount {
        /// The count of `Labels`.
        said: usize,
        /// The labels found.
        found: usize,
    },
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, name: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children()
        .find(|c| c.is_element() && c.has_tag_name(name))
}

fn text(n: roxmltree::Node<'_, '_>) -> String {
    n.text().unwrap_or("").trim().to_string()
}

impl Parameters {
    /// The XML document QTM would send for `GetParameters General 3D Force` (the `Force` group
    /// only with plates).
    pub fn to_xml(&self, version: Version) -> String {
        let root = format!("QTM_Parameters_Ver_{version}");
        let mut s = format!(
            "<{root}>\n  <General>\n    <Frequency>{}</Frequency>\n  </General>\n",
            self.frequency_hz
        );
        s.push_str("  <The_3D>\n");
        if let Some(a) = &self.axis_upwards {
            s.push_str(&format!("    <AxisUpwards>{}</AxisUpwards>\n", escape(a)));
        }
        s.push_str(&format!("    <Labels>{}</Labels>\n", self.labels.len()));
        for l in &self.labels {
            s.push_str(&format!(
                "    <Label>\n      <Name>{}</Name>\n      <RGBColor>ff0000</RGBColor>\n    </Label>\n",
                escape(l)
            ));
        }
        s.push_str("  </The_3D>\n");
        if !self.plates.is_empty() {
            s.push_str(&format!(
                "  <Force>\n    <Unit_Length>{}</Unit_Length>\n    <Unit_Force>N</Unit_Force>\n",
                escape(&self.force_length_unit)
            ));
            for p in &self.plates {
                s.push_str(&format!(
                    "    <Plate>\n      <Plate_ID>{}</Plate_ID>\n      <Analog_Device_ID>{}</Analog_Device_ID>\n      <Frequency>{}</Frequency>\n      <Type>footstrike</Type>\n      <Name>{}</Name>\n    </Plate>\n",
                    p.id,
                    p.id,
                    p.frequency_hz,
                    escape(&p.name)
                ));
            }
            s.push_str("  </Force>\n");
        }
        s.push_str(&format!("</{root}>\n"));
        s
    }

    /// Reads the parameters from QTM's XML.
    pub fn parse(xml: &str) -> Result<Parameters, ParamsError> {
        let doc = roxmltree::Document::parse(xml).map_err(|e| ParamsError::Xml(e.to_string()))?;
        let root = doc.root_element();
        let number = |element: &'static str, n: roxmltree::Node<'_, '_>| {
            let v = text(n);
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or(ParamsError::Value {
                    element,
                    value: v,
                    expected: "a positive number",
                })
        };
        let general = child(root, "General").ok_or(ParamsError::Missing("General"))?;
        let frequency_hz = number(
            "Frequency",
            child(general, "Frequency").ok_or(ParamsError::Missing("Frequency"))?,
        )?;
        let three_d = child(root, "The_3D").ok_or(ParamsError::Missing("The_3D"))?;
        let labels: Vec<String> = three_d
            .children()
            .filter(|c| c.is_element() && c.has_tag_name("Label"))
            .map(|l| {
                child(l, "Name")
                    .map(text)
                    .ok_or(ParamsError::Missing("Name"))
            })
            .collect::<Result<_, _>>()?;
        if let Some(n) = child(three_d, "Labels") {
            let v = text(n);
            let said: usize = v.parse().map_err(|_| ParamsError::Value {
                element: "Labels",
                value: v,
                expected: "a count",
            })?;
            if said != labels.len() {
                return Err(ParamsError::LabelCount {
                    said,
                    found: labels.len(),
                });
            }
        }
        let axis_upwards = child(three_d, "AxisUpwards").map(text);
        let (force_length_unit, plates) = match child(root, "Force") {
            None => ("mm".to_string(), Vec::new()),
            Some(force) => {
                let unit = child(force, "Unit_Length").map_or("mm".to_string(), text);
                let plates = force
                    .children()
                    .filter(|c| c.is_element() && c.has_tag_name("Plate"))
                    .map(|p| {
                        let id_node = child(p, "Plate_ID")
                            .or_else(|| child(p, "Force_Plate_Index"))
                            .ok_or(ParamsError::Missing("Plate_ID"))?;
                        let v = text(id_node);
                        let id = v.parse().map_err(|_| ParamsError::Value {
                            element: "Plate_ID",
                            value: v,
                            expected: "a plate number",
                        })?;
                        Ok(PlateParams {
                            id,
                            name: child(p, "Name").map_or(String::new(), text),
                            frequency_hz: number(
                                "Frequency",
                                child(p, "Frequency").ok_or(ParamsError::Missing("Frequency"))?,
                            )?,
                        })
                    })
                    .collect::<Result<Vec<_>, ParamsError>>()?;
                (unit, plates)
            }
        };
        Ok(Parameters {
            frequency_hz,
            axis_upwards,
            labels,
            force_length_unit,
            plates,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xml_round_trip_and_errors() {
        let p = Parameters {
            frequency_hz: 150.0,
            axis_upwards: Some("+Z".into()),
            labels: vec!["R.Heel".into(), "A&B <x>".into()],
            force_length_unit: "mm".into(),
            plates: vec![PlateParams {
                id: 1,
                name: "Treadmill".into(),
                frequency_hz: 300.0,
            }],
        };
        let xml = p.to_xml(Version::DEFAULT);
        assert!(xml.starts_with("<QTM_Parameters_Ver_1.24>"));
        assert_eq!(Parameters::parse(&xml), Ok(p.clone()));
        assert!(matches!(
            Parameters::parse("<a><b></a>"),
            Err(ParamsError::Xml(_))
        ));
        assert_eq!(
            Parameters::parse(&xml.replace("<Labels>2</Labels>", "<Labels>3</Labels>")),
            Err(ParamsError::LabelCount { said: 3, found: 2 })
        );
        assert!(matches!(
            Parameters::parse(
                &xml.replace("<Frequency>150</Frequency>", "<Frequency>x</Frequency>")
            ),
            Err(ParamsError::Value { .. })
        ));
        assert_eq!(
            Parameters::parse("<QTM_Parameters_Ver_1.24><The_3D/></QTM_Parameters_Ver_1.24>"),
            Err(ParamsError::Missing("General"))
        );
    }
}
