//! A capture as it arrives: QTM frames appended to marker trajectories and plate series in the
//! replay's types ([`MarkerTrajectories`], [`PlateData`]), in metres and newtons, on the
//! capture's clock.
//!
//! - A frame's time is its timestamp (microseconds) in seconds. Frames missing from the
//!   stream (a frame number skipped) are appended as frames with every marker missing, at
//!   the capture rate after the last one, so that the frames stay evenly spaced.
//! - A force sample's time is its running number over the plate's rate, on the same
//!   microsecond clock as the frames (rounded to the microsecond: a sample at the instant of a
//!   frame has the frame's time, as in the recording the stream was made of). Samples missing
//!   (a running number skipped) are appended as NaN: a lost sample ends a contact (as a gap
//!   in a recorded plate does).
//! - The centre of pressure of a sample is missing where the wire carries NaN or the force
//!   along up is below `detection.off_n` (the replay's rule for unloaded plates).
//! - Manifest plate `k` is the `k`-th plate of the parameters.

use footstrike_mocap::markers::{MISSING, MarkerTrajectories};
use footstrike_replay::manifest::Manifest;
use footstrike_replay::trial::PlateData;
use nalgebra::Vector3;

use crate::qtm::data::{DataFrame, from_wire_mm};
use crate::qtm::params::Parameters;

/// Why a capture's parameters or a frame do not fit the trial's manifest.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CaptureError {
    /// The manifest's landmarks use markers QTM does not label.
    #[error(
        "QTM's 3D labels lack the markers {missing:?} that the manifest's landmarks use (QTM labels: {labels:?})"
    )]
    Labels {
        /// Missing names.
        missing: Vec<String>,
        /// QTM's labels.
        labels: Vec<String>,
    },
    /// The manifest has more plates than QTM.
    #[error("the manifest's [forces] has {manifest} plates, QTM {qtm}")]
    Plates {
        /// Manifest plates.
        manifest: usize,
        /// QTM plates.
        qtm: usize,
    },
    /// A length unit that is not mm, cm or m.
    #[error("force plate length unit {0:?} is not mm, cm or m")]
    Unit(String),
    /// A frame's 3D component does not have one position per label.
    #[error("frame {frame}: the 3D component has {got} markers, the parameters label {want}")]
    MarkerCount {
        /// Frame number.
        frame: u32,
        /// Markers in the frame.
        got: usize,
        /// Labels.
        want: usize,
    },
}

/// `t` seconds on QTM's microsecond clock: rounded to the microsecond, computed as a frame's
/// timestamp is, so that equal instants compare equal.
fn on_clock(t: f64) -> f64 {
    (t * 1e6).round() * 1e-6
}

/// The capture so far.
#[derive(Debug, Clone)]
pub struct Capture {
    /// Markers, metres, every QTM label.
    pub markers: MarkerTrajectories,
    /// The manifest's plates, in its order.
    pub plates: Vec<PlateData>,
    plate_ids: Vec<i32>,
    next_sample: Vec<Option<i64>>,
    last_frame: Option<u32>,
    cop_scale: f64,
    up: Vector3<f64>,
    off_n: f64,
    /// Frames that were missing from the stream (appended empty).
    pub missing_frames: usize,
    /// Force samples missing from the stream (appended as NaN).
    pub missing_samples: usize,
}

impl Capture {
    /// An empty capture with QTM's `params` for `manifest`'s trial; checks that every marker
    /// the landmarks use is labelled and that QTM has the manifest's plates.
    pub fn new(params: &Parameters, manifest: &Manifest) -> Result<Capture, CaptureError> {
        let mut missing = Vec::new();
        for side in [&manifest.landmarks.left, &manifest.landmarks.right]
            .into_iter()
            .flatten()
        {
            for n in footstrike_replay::trial::side_marker_names(side) {
                if !params.labels.iter().any(|l| l.trim() == n.trim()) && !missing.contains(&n) {
                    missing.push(n);
                }
            }
        }
        if !missing.is_empty() {
            return Err(CaptureError::Labels {
                missing,
                labels: params.labels.clone(),
            });
        }
        let wanted = manifest.forces.as_ref().map_or(0, |f| f.plates.len());
        if wanted > params.plates.len() {
            return Err(CaptureError::Plates {
                manifest: wanted,
                qtm: params.plates.len(),
            });
        }
        let cop_scale = match params
            .force_length_unit
            .trim()
            .to_ascii_lowercase()
            .as_str()
        {
            "mm" => 1.0,
            "cm" => 10.0,
            "m" => 1000.0,
            _ => return Err(CaptureError::Unit(params.force_length_unit.clone())),
        };
        let plates = manifest
            .forces
            .iter()
            .flat_map(|f| &f.plates)
            .zip(&params.plates)
            .map(|(p, q)| PlateData {
                foot: p.foot,
                rate_hz: q.frequency_hz,
                times: Vec::new(),
                force: Vec::new(),
                cop: Vec::new(),
            })
            .collect();
        Ok(Capture {
            markers: MarkerTrajectories {
                rate_hz: params.frequency_hz,
                times: Vec::new(),
                names: params.labels.clone(),
                positions: vec![Vec::new(); params.labels.len()],
            },
            plates,
            plate_ids: params
                .plates
                .iter()
                .take(wanted)
                .map(|p| p.id as i32)
                .collect(),
            next_sample: vec![None; wanted],
            last_frame: None,
            cop_scale,
            up: Vector3::from(manifest.axes.up.vector()),
            off_n: manifest.detection.off_n,
            missing_frames: 0,
            missing_samples: 0,
        })
    }

