//! The trial manifest: one TOML file describing one recorded trial.
//!
//! It names the files and their formats, the lab axes (which is forward, which is up), the
//! markers that make each landmark of the model (heel, toe, ankle, knee, hip) on each side, the
//! subject's mass and height, and the touchdown-detection and velocity-estimation settings.
//! Paths are relative to the manifest's directory. The format is documented with examples in
//! `clients/replay/README.md`; every trial in `data/gait` has one.
//!
//! ```toml
//! name = "Hamner subject 2, treadmill running"
//! [subject]
//! mass_kg = 65.9
//! height_m = 1.80
//! [axes]
//! forward = "+X"
//! up = "+Y"
//! [markers]
//! file = "subject02_running.trc"
//! format = "trc"
//! [forces]
//! file = "subject02_running_grf.mot"
//! format = "mot"
//! plates = [
//!   { foot = "right", force = ["ground_force_vx", "ground_force_vy", "ground_force_vz"],
//!     cop = ["ground_force_px", "ground_force_py", "ground_force_pz"], cop_unit = "m" },
//! ]
//! [landmarks.right]
//! heel = { markers = ["R.Heel"] }
//! toe = { markers = ["R.Toe.Tip"] }
//! ankle = { cluster = ["R.Shank.Upper", "R.Shank.Front", "R.Shank.Rear"], static = ["R.Ankle.Lat", "R.Ankle.Med"] }
//! knee = { cluster = ["R.Shank.Upper", "R.Shank.Front", "R.Shank.Rear"], static = ["R.Knee.Lat", "R.Knee.Med"] }
//! hip = { bell = { asis = ["R.ASIS", "L.ASIS"], sacrum = ["V.Sacral"] } }
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// A manifest that could not be read or does not make sense.
#[derive(Debug, Clone, PartialEq)]
pub struct ManifestError {
    /// The manifest file.
    pub file: PathBuf,
    /// What is wrong (the TOML parser's message includes line and column).
    pub message: String,
}

impl fmt::Display for ManifestError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.message)
    }
}

impl std::error::Error for ManifestError {}

/// One trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// A human-readable name.
    pub name: String,
    /// The subject.
    pub subject: Subject,
    /// Lab axes of the files.
    pub axes: Axes,
    /// The marker recording of the trial.
    pub markers: MarkerFile,
    /// A static (standing) trial: calibrates clusters to joint centres and the zero of the foot
    /// angle.
    #[serde(default, rename = "static")]
    pub static_trial: Option<MarkerFile>,
    /// Ground reaction forces; without them touchdowns come from the kinematic fallback.
    #[serde(default)]
    pub forces: Option<ForceFile>,
    /// Marker definitions of the landmarks, per side.
    pub landmarks: Sides,
    /// Touchdown detection.
    #[serde(default)]
    pub detection: Detection,
    /// Estimation of the touchdown state.
    #[serde(default)]
    pub state: StateSettings,
    /// Ids stamped on the messages.
    #[serde(default)]
    pub ids: Ids,
    /// The subject in the Fukuchi et al. (2017) subject table, for the authors' strike labels
    /// and the shoe size.
    #[serde(default)]
    pub fukuchi: Option<FukuchiSubject>,
    /// Gap filling of the trial's markers ([`crate::gaps`]).
    #[serde(default)]
    pub gaps: GapSettings,
    /// The variant of the model to evaluate with (`[model]`: `ankle`, `knee`, `restitution`,
    /// `friction`, `leg`, as `footstrike eval`'s keys); absent: the paper's model. The replay's
    /// flags override it.
    #[serde(default)]
    pub model: ModelSection,
}

/// `[model]`: the model options of the trial, each optional.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// `"free"` or `"locked"`.
    pub ankle: Option<footstrike_msgs::JointSetting>,
    /// `"free"` or `"locked"`.
    pub knee: Option<footstrike_msgs::JointSetting>,
    /// Coefficient of restitution in `[0, 1]`.
    pub restitution: Option<f64>,
    /// The floor's friction coefficient (absent: the contact never slips).
    pub friction: Option<f64>,
    /// `"full"` or `"foot-shank"`.
    pub leg: Option<footstrike_msgs::LegSetting>,
}

