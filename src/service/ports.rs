//! The daemon's iceoryx2 services and ports, with their quality-of-service settings.
//!
//! Two publish-subscribe services per wire version, each paired with an event service of the
//! same name:
//!
//! | service | payload | publishers | subscribers | notifiers / listeners |
//! |---|---|---|---|---|
//! | `<prefix>/touchdown` | [`TouchdownState`] | pipelines | the daemon | pipelines / the daemon |
//! | `<prefix>/impact` | [`ImpactResult`] | the daemon | clients | the daemon / clients |
//! | `<prefix>/v2/touchdown` | [`TouchdownStateV2`] | pipelines | the daemon | pipelines / the daemon |
//! | `<prefix>/v2/impact` | [`ImpactResultV2`] | the daemon | clients | the daemon / clients |
//!
//! | `<prefix>/v2/impact/<client>` | [`ImpactResultV2`] | the daemon | that client | the daemon / that client |
//! | `<prefix>/v2/control` | [`ControlRequest`] | version-2 clients | the daemon | clients / the daemon |
//!
//! The ports of one version are a [`Lane`]; [`DaemonPorts`] holds both lanes and the control
//! ports. Both versions' touchdown services take the touchdown limits, both shared result
//! services the result limits, the control service [`ServiceLimits::CONTROL`]. A client's own
//! result service is opened when the client binds ([`super::clients`]).
//!
//! **Who creates the services.** Both sides open them through
//! [`footstrike_msgs::service::open`] with the same settings, taken from [`ServiceLimits`]: whoever comes first creates, the other opens. So a client
//! may start before the daemon, and a restarted daemon reopens the services its clients kept
//! alive. iceoryx2 checks on open that the existing service offers at least what is asked,
//! and that the overflow behaviour is the same; a daemon configured with larger limits than
//! a service already created by a client fails with an error saying which setting.
//!
//! **QoS.** Publish-subscribe: `max_publishers`, `max_subscribers`, `max_nodes` and
//! `subscriber_max_buffer_size` from [`ServiceLimits`], history 0, safe overflow **off** (a
//! full subscriber buffer is never overwritten). Event: `max_notifiers` = `max_publishers`,
//! `max_listeners` = `max_subscribers`, `max_nodes` as above. Nothing else is set, so nothing
//! else is checked on open.
//!
//! **Overflow.** Touchdown publishers should use `RetryUntilDelivered`: when the daemon's
//! buffer is full they block until it has room (backpressure, not loss). The daemon publishes
//! results with `RetryUntilDelivered` too, but through a [`SlowSubscribers`] handler (one for
//! both result publishers): a
//! subscriber whose buffer stays full for longer than the slow-subscriber timeout loses that
//! result (counted in [`SlowSubscribers::dropped`], logged) and is marked stalled, so further
//! results to it are dropped without waiting until the next housekeeping tick. One stuck
//! subscriber thus cannot stall every pipeline behind it, and a dropped result shows up to
//! that subscriber as a gap in the sequence numbers of its source.

use std::collections::HashSet;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use footstrike_msgs::service::{OpenError, ServiceLimits, open_event, open_publish_subscribe};
use footstrike_msgs::{ControlRequest, ServiceNames, V1, V2, Wire};
#[cfg(doc)]
use footstrike_msgs::{ImpactResult, ImpactResultV2, TouchdownState, TouchdownStateV2};
use iceoryx2::node::{Node, NodeCreationFailure};
use iceoryx2::port::listener::{Listener, ListenerCreateError};
use iceoryx2::port::notifier::{Notifier, NotifierCreateError};
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::{BackpressureStrategy, PortFactory, SemanticStringError, ipc};
use iceoryx2::service::port_factory::{event, publish_subscribe};
use iceoryx2::waitset::{WaitSetAttachmentError, WaitSetCreateError, WaitSetRunError};

/// The iceoryx2 service variant of the daemon: inter-process, shared memory.
pub type Ipc = ipc::Service;

