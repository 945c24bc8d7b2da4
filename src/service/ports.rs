//! The daemon's iceoryx2 services and ports, with their quality-of-service settings.
//!
//! Two publish-subscribe services, each paired with an event service of the same name:
//!
//! | service | payload | publishers | subscribers | notifiers / listeners |
//! |---|---|---|---|---|
//! | `<prefix>/touchdown` | [`TouchdownState`] | pipelines | the daemon | pipelines / the daemon |
//! | `<prefix>/impact` | [`ImpactResult`] | the daemon | clients | the daemon / clients |
//!
//! **Who creates the services.** Both sides call `open_or_create` with the same settings,
//! taken from [`ServiceLimits`]: whoever comes first creates, the other opens. So a client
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
//! results with `RetryUntilDelivered` too, but through a [`SlowSubscribers`] handler: a
//! subscriber whose buffer stays full for longer than the slow-subscriber timeout loses that
//! result (counted in [`SlowSubscribers::dropped`], logged) and is marked stalled, so further
//! results to it are dropped without waiting until the next housekeeping tick. One stuck
//! subscriber thus cannot stall every pipeline behind it, and a dropped result shows up to
//! that subscriber as a gap in the sequence numbers of its source.

use std::collections::HashSet;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use footstrike_client::services;
use footstrike_msgs::service::ServiceLimits;
use footstrike_msgs::{ImpactResult, ServiceNames, TouchdownState};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::{BackpressureStrategy, PortFactory, ipc};
use iceoryx2::service::port_factory::{event, publish_subscribe};

/// The iceoryx2 service variant of the daemon: inter-process, shared memory.
pub type Ipc = ipc::Service;

/// An iceoryx2 call of the daemon failed.
#[derive(Debug, thiserror::Error)]
#[error("{what}: {detail}")]
pub struct PortError {
    /// What the daemon tried (names the service).
    pub what: String,
    /// iceoryx2's error, with a hint where one helps.
    pub detail: String,
}

impl PortError {
    pub(crate) fn new(what: impl Into<String>, detail: impl std::fmt::Debug) -> Self {
        PortError {
            what: what.into(),
            detail: format!("{detail:?}"),
        }
    }
}

const QOS_HINT: &str = "(the service exists with other settings: every client and daemon on \
                        this prefix must use the same limits)";

/// Opens or creates the publish-subscribe service `name` with `limits` (safe overflow off,
/// history 0), through the settings shared with every client
/// ([`footstrike_client::services`]).
pub fn open_pubsub<T>(
    node: &Node<Ipc>,
    name: &str,
    limits: &ServiceLimits,
) -> Result<publish_subscribe::PortFactory<Ipc, T, ()>, PortError>
where
    T: std::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static,
{
    let what = || format!("cannot open publish-subscribe service \"{name}\"");
    let service = services::service_name(name, name).map_err(|e| PortError::new(what(), e))?;
    services::open_publish_subscribe::<T>(node, &service, *limits)
        .map_err(|e| PortError::new(what(), format!("{e} {QOS_HINT}")))
}

/// Opens or creates the event service `name` paired with a publish-subscribe service of
/// `limits`: one notifier per publisher, one listener per subscriber
/// ([`footstrike_client::services`]).
pub fn open_event(
    node: &Node<Ipc>,
    name: &str,
    limits: &ServiceLimits,
) -> Result<event::PortFactory<Ipc>, PortError> {
    let what = || format!("cannot open event service \"{name}\"");
    let service = services::service_name(name, name).map_err(|e| PortError::new(what(), e))?;
    services::open_event(node, &service, *limits)
        .map_err(|e| PortError::new(what(), format!("{e} {QOS_HINT}")))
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

/// All services and ports of one daemon. Dropping it removes the daemon's ports.
pub struct DaemonPorts {
    /// Touchdowns in.
    pub touchdown_subscriber: Subscriber<Ipc, TouchdownState, ()>,
    /// Wake-ups for touchdowns.
    pub touchdown_listener: Listener<Ipc>,
    /// Results out.
    pub impact_publisher: Publisher<Ipc, ImpactResult, ()>,
    /// Wake-ups for results.
    pub impact_notifier: Notifier<Ipc>,
    /// The drop policy of `impact_publisher`.
    pub slow_subscribers: Arc<SlowSubscribers>,
    /// Kept so the services stay open as long as the ports.
    pub touchdown_service: publish_subscribe::PortFactory<Ipc, TouchdownState, ()>,
    /// See `touchdown_service`.
    pub impact_service: publish_subscribe::PortFactory<Ipc, ImpactResult, ()>,
}

impl DaemonPorts {
    /// Opens (or creates) the four services under `names` and creates the daemon's ports:
    /// result publisher and notifier first, then the touchdown listener and last the
    /// touchdown subscriber, so that nothing arrives before it can be answered.
    ///
    /// Fails when another daemon already publishes results on this prefix (two daemons would
    /// answer every touchdown twice).
    pub fn open(
        node: &Node<Ipc>,
        names: &ServiceNames,
        touchdown: &ServiceLimits,
        impact: &ServiceLimits,
        slow_subscriber_timeout: Duration,
    ) -> Result<Self, PortError> {
        let touchdown_service = open_pubsub::<TouchdownState>(node, &names.touchdown, touchdown)?;
        let touchdown_event = open_event(node, &names.touchdown, touchdown)?;
        let impact_service = open_pubsub::<ImpactResult>(node, &names.impact, impact)?;
        let impact_event = open_event(node, &names.impact, impact)?;

        let others = impact_service.dynamic_config().number_of_publishers();
        if others > 0 {
            return Err(PortError {
                what: format!("cannot serve \"{}\"", names.impact),
                detail: format!(
                    "{others} result publisher(s) already on this service: another daemon is \
                     serving this prefix (choose another --prefix, or stop it)"
                ),
            });
        }

        let slow_subscribers = SlowSubscribers::new(slow_subscriber_timeout);
        let handler_state = slow_subscribers.clone();
        let impact_publisher = impact_service
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(move |info: &BackpressureInfo| {
                handler_state.on_full_buffer(info)
            })
            .create()
            .map_err(|e| PortError::new(format!("cannot publish on \"{}\"", names.impact), e))?;
        let impact_notifier = impact_event
            .notifier_builder()
            .create()
            .map_err(|e| PortError::new(format!("cannot notify on \"{}\"", names.impact), e))?;
        let touchdown_listener = touchdown_event
            .listener_builder()
            .create()
            .map_err(|e| PortError::new(format!("cannot listen on \"{}\"", names.touchdown), e))?;
        let touchdown_subscriber = touchdown_service
            .subscriber_builder()
            .buffer_size(touchdown.subscriber_buffer)
            .create()
            .map_err(|e| {
                PortError::new(format!("cannot subscribe to \"{}\"", names.touchdown), e)
            })?;
        Ok(DaemonPorts {
            touchdown_subscriber,
            touchdown_listener,
            impact_publisher,
            impact_notifier,
            slow_subscribers,
            touchdown_service,
            impact_service,
        })
    }
}
