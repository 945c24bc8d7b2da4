//! The version-2 wire beside version 1, against the real daemon (in-process, each test on its
//! own prefix): clients of both versions at once, each answered on its own version with the
//! numbers of its own evaluation path (version 2: `evaluate_with` with the touchdown's
//! options, bit for bit; version 1: `impact_result`, as before); bad options answered with
//! their error while the daemon keeps serving; a stalled version-2 subscriber losing only its
//! own results; and `footstrike send` printing what `footstrike eval` prints for lines with
//! model options.
//!
//! The raw clients here are written from `docs/daemon.md` with iceoryx2 directly. Waits are
//! bounded by generous watchdogs; nothing asserts on timing.

use std::collections::HashMap;
use std::fmt::Debug;
use std::path::PathBuf;
use std::process::Output;
use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

use footstrike::evaluation::{impact_options, impact_result, impact_result_v2};
use footstrike::model::{Body, Touchdown, evaluate_with};
use footstrike::service::{Daemon, DaemonConfig, RunningDaemon, Stats};
use footstrike_client::{Client, Reply};
use footstrike_msgs::json::{ResultLine, error_message};
use footstrike_msgs::service::{OpenErrorKind, ServiceLimits, open_publish_subscribe};
use footstrike_msgs::{
    Foot, ImpactResult, ImpactResultV2, JointSetting, LegSetting, ModelOptions, ResultMessage,
    SCHEMA_VERSION, SCHEMA_VERSION_V2, ServiceNames, SourceId, StatusCode, TouchdownMessage,
    TouchdownState, TouchdownStateV2, V1, V2, Wire,
};
use footstrike_testkit::ports::{Services, node};
use footstrike_testkit::{run_binary, unique_prefix};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::util::BIN;

/// The watchdog of every wait.
const LONG: Duration = Duration::from_secs(60);

fn spawn(prefix: &str) -> RunningDaemon {
    Daemon::spawn(DaemonConfig::with_prefix(prefix)).expect("the daemon starts")
}

/// A raw iceoryx2 client of wire version `W`: touchdown publisher and notifier, result
/// subscriber and listener, on the services and with the settings `docs/daemon.md` gives.
struct Raw<W: Wire> {
    publisher: Publisher<ipc::Service, W::Touchdown, ()>,
    notifier: Notifier<ipc::Service>,
    subscriber: Subscriber<ipc::Service, W::Result, ()>,
    listener: Listener<ipc::Service>,
    _node: Node<ipc::Service>,
}

impl<W: Wire> Raw<W> {
    fn connect(prefix: &str, result_buffer: usize) -> Self {
        let node = node();
        let services = Services::<W>::open_or_create(&node, prefix);
        let (td_service, td_event) = (services.touchdown, services.touchdown_event);
        let (im_service, im_event) = (services.impact, services.impact_event);
        let subscriber = im_service
            .subscriber_builder()
            .buffer_size(result_buffer)
            .create()
            .expect("result subscriber");
        let listener = im_event.listener_builder().create().expect("listener");
        let publisher = td_service
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .create()
            .expect("touchdown publisher");
        let notifier = td_event.notifier_builder().create().expect("notifier");
        Raw {
            publisher,
            notifier,
            subscriber,
            listener,
            _node: node,
        }
    }

    fn send(&self, state: &W::Touchdown) {
        self.publisher.send_copy(*state).expect("send touchdown");
        self.notifier.notify().expect("notify");
    }

    /// Waits up to `timeout` for a result event, then takes every available result.
    fn wait_and_drain(&self, out: &mut Vec<W::Result>, timeout: Duration) {
        let _ = self.listener.timed_wait(|_| {}, timeout);
        while let Some(sample) = self.subscriber.receive().expect("receive result") {
            out.push(*sample.payload());
        }
    }

    /// Probes until the daemon answers; returns the answer to the probe.
    fn ping(&self, source: SourceId) -> W::Result {
        let deadline = Instant::now() + LONG;
        let probe = W::Touchdown::probe(source, u64::MAX, 0x5eed);
        let mut results = Vec::new();
        while Instant::now() < deadline {
            self.send(&probe);
            results.clear();
            self.wait_and_drain(&mut results, Duration::from_millis(20));
            if let Some(r) = results
                .iter()
                .find(|r| r.source() == source && r.sequence() == u64::MAX)
            {
                return *r;
            }
        }
        panic!("no answer to the probe within {LONG:?}");
    }

