//! A live run equals the replay of the same stream: the same touchdowns (times, feet, order),
//! the same states, each answered by the daemon with the model's result for the state sent.
//! What causality changes is checked exactly: `y_A`, whose floor level comes from the
//! touchdown's window of the capture instead of the whole trial, is the replay's shifted by
//! the difference of the two floor levels (its rate `qdot[1]` differs in the last bits only);
//! the states of touchdowns whose frames had markers filled (the window's frames only) are
//! within bounds. The stream itself (float32 millimetres, microsecond timestamps) is compared
//! with the files' own replay.

use footstrike::evaluation::impact_result;
use footstrike::model::Body;
use footstrike_live::online::Online;
use footstrike_live::qtm::server::ServerOptions;
use footstrike_msgs::Foot;
use footstrike_replay::manifest::DetectionMethod;
use footstrike_replay::plan::{Item, from_trial};
use footstrike_replay::replay::Outcome;
use footstrike_replay::scaling::scaled_body;
use footstrike_replay::trial::{Calibration, Trial};
use std::ops::Range;

use crate::util::*;

fn state(it: &Item) -> &footstrike_msgs::TouchdownState {
    it.state.as_ref().unwrap_or_else(|e| panic!("{e}"))
}

/// The toe's floor level of `foot` over `frames` of `trial`: the 2nd percentile of its height,
/// as the replay computes it over a whole trial.
fn toe_floor(trial: &Trial, foot: Foot, frames: Range<usize>) -> f64 {
    let up = trial.plane.up;
    let leg = trial.leg(foot).expect("the foot's landmarks");
    let mut v: Vec<f64> = leg.toe[frames]
        .iter()
        .flatten()
        .map(|p| p.dot(&up))
        .collect();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * 0.02).round() as usize]
}

/// Compares a live run with the reference (`trial`: the replay's trial of the whole stream;
/// `seen`: the trial of the stream as the live client received it, frames lost and markers
/// hidden included); returns the largest |Δ y_A|.
///
/// Where no marker was filled, every state equals the replay's except `y_A`, which is the
/// replay's shifted by the difference of the toe's floor levels (over the touchdown's window
/// of what was received, over the whole trial): checked to 1e-9 m.
pub(crate) fn compare(
    trial: &Trial,
    seen: &Trial,
    live: &[Item],
    outcomes: &[Outcome],
    windows: &[Range<usize>],
    reference: &[Item],
) -> f64 {
    assert_eq!(
        live.iter().map(|i| (i.time_s, i.foot)).collect::<Vec<_>>(),
        reference
            .iter()
            .map(|i| (i.time_s, i.foot))
            .collect::<Vec<_>>(),
        "the same touchdowns, in the same order"
    );
    assert_eq!(windows.len(), live.len());
    // The live client registers the subject's scaled body with the daemon, as the replay does.
    let subject = &trial.manifest.manifest.subject;
    let body = Body::new(scaled_body(subject.mass_kg, subject.height_m).unwrap()).unwrap();
    assert_ne!(
        body.params(),
        Body::table_1().params(),
        "a body of the subject's own"
    );
    let mut worst_y = 0.0f64;
    for (((l, o), r), w) in live.iter().zip(outcomes).zip(reference).zip(windows) {
        assert_eq!(l.id, r.id);
        let (ls, rs) = (state(l), state(r));
        let dy = (ls.q[1] - rs.q[1]).abs();
        worst_y = worst_y.max(dy);
        assert!(!w.is_empty() && w.end <= trial.markers.times.len(), "{w:?}");
        if r.filled.is_empty() && l.filled.is_empty() {
            for k in [0, 2, 3, 4] {
                assert_eq!(ls.q[k], rs.q[k], "q[{k}] of touchdown {}", l.id);
            }
            let all = 0..trial.markers.times.len();
            let shift = toe_floor(trial, l.foot, all) - toe_floor(seen, l.foot, w.clone());
            assert!(
                (ls.q[1] - (rs.q[1] + shift)).abs() < 1e-9,
                "y_A of touchdown {}: live {} replay {} floor shift {shift}",
                l.id,
                ls.q[1],
                rs.q[1]
            );
            for k in [0, 2, 3, 4] {
                assert_eq!(ls.qdot[k], rs.qdot[k], "qdot[{k}] of touchdown {}", l.id);
            }
            // y_A's floor is a constant of the fit: its slope only rounds differently.
            assert!((ls.qdot[1] - rs.qdot[1]).abs() < 1e-9, "touchdown {}", l.id);
            assert_eq!(ls.strike_index, rs.strike_index, "touchdown {}", l.id);
            assert_eq!(l.strike, r.strike);
            assert_eq!(l.strike_source, r.strike_source);
        } else {
            for k in 0..5 {
                assert!((ls.qdot[k] - rs.qdot[k]).abs() < 0.05, "{:?} {:?}", ls, rs);
            }
            assert!((ls.strike_index - rs.strike_index).abs() < 0.02);
        }
        // The daemon answered the state that was sent with the model's result.
        let Outcome::Result(res) = o else {
            panic!("touchdown {} has no result: {o:?}", l.id)
        };
        assert!(res.is_ok(), "{res:?}");
        let local = impact_result(ls, Some(&body), 0);
        assert_eq!(res.cmske_ratio, local.cmske_ratio);
        assert_eq!(res.effective_mass, local.effective_mass);
        assert_eq!(res.source.foot(), l.foot);
    }
    worst_y
}

