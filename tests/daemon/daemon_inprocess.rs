//! The daemon on a thread of the test process against raw iceoryx2 clients, each test on its
//! own service prefix.

use std::time::Duration;

use footstrike::model::{Body, BodyParameters, Touchdown, evaluate};
use footstrike::service::{Daemon, DaemonConfig, RunningDaemon};
use footstrike_msgs::{Foot, ImpactResult, SCHEMA_VERSION, SourceId, StatusCode, TouchdownState};
use footstrike_testkit::ports::{
    RawClient, assert_numbers_equal_model, is_pong, source, touchdown,
};
use footstrike_testkit::unique_prefix;

const LONG: Duration = Duration::from_secs(60);

fn spawn(config: DaemonConfig) -> RunningDaemon {
    Daemon::spawn(config).expect("daemon starts")
}

fn connect(prefix: &str, src: SourceId) -> RawClient {
    let client = RawClient::connect(prefix);
    assert!(
        client.ping(src, Duration::from_secs(10)),
        "no pong from the daemon"
    );
    client
}

/// Asserts that `r` is the model's report for `t` with `body`, field by field, and echoes the
/// touchdown's identity.
fn assert_is_model_result(r: &ImpactResult, t: &TouchdownState, body: &Body) {
    assert_numbers_equal_model(r, t, body);
    assert_eq!(r.version, SCHEMA_VERSION);
    assert_eq!((r.source, r.sequence), (t.source, t.sequence));
    assert_eq!(r.capture_time_ns, t.capture_time_ns);
    assert_eq!(r.body_id, t.body_id);
    assert!(
        r.compute_time_ns > 1_600_000_000_000_000_000,
        "compute time is Unix ns"
    );
}

/// Streams 300 touchdowns of `src` (64 in flight) to the daemon serving `prefix` and asserts
/// that each answer is the model's result for Table 1, that all arrived, and that the daemon
/// evaluated them all when stopped; returns its counters.
fn streams_model_results(
    daemon: RunningDaemon,
    prefix: &str,
    src: SourceId,
) -> footstrike::service::Stats {
    let client = connect(prefix, src);
    let body = Body::table_1();
    let n = 300;
    let mut seen = 0;
    let answered = client.stream(
        src,
        n,
        64,
        LONG,
        |i| touchdown(src, i),
        |r| {
            assert_is_model_result(r, &touchdown(src, r.sequence), &body);
            seen += 1;
        },
    );
    assert_eq!((answered, seen), (n, n));
    let stats = daemon.stop().unwrap();
    assert_eq!((stats.received, stats.evaluated, stats.rejected), (n, n, 0));
    stats
}

#[test]
fn results_equal_the_model() {
    let prefix = unique_prefix("model");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let stats = streams_model_results(daemon, &prefix, source(7));
    assert!(stats.probes >= 1);
}

/// A client of an earlier release, which did not set the subscribers' borrowed samples,
/// created the touchdown service before the daemon started: the daemon opens it with the
/// iceoryx2 default it has (2) and serves every touchdown, in rounds of two per publisher.
#[test]
fn a_touchdown_service_created_without_borrowed_samples_is_served() {
    use footstrike_msgs::ServiceNames;
    use footstrike_msgs::service::ServiceLimits;
    use iceoryx2::prelude::*;
    use iceoryx2::service::port_factory::PortFactory;

    let prefix = unique_prefix("borrow-earlier");
    let node = footstrike_testkit::ports::node();
    let limits = ServiceLimits::TOUCHDOWN;
    let earlier = node
        .service_builder(&ServiceName::new(&ServiceNames::new(&prefix).touchdown).unwrap())
        .publish_subscribe::<TouchdownState>()
        .max_publishers(limits.max_publishers)
        .max_subscribers(limits.max_subscribers)
        .subscriber_max_buffer_size(limits.subscriber_buffer)
        .max_nodes(limits.max_nodes)
        .history_size(0)
        .enable_safe_overflow(false)
        .create()
        .expect("the service as an earlier client creates it");
    assert_eq!(earlier.static_config().subscriber_max_borrowed_samples(), 2);

    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    streams_model_results(daemon, &prefix, source(8));
}

