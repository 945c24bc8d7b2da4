//! The client (version 2 of the wire, its default) against a scripted stand-in daemon written
//! with raw iceoryx2 on the version-2 services (the test kit's `StandIn`): it can drop, duplicate, delay or withhold results, which the real daemon never
//! does on purpose, so the client's loss, duplicate, late and timeout handling can be tested.
//! The client against the real daemon is tested in the root crate (`send_client` of
//! `tests/daemon`).
//!
//! The stand-in answers a touchdown with `cmske_ratio = strike_index` and
//! `kinetic_energy = sequence`, so a test can check which touchdown a result belongs to
//! independently of the client's own matching.

use std::collections::HashSet;
use std::time::{Duration, Instant};

use footstrike_client::{Client, ClientError, Reply, Ticket};
use footstrike_msgs::{Foot, ImpactResultV2, PING_BODY_ID, SourceId, TouchdownState, V2};
use footstrike_testkit::ports::{StandIn, answer_to_v2};
use footstrike_testkit::unique_prefix;

/// What the stand-in does with touchdowns (probes are always answered).
#[derive(Clone, Default)]
struct Script {
    /// Sequence numbers whose result is not published.
    drop: HashSet<u64>,
    /// Sequence numbers whose result is published twice.
    duplicate: HashSet<u64>,
    /// Waits this long before answering each touchdown.
    delay: Duration,
    /// Answers no touchdown at all.
    silent: bool,
}

/// A stand-in daemon that answers by `script`: `cmske_ratio = strike_index` and
/// `kinetic_energy = sequence`.
fn start_echo(prefix: &str, script: Script) -> StandIn {
    StandIn::start_on::<V2>(prefix, move |s| {
        if script.silent || script.drop.contains(&s.sequence) {
            return vec![];
        }
        std::thread::sleep(script.delay);
        let r = ImpactResultV2 {
            cmske_ratio: s.strike_index,
            kinetic_energy: s.sequence as f64,
            ..answer_to_v2(s)
        };
        if script.duplicate.contains(&s.sequence) {
            vec![r, r]
        } else {
            vec![r]
        }
    })
}

fn touchdown(strike_index: f64) -> TouchdownState {
    TouchdownState::new(
        SourceId::default(),
        0,
        strike_index,
        [0.0, 0.0, 0.1, 0.2, 0.3],
        [1.0, -1.0, 0.0, 0.0, 0.0],
    )
}

const T: Duration = Duration::from_secs(5);

#[test]
fn no_daemon_means_not_reachable_after_the_timeout() {
    let p = unique_prefix("none");
    let start = Instant::now();
    let err = Client::builder(&p)
        .ready_timeout(Duration::from_millis(300))
        .connect()
        .unwrap_err();
    let waited = start.elapsed();
    assert!(
        matches!(&err, ClientError::NotReachable { prefix, .. } if *prefix == p),
        "{err:?}"
    );
    assert!(
        waited >= Duration::from_millis(300) && waited < Duration::from_secs(3),
        "{waited:?}"
    );
    assert!(err.to_string().contains(&p), "{err}");
}

#[test]
fn nothing_is_sent_before_the_handshake() {
    let p = unique_prefix("not-ready");
    let mut client = Client::builder(&p).open().unwrap();
    assert!(!client.is_ready());
    assert_eq!(client.submit(touchdown(0.1)), Err(ClientError::NotReady));
    assert_eq!(client.stats().submitted, 0);
    // A stand-in daemon appears later; the handshake then succeeds.
    let echo = start_echo(&p, Script::default());
    client.wait_ready(T).unwrap();
    let r = client.evaluate(touchdown(0.25), T).unwrap();
    assert_eq!(r.cmske_ratio, 0.25);
    echo.stop();
}

#[test]
fn evaluate_matches_source_and_sequence() {
    let p = unique_prefix("evaluate");
    let echo = start_echo(&p, Script::default());
    let source = SourceId::new(42, 7, Foot::Right);
    let mut client = Client::builder(&p).source(source).connect().unwrap();
    for (i, s) in [0.0, 0.5, 1.0].into_iter().enumerate() {
        let r = client.evaluate(touchdown(s), T).unwrap();
        assert_eq!((r.source, r.sequence), (source, i as u64));
        assert_eq!((r.cmske_ratio, r.kinetic_energy), (s, i as f64));
    }
    assert_eq!(client.in_flight(), 0);
    assert_eq!(client.stats().results, 3);
    echo.stop();
}

