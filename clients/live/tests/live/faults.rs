//! What a capture and the network do wrong: frames lost, a marker that vanishes and comes
//! back, frame numbers that restart, a connection that drops (and comes back, or not), a
//! malformed data packet, a header that breaks the framing, a protocol version QTM refuses.
//! Each ends in a clear error or a reconnect; every touchdown found gets a result or an
//! error line.

use std::time::Duration;

use footstrike_live::qtm::client::QtmError;
use footstrike_live::qtm::command::Version;
use footstrike_live::qtm::server::{Faults, ServerOptions};
use footstrike_live::session::LiveError;
use footstrike_msgs::Foot;
use footstrike_replay::plan::Item;
use footstrike_replay::replay::Outcome;

use crate::equivalence::compare;
use crate::util::*;

const TRIAL: &str = "opensim-rajagopal-running/run4.toml";

fn with(faults: Faults) -> ServerOptions {
    ServerOptions {
        faults,
        ..ServerOptions::default()
    }
}

fn times(items: &[Item]) -> Vec<(Option<f64>, Foot)> {
    items.iter().map(|i| (i.time_s, i.foot)).collect()
}

#[test]
fn at_the_recorded_timing_lost_frames_and_a_vanished_heel_leave_the_other_touchdowns_equal() {
    let (manifest, rec) = recording(TRIAL);
    let (trial, reference) = reference(&manifest, &rec);
    // RCAL (the right heel, in no cluster) unseen for 0.3 s around the right touchdown at
    // 0.868 s; three frames lost in a swing phase (1.73-1.75 s).
    let heel = rec.params.labels.iter().position(|l| l == "RCAL").unwrap();
    assert!(rec.frames[63].markers.as_ref().unwrap()[heel][0].is_finite());
    let faults = Faults {
        drop: vec![(150, 3)],
        vanish: vec![("RCAL".into(), 55, 30)],
        ..Faults::default()
    };
    let (seen, _) = crate::util::reference(&manifest, &as_seen(&rec, &faults));
    let (_daemon, prefix) = daemon("live-faults-lost");
    // At the recorded timing, as QTM sends a capture.
    let srv = server(
        &rec,
        ServerOptions {
            realtime: true,
            ..with(faults)
        },
    );
    let (run, _) = live(TRIAL, &options(&srv.addr, &prefix));
    let run = run.unwrap();
    assert_eq!(run.missing_frames, 3);
    assert_eq!(
        times(&run.items),
        times(&reference),
        "no touchdown lost or added"
    );
    let hit = run
        .items
        .iter()
        .position(|i| i.foot == Foot::Right && (i.time_s.unwrap() - 0.868).abs() < 0.01)
        .expect("the right touchdown at 0.868 s");
    let err = run.items[hit].state.as_ref().unwrap_err();
    assert!(err.contains("RCAL"), "{err}");
    assert!(matches!(&run.outcomes[hit], Outcome::Error(e) if e.contains("RCAL")));
    let keep: Vec<usize> = (0..run.items.len()).filter(|&i| i != hit).collect();
    let pick = |v: &[Item]| keep.iter().map(|&i| v[i].clone()).collect::<Vec<_>>();
    let outcomes: Vec<Outcome> = keep.iter().map(|&i| run.outcomes[i].clone()).collect();
    let windows: Vec<_> = keep.iter().map(|&i| run.windows[i].clone()).collect();
    compare(
        &trial,
        &seen,
        &pick(&run.items),
        &outcomes,
        &windows,
        &pick(&reference),
    );
}

#[test]
fn a_restart_of_frame_numbers_starts_a_new_capture() {
    let (manifest, rec) = recording(TRIAL);
    let (_, reference) = reference(&manifest, &rec);
    let at = 250;
    let t_restart = rec.frames[at].timestamp_us as f64 * 1e-6;
    let (_daemon, prefix) = daemon("live-faults-restart");
    let srv = server(
        &rec,
        with(Faults {
            restart_at: Some(at),
            ..Faults::default()
        }),
    );
    let (run, _) = live(TRIAL, &options(&srv.addr, &prefix));
    let run = run.unwrap();
    assert_eq!(run.captures, 2);
    assert_eq!(run.outcomes.len(), run.items.len());
    // Before the restart: the reference's touchdowns. After: those that start after it, on
    // the new capture's clock (the contact under way at the restart is not one: its onset
    // is in the old capture).
    let before: Vec<&Item> = reference
        .iter()
        .filter(|r| r.time_s.unwrap() < t_restart)
        .collect();
    let after: Vec<&Item> = reference
        .iter()
        .filter(|r| r.time_s.unwrap() > t_restart + 0.1)
        .collect();
    assert_eq!(
        run.items.len(),
        before.len() + after.len(),
        "{:?}",
        times(&run.items)
    );
    for (l, r) in run.items.iter().zip(before.iter().chain(&after)) {
        let shift = if r.time_s.unwrap() < t_restart {
            0.0
        } else {
            t_restart
        };
        assert_eq!(l.foot, r.foot);
        assert!((l.time_s.unwrap() - (r.time_s.unwrap() - shift)).abs() < 2e-6);
        let (ls, rs) = (l.state.as_ref().unwrap(), r.state.as_ref().unwrap());
        for k in [0, 2, 3, 4] {
            assert!((ls.q[k] - rs.q[k]).abs() < 1e-9, "{ls:?} {rs:?}");
            assert!((ls.qdot[k] - rs.qdot[k]).abs() < 1e-6, "{ls:?} {rs:?}");
        }
        assert!((ls.strike_index - rs.strike_index).abs() < 1e-9);
    }
    for o in &run.outcomes {
        assert!(matches!(o, Outcome::Result(r) if r.is_ok()), "{o:?}");
    }
}

