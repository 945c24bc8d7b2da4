//! Quality-of-service limits of the daemon's services.

/// Quality-of-service settings of one pub/sub service. iceoryx2 checks them when a port opens
/// a service, so daemon and clients take them from here. Plain numbers: no iceoryx2 calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServiceLimits {
    /// Maximum number of publishers at once.
    pub max_publishers: usize,
    /// Maximum number of subscribers at once.
    pub max_subscribers: usize,
    /// Samples each subscriber buffers before the publisher sees it as full.
    pub subscriber_buffer: usize,
    /// Maximum number of nodes that may open the service.
    pub max_nodes: usize,
    /// Samples a subscriber may hold at once (iceoryx2's `subscriber_max_borrowed_samples`).
    /// The daemon's fair rounds hold each touchdown's sample until the round ends, so this is
    /// how many touchdowns of one publisher a round answers at most. Set when the service is
    /// created; opening a service created with less (by an earlier footstrike, or by
    /// iceoryx2's default of 2) takes what it has ([`super::open_publish_subscribe`]).
    pub subscriber_max_borrowed: usize,
}

impl ServiceLimits {
    /// `<prefix>/touchdown`: many pipelines publish, the daemon subscribes. Safe overflow is
    /// off and publishers block when the daemon's buffer is full: backpressure, not loss. A
    /// round of the daemon answers up to 8 touchdowns of each publisher: a single pipeline's
    /// stream then costs one extra `receive` per 8 touchdowns instead of per 2, and a paced
    /// pipeline beside a flooder waits for at most 8 of the flooder's per round.
    pub const TOUCHDOWN: ServiceLimits = ServiceLimits {
        max_publishers: 16,
        max_subscribers: 4,
        subscriber_buffer: 1024,
        max_nodes: 32,
        subscriber_max_borrowed: 8,
    };
    /// `<prefix>/impact`: the daemon publishes, any number of clients subscribe.
    pub const IMPACT: ServiceLimits = ServiceLimits {
        max_publishers: 2,
        max_subscribers: 16,
        subscriber_buffer: 1024,
        max_nodes: 32,
        subscriber_max_borrowed: 2,
    };
    /// `<prefix>/v2/impact/<client>`: the daemon publishes one client's results, that client
    /// subscribes. Created by the client; at most two nodes (the client's and the daemon's),
    /// so no third process can open it and read them. Two publishers and two subscribers
    /// leave room for the zenoh tunnel's ports on a remote client's host, which the tunnel
    /// opens from its own node in place of the daemon's.
    pub const CLIENT_IMPACT: ServiceLimits = ServiceLimits {
        max_publishers: 2,
        max_subscribers: 2,
        subscriber_buffer: 1024,
        max_nodes: 2,
        subscriber_max_borrowed: 2,
    };
    /// `<prefix>/v2/control`: every version-2 client publishes (as many as may publish
    /// touchdowns), the daemon subscribes.
    pub const CONTROL: ServiceLimits = ServiceLimits {
        max_publishers: 16,
        max_subscribers: 4,
        subscriber_buffer: 16,
        max_nodes: 32,
        subscriber_max_borrowed: 2,
    };
}
