//! The daemon's version-2 clients: each one's result service, its registered bodies, and who
//! may speak for it.
//!
//! A version-2 client creates `<prefix>/v2/impact/<client>` (its id, chosen at random) with
//! [`ServiceLimits::CLIENT_IMPACT`], subscribes to it, and stamps its id on every touchdown
//! ([`TouchdownStateV2::client`]) and control request. The first message the daemon receives
//! with an id it does not know (the client's readiness probe, normally) **binds** the id: the
//! daemon opens, never creates, that service, and accepts the binding only if one of the
//! service's subscribers belongs to the node that sent the message (iceoryx2 writes the
//! sender's node id into every sample's header). From then on, the id belongs to that node:
//!
//! - its results, pongs and control answers go only to its own service, which admits two
//!   nodes (the client's and the daemon's), so no other process can open it to read them;
//! - a message naming the id from another node is refused with `ForeignClient`, answered on
//!   the sender's own service if it has one, else only counted and logged (it has nowhere to
//!   go), and changes nothing: no process can register, remove or use another's bodies;
//! - a result to a client whose buffer is full waits for it at most the slow-subscriber
//!   timeout, then it and further results are dropped for that client at once (counted) until
//!   the next cleanup tick, as on the shared services: a client that does not read costs the
//!   others at most one timeout per cleanup interval.
//!
//! Beyond `max_clients` a client is answered `TooManyClients` on its service (kept for one
//! cleanup interval so the answer can be read, then dropped). A client is forgotten, with its
//! bodies and its publisher, when it says goodbye or when its service has no subscriber left
//! (its node died and was cleaned up, checked on the cleanup tick).
//!
//! Through the zenoh tunnel a remote client's messages arrive from the tunnel's node, which
//! also holds the mirrored service's ports on the daemon's host: the check holds the same
//! way, with the tunnel standing in for the remote node.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[cfg(doc)]
use footstrike_msgs::TouchdownStateV2;
use footstrike_msgs::service::{
    OpenError, REMOTE_CLIENT_BIT, ServiceLimits, open_existing_event,
    open_existing_publish_subscribe,
};
use footstrike_msgs::{ControlKind, ControlRequest, ImpactResultV2, SCHEMA_VERSION_V2};
use footstrike_msgs::{ServiceNames, SourceId, StatusCode};
use iceoryx2::node::Node;
use iceoryx2::port::BackpressureInfo;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::{BackpressureStrategy, CallbackProgression, PortFactory};
use iceoryx2::service::port_factory::{event, publish_subscribe};

use super::bodies::{Refusal, RegisteredBodies};
use super::config::ClientLimits;
use super::ports::{Ipc, SlowSubscribers};

/// One bound client.
pub struct ClientEntry {
    /// The node its messages come from.
    pub node: u128,
    /// Its registered bodies.
    pub bodies: RegisteredBodies,
    /// Set when it was refused for `max_clients`: answered `TooManyClients`, dropped on the
    /// first cleanup tick after this instant plus a cleanup interval.
    refused_at: Option<Instant>,
    publisher: Publisher<Ipc, ImpactResultV2, ()>,
    notifier: Notifier<Ipc>,
    service: publish_subscribe::PortFactory<Ipc, ImpactResultV2, ()>,
    _event: event::PortFactory<Ipc>,
}

impl ClientEntry {
    /// Whether it is served (not refused for `max_clients`).
    pub fn served(&self) -> bool {
        self.refused_at.is_none()
    }
}

/// Why a message could not be answered at all (it is counted and logged).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Unroutable {
    /// No client id, or one whose service does not exist or cannot be opened.
    NoService(String),
    /// The client's service exists but no subscriber of the sending node is on it.
    NotTheOwner,
    /// The id belongs to another node, and the sender has no service of its own.
    Foreign,
}

/// What a message's client id resolves to.
pub enum Resolved<'a> {
    /// The sender's own entry (served or refused).
    Own(&'a mut ClientEntry),
    /// The id belongs to another node; the sender's own entry, to answer `ForeignClient` on.
    Foreign(&'a mut ClientEntry),
    /// Nowhere to answer.
    Unroutable(Unroutable),
}

/// Counters of the client table, part of the daemon's [`Stats`](super::Stats).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ClientCounters {
    /// Clients bound (served).
    pub joined: u64,
    /// Clients refused with `TooManyClients`.
    pub refused: u64,
    /// Clients forgotten after their goodbye.
    pub left: u64,
    /// Clients forgotten because their service lost its subscriber (dead or gone).
    pub gone: u64,
    /// Messages refused with `ForeignClient` (answered or not).
    pub foreign: u64,
    /// Messages that could not be answered (see [`Unroutable`]).
    pub unroutable: u64,
    /// Control requests received.
    pub requests: u64,
    /// Bodies registered (re-registrations of the same values included).
    pub bodies_registered: u64,
    /// Bodies removed.
    pub bodies_removed: u64,
    /// Control requests refused (`InvalidBody`, `TooManyBodies`, `InvalidBodyId`,
    /// `InvalidRequest`, `TooManyClients`).
    pub requests_refused: u64,
    /// Results dropped for a client whose buffer was full.
    pub results_dropped: u64,
}

