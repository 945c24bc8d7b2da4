//! Opening the daemon's iceoryx2 services with the shared quality-of-service settings.
//!
//! iceoryx2 checks the settings when a port opens a service, and whichever side comes first
//! creates it, so client and daemon both `open_or_create` with exactly the settings of
//! [`ServiceLimits`]: the pub/sub limits as given, safe overflow off (a publisher waits for
//! room in a full buffer instead of overwriting the oldest sample) and no history; the paired
//! event service with one notifier per publisher and one listener per subscriber. The one
//! exception is the subscribers' borrowed samples: a service is created with
//! `subscriber_max_borrowed`, and one that exists with fewer is opened with what it has
//! ([`open_publish_subscribe`]), so that clients of earlier releases, which did not set it,
//! can still create the services before the daemon starts.
//!
//! This is the one place that turns [`ServiceLimits`] into iceoryx2 settings. A failure is an
//! [`OpenError`] whose [`kind`](OpenError::kind) a caller can match on, with iceoryx2's own
//! error as its [`source`](std::error::Error::source).

use std::fmt;

use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::{
    Builder as EventBuilder, EventCreateError, EventOpenError, EventOpenOrCreateError,
};
use iceoryx2::service::builder::publish_subscribe::{
    Builder as PublishSubscribeBuilder, PublishSubscribeCreateError, PublishSubscribeOpenError,
    PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::{event, publish_subscribe};
use iceoryx2::service::service_name::ServiceNameError;

use super::limits::ServiceLimits;

/// What went wrong when a service was opened, as a caller acts on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum OpenErrorKind {
    /// The name is not a valid iceoryx2 service name (the prefix is malformed).
    InvalidName,
    /// The service exists with other settings (another version of footstrike, or other
    /// limits): payload type, messaging pattern, limits or overflow behaviour differ.
    Incompatible,
    /// The service's files exist but its shared memory is not visible here: the creator runs
    /// with another `/dev/shm` (a container without `--ipc=host`), or died while creating.
    SharedMemoryUnavailable,
    /// This user may not open the service (iceoryx2 segments are owner-only).
    PermissionDenied,
    /// The service has reached its maximum number of nodes.
    TooManyNodes,
    /// The service is corrupted or being removed (a crashed process left it behind).
    Corrupted,
    /// [`create_publish_subscribe`], [`create_event`]: the service exists already (another
    /// process created it, perhaps to read what this one would receive).
    AlreadyExists,
    /// [`open_existing_publish_subscribe`], [`open_existing_event`]: no such service.
    DoesNotExist,
    /// Anything else iceoryx2 reports (interrupted, internal failure, ...).
    Other,
}

impl OpenErrorKind {
    fn describe(self) -> &'static str {
        match self {
            OpenErrorKind::InvalidName => "not a valid service name",
            OpenErrorKind::Incompatible => {
                "the service exists with other settings (every client and daemon on this prefix \
                 must be the same footstrike version with the same limits)"
            }
            OpenErrorKind::SharedMemoryUnavailable => {
                "the service exists under the iceoryx2 root path but its shared memory is not \
                 visible here: the daemon and this process must share /dev/shm (containers: \
                 --ipc=host, or --ipc=container:<daemon>)"
            }
            OpenErrorKind::PermissionDenied => {
                "permission denied (iceoryx2 segments are owner-only: only the daemon's user can \
                 talk to it)"
            }
            OpenErrorKind::TooManyNodes => "the service has its maximum number of nodes",
            OpenErrorKind::Corrupted => {
                "the service is corrupted or being removed (a crashed process left it behind)"
            }
            OpenErrorKind::AlreadyExists => "the service exists already",
            OpenErrorKind::DoesNotExist => "no such service",
            OpenErrorKind::Other => "iceoryx2 failure",
        }
    }
}

/// iceoryx2's error behind an [`OpenError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenErrorSource {
    /// From `ServiceName::new`.
    Name(ServiceNameError),
    /// From opening or creating a publish-subscribe service.
    PublishSubscribe(PublishSubscribeOpenOrCreateError),
    /// From opening or creating an event service.
    Event(EventOpenOrCreateError),
}

