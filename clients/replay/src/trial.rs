//! [`Trial`]: a manifest's files loaded, forces in the lab, landmarks tracked per frame.

use std::fmt;
use std::path::Path;

use footstrike_msgs::Foot;
use nalgebra::{Vector2, Vector3};

use crate::fukuchi_info::{SubjectInfo, lookup};
use crate::gaps::{FillLog, fill, gaps_of};
use crate::landmarks::{Track, track};
use crate::manifest::{
    ForceFormat, LandmarkKind, LoadedManifest, ManifestError, MarkerFile, MarkerFormat, PlateFoot,
    Side, ToeLandmark,
};
use crate::strike::FootLengthSource;
use footstrike_mocap::c3d::read_c3d;
use footstrike_mocap::error::ReadError;
use footstrike_mocap::fukuchi::{read_fukuchi_forces, read_fukuchi_markers};
use footstrike_mocap::markers::{MISSING, MarkerTrajectories, unit_to_metres};
use footstrike_mocap::mot::read_mot;
use footstrike_mocap::trc::read_trc;

/// Why a trial could not be loaded.
#[derive(Debug)]
pub enum TrialError {
    /// The manifest.
    Manifest(ManifestError),
    /// A data file.
    Read(ReadError),
    /// The manifest and the data disagree (a marker or column that is not there, ...).
    Mismatch {
        /// The manifest.
        manifest: std::path::PathBuf,
        /// What does not match.
        message: String,
    },
}

impl fmt::Display for TrialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrialError::Manifest(e) => e.fmt(f),
            TrialError::Read(e) => e.fmt(f),
            TrialError::Mismatch { manifest, message } => {
                write!(f, "{}: {message}", manifest.display())
            }
        }
    }
}

impl std::error::Error for TrialError {}

impl From<ManifestError> for TrialError {
    fn from(e: ManifestError) -> Self {
        TrialError::Manifest(e)
    }
}

impl From<ReadError> for TrialError {
    fn from(e: ReadError) -> Self {
        TrialError::Read(e)
    }
}

/// The sagittal plane of the lab: unit vectors forward and up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sagittal {
    /// Running direction.
    pub forward: Vector3<f64>,
    /// Vertical, upwards.
    pub up: Vector3<f64>,
}

impl Sagittal {
    /// A lab point in the model's plane: `(forward, up)` components, m.
    pub fn project(&self, p: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(p.dot(&self.forward), p.dot(&self.up))
    }

    /// The horizontal part of a lab vector (its `up` component removed).
    pub fn horizontal(&self, p: &Vector3<f64>) -> Vector3<f64> {
        p - self.up * p.dot(&self.up)
    }
}

/// Ground reaction force of one plate over time, lab axes, on the marker clock.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateData {
    /// Which foot the plate measures.
    pub foot: PlateFoot,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Sample times, s (marker clock).
    pub times: Vec<f64>,
    /// Force on the subject, lab axes, N.
    pub force: Vec<[f64; 3]>,
    /// Centre of pressure, lab axes, m; NaN where the plate is unloaded (`|F_up| < off_n`).
    pub cop: Vec<[f64; 3]>,
}

/// The landmark tracks of one leg, lab axes.
#[derive(Debug, Clone, PartialEq)]
pub struct LegTracks {
    /// Left or right.
    pub foot: Foot,
    /// Heel.
    pub heel: Track,
    /// Toe.
    pub toe: Track,
    /// Ankle joint centre.
    pub ankle: Track,
    /// Knee joint centre.
    pub knee: Track,
    /// Hip joint centre.
    pub hip: Track,
    /// See [`Side::foot_length_m`].
    pub foot_length_m: Option<f64>,
    /// See [`Side::toe_landmark`].
    pub toe_landmark: ToeLandmark,
    /// The foot length of the model's strike index and where it comes from
    /// ([`crate::strike`]); `None`: the heel-to-toe marker distance at each instant (toe tip),
    /// or unknown (metatarsal heads without `foot_length_m` or shoe size: the touchdowns say
    /// why).
    pub foot_length: Option<(f64, FootLengthSource)>,
    /// Heel-to-toe angle of the standing foot (rad, positive heel up): the zero of `alpha`.
    pub foot_angle_offset: f64,
    /// Why some landmarks of this leg have no track at all (a static trial that cannot be
    /// read); its touchdowns then have no result and say this.
    pub unavailable: Vec<String>,
}

