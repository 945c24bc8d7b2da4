//! The daemon's event loop: sleep on a WaitSet, answer every touchdown, keep house.
//!
//! One thread, one iceoryx2 node. Each wake-up (a touchdown event, the housekeeping tick, or a
//! stop request) first consumes the pending events and then drains **all** available
//! touchdowns, answering each with exactly one result followed by a notification; before it
//! sleeps again it consumes the same listeners' events until a consume finds none (which keeps
//! an iceoryx2 listener from being left unable to wake the WaitSet). Events are
//! consumed before samples so that an event whose sample is still on its way is never
//! swallowed: that sample's own event (sent after it) wakes the loop again, and the tick
//! drains anything left in any case. Across the zenoh tunnel an event can arrive just before
//! its sample; a wake-up by an event that finds no touchdown is followed by short re-checks
//! (`footstrike_msgs::service::recheck`, 50 us doubling to 25.6 ms) rather than a sleep until the
//! tick, and so is one that finds touchdowns while a client behind the tunnel is served. With
//! `spin` > 0 the loop busy-polls that long for the next touchdown after a batch before going
//! back to sleep; when idle it never spins.
//!
//! Both wire versions are served by the same loop: their touchdown listeners wake the same
//! WaitSet, and each draining round takes from the version-1 and the version-2 subscriber in
//! turn (which one first alternates), so neither version can starve the other.
//!
//! A version-2 touchdown with a client id is answered on that client's own result service
//! ([`super::clients`]), with the bodies that client registered; one without (and every
//! version-1 touchdown) on its version's shared result service. Control requests
//! (`<prefix>/v2/control`: body registration and removal, goodbye) wake the same WaitSet and
//! are handled before each batch of touchdowns.

use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use footstrike_msgs::service::Recheck;
use footstrike_msgs::service::config::ConfigSource;
use footstrike_msgs::{
    ImpactResultV2, ResultMessage, ServiceNames, StatusCode, TouchdownMessage, TouchdownState,
    TouchdownStateV2, V2, Wire,
};
use iceoryx2::node::Node;
use iceoryx2::port::ReceiveError;
use iceoryx2::prelude::{
    CallbackProgression, NodeBuilder, NodeName, PayloadHeader, PortFactory, SignalHandlingMode,
    WaitSet, WaitSetBuilder, WaitSetGuard,
};
use iceoryx2::sample::Sample;
use iceoryx2::waitset::WaitSetRunResult;

use super::bodies::Answered;
use super::clients::{Clients, Resolved, new_instance};
use super::config::{ConfigError, DaemonConfig};
use super::ports::{DaemonPorts, Ipc, Lane, PortError};
use super::shutdown::{Shutdown, StopHandle};
use super::stats::Stats;
use crate::evaluation::Answer;

/// Why the daemon could not start or stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The configuration is unusable.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// iceoryx2's configuration file exists but cannot be used.
    #[error(transparent)]
    Iceoryx2Config(#[from] footstrike_msgs::service::config::ConfigError),
    /// An iceoryx2 service, port or WaitSet could not be set up or used.
    #[error(transparent)]
    Port(#[from] PortError),
    /// The daemon thread panicked.
    #[error("the daemon thread panicked")]
    Panicked,
}

/// The longest the daemon sleeps without looking at its stop flag, dead nodes and buffer.
const MAX_TICK: Duration = Duration::from_secs(1);

/// How a [`Daemon::run`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// SIGINT or SIGTERM.
    Signal,
    /// [`StopHandle::stop`].
    Handle,
}

/// A daemon with its services open and its ports created, ready to [`run`](Daemon::run).
///
/// Not `Send` (iceoryx2 ports are bound to their thread): create it on the thread that runs
/// it, or use [`Daemon::spawn`].
pub struct Daemon {
    config: DaemonConfig,
    stats: Stats,
    stop: StopHandle,
    // Ports before the node: fields drop in order.
    clients: Clients,
    ports: DaemonPorts,
    node: Node<Ipc>,
}