impl fmt::Display for OpenErrorSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OpenErrorSource::Name(e) => write!(f, "{e:?}"),
            OpenErrorSource::PublishSubscribe(e) => write!(f, "{e:?}"),
            OpenErrorSource::Event(e) => write!(f, "{e:?}"),
        }
    }
}

/// A service could not be opened or created.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OpenError {
    /// The service's name as given.
    pub service: String,
    /// What went wrong, to match on.
    pub kind: OpenErrorKind,
    /// iceoryx2's error.
    pub source: OpenErrorSource,
}

impl OpenError {
    /// What went wrong, to match on.
    pub fn kind(&self) -> OpenErrorKind {
        self.kind
    }
}

impl fmt::Display for OpenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "cannot open service \"{}\": {} ({})",
            self.service,
            self.kind.describe(),
            self.source
        )
    }
}

impl std::error::Error for OpenError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.source {
            OpenErrorSource::Name(e) => Some(e),
            OpenErrorSource::PublishSubscribe(e) => Some(e),
            OpenErrorSource::Event(e) => Some(e),
        }
    }
}

fn publish_subscribe_kind(e: &PublishSubscribeOpenOrCreateError) -> OpenErrorKind {
    use PublishSubscribeCreateError as C;
    use PublishSubscribeOpenError as O;
    match e {
        PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(o) => match o {
            O::IncompatibleTypes
            | O::IncompatibleMessagingPattern
            | O::IncompatibleAttributes
            | O::DoesNotSupportRequestedMinBufferSize
            | O::DoesNotSupportRequestedMinHistorySize
            | O::DoesNotSupportRequestedMinSubscriberBorrowedSamples
            | O::DoesNotSupportRequestedAmountOfPublishers
            | O::DoesNotSupportRequestedAmountOfSubscribers
            | O::DoesNotSupportRequestedAmountOfNodes
            | O::IncompatibleOverflowBehavior => OpenErrorKind::Incompatible,
            O::HangsInCreation => OpenErrorKind::SharedMemoryUnavailable,
            O::InsufficientPermissions => OpenErrorKind::PermissionDenied,
            O::ExceedsMaxNumberOfNodes => OpenErrorKind::TooManyNodes,
            O::ServiceInCorruptedState | O::IsMarkedForDestruction => OpenErrorKind::Corrupted,
            O::DoesNotExist => OpenErrorKind::DoesNotExist,
            _ => OpenErrorKind::Other,
        },
        PublishSubscribeOpenOrCreateError::PublishSubscribeCreateError(c) => match c {
            C::AlreadyExists | C::IsBeingCreatedByAnotherInstance => OpenErrorKind::AlreadyExists,
            C::HangsInCreation => OpenErrorKind::SharedMemoryUnavailable,
            C::InsufficientPermissions => OpenErrorKind::PermissionDenied,
            C::ServiceInCorruptedState => OpenErrorKind::Corrupted,
            _ => OpenErrorKind::Other,
        },
        _ => OpenErrorKind::Other,
    }
}

fn event_kind(e: &EventOpenOrCreateError) -> OpenErrorKind {
    use EventCreateError as C;
    use EventOpenError as O;
    match e {
        EventOpenOrCreateError::EventOpenError(o) => match o {
            O::IncompatibleMessagingPattern
            | O::IncompatibleAttributes
            | O::IncompatibleDeadline
            | O::IncompatibleNotifierCreatedEvent
            | O::IncompatibleNotifierDroppedEvent
            | O::IncompatibleNotifierDeadEvent
            | O::DoesNotSupportRequestedAmountOfNotifiers
            | O::DoesNotSupportRequestedAmountOfListeners
            | O::DoesNotSupportRequestedMaxEventId
            | O::DoesNotSupportRequestedAmountOfNodes => OpenErrorKind::Incompatible,
            O::HangsInCreation => OpenErrorKind::SharedMemoryUnavailable,
            O::InsufficientPermissions => OpenErrorKind::PermissionDenied,
            O::ExceedsMaxNumberOfNodes => OpenErrorKind::TooManyNodes,
            O::ServiceInCorruptedState => OpenErrorKind::Corrupted,
            O::DoesNotExist => OpenErrorKind::DoesNotExist,
            _ => OpenErrorKind::Other,
        },
        EventOpenOrCreateError::EventCreateError(c) => match c {
            C::AlreadyExists | C::IsBeingCreatedByAnotherInstance => OpenErrorKind::AlreadyExists,
            C::InsufficientPermissions => OpenErrorKind::PermissionDenied,
            C::ServiceInCorruptedState => OpenErrorKind::Corrupted,
            _ => OpenErrorKind::Other,
        },
        _ => OpenErrorKind::Other,
    }
}