/// A loaded trial.
#[derive(Debug, Clone)]
pub struct Trial {
    /// The manifest.
    pub manifest: LoadedManifest,
    /// The trial's markers.
    pub markers: MarkerTrajectories,
    /// The sagittal plane.
    pub plane: Sagittal,
    /// Legs with landmarks, left first.
    pub legs: Vec<LegTracks>,
    /// Force plates (empty without forces).
    pub plates: Vec<PlateData>,
    /// The `[fukuchi]` subject's row of the dataset's subject table, or why it could not be
    /// read (the trial is still evaluated; labels and the shoe size are then unknown).
    pub subject_info: Option<Result<SubjectInfo, String>>,
    /// The marker samples filled ([`crate::gaps`]).
    pub fill_log: FillLog,
    /// Problems that leave some touchdowns without a result but not the others (a marker
    /// missing from every frame, a plate that never loads), each naming the file.
    pub problems: Vec<String>,
}

/// Every trial marker a side's landmarks use.
pub fn side_marker_names(side: &Side) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for l in [&side.heel, &side.toe, &side.ankle, &side.knee, &side.hip] {
        let names = l
            .markers
            .iter()
            .flatten()
            .chain(l.cluster.iter().flatten())
            .chain(l.bell.iter().flat_map(|b| b.asis.iter().chain(&b.sacrum)));
        for n in names {
            if !out.contains(n) {
                out.push(n.clone());
            }
        }
    }
    out
}

fn read_markers(m: &LoadedManifest, f: &MarkerFile) -> Result<MarkerTrajectories, TrialError> {
    let path = m.resolve(&f.file);
    Ok(match f.format {
        MarkerFormat::Trc => read_trc(&path)?,
        MarkerFormat::C3d => read_c3d(&path)?.points,
        MarkerFormat::FukuchiText => {
            let unit = f.unit.as_deref().unwrap_or("mm");
            let scale = unit_to_metres(unit).ok_or_else(|| TrialError::Mismatch {
                manifest: m.path.clone(),
                message: format!("unit {unit:?} is not mm, cm or m"),
            })?;
            read_fukuchi_markers(&path, f.rate_hz.unwrap_or(0.0), scale)?
        }
    })
}

/// What a trial needs beside its own recording, read once: the static (standing) trial, or
/// why it cannot be read, and the `[fukuchi]` subject's row of the subject table.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The static trial's markers.
    pub static_trial: Option<MarkerTrajectories>,
    /// Why the static trial named by the manifest cannot be read.
    pub static_problem: Option<String>,
    /// The `[fukuchi]` subject's row, or why it cannot be read.
    pub subject_info: Option<Result<SubjectInfo, String>>,
}

impl Calibration {
    /// Reads the static trial and the subject table the manifest names (none: empty). A file
    /// that cannot be read is recorded as a problem, not an error: the touchdowns that need it
    /// say so.
    pub fn load(manifest: &LoadedManifest) -> Calibration {
        let m = &manifest.manifest;
        let (static_trial, static_problem) = match &m.static_trial {
            Some(f) => match read_markers(manifest, f) {
                Ok(t) => (Some(t), None),
                Err(e) => (
                    None,
                    Some(format!(
                        "static trial {}: {e}; the cluster-carried landmarks and the standing \
                         foot angle need it",
                        manifest.resolve(&f.file).display()
                    )),
                ),
            },
            None => (None, None),
        };
        let subject_info = m.fukuchi.as_ref().map(|f| {
            let path = manifest.resolve(&f.info);
            let n = f.number().ok_or_else(|| {
                format!("fukuchi.subject = {:?} is not a subject number", f.subject)
            })?;
            lookup(&path, n).map_err(|e| format!("{}: {e}", manifest.path.display()))
        });
        Calibration {
            static_trial,
            static_problem,
            subject_info,
        }
    }
}

impl Trial {
    /// Loads the manifest at `path` and every file it names.
    pub fn load(path: &Path) -> Result<Trial, TrialError> {
        let manifest = LoadedManifest::load(path)?;
        Self::from_manifest(manifest)
    }