#[test]
fn pipelined_results_arrive_in_order_and_none_is_lost() {
    let p = unique_prefix("pipelined");
    let echo = start_echo(&p, Script::default());
    let mut client = Client::builder(&p).max_in_flight(64).connect().unwrap();
    let n = 5000u64;
    let mut sent = 0u64;
    let mut got = Vec::new();
    while got.len() < n as usize {
        while sent < n && client.in_flight() < client.max_in_flight() {
            let t = client.submit(touchdown(sent as f64 / n as f64)).unwrap();
            assert_eq!(t.sequence, sent);
            sent += 1;
        }
        match client.recv_timeout(T).unwrap() {
            Reply::Result(r) => got.push(r),
            other => panic!("{other:?}"),
        }
    }
    for (i, r) in got.iter().enumerate() {
        assert_eq!(r.sequence, i as u64);
        assert_eq!(r.kinetic_energy, i as f64);
        assert_eq!(r.cmske_ratio, i as f64 / n as f64);
    }
    assert_eq!(client.try_recv().unwrap(), None);
    let stats = client.stats();
    assert_eq!((stats.submitted, stats.results, stats.lost), (n, n, 0));
    echo.stop();
}

#[test]
fn the_in_flight_limit_is_enforced() {
    let p = unique_prefix("limit");
    let echo = start_echo(
        &p,
        Script {
            silent: true,
            ..Script::default()
        },
    );
    let mut client = Client::builder(&p).max_in_flight(3).connect().unwrap();
    for _ in 0..3 {
        client.submit(touchdown(0.1)).unwrap();
    }
    assert_eq!(
        client.submit(touchdown(0.1)),
        Err(ClientError::InFlightLimit { limit: 3 })
    );
    assert_eq!(client.stats().submitted, 3);
    assert_eq!(client.next_sequence(), 3);
    echo.stop();
}

#[test]
fn a_skipped_result_is_reported_lost_before_the_next_one() {
    let p = unique_prefix("lost");
    let echo = start_echo(
        &p,
        Script {
            drop: [2].into(),
            ..Script::default()
        },
    );
    let mut client = Client::connect(&p).unwrap();
    let source = client.source();
    for i in 0..4 {
        client.submit(touchdown(i as f64 / 4.0)).unwrap();
    }
    let mut replies = Vec::new();
    while replies.len() < 4 {
        replies.push(client.recv_timeout(T).unwrap());
    }
    let seqs: Vec<(u64, bool)> = replies
        .iter()
        .map(|r| (r.ticket().sequence, matches!(r, Reply::Lost(_))))
        .collect();
    assert_eq!(seqs, vec![(0, false), (1, false), (2, true), (3, false)]);
    assert_eq!(
        replies[2],
        Reply::Lost(Ticket {
            source,
            sequence: 2
        })
    );
    assert_eq!(client.in_flight(), 0);
    assert_eq!(client.stats().lost, 1);
    // evaluate() returns its own result and leaves the loss it revealed for try_recv.
    echo.stop();
    let echo = start_echo(
        &p,
        Script {
            drop: [4].into(),
            ..Script::default()
        },
    );
    client.wait_ready(T).unwrap();
    client.submit(touchdown(0.0)).unwrap(); // sequence 4: dropped
    let r = client.evaluate(touchdown(0.75), T).unwrap();
    assert_eq!((r.sequence, r.cmske_ratio), (5, 0.75));
    assert_eq!(
        client.try_recv().unwrap(),
        Some(Reply::Lost(Ticket {
            source,
            sequence: 4
        }))
    );
    assert_eq!(client.try_recv().unwrap(), None);
    echo.stop();
}

#[test]
fn duplicates_are_told_apart_and_other_clients_results_never_arrive() {
    let p = unique_prefix("duplicates");
    let echo = start_echo(
        &p,
        Script {
            duplicate: [1].into(),
            ..Script::default()
        },
    );
    let mut a = Client::builder(&p)
        .source(SourceId::new(1, 0, Foot::Left))
        .connect()
        .unwrap();
    let mut b = Client::builder(&p)
        .source(SourceId::new(2, 0, Foot::Left))
        .connect()
        .unwrap();
    for i in 0..3 {
        a.submit(touchdown(0.1 * i as f64)).unwrap();
    }
    let mut from_a = Vec::new();
    while from_a.len() < 4 {
        from_a.push(a.recv_timeout(T).unwrap());
    }
    assert!(matches!(&from_a[0], Reply::Result(r) if r.sequence == 0));
    assert!(matches!(&from_a[1], Reply::Result(r) if r.sequence == 1));
    assert!(matches!(&from_a[2], Reply::Duplicate(r) if r.sequence == 1));
    assert!(matches!(&from_a[3], Reply::Result(r) if r.sequence == 2));
    assert_eq!(a.stats().duplicates, 1);
    // b never received any of a's results: each client has a result service of its own.
    let r = b.evaluate(touchdown(0.9), T).unwrap();
    assert_eq!((r.source, r.sequence, r.cmske_ratio), (b.source(), 0, 0.9));
    assert_eq!(b.try_recv().unwrap(), None);
    assert_eq!(b.stats().foreign, 0);
    assert_ne!(a.client_id(), b.client_id());
    echo.stop();
}