#[test]
fn hundred_thousand_touchdowns_from_one_publisher_none_lost() {
    let prefix = unique_prefix("100k");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let src = source(1);
    let client = connect(&prefix, src);
    const N: u64 = 100_000;
    let mut answered_once = vec![false; N as usize];
    let mut duplicates = 0;
    let base = touchdown(src, 0);
    let answered = client.stream(
        src,
        N,
        512,
        LONG,
        |i| TouchdownState {
            sequence: i,
            ..base
        },
        |r| {
            assert_eq!(r.status_code(), Some(StatusCode::Ok));
            let slot = &mut answered_once[r.sequence as usize];
            duplicates += u64::from(*slot);
            *slot = true;
        },
    );
    assert_eq!(duplicates, 0, "a touchdown was answered twice");
    assert_eq!(answered, N);
    assert!(
        answered_once.iter().all(|&a| a),
        "a sequence was never answered"
    );
    let stats = daemon.stop().unwrap();
    assert_eq!(stats.received, N);
    assert_eq!(stats.published, N + stats.probes);
    assert_eq!((stats.dropped, stats.publish_failures), (0, 0));
    assert_eq!(stats.sources[&src].gaps, 0);
}

#[test]
fn several_publishers_at_once_every_result_routed_to_its_source() {
    let prefix = unique_prefix("many");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    const PUBLISHERS: u32 = 4;
    const N: u64 = 3_000;
    let threads: Vec<_> = (0..PUBLISHERS)
        .map(|p| {
            let prefix = prefix.clone();
            std::thread::spawn(move || {
                let src = SourceId::new(100 + p, p as u16, Foot::Right);
                let client = connect(&prefix, src);
                let body = Body::table_1();
                let mut got = vec![0u32; N as usize];
                let answered = client.stream(
                    src,
                    N,
                    128,
                    LONG,
                    |i| touchdown(src, i),
                    |r| {
                        // The numbers are those of this source's own touchdown `sequence`.
                        assert_is_model_result(r, &touchdown(src, r.sequence), &body);
                        got[r.sequence as usize] += 1;
                    },
                );
                assert_eq!(answered, N);
                assert!(got.iter().all(|&c| c == 1), "source {src}: lost or doubled");
            })
        })
        .collect();
    for t in threads {
        t.join().expect("publisher thread");
    }
    let stats = daemon.stop().unwrap();
    assert_eq!(stats.received, u64::from(PUBLISHERS) * N);
    assert_eq!(stats.sources.len(), PUBLISHERS as usize);
    for s in stats.sources.values() {
        assert_eq!((s.received, s.gaps), (N, 0));
    }
}