impl Daemon {
    /// Settles iceoryx2's configuration ([`footstrike_msgs::service::config::load`]), creates
    /// the node, removes the resources of dead nodes, opens the services and creates the ports.
    pub fn new(config: DaemonConfig) -> Result<Self, DaemonError> {
        match footstrike_msgs::service::config::load()? {
            ConfigSource::File(file) => {
                tracing::info!(file = %file.display(), "iceoryx2 configuration loaded")
            }
            ConfigSource::Defaults => tracing::debug!("iceoryx2 configuration: built-in defaults"),
        }
        let names = config.service_names();
        let node_name = NodeName::new("footstrike-serve").map_err(PortError::NodeName)?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(signal_handling_mode(&config))
            .create::<Ipc>()
            .map_err(PortError::Node)?;
        let mut stats = Stats::default();
        cleanup_dead_nodes(&node, &mut stats, "at start");
        let ports = DaemonPorts::open(
            &node,
            &names,
            &config.touchdown_limits,
            &config.impact_limits,
            config.slow_subscriber_timeout,
        )?;
        let stop = StopHandle::new(names.touchdown.clone(), config.touchdown_limits);
        let clients = Clients::new(
            names,
            config.client_limits,
            new_instance(),
            config.slow_subscriber_timeout,
        );
        Ok(Daemon {
            config,
            stats,
            stop,
            clients,
            ports,
            node,
        })
    }

    /// A handle that stops this daemon from any thread.
    pub fn stop_handle(&self) -> StopHandle {
        self.stop.clone()
    }

    /// The configuration it runs with.
    pub fn config(&self) -> &DaemonConfig {
        &self.config
    }

    /// Starts a daemon on its own thread and returns once it is ready (services open, ports
    /// created) or failed to start.
    pub fn spawn(config: DaemonConfig) -> Result<RunningDaemon, DaemonError> {
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let prefix = config.prefix.clone();
        let thread = std::thread::Builder::new()
            .name(format!("footstrike-serve {prefix}"))
            .spawn(move || {
                let daemon = match Daemon::new(config) {
                    Ok(d) => d,
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return Ok(Stats::default());
                    }
                };
                let _ = ready_tx.send(Ok(daemon.stop_handle()));
                daemon.run().map(|(stats, _)| stats)
            })
            .map_err(PortError::Thread)?;
        match ready_rx.recv() {
            Ok(Ok(stop)) => Ok(RunningDaemon {
                stop,
                prefix,
                thread: Some(thread),
            }),
            Ok(Err(e)) => {
                let _ = thread.join();
                Err(e)
            }
            Err(_) => {
                let _ = thread.join();
                Err(DaemonError::Panicked)
            }
        }
    }

    /// Serves until SIGINT/SIGTERM (when [`DaemonConfig::handle_signals`]) or a
    /// [`StopHandle::stop`], then answers what is already in its buffer and returns the
    /// counters and why it stopped.
    pub fn run(self) -> Result<(Stats, StopReason), DaemonError> {
        let Daemon {
            config,
            mut stats,
            stop,
            mut clients,
            ports,
            node,
        } = self;
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(signal_handling_mode(&config))
            .create::<Ipc>()
            .map_err(PortError::WaitSet)?;
        let wakeups = Wakeups::attach(&waitset, &ports, &config)?;
        let mut shutdown = Shutdown::new(stop, config.handle_signals);
        log_ready(&config, clients.instance());

        let capacity = config.touchdown_limits.subscriber_buffer.max(1);
        let mut worker = Worker {
            config: &config,
            ports: &ports,
            node: &node,
            stats: &mut stats,
            clients: &mut clients,
            round_v1: Vec::with_capacity(capacity),
            round_v2: Vec::with_capacity(capacity),
            v2_first: false,
            answered_since_control: 0,
            unsettled: Fired::default(),
        };
        let mut housekeeping = Housekeeping::new(&config, &ports, &node, worker.stats);
        serve_until_stopped(
            &waitset,
            &wakeups,
            &mut worker,
            &mut housekeeping,
            &mut shutdown,
        )?;

        let reason = if shutdown.signalled() {
            StopReason::Signal
        } else {
            StopReason::Handle
        };
        worker.drain_on_stop(&housekeeping.logged, reason);
        drop(worker);
        drop(clients);
        drop(wakeups);
        drop(waitset);
        drop(ports);
        drop(node);
        Ok((stats, reason))
    }
}

/// How the node and the WaitSet treat SIGINT and SIGTERM.
fn signal_handling_mode(config: &DaemonConfig) -> SignalHandlingMode {
    if config.handle_signals {
        SignalHandlingMode::HandleTerminationRequests
    } else {
        SignalHandlingMode::Disabled
    }
}

