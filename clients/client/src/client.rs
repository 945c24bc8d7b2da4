//! [`Client`]: one connection to a footstrike daemon, on one wire version.

use std::collections::VecDeque;
use std::hash::{BuildHasher, Hasher};
use std::marker::PhantomData;
use std::time::{Duration, Instant};

use std::collections::BTreeMap;

use footstrike_model::{Body, BodyParameters};
use footstrike_msgs::service::{
    OpenErrorKind, REMOTE_CLIENT_BIT, Recheck, ServiceLimits, create_event,
    create_publish_subscribe, deadline_after, listener_timeout, open_event, open_publish_subscribe,
};
use footstrike_msgs::{
    ControlRequest, ImpactResultV2, PING_BODY_ID, REGISTERED_BODY_IDS, ResultMessage, ServiceNames,
    SourceId, StatusCode, TouchdownMessage, V2, Wire,
};
#[cfg(doc)]
use footstrike_msgs::{ImpactResult, TouchdownState, TouchdownStateV2, V1};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::{BackpressureAction, BackpressureInfo, SendError};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::error::{BodyError, ClientError, NodeError, PortError};
use crate::pending::{Match, Pending, Ticket};

/// Sequence numbers of readiness probes start here, far above any touchdown's.
const PROBE_SEQUENCE_BASE: u64 = 1 << 63;
/// First and largest pause between two readiness probes.
const PROBE_INTERVAL: (Duration, Duration) = (Duration::from_millis(5), Duration::from_millis(200));
/// Most samples taken from the result buffer in one go.
const MAX_DRAIN: usize = ServiceLimits::IMPACT.subscriber_buffer;
/// See [`ClientBuilder::MAX_IN_FLIGHT_LIMIT`].
const MAX_IN_FLIGHT_LIMIT: usize = ServiceLimits::CLIENT_IMPACT.subscriber_buffer / 2;
/// Attempts at a client id whose result service does not exist yet.
const CLIENT_ID_ATTEMPTS: usize = 16;

/// One received item: what a result means for this client. `R` is the result type of the
/// client's wire version: [`ImpactResultV2`] (the default) or [`ImpactResult`].
#[derive(Debug, Clone, PartialEq)]
pub enum Reply<R = ImpactResultV2> {
    /// The result of a touchdown this client submitted (evaluated or rejected: see
    /// [`ImpactResultV2::status_code`]).
    Result(R),
    /// A touchdown this client submitted whose result was lost: the daemon answered a later
    /// touchdown of the same source first. Reported just before that later result.
    Lost(Ticket),
    /// The result of a touchdown that [`Client::evaluate`] had given up on after its timeout.
    Late(R),
    /// A further result for a touchdown that was already answered (two daemons on one
    /// prefix?).
    Duplicate(R),
    /// A result for this client's source with a sequence number it never submitted (another
    /// client using the same source id?).
    Unknown(R),
}

impl<R: ResultMessage> Reply<R> {
    /// The touchdown this reply is about.
    pub fn ticket(&self) -> Ticket {
        match self {
            Reply::Lost(t) => *t,
            Reply::Result(r) | Reply::Late(r) | Reply::Duplicate(r) | Reply::Unknown(r) => {
                Ticket::of_result(r)
            }
        }
    }
}

/// Counters of one client, since it connected.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ClientStats {
    /// Touchdowns published.
    pub submitted: u64,
    /// [`Reply::Result`]s received.
    pub results: u64,
    /// [`Reply::Lost`] touchdowns.
    pub lost: u64,
    /// [`Reply::Late`] results.
    pub late: u64,
    /// [`Reply::Duplicate`] results.
    pub duplicates: u64,
    /// [`Reply::Unknown`] results.
    pub unknown: u64,
    /// Results for other clients' sources, skipped.
    pub foreign: u64,
    /// Readiness probes published.
    pub probes: u64,
}

/// How to connect: prefix, wire version, source id, timeouts and the in-flight limit.
///
/// `W` is the wire version the client speaks: [`V2`] (the default: touchdowns carry the
/// model options, results the variants' outputs) or [`V1`] (the paper's model, for a
/// pipeline that must keep the version-1 payloads), chosen with [`ClientBuilder::wire`].
#[derive(Debug, Clone)]
pub struct ClientBuilder<W: Wire = V2> {
    prefix: String,
    source: Option<SourceId>,
    ready_timeout: Duration,
    max_in_flight: usize,
    stall_timeout: Duration,
    remote: bool,
    wire: PhantomData<W>,
}

impl ClientBuilder {
    /// Default ready timeout of [`ClientBuilder::connect`].
    pub const DEFAULT_READY_TIMEOUT: Duration = Duration::from_secs(5);
    /// Default [`ClientBuilder::max_in_flight`].
    pub const DEFAULT_MAX_IN_FLIGHT: usize = 256;
    /// Largest allowed [`ClientBuilder::max_in_flight`]: half the result buffer, so that the
    /// client's own results always fit in its buffer and the daemon never waits on it.
    pub const MAX_IN_FLIGHT_LIMIT: usize = MAX_IN_FLIGHT_LIMIT;
    /// Default [`ClientBuilder::stall_timeout`].
    pub const DEFAULT_STALL_TIMEOUT: Duration = Duration::from_secs(5);