#[test]
fn bad_messages_get_their_error_while_good_ones_still_flow() {
    let prefix = unique_prefix("bad");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let src = source(3);
    let client = connect(&prefix, src);
    let good = |seq| touchdown(src, seq);
    // (mutation, expected status, expected error_index, expected error_value (NaN: is NaN))
    type Mutation = fn(&mut TouchdownState);
    let bad: [(Mutation, StatusCode, u32, f64); 8] = [
        (|t| t.version = 99, StatusCode::UnknownVersion, 0, 99.0),
        (|t| t.q[2] = f64::NAN, StatusCode::QNotFinite, 2, f64::NAN),
        (
            |t| t.qdot[4] = f64::INFINITY,
            StatusCode::QdotNotFinite,
            4,
            f64::INFINITY,
        ),
        (
            |t| t.strike_index = 1.5,
            StatusCode::StrikeIndexOutOfRange,
            0,
            1.5,
        ),
        (
            |t| t.strike_index = -0.25,
            StatusCode::StrikeIndexOutOfRange,
            0,
            -0.25,
        ),
        (
            |t| t.strike_index = f64::NAN,
            StatusCode::StrikeIndexNotFinite,
            0,
            f64::NAN,
        ),
        (
            |t| t.body_id = 42,
            StatusCode::UnknownBodyParameters,
            0,
            42.0,
        ),
        (|t| t.qdot = [0.0; 5], StatusCode::ZeroKineticEnergy, 0, 0.0),
    ];
    let mut expected = Vec::new();
    let mut seq = 0;
    for round in 0..3 {
        for (i, (mutate, code, index, value)) in bad.iter().enumerate() {
            let mut t = good(seq);
            mutate(&mut t);
            client.send(&t);
            expected.push((seq, Some((*code, *index, *value))));
            seq += 1;
            client.send(&good(seq));
            expected.push((seq, None));
            seq += 1;
            let _ = (round, i);
        }
    }
    let results = client.collect(src, expected.len(), LONG);
    assert_eq!(results.len(), expected.len());
    let body = Body::table_1();
    for (seq, want) in &expected {
        let r = results
            .iter()
            .find(|r| r.sequence == *seq)
            .unwrap_or_else(|| panic!("no result for sequence {seq}"));
        match want {
            None => assert_is_model_result(r, &good(*seq), &body),
            Some((code, index, value)) => {
                assert_eq!(r.status_code(), Some(*code), "sequence {seq}");
                assert_eq!(r.error_index, *index, "sequence {seq}");
                if value.is_nan() {
                    assert!(r.error_value.is_nan());
                } else {
                    assert_eq!(r.error_value, *value, "sequence {seq}");
                }
                assert_eq!((r.cmske, r.qdot_plus), (0.0, [0.0; 5]));
            }
        }
    }
    let stats = daemon.stop().unwrap();
    assert_eq!(stats.rejected, 3 * bad.len() as u64);
    assert_eq!(stats.evaluated, 3 * bad.len() as u64);
    assert_eq!(
        stats.rejected_by_code[StatusCode::StrikeIndexOutOfRange as usize],
        6
    );
    assert_eq!(
        stats.rejected_by_code[StatusCode::UnknownVersion as usize],
        3
    );
}

#[test]
fn readiness_probe_gets_pong_and_is_not_a_touchdown() {
    let prefix = unique_prefix("probe");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let src = source(9);
    let client = RawClient::connect(&prefix);
    assert!(client.ping(src, Duration::from_secs(10)));
    let stats = daemon.stop().unwrap();
    assert!(stats.probes >= 1);
    assert_eq!((stats.received, stats.evaluated, stats.rejected), (0, 0, 0));
    assert!(stats.sources.is_empty());
    assert_eq!(stats.published, stats.probes);
}

#[test]
fn named_body_sets_from_the_config() {
    let prefix = unique_prefix("bodies");
    let mut config = DaemonConfig::from_toml_str(&format!(
        "prefix = \"{prefix}\"\n[body.0]\nm_b = 62.0\n[body.3]\nname = \"heavy\"\nm_b = 80.0\nl_t = 0.45\n"
    ))
    .unwrap();
    config.stats_interval = Duration::from_millis(200);
    let daemon = spawn(config);
    let src = source(5);
    let client = connect(&prefix, src);
    let default_body = Body::new(BodyParameters {
        m_b: 62.0,
        ..BodyParameters::TABLE_1
    })
    .unwrap();
    let heavy = Body::new(BodyParameters {
        m_b: 80.0,
        l_t: 0.45,
        ..BodyParameters::TABLE_1
    })
    .unwrap();
    let mut sent = Vec::new();
    for (seq, body_id) in [(0u64, 0u32), (1, 3), (2, 4), (3, 3)] {
        let mut t = touchdown(src, seq);
        t.body_id = body_id;
        client.send(&t);
        sent.push(t);
    }
    let results = client.collect(src, sent.len(), LONG);
    assert_eq!(results.len(), sent.len());
    for t in &sent {
        let r = results.iter().find(|r| r.sequence == t.sequence).unwrap();
        match t.body_id {
            0 => assert_is_model_result(r, t, &default_body),
            3 => assert_is_model_result(r, t, &heavy),
            _ => {
                assert_eq!(r.status_code(), Some(StatusCode::UnknownBodyParameters));
                assert_eq!(r.error_value, 4.0);
            }
        }
    }
    // Table 1 is not what set 0 computes any more.
    let r0 = results.iter().find(|r| r.sequence == 0).unwrap();
    let table_1 = evaluate(
        &Body::table_1(),
        &Touchdown::new(sent[0].q, sent[0].qdot, sent[0].strike_index),
    )
    .unwrap();
    assert_ne!(r0.kinetic_energy, table_1.kinetic_energy);
    daemon.stop().unwrap();
}