impl ModelSection {
    /// These settings over `base` (the paper's model, or what the command line says).
    pub fn over(&self, base: footstrike_msgs::ModelOptions) -> footstrike_msgs::ModelOptions {
        footstrike_msgs::ModelOptions {
            ankle: self.ankle.unwrap_or(base.ankle),
            knee: self.knee.unwrap_or(base.knee),
            restitution: self.restitution.unwrap_or(base.restitution),
            friction: self.friction.or(base.friction),
            leg: self.leg.unwrap_or(base.leg),
        }
    }
}

/// Gap filling: rigid clusters, then interpolation of short gaps ([`crate::gaps`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GapSettings {
    /// Marker sets on one segment each (at least four markers: three rebuild a fourth); the
    /// clusters of cluster-carried landmarks are added.
    pub clusters: Vec<Vec<String>>,
    /// Longest gap bridged by interpolation, s.
    pub max_interpolation_s: f64,
    /// The reference shape of a cluster: `nearest-frame` (default) or `static`.
    pub reference: crate::gaps::Reference,
}

impl Default for GapSettings {
    fn default() -> Self {
        GapSettings {
            clusters: Vec::new(),
            max_interpolation_s: 0.05,
            reference: crate::gaps::Reference::NearestFrame,
        }
    }
}

/// A subject of the Fukuchi et al. (2017) running dataset: its row in the dataset's subject
/// table `RBDSinfo.txt` (one row per file, columns `Subject`, `ShoeSize` (US), and the
/// authors' strike labels `RFSI25 RFSI35 RFSI45 LFSI25 LFSI35 LFSI45`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FukuchiSubject {
    /// The subject table, relative to the manifest.
    pub info: PathBuf,
    /// The subject, `RBDS001` .. `RBDS028` (or its number).
    pub subject: String,
    /// Treadmill speed of the trial, m/s: 2.5, 3.5 or 4.5 (picks the label column).
    pub speed_mps: f64,
}

impl FukuchiSubject {
    /// The subject number (`RBDS001` -> 1).
    pub fn number(&self) -> Option<u32> {
        let s = self.subject.trim();
        let digits = s
            .strip_prefix("RBDS")
            .or_else(|| s.strip_prefix("rbds"))
            .unwrap_or(s);
        digits.parse().ok().filter(|&n| n > 0)
    }

    /// The label columns' speed suffix: `25`, `35` or `45`.
    pub fn speed_code(&self) -> Option<&'static str> {
        [(2.5, "25"), (3.5, "35"), (4.5, "45")]
            .into_iter()
            .find(|(v, _)| (self.speed_mps - v).abs() < 1e-6)
            .map(|(_, c)| c)
    }
}

/// Subject anthropometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Subject {
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Standing height, m.
    pub height_m: f64,
    /// Where the two numbers come from (the source, or how they were estimated).
    #[serde(default)]
    pub note: Option<String>,
}

/// A lab axis: `+X`, `-X`, `+Y`, `-Y`, `+Z` or `-Z`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    #[serde(rename = "+X")]
    PlusX,
    #[serde(rename = "-X")]
    MinusX,
    #[serde(rename = "+Y")]
    PlusY,
    #[serde(rename = "-Y")]
    MinusY,
    #[serde(rename = "+Z")]
    PlusZ,
    #[serde(rename = "-Z")]
    MinusZ,
}