    /// The trial's recording as its files hold it: the markers (gaps not filled) and the
    /// plates of `[forces]` in the lab, on the marker clock.
    pub fn read_recording(
        manifest: &LoadedManifest,
    ) -> Result<(MarkerTrajectories, Vec<PlateData>), TrialError> {
        let markers = read_markers(manifest, &manifest.manifest.markers)?;
        let plates = match &manifest.manifest.forces {
            None => Vec::new(),
            Some(f) => load_plates(manifest, f, manifest.manifest.detection.off_n)?,
        };
        Ok((markers, plates))
    }

    /// Loads the files of a parsed manifest.
    pub fn from_manifest(manifest: LoadedManifest) -> Result<Trial, TrialError> {
        let (markers, plates) = Self::read_recording(&manifest)?;
        let calibration = Calibration::load(&manifest);
        let mut trial = Self::from_parts(manifest, markers, plates, &calibration)?;
        let m = &trial.manifest.manifest;
        if let Some(f) = &m.forces {
            for (i, p) in trial.plates.iter().enumerate() {
                let peak = p
                    .force
                    .iter()
                    .map(|v| Vector3::from(*v).dot(&trial.plane.up))
                    .fold(f64::NEG_INFINITY, f64::max);
                if peak.is_nan() || peak < m.detection.on_n {
                    trial.problems.push(format!(
                        "forces {}: plate {} ({:?} foot) never loads: its vertical force stays \
                         below detection.on_n = {} N (largest {peak:.1} N); no touchdowns come from it",
                        trial.manifest.resolve(&f.file).display(),
                        i + 1,
                        p.foot,
                        m.detection.on_n
                    ));
                }
            }
        }
        if let Some(Err(e)) = &trial.subject_info {
            trial.problems.push(e.clone());
        }
        Ok(trial)
    }

    /// A trial from data already in memory: its markers (a whole recording, or the frames of
    /// a capture received so far) and plates (in the manifest's `[forces]` order), with the
    /// manifest's calibration. The markers' gaps are filled from these frames only
    /// ([`crate::gaps`]) and the landmarks tracked over them.
    pub fn from_parts(
        manifest: LoadedManifest,
        markers: MarkerTrajectories,
        plates: Vec<PlateData>,
        calibration: &Calibration,
    ) -> Result<Trial, TrialError> {
        let mismatch = |message: String| TrialError::Mismatch {
            manifest: manifest.path.clone(),
            message,
        };
        let m = &manifest.manifest;
        // A static trial that cannot be read leaves the landmarks that need it without a
        // track (their touchdowns say why); the rest of the trial is still evaluated.
        let mut problems: Vec<String> = calibration.static_problem.iter().cloned().collect();
        let static_trial = calibration.static_trial.as_ref();
        let static_problem = &calibration.static_problem;
        let mut markers = markers;
        let mut clusters = m.gaps.clusters.clone();
        for side in [&m.landmarks.left, &m.landmarks.right]
            .into_iter()
            .flatten()
        {
            for l in [&side.heel, &side.toe, &side.ankle, &side.knee, &side.hip] {
                if let Some(c) = &l.cluster
                    && !clusters.contains(c)
                {
                    clusters.push(c.clone());
                }
            }
        }
        let max_gap = (m.gaps.max_interpolation_s * markers.rate_hz).round() as usize;
        let fill_log = fill(
            &mut markers,
            static_trial,
            &clusters,
            max_gap,
            m.gaps.reference,
        );
        let markers_file = manifest.resolve(&m.markers.file);
        for side in [&m.landmarks.left, &m.landmarks.right]
            .into_iter()
            .flatten()
        {
            for name in side_marker_names(side) {
                if let Some(i) = markers.index(&name)
                    && markers.present_count(i) == 0
                {
                    let p = format!(
                        "{}: marker {name:?} is missing from every frame (nor could its cluster rebuild it)",
                        markers_file.display()
                    );
                    if !problems.contains(&p) {
                        problems.push(p);
                    }
                }
            }
        }
        let plane = Sagittal {
            forward: Vector3::from(m.axes.forward.vector()),
            up: Vector3::from(m.axes.up.vector()),
        };
        let subject_info = calibration.subject_info.clone();
        let shoe_length = subject_info
            .as_ref()
            .and_then(|r| r.as_ref().ok())
            .and_then(SubjectInfo::foot_length_from_shoe_size);
        let mut legs = Vec::new();
        for (foot, side) in [
            (Foot::Left, &m.landmarks.left),
            (Foot::Right, &m.landmarks.right),
        ] {
            let Some(side) = side else { continue };
            let right = foot == Foot::Right;
            let name = if right { "right" } else { "left" };
            let mut unavailable: Vec<String> = Vec::new();
            let mut t = |l: &crate::manifest::Landmark, n: &str| -> Result<Track, TrialError> {
                let needs_static = matches!(l.kind(), Ok(LandmarkKind::Cluster { .. }));
                match (&static_problem, needs_static) {
                    (Some(p), true) => {
                        unavailable.push(format!("landmarks.{name}.{n}: {p}"));
                        Ok(vec![None; markers.n_frames()])
                    }
                    _ => track(
                        l,
                        &markers,
                        static_trial,
                        right,
                        &format!("landmarks.{name}.{n}"),
                    )
                    .map_err(mismatch),
                }
            };
            let heel = t(&side.heel, "heel")?;
            let toe = t(&side.toe, "toe")?;
            let ankle = t(&side.ankle, "ankle")?;
            let knee = t(&side.knee, "knee")?;
            let hip = t(&side.hip, "hip")?;
            let foot_angle_offset = match (static_trial, m.state.foot_angle_offset_deg) {
                (_, Some(deg)) => deg.to_radians(),
                (Some(st), None) => standing_foot_angle(side, st, &plane).map_err(|e| {
                    mismatch(format!(
                        "landmarks.{name}.heel/toe, standing foot angle: {e}"
                    ))
                })?,
                (None, None) => {
                    if let Some(p) = &static_problem {
                        unavailable.push(format!("landmarks.{name}, standing foot angle: {p}"));
                    }
                    0.0
                }
            };
            legs.push(LegTracks {
                foot,
                heel,
                toe,
                ankle,
                knee,
                hip,
                foot_length_m: side.foot_length_m,
                toe_landmark: side.toe_landmark,
                foot_length: match (side.foot_length_m, side.toe_landmark) {
                    (Some(l), _) => Some((l, FootLengthSource::Manifest)),
                    (None, ToeLandmark::ToeTip) => None,
                    (None, ToeLandmark::MetatarsalHeads) => Some(shoe_length.map_or(
                        (0.152 * m.subject.height_m, FootLengthSource::Height),
                        |l| (l, FootLengthSource::ShoeSize),
                    )),
                },
                foot_angle_offset,
                unavailable,
            });
        }
        Ok(Trial {
            manifest,
            markers,
            plane,
            legs,
            plates,
            subject_info,
            fill_log,
            problems,
        })
    }

