//! [`ClientError`]: everything a [`Client`](crate::Client) call can fail with.

use std::fmt;
use std::time::Duration;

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
        reason: String,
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
    /// An iceoryx2 call failed.
    Ipc {
        /// What the client was doing.
        action: &'static str,
        /// iceoryx2's error.
        message: String,
    },
}

impl ClientError {
    /// An iceoryx2 failure while doing `action`.
    pub(crate) fn ipc(action: &'static str, e: impl fmt::Debug) -> Self {
        ClientError::Ipc {
            action,
            message: format!("{e:?}"),
        }
    }
}

impl fmt::Display for ClientError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClientError::InvalidPrefix { prefix, reason } => {
                write!(f, "service prefix {prefix:?} is not valid: {reason}")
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
            ClientError::Ipc { action, message } => {
                write!(f, "iceoryx2 failure while {action}: {message}")?;
                match ipc_hint(action, message) {
                    Some(hint) => write!(f, " ({hint})"),
                    None => Ok(()),
                }
            }
        }
    }
}

impl std::error::Error for ClientError {}

/// What the iceoryx2 failures a misdeployed client meets most often mean
/// (`deploy/README.md`, sections 3 and 5).
fn ipc_hint(action: &str, message: &str) -> Option<&'static str> {
    if message.contains("HangsInCreation") {
        // The service's files are under the shared root path, its segments are not in this
        // process's /dev/shm: a daemon in a container with a private IPC namespace.
        Some(
            "the service exists under the iceoryx2 root path but its shared memory is not \
             visible here: the daemon and this client must share /dev/shm (containers: \
             --ipc=host, or --ipc=container:<daemon>)",
        )
    } else if action == "creating the node" && message.contains("InternalError") {
        // The root path (0750) belongs to another user.
        Some(
            "can this user write the iceoryx2 root path? Only the daemon's user can talk to \
             it (iceoryx2 segments are owner-only), and daemon and client must use the same \
             iceoryx2 config",
        )
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An iceoryx2 error as `Debug` prints it.
    fn ipc(action: &'static str, message: &str) -> String {
        ClientError::Ipc {
            action,
            message: message.to_owned(),
        }
        .to_string()
    }

    #[test]
    fn a_private_dev_shm_and_a_foreign_root_path_get_a_hint() {
        let shm = ipc(
            "opening a publish-subscribe service",
            "PublishSubscribeOpenError(HangsInCreation)",
        );
        assert!(shm.starts_with(
            "iceoryx2 failure while opening a publish-subscribe service: \
             PublishSubscribeOpenError(HangsInCreation) ("
        ));
        assert!(shm.contains("must share /dev/shm"), "{shm}");

        let node = ipc("creating the node", "InternalError");
        assert!(node.contains("Only the daemon's user"), "{node}");

        let other = ipc("receiving a result", "ConnectionCorrupted");
        assert_eq!(
            other,
            "iceoryx2 failure while receiving a result: ConnectionCorrupted"
        );
    }
}
