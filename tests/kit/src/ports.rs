//! Raw iceoryx2 ports of a daemon prefix, built only from the documented QoS numbers
//! (`ServiceLimits`, safe overflow off, history 0): a client ([`RawClient`]) and a scripted
//! stand-in daemon ([`StandIn`]). Deterministic touchdowns ([`touchdown`]) and the "result
//! equals the model" assertion ([`assert_numbers_equal_model`]).
//!
//! None of this uses the daemon's own `service::ports` code: it checks that a client or a
//! daemon written from `docs/daemon.md` interoperates with footstrike's.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use footstrike_msgs::service::{ServiceLimits, listener_timeout};
use footstrike_msgs::{
    Foot, ImpactResult, ImpactResultV2, PING_BODY_ID, ServiceNames, SourceId, StatusCode,
    TouchdownMessage, TouchdownState, TouchdownStateV2, V1, Wire,
};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};

/// The four services of one wire version of a daemon prefix (version 1:
/// `<prefix>/touchdown` and `<prefix>/impact`; version 2: `<prefix>/v2/...`), each a
/// publish-subscribe service with its paired event service.
pub struct Services<W: Wire = V1> {
    pub touchdown: publish_subscribe::PortFactory<ipc::Service, W::Touchdown, ()>,
    pub touchdown_event: event::PortFactory<ipc::Service>,
    pub impact: publish_subscribe::PortFactory<ipc::Service, W::Result, ()>,
    pub impact_event: event::PortFactory<ipc::Service>,
}

/// A node that leaves signals to the test process.
pub fn node() -> Node<ipc::Service> {
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .expect("node")
}

impl<W: Wire> Services<W> {
    /// Opens (or creates) the services of version `W` under `prefix` with
    /// [`ServiceLimits::TOUCHDOWN`] and [`ServiceLimits::IMPACT`].
    pub fn open_or_create(node: &Node<ipc::Service>, prefix: &str) -> Services<W> {
        let names = ServiceNames::new(prefix);
        let td = ServiceLimits::TOUCHDOWN;
        let im = ServiceLimits::IMPACT;
        let td_name: ServiceName = W::touchdown_service(&names).try_into().unwrap();
        let im_name: ServiceName = W::impact_service(&names).try_into().unwrap();
        let touchdown = node
            .service_builder(&td_name)
            .publish_subscribe::<W::Touchdown>()
            .max_publishers(td.max_publishers)
            .max_subscribers(td.max_subscribers)
            .max_nodes(td.max_nodes)
            .subscriber_max_buffer_size(td.subscriber_buffer)
            .history_size(0)
            .enable_safe_overflow(false)
            .open_or_create()
            .expect("touchdown service");
        let touchdown_event = node
            .service_builder(&td_name)
            .event()
            .max_notifiers(td.max_publishers)
            .max_listeners(td.max_subscribers)
            .max_nodes(td.max_nodes)
            .open_or_create()
            .expect("touchdown event");
        let impact = node
            .service_builder(&im_name)
            .publish_subscribe::<W::Result>()
            .max_publishers(im.max_publishers)
            .max_subscribers(im.max_subscribers)
            .max_nodes(im.max_nodes)
            .subscriber_max_buffer_size(im.subscriber_buffer)
            .history_size(0)
            .enable_safe_overflow(false)
            .open_or_create()
            .expect("impact service");
        let impact_event = node
            .service_builder(&im_name)
            .event()
            .max_notifiers(im.max_publishers)
            .max_listeners(im.max_subscribers)
            .max_nodes(im.max_nodes)
            .open_or_create()
            .expect("impact event");
        Services {
            touchdown,
            touchdown_event,
            impact,
            impact_event,
        }
    }
}

/// A raw iceoryx2 client of one daemon: touchdown publisher + notifier, result subscriber +
/// listener. One per thread (iceoryx2 ports are not `Send`).
pub struct RawClient {
    pub publisher: Publisher<ipc::Service, TouchdownState, ()>,
    pub notifier: Notifier<ipc::Service>,
    pub subscriber: Subscriber<ipc::Service, ImpactResult, ()>,
    pub listener: Listener<ipc::Service>,
    pub node: Node<ipc::Service>,
}

