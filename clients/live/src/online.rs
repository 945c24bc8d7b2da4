//! Touchdowns found while a capture arrives, each built only from data that has arrived.
//!
//! **Force plates**: each plate's samples go through the replay's [`ContactDetector`] as they
//! arrive: the touchdown instant is the same onset sample a whole recording gives, confirmed
//! `min_contact_s` after it. Its state waits until the strike-index window has arrived (the
//! first `cop_window_s` after the force reaches `cop_min_force_bw`, which the replay looks for
//! within 0.05 s of the onset, plus one marker frame to interpolate heel and toe at each centre
//! of pressure sample), then it is built by the replay's own code ([`item_of`], [`estimate`])
//! over a short window of the capture (`window_s + max_interpolation_s + 0.3 s` before the
//! touchdown up to the last frame received), its `y_A` taken above the toe's floor level of
//! the last `history_s` seconds (heel and toe tracks only, see [`Online`]'s `build`). The
//! velocity fit uses frames before contact only, as in the replay.
//!
//! **Kinematic fallback** (no plates): every 0.1 s of capture (counted in frames), the replay's
//! [`from_kinematics`] over the same window; a touchdown is taken once its contact has lasted
//! `min_contact_s` (or ended) and its window has arrived, and at least 1 s after the window's
//! start (so that the foot has been seen in the air before it).
//!
//! **What differs from a replay of the whole recording**, forced by causality: the floor levels
//! (2nd percentile of heel and toe heights) come from the window, not the whole trial, so `y_A`
//! (the toe's height above its floor) can differ by the difference of the two percentiles, and
//! a plate under both feet assigns a contact by the window's floor levels; gap filling uses the
//! window's frames only (a rigid cluster's reference is a past frame, a gap still open at the
//! last frame is not interpolated); the plate's numbers of the step (contact time, peaks,
//! loading rates, measured effective mass) need the whole contact and are not given. A touchdown
//! whose strike-index window is cut off by the end of the capture (or a restart) is built from
//! what arrived, as the replay does at the end of a recording. The live crate's tests compare a
//! live run with the replay of the same stream and bound these differences.
//!
//! [`estimate`]: footstrike_replay::state::estimate

use footstrike_msgs::Foot;
use footstrike_replay::detection::{
    ContactDetector, ContactEvent, LowestHeights, MinInterval, Source, Touchdown, from_kinematics,
};
use footstrike_replay::manifest::{DetectionMethod, LoadedManifest};
use footstrike_replay::plan::{Item, item_of};
use footstrike_replay::trial::{Calibration, Trial};
use nalgebra::Vector3;
use std::ops::Range;

use crate::capture::{Capture, CaptureError};
use crate::qtm::data::DataFrame;
use crate::qtm::params::Parameters;

/// Seconds between two kinematic checks.
/// (Counted in frames, `round(0.1 s x rate)`, so that the checks fall on the same frames
/// whatever the clock's origin and its rounding.)
const KINEMATIC_CHECK_S: f64 = 0.1;
/// How far into a window a kinematic touchdown must be.
const KINEMATIC_SETTLE_S: f64 = 1.0;
/// The replay looks this long after the onset for the strike index's first loaded sample.
const COP_SEARCH_S: f64 = 0.05;
/// Seconds of capture before a plate touchdown, beyond the velocity fit's window and the
/// longest gap interpolated, that its state's trial is built over.
const STATE_MARGIN_S: f64 = 0.3;

#[derive(Debug, Clone, Copy)]
struct Pending {
    plate: usize,
    onset: usize,
    time_s: f64,
}

/// The online touchdown finder of one trial's live capture.
pub struct Online {
    manifest: LoadedManifest,
    /// The manifest with the ankle, knee and hip landmarks replaced by the heel's and only the
    /// gap-filling clusters that hold a heel or toe marker: what the floor levels need (heel
    /// and toe tracks), without the rigid fits of the joint centres.
    floors: LoadedManifest,
    calibration: Calibration,
    params: Parameters,
    capture: Capture,
    detectors: Vec<ContactDetector>,
    fed: Vec<usize>,
    pending: Vec<Pending>,
    rule: MinInterval,
    next_id: u64,
    history_s: f64,
    method: DetectionMethod,
    /// Frames since the last kinematic check (`usize::MAX`: none yet).
    since_check: usize,
    emitted_s: f64,
    windows: Vec<Range<usize>>,
    /// Captures started (a restart of frame numbers begins a new one).
    pub captures: usize,
}