/// What wakes the daemon: touchdown events of both versions and the housekeeping tick,
/// attached to its WaitSet. Dropping it detaches them (the tick first).
struct Wakeups<'w, 'p> {
    tick: WaitSetGuard<'w, 'static, Ipc>,
    touchdown: WaitSetGuard<'w, 'p, Ipc>,
    touchdown_v2: WaitSetGuard<'w, 'p, Ipc>,
    control: WaitSetGuard<'w, 'p, Ipc>,
}

impl<'w, 'p> Wakeups<'w, 'p> {
    /// Attaches the touchdown listeners, then an interval of the shortest of
    /// `stats_interval`, `cleanup_interval` and [`MAX_TICK`].
    fn attach(
        waitset: &'w WaitSet<Ipc>,
        ports: &'p DaemonPorts,
        config: &DaemonConfig,
    ) -> Result<Self, DaemonError> {
        let touchdown = waitset
            .attach_notification(&ports.v1.touchdown_listener)
            .map_err(|source| PortError::Attach {
                what: "touchdown listener",
                source,
            })?;
        let touchdown_v2 = waitset
            .attach_notification(&ports.v2.touchdown_listener)
            .map_err(|source| PortError::Attach {
                what: "version-2 touchdown listener",
                source,
            })?;
        let control = waitset
            .attach_notification(&ports.control_listener)
            .map_err(|source| PortError::Attach {
                what: "control listener",
                source,
            })?;
        let tick = config
            .stats_interval
            .min(config.cleanup_interval)
            .min(MAX_TICK);
        let tick = waitset
            .attach_interval(tick)
            .map_err(|source| PortError::Attach {
                what: "housekeeping interval",
                source,
            })?;
        Ok(Wakeups {
            tick,
            touchdown,
            touchdown_v2,
            control,
        })
    }
}

/// Logs that the daemon is ready, with the settings that matter to an operator.
fn log_ready(config: &DaemonConfig, instance: u32) {
    let names = config.service_names();
    tracing::info!(
        prefix = %config.prefix,
        touchdown = %names.touchdown,
        impact = %names.impact,
        touchdown_v2 = %names.touchdown_v2,
        impact_v2 = %names.impact_v2,
        control = %names.control,
        instance = %format!("{instance:08x}"),
        max_clients = config.client_limits.max_clients as u64,
        max_bodies = config.client_limits.max_bodies as u64,
        body_sets = ?config.bodies.ids().collect::<Vec<_>>(),
        touchdown_buffer = config.touchdown_limits.subscriber_buffer as u64,
        impact_buffer = config.impact_limits.subscriber_buffer as u64,
        spin_us = config.spin.as_micros() as u64,
        stats_interval_s = config.stats_interval.as_secs_f64(),
        pid = std::process::id(),
        "footstrike daemon ready"
    );
}

/// The event loop: until a stop is requested, sleeps on `waitset` (no longer than the
/// pending [`Recheck`] after an event that brought no touchdown), then answers everything
/// available ([`Worker::serve_available`]) and, when the tick fired, keeps house.
fn serve_until_stopped(
    waitset: &WaitSet<Ipc>,
    wakeups: &Wakeups<'_, '_>,
    worker: &mut Worker<'_>,
    housekeeping: &mut Housekeeping<'_>,
    shutdown: &mut Shutdown,
) -> Result<(), DaemonError> {
    let mut recheck = Recheck::new();
    while !shutdown.requested() {
        let mut ticked = false;
        let mut fired = Fired::default();
        let outcome = waitset.wait_and_process_once_with_timeout(
            |id| {
                if id.has_event_from(&wakeups.tick) {
                    ticked = true;
                }
                // Whatever woke us, the buffers are drained below.
                fired.v1 |= id.has_event_from(&wakeups.touchdown);
                fired.v2 |= id.has_event_from(&wakeups.touchdown_v2);
                fired.control |= id.has_event_from(&wakeups.control);
                CallbackProgression::Continue
            },
            if worker.unsettled.any() {
                Recheck::FIRST
            } else {
                recheck.cap(Duration::MAX)
            },
        );
        match outcome {
            Ok(WaitSetRunResult::TerminationRequest) => {
                shutdown.set_signalled();
                break;
            }
            // A signal interrupted the wait; a SIGINT/SIGTERM among them is seen by the
            // next `shutdown.requested()` or the WaitSet's own check.
            Ok(WaitSetRunResult::Interrupt) => continue,
            Ok(_) => {}
            Err(e) => return Err(PortError::Wait(e).into()),
        }
        let answered = worker.serve_available(shutdown, fired);
        // Behind the tunnel an event can come before its sample, and the wake-up that found
        // one client's touchdown may have taken another's early event with it.
        if worker.clients.has_remote() {
            recheck.record_with_remote_senders(fired.any(), answered > 0);
        } else {
            recheck.record(fired.any(), answered > 0);
        }
        if ticked {
            housekeeping.tick(worker.stats, worker.clients);
        }
    }
    Ok(())
}

