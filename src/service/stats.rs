//! The daemon's counters: totals, per status code and per source, and the periodic stats log.
//!
//! Every touchdown is counted exactly once as evaluated or rejected; every answer sent
//! (results and pongs) as published. A result that could not be delivered to a slow
//! subscriber is counted in `dropped` (per subscriber and result); a failed send in
//! `publish_failures`. Per source the daemon also watches the sequence numbers: a jump is a
//! gap (`missing` adds up the skipped numbers), which reveals touchdowns lost or never sent
//! upstream of the daemon.

use std::collections::BTreeMap;

use footstrike_msgs::{SourceId, StatusCode, V2, Wire};

use super::bodies::Answered;
use super::clients::ClientCounters;

/// At most this many sources are tracked one by one; further sources are summed in
/// [`Stats::other_sources`].
pub const MAX_TRACKED_SOURCES: usize = 4096;

/// Counters of one source.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SourceStats {
    /// Touchdowns received (probes excluded).
    pub received: u64,
    /// Of those, rejected with an error status.
    pub rejected: u64,
    /// Last sequence number seen.
    pub last_sequence: Option<u64>,
    /// Number of times the sequence did not continue with `last + 1`.
    pub gaps: u64,
    /// Sum of the sequence numbers skipped by forward jumps.
    pub missing: u64,
}

/// All counters of a daemon since it started.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Stats {
    /// Touchdowns received (probes excluded).
    pub received: u64,
    /// Of `received`, those on the version-2 services.
    pub received_v2: u64,
    /// Readiness probes answered with `Pong` (both versions).
    pub probes: u64,
    /// Touchdowns evaluated with status `Ok`.
    pub evaluated: u64,
    /// Touchdowns answered with an error status.
    pub rejected: u64,
    /// Rejections by status code (index = code).
    pub rejected_by_code: [u64; StatusCode::ALL.len()],
    /// Answers (results and pongs) sent.
    pub published: u64,
    /// Answers whose send failed (logged).
    pub publish_failures: u64,
    /// Deliveries of a result to one subscriber dropped because that subscriber's buffer
    /// stayed full longer than the slow-subscriber timeout.
    pub dropped: u64,
    /// Dead nodes whose resources the daemon removed.
    pub dead_nodes_cleaned: u64,
    /// Per-source counters (first [`MAX_TRACKED_SOURCES`] sources).
    pub sources: BTreeMap<SourceId, SourceStats>,
    /// Touchdowns from sources beyond [`MAX_TRACKED_SOURCES`].
    pub other_sources: u64,
    /// The version-2 clients with result services of their own: joined, refused, left,
    /// gone, and their control requests (updated on the housekeeping tick and at stop).
    pub clients: ClientCounters,
    /// Clients served at the last housekeeping tick.
    pub clients_served: u64,
}

impl Stats {
    /// Counts one answered message of wire version `W` from `source` with `sequence`
    /// ([`Stats::count`], and `received_v2` for a version-2 touchdown).
    pub fn count_on<W: Wire>(&mut self, source: SourceId, sequence: u64, answered: Answered) {
        if W::VERSION == V2::VERSION && answered != Answered::Probe {
            self.received_v2 += 1;
        }
        self.count(source, sequence, answered);
    }

    /// Counts one answered message from `source` with `sequence`.
    pub fn count(&mut self, source: SourceId, sequence: u64, answered: Answered) {
        let rejected = match answered {
            Answered::Probe => {
                self.probes += 1;
                return;
            }
            Answered::Evaluated => {
                self.evaluated += 1;
                false
            }
            Answered::Rejected(code) => {
                self.rejected += 1;
                self.rejected_by_code[code as usize] += 1;
                true
            }
        };
        self.received += 1;
        let tracked = self.sources.len();
        let entry = match self.sources.get_mut(&source) {
            Some(e) => e,
            None if tracked < MAX_TRACKED_SOURCES => self.sources.entry(source).or_default(),
            None => {
                self.other_sources += 1;
                return;
            }
        };
        entry.received += 1;
        entry.rejected += u64::from(rejected);
        if let Some(last) = entry.last_sequence
            && sequence != last.wrapping_add(1)
        {
            entry.gaps += 1;
            if sequence > last {
                entry.missing += sequence - last - 1;
            }
        }
        entry.last_sequence = Some(sequence);
    }

    /// Total sequence gaps over all tracked sources.
    pub fn sequence_gaps(&self) -> u64 {
        self.sources.values().map(|s| s.gaps).sum()
    }