impl Axis {
    /// How a manifest (and QTM's parameters) spell it: `+X`, `-X`, ..., `-Z`.
    pub fn name(self) -> &'static str {
        match self {
            Axis::PlusX => "+X",
            Axis::MinusX => "-X",
            Axis::PlusY => "+Y",
            Axis::MinusY => "-Y",
            Axis::PlusZ => "+Z",
            Axis::MinusZ => "-Z",
        }
    }

    /// The unit vector.
    pub fn vector(self) -> [f64; 3] {
        match self {
            Axis::PlusX => [1.0, 0.0, 0.0],
            Axis::MinusX => [-1.0, 0.0, 0.0],
            Axis::PlusY => [0.0, 1.0, 0.0],
            Axis::MinusY => [0.0, -1.0, 0.0],
            Axis::PlusZ => [0.0, 0.0, 1.0],
            Axis::MinusZ => [0.0, 0.0, -1.0],
        }
    }

    fn index(self) -> usize {
        match self {
            Axis::PlusX | Axis::MinusX => 0,
            Axis::PlusY | Axis::MinusY => 1,
            Axis::PlusZ | Axis::MinusZ => 2,
        }
    }
}

/// Which lab axis is the running direction and which is up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axes {
    /// Direction of travel (for a treadmill: the way the subject faces).
    pub forward: Axis,
    /// Vertical, upwards.
    pub up: Axis,
}

/// Marker file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MarkerFormat {
    /// OpenSim TRC.
    Trc,
    /// C3D points.
    C3d,
    /// Fukuchi tab-separated marker text.
    FukuchiText,
}

/// A marker recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerFile {
    /// Path, relative to the manifest.
    pub file: PathBuf,
    /// Format.
    pub format: MarkerFormat,
    /// Sampling rate, Hz: required for Fukuchi text (the file's time column is rounded).
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// Length unit for formats that do not state it (Fukuchi text): `mm`, `cm` or `m`.
    #[serde(default)]
    pub unit: Option<String>,
}

/// Force file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ForceFormat {
    /// OpenSim MOT/STO with named force and COP columns.
    Mot,
    /// C3D force platforms.
    C3d,
    /// Fukuchi tab-separated force text (`Fx Fy Fz COPx COPy COPz`).
    FukuchiText,
}

/// A ground-reaction-force recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceFile {
    /// Path, relative to the manifest.
    pub file: PathBuf,
    /// Format.
    pub format: ForceFormat,
    /// Sampling rate, Hz: required for Fukuchi text (its first column is a sample number).
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// Time of the first force sample on the marker clock, s (default 0: both start together).
    #[serde(default)]
    pub start_s: f64,
    /// The plates.
    pub plates: Vec<Plate>,
}

/// Which foot a plate measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlateFoot {
    /// Only the left foot.
    Left,
    /// Only the right foot.
    Right,
    /// Either foot (one plate or treadmill under both): the foot is decided from the markers.
    Either,
}

/// One plate: where its data are and which foot it measures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plate {
    /// Which foot.
    pub foot: PlateFoot,
    /// MOT/STO: the three force columns (lab x, y, z), N.
    #[serde(default)]
    pub force: Option<[String; 3]>,
    /// MOT/STO: the three centre-of-pressure columns (lab x, y, z).
    #[serde(default)]
    pub cop: Option<[String; 3]>,
    /// Unit of the COP columns (`m` or `mm`; Fukuchi text: `mm`). Default `m`.
    #[serde(default)]
    pub cop_unit: Option<String>,
    /// C3D: 1-based index of the force platform. Default 1.
    #[serde(default)]
    pub index: Option<usize>,
}

/// Landmark definitions per side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sides {
    /// Left leg.
    #[serde(default)]
    pub left: Option<Side>,
    /// Right leg.
    #[serde(default)]
    pub right: Option<Side>,
}

