//! Touchdown detection: from the vertical ground reaction force, or from heel and toe heights
//! when a trial has no force data.
//!
//! **Force** (per plate): with `u(t)` the force along the lab's up axis, a contact starts when
//! `u` rises to `on_n` after having been below `off_n` (hysteresis: a plate loaded when the
//! recording starts is skipped until it unloads), and ends when `u` falls below `off_n`.
//! The touchdown instant is the first sample of the contact above `off_n`, i.e. the onset
//! traced back from the `on_n` crossing. Contacts shorter than `min_contact_s` are noise
//! (unless the recording ends during them);
//! touchdowns of one foot closer than `min_interval_s` to the previous one are dropped.
//! A plate under both feet ([`PlateFoot::Either`]) assigns each contact to the foot whose
//! lowest landmark (heel or toe) is nearer its own floor level at the onset: in running the
//! other foot is in the air.
//!
//! **Kinematic** (per leg): `h(t) = min(heel_up - heel_floor, toe_up - toe_floor)`, each
//! floor being the 2nd percentile of that landmark's height over the trial (where the marker
//! sits when the foot is flat). Touchdown when `h` falls below `height_on_m` after having
//! been above `height_off_m`, while the lower landmark moves forward slower than
//! `max_forward_speed_mps` (central difference): a swing foot skimming the floor (the toe in
//! mid-swing of walking clears it by 1-2 cm) moves forward fast, a landing one does not. The
//! instant is interpolated linearly between the two frames.

use footstrike_msgs::Foot;
use nalgebra::Vector3;

use crate::landmarks::Track;
use crate::manifest::{Detection, PlateFoot};
use crate::trial::{PlateData, Trial};

/// How a touchdown was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Vertical force of plate `plate` (index into [`Trial::plates`]), onset sample `sample`.
    Force {
        /// Plate index.
        plate: usize,
        /// Onset sample.
        sample: usize,
    },
    /// Heel/toe height.
    Kinematic,
}

/// One detected touchdown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touchdown {
    /// Instant of initial contact, s (marker clock).
    pub time_s: f64,
    /// Which foot.
    pub foot: Foot,
    /// End of the contact, s, when it ends within the recording.
    pub contact_end_s: Option<f64>,
    /// How it was found.
    pub source: Source,
}

/// Linear interpolation of a track at time `t` (frame times `times`); `None` outside the
/// recording or next to a gap.
pub fn at_time(track: &Track, times: &[f64], t: f64) -> Option<Vector3<f64>> {
    let n = times.len();
    if n == 0 || t < times[0] || t > times[n - 1] {
        return None;
    }
    let i = match times.binary_search_by(|x| x.total_cmp(&t)) {
        Ok(i) => return track[i],
        Err(i) => i, // times[i - 1] < t < times[i]
    };
    let (a, b) = (track[i - 1]?, track[i]?);
    let w = (t - times[i - 1]) / (times[i] - times[i - 1]);
    Some(a + (b - a) * w)
}

/// The `q`-quantile (0..1) of the present values.
fn quantile(values: impl Iterator<Item = f64>, q: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    Some(v[i])
}

/// Height above its own floor (2nd percentile) of a track, per frame.
fn height_above_floor(track: &Track, up: &Vector3<f64>) -> Vec<Option<f64>> {
    let floor = quantile(track.iter().flatten().map(|p| p.dot(up)), 0.02).unwrap_or(0.0);
    track.iter().map(|p| p.map(|p| p.dot(up) - floor)).collect()
}

/// A plate contact found by [`ContactDetector`]: its onset sample and, once known, its end
/// (the first sample below `off_n`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    /// First sample of the contact above `off_n`.
    pub onset: usize,
    /// First sample after it below `off_n`; `None` while the contact goes on.
    pub end: Option<usize>,
}

/// The force threshold detection of one plate, sample by sample: what [`plate_contacts`]
/// finds in a whole recording, found as the samples arrive. A contact starts when the force
/// reaches `on_n` after the plate was below `off_n`; its onset is the first sample of the run
/// above `off_n` that leads to it (all arrived already). It is confirmed at the first sample at
/// which it has lasted `min_contact_s` (or at its end, when it lasted that long): from samples
/// up to `min_contact_s` after the onset, never later. A NaN sample (lost) ends a contact and
/// a run, as in a whole recording.
#[derive(Debug, Clone)]
pub struct ContactDetector {
    on_n: f64,
    off_n: f64,
    min_contact_s: f64,
    /// The plate was below `off_n` since the last contact (or the start).
    armed: bool,
    /// Index of the next sample.
    next: usize,
    /// First sample (index, time) of the current run above `off_n`.
    run_start: Option<(usize, f64)>,
    /// The contact in progress: onset sample, onset time, confirmed.
    current: Option<(usize, f64, bool)>,
}