    /// The dataset's strike label of `foot` for this trial's speed, when the manifest names a
    /// Fukuchi subject and the table has it.
    pub fn strike_label(&self, foot: Foot) -> Option<footstrike_model::StrikePattern> {
        let f = self.manifest.manifest.fukuchi.as_ref()?;
        self.subject_info
            .as_ref()?
            .as_ref()
            .ok()?
            .label(foot, f.speed_mps)
    }

    /// The markers of `foot`'s landmarks missing at `frame` (after filling), each with the
    /// gap around it, `[first, last]` frames.
    pub fn missing_markers_at(&self, foot: Foot, frame: usize) -> Vec<(String, usize, usize)> {
        let m = &self.manifest.manifest;
        let side = match foot {
            Foot::Left => &m.landmarks.left,
            Foot::Right => &m.landmarks.right,
            Foot::Unknown => &None,
        };
        let Some(side) = side else { return Vec::new() };
        side_marker_names(side)
            .into_iter()
            .filter_map(|name| {
                let i = self.markers.index(&name)?;
                let (a, b) = gaps_of(&self.markers, i)
                    .into_iter()
                    .find(|(a, b)| (*a..*b).contains(&frame))?;
                Some((name, a, b - 1))
            })
            .collect()
    }

    /// The legs' tracks for `foot`.
    pub fn leg(&self, foot: Foot) -> Option<&LegTracks> {
        self.legs.iter().find(|l| l.foot == foot)
    }
}

