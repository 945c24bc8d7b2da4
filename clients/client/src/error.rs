//! [`ClientError`]: everything a [`Client`](crate::Client) call can fail with.

use std::fmt;
use std::time::Duration;

use footstrike_msgs::service::OpenError;
use footstrike_msgs::service::config::ConfigError;
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::listener::{ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::{NotifierCreateError, NotifierNotifyError};
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::port::{LoanError, ReceiveError, SendError};
use iceoryx2::prelude::SemanticStringError;

use crate::pending::Ticket;

/// Why a [`Client`](crate::Client) call failed. Rejected *inputs* are not errors: the daemon
/// answers them with an [`ImpactResult`](footstrike_msgs::ImpactResult) whose status says why.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ClientError {
    /// The prefix does not give valid iceoryx2 service names.
    InvalidPrefix {
        /// The prefix as given.
        prefix: String,
        /// What iceoryx2 objected to.
        source: OpenError,
    },
    /// No daemon answered the readiness probe within `timeout`: nothing serves `prefix`.
    NotReachable {
        /// The service prefix.
        prefix: String,
        /// How long the client waited.
        timeout: Duration,
    },
    /// [`Client::submit`](crate::Client::submit) before the readiness handshake succeeded:
    /// the touchdown could have been lost silently, so it was not sent.
    NotReady,
    /// The touchdown reached no subscriber: the daemon has gone (or its buffer stayed full for
    /// the stall timeout and its process was found dead and removed). It was not sent
    /// (nothing is in flight for it). The client keeps its ports; each further submit re-runs the
    /// readiness probe without blocking and fails with `Disconnected` until a daemon (e.g. a
    /// restarted one) has answered it, then sends again. Or call
    /// [`Client::wait_ready`](crate::Client::wait_ready) to wait for a daemon.
    Disconnected,
    /// The daemon's touchdown buffer stayed full for the stall timeout
    /// ([`ClientBuilder::stall_timeout`](crate::ClientBuilder::stall_timeout)): the daemon is
    /// frozen, or overwhelmed for that long. The touchdown was not sent.
    Stalled {
        /// The stall timeout.
        timeout: Duration,
    },
    /// No result arrived within the timeout.
    Timeout {
        /// How long the client waited.
        timeout: Duration,
    },
    /// The daemon answered a later touchdown of the same source first: this one's result
    /// was lost.
    Lost(Ticket),
    /// Already [`max_in_flight`](crate::ClientBuilder::max_in_flight) touchdowns await their
    /// results; receive some before submitting more.
    InFlightLimit {
        /// The limit.
        limit: usize,
    },
    /// The `(source, sequence)` of this touchdown is already awaiting a result.
    SequenceInFlight(Ticket),
    /// `body_id` is [`PING_BODY_ID`](footstrike_msgs::PING_BODY_ID), reserved for the
    /// readiness probe.
    ReservedBodyId,
    /// A service could not be opened: its [`kind`](OpenError::kind) says why (incompatible
    /// service, shared memory not visible, permission denied, ...).
    Open(OpenError),
    /// iceoryx2's configuration file exists but cannot be used.
    Config(ConfigError),
    /// The client's iceoryx2 node could not be created.
    Node(NodeError),
    /// An iceoryx2 port call failed (creating a port, loaning, sending, receiving, waiting).
    Port(PortError),
    /// The daemon answered the readiness probe but does not serve this client: it serves its
    /// maximum of clients (`[clients] max_clients`).
    NotServed {
        /// The daemon's maximum.
        max_clients: u64,
    },
    /// After a daemon restart the client could not register its bodies again (see
    /// [`BodyError`]); the touchdown was not sent. The next submit tries again.
    Resync(Box<BodyError>),
}

