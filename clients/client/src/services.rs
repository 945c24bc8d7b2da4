//! Opening the daemon's four iceoryx2 services with the shared quality-of-service settings.
//!
//! iceoryx2 checks the settings when a port opens a service, and whichever side comes first
//! creates it, so client and daemon both `open_or_create` with exactly the settings of
//! [`ServiceLimits`]: the pub/sub limits as given, safe overflow off (a publisher waits for
//! room in a full buffer instead of overwriting the oldest sample) and no history; the paired
//! event service with one notifier per publisher and one listener per subscriber.
//!
//! This is the one place that turns [`ServiceLimits`] into iceoryx2 settings: the daemon
//! (`footstrike serve`) opens its services through these functions too.

use footstrike_msgs::service::ServiceLimits;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::error::ClientError;

/// The service name for `name`, or [`ClientError::InvalidPrefix`].
pub fn service_name(name: &str, prefix: &str) -> Result<ServiceName, ClientError> {
    ServiceName::new(name).map_err(|e| ClientError::InvalidPrefix {
        prefix: prefix.to_owned(),
        reason: format!("{name:?}: {e:?}"),
    })
}

/// Opens (or creates) the pub/sub service `name` with `limits`.
pub fn open_publish_subscribe<T>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    limits: ServiceLimits,
) -> Result<publish_subscribe::PortFactory<ipc::Service, T, ()>, ClientError>
where
    T: std::fmt::Debug + ZeroCopySend + 'static,
{
    node.service_builder(name)
        .publish_subscribe::<T>()
        .max_publishers(limits.max_publishers)
        .max_subscribers(limits.max_subscribers)
        .subscriber_max_buffer_size(limits.subscriber_buffer)
        .max_nodes(limits.max_nodes)
        .history_size(0)
        .enable_safe_overflow(false)
        .open_or_create()
        .map_err(|e| ClientError::ipc("opening a publish-subscribe service", e))
}

/// Opens (or creates) the event service paired with the pub/sub service of `limits`.
pub fn open_event(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    limits: ServiceLimits,
) -> Result<event::PortFactory<ipc::Service>, ClientError> {
    node.service_builder(name)
        .event()
        .max_notifiers(limits.max_publishers)
        .max_listeners(limits.max_subscribers)
        .max_nodes(limits.max_nodes)
        .open_or_create()
        .map_err(|e| ClientError::ipc("opening an event service", e))
}