    /// Sends `state` and returns its answer (results of other sources are skipped).
    fn round_trip(&self, state: &W::Touchdown) -> W::Result {
        self.send(state);
        let deadline = Instant::now() + LONG;
        let mut results = Vec::new();
        while Instant::now() < deadline {
            results.clear();
            self.wait_and_drain(&mut results, Duration::from_millis(20));
            if let Some(r) = results
                .iter()
                .find(|r| r.source() == state.source() && r.sequence() == state.sequence())
            {
                return *r;
            }
        }
        panic!("no answer to {state:?} within {LONG:?}");
    }

    /// Streams `states` (at most `window` unanswered at a time) and returns the results (not
    /// pongs) of `source` in the order received.
    fn stream(&self, source: SourceId, states: &[W::Touchdown], window: usize) -> Vec<W::Result> {
        let deadline = Instant::now() + LONG;
        let (mut sent, mut got) = (0, Vec::new());
        let mut buf = Vec::new();
        while got.len() < states.len() {
            assert!(
                Instant::now() < deadline,
                "{} of {} answered",
                got.len(),
                states.len()
            );
            while sent < states.len() && sent - got.len() < window {
                self.send(&states[sent]);
                sent += 1;
            }
            buf.clear();
            self.wait_and_drain(&mut buf, Duration::from_millis(20));
            // Late answers to the handshake's earlier probes are not results.
            let pong = Some(StatusCode::Pong);
            got.extend(
                buf.iter()
                    .filter(|r| r.source() == source && r.status_code() != pong),
            );
        }
        got
    }
}