/// The iceoryx2 service name `name`, or an [`OpenError`] of kind
/// [`InvalidName`](OpenErrorKind::InvalidName).
pub fn service_name(name: &str) -> Result<ServiceName, OpenError> {
    ServiceName::new(name).map_err(|e| OpenError {
        service: name.to_owned(),
        kind: OpenErrorKind::InvalidName,
        source: OpenErrorSource::Name(e),
    })
}

/// The publish-subscribe builder of `name` with `limits`: safe overflow off, history 0.
fn publish_subscribe_builder<T>(
    node: &Node<ipc::Service>,
    name: &str,
    limits: ServiceLimits,
) -> Result<PublishSubscribeBuilder<T, (), ipc::Service>, OpenError>
where
    T: std::fmt::Debug + ZeroCopySend + 'static,
{
    Ok(builder_without_borrows::<T>(node, name, limits)?
        .subscriber_max_borrowed_samples(limits.subscriber_max_borrowed))
}

/// [`publish_subscribe_builder`] without `subscriber_max_borrowed_samples`, which iceoryx2
/// then does not check on open (and sets to its default of 2 on create).
fn builder_without_borrows<T>(
    node: &Node<ipc::Service>,
    name: &str,
    limits: ServiceLimits,
) -> Result<PublishSubscribeBuilder<T, (), ipc::Service>, OpenError>
where
    T: std::fmt::Debug + ZeroCopySend + 'static,
{
    Ok(node
        .service_builder(&service_name(name)?)
        .publish_subscribe::<T>()
        .max_publishers(limits.max_publishers)
        .max_subscribers(limits.max_subscribers)
        .subscriber_max_buffer_size(limits.subscriber_buffer)
        .max_nodes(limits.max_nodes)
        .history_size(0)
        .enable_safe_overflow(false))
}

/// Whether `e` is iceoryx2's refusal of a service created with fewer borrowed samples than
/// asked for.
fn offers_fewer_borrows(e: &PublishSubscribeOpenOrCreateError) -> bool {
    matches!(
        e,
        PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::DoesNotSupportRequestedMinSubscriberBorrowedSamples
        )
    )
}

/// The event builder of `name`, paired with the pub/sub service of `limits`: one notifier per
/// publisher, one listener per subscriber.
fn event_builder(
    node: &Node<ipc::Service>,
    name: &str,
    limits: ServiceLimits,
) -> Result<EventBuilder<ipc::Service>, OpenError> {
    Ok(node
        .service_builder(&service_name(name)?)
        .event()
        .max_notifiers(limits.max_publishers)
        .max_listeners(limits.max_subscribers)
        .max_nodes(limits.max_nodes))
}

/// `e`, opening or creating the publish-subscribe service `name`, as an [`OpenError`].
fn publish_subscribe_error(name: &str, e: PublishSubscribeOpenOrCreateError) -> OpenError {
    OpenError {
        service: name.to_owned(),
        kind: publish_subscribe_kind(&e),
        source: OpenErrorSource::PublishSubscribe(e),
    }
}

/// `e`, opening or creating the event service `name`, as an [`OpenError`].
fn event_error(name: &str, e: EventOpenOrCreateError) -> OpenError {
    OpenError {
        service: name.to_owned(),
        kind: event_kind(&e),
        source: OpenErrorSource::Event(e),
    }
}