impl RawClient {
    /// Opens (or creates) the daemon's services under `prefix`; the result subscriber buffers
    /// `result_buffer` samples.
    pub fn connect_with_buffer(prefix: &str, result_buffer: usize) -> RawClient {
        let node = node();
        let services = Services::<V1>::open_or_create(&node, prefix);
        let subscriber = services
            .impact
            .subscriber_builder()
            .buffer_size(result_buffer)
            .create()
            .expect("result subscriber");
        let listener = services
            .impact_event
            .listener_builder()
            .create()
            .expect("listener");
        let publisher = services
            .touchdown
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .create()
            .expect("touchdown publisher");
        let notifier = services
            .touchdown_event
            .notifier_builder()
            .create()
            .expect("notifier");
        RawClient {
            publisher,
            notifier,
            subscriber,
            listener,
            node,
        }
    }

    /// [`RawClient::connect_with_buffer`] with the full result buffer.
    pub fn connect(prefix: &str) -> RawClient {
        Self::connect_with_buffer(prefix, ServiceLimits::IMPACT.subscriber_buffer)
    }

    /// Publishes one touchdown and notifies the daemon.
    pub fn send(&self, state: &TouchdownState) {
        self.publisher.send_copy(*state).expect("send touchdown");
        self.notifier.notify().expect("notify");
    }

    /// Every result available now.
    pub fn drain(&self, out: &mut Vec<ImpactResult>) {
        while let Some(sample) = self.subscriber.receive().expect("receive result") {
            out.push(*sample.payload());
        }
    }

    /// Waits up to `timeout` for a result event, then takes every available result.
    pub fn wait_and_drain(&self, out: &mut Vec<ImpactResult>, timeout: Duration) {
        let _ = self.listener.try_wait(|_| {});
        let before = out.len();
        self.drain(out);
        if out.len() == before {
            let _ = self.listener.timed_wait(|_| {}, listener_timeout(timeout));
            self.drain(out);
        }
    }

    /// Sends readiness probes (every 20 ms) until the daemon answers one with `Pong`; returns
    /// false after `timeout`. Results that are not the pong are discarded.
    pub fn ping(&self, source: SourceId, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let mut probe = TouchdownState::new(source, u64::MAX, 0.0, [0.0; 5], [0.0; 5]);
        probe.body_id = PING_BODY_ID;
        let mut results = Vec::new();
        while Instant::now() < deadline {
            self.send(&probe);
            let until = Instant::now() + Duration::from_millis(20);
            while Instant::now() < until {
                self.wait_and_drain(&mut results, Duration::from_millis(5));
                if results.iter().any(|r| {
                    r.status_code() == Some(StatusCode::Pong)
                        && r.source == source
                        && r.sequence == u64::MAX
                }) {
                    return true;
                }
                results.clear();
            }
        }
        false
    }

    /// Collects results (not pongs) of `source` until `n` of them arrived or `timeout` passed.
    pub fn collect(&self, source: SourceId, n: usize, timeout: Duration) -> Vec<ImpactResult> {
        let deadline = Instant::now() + timeout;
        let mut all = Vec::new();
        let mut mine = Vec::new();
        while mine.len() < n && Instant::now() < deadline {
            all.clear();
            self.wait_and_drain(&mut all, Duration::from_millis(10));
            mine.extend(all.iter().filter(|r| r.source == source && !is_pong(r)));
        }
        mine
    }

    /// Streams touchdowns `make(0..n)` with at most `window` unanswered at a time, calling
    /// `on_result` for every result (not pong) of `source`. Returns how many results of `source` arrived.
    pub fn stream(
        &self,
        source: SourceId,
        n: u64,
        window: u64,
        timeout: Duration,
        make: impl Fn(u64) -> TouchdownState,
        mut on_result: impl FnMut(&ImpactResult),
    ) -> u64 {
        let deadline = Instant::now() + timeout;
        let (mut sent, mut answered) = (0u64, 0u64);
        let mut buf = Vec::new();
        while answered < n && Instant::now() < deadline {
            while sent < n && sent - answered < window {
                self.send(&make(sent));
                sent += 1;
            }
            buf.clear();
            self.wait_and_drain(&mut buf, Duration::from_millis(20));
            for r in buf.iter().filter(|r| r.source == source && !is_pong(r)) {
                answered += 1;
                on_result(r);
            }
        }
        answered
    }
}