/// The landmarks of one leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Side {
    /// Back of the heel (calcaneus): the heel end of the model's foot (strike index 0).
    pub heel: Landmark,
    /// Toe tip or metatarsal heads: the toe A of the model; its line from the heel is the foot
    /// axis of `alpha` and of the strike index.
    pub toe: Landmark,
    /// Ankle joint centre B (shank distal end).
    pub ankle: Landmark,
    /// Knee joint centre K.
    pub knee: Landmark,
    /// Hip joint centre H.
    pub hip: Landmark,
    /// Foot length (back of the heel to the tip of the longest toe), m, for the model's strike
    /// index `s = distance of the COP from the heel along the foot axis / foot length`.
    /// Default: the heel-to-toe landmark distance for a toe-tip marker; for metatarsal heads
    /// the shoe size of a `[fukuchi]` subject, else `0.152 x height` ([`crate::strike`]).
    #[serde(default)]
    pub foot_length_m: Option<f64>,
    /// What the toe landmark marks: the toe tip (default) or the metatarsal heads. With the
    /// metatarsal heads the strike pattern uses the modified strike index of Graf et al.
    /// (2015), which ends there, and the model's strike index the foot length
    /// (`foot_length_m`, else the shoe size of a `[fukuchi]` subject, else `0.152 x height`).
    #[serde(default)]
    pub toe_landmark: ToeLandmark,
}

/// What the toe landmark of a foot marks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ToeLandmark {
    /// The tip of the longest toe: the heel-to-toe distance is the foot length.
    #[default]
    ToeTip,
    /// The metatarsal heads (e.g. the MT1-MT5 midpoint): short of the foot length.
    MetatarsalHeads,
}

/// How a landmark is made from markers. Exactly one of the three forms:
///
/// - `{ markers = ["A", "B"] }`: the mean of these markers of the trial;
/// - `{ cluster = ["C1", "C2", "C3"], static = ["A", "B"] }`: the mean of `static` markers in
///   the static trial, carried into each frame of the trial by the rigid motion of the cluster
///   (least-squares fit, Kabsch; at least three cluster markers present);
/// - `{ bell = { asis = ["same-side ASIS", "other ASIS"], sacrum = ["V.Sacral"] } }`: the hip
///   joint centre by the regression of Bell, Pedersen & Brand (1990) from the pelvis markers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Landmark {
    /// Markers averaged directly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub markers: Option<Vec<String>>,
    /// Cluster markers (present in both the trial and the static trial).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cluster: Option<Vec<String>>,
    /// Static-trial markers whose mean is the landmark.
    #[serde(default, rename = "static", skip_serializing_if = "Option::is_none")]
    pub static_markers: Option<Vec<String>>,
    /// Hip joint centre by regression.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bell: Option<Bell>,
}

/// Pelvis markers of the Bell et al. (1990) hip-joint-centre regression.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bell {
    /// The ASIS of this side, then the other side's.
    pub asis: [String; 2],
    /// Sacral marker(s), or both PSIS (averaged).
    pub sacrum: Vec<String>,
}

/// The landmark forms of [`Landmark`], validated.
#[derive(Debug, Clone, PartialEq)]
pub enum LandmarkKind<'a> {
    /// Mean of trial markers.
    Markers(&'a [String]),
    /// Cluster-carried static landmark.
    Cluster {
        /// Cluster markers.
        cluster: &'a [String],
        /// Static markers averaged.
        static_markers: &'a [String],
    },
    /// Bell regression.
    Bell(&'a Bell),
}

impl Landmark {
    /// The validated form.
    pub fn kind(&self) -> Result<LandmarkKind<'_>, String> {
        match (
            &self.markers,
            &self.cluster,
            &self.static_markers,
            &self.bell,
        ) {
            (Some(m), None, None, None) if !m.is_empty() => Ok(LandmarkKind::Markers(m)),
            (None, Some(c), Some(s), None) if c.len() >= 3 && !s.is_empty() => {
                Ok(LandmarkKind::Cluster {
                    cluster: c,
                    static_markers: s,
                })
            }
            (None, Some(c), Some(_), None) => Err(format!(
                "a cluster needs at least three markers, found {}",
                c.len()
            )),
            (None, None, None, Some(b)) if !b.sacrum.is_empty() => Ok(LandmarkKind::Bell(b)),
            _ => Err(
                "expected exactly one of { markers = [...] }, { cluster = [...], static = [...] } \
                 or { bell = { asis = [...], sacrum = [...] } }"
                    .into(),
            ),
        }
    }
}