#[test]
fn a_result_after_the_timeout_comes_back_late() {
    let p = unique_prefix("late");
    let echo = start_echo(
        &p,
        Script {
            // Long enough that a client overshooting its timeout on a loaded machine is
            // still told apart from one that waited for the answer.
            delay: Duration::from_millis(2000),
            ..Script::default()
        },
    );
    let mut client = Client::connect(&p).unwrap();
    let start = Instant::now();
    let timeout = Duration::from_millis(100);
    assert_eq!(
        client.evaluate(touchdown(0.3), timeout),
        Err(ClientError::Timeout { timeout })
    );
    let waited = start.elapsed();
    assert!(
        waited >= timeout && waited < Duration::from_millis(1900),
        "{waited:?}"
    );
    assert_eq!(
        client.in_flight(),
        0,
        "a given-up touchdown is not in flight"
    );
    match client.recv_timeout(T).unwrap() {
        Reply::Late(r) => assert_eq!((r.sequence, r.cmske_ratio), (0, 0.3)),
        other => panic!("{other:?}"),
    }
    assert_eq!(client.stats().late, 1);
    echo.stop();
}

#[test]
fn recv_timeout_returns_after_its_timeout_when_nothing_comes() {
    let p = unique_prefix("recv-timeout");
    let echo = start_echo(
        &p,
        Script {
            silent: true,
            ..Script::default()
        },
    );
    let mut client = Client::connect(&p).unwrap();
    client.submit(touchdown(0.5)).unwrap();
    let timeout = Duration::from_millis(200);
    let start = Instant::now();
    assert_eq!(
        client.recv_timeout(timeout),
        Err(ClientError::Timeout { timeout })
    );
    let waited = start.elapsed();
    assert!(
        waited >= timeout && waited < Duration::from_secs(2),
        "{waited:?}"
    );
    assert_eq!(client.try_recv().unwrap(), None);
    assert_eq!(client.in_flight(), 1);
    echo.stop();
}

#[test]
fn caller_numbering_and_bad_requests() {
    let p = unique_prefix("raw");
    // Slow answers, so the first touchdown is surely still in flight when it is repeated.
    let echo = start_echo(
        &p,
        Script {
            delay: Duration::from_millis(300),
            ..Script::default()
        },
    );
    let mut client = Client::connect(&p).unwrap();
    let source = SourceId::new(9, 1, Foot::Left);
    let mut s = touchdown(0.7);
    s.source = source;
    s.sequence = 1000;
    let t = client.submit_raw(s).unwrap();
    assert_eq!(
        client.submit_raw(s),
        Err(ClientError::SequenceInFlight(t)),
        "the same ticket twice in flight is refused"
    );
    match client.recv_timeout(T).unwrap() {
        Reply::Result(r) => assert_eq!((r.source, r.sequence, r.cmske_ratio), (source, 1000, 0.7)),
        other => panic!("{other:?}"),
    }
    let mut probe = touchdown(0.0);
    probe.body_id = PING_BODY_ID;
    assert_eq!(client.submit(probe), Err(ClientError::ReservedBodyId));
    echo.stop();
}

#[test]
fn a_vanished_daemon_is_reported() {
    let p = unique_prefix("vanished");
    let echo = start_echo(&p, Script::default());
    let mut client = Client::connect(&p).unwrap();
    client.evaluate(touchdown(0.1), T).unwrap();
    echo.stop();
    assert_eq!(
        client.submit(touchdown(0.1)),
        Err(ClientError::Disconnected)
    );
    assert!(!client.is_ready());
    assert_eq!(client.in_flight(), 0);
    // Still no daemon: refused again, explicitly, while the submit re-probes for a new one
    // (`reliability_restart` in the root crate's `tests/daemon` checks that it resumes once
    // one answers).
    assert_eq!(
        client.submit(touchdown(0.1)),
        Err(ClientError::Disconnected)
    );
    assert_eq!(client.in_flight(), 0);
    assert!(client.stats().probes >= 2, "the submit re-ran the probe");
}

#[test]
fn an_invalid_prefix_is_a_clear_error() {
    let err = Client::builder(&"x".repeat(300)).open().unwrap_err();
    assert!(matches!(err, ClientError::InvalidPrefix { .. }), "{err:?}");
}

#[test]
fn timeouts_up_to_duration_max_are_waited_without_a_panic() {
    let p = unique_prefix("max-timeout");
    let echo = start_echo(&p, Script::default());
    let mut client = Client::builder(&p)
        .ready_timeout(Duration::MAX)
        .connect()
        .expect("connects with an unbounded ready timeout");
    let r = client
        .evaluate(touchdown(0.4), Duration::MAX)
        .expect("evaluate with Duration::MAX");
    assert_eq!(r.cmske_ratio, 0.4);
    client.submit(touchdown(0.6)).unwrap();
    match client.recv_timeout(Duration::MAX).unwrap() {
        Reply::Result(r) => assert_eq!(r.cmske_ratio, 0.6),
        other => panic!("{other:?}"),
    }
    echo.stop();
}