/// A stand-in daemon on a thread of the test process, written with raw iceoryx2: it answers
/// readiness probes with `Pong` and every other touchdown with what a script returns, which
/// may be nothing, a result, or the same result twice; a script may also take its time. So a
/// test can make it drop, duplicate, delay or withhold results, which the real daemon never
/// does on purpose. Stopped (and its thread joined) when dropped.
pub struct StandIn {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl StandIn {
    /// Opens the version-1 services under `prefix` and starts answering; returns once the
    /// ports exist (fails the test after 10 s). `answer` gets every touchdown that is not a
    /// probe; the results it returns are published in order, each followed by a notification.
    pub fn start(
        prefix: &str,
        answer: impl FnMut(&TouchdownState) -> Vec<ImpactResult> + Send + 'static,
    ) -> StandIn {
        Self::start_on::<V1>(prefix, answer)
    }

    /// As [`StandIn::start`], on the services of wire version `W` (the client library and
    /// `footstrike send` speak version 2). Probes of that version get its `Pong`.
    pub fn start_on<W: Wire>(
        prefix: &str,
        mut answer: impl FnMut(&W::Touchdown) -> Vec<W::Result> + Send + 'static,
    ) -> StandIn {
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let prefix = prefix.to_owned();
        let flag = stop.clone();
        let thread = std::thread::spawn(move || {
            let node = node();
            let services = Services::<W>::open_or_create(&node, &prefix);
            let publisher = services.impact.publisher_builder().create().unwrap();
            let notifier = services.impact_event.notifier_builder().create().unwrap();
            let listener = services
                .touchdown_event
                .listener_builder()
                .create()
                .unwrap();
            let subscriber = services.touchdown.subscriber_builder().create().unwrap();
            ready_tx.send(()).unwrap();
            let names = ServiceNames::new(&prefix);
            // A version-2 client's own result service, opened on its first message, as the
            // daemon does (without the daemon's ownership check).
            let mut own = std::collections::HashMap::new();
            let mut publish = |client: u32, r: W::Result| {
                if client == 0 {
                    publisher.send_copy(r).unwrap();
                    notifier.notify().unwrap();
                    return;
                }
                let (p, n, _, _) = own.entry(client).or_insert_with(|| {
                    let name = names.client_impact(client);
                    let limits = footstrike_msgs::service::ServiceLimits::CLIENT_IMPACT;
                    let service = footstrike_msgs::service::open_existing_publish_subscribe::<
                        W::Result,
                    >(&node, &name, limits)
                    .expect("the client's result service");
                    let event = footstrike_msgs::service::open_existing_event(&node, &name, limits)
                        .expect("the client's result event");
                    let p = service.publisher_builder().create().unwrap();
                    let n = event.notifier_builder().create().unwrap();
                    (p, n, service, event)
                });
                p.send_copy(r).unwrap();
                n.notify().unwrap();
            };
            while !flag.load(Ordering::Relaxed) {
                listener
                    .timed_wait(|_| {}, Duration::from_millis(10))
                    .unwrap();
                while let Some(sample) = subscriber.receive().unwrap() {
                    let s = *sample.payload();
                    drop(sample);
                    if s.is_probe() {
                        publish(s.client(), s.pong(0));
                        continue;
                    }
                    for r in answer(&s) {
                        publish(s.client(), r);
                    }
                }
            }
            drop(own);
        });
        ready_rx
            .recv_timeout(Duration::from_secs(10))
            .expect("the stand-in daemon starts");
        StandIn {
            stop,
            thread: Some(thread),
        }
    }

    /// Stops it and joins its thread; fails the test if the thread panicked.
    pub fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap();
    }
}