impl Online {
    /// A finder for `manifest`'s trial streamed with QTM's `params`; each state is built over
    /// the last `history_s` seconds of the capture.
    pub fn new(
        manifest: LoadedManifest,
        calibration: Calibration,
        params: Parameters,
        history_s: f64,
    ) -> Result<Online, CaptureError> {
        let capture = Capture::new(&params, &manifest.manifest)?;
        let method = manifest.manifest.detection_method();
        let n = capture.plates.len();
        let mut floors = manifest.clone();
        let mut feet: Vec<String> = Vec::new();
        for side in [
            &mut floors.manifest.landmarks.left,
            &mut floors.manifest.landmarks.right,
        ]
        .into_iter()
        .flatten()
        {
            side.ankle = side.heel.clone();
            side.knee = side.heel.clone();
            side.hip = side.heel.clone();
            feet.extend(footstrike_replay::trial::side_marker_names(side));
        }
        // Gap filling of the markers the heel and toe do not use cannot change them.
        floors
            .manifest
            .gaps
            .clusters
            .retain(|c| c.iter().any(|n| feet.contains(n)));
        Ok(Online {
            floors,
            detectors: vec![ContactDetector::new(&manifest.manifest.detection); n],
            fed: vec![0; n],
            manifest,
            calibration,
            params,
            capture,
            pending: Vec::new(),
            rule: MinInterval::default(),
            next_id: 0,
            history_s,
            method,
            since_check: usize::MAX,
            emitted_s: f64::NEG_INFINITY,
            windows: Vec::new(),
            captures: 1,
        })
    }

    /// The capture so far.
    pub fn capture(&self) -> &Capture {
        &self.capture
    }

    /// Per touchdown returned since the last call, in the same order: the capture's marker
    /// frames its state was built from (empty where no window could be made). The indices
    /// are those of the capture the touchdown belongs to.
    pub fn take_windows(&mut self) -> Vec<Range<usize>> {
        std::mem::take(&mut self.windows)
    }

    /// The parameters the capture was started with.
    pub fn params(&self) -> &Parameters {
        &self.params
    }

    /// Appends a frame and returns the touchdowns it completes. A frame whose number does not
    /// continue the capture starts a new one: the touchdowns of the old one still waiting are
    /// built from what arrived first ([`Online::finish`]).
    pub fn push(&mut self, frame: &DataFrame) -> Result<Vec<Item>, CaptureError> {
        // A frame that does not fit is refused before it can end the capture.
        self.capture.check(frame)?;
        let mut out = Vec::new();
        if !self.capture.continues(frame) {
            out.extend(self.finish());
            self.capture = Capture::new(&self.params, &self.manifest.manifest)?;
            let d = &self.manifest.manifest.detection;
            self.detectors = vec![ContactDetector::new(d); self.capture.plates.len()];
            self.fed = vec![0; self.capture.plates.len()];
            self.rule = MinInterval::default();
            self.since_check = usize::MAX;
            self.emitted_s = f64::NEG_INFINITY;
            self.captures += 1;
        }
        self.capture.push(frame)?;
        match self.method {
            DetectionMethod::Force => {
                self.feed_plates();
                out.extend(self.ready(false));
            }
            DetectionMethod::Kinematic => {
                let every = (KINEMATIC_CHECK_S * self.params.frequency_hz)
                    .round()
                    .max(1.0) as usize;
                self.since_check = self.since_check.saturating_add(1);
                if self.since_check >= every {
                    self.since_check = 0;
                    out.extend(self.kinematic(false));
                }
            }
        }
        Ok(out)
    }

    /// The end of the capture: every touchdown still waiting, built from what arrived.
    pub fn finish(&mut self) -> Vec<Item> {
        match self.method {
            DetectionMethod::Force => {
                for k in 0..self.detectors.len() {
                    if let Some(ContactEvent::Confirmed { onset, .. }) = self.detectors[k].finish()
                    {
                        self.add_pending(k, onset);
                    }
                }
                self.ready(true)
            }
            DetectionMethod::Kinematic => self.kinematic(true),
        }
    }

    fn add_pending(&mut self, plate: usize, onset: usize) {
        let time_s = self.capture.plates[plate].times[onset];
        self.pending.push(Pending {
            plate,
            onset,
            time_s,
        });
    }

    fn feed_plates(&mut self) {
        let up = Vector3::from(self.manifest.manifest.axes.up.vector());
        for k in 0..self.capture.plates.len() {
            while self.fed[k] < self.capture.plates[k].times.len() {
                let i = self.fed[k];
                let p = &self.capture.plates[k];
                let ev = self.detectors[k].push(Vector3::from(p.force[i]).dot(&up), p.times[i]);
                self.fed[k] += 1;
                if let Some(ContactEvent::Confirmed { onset, .. }) = ev {
                    self.add_pending(k, onset);
                }
            }
        }
    }

    /// How long after a touchdown its state's data are complete.
    fn lag_s(&self) -> f64 {
        COP_SEARCH_S + self.manifest.manifest.state.cop_window_s + 1.0 / self.params.frequency_hz
    }

    /// The pending touchdowns whose data have arrived (all of them with `all`), in time order.
    fn ready(&mut self, all: bool) -> Vec<Item> {
        let have = self
            .capture
            .marker_time()
            .unwrap_or(f64::NEG_INFINITY)
            .min(self.capture.force_time());
        let lag = self.lag_s();
        let (mut now, later): (Vec<Pending>, Vec<Pending>) = self
            .pending
            .iter()
            .partition(|p| all || have >= p.time_s + lag);
        self.pending = later;
        now.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        now.into_iter().filter_map(|p| self.build(p)).collect()
    }

    /// The first frame of the window of a touchdown at `t`.
    fn window_start(&self, t: f64) -> usize {
        self.capture
            .markers
            .times
            .partition_point(|&x| x < t - self.history_s)
    }

