//! A publisher that floods the daemon must not starve a paced one, nor a client's control
//! requests: what the daemon does to contain a misbehaving publisher.
//!
//! The flooder publishes as fast as it can (blocking on the daemon's full buffer, as every
//! footstrike publisher does) and reads its results; the paced pipeline sends one touchdown
//! every 2 ms, as a capture pipeline would, and measures how long each takes to come back:
//! once polling with a raw client, once with the client library sleeping between results.
//!
//! What is asserted holds on a loaded machine too: every paced touchdown is answered, each
//! within its generous watchdog, while the flooder sent at least five times as many. The
//! latencies are printed, not asserted (they measure the machine as much as the daemon).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use footstrike::model::BodyParameters;
use footstrike::service::{Daemon, DaemonConfig};
use footstrike_client::Client;
use footstrike_msgs::StatusCode;
use footstrike_testkit::ports::{RawClient, is_pong, source, touchdown};
use footstrike_testkit::unique_prefix;

const PACED: u64 = 200;
const PACE: Duration = Duration::from_millis(2);
/// The flooder must send at least this many touchdowns per paced one for the run to be a
/// flood.
const FLOOD_FACTOR: u64 = 5;

/// A publisher on its own thread sending as fast as it can until `stop`, reading (and
/// discarding) the results; returns once it floods, with the count of touchdowns it sent.
fn start_flooder(prefix: &str, stop: Arc<AtomicBool>) -> (thread::JoinHandle<()>, Arc<AtomicU64>) {
    let flooded = Arc::new(AtomicU64::new(0));
    let flooding = Arc::new(AtomicBool::new(false));
    let handle = {
        let (prefix, flooded, flooding) = (prefix.to_owned(), flooded.clone(), flooding.clone());
        thread::spawn(move || {
            let src = source(900);
            let client = RawClient::connect(&prefix);
            assert!(
                client.ping(src, Duration::from_secs(20)),
                "no pong (flooder)"
            );
            flooding.store(true, Ordering::SeqCst);
            let mut sequence = 0;
            let mut results = Vec::new();
            while !stop.load(Ordering::Relaxed) {
                for _ in 0..64 {
                    client.send(&touchdown(src, sequence));
                    sequence += 1;
                }
                results.clear();
                client.drain(&mut results);
                flooded.fetch_add(64, Ordering::Relaxed);
            }
        })
    };
    while !flooding.load(Ordering::SeqCst) {
        thread::sleep(Duration::from_millis(1));
    }
    (handle, flooded)
}

/// p50, p99 and max of `latencies`.
fn percentiles(mut latencies: Vec<Duration>) -> (Duration, Duration, Duration) {
    latencies.sort();
    let n = latencies.len();
    (latencies[n / 2], latencies[n * 99 / 100], latencies[n - 1])
}

#[test]
fn a_flooding_publisher_does_not_starve_a_paced_one() {
    let prefix = unique_prefix("flood");
    let mut config = DaemonConfig::with_prefix(&prefix);
    // Both clients read every result; let neither lose results to the slow-subscriber rule.
    config.slow_subscriber_timeout = Duration::from_secs(10);
    let daemon = Daemon::spawn(config).expect("daemon starts");

    let stop = Arc::new(AtomicBool::new(false));
    // The flooder connects first, so its connection comes first in the daemon's subscriber.
    let (flooder, flooded) = start_flooder(&prefix, stop.clone());

    let src = source(901);
    let client = RawClient::connect(&prefix);
    assert!(client.ping(src, Duration::from_secs(20)), "no pong (paced)");
    let flood_start = flooded.load(Ordering::Relaxed);
    let started = Instant::now();
    let mut latencies = Vec::new();
    let mut results = Vec::new();
    for sequence in 0..PACED {
        let sent = Instant::now();
        client.send(&touchdown(src, sequence));
        let mut answered = false;
        while !answered && sent.elapsed() < Duration::from_secs(5) {
            results.clear();
            client.drain(&mut results);
            answered = results.iter().any(|r| {
                !is_pong(r)
                    && r.source == src
                    && r.sequence == sequence
                    && r.status_code() == Some(StatusCode::Ok)
            });
            if !answered {
                std::hint::spin_loop();
            }
        }
        latencies.push(sent.elapsed());
        if !answered {
            break;
        }
        thread::sleep(PACE.saturating_sub(sent.elapsed()));
    }
    let elapsed = started.elapsed();
    let flood_count = flooded.load(Ordering::Relaxed) - flood_start;
    let flood_rate = flood_count as f64 / elapsed.as_secs_f64();
    stop.store(true, Ordering::SeqCst);
    flooder.join().expect("flooder ran");
    daemon.stop().expect("daemon stops");

    let answered = latencies.len() as u64;
    let (p50, p99, max) = percentiles(latencies);
    eprintln!(
        "paced (raw, polling): {answered} of {PACED} answered, p50 {p50:?}, p99 {p99:?}, \
         max {max:?}; flooder meanwhile {flood_rate:.0} touchdowns/s"
    );
    assert_eq!(answered, PACED, "a paced touchdown was never answered");
    assert!(
        flood_count >= FLOOD_FACTOR * PACED,
        "the flooder did not flood ({flood_count} touchdowns beside {PACED})"
    );
}