/// Why [`Client::register_body`](crate::Client::register_body) or
/// [`Client::remove_body`](crate::Client::remove_body) failed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum BodyError {
    /// The daemon refused the request: `code` is `InvalidBody` (a parameter is not physical:
    /// `index` in Table 1's order, its `value`), `TooManyBodies` (`value` the maximum),
    /// `InvalidBodyId`, `TooManyClients` or `InvalidRequest`; `message` words it.
    Refused {
        /// The status of the daemon's answer.
        code: footstrike_msgs::StatusCode,
        /// Its `error_index`.
        index: u32,
        /// Its `error_value`.
        value: f64,
        /// What it means, as [`footstrike_msgs::json::status_message`] words it.
        message: String,
    },
    /// No answer within the timeout.
    NoAnswer {
        /// How long the client waited.
        timeout: Duration,
    },
    /// The client itself failed (not ready, daemon gone, port errors).
    Client(ClientError),
}

impl From<ClientError> for BodyError {
    fn from(e: ClientError) -> Self {
        BodyError::Client(e)
    }
}

impl fmt::Display for BodyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BodyError::Refused { code, message, .. } => {
                write!(f, "the daemon refused the body ({code:?}): {message}")
            }
            BodyError::NoAnswer { timeout } => {
                write!(
                    f,
                    "no answer from the daemon to a body request within {timeout:?}"
                )
            }
            BodyError::Client(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for BodyError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            BodyError::Client(e) => Some(e),
            _ => None,
        }
    }
}

/// Why the client's iceoryx2 node could not be created.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeError {
    /// The node name is not valid.
    Name(SemanticStringError),
    /// iceoryx2 refused to create the node. `InternalError` usually means that the iceoryx2
    /// root path belongs to another user.
    Create(NodeCreationFailure),
}

/// An iceoryx2 port call of the client failed; each variant holds iceoryx2's error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortError {
    /// Creating the touchdown publisher.
    CreatePublisher(PublisherCreateError),
    /// Creating the touchdown notifier.
    CreateNotifier(NotifierCreateError),
    /// Creating the result subscriber.
    CreateSubscriber(SubscriberCreateError),
    /// Creating the result listener.
    CreateListener(ListenerCreateError),
    /// Loaning a touchdown sample.
    Loan(LoanError),
    /// Publishing a touchdown.
    Send(SendError),
    /// Notifying the daemon.
    Notify(NotifierNotifyError),
    /// Receiving a result.
    Receive(ReceiveError),
    /// Waiting for a result event.
    Wait(ListenerWaitError),
}

impl PortError {
    /// What the client was doing.
    pub fn action(&self) -> &'static str {
        match self {
            PortError::CreatePublisher(_) => "creating the touchdown publisher",
            PortError::CreateNotifier(_) => "creating the touchdown notifier",
            PortError::CreateSubscriber(_) => "creating the result subscriber",
            PortError::CreateListener(_) => "creating the result listener",
            PortError::Loan(_) => "loaning a touchdown sample",
            PortError::Send(_) => "publishing a touchdown",
            PortError::Notify(_) => "notifying the daemon",
            PortError::Receive(_) => "receiving a result",
            PortError::Wait(_) => "waiting for a result",
        }
    }

    fn source_error(&self) -> &(dyn std::error::Error + 'static) {
        match self {
            PortError::CreatePublisher(e) => e,
            PortError::CreateNotifier(e) => e,
            PortError::CreateSubscriber(e) => e,
            PortError::CreateListener(e) => e,
            PortError::Loan(e) => e,
            PortError::Send(e) => e,
            PortError::Notify(e) => e,
            PortError::Receive(e) => e,
            PortError::Wait(e) => e,
        }
    }
}

impl fmt::Display for PortError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "iceoryx2 failure while {}: {:?}",
            self.action(),
            self.source_error()
        )
    }
}

impl std::error::Error for PortError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(self.source_error())
    }
}

impl From<OpenError> for ClientError {
    fn from(e: OpenError) -> Self {
        ClientError::Open(e)
    }
}

impl From<PortError> for ClientError {
    fn from(e: PortError) -> Self {
        ClientError::Port(e)
    }
}