/// Which of the daemon's listeners woke the WaitSet: only their events are consumed (one
/// `try_wait`, a system call, each). A listener that did not fire has nothing to consume; an
/// event that arrives after the wait wakes the next one, and its samples are drained either
/// way.
#[derive(Debug, Clone, Copy, Default)]
struct Fired {
    v1: bool,
    v2: bool,
    control: bool,
}

impl Fired {
    /// Every listener, for the drain at the stop.
    const ALL: Fired = Fired {
        v1: true,
        v2: true,
        control: true,
    };

    /// The listeners of `self` and of `other`.
    fn or(self, other: Fired) -> Fired {
        Fired {
            v1: self.v1 || other.v1,
            v2: self.v2 || other.v2,
            control: self.control || other.control,
        }
    }

    /// Whether any listener fired.
    fn any(self) -> bool {
        self.v1 || self.v2 || self.control
    }
}

/// The work of the housekeeping tick, each part on its own schedule.
struct Housekeeping<'a> {
    config: &'a DaemonConfig,
    ports: &'a DaemonPorts,
    node: &'a Node<Ipc>,
    next_stats: Instant,
    next_cleanup: Instant,
    /// The counters as last logged.
    logged: Stats,
    /// Of the version-1 and the version-2 touchdown service.
    publisher_limits: [PublisherLimit; 2],
    /// The service names, for the publisher-limit warnings.
    names: ServiceNames,
}

impl<'a> Housekeeping<'a> {
    /// Housekeeping from now on, with `stats` as the counters already logged.
    fn new(
        config: &'a DaemonConfig,
        ports: &'a DaemonPorts,
        node: &'a Node<Ipc>,
        stats: &Stats,
    ) -> Self {
        let start = Instant::now();
        Housekeeping {
            config,
            ports,
            node,
            next_stats: start + config.stats_interval,
            next_cleanup: start + config.cleanup_interval,
            logged: stats.clone(),
            publisher_limits: Default::default(),
            names: config.service_names(),
        }
    }

    /// On every tick, checks the publisher limits; once per `cleanup_interval`, removes the
    /// resources of dead nodes and forgets stalled subscribers; once per `stats_interval`,
    /// logs the counters since the last log.
    fn tick(&mut self, stats: &mut Stats, clients: &mut Clients) {
        let max = self.config.touchdown_limits.max_publishers;
        let [v1, v2] = &mut self.publisher_limits;
        v1.check(&self.ports.v1, &self.names.touchdown, max);
        v2.check(&self.ports.v2, &self.names.touchdown_v2, max);
        let now = Instant::now();
        if now >= self.next_cleanup {
            cleanup_dead_nodes(self.node, stats, "periodic");
            self.ports.slow_subscribers.clear_stalled();
            clients.cleanup(self.config.cleanup_interval);
            self.next_cleanup = now + self.config.cleanup_interval;
        }
        stats.clients = clients.counters;
        stats.clients_served = clients.served() as u64;
        if now >= self.next_stats {
            stats.dropped = self.ports.slow_subscribers.dropped();
            stats.log_since(&self.logged);
            self.logged = stats.clone();
            self.next_stats = now + self.config.stats_interval;
        }
    }
}

/// The part of the daemon that answers touchdowns.
struct Worker<'a> {
    config: &'a DaemonConfig,
    ports: &'a DaemonPorts,
    node: &'a Node<Ipc>,
    stats: &'a mut Stats,
    /// The version-2 clients with services of their own.
    clients: &'a mut Clients,
    /// The version-1 samples of the current round of [`Worker::drain`] (empty between rounds).
    round_v1: Vec<Sample<Ipc, TouchdownState, ()>>,
    /// The version-2 samples of the current round.
    round_v2: Vec<Sample<Ipc, TouchdownStateV2, ()>>,
    /// Whether the next round receives from version 2 first.
    v2_first: bool,
    /// Touchdowns answered since the control requests were last served ([`Worker::drain`]).
    answered_since_control: usize,
    /// Listeners whose last consume still found events ([`Worker::serve_available`] stopped
    /// after [`SETTLE_ROUNDS`]): consumed at the next wake-up too, which comes after at most
    /// [`Recheck::FIRST`].
    unsettled: Fired,
}

