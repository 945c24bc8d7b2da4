//! A publisher that floods the daemon must not starve a paced one (issue 6, item 7: what the
//! daemon does to contain a misbehaving publisher).
//!
//! The flooder publishes as fast as it can (blocking on the daemon's full buffer, as every
//! footstrike publisher does) and reads its results; the paced pipeline sends one touchdown
//! every 2 ms, as a capture pipeline would, and measures how long each takes to come back.

mod daemon_support;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use daemon_support::{RawClient, is_pong, source, touchdown, unique_prefix};
use footstrike::service::{Daemon, DaemonConfig};
use footstrike_msgs::StatusCode;

const PACED: u64 = 200;
const PACE: Duration = Duration::from_millis(2);

#[test]
fn a_flooding_publisher_does_not_starve_a_paced_one() {
    let prefix = unique_prefix("flood");
    let mut config = DaemonConfig::with_prefix(&prefix);
    // Both clients read every result; let neither lose results to the slow-subscriber rule.
    config.slow_subscriber_timeout = Duration::from_secs(10);
    let daemon = Daemon::spawn(config).expect("daemon starts");

    let stop = Arc::new(AtomicBool::new(false));
    let flooded = Arc::new(AtomicU64::new(0));
    let flooding = Arc::new(AtomicBool::new(false));
    // The flooder connects first, so its connection comes first in the daemon's subscriber.
    let flooder = {
        let (prefix, stop, flooded, flooding) = (
            prefix.clone(),
            stop.clone(),
            flooded.clone(),
            flooding.clone(),
        );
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
    let flood_rate = (flooded.load(Ordering::Relaxed) - flood_start) as f64 / elapsed.as_secs_f64();
    stop.store(true, Ordering::SeqCst);
    flooder.join().expect("flooder ran");
    daemon.stop().expect("daemon stops");

    latencies.sort();
    let p50 = latencies[latencies.len() / 2];
    let p99 = latencies[latencies.len() * 99 / 100];
    let max = *latencies.last().unwrap();
    eprintln!(
        "paced: {} of {PACED} answered, p50 {p50:?}, p99 {p99:?}, max {max:?}; \
         flooder meanwhile {flood_rate:.0} touchdowns/s",
        latencies.len()
    );
    assert_eq!(
        latencies.len() as u64,
        PACED,
        "a paced touchdown was never answered"
    );
    assert!(
        flood_rate > 10_000.0,
        "the flooder did not flood ({flood_rate:.0}/s)"
    );
    assert!(
        p99 < Duration::from_millis(50),
        "the paced pipeline waited behind the flood: p50 {p50:?}, p99 {p99:?}, max {max:?}"
    );
}
