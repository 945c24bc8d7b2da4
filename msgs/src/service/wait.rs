//! How long a listener may be told to wait.
//!
//! iceoryx2 (0.10) waits in `Listener::timed_wait` on a Unix datagram socket whose receive
//! timeout (`SO_RCVTIMEO`) it sets to the timeout in whole microseconds, and to that socket
//! option a zero means "no timeout". A wait shorter than one microsecond, such as what is left
//! of a deadline that has all but passed, would therefore block until the next notification,
//! and for ever when none comes (a client waiting for a daemon that has died). Every timed
//! listener wait goes through [`listener_timeout`]. (The WaitSet is not affected: its epoll
//! wait rounds up to the next millisecond.)

use std::time::Duration;

/// The shortest timeout a listener is given: one microsecond, the resolution of its socket
/// timeout.
pub const SHORTEST_LISTENER_TIMEOUT: Duration = Duration::from_micros(1);

/// `timeout`, but at least [`SHORTEST_LISTENER_TIMEOUT`], so that a wait that should end at
/// once ends within a microsecond instead of never.
pub fn listener_timeout(timeout: Duration) -> Duration {
    timeout.max(SHORTEST_LISTENER_TIMEOUT)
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
        assert_eq!(listener_timeout(Duration::MAX), Duration::MAX);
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