/// Consumes after a wake-up's drain, each followed by another drain while it found events,
/// before the loop returns to the WaitSet ([`Worker::serve_available`]).
const SETTLE_ROUNDS: usize = 64;

/// While touchdowns keep coming, the control requests are served again after this many
/// (and at every wake-up): an empty `receive` on the control service is one of the few things
/// per touchdown that a bare echo does not do, and a handshake or a registration waits for at
/// most this many touchdowns of others.
const CONTROL_EVERY: usize = 16;

impl Worker<'_> {
    /// After the loop stopped: consumes the pending events, answers what is already buffered
    /// and logs the counters since `logged` and the stop. Publishers blocked on a full buffer
    /// may keep refilling it; the bound of four buffers keeps the stop finite.
    fn drain_on_stop(&mut self, logged: &Stats, reason: StopReason) {
        self.consume_events(Fired::ALL);
        self.answered_since_control = CONTROL_EVERY;
        let answered = self.drain(4 * self.config.touchdown_limits.subscriber_buffer);
        self.stats.dropped = self.ports.slow_subscribers.dropped();
        self.clients.cleanup(Duration::MAX);
        self.stats.clients = self.clients.counters;
        self.stats.clients_served = self.clients.served() as u64;
        self.stats.log_since(logged);
        tracing::info!(
            reason = ?reason,
            answered_while_stopping = answered as u64,
            received = self.stats.received,
            published = self.stats.published,
            dropped = self.stats.dropped,
            "footstrike daemon stopped"
        );
    }

    /// Consumes the pending wake-up events of the listeners that `fired`, then answers
    /// everything available until the buffer is empty, and with `spin` > 0 keeps answering a
    /// steady stream by busy-polling, or until a stop is requested between batches; then
    /// consumes those listeners' events once more, and drains again, until a consume finds
    /// none. Returns how many touchdowns it answered.
    ///
    /// Events are not consumed inside the spin: a touchdown that arrives while spinning
    /// leaves its event pending, for the consume after the spin. Consuming events per
    /// touchdown costs two syscalls on the critical path and makes every client notification a
    /// real `sendto` (docs/performance.md measured 2.9x the bare echo's busy-poll round trip
    /// with it).
    ///
    /// The last consume is what keeps the WaitSet waking. iceoryx2's listener (0.10) keeps a
    /// notification state beside its socket, and by our reading of its code a notifier whose
    /// event comes while the listener is consumed can leave that state "notified" with the
    /// socket empty (it sends, the consume empties the socket, then it marks the state). Every
    /// later notifier then skips its send, and a WaitSet, which watches the socket, would
    /// sleep through all their events. A daemon that consumed only the listeners that fired
    /// did get stuck so with eight event-woken clients, answering one touchdown per
    /// housekeeping tick from then on (`tests/daemon/reliability_wakeups.rs`). A consume
    /// resets the state, and a consume that races a notifier that way sees that notifier's
    /// event, so the loop goes round once more; the daemon sleeps only after a consume that
    /// saw no event, which left no such state.
    /// While events keep coming it returns to the WaitSet after [`SETTLE_ROUNDS`] such rounds
    /// anyway (for the housekeeping tick and stop requests), waits at most
    /// [`Recheck::FIRST`], and consumes the same listeners at that next wake-up.
    fn serve_available(&mut self, shutdown: &mut Shutdown, fired: Fired) -> usize {
        let fired = fired.or(std::mem::take(&mut self.unsettled));
        self.consume_events(fired);
        let mut answered = self.drain_and_spin(shutdown);
        // Before sleeping, until a consume finds no event (see above); while events keep
        // coming, back to the WaitSet (housekeeping, stop requests) after SETTLE_ROUNDS, with
        // a short wait and these listeners consumed at the next wake-up.
        for _ in 0..SETTLE_ROUNDS {
            if !self.consume_events(fired) {
                return answered;
            }
            if shutdown.requested() {
                break;
            }
            answered += self.drain(self.batch());
        }
        self.unsettled = fired;
        answered
    }

    /// Touchdowns drained in batches while they fill one, then, with `spin`, busy-polled
    /// until none came for that long or a stop is requested; returns how many were answered.
    fn drain_and_spin(&mut self, shutdown: &mut Shutdown) -> usize {
        let batch = self.batch();
        self.answered_since_control = CONTROL_EVERY;
        let mut answered = 0;
        loop {
            let n = self.drain(batch);
            answered += n;
            if n < batch {
                break;
            }
            if shutdown.requested() {
                return answered;
            }
        }
        if self.config.spin.is_zero() {
            return answered;
        }
        // Busy-poll by draining: an empty drain costs what checking both subscribers for
        // samples costs, and a drain that finds one has received it already.
        let mut until = Instant::now() + self.config.spin;
        loop {
            if shutdown.requested() {
                return answered;
            }
            let n = self.drain(batch);
            if n > 0 {
                answered += n;
                until = Instant::now() + self.config.spin;
            } else if Instant::now() >= until {
                return answered;
            } else {
                std::hint::spin_loop();
            }
        }
    }

    /// Touchdowns a drain takes at most: one subscriber buffer's worth.
    fn batch(&self) -> usize {
        self.config.touchdown_limits.subscriber_buffer.max(1)
    }

    /// Consumes, without blocking, the pending wake-up events of the listeners that `fired`;
    /// returns whether there were any.
    fn consume_events(&self, fired: Fired) -> bool {
        let mut any = false;
        for (version, listener, _) in [
            (1, &self.ports.v1.touchdown_listener, fired.v1),
            (2, &self.ports.v2.touchdown_listener, fired.v2),
            (2, &self.ports.control_listener, fired.control),
        ]
        .into_iter()
        .filter(|l| l.2)
        {
            if let Err(e) = listener.try_wait(|_| any = true) {
                tracing::warn!(version, error = ?e, "reading touchdown events failed");
            }
        }
        any
    }

    /// Answers up to `limit` available touchdowns of both versions; returns how many it
    /// answered.
    ///
    /// In rounds, fairly across publishers: iceoryx2's `receive` always takes from the first
    /// publisher connection that has data, so a publisher that keeps its queue full would be
    /// served alone while a paced pipeline behind it waits (`tests/daemon/reliability_flood.rs`
    /// measured p99 0.3 s). A connection from which the subscriber holds
    /// `subscriber_max_borrowed_samples` samples is skipped, though: a round receives, answers
    /// and holds samples until every connection with data is at that limit
    /// (`ExceedsMaxBorrows`) or none has data, then releases them all. Each publisher thus
    /// gets at most that many touchdowns (8, `ServiceLimits::TOUCHDOWN`) answered per round.
    /// A touchdown is answered as soon as it is received, so that its answer does not wait
    /// for the round's last receive.
    /// A round does so on the version-1 subscriber and on the version-2 subscriber, the two in
    /// turn first, so that a flood on one version cannot starve the other.
    ///
    /// The control requests come first when due: at the first drain of every wake-up, and
    /// then after every [`CONTROL_EVERY`] touchdowns answered.
    fn drain(&mut self, limit: usize) -> usize {
        let ports = self.ports;
        if self.answered_since_control >= CONTROL_EVERY {
            self.serve_control();
            self.answered_since_control = 0;
        }
        let mut n = 0;
        while n < limit {
            let mut round_v1 = std::mem::take(&mut self.round_v1);
            let mut round_v2 = std::mem::take(&mut self.round_v2);
            let v2_first = self.v2_first;
            self.v2_first = !v2_first;
            if v2_first {
                self.answer_round_v2(&mut round_v2, limit - n);
                self.answer_round(&ports.v1, &mut round_v1, limit - n - round_v2.len());
            } else {
                self.answer_round(&ports.v1, &mut round_v1, limit - n);
                self.answer_round_v2(&mut round_v2, limit - n - round_v1.len());
            }
            let received = round_v1.len() + round_v2.len();
            // The end of the round: its samples are released together.
            round_v1.clear();
            round_v2.clear();
            self.round_v1 = round_v1;
            self.round_v2 = round_v2;
            if received == 0 {
                break;
            }
            n += received;
            self.answered_since_control += received;
        }
        n
    }

    /// The round's receives on `lane` ([`receive_for_round`]), each touchdown answered as it is
    /// received; its sample is held in `round`.
    fn answer_round<W: Wire>(
        &mut self,
        lane: &Lane<W>,
        round: &mut Vec<Sample<Ipc, W::Touchdown, ()>>,
        room: usize,
    ) where
        W::Touchdown: Answer,
    {
        while round.len() < room {
            let Some(sample) = receive_for_round(lane) else {
                break;
            };
            let state: W::Touchdown = *sample.payload();
            round.push(sample);
            self.answer(lane, &state);
        }
    }

    /// Handles the control requests available (at most one buffer's worth).
    fn serve_control(&mut self) {
        for _ in 0..footstrike_msgs::service::ServiceLimits::CONTROL.subscriber_buffer {
            let (request, sender) = match self.ports.control_subscriber.receive() {
                Ok(Some(sample)) => (*sample.payload(), sample.header().node_id().value()),
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!(error = ?e, "receiving a control request failed");
                    break;
                }
            };
            self.clients.control(self.node, &request, sender);
        }
    }

    /// [`Worker::answer_round`] on the version-2 subscriber: each touchdown with a client id
    /// answered on the result service its client id names ([`Worker::answer_v2`]).
    fn answer_round_v2(&mut self, round: &mut Vec<Sample<Ipc, TouchdownStateV2, ()>>, room: usize) {
        let ports = self.ports;
        while round.len() < room {
            let Some(sample) = receive_for_round(&ports.v2) else {
                break;
            };
            let state = *sample.payload();
            let sender = sample.header().node_id().value();
            round.push(sample);
            if state.client() == 0 {
                self.answer(&ports.v2, &state);
            } else {
                self.answer_v2(&state, sender);
            }
        }
    }

    /// Answers a version-2 touchdown with a client id, from node `sender`, on that client's
    /// own service: evaluated with the configured and the client's registered bodies; refused
    /// with `TooManyClients` or `ForeignClient` (on the sender's own service) when the id is
    /// not the sender's to use; counted and logged when there is nowhere to answer.
    fn answer_v2(&mut self, state: &TouchdownStateV2, sender: u128) {
        let Worker {
            config,
            node,
            stats,
            clients,
            ..
        } = self;
        let instance = clients.instance();
        let now = unix_time_ns();
        let (entry, result, answered) = match clients.resolve(node, state.client(), sender) {
            Resolved::Own(entry) if entry.served() => {
                let (result, answered) = config.bodies.answer_for(state, Some(&entry.bodies), now);
                (entry, result, answered)
            }
            Resolved::Own(entry) => {
                let max = config.client_limits.max_clients as f64;
                let (r, a) = refusal(state, StatusCode::TooManyClients, max, now);
                (entry, r, a)
            }
            Resolved::Foreign(entry) => {
                let id = f64::from(state.client());
                let (r, a) = refusal(state, StatusCode::ForeignClient, id, now);
                tracing::warn!(
                    client = %format!("{:08x}", state.client()),
                    source = %state.source,
                    "a touchdown names another node's client id; refused"
                );
                (entry, r, a)
            }
            Resolved::Unroutable(why) => {
                clients.counters.unroutable += 1;
                tracing::warn!(
                    client = %format!("{:08x}", state.client()),
                    source = %state.source,
                    sequence = state.sequence,
                    reason = ?why,
                    "a touchdown's client id names no result service this daemon can answer on; \
                     not answered"
                );
                return;
            }
        };
        stats.count_on::<V2>(state.source, state.sequence, answered);
        if let Answered::Rejected(code) = answered {
            tracing::debug!(
                version = 2,
                client = %format!("{:08x}", state.client()),
                source = %state.source,
                sequence = state.sequence,
                status = ?code,
                error_index = result.error_index,
                error_value = result.error_value,
                "touchdown rejected"
            );
        }
        if Clients::publish(instance, entry, result) {
            stats.published += 1;
        } else {
            stats.publish_failures += 1;
        }
    }

    /// Publishes the one result for `state` on its version's result service and notifies
    /// that service's listeners.
    fn answer<W: Wire>(&mut self, lane: &Lane<W>, state: &W::Touchdown)
    where
        W::Touchdown: Answer,
    {
        let (result, answered) = self.config.bodies.answer(state, unix_time_ns());
        self.stats
            .count_on::<W>(state.source(), state.sequence(), answered);
        if let Answered::Rejected(code) = answered {
            tracing::debug!(
                version = W::VERSION,
                source = %state.source(),
                sequence = state.sequence(),
                status = ?code,
                error_index = result.error_index(),
                error_value = result.error_value(),
                "touchdown rejected"
            );
        }
        match lane.impact_publisher.send_copy(result) {
            Ok(_) => self.stats.published += 1,
            Err(e) => {
                self.stats.publish_failures += 1;
                tracing::error!(
                    version = W::VERSION,
                    source = %state.source(),
                    sequence = state.sequence(),
                    error = ?e,
                    "publishing a result failed"
                );
            }
        }
        if let Err(e) = lane.impact_notifier.notify() {
            tracing::warn!(version = W::VERSION, error = ?e, "notifying result listeners failed");
        }
    }
}