    /// A builder for the daemon serving `prefix` (e.g.
    /// [`DEFAULT_PREFIX`](footstrike_msgs::service::DEFAULT_PREFIX)), speaking version 2.
    pub fn new(prefix: &str) -> Self {
        ClientBuilder {
            prefix: prefix.to_owned(),
            source: None,
            ready_timeout: Self::DEFAULT_READY_TIMEOUT,
            max_in_flight: Self::DEFAULT_MAX_IN_FLIGHT,
            stall_timeout: Self::DEFAULT_STALL_TIMEOUT,
            remote: false,
            wire: PhantomData,
        }
    }
}

impl<W: Wire> ClientBuilder<W> {
    /// The same settings for a client of wire version `W2`: `.wire::<V1>()` for the
    /// version-1 services and payloads, `.wire::<V2>()` (the default) for version 2.
    pub fn wire<W2: Wire>(self) -> ClientBuilder<W2> {
        ClientBuilder {
            prefix: self.prefix,
            source: self.source,
            ready_timeout: self.ready_timeout,
            max_in_flight: self.max_in_flight,
            stall_timeout: self.stall_timeout,
            remote: self.remote,
            wire: PhantomData,
        }
    }

    /// The source id stamped on every touchdown sent with [`Client::submit`]. Default: a
    /// random pipeline number, subject 0, foot unknown, so that two clients never share one.
    pub fn source(mut self, source: SourceId) -> Self {
        self.source = Some(source);
        self
    }

    /// How long [`ClientBuilder::connect`] waits for the daemon's answer to its readiness
    /// probe. Default 5 s.
    pub fn ready_timeout(mut self, timeout: Duration) -> Self {
        self.ready_timeout = timeout;
        self
    }

    /// Most touchdowns awaiting their results at once; [`Client::submit`] fails with
    /// [`ClientError::InFlightLimit`] beyond. Clamped to `1..=`[`Self::MAX_IN_FLIGHT_LIMIT`].
    /// Default 256.
    pub fn max_in_flight(mut self, n: usize) -> Self {
        self.max_in_flight = n.clamp(1, MAX_IN_FLIGHT_LIMIT);
        self
    }

    /// How long a publish waits while the daemon's touchdown buffer is full before it gives
    /// up. Waiting is the backpressure that keeps a busy daemon from losing touchdowns; a
    /// daemon that has not taken one touchdown for this long is frozen or dead (a daemon
    /// killed with SIGKILL stays registered, with a full buffer nobody reads, until some
    /// process cleans up after it). The touchdown is then not sent, the client removes dead
    /// nodes itself, and the call fails with [`ClientError::Disconnected`] if no daemon
    /// subscribes any more, else with [`ClientError::Stalled`]. Default 5 s; at least 1 ms.
    pub fn stall_timeout(mut self, timeout: Duration) -> Self {
        self.stall_timeout = timeout.max(Duration::from_millis(1));
        self
    }

    /// Whether this client runs on another host than the daemon, behind the zenoh tunnel
    /// (version 2; default no). Its own result service is then `<prefix>/v2/remote/<id>`
    /// instead of `<prefix>/v2/impact/<id>`, so that the tunnels bridge it and leave the
    /// services of the daemon's local clients alone (each admits two nodes only).
    pub fn remote(mut self, remote: bool) -> Self {
        self.remote = remote;
        self
    }

    /// Opens the ports and waits for the daemon: [`ClientBuilder::open`] then
    /// [`Client::wait_ready`] with the ready timeout. Fails with
    /// [`ClientError::NotReachable`] when no daemon answers in time.
    pub fn connect(self) -> Result<Client<W>, ClientError> {
        let timeout = self.ready_timeout;
        let mut client = self.open()?;
        client.wait_ready(timeout)?;
        Ok(client)
    }

    /// Opens the ports without waiting for a daemon. [`Client::submit`] refuses to send until
    /// [`Client::wait_ready`] has succeeded.
    pub fn open(self) -> Result<Client<W>, ClientError> {
        footstrike_msgs::service::config::load().map_err(ClientError::Config)?;
        let names = ServiceNames::new(&self.prefix);
        let (touchdown_name, impact_name) =
            (W::touchdown_service(&names), W::impact_service(&names));
        let longest = names.client_impact(u32::MAX);
        for name in [touchdown_name, impact_name, &longest] {
            footstrike_msgs::service::service_name(name).map_err(|source| {
                ClientError::InvalidPrefix {
                    prefix: self.prefix.clone(),
                    source,
                }
            })?;
        }
        let node_name = NodeName::new("footstrike-client")
            .map_err(|e| ClientError::Node(NodeError::Name(e)))?;
        // No signal handlers: Ctrl-C keeps the application's own behaviour.
        let node = NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| ClientError::Node(NodeError::Create(e)))?;

        let touchdown = open_publish_subscribe::<W::Touchdown>(
            &node,
            touchdown_name,
            ServiceLimits::TOUCHDOWN,
        )?;
        let touchdown_event = open_event(&node, touchdown_name, ServiceLimits::TOUCHDOWN)?;
        let (client_id, impact, impact_event) = if W::PER_CLIENT {
            own_result_service::<W::Result>(&node, &names, self.remote)?
        } else {
            (
                0,
                open_publish_subscribe::<W::Result>(&node, impact_name, ServiceLimits::IMPACT)?,
                open_event(&node, impact_name, ServiceLimits::IMPACT)?,
            )
        };