/// Opens (or creates) the publish-subscribe service `name` with `limits`: safe overflow off,
/// history 0. A service that exists with fewer borrowed samples than
/// `limits.subscriber_max_borrowed` (created by an earlier footstrike, whose clients did not
/// set them, or by iceoryx2's Python package) is opened as it is, with its own number; every
/// other setting must match.
pub fn open_publish_subscribe<T>(
    node: &Node<ipc::Service>,
    name: &str,
    limits: ServiceLimits,
) -> Result<publish_subscribe::PortFactory<ipc::Service, T, ()>, OpenError>
where
    T: std::fmt::Debug + ZeroCopySend + 'static,
{
    match publish_subscribe_builder::<T>(node, name, limits)?.open_or_create() {
        Err(e) if offers_fewer_borrows(&e) => builder_without_borrows::<T>(node, name, limits)?
            .open()
            .map_err(|e| {
                let e = PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(e);
                publish_subscribe_error(name, e)
            }),
        other => other.map_err(|e| publish_subscribe_error(name, e)),
    }
}

/// Opens (or creates) the event service `name` paired with the pub/sub service of `limits`:
/// one notifier per publisher, one listener per subscriber.
pub fn open_event(
    node: &Node<ipc::Service>,
    name: &str,
    limits: ServiceLimits,
) -> Result<event::PortFactory<ipc::Service>, OpenError> {
    event_builder(node, name, limits)?
        .open_or_create()
        .map_err(|e| event_error(name, e))
}

/// Creates the publish-subscribe service `name` with `limits` (as [`open_publish_subscribe`]),
/// failing with [`OpenErrorKind::AlreadyExists`] when it exists: for a service whose creator
/// must be the only one to have chosen its settings (a client's own result service).
pub fn create_publish_subscribe<T>(
    node: &Node<ipc::Service>,
    name: &str,
    limits: ServiceLimits,
) -> Result<publish_subscribe::PortFactory<ipc::Service, T, ()>, OpenError>
where
    T: std::fmt::Debug + ZeroCopySend + 'static,
{
    publish_subscribe_builder::<T>(node, name, limits)?
        .create()
        .map_err(|e| {
            let e = PublishSubscribeOpenOrCreateError::PublishSubscribeCreateError(e);
            publish_subscribe_error(name, e)
        })
}

/// Opens the existing publish-subscribe service `name`, which must offer `limits`; fails with
/// [`OpenErrorKind::DoesNotExist`] rather than create it.
pub fn open_existing_publish_subscribe<T>(
    node: &Node<ipc::Service>,
    name: &str,
    limits: ServiceLimits,
) -> Result<publish_subscribe::PortFactory<ipc::Service, T, ()>, OpenError>
where
    T: std::fmt::Debug + ZeroCopySend + 'static,
{
    publish_subscribe_builder::<T>(node, name, limits)?
        .open()
        .map_err(|e| {
            let e = PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(e);
            publish_subscribe_error(name, e)
        })
}

/// Creates the event service `name` paired with the pub/sub service of `limits` (as
/// [`open_event`]); [`OpenErrorKind::AlreadyExists`] when it exists.
pub fn create_event(
    node: &Node<ipc::Service>,
    name: &str,
    limits: ServiceLimits,
) -> Result<event::PortFactory<ipc::Service>, OpenError> {
    event_builder(node, name, limits)?
        .create()
        .map_err(|e| event_error(name, EventOpenOrCreateError::EventCreateError(e)))
}