/// The next sample of a round on `lane`: `None` when no publisher connection has data or
/// every one with data is at the borrow limit, or on an error (logged).
fn receive_for_round<W: Wire>(lane: &Lane<W>) -> Option<Sample<Ipc, W::Touchdown, ()>> {
    match lane.touchdown_subscriber.receive() {
        Ok(sample) => sample,
        Err(ReceiveError::ExceedsMaxBorrows) => None,
        Err(e) => {
            tracing::warn!(version = W::VERSION, error = ?e, "receiving a touchdown failed");
            None
        }
    }
}

/// Says in the log when a touchdown service is full of publishers. iceoryx2 refuses the
/// next publisher inside that pipeline's own process, so the daemon cannot see a refusal;
/// what it can see, on each housekeeping tick, is that the limit is reached.
#[derive(Default)]
struct PublisherLimit {
    reached: bool,
}

impl PublisherLimit {
    /// Checks the touchdown service of `lane`, named `service`, against `max` publishers.
    fn check<W: Wire>(&mut self, lane: &Lane<W>, service: &str, max: usize) {
        let publishers = lane
            .touchdown_service
            .dynamic_config()
            .number_of_publishers();
        if publishers >= max && !self.reached {
            tracing::warn!(
                service,
                publishers = publishers as u64,
                max_publishers = max as u64,
                "the touchdown service is at max_publishers: further pipelines are refused until \
                 one disconnects (raise [touchdown] max_publishers, the same on every client)"
            );
        } else if publishers < max && self.reached {
            tracing::info!(
                service,
                publishers = publishers as u64,
                max_publishers = max as u64,
                "the touchdown service accepts publishers again"
            );
        }
        self.reached = publishers >= max;
    }
}

