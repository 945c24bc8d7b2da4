//! An event that arrives before its sample, as across the zenoh tunnel (`deploy/README.md`
//! section 4, `deploy/tunnel/trial.sh`): neither the daemon nor the client may sleep until a
//! timeout or tick with the sample already in its buffer (`footstrike_client::recheck`).
//!
//! Both tests reproduce the tunnel's order on one host: notify first, publish the sample a
//! few milliseconds later without a further notification.

use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use footstrike::service::ports::DaemonPorts;
use footstrike::service::{Daemon, DaemonConfig, RunningDaemon};
use footstrike_client::Client;
use footstrike_msgs::service::probe::probe_v2;
use footstrike_msgs::service::{
    REMOTE_CLIENT_BIT, ServiceLimits, create_event, create_publish_subscribe, open_existing_event,
    open_existing_publish_subscribe,
};
use footstrike_msgs::{
    ImpactResultV2, PING_BODY_ID, ServiceNames, StatusCode, TouchdownStateV2, V2,
};
use footstrike_testkit::ports::{RawClient, Services, is_pong, node, source, touchdown};
use footstrike_testkit::unique_prefix;
use iceoryx2::prelude::BackpressureStrategy;

/// How long after its event the sample is published.
const SAMPLE_DELAY: Duration = Duration::from_millis(3);
/// A late sample must be found well within this. Without re-checks the daemon waits for its
/// housekeeping tick (up to 1 s) and the client for its timeout (3 s).
const PROMPT: Duration = Duration::from_millis(150);
const ROUNDS: u64 = 5;

/// A daemon on `prefix` with housekeeping as rare as the configuration allows: only the 1 s
/// tick remains to wake it without an event.
fn spawn_with_only_the_tick(prefix: &str) -> RunningDaemon {
    let mut config = DaemonConfig::with_prefix(prefix);
    config.stats_interval = Duration::from_secs(3600);
    config.cleanup_interval = Duration::from_secs(3600);
    Daemon::spawn(config).expect("daemon starts")
}

#[test]
fn the_daemon_answers_a_touchdown_whose_event_came_first_without_waiting_for_its_tick() {
    let prefix = unique_prefix("event-first-daemon");
    let daemon = spawn_with_only_the_tick(&prefix);
    let src = source(41);
    let client = RawClient::connect(&prefix);
    assert!(client.ping(src, Duration::from_secs(10)), "no pong");

    let mut latencies = Vec::new();
    for sequence in 0..ROUNDS {
        // Let the daemon settle into its sleep (and any re-checks of an earlier round end).
        thread::sleep(Duration::from_millis(120));
        let t = touchdown(src, sequence);
        client.notifier.notify().expect("notify");
        thread::sleep(SAMPLE_DELAY);
        client.publisher.send_copy(t).expect("publish");
        let published = Instant::now();
        let mut got = None;
        while got.is_none() && published.elapsed() < Duration::from_secs(3) {
            let mut results = Vec::new();
            client.drain(&mut results);
            got = results
                .into_iter()
                .find(|r| !is_pong(r) && r.source == src && r.sequence == sequence);
            thread::sleep(Duration::from_micros(200));
        }
        let latency = published.elapsed();
        let r = got.unwrap_or_else(|| panic!("touchdown {sequence} never answered"));
        assert_eq!(r.status_code(), Some(StatusCode::Ok), "{r:?}");
        latencies.push(latency);
    }
    daemon.stop().expect("daemon stops");
    assert!(
        latencies.iter().all(|&l| l < PROMPT),
        "answers after an early event took {latencies:?}"
    );
}

/// A client behind the tunnel (its id has `REMOTE_CLIENT_BIT`) with two touchdowns in flight:
/// the first published and notified, the second's event right behind it and its sample
/// `SAMPLE_DELAY` later without a further event. The wake-up that answers the first takes the
/// second's event with it; the daemon must not then sleep until its tick.
#[test]
fn the_daemon_answers_a_remote_touchdown_whose_event_came_with_another_touchdown() {
    let prefix = unique_prefix("event-first-remote");
    let daemon = spawn_with_only_the_tick(&prefix);
    let names = ServiceNames::new(&prefix);
    let raw = node();
    let id = REMOTE_CLIENT_BIT | 0x5eed_0042;
    let limits = ServiceLimits::CLIENT_IMPACT;
    let own = create_publish_subscribe::<ImpactResultV2>(&raw, &names.client_impact(id), limits)
        .expect("own result service");
    let _own_event = create_event(&raw, &names.client_impact(id), limits).expect("its event");
    let results = own.subscriber_builder().create().expect("subscriber");
    let services = Services::<V2>::open_or_create(&raw, &prefix);
    let publisher = services
        .touchdown
        .publisher_builder()
        .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
        .create()
        .expect("publisher");
    let notifier = services
        .touchdown_event
        .notifier_builder()
        .create()
        .expect("notifier");
    let src = source(43);
    let mut probe = probe_v2(src, u64::MAX - 1, 1);
    probe.set_client(id);
    let watchdog = Instant::now() + Duration::from_secs(10);
    while results.receive().expect("receive").is_none() {
        assert!(Instant::now() < watchdog, "no pong");
        publisher.send_copy(probe).expect("probe");
        notifier.notify().expect("notify");
        thread::sleep(Duration::from_millis(5));
    }
    let touchdown_of = |sequence| {
        let mut t = TouchdownStateV2::from(touchdown(src, sequence));
        t.set_client(id);
        t
    };

    let mut latencies = Vec::new();
    for round in 0..ROUNDS {
        // Let the daemon settle into its sleep (and any re-checks of an earlier round end).
        thread::sleep(Duration::from_millis(120));
        while results.receive().expect("receive").is_some() {} // late pongs
        let (first, second) = (2 * round, 2 * round + 1);
        publisher.send_copy(touchdown_of(first)).expect("publish");
        notifier.notify().expect("notify");
        notifier.notify().expect("notify"); // the second's event, before its sample
        thread::sleep(SAMPLE_DELAY);
        publisher.send_copy(touchdown_of(second)).expect("publish");
        let published = Instant::now();
        let mut answered = Vec::new();
        while answered.len() < 2 && published.elapsed() < Duration::from_secs(3) {
            while let Some(sample) = results.receive().expect("receive") {
                let r = *sample.payload();
                if r.status_code() != Some(StatusCode::Pong) {
                    answered.push(r);
                }
            }
            thread::sleep(Duration::from_micros(200));
        }
        let latency = published.elapsed();
        let sequences: Vec<u64> = answered.iter().map(|r| r.sequence).collect();
        assert_eq!(sequences, [first, second], "{answered:?}");
        assert!(
            answered
                .iter()
                .all(|r| r.status_code() == Some(StatusCode::Ok))
        );
        latencies.push(latency);
    }
    daemon.stop().expect("daemon stops");
    assert!(
        latencies.iter().all(|&l| l < PROMPT),
        "answers after an event that came with another touchdown took {latencies:?}"
    );
}