        let stall_timeout = self.stall_timeout;
        let stall_handler = move |info: &BackpressureInfo| {
            if info.elapsed_time < stall_timeout {
                BackpressureAction::Retry
            } else {
                BackpressureAction::DiscardDataAndFail
            }
        };
        let publisher = touchdown
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(stall_handler)
            .create()
            .map_err(|e| ClientError::Port(PortError::CreatePublisher(e)))?;
        let notifier = touchdown_event
            .notifier_builder()
            .create()
            .map_err(|e| ClientError::Port(PortError::CreateNotifier(e)))?;
        // The result subscriber exists before any probe is sent, so the daemon finds it when
        // it binds this client's id.
        let subscriber = impact
            .subscriber_builder()
            .create()
            .map_err(|e| ClientError::Port(PortError::CreateSubscriber(e)))?;
        let listener = impact_event
            .listener_builder()
            .create()
            .map_err(|e| ClientError::Port(PortError::CreateListener(e)))?;
        let control = if W::PER_CLIENT {
            let limits = ServiceLimits::CONTROL;
            let service = open_publish_subscribe::<ControlRequest>(&node, &names.control, limits)?;
            let event = open_event(&node, &names.control, limits)?;
            let publisher = service
                .publisher_builder()
                .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
                .set_backpressure_handler(stall_handler)
                .create()
                .map_err(|e| ClientError::Port(PortError::CreatePublisher(e)))?;
            let notifier = event
                .notifier_builder()
                .create()
                .map_err(|e| ClientError::Port(PortError::CreateNotifier(e)))?;
            Some(ControlPorts {
                publisher,
                notifier,
                _service: service,
                _event: event,
            })
        } else {
            None
        };

        let source = self
            .source
            .unwrap_or_else(|| SourceId::new(random_u64() as u32, 0, Default::default()));
        tracing::debug!(
            prefix = %self.prefix,
            %source,
            version = W::VERSION,
            client = %format!("{client_id:08x}"),
            "footstrike client opened"
        );
        Ok(Client {
            prefix: self.prefix,
            source,
            client_id,
            next_sequence: 0,
            max_in_flight: self.max_in_flight,
            ready_timeout: self.ready_timeout,
            stall_timeout,
            pending: Pending::new(),
            queue: VecDeque::new(),
            ready: false,
            reconnecting: false,
            next_reconnect_probe: Instant::now(),
            probe_nonce: 0,
            daemon: None,
            refused: None,
            bodies: BTreeMap::new(),
            next_body_id: REGISTERED_BODY_IDS.start,
            resync: false,
            control_nonce: 0,
            control_reply: None,
            stats: ClientStats::default(),
            recheck: Recheck::new(),
            last_wait_by_event: None,
            publisher,
            notifier,
            control,
            subscriber,
            listener,
            touchdown_service: touchdown,
            node,
        })
    }
}

/// Creates this client's own result service `<prefix>/v2/impact/<id>` (and its event) under
/// a random id; an id whose service exists already (another client's, or a squatter's) is
/// skipped. Returns the id and the two services.
#[allow(clippy::type_complexity)]
fn own_result_service<R: ResultMessage>(
    node: &Node<ipc::Service>,
    names: &ServiceNames,
    remote: bool,
) -> Result<
    (
        u32,
        publish_subscribe::PortFactory<ipc::Service, R, ()>,
        event::PortFactory<ipc::Service>,
    ),
    ClientError,