/// Opens the existing event service `name` paired with the pub/sub service of `limits`;
/// [`OpenErrorKind::DoesNotExist`] rather than create it.
pub fn open_existing_event(
    node: &Node<ipc::Service>,
    name: &str,
    limits: ServiceLimits,
) -> Result<event::PortFactory<ipc::Service>, OpenError> {
    event_builder(node, name, limits)?
        .open()
        .map_err(|e| event_error(name, EventOpenOrCreateError::EventOpenError(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_of_the_common_misdeployments() {
        let shm = PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::HangsInCreation,
        );
        assert_eq!(
            publish_subscribe_kind(&shm),
            OpenErrorKind::SharedMemoryUnavailable
        );
        let types = PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::IncompatibleTypes,
        );
        assert_eq!(publish_subscribe_kind(&types), OpenErrorKind::Incompatible);
        let perm = EventOpenOrCreateError::EventOpenError(EventOpenError::InsufficientPermissions);
        assert_eq!(event_kind(&perm), OpenErrorKind::PermissionDenied);

        let e = OpenError {
            service: "lab/touchdown".into(),
            kind: OpenErrorKind::SharedMemoryUnavailable,
            source: OpenErrorSource::PublishSubscribe(shm),
        };
        let text = e.to_string();
        assert!(
            text.starts_with("cannot open service \"lab/touchdown\": "),
            "{text}"
        );
        assert!(text.contains("must share /dev/shm"), "{text}");
        assert!(
            text.ends_with("(PublishSubscribeOpenError(HangsInCreation))"),
            "{text}"
        );
        assert!(std::error::Error::source(&e).is_some());
    }

    fn test_node() -> Node<ipc::Service> {
        NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .expect("a node")
    }

    /// A service name no other test or run uses.
    fn unique(what: &str) -> String {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        format!("footstrike-msgs-test/{}/{nanos}/{what}", std::process::id())
    }

    fn borrowed(s: &publish_subscribe::PortFactory<ipc::Service, u64, ()>) -> usize {
        use iceoryx2::service::port_factory::PortFactory;
        s.static_config().subscriber_max_borrowed_samples()
    }

    #[test]
    fn a_service_is_created_with_its_borrowed_samples() {
        let (a, b) = (test_node(), test_node());
        let name = unique("borrow-created");
        let created = open_publish_subscribe::<u64>(&a, &name, ServiceLimits::TOUCHDOWN).unwrap();
        assert_eq!(
            borrowed(&created),
            ServiceLimits::TOUCHDOWN.subscriber_max_borrowed
        );
        assert_eq!(ServiceLimits::TOUCHDOWN.subscriber_max_borrowed, 8);
        let opened = open_publish_subscribe::<u64>(&b, &name, ServiceLimits::TOUCHDOWN).unwrap();
        assert_eq!(borrowed(&opened), 8);
    }

    #[test]
    fn a_service_created_with_fewer_borrowed_samples_is_opened_with_what_it_has() {
        let (a, b) = (test_node(), test_node());
        let name = unique("borrow-fewer");
        // As a client of an earlier release creates it: the same limits, the borrowed samples
        // not set (iceoryx2's default).
        let earlier = builder_without_borrows::<u64>(&a, &name, ServiceLimits::TOUCHDOWN)
            .unwrap()
            .create()
            .unwrap();
        assert_eq!(borrowed(&earlier), 2);
        // Asked for directly, iceoryx2 refuses it...
        let refused = publish_subscribe_builder::<u64>(&b, &name, ServiceLimits::TOUCHDOWN)
            .unwrap()
            .open_or_create()
            .unwrap_err();
        assert!(offers_fewer_borrows(&refused), "{refused:?}");
        // ...and open_publish_subscribe takes it as it is.
        let opened = open_publish_subscribe::<u64>(&b, &name, ServiceLimits::TOUCHDOWN)
            .expect("opened with the borrowed samples it has");
        assert_eq!(borrowed(&opened), 2);
        // Every other setting still has to match.
        let other = ServiceLimits {
            subscriber_buffer: 2 * ServiceLimits::TOUCHDOWN.subscriber_buffer,
            ..ServiceLimits::TOUCHDOWN
        };
        let e = open_publish_subscribe::<u64>(&b, &name, other).unwrap_err();
        assert_eq!(e.kind(), OpenErrorKind::Incompatible);
    }

    #[test]
    fn a_malformed_name_is_an_invalid_name() {
        let e = service_name("").unwrap_err();
        assert_eq!(e.kind(), OpenErrorKind::InvalidName);
    }
}
