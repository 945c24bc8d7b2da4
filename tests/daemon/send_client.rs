//! The client library (`footstrike-client`) against the real daemon, run in-process on its own
//! thread ([`Daemon::spawn`]) with a unique service prefix per test.
//!
//! Results are checked against the model itself ([`footstrike::model::evaluate`]), not
//! against numbers printed earlier; bad inputs against the status codes of the shared
//! evaluation path.

use std::time::{Duration, Instant};

use footstrike::evaluation::impact_result_v2;
use footstrike::model::Body;
use footstrike::service::{Daemon, DaemonConfig, RunningDaemon};
use footstrike_client::{Client, ClientError, Reply};
use footstrike_msgs::{
    Foot, ImpactResultV2, SourceId, StatusCode, TouchdownState, TouchdownStateV2,
};
use footstrike_testkit::ports::assert_numbers_equal_model;
use footstrike_testkit::unique_prefix;

const T: Duration = Duration::from_secs(10);

fn daemon(prefix: &str) -> RunningDaemon {
    Daemon::spawn(DaemonConfig::with_prefix(prefix)).expect("the daemon starts")
}

/// A spread of touchdowns: heel to toe, flexed to overstriding, falling and sliding.
fn touchdowns(n: usize) -> Vec<TouchdownState> {
    (0..n)
        .map(|i| {
            let f = i as f64 / n.max(2) as f64;
            let beta = (-10.0 + 30.0 * f).to_radians();
            TouchdownState::new(
                SourceId::default(),
                0,
                (i % 11) as f64 / 10.0,
                [
                    0.01 * f,
                    0.0,
                    (20.0 * f - 5.0).to_radians(),
                    beta,
                    beta + 0.1,
                ],
                [1.0 + f, -0.5 - f, 0.3 * f, -0.2, 0.1],
            )
        })
        .collect()
}

/// The model's answer, through the model's own function.
fn assert_equals_model(state: &TouchdownState, r: &ImpactResultV2) {
    assert_numbers_equal_model(&r.to_v1(), state, &Body::table_1());
}

#[test]
fn evaluate_equals_the_model() {
    let p = unique_prefix("evaluate");
    let d = daemon(&p);
    let source = SourceId::new(11, 3, Foot::Left);
    let mut client = Client::builder(&p).source(source).connect().unwrap();
    for (i, state) in touchdowns(40).iter().enumerate() {
        let r = client.evaluate(*state, T).unwrap();
        assert_eq!((r.source, r.sequence), (source, i as u64));
        assert_equals_model(state, &r);
    }
    d.stop().unwrap();
}

#[test]
fn rejected_inputs_come_back_with_their_status_and_the_stream_goes_on() {
    let p = unique_prefix("rejected");
    let d = daemon(&p);
    let mut client = Client::connect(&p).unwrap();
    let good = touchdowns(1)[0];
    let wire = TouchdownStateV2::from(good);
    let mut cases = Vec::new();
    let mut s = wire;
    s.strike_index = 1.5;
    cases.push((s, StatusCode::StrikeIndexOutOfRange));
    let mut s = wire;
    s.qdot[2] = f64::INFINITY;
    cases.push((s, StatusCode::QdotNotFinite));
    let mut s = wire;
    s.qdot = [0.0; 5];
    cases.push((s, StatusCode::ZeroKineticEnergy));
    let mut s = wire;
    s.version += 1;
    cases.push((s, StatusCode::UnknownVersion));
    let mut s = wire;
    s.body_id = 12345;
    cases.push((s, StatusCode::UnknownBodyParameters));
    for (state, code) in cases {
        let r = client.evaluate(state, T).unwrap();
        assert_eq!(r.status_code(), Some(code), "{state:?}");
        // The same answer as the shared evaluation path gives (the daemon knows no body 12345).
        let body = Body::table_1();
        let expected = impact_result_v2(&state, (state.body_id == 0).then_some(&body), 0);
        assert_eq!(
            (r.status, r.error_index, r.error_value),
            (expected.status, expected.error_index, expected.error_value)
        );
        let ok = client.evaluate(good, T).unwrap();
        assert_equals_model(&good, &ok);
    }
    d.stop().unwrap();
}