> {
    let limits = ServiceLimits::CLIENT_IMPACT;
    let mut last = None;
    for _ in 0..CLIENT_ID_ATTEMPTS {
        let id = (random_u64() as u32 & !REMOTE_CLIENT_BIT).max(1)
            | if remote { REMOTE_CLIENT_BIT } else { 0 };
        let name = names.client_impact(id);
        let service = match create_publish_subscribe::<R>(node, &name, limits) {
            Ok(s) => s,
            Err(e) if e.kind() == OpenErrorKind::AlreadyExists => {
                last = Some(e);
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        match create_event(node, &name, limits) {
            Ok(event) => return Ok((id, service, event)),
            Err(e) if e.kind() == OpenErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e.into()),
        }
    }
    Err(last.expect("at least one attempt").into())
}

/// The control publisher of a version-2 client, on `<prefix>/v2/control`.
struct ControlPorts {
    publisher: Publisher<ipc::Service, ControlRequest, ()>,
    notifier: Notifier<ipc::Service>,
    _service: publish_subscribe::PortFactory<ipc::Service, ControlRequest, ()>,
    _event: event::PortFactory<ipc::Service>,
}

/// A connection to the footstrike daemon serving one prefix, on wire version `W`.
///
/// By default (`W` = [`V2`]) publishes [`TouchdownStateV2`]s on `<prefix>/v2/touchdown`
/// (waking the daemon through the paired event after every one) and receives
/// [`ImpactResultV2`]s from `<prefix>/v2/impact`, keeping only the results of its own
/// touchdowns, matched by `(source, sequence)` ([`Ticket`]). A touchdown names the model
/// variant it asks for ([`TouchdownStateV2::with_options`]); a [`TouchdownState`] given to
/// it is sent as the same touchdown asking for the paper's model. A `Client<V1>`
/// ([`ClientBuilder::wire`]) speaks version 1 instead: [`TouchdownState`] on
/// `<prefix>/touchdown`, [`ImpactResult`] from `<prefix>/impact`.
///
/// **One thread.** iceoryx2's ports are not `Send`: a `Client` lives and dies on the thread
/// that opened it. Open one client per thread.
///
/// Waiting ([`Client::recv_timeout`], [`Client::evaluate`], [`Client::wait_ready`]) sleeps on
/// the result event and is bounded by its timeout; nothing busy-spins. An event that finds no
/// result (across the zenoh tunnel an event can overtake its sample) is followed by short
/// re-checks ([`Recheck`]) instead of a sleep until the timeout.
pub struct Client<W: Wire = V2> {
    prefix: String,
    source: SourceId,
    /// The id of this client's own result service (version 2), 0 for version 1.
    client_id: u32,
    next_sequence: u64,
    max_in_flight: usize,
    /// See [`ClientBuilder::ready_timeout`]; also bounds a body request.
    ready_timeout: Duration,
    /// See [`ClientBuilder::stall_timeout`].
    stall_timeout: Duration,
    pending: Pending<()>,
    /// Received replies not yet handed out.
    queue: VecDeque<Reply<W::Result>>,
    ready: bool,
    /// Set when a touchdown reached no daemon: [`Client::submit_raw`] re-runs the readiness
    /// probe (without blocking) and resumes once a daemon answers it.
    reconnecting: bool,
    /// Earliest time of the next probe while reconnecting.
    next_reconnect_probe: Instant,
    /// Nonce of the current readiness probe, in its `capture_time_ns`.
    probe_nonce: u64,
    /// The instance of the daemon that answered last (version 2).
    daemon: Option<u32>,
    /// The daemon answered the probe with `TooManyClients`: its maximum.
    refused: Option<u64>,
    /// The bodies this client registered, by id: registered again, with the same ids, with a
    /// restarted daemon.
    bodies: BTreeMap<u32, BodyParameters>,
    /// The id the next registered body gets.
    next_body_id: u32,
    /// Set when a result came from another daemon instance than the last: the bodies are to
    /// be registered again before the next touchdown is sent.
    resync: bool,
    /// Nonce of the control request awaiting its answer.
    control_nonce: u64,
    /// The answer to that request, once arrived.
    control_reply: Option<W::Result>,
    stats: ClientStats,
    /// Re-checks after a result event that came before its sample (across the tunnel).
    recheck: Recheck,
    /// Set by [`Client::wait_event`]: whether that wait was ended by an event; taken by the
    /// next [`Client::poll`], which records what it found in `recheck`.
    last_wait_by_event: Option<bool>,
    publisher: Publisher<ipc::Service, W::Touchdown, ()>,
    notifier: Notifier<ipc::Service>,
    /// Version 2 only.
    control: Option<ControlPorts>,
    subscriber: Subscriber<ipc::Service, W::Result, ()>,
    listener: Listener<ipc::Service>,
    /// The touchdown service: who subscribes to it (the daemon) after a stall.
    touchdown_service: publish_subscribe::PortFactory<ipc::Service, W::Touchdown, ()>,
    // Dropped last: the ports above belong to it.
    node: Node<ipc::Service>,
}

impl<W: Wire> std::fmt::Debug for Client<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Client")
            .field("prefix", &self.prefix)
            .field("version", &W::VERSION)
            .field("source", &self.source)
            .field("client", &format_args!("{:08x}", self.client_id))
            .field("bodies", &self.bodies.len())
            .field("next_sequence", &self.next_sequence)
            .field("in_flight", &self.pending.len())
            .field("ready", &self.ready)
            .finish_non_exhaustive()
    }
}

impl Client {
    /// Connects to the daemon serving `prefix` with the defaults of [`ClientBuilder`]
    /// (version 2): waits up to 5 s for it to answer the readiness probe.
    pub fn connect(prefix: &str) -> Result<Client, ClientError> {
        ClientBuilder::new(prefix).connect()
    }

    /// A [`ClientBuilder`] for `prefix` (version 2; [`ClientBuilder::wire`] for version 1).
    pub fn builder(prefix: &str) -> ClientBuilder {
        ClientBuilder::new(prefix)
    }
}

impl<W: Wire> Client<W> {
    /// The schema version this client speaks ([`Wire::VERSION`]).
    pub fn version(&self) -> u32 {
        W::VERSION
    }

    /// The service prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The source id [`Client::submit`] stamps on touchdowns.
    pub fn source(&self) -> SourceId {
        self.source
    }

    /// The id of this client's own result service, `<prefix>/v2/impact/<id>` (8 hexadecimal
    /// digits), stamped on its touchdowns; 0 for a version-1 client, whose results come on
    /// the shared `<prefix>/impact`.
    pub fn client_id(&self) -> u32 {
        self.client_id
    }

    /// The instance of the daemon that answered last (version 2; `None` before the first
    /// answer).
    pub fn daemon_instance(&self) -> Option<u32> {
        self.daemon
    }

    /// The bodies this client has registered, by id.
    pub fn bodies(&self) -> &BTreeMap<u32, BodyParameters> {
        &self.bodies
    }