fn equivalence(rel: &str, expect_at_least: usize) {
    let (manifest, rec) = recording(rel);
    let (trial, reference) = reference(&manifest, &rec);
    assert!(reference.len() >= expect_at_least, "{}", reference.len());
    let (_daemon, prefix) = daemon("live-equivalence");
    let srv = server(&rec, ServerOptions::default());
    let (run, table) = live(rel, &options(&srv.addr, &prefix));
    let run = run.unwrap();
    assert!(run.stopped && run.gave_up.is_none());
    assert_eq!(
        (run.reconnects, run.captures, run.missing_frames),
        (0, 1, 0)
    );
    let dy = compare(
        &trial,
        &trial,
        &run.items,
        &run.outcomes,
        &run.windows,
        &reference,
    );
    eprintln!(
        "{rel}: {} touchdowns, max |dy_A| = {dy:.2e} m",
        run.items.len()
    );
    // One table row per touchdown, printed as they came.
    let rows = table
        .lines()
        .filter(|l| l.contains(" left ") || l.contains(" right "))
        .filter(|l| !l.starts_with("left") && !l.starts_with("right"))
        .count();
    assert_eq!(rows, run.items.len(), "{table}");

    // The stream against the files: the same touchdowns, states within the float32
    // millimetres' rounding. QTM numbers force samples on the plate's rate: a file whose
    // plate times are off that grid (Hamner's, rounded to the millisecond) streams its
    // samples at the grid's times, so its touchdowns move by at most the largest offset
    // (checked), and their states by what the fit makes of that shift (bounded below).
    let files_trial = Trial::load(&gait(rel)).unwrap();
    let off_grid = files_trial
        .plates
        .iter()
        .flat_map(|p| {
            p.times
                .iter()
                .map(|&t| (t - (t * p.rate_hz).round() / p.rate_hz).abs())
        })
        .fold(0.0f64, f64::max);
    let files = from_trial(&files_trial);
    assert_eq!(files.len(), reference.len());
    let (mut moved, mut worst_q, mut worst_qdot, mut worst_si) = (0, 0.0f64, 0.0f64, 0.0f64);
    for (f, r) in files.iter().zip(&reference) {
        assert_eq!(f.foot, r.foot);
        let dt = (f.time_s.unwrap() - r.time_s.unwrap()).abs();
        assert!(
            dt <= off_grid + 2e-6,
            "{dt} s, plate times off grid by {off_grid} s"
        );
        let (fs, rs) = (state(f), state(r));
        moved += usize::from(dt >= 2e-6);
        // On the grid, the same samples at the same times.
        let exact = off_grid < 1e-9;
        let (tq, tqdot, tsi) = if exact {
            (1e-4, 1e-2, 1e-3)
        } else {
            (QT, QDT, SIT)
        };
        for k in 0..5 {
            worst_q = worst_q.max((fs.q[k] - rs.q[k]).abs());
            worst_qdot = worst_qdot.max((fs.qdot[k] - rs.qdot[k]).abs());
            assert!((fs.q[k] - rs.q[k]).abs() < tq, "q {dt} {fs:?} {rs:?}");
            assert!(
                (fs.qdot[k] - rs.qdot[k]).abs() < tqdot,
                "qdot {dt} {fs:?} {rs:?}"
            );
        }
        worst_si = worst_si.max((fs.strike_index - rs.strike_index).abs());
        assert!(
            (fs.strike_index - rs.strike_index).abs() < tsi,
            "{dt} {fs:?} {rs:?}"
        );
    }
    eprintln!(
        "{rel}: files against stream: plate times off grid by {off_grid:.1e} s, {moved} touchdowns moved, max |dq| {worst_q:.1e}, max |dqdot| {worst_qdot:.1e}, max |d strike index| {worst_si:.1e}"
    );
}