/// Removes the resources of dead nodes (crashed pipelines, clients or daemons), counting and
/// logging what it removed.
fn cleanup_dead_nodes(node: &Node<Ipc>, stats: &mut Stats, when: &str) {
    let state = node.try_cleanup_dead_nodes();
    stats.dead_nodes_cleaned += state.cleanups;
    if state.cleanups > 0 {
        tracing::info!(
            cleaned = state.cleanups,
            when,
            "removed the resources of dead iceoryx2 nodes"
        );
    }
    if state.failed_cleanups > 0 {
        tracing::warn!(
            failed = state.failed_cleanups,
            when,
            "could not remove the resources of some dead iceoryx2 nodes (permissions, or another \
             process is cleaning them)"
        );
    }
}

/// The answer to `state` refused with `code` and `value` (a probe's as well: a client learns
/// at its handshake that it is not served), echoing its identity.
fn refusal(
    state: &TouchdownStateV2,
    code: StatusCode,
    value: f64,
    compute_time_ns: u64,
) -> (ImpactResultV2, Answered) {
    let result = ImpactResultV2 {
        status: code as u32,
        source: state.source,
        sequence: state.sequence,
        capture_time_ns: state.capture_time_ns,
        compute_time_ns,
        body_id: state.body_id,
        error_value: value,
        options: state.options,
        ..ImpactResultV2::default()
    };
    let answered = if state.is_probe() {
        Answered::Probe
    } else {
        Answered::Rejected(code)
    };
    (result, answered)
}

/// Nanoseconds since the Unix epoch (0 if the clock is before 1970).
fn unix_time_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// A daemon running on its own thread (from [`Daemon::spawn`]). Dropping it stops it.
pub struct RunningDaemon {
    stop: StopHandle,
    prefix: String,
    thread: Option<JoinHandle<Result<Stats, DaemonError>>>,
}

impl RunningDaemon {
    /// The service prefix it serves.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// A handle to stop it from elsewhere.
    pub fn stop_handle(&self) -> StopHandle {
        self.stop.clone()
    }

    /// Stops it (after it has answered what it already received) and returns its counters.
    pub fn stop(mut self) -> Result<Stats, DaemonError> {
        self.stop.stop();
        let thread = self.thread.take().expect("joined only once");
        thread.join().map_err(|_| DaemonError::Panicked)?
    }
}

impl Drop for RunningDaemon {
    fn drop(&mut self) {
        if let Some(thread) = self.thread.take() {
            self.stop.stop();
            let _ = thread.join();
        }
    }
}
