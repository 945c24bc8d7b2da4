//! Clients whose wake-up events reach the daemon while it consumes earlier ones: the daemon
//! must keep waking for each of them.
//!
//! With eight event-woken clients sending at once, the daemon that consumed a listener's
//! events only when that listener had fired sometimes stopped waking for touchdown events for
//! good: from then on it answered one touchdown per housekeeping tick (1 s), which the
//! daemon's per-source counters showed as ten touchdowns every ten seconds. In iceoryx2 0.10 a
//! listener keeps a notification state beside its socket, and a notifier whose event comes
//! while the listener is being consumed can, by our reading of its code, leave that state
//! "notified" with the socket empty, after which every notifier skips its send; a WaitSet only
//! watches the socket. The daemon now consumes the listeners of each wake-up once more before
//! it sleeps, until a consume finds no event (`src/service/daemon.rs`, `serve_available`).
//!
//! The daemon runs as the `footstrike serve` child process, and the clients connect while it
//! starts. Each trial is eight clients of the client library, on threads of their own, sending
//! 50 000 round trips each back to back. The old handling got stuck in 3 of 12 such trials
//! (and in none of 6 in which the clients connected after the daemon was ready); a stuck trial
//! does not finish within its watchdog. The test can therefore miss the regression in a given
//! run. Only the watchdog is timed.

use std::sync::mpsc;
use std::sync::{Arc, Barrier};
use std::thread;
use std::time::{Duration, Instant};

use footstrike_client::Client;
use footstrike_testkit::ports::{source, touchdown};
use footstrike_testkit::{ServeCommand, unique_prefix};

use crate::util::BIN;

/// Clients at once, each on its own thread and node.
const CLIENTS: u32 = 8;
/// Round trips of each client in a trial: about five seconds for all of them on a 2-core
/// machine, about 14 hours at one a second.
const ROUND_TRIPS: u64 = 50_000;
/// Daemons started, each with its clients connecting while it starts.
const TRIALS: usize = 3;
/// The bound on each client's connect and each answer.
const ANSWER: Duration = Duration::from_secs(60);
/// The bound on each trial.
const WATCHDOG: Duration = Duration::from_secs(120);

#[test]
fn event_woken_clients_sending_at_once_keep_waking_the_daemon() {
    for trial in 0..TRIALS {
        clients_at_once(trial);
    }
}

/// One daemon, and [`CLIENTS`] clients connecting while it starts, then sending their round
/// trips back to back.
fn clients_at_once(trial: usize) {
    let prefix = unique_prefix("wakeups");
    let daemon = ServeCommand::new(BIN)
        .args(["--prefix", prefix.as_str()])
        .spawn()
        .expect("footstrike serve starts");
    let barrier = Arc::new(Barrier::new(CLIENTS as usize));
    let (done, finished) = mpsc::channel();
    let start = Instant::now();
    for c in 0..CLIENTS {
        let (prefix, barrier, done) = (prefix.clone(), barrier.clone(), done.clone());
        thread::spawn(move || {
            let src = source(100 + c);
            let outcome = (|| -> Result<u64, String> {
                let mut client = Client::builder(&prefix)
                    .source(src)
                    .ready_timeout(ANSWER)
                    .connect()
                    .map_err(|e| format!("connect: {e}"))?;
                barrier.wait();
                let mut ok = 0u64;
                for sequence in 0..ROUND_TRIPS {
                    let r = client
                        .evaluate(touchdown(src, sequence), ANSWER)
                        .map_err(|e| format!("touchdown {sequence}: {e}"))?;
                    if r.sequence != sequence {
                        return Err(format!("touchdown {sequence} answered as {}", r.sequence));
                    }
                    ok += u64::from(r.is_ok());
                }
                Ok(ok)
            })();
            let _ = done.send((c, outcome));
        });
    }
    for _ in 0..CLIENTS {
        let left = WATCHDOG.saturating_sub(start.elapsed());
        let (c, outcome) = finished.recv_timeout(left).unwrap_or_else(|_| {
            panic!(
                "trial {trial}: the clients' {ROUND_TRIPS} round trips each did not finish \
                 within {WATCHDOG:?}: the daemon no longer wakes for their events (daemon log: \
                 {:?})",
                daemon.log_file()
            )
        });
        let ok = outcome.unwrap_or_else(|e| panic!("trial {trial}, client {c}: {e}"));
        assert_eq!(ok, ROUND_TRIPS, "client {c}: every touchdown answered ok");
    }
    eprintln!(
        "trial {trial}: {CLIENTS} clients x {ROUND_TRIPS} round trips in {:?}",
        start.elapsed()
    );
    daemon.stop().expect("the daemon stops");
}