impl Drop for StandIn {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// As [`answer_to`], for a version-2 touchdown.
pub fn answer_to_v2(s: &TouchdownStateV2) -> ImpactResultV2 {
    ImpactResultV2 {
        source: s.source,
        sequence: s.sequence,
        capture_time_ns: s.capture_time_ns,
        body_id: s.body_id,
        options: s.options,
        ..ImpactResultV2::default()
    }
}

/// An otherwise empty result that answers `s`: its source, sequence, capture time and body id.
pub fn answer_to(s: &TouchdownState) -> ImpactResult {
    ImpactResult {
        source: s.source,
        sequence: s.sequence,
        capture_time_ns: s.capture_time_ns,
        body_id: s.body_id,
        ..ImpactResult::default()
    }
}

/// A deterministic, physically plausible touchdown for `(source, sequence)`: strike index,
/// pose and velocity vary with both, so a result routed to the wrong request does not match.
pub fn touchdown(source: SourceId, sequence: u64) -> TouchdownState {
    // SplitMix64 of (pipeline, subject, foot, sequence).
    let mut x = sequence
        ^ (u64::from(source.pipeline) << 32)
        ^ (u64::from(source.subject) << 16)
        ^ u64::from(source.foot);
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
    let q = [0.0, 0.0, alpha, beta, gamma];
    let qdot = [
        2.0 + 3.0 * next(),
        -0.5 - 1.5 * next(),
        -5.0 + 10.0 * next(),
        -3.0 + 6.0 * next(),
        -3.0 + 6.0 * next(),
    ];
    let mut t = TouchdownState::new(source, sequence, s, q, qdot);
    t.capture_time_ns = 1_000_000_000 + sequence;
    t
}

/// Whether `r` answers a readiness probe.
pub fn is_pong(r: &ImpactResult) -> bool {
    r.status_code() == Some(StatusCode::Pong)
}

/// A source id for tests.
pub fn source(pipeline: u32) -> SourceId {
    SourceId::new(pipeline, 1, Foot::Left)
}

/// Asserts that `r` is `Ok` and carries, field by field and bit for bit, what
/// `footstrike_model::evaluate` computes for `state` with `body`.
pub fn assert_numbers_equal_model(
    r: &ImpactResult,
    state: &TouchdownState,
    body: &footstrike_model::Body,
) {
    let report = footstrike_model::evaluate(
        body,
        &footstrike_model::Touchdown::new(state.q, state.qdot, state.strike_index),
    )
    .expect("the test touchdown is valid");
    assert_eq!(r.status_code(), Some(StatusCode::Ok), "{r:?}");
    let qdot_plus: [f64; 5] = report.qdot_plus.into();
    let impulse: [f64; 2] = report.impulse.into();
    assert_eq!(r.qdot_plus, qdot_plus, "#{}", r.sequence);
    assert_eq!(r.kinetic_energy, report.kinetic_energy);
    assert_eq!(r.kinetic_energy_after, report.kinetic_energy_after);
    assert_eq!(r.cmske, report.cmske);
    assert_eq!(r.cmske_ratio, report.cmske_ratio);
    assert_eq!(r.effective_mass, report.effective_mass);
    assert_eq!(r.critical_friction, report.critical_friction);
    assert_eq!(r.impulse, impulse);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touchdowns_differ_with_source_and_sequence() {
        let a = touchdown(source(1), 0);
        assert_eq!(a, touchdown(source(1), 0));
        assert_ne!(a.qdot, touchdown(source(1), 1).qdot);
        assert_ne!(a.qdot, touchdown(source(2), 0).qdot);
        assert_eq!(a.capture_time_ns, 1_000_000_000);
        assert!((0.0..1.0).contains(&a.strike_index));
    }

    #[test]
    fn a_raw_client_gets_answers_from_a_stand_in() {
        let prefix = crate::unique_prefix("kit-stand-in");
        let stand_in = StandIn::start(&prefix, |s| {
            let r = ImpactResult {
                cmske_ratio: s.strike_index,
                ..answer_to(s)
            };
            if s.sequence == 1 { vec![] } else { vec![r, r] }
        });
        let src = source(7);
        let client = RawClient::connect(&prefix);
        assert!(client.ping(src, Duration::from_secs(10)));
        for seq in 0..3 {
            client.send(&touchdown(src, seq));
        }
        let got = client.collect(src, 4, Duration::from_secs(10));
        let seqs: Vec<u64> = got.iter().map(|r| r.sequence).collect();
        assert_eq!(seqs, [0, 0, 2, 2]);
        assert_eq!(got[2].cmske_ratio, touchdown(src, 2).strike_index);
        stand_in.stop();
    }
}