/// The daemon's version-2 clients by id.
pub struct Clients {
    names: ServiceNames,
    limits: ClientLimits,
    /// This daemon's instance, stamped on every answer on a client's service.
    instance: u32,
    map: HashMap<u32, ClientEntry>,
    /// How many ids in `map` have [`REMOTE_CLIENT_BIT`].
    remote: usize,
    /// `(client, node)` pairs whose binding failed, and when: not tried again within
    /// [`RETRY_BINDING`]; forgotten on the cleanup tick.
    failed: HashMap<(u32, u128), Instant>,
    /// The slow-subscriber policy of the clients' own services (as for the shared ones, with
    /// a counter of its own).
    slow: Arc<SlowSubscribers>,
    /// Counters.
    pub counters: ClientCounters,
}

/// A binding that failed is tried again after this long at the earliest (opening a service
/// costs milliseconds): a service that appears a moment after the first message, as one
/// mirrored by the zenoh tunnel does, is bound within this of its appearance.
const RETRY_BINDING: Duration = Duration::from_millis(100);

/// At most this many failed bindings are remembered between cleanup ticks.
const MAX_FAILED: usize = 1024;

impl Clients {
    /// An empty table for the services under `names`, answering as daemon `instance`.
    pub fn new(
        names: ServiceNames,
        limits: ClientLimits,
        instance: u32,
        slow_subscriber_timeout: Duration,
    ) -> Self {
        Clients {
            names,
            limits,
            instance,
            map: HashMap::new(),
            remote: 0,
            failed: HashMap::new(),
            slow: SlowSubscribers::new(slow_subscriber_timeout),
            counters: ClientCounters::default(),
        }
    }

    /// This daemon's instance.
    pub fn instance(&self) -> u32 {
        self.instance
    }

    /// Whether a client behind the tunnel ([`REMOTE_CLIENT_BIT`] in its id) is in the
    /// table: its touchdowns' events may come before their samples.
    pub fn has_remote(&self) -> bool {
        self.remote > 0
    }

    /// Clients served now.
    pub fn served(&self) -> usize {
        self.map.values().filter(|e| e.served()).count()
    }