    /// The sequence number the next [`Client::submit`] will use.
    pub fn next_sequence(&self) -> u64 {
        self.next_sequence
    }

    /// Touchdowns awaiting their results.
    pub fn in_flight(&self) -> usize {
        self.pending.len()
    }

    /// The in-flight limit ([`ClientBuilder::max_in_flight`]).
    pub fn max_in_flight(&self) -> usize {
        self.max_in_flight
    }

    /// Whether the readiness handshake has succeeded.
    pub fn is_ready(&self) -> bool {
        self.ready
    }

    /// Counters since the client opened.
    pub fn stats(&self) -> ClientStats {
        self.stats
    }

    /// The readiness handshake: publishes a probe (`body_id` = [`PING_BODY_ID`]) and waits for
    /// the daemon's [`StatusCode::Pong`], re-publishing the probe with growing pauses (5 ms to
    /// 200 ms), since a probe published before the daemon's subscriber connected is lost
    /// without an error. Only then can touchdowns be sent without silent loss. Results that
    /// arrive meanwhile are kept for [`Client::try_recv`].
    ///
    /// Fails with [`ClientError::NotReachable`] when no answer comes within `timeout`.
    pub fn wait_ready(&mut self, timeout: Duration) -> Result<(), ClientError> {
        let start = Instant::now();
        let deadline = deadline_after(timeout);
        self.ready = false;
        self.refused = None;
        self.probe_nonce = random_u64() | 1;
        let mut pause = PROBE_INTERVAL.0;
        let mut next_probe = start;
        loop {
            let now = Instant::now();
            if now >= next_probe {
                match self.send_probe() {
                    // A dead daemon was found and removed: wait for a new one.
                    Ok(()) | Err(ClientError::Disconnected) => {}
                    Err(e) => return Err(e),
                }
                next_probe = now + pause;
                pause = (pause * 2).min(PROBE_INTERVAL.1);
            }
            self.poll()?;
            if let Some(max_clients) = self.refused {
                return Err(ClientError::NotServed { max_clients });
            }
            if self.ready {
                tracing::debug!(prefix = %self.prefix, elapsed = ?start.elapsed(), "daemon ready");
                return Ok(());
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(ClientError::NotReachable {
                    prefix: self.prefix.clone(),
                    timeout,
                });
            }
            self.wait_event(next_probe.min(deadline) - now)?;
        }
    }

    /// Publishes `state` with this client's source and the next sequence number (both
    /// overwritten; everything else, including `version`, `body_id` and the options, as given
    /// once `state` is in this client's wire version: `Into` turns a [`TouchdownState`] into a
    /// [`TouchdownStateV2`] of the paper's model). Does not wait for the result; returns the
    /// ticket it will be matched by.
    ///
    /// Fails without sending when the client is not ready ([`ClientError::NotReady`]; after
    /// the daemon has gone, [`ClientError::Disconnected`] until a daemon answers the probe
    /// this call re-publishes, see [`ClientError::Disconnected`]), when
    /// [`Client::max_in_flight`] results are outstanding ([`ClientError::InFlightLimit`]), or
    /// when `body_id` is [`PING_BODY_ID`]. Blocks while the daemon's input buffer is full
    /// (backpressure, never loss).
    pub fn submit(&mut self, state: impl Into<W::Touchdown>) -> Result<Ticket, ClientError> {
        let mut state = state.into();
        state.set_ticket(self.source, self.next_sequence);
        let ticket = self.submit_raw(state)?;
        self.next_sequence += 1;
        Ok(ticket)
    }

    /// Publishes `state` exactly as given, with the caller's own source and sequence (e.g. a
    /// pipeline with its own numbering). Its results are matched like those of
    /// [`Client::submit`]; a `(source, sequence)` already in flight is refused
    /// ([`ClientError::SequenceInFlight`]).
    pub fn submit_raw(&mut self, state: impl Into<W::Touchdown>) -> Result<Ticket, ClientError> {
        let mut state = state.into();
        if state.body_id() == PING_BODY_ID {
            return Err(ClientError::ReservedBodyId);
        }
        state.set_client(self.client_id);
        if !self.ready {
            if !self.reconnecting {
                return Err(ClientError::NotReady);
            }
            self.reconnect_step()?;
            if !self.ready {
                return Err(ClientError::Disconnected);
            }
        }
        if self.resync {
            self.register_again()?;
        }
        if self.pending.len() >= self.max_in_flight {
            return Err(ClientError::InFlightLimit {
                limit: self.max_in_flight,
            });
        }
        // Keep the result buffer empty of other clients' results.
        self.poll()?;
        let ticket = Ticket::of_state(&state);
        if self.pending.insert(ticket, ()).is_err() {
            return Err(ClientError::SequenceInFlight(ticket));
        }
        match self.publish(state) {
            Ok(0) => {
                // No daemon subscribes any more: nobody will answer.
                self.pending.give_up(ticket);
                self.start_reconnecting();
                return Err(ClientError::Disconnected);
            }
            Ok(_) => {}
            Err(e) => {
                self.pending.give_up(ticket);
                return Err(e);
            }
        }
        self.stats.submitted += 1;
        Ok(ticket)
    }