/// Why the daemon could not set up or use one of its iceoryx2 resources. Each variant keeps
/// iceoryx2's error.
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    /// Another daemon already publishes results on this prefix: two daemons would answer
    /// every touchdown twice.
    #[error(
        "cannot serve \"{service}\": {publishers} result publisher(s) already on this service: \
         another daemon is serving this prefix (choose another --prefix, or stop it)"
    )]
    AlreadyServed {
        /// The result service.
        service: String,
        /// Result publishers found on it.
        publishers: usize,
    },
    /// A service could not be opened (incompatible, no shared memory, permission, ...).
    #[error(transparent)]
    Open(#[from] OpenError),
    /// The node name is not valid.
    #[error("invalid node name: {0:?}")]
    NodeName(SemanticStringError),
    /// The iceoryx2 node could not be created.
    #[error("cannot create the iceoryx2 node: {0:?}")]
    Node(NodeCreationFailure),
    /// The result publisher could not be created.
    #[error("cannot publish on \"{service}\": {source:?}")]
    Publisher {
        /// The result service.
        service: String,
        /// iceoryx2's error.
        source: PublisherCreateError,
    },
    /// The result notifier could not be created.
    #[error("cannot notify on \"{service}\": {source:?}")]
    Notifier {
        /// The result service.
        service: String,
        /// iceoryx2's error.
        source: NotifierCreateError,
    },
    /// The touchdown listener could not be created.
    #[error("cannot listen on \"{service}\": {source:?}")]
    Listener {
        /// The touchdown service.
        service: String,
        /// iceoryx2's error.
        source: ListenerCreateError,
    },
    /// The touchdown subscriber could not be created.
    #[error("cannot subscribe to \"{service}\": {source:?}")]
    Subscriber {
        /// The touchdown service.
        service: String,
        /// iceoryx2's error.
        source: SubscriberCreateError,
    },
    /// The WaitSet could not be created.
    #[error("cannot create the WaitSet: {0:?}")]
    WaitSet(WaitSetCreateError),
    /// The touchdown listener or the housekeeping interval could not be attached.
    #[error("cannot attach the {what} to the WaitSet: {source:?}")]
    Attach {
        /// What was attached.
        what: &'static str,
        /// iceoryx2's error.
        source: WaitSetAttachmentError,
    },
    /// Waiting on the WaitSet failed.
    #[error("the WaitSet failed: {0:?}")]
    Wait(WaitSetRunError),
    /// The daemon thread could not be started.
    #[error("cannot start the daemon thread: {0}")]
    Thread(std::io::Error),
}

/// Drops results for subscribers whose buffer stays full, and counts the drops.
///
/// Installed as the backpressure handler of the daemon's result publisher. For each
/// delivery to a full subscriber: retry (iceoryx2 waits adaptively: spin, yield, sleep)
/// until `timeout` has passed, then drop the result for that subscriber and mark it
/// stalled; a stalled subscriber that is still full loses further results at once.
/// [`SlowSubscribers::clear_stalled`] (each housekeeping tick) gives it a fresh timeout.
#[derive(Debug)]
pub struct SlowSubscribers {
    timeout: Duration,
    dropped: AtomicU64,
    stalled: Mutex<HashSet<u128>>,
}

impl SlowSubscribers {
    /// A handler state with the given timeout.
    pub fn new(timeout: Duration) -> Arc<Self> {
        Arc::new(SlowSubscribers {
            timeout,
            dropped: AtomicU64::new(0),
            stalled: Mutex::new(HashSet::new()),
        })
    }

    /// Results dropped so far (one per result and subscriber).
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Forgets which subscribers were stalled.
    pub fn clear_stalled(&self) {
        self.stalled
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clear();
    }

    /// The decision for one attempt to deliver to a full subscriber.
    pub fn on_full_buffer(&self, info: &BackpressureInfo) -> BackpressureAction {
        let mut stalled = self.stalled.lock().unwrap_or_else(|p| p.into_inner());
        let known_stalled = stalled.contains(&info.receiver_port_id);
        if !known_stalled && info.elapsed_time < self.timeout {
            return BackpressureAction::Retry;
        }
        if !known_stalled {
            stalled.insert(info.receiver_port_id);
            tracing::warn!(
                subscriber = format!("{:032x}", info.receiver_port_id),
                timeout_ms = self.timeout.as_millis() as u64,
                "a result subscriber's buffer stayed full: dropping results for it until it reads \
                 again (counted in the stats as dropped)"
            );
        }
        self.dropped.fetch_add(1, Ordering::Relaxed);
        BackpressureAction::DiscardData
    }
}

/// The services and ports of one wire version `W`. Dropping it removes its ports.
pub struct Lane<W: Wire> {
    /// Touchdowns in.
    pub touchdown_subscriber: Subscriber<Ipc, W::Touchdown, ()>,
    /// Wake-ups for touchdowns.
    pub touchdown_listener: Listener<Ipc>,
    /// Results out.
    pub impact_publisher: Publisher<Ipc, W::Result, ()>,
    /// Wake-ups for results.
    pub impact_notifier: Notifier<Ipc>,
    /// Kept so the services stay open as long as the ports.
    pub touchdown_service: publish_subscribe::PortFactory<Ipc, W::Touchdown, ()>,
    /// See `touchdown_service`.
    pub impact_service: publish_subscribe::PortFactory<Ipc, W::Result, ()>,
}

/// All services and ports of one daemon: a [`Lane`] per wire version. Dropping it removes the
/// daemon's ports.
pub struct DaemonPorts {
    /// Version 1: `<prefix>/touchdown`, `<prefix>/impact`.
    pub v1: Lane<V1>,
    /// Version 2: `<prefix>/v2/touchdown`, `<prefix>/v2/impact`.
    pub v2: Lane<V2>,
    /// Control requests in (`<prefix>/v2/control`).
    pub control_subscriber: Subscriber<Ipc, ControlRequest, ()>,
    /// Wake-ups for control requests.
    pub control_listener: Listener<Ipc>,
    /// Kept so the service stays open as long as the ports.
    pub control_service: publish_subscribe::PortFactory<Ipc, ControlRequest, ()>,
    /// See `control_service`.
    pub control_event: event::PortFactory<Ipc>,
    /// The drop policy of both result publishers.
    pub slow_subscribers: Arc<SlowSubscribers>,
}