#[test]
fn pipelined_results_equal_the_model_in_order() {
    let p = unique_prefix("pipelined");
    let d = daemon(&p);
    let mut client = Client::builder(&p).max_in_flight(256).connect().unwrap();
    let states = touchdowns(3000);
    let mut next = 0;
    let mut received = 0;
    while received < states.len() {
        while next < states.len() && client.in_flight() < client.max_in_flight() {
            client.submit(states[next]).unwrap();
            next += 1;
        }
        match client.recv_timeout(T).unwrap() {
            Reply::Result(r) => {
                assert_eq!(r.sequence, received as u64, "results come in order");
                assert_equals_model(&states[received], &r);
                received += 1;
            }
            other => panic!("{other:?}"),
        }
    }
    let stats = client.stats();
    assert_eq!((stats.results, stats.lost, stats.duplicates), (3000, 0, 0));
    let daemon_stats = d.stop().unwrap();
    assert_eq!(daemon_stats.received, 3000);
}

#[test]
fn two_clients_at_once_each_get_only_their_own_results() {
    let p = unique_prefix("two");
    let d = daemon(&p);
    // Both connect before either streams, so each one's results reach the other too.
    let barrier = std::sync::Arc::new(std::sync::Barrier::new(2));
    let run = |pipeline: u32, offset: usize| {
        let p = p.clone();
        let barrier = barrier.clone();
        std::thread::spawn(move || {
            let source = SourceId::new(pipeline, 0, Foot::Right);
            let mut client = Client::builder(&p)
                .source(source)
                .max_in_flight(64)
                .connect()
                .unwrap();
            barrier.wait();
            let states: Vec<_> = touchdowns(1500).into_iter().skip(offset).collect();
            let (mut next, mut received) = (0, 0);
            while received < states.len() {
                while next < states.len() && client.in_flight() < client.max_in_flight() {
                    client.submit(states[next]).unwrap();
                    next += 1;
                }
                match client.recv_timeout(T).unwrap() {
                    Reply::Result(r) => {
                        assert_eq!((r.source, r.sequence), (source, received as u64));
                        assert_equals_model(&states[received], &r);
                        received += 1;
                    }
                    other => panic!("{other:?}"),
                }
            }
            client.stats()
        })
    };
    let a = run(1, 0);
    let b = run(2, 500);
    let (a, b) = (a.join().unwrap(), b.join().unwrap());
    assert_eq!((a.results, b.results), (1500, 1000));
    assert_eq!(
        a.lost + a.duplicates + a.unknown + b.lost + b.duplicates + b.unknown,
        0
    );
    // Neither saw any of the other's results: each has a result service of its own.
    assert_eq!((a.foreign, b.foreign), (0, 0), "{a:?} {b:?}");
    d.stop().unwrap();
}

#[test]
fn a_client_started_before_the_daemon_connects_once_it_is_up() {
    let p = unique_prefix("early");
    let mut client = Client::builder(&p).open().unwrap();
    assert_eq!(
        client.wait_ready(Duration::from_millis(200)),
        Err(ClientError::NotReachable {
            prefix: p.clone(),
            timeout: Duration::from_millis(200)
        })
    );
    let d = daemon(&p);
    let start = Instant::now();
    client.wait_ready(T).unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(2),
        "{:?}",
        start.elapsed()
    );
    let state = touchdowns(5)[3];
    let r = client.evaluate(state, T).unwrap();
    assert_equals_model(&state, &r);
    d.stop().unwrap();
}

#[test]
fn no_daemon_is_a_timeout_error_not_a_hang() {
    let p = unique_prefix("none");
    let start = Instant::now();
    let err = Client::builder(&p)
        .ready_timeout(Duration::from_millis(250))
        .connect()
        .unwrap_err();
    assert!(matches!(err, ClientError::NotReachable { .. }), "{err:?}");
    assert!(start.elapsed() < Duration::from_secs(3));
}

#[test]
fn a_stopped_daemon_is_noticed() {
    let p = unique_prefix("stopped");
    let d = daemon(&p);
    let mut client = Client::connect(&p).unwrap();
    client.evaluate(touchdowns(1)[0], T).unwrap();
    d.stop().unwrap();
    assert_eq!(
        client.submit(touchdowns(1)[0]),
        Err(ClientError::Disconnected)
    );
    assert!(matches!(
        client.wait_ready(Duration::from_millis(100)),
        Err(ClientError::NotReachable { .. })
    ));
}