/// The heel-to-toe angle (positive heel above toe) of the standing foot: mean over the static
/// trial. Only direct-marker heel and toe landmarks can be evaluated there.
fn standing_foot_angle(
    side: &Side,
    st: &MarkerTrajectories,
    plane: &Sagittal,
) -> Result<f64, String> {
    let (LandmarkKind::Markers(heel), LandmarkKind::Markers(toe)) =
        (side.heel.kind()?, side.toe.kind()?)
    else {
        return Err(
            "heel and toe must be direct markers to measure the standing foot angle; \
                    set state.foot_angle_offset_deg instead"
                .into(),
        );
    };
    let h = crate::landmarks::marker_indices(st, heel, "static")?;
    let t = crate::landmarks::marker_indices(st, toe, "static")?;
    let hp = crate::landmarks::time_mean(st, &h).ok_or("static heel markers never present")?;
    let tp = crate::landmarks::time_mean(st, &t).ok_or("static toe markers never present")?;
    let d = tp - hp;
    Ok((-d.dot(&plane.up)).atan2(plane.horizontal(&d).norm()))
}

fn load_plates(
    m: &LoadedManifest,
    f: &crate::manifest::ForceFile,
    off_n: f64,
) -> Result<Vec<PlateData>, TrialError> {
    let mismatch = |message: String| TrialError::Mismatch {
        manifest: m.path.clone(),
        message,
    };
    let path = m.resolve(&f.file);
    let up_axis = Vector3::from(m.manifest.axes.up.vector());
    let mut out = Vec::new();
    match f.format {
        ForceFormat::C3d => {
            let c = read_c3d(&path)?;
            for p in &f.plates {
                let i = p.index.unwrap_or(1);
                let plate = c.force_plates.get(i.wrapping_sub(1)).ok_or_else(|| {
                    mismatch(format!(
                        "forces: plate index {i}, but {} has {} force platform(s)",
                        path.display(),
                        c.force_plates.len()
                    ))
                })?;
                let s = plate.lab_series(&c.analog, c.length_scale, off_n);
                out.push(PlateData {
                    foot: p.foot,
                    rate_hz: s.rate_hz,
                    times: s.times.iter().map(|t| t + f.start_s).collect(),
                    force: s.force,
                    cop: s.cop,
                });
            }
        }
        ForceFormat::Mot | ForceFormat::FukuchiText => {
            let table = if f.format == ForceFormat::Mot {
                read_mot(&path)?
            } else {
                read_fukuchi_forces(&path, f.rate_hz.unwrap_or(0.0))?
            };
            let rate_hz = f.rate_hz.or_else(|| table.rate_hz()).ok_or_else(|| {
                mismatch("forces: cannot tell the sampling rate (fewer than two rows)".into())
            })?;
            for p in &f.plates {
                let default_force = ["Fx", "Fy", "Fz"].map(String::from);
                let default_cop = ["COPx", "COPy", "COPz"].map(String::from);
                let fc = p.force.as_ref().unwrap_or(&default_force);
                let cc = p.cop.as_ref().unwrap_or(&default_cop);
                let col = |name: &String| {
                    table.column(name).ok_or_else(|| {
                        mismatch(format!("forces: no column {name:?} in {}", path.display()))
                    })
                };
                let fcols = [col(&fc[0])?, col(&fc[1])?, col(&fc[2])?];
                let ccols = [col(&cc[0])?, col(&cc[1])?, col(&cc[2])?];
                let unit =
                    p.cop_unit
                        .as_deref()
                        .unwrap_or(if f.format == ForceFormat::FukuchiText {
                            "mm"
                        } else {
                            "m"
                        });
                let scale = unit_to_metres(unit).ok_or_else(|| {
                    mismatch(format!("forces: cop_unit {unit:?} is not mm, cm or m"))
                })?;
                let n = table.n_rows();
                let mut force = Vec::with_capacity(n);
                let mut cop = Vec::with_capacity(n);
                for r in 0..n {
                    let fv = [fcols[0][r], fcols[1][r], fcols[2][r]];
                    let up = Vector3::from(fv).dot(&up_axis);
                    force.push(fv);
                    // Unloaded samples hold placeholders (Fukuchi: the plate centre), not a COP.
                    if up >= off_n.max(1e-9) {
                        cop.push([
                            ccols[0][r] * scale,
                            ccols[1][r] * scale,
                            ccols[2][r] * scale,
                        ]);
                    } else {
                        cop.push(MISSING);
                    }
                }
                out.push(PlateData {
                    foot: p.foot,
                    rate_hz,
                    times: table.time().iter().map(|t| t + f.start_s).collect(),
                    force,
                    cop,
                });
            }
        }
    }
    Ok(out)
}
