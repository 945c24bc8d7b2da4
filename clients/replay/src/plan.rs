//! What a replay sends: one [`Item`] per touchdown, from a trial or from a recording.

use footstrike_msgs::{Foot, SourceId, TouchdownState};

use crate::detection::{Source, Touchdown};
use crate::detection::{from_force, from_kinematics};
use crate::gaps::FilledMarker;
use crate::manifest::DetectionMethod;
use crate::measured::{Measured, measure};
use crate::recording::Recorded;
use crate::state::{StrikeSource, estimate};
use crate::state::{foot_speed_at, foot_speed_before};
use crate::strike::Strike;
use crate::trial::Trial;
use crate::trial::side_marker_names;
use footstrike_model::StrikePattern;

/// One touchdown to publish, or one that could not be turned into a state.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// Id echoed in the output (the touchdown's index in a trial, the line's id in a JSON
    /// recording).
    pub id: u64,
    /// Time in the trial, s, when known.
    pub time_s: Option<f64>,
    /// Which foot.
    pub foot: Foot,
    /// The state to send, or why there is none.
    pub state: Result<TouchdownState, String>,
    /// Where the strike index came from, when known.
    pub strike_source: Option<StrikeSource>,
    /// Both strike indices and their lengths, for a trial's touchdown with a state.
    pub strike: Option<Strike>,
    /// The dataset's strike label of this foot (a `[fukuchi]` subject).
    pub label: Option<StrikePattern>,
    /// Markers of this leg filled ([`crate::gaps`]) in the frames the touchdown uses (the
    /// velocity window before contact to the end of the strike-index window).
    pub filled: Vec<FilledMarker>,
    /// The force plate's own numbers of this step ([`crate::measured`]), for a touchdown
    /// found on a plate.
    pub measured: Option<Measured>,
}

impl Item {
    /// The strike pattern: from [`Item::strike`] when known, else from the strike index sent.
    pub fn pattern(&self) -> Option<StrikePattern> {
        match (&self.strike, &self.state) {
            (Some(s), _) => Some(s.pattern()),
            (None, Ok(st)) if (0.0..=1.0).contains(&st.strike_index) => {
                Some(StrikePattern::from_strike_index(st.strike_index))
            }
            _ => None,
        }
    }
}

/// Every touchdown of `trial`: detected with the manifest's method, each turned into a state.
/// Touchdowns without a state (too close to the start, markers missing) are kept as items
/// with the reason, so that none is dropped silently.
pub fn from_trial(trial: &Trial) -> Vec<Item> {
    let m = &trial.manifest.manifest;
    let tds = match m.detection_method() {
        DetectionMethod::Force => from_force(trial, &m.detection),
        DetectionMethod::Kinematic => from_kinematics(trial, &m.detection),
    };
    tds.iter()
        .enumerate()
        .map(|(i, td)| item_of(trial, i as u64, td, Some(&tds)))
        .collect()
}

/// The item of touchdown `td` of `trial` with id `id` (also its sequence number): its state
/// ([`estimate`]), strike, label, the markers filled near it and, given every touchdown of
/// the trial (`all`, for the flight time), the plate's numbers of its step; a touchdown found
/// as a capture arrives has none of these yet (`None`).
pub fn item_of(trial: &Trial, id: u64, td: &Touchdown, all: Option<&[Touchdown]>) -> Item {
    let m = &trial.manifest.manifest;
    let est = estimate(trial, td);
    Item {
        id,
        time_s: Some(td.time_s),
        foot: td.foot,
        strike_source: est.as_ref().ok().map(|e| e.strike_source),
        strike: est.as_ref().ok().map(|e| e.strike),
        label: trial.strike_label(td.foot),
        filled: filled_near(trial, td),
        measured: all
            .and_then(|all| measure_step(trial, td, all, est.as_ref().ok().map(|e| &e.strike))),
        state: est
            .map(|e| {
                let mut s = TouchdownState::new(
                    SourceId::new(m.ids.pipeline, m.ids.subject, td.foot),
                    id,
                    e.strike_index,
                    e.q,
                    e.qdot,
                );
                s.body_id = m.ids.body_id;
                s
            })
            .map_err(|e| e.message),
    }
}

/// The plate's numbers of touchdown `td` ([`crate::measured`]); the foot's point above the COP
/// (heel and toe weighted by the strike's position between them, midway without one) gives
/// the foot's speeds.
fn measure_step(
    trial: &Trial,
    td: &Touchdown,
    all: &[Touchdown],
    strike: Option<&Strike>,
) -> Option<Measured> {
    let Source::Force { plate, sample } = td.source else {
        return None;
    };
    let p = &trial.plates[plate];
    let up = nalgebra::Vector3::from(trial.manifest.manifest.axes.up.vector());
    let fz: Vec<f64> = p
        .force
        .iter()
        .map(|f| nalgebra::Vector3::from(*f).dot(&up))
        .collect();
    let end = td
        .contact_end_s
        .map(|e| p.times.partition_point(|&t| t < e - 1e-9));
    let next = all
        .iter()
        .map(|o| o.time_s)
        .filter(|&t| t > td.time_s + 1e-9)
        .reduce(f64::min);
    let w = strike
        .and_then(|s| Some((s.cop_from_heel_m? / s.heel_to_toe_m?).clamp(0.0, 1.0)))
        .unwrap_or(0.5);
    let leg = trial.leg(td.foot);
    let v0 = leg.and_then(|l| foot_speed_before(trial, l, w, td.time_s));
    let at = |t: f64| leg.and_then(|l| foot_speed_at(trial, l, w, t));
    Some(measure(
        &p.times,
        &fz,
        p.rate_hz,
        sample,
        end,
        trial.manifest.manifest.subject.mass_kg,
        next,
        v0,
        &at,
    ))
}

/// The markers of `td`'s leg filled in the frames its state and strike index use.
fn filled_near(trial: &Trial, td: &Touchdown) -> Vec<FilledMarker> {
    let m = &trial.manifest.manifest;
    let side = match td.foot {
        Foot::Left => &m.landmarks.left,
        Foot::Right => &m.landmarks.right,
        Foot::Unknown => &None,
    };
    let Some(side) = side else { return Vec::new() };
    let names = side_marker_names(side);
    let times = &trial.markers.times;
    let dt = 1.0 / trial.markers.rate_hz;
    let want = ((m.state.window_s * trial.markers.rate_hz).round() as usize).max(4);
    let last = times.partition_point(|&t| t < td.time_s);
    let first = last.saturating_sub(want);
    let end = times.partition_point(|&t| t <= td.time_s + 0.05 + m.state.cop_window_s + dt);
    trial
        .fill_log
        .describe(&trial.markers.names, first..end)
        .into_iter()
        .filter(|f| names.contains(&f.marker))
        .collect()
}

/// The items of a recording, in its order; ids are the recorded sequence numbers (the
/// touchdown's index for a recorded trial, the line's `id` for JSON lines).
pub fn from_recording(rec: &[Recorded]) -> Vec<Item> {
    rec.iter()
        .map(|r| Item {
            id: r.state.sequence,
            time_s: r.time_s,
            foot: r.foot,
            state: Ok(r.state),
            strike_source: None,
            strike: None,
            label: None,
            filled: Vec::new(),
            measured: None,
        })
        .collect()
}

/// The recording of a trial's items (those with a state).
pub fn to_recording(items: &[Item]) -> Vec<Recorded> {
    items
        .iter()
        .filter_map(|it| {
            Some(Recorded {
                time_s: it.time_s,
                foot: it.foot,
                state: *it.state.as_ref().ok()?,
            })
        })
        .collect()
}