    /// Logs the totals and every source active since `since` (the stats of the last log), at
    /// info level; warns when results were dropped or sends failed in between. Logs nothing
    /// when nothing changed.
    pub fn log_since(&self, since: &Stats) {
        if self == since {
            return;
        }
        let by_code = StatusCode::ALL
            .iter()
            .filter(|c| self.rejected_by_code[**c as usize] > 0)
            .map(|c| format!("{c:?}={}", self.rejected_by_code[*c as usize]))
            .collect::<Vec<_>>()
            .join(",");
        tracing::info!(
            received = self.received,
            received_v2 = self.received_v2,
            evaluated = self.evaluated,
            rejected = self.rejected,
            rejected_by_code = %by_code,
            probes = self.probes,
            published = self.published,
            dropped = self.dropped,
            publish_failures = self.publish_failures,
            sequence_gaps = self.sequence_gaps(),
            sources = self.sources.len() as u64 + u64::from(self.other_sources > 0),
            dead_nodes_cleaned = self.dead_nodes_cleaned,
            clients = self.clients_served,
            clients_joined = self.clients.joined,
            clients_refused = self.clients.refused,
            clients_left = self.clients.left,
            clients_gone = self.clients.gone,
            foreign = self.clients.foreign,
            unroutable = self.clients.unroutable,
            control_requests = self.clients.requests,
            control_refused = self.clients.requests_refused,
            bodies_registered = self.clients.bodies_registered,
            bodies_removed = self.clients.bodies_removed,
            client_results_dropped = self.clients.results_dropped,
            "stats"
        );
        for (source, s) in &self.sources {
            let before = since.sources.get(source).copied().unwrap_or_default();
            if *s != before {
                tracing::info!(
                    source = %source,
                    received = s.received,
                    rejected = s.rejected,
                    last_sequence = s.last_sequence,
                    gaps = s.gaps,
                    missing = s.missing,
                    "source stats"
                );
            }
        }
        if self.dropped > since.dropped {
            tracing::warn!(
                dropped = self.dropped - since.dropped,
                "results dropped for slow subscribers since the last stats (their buffers stayed full)"
            );
        }
        if self.clients.results_dropped > since.clients.results_dropped {
            tracing::warn!(
                dropped = self.clients.results_dropped - since.clients.results_dropped,
                "results dropped for clients whose own buffers were full since the last stats"
            );
        }
        if self.publish_failures > since.publish_failures {
            tracing::warn!(
                failures = self.publish_failures - since.publish_failures,
                "result sends failed since the last stats"
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use footstrike_msgs::Foot;

    #[test]
    fn counts_each_message_once_and_sees_gaps() {
        let a = SourceId::new(1, 0, Foot::Left);
        let b = SourceId::new(2, 0, Foot::Right);
        let mut s = Stats::default();
        s.count(a, 0, Answered::Probe);
        s.count(a, 0, Answered::Evaluated);
        s.count(a, 1, Answered::Rejected(StatusCode::QNotFinite));
        s.count(a, 5, Answered::Evaluated); // skipped 2, 3, 4
        s.count(b, 9, Answered::Evaluated);
        s.count(b, 10, Answered::Evaluated);
        assert_eq!(
            (s.received, s.evaluated, s.rejected, s.probes),
            (5, 4, 1, 1)
        );
        assert_eq!(s.rejected_by_code[StatusCode::QNotFinite as usize], 1);
        let sa = s.sources[&a];
        assert_eq!(
            (sa.received, sa.rejected, sa.gaps, sa.missing),
            (3, 1, 1, 3)
        );
        assert_eq!(s.sources[&b].gaps, 0);
        assert_eq!(s.sequence_gaps(), 1);
    }

    #[test]
    fn version_2_touchdowns_are_counted_among_all_and_on_their_own() {
        let a = SourceId::new(1, 0, Foot::Left);
        let mut s = Stats::default();
        s.count_on::<footstrike_msgs::V1>(a, 0, Answered::Evaluated);
        s.count_on::<V2>(a, 0, Answered::Probe);
        s.count_on::<V2>(a, 1, Answered::Evaluated);
        s.count_on::<V2>(a, 2, Answered::Rejected(StatusCode::InvalidOption));
        assert_eq!((s.received, s.received_v2, s.probes), (3, 2, 1));
        assert_eq!(s.rejected_by_code[StatusCode::InvalidOption as usize], 1);
    }

    #[test]
    fn sources_beyond_the_cap_are_summed() {
        let mut s = Stats::default();
        for p in 0..(MAX_TRACKED_SOURCES as u32 + 3) {
            s.count(SourceId::new(p, 0, Foot::Unknown), 0, Answered::Evaluated);
        }
        assert_eq!(s.sources.len(), MAX_TRACKED_SOURCES);
        assert_eq!(s.other_sources, 3);
        assert_eq!(s.received, MAX_TRACKED_SOURCES as u64 + 3);
    }
}
