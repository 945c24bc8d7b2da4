//! Re-checking for data after a wake-up that found none.
//!
//! iceoryx2 carries a sample and the event that announces it on two services. On one host the
//! sender publishes before it notifies, so a woken receiver always finds the sample. Across
//! hosts (the zenoh tunnel, `deploy/README.md` section 4) the two travel on separate channels
//! and the receiving tunnel can ingest the event a moment before the sample: the receiver
//! wakes, finds nothing, and, sleeping on events alone, would sleep until its timeout while
//! the sample sits in its buffer. Measured with `deploy/tunnel/trial.sh`: one touchdown at a
//! time took 0.32 s per round trip, most of it `footstrike send` sleeping out such waits.
//!
//! [`Recheck`] bounds that sleep. After an event that brought no data, the next waits are
//! capped at [`Recheck::FIRST`], then twice that, and so on up to [`Recheck::LAST`] (about
//! 51 ms in all over 10 waits); then waiting on events alone (and any periodic tick) resumes.
//! Data found ends the re-checks at once. A receiver that awaits data it was told of (a client
//! with results in flight) keeps re-checking at the last interval instead, and data found
//! while it still awaits more starts them again ([`Recheck::record_awaiting`]): events of
//! one listener coalesce, so the wake-up that brought one sample (another result, a repeated
//! readiness answer) may have taken the event of a sample still on its way. On one host the
//! re-checks cost a few extra wake-ups after an event whose sample an earlier receive already
//! took, and nothing while data flows.
//!
//! A receiver that does not know what is on its way (the daemon) cannot tell whether a wake-up
//! that brought data also took the early event of another sample. While it has senders on
//! another host (the daemon serving a client behind the tunnel) it re-checks after data as
//! after an empty event ([`Recheck::record_with_remote_senders`]): the re-checks start again
//! at [`Recheck::FIRST`] and end after [`Recheck::LAST`]. On one host a sample is published
//! before its event, so with local senders only data ends them.
//!
//! What does not hold: at the daemon, a touchdown that comes more than about 51 ms after its
//! event waits for the next event or the housekeeping tick (at most 1 s), and so does one
//! whose early event came in a wake-up that found other touchdowns while no remote client was
//! in the table yet (a remote client's first probe; the client probes again within 200 ms).

use std::time::Duration;

/// The state of the re-checks after an empty wake-up (see the [module docs](self)).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Recheck {
    /// Cap of the next wait; `None` when no re-check is due.
    next: Option<Duration>,
}

impl Recheck {
    /// The first re-check comes this long after the empty wake-up.
    pub const FIRST: Duration = Duration::from_micros(50);
    /// The last and longest re-check interval (`FIRST * 2^9`).
    pub const LAST: Duration = Duration::from_micros(25_600);

    /// No re-check due.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records what one wake-up found: whether an event woke the receiver (`by_event`; a
    /// timeout or a periodic tick otherwise) and whether any data was received after it.
    ///
    /// Data ends the re-checks; an event without data starts them at [`Recheck::FIRST`]; a
    /// wake-up without event and data doubles the interval, and ends the re-checks after
    /// [`Recheck::LAST`].
    pub fn record(&mut self, by_event: bool, found: bool) {
        self.next = if found {
            None
        } else if by_event {
            Some(Self::FIRST)
        } else {
            self.next
                .map(|d| d * 2)
                .filter(|&doubled| doubled <= Self::LAST)
        };
    }

    /// As [`Recheck::record`], for a receiver with senders on another host that does not know
    /// what is on its way (the daemon while it serves a client behind the tunnel): data found
    /// starts the re-checks at [`Recheck::FIRST`] instead of ending them, because the wake-up
    /// that brought it may also have taken the early event of a sample still in transit; they
    /// back off and end after [`Recheck::LAST`] as after an empty event.
    pub fn record_with_remote_senders(&mut self, by_event: bool, found: bool) {
        if found {
            self.next = Some(Self::FIRST);
        } else {
            self.record(by_event, false);
        }
    }

    /// As [`Recheck::record`], for a receiver that knows data is still on its way after this
    /// wake-up (a client with results in flight once it has taken what arrived): once
    /// started, the re-checks do not end after [`Recheck::LAST`] but go on at that interval,
    /// and data found starts them again at [`Recheck::FIRST`] instead of ending them (the
    /// event of the data still awaited may have come with this wake-up's). A sample that
    /// arrives long after its event (a loaded machine, a slow tunnel) is then still picked up
    /// within [`Recheck::LAST`] instead of at the caller's timeout. Before any event or data,
    /// nothing is due.
    pub fn record_awaiting(&mut self, by_event: bool, found: bool) {
        if found {
            self.next = Some(Self::FIRST);
            return;
        }
        let was = self.next;
        self.record(by_event, found);
        if self.next.is_none() && was.is_some() {
            self.next = Some(Self::LAST);
        }
    }