/// Touchdown detection settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Detection {
    /// `force` (default when forces are given) or `kinematic`.
    pub method: Option<DetectionMethod>,
    /// Force: contact starts when the vertical force rises above this, N.
    pub on_n: f64,
    /// Force: contact ends when it falls below this, N; the touchdown instant is the first
    /// sample above it before the `on_n` crossing (hysteresis).
    pub off_n: f64,
    /// Shortest time between two touchdowns of one foot, s.
    pub min_interval_s: f64,
    /// Shortest contact, s (shorter pulses are noise).
    pub min_contact_s: f64,
    /// Kinematic: a foot is on the ground when its lowest landmark (heel or toe) is less than
    /// this above its own floor level (the 2nd percentile of its height), m.
    pub height_on_m: f64,
    /// Kinematic: and leaves it when that rises above this, m.
    pub height_off_m: f64,
    /// Kinematic: a landing foot moves forward slower than this (lab frame), m/s.
    pub max_forward_speed_mps: f64,
}

impl Default for Detection {
    fn default() -> Self {
        Detection {
            method: None,
            on_n: 50.0,
            off_n: 20.0,
            min_interval_s: 0.4,
            min_contact_s: 0.05,
            height_on_m: 0.015,
            height_off_m: 0.03,
            max_forward_speed_mps: 1.0,
        }
    }
}

/// Touchdown detection methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DetectionMethod {
    /// Vertical ground reaction force.
    Force,
    /// Heel/toe height (no force data).
    Kinematic,
}

/// Settings of the touchdown state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StateSettings {
    /// Length of the one-sided window before contact for the velocity fit, s.
    pub window_s: f64,
    /// Centre-of-pressure samples averaged (median) for the strike index, s, from the first
    /// sample at `cop_min_force_bw`.
    pub cop_window_s: f64,
    /// Vertical force (in body weights) from which the centre of pressure is trusted.
    pub cop_min_force_bw: f64,
    /// Foot angle of the standing foot, degrees, used when there is no static trial (with a
    /// static trial it is measured there).
    pub foot_angle_offset_deg: Option<f64>,
    /// Treadmill belt speed, m/s (0 overground): added to the forward velocities so that
    /// `qdot` is relative to the surface the foot lands on.
    pub belt_speed_mps: f64,
}

impl Default for StateSettings {
    fn default() -> Self {
        StateSettings {
            window_s: 0.05,
            cop_window_s: 0.01,
            cop_min_force_bw: 0.2,
            foot_angle_offset_deg: None,
            belt_speed_mps: 0.0,
        }
    }
}

/// Ids stamped on each message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ids {
    /// `SourceId::pipeline` (0: let the client pick one).
    pub pipeline: u32,
    /// `SourceId::subject`.
    pub subject: u16,
    /// `TouchdownState::body_id` (0: the daemon's default body).
    pub body_id: u32,
}

/// A manifest with its own path, so that relative paths resolve.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedManifest {
    /// The manifest file.
    pub path: PathBuf,
    /// Its content.
    pub manifest: Manifest,
}

impl LoadedManifest {
    /// Reads and validates a manifest file.
    pub fn load(path: &Path) -> Result<Self, ManifestError> {
        let text = std::fs::read_to_string(path).map_err(|e| ManifestError {
            file: path.to_path_buf(),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, path)
    }

    /// Parses and validates manifest text; `path` names it and anchors relative paths.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ManifestError> {
        let fail = |message: String| ManifestError {
            file: path.to_path_buf(),
            message,
        };
        let manifest: Manifest = toml::from_str(text).map_err(|e| fail(e.to_string()))?;
        manifest.validate().map_err(fail)?;
        Ok(LoadedManifest {
            path: path.to_path_buf(),
            manifest,
        })
    }

    /// A path of the manifest, resolved against the manifest's directory.
    pub fn resolve(&self, rel: &Path) -> PathBuf {
        self.path.parent().unwrap_or(Path::new(".")).join(rel)
    }
}