/// Bounds for a file whose plate times are off the grid (measured on Hamner's, rounded to the
/// millisecond at 60 Hz: |dq| 7.7e-3, |dqdot| 0.68, |d strike index| 3.4e-3): a touchdown on
/// a frame's instant can find that frame on the other side of contact in the stream than in
/// the file, which moves the one-sided velocity fit by a frame. `q` (m, rad), `qdot` (m/s,
/// rad/s), strike index.
const QT: f64 = 0.02;
const QDT: f64 = 1.5;
const SIT: f64 = 0.01;

#[test]
fn live_equals_the_replay_rajagopal_per_foot_plates() {
    equivalence("opensim-rajagopal-running/run4.toml", 14);
}

#[test]
fn live_equals_the_replay_fukuchi_one_plate_under_both_feet() {
    equivalence("fukuchi2017-running/RBDS001runT25.toml", 70);
}

#[test]
fn live_equals_the_replay_hamner() {
    equivalence("opensim-hamner2010-running/subject02_running.toml", 25);
}

/// The kinematic fallback online (every 0.1 s of capture, over the window) finds the
/// replay's kinematic touchdowns of the whole stream: the same number, feet and order, each
/// within one frame (the floor levels come from the window).
fn kinematic(rel: &str) {
    let (mut manifest, rec) = recording(rel);
    manifest.manifest.detection.method = Some(DetectionMethod::Kinematic);
    let (_, reference) = crate::util::reference(&manifest, &rec);
    assert!(reference.len() > 10);
    let cal = Calibration::load(&manifest);
    let mut on = Online::new(manifest, cal, rec.params.clone(), 10.0).unwrap();
    let mut live = Vec::new();
    for f in &rec.frames {
        live.extend(on.push(f).unwrap());
    }
    live.extend(on.finish());
    assert_eq!(live.len(), reference.len());
    let frame = 1.0 / rec.params.frequency_hz;
    let mut worst = 0.0f64;
    for (l, r) in live.iter().zip(&reference) {
        assert_eq!(l.foot, r.foot);
        let dt = (l.time_s.unwrap() - r.time_s.unwrap()).abs();
        assert!(dt <= frame + 1e-6, "{dt} s at {:?}", r.time_s);
        worst = worst.max(dt);
        assert!(l.state.is_ok() == r.state.is_ok());
    }
    eprintln!(
        "{rel}: {} kinematic touchdowns, max |dt| {:.2} ms",
        live.len(),
        worst * 1e3
    );
}

#[test]
fn the_kinematic_fallback_online_finds_the_replays_touchdowns() {
    kinematic("opensim-rajagopal-running/run4.toml");
    kinematic("fukuchi2017-running/RBDS001runT25.toml");
}