#[test]
fn dropped_connections_are_reconnected_and_nothing_is_lost() {
    let (manifest, rec) = recording(TRIAL);
    let (trial, reference) = reference(&manifest, &rec);
    let (_daemon, prefix) = daemon("live-faults-reconnect");
    let srv = server(
        &rec,
        with(Faults {
            disconnect_at: vec![100, 300],
            ..Faults::default()
        }),
    );
    let (run, _) = live(TRIAL, &options(&srv.addr, &prefix));
    let run = run.unwrap();
    assert_eq!(run.reconnects, 2);
    assert_eq!((run.captures, run.missing_frames), (1, 0));
    compare(
        &trial,
        &trial,
        &run.items,
        &run.outcomes,
        &run.windows,
        &reference,
    );
}

#[test]
fn a_malformed_packet_is_skipped_and_a_broken_header_reconnects() {
    let (manifest, rec) = recording(TRIAL);
    let (trial, reference) = reference(&manifest, &rec);
    let (_daemon, prefix) = daemon("live-faults-malformed");
    let faults = Faults {
        malformed_at: vec![120],
        bad_header_at: vec![320],
        ..Faults::default()
    };
    let (seen, _) = crate::util::reference(&manifest, &as_seen(&rec, &faults));
    let srv = server(&rec, with(faults));
    let (run, _) = live(TRIAL, &options(&srv.addr, &prefix));
    let run = run.unwrap();
    assert_eq!(run.skipped_packets, 1);
    assert_eq!(run.reconnects, 1);
    // The malformed packet came beside the frames: none is missing.
    assert_eq!(run.missing_frames, 0);
    compare(
        &trial,
        &seen,
        &run.items,
        &run.outcomes,
        &run.windows,
        &reference,
    );
}

#[test]
fn a_protocol_version_qtm_refuses_is_a_clear_error() {
    let (_, rec) = recording(TRIAL);
    let (_daemon, prefix) = daemon("live-faults-version");
    let srv = server(
        &rec,
        ServerOptions {
            max_version: Version {
                major: 1,
                minor: 10,
            },
            ..ServerOptions::default()
        },
    );
    let (run, _) = live(TRIAL, &options(&srv.addr, &prefix));
    let err = run.expect_err("QTM refuses 1.24");
    assert!(
        matches!(
            &err,
            LiveError::Qtm {
                source: QtmError::Version { .. },
                ..
            }
        ),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.contains("1.24") && text.contains("Version NOT supported"),
        "{text}"
    );
}

#[test]
fn qtm_gone_for_good_ends_the_run_with_every_touchdown_answered() {
    let (manifest, rec) = recording(TRIAL);
    let (trial, reference) = reference(&manifest, &rec);
    let quit = 280;
    let t_quit = rec.frames[quit].timestamp_us as f64 * 1e-6;
    let (_daemon, prefix) = daemon("live-faults-gone");
    let srv = server(
        &rec,
        with(Faults {
            quit_at: Some(quit),
            ..Faults::default()
        }),
    );
    let mut opts = options(&srv.addr, &prefix);
    opts.reconnect = Duration::from_secs(1);
    let (run, _) = live(TRIAL, &opts);
    let run = run.unwrap();
    assert!(!run.stopped);
    let why = run.gave_up.as_deref().expect("it gave up");
    assert!(why.contains("did not come back"), "{why}");
    assert_eq!(run.outcomes.len(), run.items.len());
    let done: Vec<Item> = reference
        .iter()
        .filter(|r| r.time_s.unwrap() < t_quit - 0.1)
        .cloned()
        .collect();
    assert!(run.items.len() >= done.len());
    let n = done.len();
    compare(
        &trial,
        &trial,
        &run.items[..n],
        &run.outcomes[..n],
        &run.windows[..n],
        &done,
    );
    // A touchdown cut off by the end is still built (from what arrived) and answered.
    for (it, o) in run.items[n..].iter().zip(&run.outcomes[n..]) {
        assert!(it.time_s.unwrap() < t_quit, "{it:?}");
        assert!(matches!(o, Outcome::Result(_) | Outcome::Error(_)));
    }
}