/// A deterministic touchdown for `(source, sequence)`: strike index, pose and velocity vary
/// with both.
fn touchdown(source: SourceId, sequence: u64) -> TouchdownState {
    let mut x = sequence ^ (u64::from(source.pipeline) << 32) ^ u64::from(source.foot);
    let mut next = || {
        x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let s = next();
    let alpha = -0.3 + 0.6 * next();
    let beta = -0.1 + 0.4 * next();
    let gamma = beta + 0.3 * next();
    let qdot = [
        2.0 + 3.0 * next(),
        -0.5 - 1.5 * next(),
        -5.0 + 10.0 * next(),
        -3.0 + 6.0 * next(),
        -3.0 + 6.0 * next(),
    ];
    let mut t = TouchdownState::new(source, sequence, s, [0.0, 0.0, alpha, beta, gamma], qdot);
    t.capture_time_ns = 1_000_000_000 + sequence;
    t
}

/// The variant of touchdown `i`: the paper, locked joints, restitution, friction that makes
/// the foot slide, the foot-shank leg, and mixtures.
fn options_for(i: u64) -> ModelOptions {
    let paper = ModelOptions::PAPER;
    match i % 8 {
        0 => paper,
        1 => ModelOptions {
            ankle: JointSetting::Locked,
            ..paper
        },
        2 => ModelOptions {
            knee: JointSetting::Locked,
            ..paper
        },
        3 => ModelOptions {
            ankle: JointSetting::Locked,
            knee: JointSetting::Locked,
            ..paper
        },
        4 => ModelOptions {
            restitution: 0.5,
            ..paper
        },
        5 => ModelOptions {
            friction: Some(0.05),
            ..paper
        },
        6 => ModelOptions {
            leg: LegSetting::FootShank,
            ..paper
        },
        _ => ModelOptions {
            knee: JointSetting::Locked,
            restitution: 0.3,
            friction: Some(0.4),
            ..paper
        },
    }
}

fn v2_touchdown(source: SourceId, sequence: u64) -> TouchdownStateV2 {
    TouchdownStateV2::from(touchdown(source, sequence)).with_options(options_for(sequence))
}

/// Equal, and equal in their shortest round-trip text (so bit for bit, `-0.0` included).
fn assert_same<T: Debug + PartialEq>(got: &T, expected: &T) {
    assert_eq!(got, expected);
    assert_eq!(format!("{got:?}"), format!("{expected:?}"));
}

/// `r` is, bit for bit, what `evaluate_with` computes for `state` with its options and
/// `body`, and what `impact_result_v2` publishes for it.
///
/// A result on a client's own service carries the daemon's instance, and the touchdown the
/// daemon read carried the client's id: both are set aside here.
fn assert_is_variant_result(r: &ImpactResultV2, state: &TouchdownStateV2, body: &Body) {
    let mut r = *r;
    assert_eq!(r.options.client, 0, "{r:?}");
    r.daemon = 0;
    r.options.client = state.options.client;
    let r = &r;
    assert_eq!(r.version, SCHEMA_VERSION_V2);
    assert_eq!((r.source, r.sequence), (state.source, state.sequence));
    assert_eq!(
        (r.capture_time_ns, r.body_id),
        (state.capture_time_ns, state.body_id)
    );
    assert_eq!(r.options, state.options);
    assert_same(r, &impact_result_v2(state, Some(body), r.compute_time_ns));
    let options = impact_options(&state.model_options().expect("valid option bytes"));
    let touchdown = Touchdown::new(state.q, state.qdot, state.strike_index);
    match evaluate_with(body, &touchdown, &options) {
        Ok(v) => {
            assert!(r.is_ok(), "{r:?}");
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            let m = &v.report;
            assert_eq!(bits(&r.qdot_plus), bits(m.qdot_plus.as_slice()));
            assert_eq!(
                bits(&[
                    r.kinetic_energy,
                    r.kinetic_energy_after,
                    r.cmske,
                    r.cmske_ratio,
                    r.effective_mass,
                    r.critical_friction,
                    r.slip_velocity,
                ]),
                bits(&[
                    m.kinetic_energy,
                    m.kinetic_energy_after,
                    m.cmske,
                    m.cmske_ratio,
                    m.effective_mass,
                    m.critical_friction,
                    v.slip_velocity,
                ])
            );
            assert_eq!(bits(&r.impulse), bits(m.impulse.as_slice()));
            assert_eq!(bits(&r.joint_impulse), bits(v.joint_impulse.as_slice()));
            assert_eq!(
                r.friction_needed().map(f64::to_bits),
                v.friction_needed.map(f64::to_bits)
            );
            assert_eq!(r.slid(), v.slid);
        }
        Err(e) => {
            let (code, index, value) = footstrike::evaluation::status_of(&e);
            assert_eq!(r.status_code(), Some(code), "{r:?}");
            assert_eq!(
                (r.error_index, r.error_value.to_bits()),
                (index as u32, value.to_bits())
            );
        }
    }
}

/// What a version-1 result answering `state` must be: `impact_result`, bit for bit.
fn assert_is_v1_result(r: &ImpactResult, state: &TouchdownState, body: &Body) {
    assert_eq!(r.version, SCHEMA_VERSION);
    assert_same(r, &impact_result(state, Some(body), r.compute_time_ns));
}

#[test]
fn version_1_and_version_2_clients_at_once_each_get_their_own_versions_numbers() {
    let prefix = unique_prefix("both");
    let daemon = spawn(&prefix);
    const N: u64 = 800;
    let barrier = Arc::new(Barrier::new(3));

    // A raw version-1 client, as a pipeline written against version 1 publishes.
    let raw_v1 = {
        let (prefix, barrier) = (prefix.clone(), barrier.clone());
        std::thread::spawn(move || {
            let src = SourceId::new(1, 1, Foot::Left);
            let client = Raw::<V1>::connect(&prefix, ServiceLimits::IMPACT.subscriber_buffer);
            let pong = client.ping(src);
            assert_eq!(
                (pong.version, pong.status_code()),
                (1, Some(StatusCode::Pong))
            );
            barrier.wait();
            let states: Vec<_> = (0..N).map(|i| touchdown(src, i)).collect();
            let results = client.stream(src, &states, 64);
            let body = Body::table_1();
            for (i, r) in results.iter().enumerate() {
                assert_eq!(r.sequence, i as u64, "in order");
                assert_is_v1_result(r, &states[i], &body);
                assert!(r.is_ok(), "{r:?}");
            }
            results.len()
        })
    };

    // The client library on version 1 (`.wire::<V1>()`).
    let client_v1 = {
        let (prefix, barrier) = (prefix.clone(), barrier.clone());
        std::thread::spawn(move || {
            let src = SourceId::new(2, 1, Foot::Right);
            let mut client = Client::builder(&prefix)
                .wire::<V1>()
                .source(src)
                .ready_timeout(LONG)
                .connect()
                .expect("a version-1 client connects");
            assert_eq!(client.version(), SCHEMA_VERSION);
            barrier.wait();
            let body = Body::table_1();
            for i in 0..N / 4 {
                let state = touchdown(src, i);
                let r: ImpactResult = client.evaluate(state, LONG).unwrap();
                assert_is_v1_result(&r, &state, &body);
            }
            client.stats()
        })
    };

    // The client library on its default, version 2, every touchdown with options.
    let src = SourceId::new(3, 1, Foot::Right);
    let mut client = Client::builder(&prefix)
        .source(src)
        .ready_timeout(LONG)
        .max_in_flight(64)
        .connect()
        .expect("a version-2 client connects");
    assert_eq!(client.version(), SCHEMA_VERSION_V2);
    barrier.wait();
    let body = Body::table_1();
    let mut sent: HashMap<u64, TouchdownStateV2> = HashMap::new();
    let (mut next, mut received) = (0u64, 0u64);
    let (mut slid, mut locked, mut bounced, mut rejected) = (0, 0, 0, 0);
    while received < N {
        while next < N && client.in_flight() < client.max_in_flight() {
            let state = v2_touchdown(src, next);
            let ticket = client.submit(state).unwrap();
            assert_eq!(ticket.sequence, next);
            let mut on_wire = state;
            on_wire.set_ticket(ticket.source, ticket.sequence);
            sent.insert(ticket.sequence, on_wire);
            next += 1;
        }
        match client.recv_timeout(LONG).unwrap() {
            Reply::Result(r) => {
                assert_eq!(r.sequence, received, "in order");
                assert_is_variant_result(&r, &sent[&r.sequence], &body);
                slid += usize::from(r.slid());
                locked += usize::from(r.joint_impulse != [0.0; 2]);
                bounced += usize::from(r.is_ok() && r.options.restitution > 0.0);
                rejected += usize::from(!r.is_ok());
                received += 1;
            }
            other => panic!("{other:?}"),
        }
    }
    let stats = client.stats();
    assert_eq!((stats.results, stats.lost, stats.duplicates), (N, 0, 0));
    // The variants were exercised, not only the paper's model.
    assert!(
        slid > 0 && locked > 0 && bounced > 0,
        "{slid} {locked} {bounced}"
    );
    assert!(rejected < N as usize / 2, "{rejected} rejected");

    assert_eq!(raw_v1.join().expect("the raw version-1 client"), N as usize);
    let v1_stats = client_v1.join().expect("the version-1 library client");
    assert_eq!((v1_stats.results, v1_stats.lost), (N / 4, 0));
    let daemon_stats: Stats = daemon.stop().unwrap();
    assert_eq!(daemon_stats.received, N + N / 4 + N);
    assert_eq!(daemon_stats.received_v2, N);
    assert_eq!(
        (daemon_stats.dropped, daemon_stats.publish_failures),
        (0, 0)
    );
}

#[test]
fn bad_options_are_answered_with_their_error_while_the_daemon_keeps_serving() {
    let prefix = unique_prefix("bad-options");
    let daemon = spawn(&prefix);
    let body = Body::table_1();
    let src = SourceId::new(5, 2, Foot::Left);
    let raw = Raw::<V2>::connect(&prefix, ServiceLimits::IMPACT.subscriber_buffer);
    let v1 = Raw::<V1>::connect(&prefix, ServiceLimits::IMPACT.subscriber_buffer);

    // A version-2 probe gets a version-2 Pong; a probe of an unknown version, UnknownVersion.
    let pong = raw.ping(src);
    assert_eq!(pong.version, SCHEMA_VERSION_V2);
    assert_eq!(pong.status_code(), Some(StatusCode::Pong));
    assert_eq!(pong.capture_time_ns, 0x5eed);
    let mut probe = TouchdownStateV2::probe(src, 1 << 40, 7);
    probe.version = 3;
    let r = raw.round_trip(&probe);
    assert_eq!(
        (r.status_code(), r.error_value),
        (Some(StatusCode::UnknownVersion), 3.0)
    );
    v1.ping(src);

    let mut seq = 0u64;
    let next_good = |raw: &Raw<V2>, seq: &mut u64| {
        let good = v2_touchdown(src, *seq);
        *seq += 1;
        let r = raw.round_trip(&good);
        assert_is_variant_result(&r, &good, &body);
    };
    type Case = (
        fn(&mut TouchdownStateV2),
        StatusCode,
        u32,
        f64,
        &'static str,
    );
    let cases: [Case; 11] = [
        (
            |s| s.options.restitution = 1.5,
            StatusCode::InvalidOption,
            0,
            1.5,
            "restitution = 1.5 must be a number in [0, 1]",
        ),
        (
            |s| s.options.restitution = -0.25,
            StatusCode::InvalidOption,
            0,
            -0.25,
            "restitution = -0.25 must be",
        ),
        (
            |s| {
                s.options.friction_limited = 1;
                s.options.friction = -1.0
            },
            StatusCode::InvalidOption,
            1,
            -1.0,
            "friction = -1.0 must be a finite number >= 0",
        ),
        (
            |s| {
                s.options.friction_limited = 1;
                s.options.friction = f64::INFINITY
            },
            StatusCode::InvalidOption,
            1,
            f64::INFINITY,
            "friction = inf must be",
        ),
        (
            |s| s.options.ankle = 2,
            StatusCode::InvalidOption,
            2,
            2.0,
            "ankle = 2 is not 0 (free) or 1 (locked)",
        ),
        (
            |s| s.options.knee = 255,
            StatusCode::InvalidOption,
            3,
            255.0,
            "knee = 255 is not 0 (free) or 1 (locked)",
        ),
        (
            |s| s.options.leg = 3,
            StatusCode::InvalidOption,
            4,
            3.0,
            "leg = 3 is not 0 (full) or 1 (foot-shank)",
        ),
        (
            |s| s.options.friction_limited = 9,
            StatusCode::InvalidOption,
            5,
            9.0,
            "friction_limited = 9 is not 0",
        ),
        (
            |s| s.version = SCHEMA_VERSION,
            StatusCode::UnknownVersion,
            0,
            1.0,
            "version = 1 is not a known message schema version (expected 2)",
        ),
        (
            |s| s.body_id = 99,
            StatusCode::UnknownBodyParameters,
            0,
            99.0,
            "body_id = 99 names no body-parameter set",
        ),
        (
            |s| s.strike_index = 2.0,
            StatusCode::StrikeIndexOutOfRange,
            0,
            2.0,
            "strike_index = 2.0 is outside [0, 1]",
        ),
    ];
    for (k, (spoil, code, index, value, words)) in cases.iter().enumerate() {
        let mut bad = v2_touchdown(src, seq);
        seq += 1;
        spoil(&mut bad);
        let r = raw.round_trip(&bad);
        assert_eq!(r.status_code(), Some(*code), "case {k}: {r:?}");
        assert_eq!((r.error_index, r.error_value), (*index, *value), "case {k}");
        assert_eq!(r.options, bad.options, "the options are echoed");
        let known = (bad.body_id == 0).then_some(&body);
        assert_same(&r, &impact_result_v2(&bad, known, r.compute_time_ns));
        assert_eq!((r.cmske, r.friction_needed, r.slid), (0.0, 0.0, 0));
        let message = error_message(&r);
        assert!(message.starts_with(words), "case {k}: {message}");
        assert_eq!(
            ResultLine::from_impact_result_v2(7, &r).error,
            Some(message)
        );
        // The daemon keeps serving both versions.
        next_good(&raw, &mut seq);
        let t = touchdown(src, k as u64);
        assert_is_v1_result(&v1.round_trip(&t), &t, &body);
    }

    // Out-of-range numbers through the client library, from `ModelOptions`.
    let mut client = Client::builder(&prefix)
        .ready_timeout(LONG)
        .connect()
        .unwrap();
    for (options, index) in [
        (
            ModelOptions {
                restitution: f64::NAN,
                ..ModelOptions::PAPER
            },
            0,
        ),
        (
            ModelOptions {
                friction: Some(f64::NAN),
                ..ModelOptions::PAPER
            },
            1,
        ),
        (
            ModelOptions {
                friction: Some(-0.1),
                ..ModelOptions::PAPER
            },
            1,
        ),
    ] {
        let state = TouchdownStateV2::from(touchdown(src, 0)).with_options(options);
        let r = client.evaluate(state, LONG).unwrap();
        assert_eq!(
            (r.status_code(), r.error_index),
            (Some(StatusCode::InvalidOption), index)
        );
        let ok = client.evaluate(v2_touchdown(src, 1), LONG).unwrap();
        assert!(ok.is_ok(), "{ok:?}");
    }

    let stats = daemon.stop().unwrap();
    let invalid = stats.rejected_by_code[StatusCode::InvalidOption as usize];
    assert_eq!(invalid, 8 + 3);
    assert_eq!(
        stats.rejected_by_code[StatusCode::UnknownVersion as usize],
        2
    );
}

/// The versions cannot be mixed up: iceoryx2 refuses a port of the other version's payload on
/// a service, so a version-1 message can never reach the version-2 subscriber or the reverse.
#[test]
fn a_version_2_service_refuses_the_version_1_payload() {
    let prefix = unique_prefix("types");
    let daemon = spawn(&prefix);
    let names = ServiceNames::new(&prefix);
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let wrong = open_publish_subscribe::<TouchdownState>(
        &node,
        &names.touchdown_v2,
        ServiceLimits::TOUCHDOWN,
    );
    assert_eq!(
        wrong.err().map(|e| e.kind()),
        Some(OpenErrorKind::Incompatible)
    );
    let wrong =
        open_publish_subscribe::<ImpactResultV2>(&node, &names.impact, ServiceLimits::IMPACT);
    assert_eq!(
        wrong.err().map(|e| e.kind()),
        Some(OpenErrorKind::Incompatible)
    );
    // The right ones open, and the probe of each version is answered on its own service.
    let src = SourceId::new(8, 0, Foot::Unknown);
    assert_eq!(
        Raw::<V1>::connect(&prefix, 16).ping(src).version,
        SCHEMA_VERSION
    );
    assert_eq!(
        Raw::<V2>::connect(&prefix, 16).ping(src).version,
        SCHEMA_VERSION_V2
    );
    daemon.stop().unwrap();
}

/// The slow-subscriber policy holds on version 2: a version-2 subscriber of the shared
/// result service that stops reading loses results (counted as dropped) instead of stalling
/// the clients that read.
#[test]
fn a_stalled_version_2_subscriber_loses_only_its_own_results() {
    let prefix = unique_prefix("stalled");
    let daemon = spawn(&prefix);
    let stuck = Raw::<V2>::connect(&prefix, 16);
    let body = Body::table_1();
    let src = SourceId::new(9, 0, Foot::Left);
    stuck.ping(SourceId::new(11, 0, Foot::Left)); // connected; from now on it never reads
    // Its own touchdowns (no client id: answered on the shared service) overflow its buffer.
    for i in 0..64 {
        stuck.send(&v2_touchdown(SourceId::new(11, 0, Foot::Left), i));
    }
    let mut client = Client::builder(&prefix)
        .source(src)
        .ready_timeout(LONG)
        .max_in_flight(32)
        .connect()
        .unwrap();
    let v1 = Raw::<V1>::connect(&prefix, ServiceLimits::IMPACT.subscriber_buffer);
    v1.ping(SourceId::new(10, 0, Foot::Left));
    const N: u64 = 200;
    let (mut next, mut received) = (0, 0);
    while received < N {
        while next < N && client.in_flight() < client.max_in_flight() {
            client.submit(v2_touchdown(src, next)).unwrap();
            next += 1;
        }
        let Reply::Result(r) = client.recv_timeout(LONG).unwrap() else {
            panic!("lost or unexpected");
        };
        assert_is_variant_result(&r, &v2_touchdown(src, r.sequence), &body);
        received += 1;
    }
    let t = touchdown(SourceId::new(10, 0, Foot::Left), 0);
    assert_is_v1_result(&v1.round_trip(&t), &t, &body);
    let stats = daemon.stop().unwrap();
    assert!(stats.dropped > 0, "{stats:?}");
    assert_eq!(stats.publish_failures, 0);
    drop(stuck);
}

/// Runs the built binary with `args`, feeding `stdin`, under the kit's watchdog.
fn run(args: &[&str], stdin: &[u8]) -> Output {
    run_binary(BIN, None, args, stdin)
}

#[test]
fn send_prints_what_eval_prints_for_lines_with_options() {
    let prefix = unique_prefix("send-eval");
    let daemon = spawn(&prefix);
    let variants = [
        "",
        r#", "ankle": "locked""#,
        r#", "knee": "locked", "ankle": "free""#,
        r#", "ankle": "locked", "knee": "locked""#,
        r#", "restitution": 0.5"#,
        r#", "friction": 0.05"#,
        r#", "friction": 0"#,
        r#", "leg": "foot-shank""#,
        r#", "knee": "locked", "restitution": 0.3, "friction": 0.4, "leg": "full""#,
        r#", "leg": "foot-shank", "ankle": "locked", "friction": 0.1"#,
        // Rejected by the model, i.e. by the daemon:
        r#", "restitution": 1.5"#,
        r#", "friction": -1"#,
        // Rejected by the parser, never sent:
        r#", "ankle": "stiff""#,
        r#", "leg": 3"#,
        r#", "friction": "high""#,
    ];
    let mut input = String::new();
    for i in 0..1200u64 {
        let t = touchdown(SourceId::new(1, 0, Foot::Left), i);
        let f = |x: &[f64]| {
            x.iter()
                .map(|v| format!("{v:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        input.push_str(&format!(
            r#"{{"id": {}, "strike_index": {:?}, "q": [{}], "qdot": [{}]{}}}"#,
            i % 300,
            t.strike_index,
            f(&t.q),
            f(&t.qdot),
            variants[i as usize % variants.len()]
        ));
        input.push('\n');
        if i % 101 == 0 {
            input.push_str("not json\n\n");
        }
    }
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("wire_v2-{}-options.jsonl", std::process::id()));
    std::fs::write(&path, &input).unwrap();
    let file = path.to_str().unwrap();

    let eval = run(&["eval", file], b"");
    assert_eq!(
        eval.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&eval.stderr)
    );
    let text = String::from_utf8(eval.stdout.clone()).unwrap();
    // The comparison covers every variant's outputs and every kind of option error.
    for needle in [
        r#""slid":true"#,
        "restitution = 1.5 must be a number in [0, 1]",
        "friction = -1.0 must be a finite number >= 0",
        r#"ankle = \"stiff\" is not"#,
        "leg = 3 is not",
        "not valid JSON",
    ] {
        assert!(text.contains(needle), "no {needle} in eval's output");
    }
    assert!(
        text.lines()
            .any(|l| l.contains(r#""joint_impulse":["#)
                && !l.contains(r#""joint_impulse":[0.0,0.0]"#)),
        "no locked joint's impulse in eval's output"
    );

    let from_file = run(&["send", "--prefix", &prefix, file], b"");
    assert_eq!(
        from_file.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&from_file.stderr)
    );
    assert!(
        from_file.stdout == eval.stdout,
        "send FILE differs from eval FILE"
    );
    assert!(
        from_file.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&from_file.stderr)
    );
    let from_stdin = run(
        &["send", "--prefix", &prefix, "--max-in-flight", "5"],
        input.as_bytes(),
    );
    assert!(
        from_stdin.stdout == eval.stdout,
        "send < FILE differs from eval FILE"
    );

    let stats = daemon.stop().unwrap();
    // Every line that parsed went to the daemon, on version 2, twice.
    let sent = text
        .lines()
        .filter(|l| !l.contains(r#""error":"line "#))
        .count() as u64;
    assert_eq!(stats.received, 2 * sent);
    assert_eq!(stats.received_v2, stats.received);
    let _ = std::fs::remove_file(&path);
}