/// A daemon stand-in that answers readiness probes normally (publish, then notify) and
/// touchdowns in the tunnel's order (notify, then publish `SAMPLE_DELAY` later). With
/// `stray`, the last probe's answer is published again right after a touchdown's event, as
/// a probe sent twice is answered twice: the wake-up that takes the stray sample has taken
/// the touchdown's event with it.
fn event_first_daemon(
    prefix: String,
    stray: bool,
    ready: mpsc::Sender<()>,
    stop: mpsc::Receiver<()>,
) {
    let node = node();
    let ports = DaemonPorts::open(
        &node,
        &ServiceNames::new(&prefix),
        &ServiceLimits::TOUCHDOWN,
        &ServiceLimits::IMPACT,
        Duration::from_millis(100),
    )
    .expect("ports");
    ready.send(()).expect("test alive");
    // The daemon's own answers: `Pong` for a probe, the model's result for a touchdown.
    let bodies = DaemonConfig::with_prefix(&prefix).bodies;
    // The client's own result service, opened on its first message as the daemon does.
    let names = ServiceNames::new(&prefix);
    let mut own = None;
    let mut last_pong = None;
    while stop.try_recv().is_err() {
        let _ = ports
            .v2
            .touchdown_listener
            .timed_wait(|_| {}, Duration::from_millis(5));
        while let Some(sample) = ports.v2.touchdown_subscriber.receive().expect("receive") {
            let state = *sample.payload();
            let (result, _) = bodies.answer(&state, 0);
            let (publisher, notifier, _, _) = own.get_or_insert_with(|| {
                let name = names.client_impact(state.client());
                let limits = ServiceLimits::CLIENT_IMPACT;
                let service =
                    open_existing_publish_subscribe::<ImpactResultV2>(&node, &name, limits)
                        .expect("the client's result service");
                let event = open_existing_event(&node, &name, limits).expect("its event");
                let publisher = service.publisher_builder().create().expect("publisher");
                let notifier = event.notifier_builder().create().expect("notifier");
                (publisher, notifier, service, event)
            });
            if state.body_id == PING_BODY_ID {
                publisher.send_copy(result).expect("pong");
                notifier.notify().expect("notify");
                last_pong = Some(result);
            } else {
                notifier.notify().expect("notify");
                if let Some(pong) = last_pong.filter(|_| stray) {
                    publisher.send_copy(pong).expect("stray pong");
                }
                thread::sleep(SAMPLE_DELAY);
                publisher.send_copy(result).expect("result");
            }
        }
    }
}

#[test]
fn the_client_takes_a_result_whose_event_came_first_without_waiting_for_its_timeout() {
    client_takes_late_results("event-first-client", false);
}

#[test]
fn the_client_takes_a_result_whose_event_came_first_with_another_sample() {
    client_takes_late_results("event-first-stray", true);
}

/// [`ROUNDS`] round trips of a real client against [`event_first_daemon`], each answered
/// well before the client's timeout.
fn client_takes_late_results(name: &str, stray: bool) {
    let prefix = unique_prefix(name);
    let (ready_tx, ready_rx) = mpsc::channel();
    let (stop_tx, stop_rx) = mpsc::channel();
    let stand_in = {
        let prefix = prefix.clone();
        thread::spawn(move || event_first_daemon(prefix, stray, ready_tx, stop_rx))
    };
    ready_rx.recv().expect("stand-in started");
    let mut client = Client::builder(&prefix)
        .source(source(42))
        .connect()
        .expect("connect");

    // A long timeout: a client that slept until it (the behaviour without re-checks) would
    // take it in full, one that re-checks takes milliseconds, or on a loaded machine at most
    // the re-check interval after the sample arrived. Half of it is a watchdog, not a timing
    // requirement.
    let timeout = Duration::from_secs(30);
    let mut latencies = Vec::new();
    for sequence in 0..ROUNDS {
        let start = Instant::now();
        let r = client
            .evaluate(touchdown(source(42), sequence), timeout)
            .expect("a result before the timeout");
        latencies.push(start.elapsed());
        assert_eq!(r.status_code(), Some(StatusCode::Ok), "{r:?}");
        assert_eq!(r.sequence, client.next_sequence() - 1);
    }
    stop_tx.send(()).expect("stand-in alive");
    stand_in.join().expect("stand-in ran");
    assert!(
        latencies.iter().all(|&l| l < timeout / 2),
        "round trips with early events took {latencies:?}"
    );
}