    /// Resolves the `client` id of a message sent from `sender` (a node id), binding the id
    /// to `sender` if it is new and the service checks out.
    pub fn resolve(&mut self, node: &Node<Ipc>, client: u32, sender: u128) -> Resolved<'_> {
        if client == 0 {
            return Resolved::Unroutable(Unroutable::NoService("no client id".into()));
        }
        let owner = self.map.get(&client).map(|e| e.node);
        match owner {
            Some(n) if n == sender => {}
            Some(_) => {
                self.counters.foreign += 1;
                return match self.map.values_mut().find(|e| e.node == sender) {
                    Some(own) => Resolved::Foreign(own),
                    None => Resolved::Unroutable(Unroutable::Foreign),
                };
            }
            None => {
                if let Err(e) = self.bind(node, client, sender) {
                    return Resolved::Unroutable(e);
                }
            }
        }
        match self.map.get_mut(&client) {
            Some(e) => Resolved::Own(e),
            None => Resolved::Unroutable(Unroutable::NotTheOwner),
        }
    }

    fn bind(&mut self, node: &Node<Ipc>, client: u32, sender: u128) -> Result<(), Unroutable> {
        if self
            .failed
            .get(&(client, sender))
            .is_some_and(|t| t.elapsed() < RETRY_BINDING)
        {
            return Err(Unroutable::NotTheOwner);
        }
        let result = self.open(node, client, sender);
        if result.is_err() && self.failed.len() < MAX_FAILED {
            self.failed.insert((client, sender), Instant::now());
        }
        let entry = result?;
        let name = self.names.client_impact(client);
        if self.served() >= self.limits.max_clients {
            self.counters.refused += 1;
            tracing::warn!(
                client = %format!("{client:08x}"),
                service = %name,
                max_clients = self.limits.max_clients as u64,
                "refusing a client: the daemon serves its maximum of clients (raise [clients] \
                 max_clients)"
            );
            self.insert(
                client,
                ClientEntry {
                    refused_at: Some(Instant::now()),
                    ..entry
                },
            );
        } else {
            self.counters.joined += 1;
            tracing::info!(client = %format!("{client:08x}"), service = %name, "client joined");
            self.insert(client, entry);
        }
        Ok(())
    }

    /// `entry` for `client`, counted in `remote`.
    fn insert(&mut self, client: u32, entry: ClientEntry) {
        if self.map.insert(client, entry).is_none() && client & REMOTE_CLIENT_BIT != 0 {
            self.remote += 1;
        }
    }

    /// The entry of `client`, out of the table and of `remote`.
    fn remove(&mut self, client: u32) -> Option<ClientEntry> {
        let entry = self.map.remove(&client);
        if entry.is_some() && client & REMOTE_CLIENT_BIT != 0 {
            self.remote -= 1;
        }
        entry
    }

    /// Opens the service of `client` and its ports, if `sender` subscribes to it.
    fn open(&self, node: &Node<Ipc>, client: u32, sender: u128) -> Result<ClientEntry, Unroutable> {
        let name = self.names.client_impact(client);
        let no_service = |e: OpenError| Unroutable::NoService(e.to_string());
        let service = open_existing_publish_subscribe::<ImpactResultV2>(
            node,
            &name,
            ServiceLimits::CLIENT_IMPACT,
        )
        .map_err(no_service)?;
        let mut owned = false;
        service.dynamic_config().list_subscribers(|s| {
            owned |= s.node_id.value() == sender;
            CallbackProgression::Continue
        });
        if !owned {
            return Err(Unroutable::NotTheOwner);
        }
        let event =
            open_existing_event(node, &name, ServiceLimits::CLIENT_IMPACT).map_err(no_service)?;
        let slow = self.slow.clone();
        let publisher = service
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(move |info: &BackpressureInfo| slow.on_full_buffer(info))
            .create()
            .map_err(|e| Unroutable::NoService(format!("cannot publish on \"{name}\": {e:?}")))?;
        let notifier = event
            .notifier_builder()
            .create()
            .map_err(|e| Unroutable::NoService(format!("cannot notify on \"{name}\": {e:?}")))?;
        Ok(ClientEntry {
            node: sender,
            bodies: RegisteredBodies::default(),
            refused_at: None,
            publisher,
            notifier,
            service,
            _event: event,
        })
    }

    /// Publishes `result` on `entry`'s service, stamped with this daemon's instance (its
    /// options' client id cleared), and notifies it. Returns whether the send succeeded (a full buffer drops the result for
    /// that client and still counts as sent; see [`ClientCounters::results_dropped`]).
    pub fn publish(instance: u32, entry: &ClientEntry, mut result: ImpactResultV2) -> bool {
        result.daemon = instance;
        // The service says whose result it is; the options go back as the model read them.
        result.options.client = 0;
        let sent = match entry.publisher.send_copy(result) {
            Ok(_) => true,
            Err(e) => {
                tracing::error!(
                    source = %result.source,
                    sequence = result.sequence,
                    error = ?e,
                    "publishing a result to a client failed"
                );
                false
            }
        };
        if let Err(e) = entry.notifier.notify() {
            tracing::warn!(error = ?e, "notifying a client failed");
        }
        sent
    }

    /// Handles one control request from node `sender` and publishes its answer on the
    /// sender's own service (none for a goodbye, or when the sender has no service).
    pub fn control(&mut self, node: &Node<Ipc>, request: &ControlRequest, sender: u128) {
        self.counters.requests += 1;
        let instance = self.instance;
        let max_bodies = self.limits.max_bodies;
        let max_clients = self.limits.max_clients;
        let mut answer = ImpactResultV2 {
            source: SourceId::default(),
            sequence: 0,
            capture_time_ns: request.nonce,
            body_id: request.body_id,
            ..ImpactResultV2::default()
        };
        let kind = request.control_kind();
        let mut counted = ClientCounters::default();
        let mut goodbye = false;
        let outcome = match self.resolve(node, request.client, sender) {
            Resolved::Unroutable(why) => {
                self.counters.unroutable += 1;
                tracing::warn!(
                    client = %format!("{:08x}", request.client),
                    kind = request.kind,
                    reason = ?why,
                    "a control request has no client service to be answered on; ignored"
                );
                return;
            }
            Resolved::Foreign(own) => {
                tracing::warn!(
                    client = %format!("{:08x}", request.client),
                    kind = request.kind,
                    "a control request names another node's client id; refused"
                );
                refuse(
                    &mut answer,
                    StatusCode::ForeignClient,
                    0,
                    f64::from(request.client),
                );
                counted.requests_refused += 1;
                Some(own)
            }
            Resolved::Own(entry) => {
                if request.version != SCHEMA_VERSION_V2 {
                    refuse(
                        &mut answer,
                        StatusCode::InvalidRequest,
                        0,
                        f64::from(request.version),
                    );
                    counted.requests_refused += 1;
                } else if !entry.served() && kind != Some(ControlKind::Goodbye) {
                    refuse(
                        &mut answer,
                        StatusCode::TooManyClients,
                        0,
                        max_clients as f64,
                    );
                    counted.requests_refused += 1;
                } else {
                    let result = match kind {
                        Some(ControlKind::RegisterBody) => entry
                            .bodies
                            .register(request.body_id, request.body_parameters(), max_bodies)
                            .map(|()| {
                                counted.bodies_registered += 1;
                                StatusCode::BodyRegistered
                            }),
                        Some(ControlKind::RemoveBody) => {
                            entry.bodies.remove(request.body_id).map(|()| {
                                counted.bodies_removed += 1;
                                StatusCode::BodyRemoved
                            })
                        }
                        Some(ControlKind::Goodbye) => {
                            goodbye = true;
                            Ok(StatusCode::Ok)
                        }
                        None => Err(Refusal {
                            code: StatusCode::InvalidRequest,
                            index: 1,
                            value: f64::from(request.kind),
                        }),
                    };
                    match result {
                        Ok(code) => answer.status = code as u32,
                        Err(r) => {
                            refuse(&mut answer, r.code, r.index, r.value);
                            counted.requests_refused += 1;
                        }
                    }
                }
                if answer.status != StatusCode::BodyRegistered as u32
                    && answer.status != StatusCode::BodyRemoved as u32
                    && !goodbye
                {
                    tracing::info!(
                        client = %format!("{:08x}", request.client),
                        kind = request.kind,
                        body_id = request.body_id,
                        status = ?answer.status_code(),
                        error_index = answer.error_index,
                        error_value = answer.error_value,
                        "control request refused"
                    );
                } else if !goodbye {
                    tracing::debug!(
                        client = %format!("{:08x}", request.client),
                        body_id = request.body_id,
                        status = ?answer.status_code(),
                        bodies = entry.bodies.len() as u64,
                        "control request done"
                    );
                }
                Some(entry)
            }
        };
        if let Some(entry) = outcome
            && !goodbye
        {
            Self::publish(instance, entry, answer);
        }
        self.counters.bodies_registered += counted.bodies_registered;
        self.counters.bodies_removed += counted.bodies_removed;
        self.counters.requests_refused += counted.requests_refused;
        if goodbye && let Some(entry) = self.remove(request.client) {
            self.counters.left += 1;
            tracing::info!(
                client = %format!("{:08x}", request.client),
                bodies = entry.bodies.len() as u64,
                "client left"
            );
        }
    }

    /// On the cleanup tick (after the dead-node cleanup): forgets clients whose service has
    /// no subscriber left and refused clients older than `interval`, and allows failed
    /// bindings to be tried again.
    pub fn cleanup(&mut self, interval: Duration) {
        self.failed.clear();
        let mut gone = Vec::new();
        for (id, e) in &self.map {
            let expired = e.refused_at.is_some_and(|t| t.elapsed() >= interval);
            if expired || e.service.dynamic_config().number_of_subscribers() == 0 {
                gone.push((*id, expired));
            }
        }
        for (id, expired) in gone {
            if let Some(e) = self.remove(id)
                && !expired
            {
                self.counters.gone += 1;
                tracing::info!(
                    client = %format!("{id:08x}"),
                    bodies = e.bodies.len() as u64,
                    "client gone (its result service has no subscriber): forgotten with its bodies"
                );
            }
        }
        self.slow.clear_stalled();
        self.counters.results_dropped = self.slow.dropped();
    }

    /// The body table of every served client, by id (for tests and logs).
    pub fn bodies(&self) -> BTreeMap<u32, usize> {
        self.map
            .iter()
            .map(|(id, e)| (*id, e.bodies.len()))
            .collect()
    }
}

fn refuse(answer: &mut ImpactResultV2, code: StatusCode, index: u32, value: f64) {
    answer.status = code as u32;
    answer.error_index = index;
    answer.error_value = value;
}

/// A random, nonzero daemon instance.
pub fn new_instance() -> u32 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    (h.finish() as u32).max(1)
}