    /// The next reply, if one has arrived; never blocks.
    pub fn try_recv(&mut self) -> Result<Option<Reply<W::Result>>, ClientError> {
        if self.queue.is_empty() {
            self.poll()?;
        }
        Ok(self.queue.pop_front())
    }

    /// The next reply, waiting up to `timeout` for it ([`ClientError::Timeout`] after that;
    /// any timeout up to `Duration::MAX`, a longer one than
    /// [`LONGEST_TIMEOUT`](footstrike_msgs::service::LONGEST_TIMEOUT), about a century, waits
    /// that long). Sleeps on the daemon's result event between checks.
    pub fn recv_timeout(&mut self, timeout: Duration) -> Result<Reply<W::Result>, ClientError> {
        let deadline = deadline_after(timeout);
        loop {
            if let Some(reply) = self.try_recv()? {
                return Ok(reply);
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(ClientError::Timeout { timeout });
            }
            self.wait_event(deadline - now)?;
        }
    }

    /// Round trip: submits `state` ([`Client::submit`]) and waits up to `timeout` for its
    /// result. A rejected input is an `Ok` result with an error status, not an `Err`.
    ///
    /// Replies to earlier touchdowns that arrive meanwhile stay queued for
    /// [`Client::try_recv`]. On timeout the touchdown is given up: it no longer counts as in
    /// flight, and should its result come after all it is reported as [`Reply::Late`].
    pub fn evaluate(
        &mut self,
        state: impl Into<W::Touchdown>,
        timeout: Duration,
    ) -> Result<W::Result, ClientError> {
        let deadline = deadline_after(timeout);
        let ticket = self.submit(state)?;
        let mut scanned = 0;
        loop {
            while scanned < self.queue.len() {
                if self.queue[scanned].ticket() == ticket {
                    match self.queue.remove(scanned) {
                        Some(Reply::Result(r)) => return Ok(r),
                        Some(Reply::Lost(t)) => return Err(ClientError::Lost(t)),
                        // Duplicates or unknowns of an earlier use of the ticket: skip.
                        Some(other) => {
                            self.queue.insert(scanned, other);
                            scanned += 1;
                        }
                        None => unreachable!("index checked against the queue length"),
                    }
                } else {
                    scanned += 1;
                }
            }
            if self.poll()? > 0 {
                continue;
            }
            let now = Instant::now();
            if now >= deadline {
                self.pending.give_up(ticket);
                return Err(ClientError::Timeout { timeout });
            }
            self.wait_event(deadline - now)?;
        }
    }

    /// Stops waiting for the result of `ticket` (e.g. after a timeout of the caller's own, or
    /// when the daemon died with it in its buffer): it no longer counts as in flight; should
    /// its result still come it is reported as [`Reply::Late`]. Returns whether `ticket` was
    /// in flight.
    pub fn give_up(&mut self, ticket: Ticket) -> bool {
        self.pending.give_up(ticket)
    }

    /// The daemon has gone (a touchdown reached no subscriber): keep the ports (the services
    /// persist, both sides `open_or_create` them) and re-run the handshake from the next
    /// submits, with a fresh probe nonce so that no stale answer counts.
    fn start_reconnecting(&mut self) {
        self.ready = false;
        self.reconnecting = true;
        self.probe_nonce = random_u64() | 1;
        self.next_reconnect_probe = Instant::now();
        tracing::warn!(prefix = %self.prefix, "daemon gone; re-probing on the next submits");
    }

    /// One non-blocking step of the re-handshake: takes what has arrived (the daemon's
    /// `Pong` sets `ready`), else publishes a probe, at most one per [`PROBE_INTERVAL`]`.0`.
    fn reconnect_step(&mut self) -> Result<(), ClientError> {
        self.poll()?;
        if self.ready {
            return Ok(());
        }
        let now = Instant::now();
        if now >= self.next_reconnect_probe {
            self.send_probe()?;
            self.next_reconnect_probe = now + PROBE_INTERVAL.0;
        }
        self.poll()?;
        Ok(())
    }