impl DaemonPorts {
    /// Opens (or creates) the ten services under `names` and creates the daemon's ports,
    /// for each version: result publisher and notifier first, then the touchdown listener and
    /// last the touchdown subscriber, so that nothing arrives before it can be answered.
    ///
    /// Fails when another daemon already publishes results on this prefix, on either version
    /// (two daemons would answer every touchdown twice).
    pub fn open(
        node: &Node<Ipc>,
        names: &ServiceNames,
        touchdown: &ServiceLimits,
        impact: &ServiceLimits,
        slow_subscriber_timeout: Duration,
    ) -> Result<Self, PortError> {
        let v1 = Services::<V1>::open(node, names, touchdown, impact)?;
        let v2 = Services::<V2>::open(node, names, touchdown, impact)?;
        v1.refuse_if_served(names)?;
        v2.refuse_if_served(names)?;
        let control = ServiceLimits::CONTROL;
        let control_service =
            open_publish_subscribe::<ControlRequest>(node, &names.control, control)?;
        let control_event = open_event(node, &names.control, control)?;
        let slow_subscribers = SlowSubscribers::new(slow_subscriber_timeout);
        let v1 = v1.ports(names, touchdown, &slow_subscribers)?;
        let v2 = v2.ports(names, touchdown, &slow_subscribers)?;
        // Last: a control request is taken only once everything it may need exists.
        let control_listener = control_event
            .listener_builder()
            .create()
            .map_err(|source| PortError::Listener {
                service: names.control.clone(),
                source,
            })?;
        let control_subscriber = control_service
            .subscriber_builder()
            .buffer_size(control.subscriber_buffer)
            .create()
            .map_err(|source| PortError::Subscriber {
                service: names.control.clone(),
                source,
            })?;
        Ok(DaemonPorts {
            v1,
            v2,
            control_subscriber,
            control_listener,
            control_service,
            control_event,
            slow_subscribers,
        })
    }
}

/// The four services of one version, opened, before any port exists.
struct Services<W: Wire> {
    touchdown: publish_subscribe::PortFactory<Ipc, W::Touchdown, ()>,
    touchdown_event: event::PortFactory<Ipc>,
    impact: publish_subscribe::PortFactory<Ipc, W::Result, ()>,
    impact_event: event::PortFactory<Ipc>,
}

impl<W: Wire> Services<W> {
    fn open(
        node: &Node<Ipc>,
        names: &ServiceNames,
        touchdown: &ServiceLimits,
        impact: &ServiceLimits,
    ) -> Result<Self, PortError> {
        let (td, im) = (W::touchdown_service(names), W::impact_service(names));
        Ok(Services {
            touchdown: open_publish_subscribe::<W::Touchdown>(node, td, *touchdown)?,
            touchdown_event: open_event(node, td, *touchdown)?,
            impact: open_publish_subscribe::<W::Result>(node, im, *impact)?,
            impact_event: open_event(node, im, *impact)?,
        })
    }

    /// [`PortError::AlreadyServed`] when the result service has a publisher already.
    fn refuse_if_served(&self, names: &ServiceNames) -> Result<(), PortError> {
        let others = self.impact.dynamic_config().number_of_publishers();
        if others > 0 {
            return Err(PortError::AlreadyServed {
                service: W::impact_service(names).to_owned(),
                publishers: others,
            });
        }
        Ok(())
    }

    fn ports(
        self,
        names: &ServiceNames,
        touchdown: &ServiceLimits,
        slow_subscribers: &Arc<SlowSubscribers>,
    ) -> Result<Lane<W>, PortError> {
        let (td, im) = (W::touchdown_service(names), W::impact_service(names));
        let handler_state = slow_subscribers.clone();
        let impact_publisher = self
            .impact
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(move |info: &BackpressureInfo| {
                handler_state.on_full_buffer(info)
            })
            .create()
            .map_err(|source| PortError::Publisher {
                service: im.to_owned(),
                source,
            })?;
        let impact_notifier = self
            .impact_event
            .notifier_builder()
            .create()
            .map_err(|source| PortError::Notifier {
                service: im.to_owned(),
                source,
            })?;
        let touchdown_listener =
            self.touchdown_event
                .listener_builder()
                .create()
                .map_err(|source| PortError::Listener {
                    service: td.to_owned(),
                    source,
                })?;
        let touchdown_subscriber = self
            .touchdown
            .subscriber_builder()
            .buffer_size(touchdown.subscriber_buffer)
            .create()
            .map_err(|source| PortError::Subscriber {
                service: td.to_owned(),
                source,
            })?;
        Ok(Lane {
            touchdown_subscriber,
            touchdown_listener,
            impact_publisher,
            impact_notifier,
            touchdown_service: self.touchdown,
            impact_service: self.impact,
        })
    }
}