/// The same with the client library, which sleeps on the result event between results (as
/// `footstrike send` and `footstrike-replay` do) and must read the flooder's results too
/// (every client receives every result). The daemon's defaults apply (slow-subscriber
/// timeout 100 ms).
#[test]
fn a_client_that_sleeps_between_results_is_served_beside_a_flood() {
    let prefix = unique_prefix("flood-lib");
    let daemon = Daemon::spawn(DaemonConfig::with_prefix(&prefix)).expect("daemon starts");
    let stop = Arc::new(AtomicBool::new(false));
    let (flooder, flooded) = start_flooder(&prefix, stop.clone());

    let src = source(902);
    let mut client = Client::builder(&prefix)
        .source(src)
        .connect()
        .expect("connect beside the flood");
    let flood_start = flooded.load(Ordering::Relaxed);
    let started = Instant::now();
    let mut latencies = Vec::new();
    let mut failures = Vec::new();
    for sequence in 0..PACED {
        let sent = Instant::now();
        match client.evaluate(touchdown(src, sequence), Duration::from_secs(2)) {
            Ok(r) if r.status_code() == Some(StatusCode::Ok) => latencies.push(sent.elapsed()),
            other => failures.push((sequence, format!("{other:?}"))),
        }
        thread::sleep(PACE.saturating_sub(sent.elapsed()));
    }
    let elapsed = started.elapsed();
    let flood_count = flooded.load(Ordering::Relaxed) - flood_start;
    let flood_rate = flood_count as f64 / elapsed.as_secs_f64();
    stop.store(true, Ordering::SeqCst);
    flooder.join().expect("flooder ran");
    let stats = daemon.stop().expect("daemon stops");

    assert!(
        failures.is_empty(),
        "not answered beside the flood: {failures:?}"
    );
    let (p50, p99, max) = percentiles(latencies);
    eprintln!(
        "paced (client library, sleeping): {PACED} answered, p50 {p50:?}, p99 {p99:?}, \
         max {max:?}; flooder meanwhile {flood_rate:.0} touchdowns/s; results dropped for \
         slow subscribers {}",
        stats.dropped
    );
    assert!(
        flood_count >= FLOOD_FACTOR * PACED,
        "the flooder did not flood ({flood_count} touchdowns beside {PACED})"
    );
}

/// A spinning daemon under a flood does not go back to its WaitSet between touchdowns, so it
/// serves control requests while it answers them: a client that connects beside the flood
/// registers a body and gets a result computed with it.
#[test]
fn a_spinning_daemon_serves_a_body_registration_beside_a_flood() {
    let prefix = unique_prefix("flood-spin-control");
    let mut config = DaemonConfig::with_prefix(&prefix);
    // Longer than any pause of the flood, so that the daemon stays in its spin throughout.
    config.spin = Duration::from_secs(2);
    config.slow_subscriber_timeout = Duration::from_secs(10);
    let daemon = Daemon::spawn(config).expect("daemon starts");

    let stop = Arc::new(AtomicBool::new(false));
    let (flooder, flooded) = start_flooder(&prefix, stop.clone());
    let flood_start = flooded.load(Ordering::Relaxed);

    let src = source(902);
    let mut client = Client::builder(&prefix)
        .source(src)
        .ready_timeout(Duration::from_secs(60))
        .connect()
        .expect("the client connects beside the flood");
    let subject = BodyParameters::scaled_to(58.0, 1.66).expect("a physical subject");
    let registered = client.register_parameters(&subject);
    let result = registered.as_ref().ok().map(|&id| {
        let mut state = touchdown(src, 0);
        state.body_id = id;
        client
            .evaluate(state, Duration::from_secs(60))
            .expect("an answer beside the flood")
    });
    let flood_count = flooded.load(Ordering::Relaxed) - flood_start;
    stop.store(true, Ordering::SeqCst);
    flooder.join().expect("flooder ran");
    daemon.stop().expect("daemon stops");

    let id = registered.expect("the body is registered beside the flood");
    let result = result.expect("a result");
    assert_eq!(result.status_code(), Some(StatusCode::Ok), "{result:?}");
    assert_eq!(result.body_id, id);
    assert!(flood_count > 0, "the flooder did not flood");
}