    /// Publishes one sample and wakes the daemon; returns how many subscribers received it.
    ///
    /// Blocks while the daemon's buffer is full, at most the stall timeout; then the sample
    /// is not sent, dead nodes are removed, and the result is [`ClientError::Disconnected`]
    /// (the daemon was dead: no touchdown subscriber is left) or [`ClientError::Stalled`].
    fn publish(&mut self, state: W::Touchdown) -> Result<usize, ClientError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| ClientError::Port(PortError::Loan(e)))?;
        let receivers = match sample.write_payload(state).send() {
            Ok(n) => n,
            Err(SendError::UnableToDeliver) => return Err(self.on_stall()),
            Err(e) => return Err(ClientError::Port(PortError::Send(e))),
        };
        self.notifier
            .notify()
            .map_err(|e| ClientError::Port(PortError::Notify(e)))?;
        Ok(receivers)
    }

    /// The daemon's buffer stayed full for the stall timeout.
    fn on_stall(&mut self) -> ClientError {
        let cleanup = self.node.try_cleanup_dead_nodes();
        tracing::warn!(
            prefix = %self.prefix,
            stall_timeout = ?self.stall_timeout,
            dead_nodes_removed = cleanup.cleanups,
            "the daemon took no touchdown within the stall timeout"
        );
        // Whoever else died is gone now; is the daemon's subscriber among them?
        let subscribers = self
            .touchdown_service
            .dynamic_config()
            .number_of_subscribers();
        if subscribers == 0 {
            self.start_reconnecting();
            ClientError::Disconnected
        } else {
            ClientError::Stalled {
                timeout: self.stall_timeout,
            }
        }
    }

    fn send_probe(&mut self) -> Result<(), ClientError> {
        let mut probe = W::Touchdown::probe(
            self.source,
            PROBE_SEQUENCE_BASE + self.stats.probes,
            self.probe_nonce,
        );
        probe.set_client(self.client_id);
        self.publish(probe)?;
        self.stats.probes += 1;
        Ok(())
    }

    /// Takes what the result buffer holds (at most one buffer's worth) and classifies it;
    /// returns how many replies were queued.
    fn poll(&mut self) -> Result<usize, ClientError> {
        let before = self.queue.len();
        let mut received = 0;
        for _ in 0..MAX_DRAIN {
            let result = match self.subscriber.receive() {
                Ok(Some(sample)) => *sample.payload(),
                Ok(None) => break,
                Err(e) => return Err(ClientError::Port(PortError::Receive(e))),
            };
            received += 1;
            self.classify(result);
        }
        if let Some(by_event) = self.last_wait_by_event.take() {
            if self.pending.is_empty() {
                self.recheck.record(by_event, received > 0);
            } else {
                self.recheck.record_awaiting(by_event, received > 0);
            }
        }
        Ok(self.queue.len() - before)
    }

    fn classify(&mut self, r: W::Result) {
        self.note_daemon(r.daemon());
        let status = r.status_code();
        if status == Some(StatusCode::Pong) {
            if r.source() == self.source && r.capture_time_ns() == self.probe_nonce {
                if self.reconnecting {
                    tracing::info!(prefix = %self.prefix, "daemon answering again");
                }
                self.ready = true;
                self.reconnecting = false;
            }
            return;
        }
        if status == Some(StatusCode::TooManyClients)
            && r.source() == self.source
            && r.capture_time_ns() == self.probe_nonce
        {
            self.refused = Some(r.error_value() as u64);
            return;
        }
        if self.control_nonce != 0
            && r.capture_time_ns() == self.control_nonce
            && r.source() == SourceId::default()
            && r.sequence() == 0
            && is_control_answer(status)
        {
            self.control_reply = Some(r);
            return;
        }
        match self.pending.on_result(&r) {
            Match::Answer { result, lost, .. } => {
                self.push_lost(lost);
                self.stats.results += 1;
                self.queue.push_back(Reply::Result(result));
            }
            Match::Late { result, lost, .. } => {
                self.push_lost(lost);
                self.stats.late += 1;
                self.queue.push_back(Reply::Late(result));
            }
            Match::Duplicate(result) => {
                self.stats.duplicates += 1;
                self.queue.push_back(Reply::Duplicate(result));
            }
            Match::Unknown(result) => {
                self.stats.unknown += 1;
                self.queue.push_back(Reply::Unknown(result));
            }
            Match::Foreign(_) => self.stats.foreign += 1,
        }
    }

    /// Records the instance of the daemon that sent a result (0: none, a shared service); a
    /// change means the daemon restarted and has forgotten this client's bodies.
    fn note_daemon(&mut self, instance: u32) {
        if instance == 0 {
            return;
        }
        match self.daemon {
            Some(d) if d == instance => {}
            Some(d) => {
                tracing::warn!(
                    prefix = %self.prefix,
                    before = %format!("{d:08x}"),
                    now = %format!("{instance:08x}"),
                    bodies = self.bodies.len() as u64,
                    "the daemon restarted; registering this client's bodies again"
                );
                self.daemon = Some(instance);
                self.resync = !self.bodies.is_empty();
            }
            None => self.daemon = Some(instance),
        }
    }

    /// After a daemon restart: registers every body again under its id, before any further
    /// touchdown is sent.
    fn register_again(&mut self) -> Result<(), ClientError> {
        let bodies: Vec<(u32, BodyParameters)> =
            self.bodies.iter().map(|(id, p)| (*id, *p)).collect();
        for (id, params) in bodies {
            let request = ControlRequest::register_body(self.client_id, id, 0, &params);
            if let Err(e) = self.control_request(request, StatusCode::BodyRegistered) {
                return Err(ClientError::Resync(Box::new(e)));
            }
        }
        self.resync = false;
        tracing::info!(prefix = %self.prefix, bodies = self.bodies.len() as u64, "bodies registered again");
        Ok(())
    }

    /// Publishes `request` with a fresh nonce on the control service and waits up to the
    /// ready timeout for its answer; `Ok` when the answer's status is `accepted`.
    fn control_request(
        &mut self,
        mut request: ControlRequest,
        accepted: StatusCode,
    ) -> Result<W::Result, BodyError> {
        if !self.ready {
            return Err(ClientError::NotReady.into());
        }
        let Some(control) = &self.control else {
            return Err(ClientError::NotReady.into());
        };
        self.control_nonce = random_u64() | 1;
        self.control_reply = None;
        request.nonce = self.control_nonce;
        let sample = control
            .publisher
            .loan_uninit()
            .map_err(|e| ClientError::Port(PortError::Loan(e)))?;
        match sample.write_payload(request).send() {
            Ok(0) => {
                self.start_reconnecting();
                return Err(ClientError::Disconnected.into());
            }
            Ok(_) => {}
            Err(e) => return Err(ClientError::Port(PortError::Send(e)).into()),
        }
        control
            .notifier
            .notify()
            .map_err(|e| ClientError::Port(PortError::Notify(e)))?;
        let timeout = self.ready_timeout;
        let deadline = deadline_after(timeout);
        let reply = loop {
            self.poll()?;
            if let Some(r) = self.control_reply.take() {
                break r;
            }
            let now = Instant::now();
            if now >= deadline {
                self.control_nonce = 0;
                return Err(BodyError::NoAnswer { timeout });
            }
            self.wait_event(deadline - now)?;
        };
        self.control_nonce = 0;
        match reply.status_code() {
            Some(code) if code == accepted => Ok(reply),
            code => {
                let code = code.unwrap_or(StatusCode::Internal);
                Err(BodyError::Refused {
                    code,
                    index: reply.error_index(),
                    value: reply.error_value(),
                    message: footstrike_msgs::json::status_message(
                        code,
                        reply.error_index(),
                        reply.error_value(),
                    ),
                })
            }
        }
    }

    fn push_lost(&mut self, lost: Vec<(Ticket, ())>) {
        for (ticket, ()) in lost {
            tracing::warn!(source = %ticket.source, sequence = ticket.sequence, "result lost");
            self.stats.lost += 1;
            self.queue.push_back(Reply::Lost(ticket));
        }
    }

    /// Sleeps until the daemon signals a result or `timeout` passes, or only until the next
    /// re-check when the last event brought no result ([`Recheck`]). What is left of a
    /// deadline can be under a microsecond, which the listener would take for no timeout at
    /// all ([`listener_timeout`]).
    fn wait_event(&mut self, timeout: Duration) -> Result<(), ClientError> {
        let mut by_event = false;
        self.listener
            .timed_wait(
                |_| by_event = true,
                listener_timeout(self.recheck.cap(timeout)),
            )
            .map_err(|e| ClientError::Port(PortError::Wait(e)))?;
        self.last_wait_by_event = Some(by_event);
        Ok(())
    }
}