/// What one sample told a [`ContactDetector`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactEvent {
    /// A contact has lasted `min_contact_s`: a touchdown at sample `onset`.
    Confirmed {
        /// Onset sample.
        onset: usize,
        /// The end, when the contact ended at the sample that confirmed it.
        end: Option<usize>,
    },
    /// The confirmed contact that began at `onset` ended at sample `end`.
    Ended {
        /// Onset sample.
        onset: usize,
        /// First sample below `off_n`.
        end: usize,
    },
}

impl ContactDetector {
    /// A detector with the manifest's thresholds.
    pub fn new(d: &Detection) -> ContactDetector {
        ContactDetector {
            on_n: d.on_n,
            off_n: d.off_n,
            min_contact_s: d.min_contact_s,
            armed: false,
            next: 0,
            run_start: None,
            current: None,
        }
    }

    /// Number of samples fed so far.
    pub fn samples(&self) -> usize {
        self.next
    }

    /// Feeds the next sample: `u` the force along up (N), `t` its time (s).
    pub fn push(&mut self, u: f64, t: f64) -> Option<ContactEvent> {
        let i = self.next;
        self.next += 1;
        if u > self.off_n {
            self.run_start.get_or_insert((i, t));
        } else {
            self.run_start = None;
        }
        if self.current.is_none() {
            if !self.armed {
                self.armed = u < self.off_n;
                return None;
            }
            if u < self.on_n || u.is_nan() {
                return None;
            }
            let (onset, t0) = self.run_start.unwrap_or((i, t));
            self.current = Some((onset, t0, false));
        }
        let (onset, t0, confirmed) = self.current.expect("a contact in progress");
        let long_enough = t - t0 >= self.min_contact_s;
        if u >= self.off_n {
            if !confirmed && long_enough {
                self.current = Some((onset, t0, true));
                return Some(ContactEvent::Confirmed { onset, end: None });
            }
            return None;
        }
        // Below off_n (or lost): the contact ends at sample i, which arms the next one.
        self.current = None;
        self.armed = true;
        match (confirmed, long_enough) {
            (true, _) => Some(ContactEvent::Ended { onset, end: i }),
            (false, true) => Some(ContactEvent::Confirmed {
                onset,
                end: Some(i),
            }),
            (false, false) => None,
        }
    }

    /// At the end of the recording: a contact still going on that reached `on_n` counts
    /// however short (as in [`plate_contacts`]).
    pub fn finish(&mut self) -> Option<ContactEvent> {
        let (onset, _, confirmed) = self.current.take()?;
        (!confirmed).then_some(ContactEvent::Confirmed { onset, end: None })
    }
}

/// Contacts of one plate: `(onset sample, end sample if any)`: [`ContactDetector`] run over
/// the whole recording.
pub fn plate_contacts(
    plate: &PlateData,
    up: &Vector3<f64>,
    d: &Detection,
) -> Vec<(usize, Option<usize>)> {
    let mut det = ContactDetector::new(d);
    let mut out: Vec<(usize, Option<usize>)> = Vec::new();
    let record = |ev: Option<ContactEvent>, out: &mut Vec<(usize, Option<usize>)>| match ev {
        Some(ContactEvent::Confirmed { onset, end }) => out.push((onset, end)),
        Some(ContactEvent::Ended { onset, end }) => {
            if let Some(c) = out.iter_mut().rev().find(|c| c.0 == onset) {
                c.1 = Some(end);
            }
        }
        None => {}
    };
    for (f, &t) in plate.force.iter().zip(&plate.times) {
        let ev = det.push(Vector3::from(*f).dot(up), t);
        record(ev, &mut out);
    }
    record(det.finish(), &mut out);
    out
}

/// Per leg, the height of its lowest landmark (heel or toe) above that landmark's floor level
/// (2nd percentile over the frames of the trial given), frame by frame: what decides which
/// foot landed on a plate under both.
pub struct LowestHeights<'a> {
    times: &'a [f64],
    lowest: Vec<(Foot, Track)>,
}