    fn window_trial(&self, first: usize) -> Result<(Trial, Vec<usize>), String> {
        let (markers, plates, starts) = self.capture.window(first);
        Trial::from_parts(self.manifest.clone(), markers, plates, &self.calibration)
            .map(|t| (t, starts))
            .map_err(|e| e.to_string())
    }

    /// The item of `td` in `trial` (the capture from frame `first` on), numbered; the floor
    /// levels' window starts at frame `floor_first`.
    fn numbered(
        &mut self,
        trial: &Trial,
        td: &Touchdown,
        first: usize,
        floor_first: usize,
    ) -> Option<Item> {
        if !self
            .rule
            .keep(td, self.manifest.manifest.detection.min_interval_s)
        {
            return None;
        }
        let mut item = item_of(trial, self.next_id, td, None);
        self.next_id += 1;
        self.windows
            .push(floor_first..first + trial.markers.times.len());
        for f in &mut item.filled {
            f.first_frame += first;
            f.last_frame += first;
        }
        Some(item)
    }

    fn failed(&mut self, time_s: f64, foot: Foot, message: String) -> Item {
        let id = self.next_id;
        self.next_id += 1;
        self.windows.push(0..0);
        Item {
            id,
            time_s: Some(time_s),
            foot,
            state: Err(message),
            strike_source: None,
            strike: None,
            label: None,
            filled: Vec::new(),
            measured: None,
        }
    }

    /// A plate touchdown's item. Two windows of the capture: the floor levels (which foot a
    /// plate under both feet carries, the toe's floor of `y_A`) over the last `history_s`,
    /// from the heel and toe tracks only; the state over the last
    /// `window_s + max_interpolation_s + STATE_MARGIN_S` by the replay's own code, its `y_A`
    /// then taken above the long window's floor instead of the short one's (the fit is
    /// linear in the heights: the same as building the state over the long window).
    fn build(&mut self, p: Pending) -> Option<Item> {
        let first = self.window_start(p.time_s);
        let floors = {
            let (markers, plates, _) = self.capture.window(first);
            match Trial::from_parts(self.floors.clone(), markers, plates, &self.calibration) {
                Ok(t) => t,
                Err(e) => return Some(self.failed(p.time_s, Foot::Unknown, e.to_string())),
            }
        };
        let m = &self.manifest.manifest;
        let short_s = m.state.window_s + m.gaps.max_interpolation_s + STATE_MARGIN_S;
        let short = self
            .capture
            .markers
            .times
            .partition_point(|&x| x < p.time_s - short_s.min(self.history_s))
            .max(first);
        let (trial, starts) = match self.window_trial(short) {
            Ok(t) => t,
            Err(e) => return Some(self.failed(p.time_s, Foot::Unknown, e)),
        };
        let d = &self.manifest.manifest.detection;
        let foot = LowestHeights::new(&floors).foot_at(trial.plates[p.plate].foot, p.time_s, d);
        let td = Touchdown {
            time_s: p.time_s,
            foot,
            contact_end_s: None,
            source: Source::Force {
                plate: p.plate,
                sample: p.onset - starts[p.plate],
            },
        };
        let mut item = self.numbered(&trial, &td, short, first)?;
        if let (Ok(s), Some(a), Some(b)) = (
            item.state.as_mut(),
            toe_floor(&trial, foot),
            toe_floor(&floors, foot),
        ) {
            s.q[1] += a - b;
        }
        Some(item)
    }

    fn kinematic(&mut self, at_end: bool) -> Vec<Item> {
        let Some(now) = self.capture.marker_time() else {
            return Vec::new();
        };
        let first = self.window_start(now);
        let (trial, _) = match self.window_trial(first) {
            Ok(t) => t,
            Err(e) => {
                let t = now;
                self.emitted_s = now;
                return vec![self.failed(t, Foot::Unknown, e)];
            }
        };
        let start = trial.markers.times.first().copied().unwrap_or(now);
        let d = self.manifest.manifest.detection.clone();
        let lag = self.lag_s();
        let mut out = Vec::new();
        for td in from_kinematics(&trial, &d) {
            let settled = td.time_s >= start + KINEMATIC_SETTLE_S || first == 0;
            let long_enough = td.contact_end_s.is_some() || now - td.time_s >= d.min_contact_s;
            let arrived = now >= td.time_s + lag;
            if td.time_s > self.emitted_s && settled && (at_end || (long_enough && arrived)) {
                self.emitted_s = td.time_s;
                out.extend(self.numbered(&trial, &td, first, first));
            }
        }
        out
    }
}

/// The toe's floor level of `foot` in `trial`: the 2nd percentile of its height, as the
/// replay's state takes it (`state::estimate`).
fn toe_floor(trial: &Trial, foot: Foot) -> Option<f64> {
    let up = trial.plane.up;
    let mut v: Vec<f64> = trial
        .leg(foot)?
        .toe
        .iter()
        .flatten()
        .map(|p| p.dot(&up))
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[((v.len() - 1) as f64 * 0.02).round() as usize])
}
