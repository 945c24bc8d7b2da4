//! How long footstrike waits: the timeouts a listener and a deadline can keep.
//!
//! iceoryx2 (0.10) waits in `Listener::timed_wait` on a Unix datagram socket whose receive
//! timeout (`SO_RCVTIMEO`) it sets to the timeout in whole microseconds, and to that socket
//! option a zero means "no timeout". A wait shorter than one microsecond, such as what is left
//! of a deadline that has all but passed, would therefore block until the next notification,
//! and for ever when none comes (a client waiting for a daemon that has died). At the other
//! end, `Instant + Duration` panics past what the clock can count, and the socket timeout's
//! seconds are a signed number. So every timeout a user gives (the client library's, the
//! Python package's, the command lines') is kept within [`SHORTEST_LISTENER_TIMEOUT`] and
//! [`LONGEST_TIMEOUT`]: [`listener_timeout`] for a listener's timed wait, [`deadline_after`]
//! for a deadline, [`timeout_from_secs`] and [`option_seconds`] for seconds as given. (The
//! WaitSet is not affected at the short end: its epoll wait rounds up to the next
//! millisecond.)

use std::time::{Duration, Instant};

/// The shortest timeout a listener is given: one microsecond, the resolution of its socket
/// timeout.
pub const SHORTEST_LISTENER_TIMEOUT: Duration = Duration::from_micros(1);

/// The longest timeout footstrike keeps, about a century: a longer one (`Duration::MAX`,
/// `1e30` seconds) waits this long, which is "no limit" for any run, and both the clock and
/// the socket timeout can count it.
pub const LONGEST_TIMEOUT: Duration = Duration::from_secs(100 * 365 * 24 * 3600);

/// `timeout` within [`SHORTEST_LISTENER_TIMEOUT`] and [`LONGEST_TIMEOUT`], for a listener's
/// timed wait: a wait that should end at once ends within a microsecond instead of never.
pub fn listener_timeout(timeout: Duration) -> Duration {
    timeout.clamp(SHORTEST_LISTENER_TIMEOUT, LONGEST_TIMEOUT)
}

/// The instant `timeout` from now, `timeout` at most [`LONGEST_TIMEOUT`] (where
/// `Instant::now() + timeout` would panic for `Duration::MAX`).
pub fn deadline_after(timeout: Duration) -> Instant {
    Instant::now() + timeout.min(LONGEST_TIMEOUT)
}

/// `seconds` as a timeout: `None` unless finite and positive; more than [`LONGEST_TIMEOUT`]
/// is [`LONGEST_TIMEOUT`] (where `Duration::from_secs_f64` would panic from about 1.8e19 s).
pub fn timeout_from_secs(seconds: f64) -> Option<Duration> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return None;
    }
    Some(Duration::try_from_secs_f64(seconds).map_or(LONGEST_TIMEOUT, |d| d.min(LONGEST_TIMEOUT)))
}

/// [`timeout_from_secs`] for the command-line option `--name`: an error naming the option
/// when the seconds are not positive and finite.
pub fn option_seconds(name: &str, seconds: f64) -> Result<Duration, String> {
    timeout_from_secs(seconds)
        .ok_or_else(|| format!("--{name} must be a positive number of seconds, found {seconds}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::ServiceLimits;

    #[test]
    fn a_timeout_under_a_microsecond_becomes_one_microsecond() {
        assert_eq!(listener_timeout(Duration::ZERO), SHORTEST_LISTENER_TIMEOUT);
        assert_eq!(
            listener_timeout(Duration::from_nanos(999)),
            SHORTEST_LISTENER_TIMEOUT
        );
        let longer = Duration::from_nanos(1_001);
        assert_eq!(listener_timeout(longer), longer);
        assert_eq!(listener_timeout(Duration::MAX), LONGEST_TIMEOUT);
    }

    #[test]
    fn deadlines_and_seconds_are_kept_within_the_longest_timeout() {
        let far = deadline_after(Duration::MAX);
        assert!(far > Instant::now() + LONGEST_TIMEOUT - Duration::from_secs(60));
        let soon = deadline_after(Duration::from_millis(5));
        assert!(soon <= Instant::now() + Duration::from_millis(5));
        assert_eq!(timeout_from_secs(0.25), Some(Duration::from_millis(250)));
        assert_eq!(timeout_from_secs(1e30), Some(LONGEST_TIMEOUT));
        assert_eq!(timeout_from_secs(1e19), Some(LONGEST_TIMEOUT));
        assert_eq!(timeout_from_secs(f64::MAX), Some(LONGEST_TIMEOUT));
        for bad in [0.0, -1.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            assert_eq!(timeout_from_secs(bad), None, "{bad}");
            let e = option_seconds("result-timeout", bad).unwrap_err();
            assert_eq!(
                e,
                format!("--result-timeout must be a positive number of seconds, found {bad}")
            );
        }
        assert_eq!(option_seconds("stall", 1e30), Ok(LONGEST_TIMEOUT));
    }

    /// A real listener, no notification: a wait of 500 ns must end. Without
    /// [`listener_timeout`] it blocks for good (the watchdog then fails the test).
    #[test]
    fn a_listener_told_to_wait_under_a_microsecond_returns() {
        use iceoryx2::prelude::*;
        use std::sync::mpsc;

        let (done_tx, done) = mpsc::channel();
        std::thread::spawn(move || {
            let node = NodeBuilder::new().create::<ipc::Service>().expect("node");
            let unique = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos());
            let name = format!("fs-test/{}/listener-timeout/{unique}", std::process::id());
            let event = crate::service::create_event(&node, &name, ServiceLimits::TOUCHDOWN)
                .expect("event service");
            let listener = event.listener_builder().create().expect("listener");
            let waits: Vec<_> = [Duration::ZERO, Duration::from_nanos(500)]
                .into_iter()
                .map(|t| listener.timed_wait(|_| {}, listener_timeout(t)).is_ok())
                .collect();
            let _ = done_tx.send(waits);
        });
        let waits = done
            .recv_timeout(Duration::from_secs(60))
            .expect("the waits under a microsecond returned (watchdog 60 s)");
        assert_eq!(waits, [true, true], "both waits ended without an error");
    }
}