#[test]
fn a_client_started_before_the_daemon_is_served() {
    let prefix = unique_prefix("early");
    // The client creates the services; the daemon opens them.
    let client = RawClient::connect(&prefix);
    let src = source(11);
    client.send(&touchdown(src, 0)); // nobody listens yet: not delivered, not answered
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    assert!(client.ping(src, Duration::from_secs(10)));
    for seq in 1..=20 {
        client.send(&touchdown(src, seq));
    }
    let results = client.collect(src, 20, LONG);
    let mut seqs: Vec<u64> = results.iter().map(|r| r.sequence).collect();
    seqs.sort_unstable();
    assert_eq!(seqs, (1..=20).collect::<Vec<_>>());
    daemon.stop().unwrap();
}

#[test]
fn a_restarted_daemon_serves_the_same_clients() {
    let prefix = unique_prefix("restart");
    let src = source(12);
    let first = spawn(DaemonConfig::with_prefix(&prefix));
    let client = connect(&prefix, src);
    client.send(&touchdown(src, 0));
    assert_eq!(client.collect(src, 1, LONG).len(), 1);
    let stats = first.stop().unwrap();
    assert_eq!(stats.received, 1);

    let second = spawn(DaemonConfig::with_prefix(&prefix));
    assert!(client.ping(src, Duration::from_secs(10)));
    for seq in 1..=10 {
        client.send(&touchdown(src, seq));
    }
    let results = client.collect(src, 10, LONG);
    assert_eq!(results.len(), 10);
    assert!(results.iter().all(|r| r.is_ok() && !is_pong(r)));
    assert_eq!(second.stop().unwrap().received, 10);
}

#[test]
fn a_second_daemon_on_the_same_prefix_is_refused() {
    let prefix = unique_prefix("twice");
    let first = spawn(DaemonConfig::with_prefix(&prefix));
    let err = match Daemon::spawn(DaemonConfig::with_prefix(&prefix)) {
        Ok(_) => panic!("two daemons on one prefix"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("another daemon"), "{err}");
    first.stop().unwrap();
}

#[test]
fn a_subscriber_that_stops_reading_loses_results_counted_and_others_get_all() {
    let prefix = unique_prefix("slow");
    let mut config = DaemonConfig::with_prefix(&prefix);
    config.slow_subscriber_timeout = Duration::from_millis(50);
    let daemon = spawn(config);
    // A subscriber with a 16-sample buffer that never reads.
    let stuck = RawClient::connect_with_buffer(&prefix, 16);
    let src = source(13);
    let client = connect(&prefix, src);
    let n = 300;
    let mut got = 0;
    let answered = client.stream(src, n, 64, LONG, |i| touchdown(src, i), |_| got += 1);
    assert_eq!((answered, got), (n, n));
    let stats = daemon.stop().unwrap();
    // The stuck subscriber took 16 (plus at most the pongs), the rest were dropped for it.
    assert!(
        stats.dropped >= n - 16,
        "dropped {} of {n} results for the stuck subscriber",
        stats.dropped
    );
    assert!(stats.dropped <= n + stats.probes);
    drop(stuck);
}