impl<'a> LowestHeights<'a> {
    /// The heights over `trial`'s frames.
    pub fn new(trial: &'a Trial) -> LowestHeights<'a> {
        let up = trial.plane.up;
        let lowest = trial
            .legs
            .iter()
            .map(|l| {
                let h = height_above_floor(&l.heel, &up);
                let t = height_above_floor(&l.toe, &up);
                // Either landmark will do: a foot marker's gap must not move a contact to the
                // other foot.
                let low = h
                    .iter()
                    .zip(&t)
                    .map(|(a, b)| match (a, b) {
                        (Some(a), Some(b)) => Some(a.min(*b)),
                        (Some(x), None) | (None, Some(x)) => Some(*x),
                        (None, None) => None,
                    })
                    .map(|h| h.map(|h| Vector3::new(h, 0.0, 0.0)))
                    .collect();
                (l.foot, low)
            })
            .collect();
        LowestHeights {
            times: &trial.markers.times,
            lowest,
        }
    }

    /// The foot of a contact starting at `t` on a plate under `plate`: the plate's own, or for
    /// [`PlateFoot::Either`] the foot whose lowest landmark is nearest its floor (the only
    /// unseen foot when the only seen one is in the air).
    pub fn foot_at(&self, plate: PlateFoot, t: f64, d: &Detection) -> Foot {
        match plate {
            PlateFoot::Left => Foot::Left,
            PlateFoot::Right => Foot::Right,
            PlateFoot::Either => {
                let known: Vec<(Foot, f64)> = self
                    .lowest
                    .iter()
                    .filter_map(|(f, low)| Some((*f, at_time(low, self.times, t)?.x)))
                    .collect();
                let unknown: Vec<Foot> = self
                    .lowest
                    .iter()
                    .map(|(f, _)| *f)
                    .filter(|f| !known.iter().any(|(k, _)| k == f))
                    .collect();
                match (known.as_slice(), unknown.as_slice()) {
                    // The only seen foot is in the air: the contact is the unseen one's.
                    ([(_, h)], [u]) if *h > d.height_off_m => *u,
                    _ => known
                        .iter()
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .map_or(Foot::Unknown, |(f, _)| *f),
                }
            }
        }
    }
}

/// Touchdowns from the force plates of `trial`, in time order.
pub fn from_force(trial: &Trial, d: &Detection) -> Vec<Touchdown> {
    let up = trial.plane.up;
    let heights = LowestHeights::new(trial);
    let mut all = Vec::new();
    for (pi, plate) in trial.plates.iter().enumerate() {
        for (onset, end) in plate_contacts(plate, &up, d) {
            let t = plate.times[onset];
            all.push(Touchdown {
                time_s: t,
                foot: heights.foot_at(plate.foot, t, d),
                contact_end_s: end.map(|e| plate.times[e]),
                source: Source::Force {
                    plate: pi,
                    sample: onset,
                },
            });
        }
    }
    all.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    min_interval(all, d.min_interval_s)
}

/// Touchdowns from heel and toe heights (no force data), in time order.
pub fn from_kinematics(trial: &Trial, d: &Detection) -> Vec<Touchdown> {
    let up = trial.plane.up;
    let times = &trial.markers.times;
    let mut all = Vec::new();
    for leg in &trial.legs {
        let h = height_above_floor(&leg.heel, &up);
        let t = height_above_floor(&leg.toe, &up);
        let low: Vec<Option<f64>> = h
            .iter()
            .zip(&t)
            .map(|(a, b)| Some(a.as_ref()?.min(*b.as_ref()?)))
            .collect();
        // Forward speed of the lower landmark at frame f (central difference).
        let fwd = trial.plane.forward;
        let speed = |f: usize| -> Option<f64> {
            let (a, b) = (f.checked_sub(1)?, f + 1);
            let track = if h[f]? <= t[f]? { &leg.heel } else { &leg.toe };
            let (pa, pb) = (track[a]?, (*track.get(b)?)?);
            Some((pb - pa).dot(&fwd) / (times[b] - times[a]))
        };
        let mut armed = false;
        let mut f = 0;
        while f < low.len() {
            let Some(x) = low[f] else {
                armed = false; // a gap: wait for the foot to be seen in the air again
                f += 1;
                continue;
            };
            if !armed {
                armed = x > d.height_off_m;
                f += 1;
                continue;
            }
            if x < d.height_on_m && speed(f).is_none_or(|v| v < d.max_forward_speed_mps) {
                // Interpolate the crossing between f - 1 (above) and f (below).
                let time_s = match low.get(f.wrapping_sub(1)).copied().flatten() {
                    Some(prev) if f > 0 && prev > d.height_on_m => {
                        let w = (prev - d.height_on_m) / (prev - x);
                        times[f - 1] + w * (times[f] - times[f - 1])
                    }
                    _ => times[f],
                };
                let mut e = f;
                while e < low.len() && low[e].is_some_and(|x| x <= d.height_off_m) {
                    e += 1;
                }
                let end = (e < low.len()).then(|| times[e]);
                let contact = end.map_or(f64::INFINITY, |e| e - time_s);
                if contact >= d.min_contact_s {
                    all.push(Touchdown {
                        time_s,
                        foot: leg.foot,
                        contact_end_s: end,
                        source: Source::Kinematic,
                    });
                }
                armed = false;
                f = e;
            } else {
                f += 1;
            }
        }
    }
    all.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    min_interval(all, d.min_interval_s)
}

/// Per foot, the time of the last touchdown kept: drops touchdowns closer than `min_s` to
/// the previous kept one of the same foot, fed in time order (the same rule for a whole
/// recording and for touchdowns as they are found).
#[derive(Debug, Clone, Default)]
pub struct MinInterval {
    last: Vec<(Foot, f64)>,
}

impl MinInterval {
    /// Whether `td` is kept (and then remembered as its foot's last).
    pub fn keep(&mut self, td: &Touchdown, min_s: f64) -> bool {
        match self.last.iter_mut().find(|(f, _)| *f == td.foot) {
            Some((_, t)) if td.time_s - *t < min_s => false,
            Some((_, t)) => {
                *t = td.time_s;
                true
            }
            None => {
                self.last.push((td.foot, td.time_s));
                true
            }
        }
    }
}

/// Drops touchdowns closer than `min_s` to the previous kept one of the same foot.
fn min_interval(all: Vec<Touchdown>, min_s: f64) -> Vec<Touchdown> {
    let mut rule = MinInterval::default();
    all.into_iter().filter(|td| rule.keep(td, min_s)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate(u: &[f64]) -> PlateData {
        PlateData {
            foot: PlateFoot::Right,
            rate_hz: 100.0,
            times: (0..u.len()).map(|i| i as f64 / 100.0).collect(),
            force: u.iter().map(|&y| [0.0, y, 0.0]).collect(),
            cop: vec![[0.0; 3]; u.len()],
        }
    }

    #[test]
    fn hysteresis_onset_and_noise() {
        let d = Detection {
            min_contact_s: 0.03,
            ..Detection::default()
        };
        let up = Vector3::y();
        // Loaded at the start (skipped), a 2-sample spike (too short), a real contact whose
        // onset (25 N > off 20 N) precedes the on crossing, and one running off the end.
        let u = [
            600.0, 300.0, 10.0, 0.0, 80.0, 90.0, 0.0, 0.0, 25.0, 40.0, 300.0, 800.0, 400.0, 30.0,
            10.0, 0.0, 0.0, 22.0, 60.0, 500.0, 900.0,
        ];
        let c = plate_contacts(&plate(&u), &up, &d);
        assert_eq!(c, vec![(8, Some(14)), (17, None)]);
        // Dips between on and off do not split a contact.
        let u2 = [0.0, 100.0, 35.0, 100.0, 100.0, 100.0, 0.0];
        assert_eq!(plate_contacts(&plate(&u2), &up, &d), vec![(1, Some(6))]);
    }

    #[test]
    fn min_interval_is_per_foot() {
        let td = |t, foot| Touchdown {
            time_s: t,
            foot,
            contact_end_s: None,
            source: Source::Kinematic,
        };
        let kept = min_interval(
            vec![
                td(0.0, Foot::Left),
                td(0.3, Foot::Right),
                td(0.35, Foot::Left),
                td(0.7, Foot::Left),
            ],
            0.4,
        );
        let times: Vec<f64> = kept.iter().map(|t| t.time_s).collect();
        assert_eq!(times, vec![0.0, 0.3, 0.7]);
    }

    #[test]
    fn interpolation_in_time() {
        let track: Track = vec![Some(Vector3::x()), Some(Vector3::x() * 3.0), None];
        let times = [0.0, 1.0, 2.0];
        assert_eq!(at_time(&track, &times, 0.25).unwrap().x, 1.5);
        assert_eq!(at_time(&track, &times, 1.0).unwrap().x, 3.0);
        assert!(at_time(&track, &times, 1.5).is_none(), "next to a gap");
        assert!(at_time(&track, &times, -0.1).is_none());
    }
}