impl Manifest {
    /// Checks the values that serde cannot: positive numbers, distinct axes, landmark forms,
    /// plates consistent with the format. The sections are checked in the order of the fields
    /// of [`Manifest`]; the first problem found is the error.
    pub fn validate(&self) -> Result<(), String> {
        self.validate_subject()?;
        self.validate_axes()?;
        self.validate_marker_files()?;
        self.validate_forces()?;
        self.validate_landmarks()?;
        self.validate_detection()?;
        self.validate_state()?;
        self.validate_fukuchi()?;
        let g = &self.gaps;
        if !(g.max_interpolation_s >= 0.0 && g.max_interpolation_s <= 0.5) {
            return Err(format!(
                "gaps.max_interpolation_s = {} must be in [0, 0.5] s",
                g.max_interpolation_s
            ));
        }
        if let Some(c) = g.clusters.iter().find(|c| c.len() < 4) {
            return Err(format!(
                "gaps.clusters: {c:?} has {} markers; a cluster needs at least four (three rebuild a fourth)",
                c.len()
            ));
        }
        Ok(())
    }

    /// `[fukuchi]`: a subject number and one of the dataset's three speeds.
    fn validate_fukuchi(&self) -> Result<(), String> {
        let Some(f) = &self.fukuchi else {
            return Ok(());
        };
        if f.number().is_none() {
            return Err(format!(
                "fukuchi.subject = {:?} is not a subject of the dataset (RBDS001 .. RBDS028)",
                f.subject
            ));
        }
        if f.speed_code().is_none() {
            return Err(format!(
                "fukuchi.speed_mps = {} is not one of the dataset's speeds (2.5, 3.5, 4.5)",
                f.speed_mps
            ));
        }
        Ok(())
    }

    /// `[subject]`: a plausible body mass and height.
    fn validate_subject(&self) -> Result<(), String> {
        let s = &self.subject;
        if !(s.mass_kg.is_finite() && s.mass_kg > 20.0 && s.mass_kg < 250.0) {
            return Err(format!(
                "subject.mass_kg = {} is not a plausible body mass (20-250 kg)",
                s.mass_kg
            ));
        }
        if !(s.height_m.is_finite() && s.height_m > 1.0 && s.height_m < 2.5) {
            return Err(format!(
                "subject.height_m = {} is not a plausible height (1-2.5 m)",
                s.height_m
            ));
        }
        Ok(())
    }

    /// `[axes]`: forward and up are different lab axes (not merely opposite signs).
    fn validate_axes(&self) -> Result<(), String> {
        if self.axes.forward.index() == self.axes.up.index() {
            return Err("axes.forward and axes.up must be different axes".into());
        }
        Ok(())
    }

    /// `[markers]` and `[static]`: Fukuchi text has its rate and unit, a given rate is
    /// positive.
    fn validate_marker_files(&self) -> Result<(), String> {
        for (what, m) in std::iter::once(("markers", &self.markers))
            .chain(self.static_trial.as_ref().map(|m| ("static", m)))
        {
            if m.format == MarkerFormat::FukuchiText && (m.rate_hz.is_none() || m.unit.is_none()) {
                return Err(format!(
                    "{what}: fukuchi-text needs rate_hz and unit (the file states neither)"
                ));
            }
            if let Some(r) = m.rate_hz
                && !(r.is_finite() && r > 0.0)
            {
                return Err(format!("{what}.rate_hz = {r} must be positive"));
            }
        }
        Ok(())
    }

    /// `[forces]`, when given: at least one plate, Fukuchi text has its rate, MOT plates name
    /// their columns.
    fn validate_forces(&self) -> Result<(), String> {
        let Some(f) = &self.forces else {
            return Ok(());
        };
        if f.plates.is_empty() {
            return Err("forces.plates is empty".into());
        }
        if f.format == ForceFormat::FukuchiText && f.rate_hz.is_none() {
            return Err(
                "forces: fukuchi-text needs rate_hz (its first column counts samples)".into(),
            );
        }
        for (i, p) in f.plates.iter().enumerate() {
            if f.format == ForceFormat::Mot && (p.force.is_none() || p.cop.is_none()) {
                return Err(format!(
                    "forces.plates[{i}]: a MOT plate needs force = [x, y, z] and cop = [x, y, z] column names"
                ));
            }
        }
        Ok(())
    }