impl Client<V2> {
    /// Registers `body` with the daemon for this client and returns its id, to put in
    /// `body_id` of this client's touchdowns. The id is this client's only: another client's
    /// touchdowns cannot use it, nor can another client change or remove it. The daemon
    /// keeps it until [`Client::remove_body`], the client's goodbye (dropping it) or its
    /// death; after a daemon restart the client registers it again, under the same id, by
    /// itself before its next touchdown.
    ///
    /// Waits up to the ready timeout for the daemon's answer. Refused ([`BodyError::Refused`])
    /// when the client has the daemon's maximum of bodies (`TooManyBodies`) or the daemon does
    /// not serve it (`TooManyClients`).
    pub fn register_body(&mut self, body: &Body) -> Result<u32, BodyError> {
        self.register_parameters(body.params())
    }

    /// As [`Client::register_body`] for parameters not checked by this process: the daemon
    /// checks them as `--params` does and refuses a body that is not physical with
    /// `InvalidBody`, naming the parameter (`index` in Table 1's order) and its value.
    pub fn register_parameters(&mut self, params: &BodyParameters) -> Result<u32, BodyError> {
        let id = self.next_body_id;
        let request = ControlRequest::register_body(self.client_id, id, 0, params);
        self.control_request(request, StatusCode::BodyRegistered)?;
        self.next_body_id += 1;
        self.bodies.insert(id, *params);
        Ok(id)
    }

    /// Removes the body `id` this client registered. The client forgets it at once (it is not
    /// registered again after a restart); the daemon refuses with `InvalidBodyId` an id it
    /// does not hold for this client.
    pub fn remove_body(&mut self, id: u32) -> Result<(), BodyError> {
        self.bodies.remove(&id);
        let request = ControlRequest::remove_body(self.client_id, id, 0);
        self.control_request(request, StatusCode::BodyRemoved)?;
        Ok(())
    }
}

impl<W: Wire> Drop for Client<W> {
    /// Says goodbye (version 2): the daemon forgets this client and its bodies at once
    /// rather than at its next cleanup. Best effort; nothing waits for an answer.
    fn drop(&mut self) {
        if let Some(control) = &self.control
            && self.ready
            && let Ok(sample) = control.publisher.loan_uninit()
        {
            let goodbye = ControlRequest::goodbye(self.client_id, 0);
            if sample.write_payload(goodbye).send().is_ok() {
                let _ = control.notifier.notify();
            }
        }
    }
}

/// Whether `status` answers a control request.
fn is_control_answer(status: Option<StatusCode>) -> bool {
    matches!(
        status,
        Some(
            StatusCode::BodyRegistered
                | StatusCode::BodyRemoved
                | StatusCode::InvalidBody
                | StatusCode::TooManyBodies
                | StatusCode::InvalidBodyId
                | StatusCode::TooManyClients
                | StatusCode::InvalidRequest
                | StatusCode::ForeignClient
        )
    )
}

/// A random number from the standard library's randomly keyed hasher, mixed with the time and
/// the process id.
fn random_u64() -> u64 {
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0),
    );
    h.finish()
}