    /// The frame number of the last frame appended.
    pub fn last_frame(&self) -> Option<u32> {
        self.last_frame
    }

    /// Whether `frame` continues this capture (its number is after the last one); a number
    /// at or before it means QTM started a new capture.
    pub fn continues(&self, frame: &DataFrame) -> bool {
        self.last_frame.is_none_or(|l| frame.frame > l)
    }

    /// Whether `frame` fits the capture's parameters (one position per label).
    pub fn check(&self, frame: &DataFrame) -> Result<(), CaptureError> {
        let n_labels = self.markers.names.len();
        match &frame.markers {
            Some(m) if m.len() != n_labels => Err(CaptureError::MarkerCount {
                frame: frame.frame,
                got: m.len(),
                want: n_labels,
            }),
            _ => Ok(()),
        }
    }

    /// Appends a frame that [`Capture::continues`] the capture (the frames missing before it
    /// as empty ones).
    pub fn push(&mut self, frame: &DataFrame) -> Result<(), CaptureError> {
        self.check(frame)?;
        if let Some(last) = self.last_frame {
            let t_last = *self.markers.times.last().expect("a frame was appended");
            for k in 1..frame.frame.saturating_sub(last) {
                self.markers
                    .times
                    .push(on_clock(t_last + f64::from(k) / self.markers.rate_hz));
                for p in &mut self.markers.positions {
                    p.push(MISSING);
                }
                self.missing_frames += 1;
            }
        }
        self.last_frame = Some(frame.frame);
        self.markers.times.push(frame.timestamp_us as f64 * 1e-6);
        for (i, p) in self.markers.positions.iter_mut().enumerate() {
            p.push(match &frame.markers {
                Some(m) => {
                    let v = m[i];
                    if v.iter().all(|x| x.is_finite()) {
                        v.map(from_wire_mm)
                    } else {
                        MISSING
                    }
                }
                None => MISSING,
            });
        }
        for (k, plate) in self.plates.iter_mut().enumerate() {
            let Some(s) = frame
                .forces
                .iter()
                .flatten()
                .find(|s| s.id == self.plate_ids[k])
            else {
                continue;
            };
            let mut number = i64::from(s.first_sample);
            let next = self.next_sample[k].get_or_insert(number);
            // Lost samples as NaN, samples sent twice once.
            while *next < number {
                plate.times.push(on_clock(*next as f64 / plate.rate_hz));
                plate.force.push([f64::NAN; 3]);
                plate.cop.push(MISSING);
                self.missing_samples += 1;
                *next += 1;
            }
            for v in &s.samples {
                if number >= *next {
                    let f = [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])];
                    let up = Vector3::from(f).dot(&self.up);
                    let c = [v[6], v[7], v[8]];
                    plate.times.push(on_clock(number as f64 / plate.rate_hz));
                    plate.force.push(f);
                    plate.cop.push(
                        if c.iter().all(|x| x.is_finite()) && up >= self.off_n.max(1e-9) {
                            c.map(|x| from_wire_mm(x) * self.cop_scale)
                        } else {
                            MISSING
                        },
                    );
                    *next = number + 1;
                }
                number += 1;
            }
        }
        Ok(())
    }

    /// Time of the last marker frame, s.
    pub fn marker_time(&self) -> Option<f64> {
        self.markers.times.last().copied()
    }

    /// Time up to which every plate's samples have arrived, s (`+inf` without plates).
    pub fn force_time(&self) -> f64 {
        self.plates
            .iter()
            .map(|p| p.times.last().copied().unwrap_or(f64::NEG_INFINITY))
            .fold(f64::INFINITY, f64::min)
    }

    /// The frames from `first` on and the plate samples from the time of frame `first` on:
    /// the window a touchdown's state is built from. Returns the window and, per plate, the
    /// index of its first sample in the whole capture.
    pub fn window(&self, first: usize) -> (MarkerTrajectories, Vec<PlateData>, Vec<usize>) {
        let t0 = self
            .markers
            .times
            .get(first)
            .copied()
            .unwrap_or(f64::INFINITY);
        let markers = MarkerTrajectories {
            rate_hz: self.markers.rate_hz,
            times: self.markers.times[first..].to_vec(),
            names: self.markers.names.clone(),
            positions: self
                .markers
                .positions
                .iter()
                .map(|p| p[first..].to_vec())
                .collect(),
        };
        let mut starts = Vec::new();
        let plates = self
            .plates
            .iter()
            .map(|p| {
                let s = p.times.partition_point(|&t| t < t0);
                starts.push(s);
                PlateData {
                    foot: p.foot,
                    rate_hz: p.rate_hz,
                    times: p.times[s..].to_vec(),
                    force: p.force[s..].to_vec(),
                    cop: p.cop[s..].to_vec(),
                }
            })
            .collect();
        (markers, plates, starts)
    }
}