impl fmt::Display for ClientError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClientError::InvalidPrefix { prefix, source } => {
                write!(f, "service prefix {prefix:?} is not valid: {source}")
            }
            ClientError::NotReachable { prefix, timeout } => write!(
                f,
                "no footstrike daemon answered on prefix {prefix:?} within {timeout:?} \
                 (is `footstrike serve --prefix {prefix}` running?)"
            ),
            ClientError::NotReady => write!(
                f,
                "the client has not completed the readiness handshake with the daemon \
                 (call wait_ready first)"
            ),
            ClientError::Disconnected => write!(
                f,
                "the touchdown reached no daemon (it has stopped); nothing was sent"
            ),
            ClientError::Stalled { timeout } => write!(
                f,
                "the daemon took no touchdown for {timeout:?} (its buffer stayed full: is it \
                 frozen?); the touchdown was not sent"
            ),
            ClientError::Timeout { timeout } => {
                write!(f, "no result from the daemon within {timeout:?}")
            }
            ClientError::Lost(t) => write!(
                f,
                "the result of touchdown {} #{} was lost (the daemon answered a later one first)",
                t.source, t.sequence
            ),
            ClientError::InFlightLimit { limit } => write!(
                f,
                "{limit} touchdowns already await their results; receive before submitting more"
            ),
            ClientError::SequenceInFlight(t) => write!(
                f,
                "touchdown {} #{} is already awaiting its result",
                t.source, t.sequence
            ),
            ClientError::ReservedBodyId => write!(
                f,
                "body_id {} is reserved for the readiness probe",
                footstrike_msgs::PING_BODY_ID
            ),
            ClientError::Open(e) => write!(f, "{e}"),
            ClientError::Config(e) => write!(f, "{e}"),
            ClientError::Node(NodeError::Name(e)) => {
                write!(f, "iceoryx2 failure while naming the node: {e:?}")
            }
            ClientError::Node(NodeError::Create(e)) => {
                write!(f, "iceoryx2 failure while creating the node: {e:?}")?;
                if *e == NodeCreationFailure::InternalError {
                    // The root path (0750) belongs to another user.
                    write!(
                        f,
                        " (can this user write the iceoryx2 root path? Only the daemon's user \
                         can talk to it (iceoryx2 segments are owner-only), and daemon and \
                         client must use the same iceoryx2 config)"
                    )?;
                }
                Ok(())
            }
            ClientError::Port(e) => write!(f, "{e}"),
            ClientError::NotServed { max_clients } => write!(
                f,
                "the daemon serves its maximum of {max_clients} clients and refused this one \
                 (raise [clients] max_clients in its configuration)"
            ),
            ClientError::Resync(e) => write!(
                f,
                "the daemon restarted and this client's bodies could not be registered again: {e}"
            ),
        }
    }
}

impl std::error::Error for ClientError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ClientError::InvalidPrefix { source, .. } => Some(source),
            ClientError::Open(e) => Some(e),
            ClientError::Config(e) => Some(e),
            ClientError::Node(NodeError::Name(e)) => Some(e),
            ClientError::Node(NodeError::Create(e)) => Some(e),
            ClientError::Port(e) => Some(e),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use footstrike_msgs::service::OpenErrorKind;
    use footstrike_msgs::service::open::OpenErrorSource;
    use iceoryx2::service::builder::publish_subscribe::{
        PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
    };

    #[test]
    fn a_private_dev_shm_and_a_foreign_root_path_get_a_hint() {
        let shm = ClientError::Open(OpenError {
            service: "footstrike/touchdown".into(),
            kind: OpenErrorKind::SharedMemoryUnavailable,
            source: OpenErrorSource::PublishSubscribe(
                PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                    PublishSubscribeOpenError::HangsInCreation,
                ),
            ),
        });
        let text = shm.to_string();
        assert!(text.contains("must share /dev/shm"), "{text}");
        assert!(
            matches!(&shm, ClientError::Open(e) if e.kind() == OpenErrorKind::SharedMemoryUnavailable)
        );

        let node =
            ClientError::Node(NodeError::Create(NodeCreationFailure::InternalError)).to_string();
        assert!(node.contains("Only the daemon's user"), "{node}");

        let other = ClientError::Port(PortError::Receive(ReceiveError::ExceedsMaxBorrows));
        assert_eq!(
            other.to_string(),
            "iceoryx2 failure while receiving a result: ExceedsMaxBorrows"
        );
        assert!(std::error::Error::source(&other).is_some());
    }
}