    /// The cap for the next wait, if a re-check is due.
    pub fn pending(&self) -> Option<Duration> {
        self.next
    }

    /// `timeout`, shortened to the pending re-check if there is one.
    pub fn cap(&self, timeout: Duration) -> Duration {
        self.next.map_or(timeout, |d| d.min(timeout))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LONG: Duration = Duration::from_secs(3);

    /// The pending cap, then the caps of empty wake-ups recorded with `record` until none is
    /// due.
    fn caps_until_the_end(r: &mut Recheck, record: fn(&mut Recheck, bool, bool)) -> Vec<Duration> {
        let mut caps = vec![r.cap(LONG)];
        loop {
            record(r, false, false);
            match r.pending() {
                Some(d) => caps.push(d),
                None => return caps,
            }
        }
    }

    /// [`Recheck::FIRST`] doubling to [`Recheck::LAST`]: ten caps.
    fn doubling_caps() -> Vec<Duration> {
        (0..10).map(|k| Recheck::FIRST * (1 << k)).collect()
    }

    #[test]
    fn no_recheck_until_an_event_brings_nothing() {
        let mut r = Recheck::new();
        assert_eq!(r.cap(LONG), LONG);
        r.record(false, false); // a tick that found nothing
        assert_eq!(r.pending(), None);
        r.record(true, true); // an event with its data
        assert_eq!(r.pending(), None);
        r.record(true, false); // an event whose data has not arrived yet
        assert_eq!(r.pending(), Some(Recheck::FIRST));
        assert_eq!(r.cap(LONG), Recheck::FIRST);
        assert_eq!(r.cap(Duration::from_micros(10)), Duration::from_micros(10));
    }

    #[test]
    fn empty_rechecks_back_off_to_the_last_interval_then_stop() {
        let mut r = Recheck::new();
        r.record(true, false);
        let caps = caps_until_the_end(&mut r, Recheck::record);
        assert_eq!(caps, doubling_caps());
        assert_eq!(*caps.last().unwrap(), Recheck::LAST);
        let total: Duration = caps.iter().sum();
        assert!(total > Duration::from_millis(50) && total < Duration::from_millis(52));
        assert_eq!(r.cap(LONG), LONG);
    }

    #[test]
    fn a_receiver_awaiting_data_keeps_rechecking_at_the_last_interval() {
        let mut r = Recheck::new();
        r.record_awaiting(false, false); // a tick before any event: nothing due
        assert_eq!(r.pending(), None);
        r.record_awaiting(true, false);
        for _ in 0..50 {
            r.record_awaiting(false, false);
        }
        assert_eq!(r.pending(), Some(Recheck::LAST));
        r.record(false, true); // the awaited data, nothing more in flight
        assert_eq!(r.pending(), None);
    }

    #[test]
    fn data_found_while_more_is_awaited_starts_the_rechecks_again() {
        // One wake-up took a sample and, with it, the coalesced event of a sample still on
        // its way: without re-checks the receiver would sleep until its timeout.
        let mut r = Recheck::new();
        r.record_awaiting(true, true);
        assert_eq!(r.pending(), Some(Recheck::FIRST));
        r.record_awaiting(false, false);
        assert_eq!(r.pending(), Some(Recheck::FIRST * 2));
        for _ in 0..50 {
            r.record_awaiting(false, false);
        }
        assert_eq!(r.pending(), Some(Recheck::LAST));
        r.record_awaiting(false, true); // a re-check found data, still more awaited
        assert_eq!(r.pending(), Some(Recheck::FIRST));
        r.record(false, true); // the rest: nothing in flight
        assert_eq!(r.pending(), None);
    }

    #[test]
    fn with_remote_senders_data_starts_the_rechecks_and_they_still_end() {
        let mut r = Recheck::new();
        r.record_with_remote_senders(false, false); // a tick: nothing due
        assert_eq!(r.pending(), None);
        r.record_with_remote_senders(true, true); // data, perhaps with another's early event
        let caps = caps_until_the_end(&mut r, Recheck::record_with_remote_senders);
        assert_eq!(caps, doubling_caps());
        r.record_with_remote_senders(true, false);
        r.record_with_remote_senders(false, false);
        r.record_with_remote_senders(false, true); // a re-check found data: start again
        assert_eq!(r.pending(), Some(Recheck::FIRST));
    }

    #[test]
    fn data_ends_the_rechecks_and_a_new_empty_event_restarts_them() {
        let mut r = Recheck::new();
        r.record(true, false);
        r.record(false, false);
        r.record(false, false);
        assert_eq!(r.pending(), Some(Recheck::FIRST * 4));
        r.record(false, true);
        assert_eq!(r.pending(), None);
        r.record(true, false);
        r.record(false, false);
        r.record(true, false);
        assert_eq!(r.pending(), Some(Recheck::FIRST));
    }
}