    /// `[landmarks]`: at least one side, each side checked by [`Manifest::validate_side`].
    fn validate_landmarks(&self) -> Result<(), String> {
        if self.landmarks.left.is_none() && self.landmarks.right.is_none() {
            return Err(
                "landmarks: give at least one of [landmarks.left] and [landmarks.right]".into(),
            );
        }
        for (side, s) in [
            ("left", &self.landmarks.left),
            ("right", &self.landmarks.right),
        ] {
            if let Some(s) = s {
                self.validate_side(side, s)?;
            }
        }
        Ok(())
    }

    /// `[landmarks.<side>]`: every landmark has one valid form, a cluster only with a static
    /// trial, and a given foot length is plausible.
    fn validate_side(&self, side: &str, s: &Side) -> Result<(), String> {
        for (name, l) in [
            ("heel", &s.heel),
            ("toe", &s.toe),
            ("ankle", &s.ankle),
            ("knee", &s.knee),
            ("hip", &s.hip),
        ] {
            let kind = l
                .kind()
                .map_err(|e| format!("landmarks.{side}.{name}: {e}"))?;
            if matches!(kind, LandmarkKind::Cluster { .. }) && self.static_trial.is_none() {
                return Err(format!(
                    "landmarks.{side}.{name} uses a cluster, which needs a [static] trial"
                ));
            }
        }
        if let Some(l) = s.foot_length_m
            && !(l > 0.1 && l < 0.4)
        {
            return Err(format!(
                "landmarks.{side}.foot_length_m = {l} is not a plausible foot length (0.1-0.4 m)"
            ));
        }
        Ok(())
    }

    /// `[detection]`: hysteresis thresholds in order, non-negative durations, and forces for
    /// the force method.
    fn validate_detection(&self) -> Result<(), String> {
        let d = &self.detection;
        if !(d.off_n >= 0.0 && d.on_n > d.off_n) {
            return Err(format!(
                "detection: on_n ({}) must exceed off_n ({}) >= 0 (hysteresis)",
                d.on_n, d.off_n
            ));
        }
        if !(d.height_off_m > d.height_on_m && d.height_on_m > 0.0) {
            return Err("detection: height_off_m must exceed height_on_m > 0".into());
        }
        if !(d.min_interval_s >= 0.0 && d.min_contact_s >= 0.0) {
            return Err("detection: min_interval_s and min_contact_s must be >= 0".into());
        }
        if d.method == Some(DetectionMethod::Force) && self.forces.is_none() {
            return Err("detection.method = \"force\" needs a [forces] section".into());
        }
        Ok(())
    }

    /// `[state]`: a plausible belt speed, and the COP threshold and both windows in range.
    fn validate_state(&self) -> Result<(), String> {
        let st = &self.state;
        if !(st.belt_speed_mps.is_finite() && st.belt_speed_mps.abs() < 15.0) {
            return Err(format!(
                "state.belt_speed_mps = {} is not a plausible speed",
                st.belt_speed_mps
            ));
        }
        if !(st.cop_min_force_bw > 0.0 && st.cop_min_force_bw < 1.0) {
            return Err("state.cop_min_force_bw must be in (0, 1) body weights".into());
        }
        if !(st.window_s > 0.0
            && st.window_s < 0.5
            && st.cop_window_s > 0.0
            && st.cop_window_s < 0.1)
        {
            return Err(
                "state: window_s must be in (0, 0.5) s and cop_window_s in (0, 0.1) s".into(),
            );
        }
        Ok(())
    }

    /// The detection method in effect: as set, else force when forces are given.
    pub fn detection_method(&self) -> DetectionMethod {
        self.detection.method.unwrap_or(if self.forces.is_some() {
            DetectionMethod::Force
        } else {
            DetectionMethod::Kinematic
        })
    }
}
